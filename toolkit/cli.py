"""Command line: ``python -m toolkit <verb> [options]``. Argument parsing only."""

from __future__ import annotations

import argparse
import importlib
import pkgutil
import sys
from collections.abc import Sequence
from pathlib import Path
from types import ModuleType

from toolkit import __version__, jsonutil
from toolkit.atomic import check_writable, terminate_as_interrupt, write_text
from toolkit.errors import ToolkitError


def _verb_modules(only: str | None = None) -> list[ModuleType]:
    """The verb modules; with ``only`` (a verb named on the command line) just that one when its module
    ``toolkit/commands/<verb with - as _>.py`` exists, so one verb's start-up does not import all others."""
    import toolkit.commands as pkg

    infos = [i for i in sorted(pkgutil.iter_modules(pkg.__path__), key=lambda i: i.name) if not i.name.startswith("_")]
    if only is not None:
        single = [i for i in infos if i.name == only.replace("-", "_")]
        if single:
            mod = importlib.import_module(f"toolkit.commands.{single[0].name}")
            if getattr(mod, "VERB", None) == only:
                return [mod]
    mods = []
    for info in infos:
        mod = importlib.import_module(f"toolkit.commands.{info.name}")
        if hasattr(mod, "VERB"):
            mods.append(mod)
    return mods


def build_parser(only: str | None = None) -> tuple[argparse.ArgumentParser, dict[str, ModuleType]]:
    parser = argparse.ArgumentParser(
        prog="python -m toolkit",
        description="Flight-test system identification: rehearse in JSBSim, design inputs, estimate derivatives.",
    )
    parser.add_argument("--version", action="version", version=f"toolkit {__version__}")
    sub = parser.add_subparsers(dest="verb", metavar="VERB", title="verbs")
    verbs: dict[str, ModuleType] = {}
    for mod in _verb_modules(only):
        p = sub.add_parser(mod.VERB, help=mod.HELP, description=getattr(mod, "DESCRIPTION", mod.HELP))
        mod.add_arguments(p)
        p.add_argument("--json", metavar="PATH", type=Path, default=None, help="write machine-readable results here")
        verbs[mod.VERB] = mod
    return parser, verbs


def main(argv: Sequence[str] | None = None) -> int:
    args_list = list(sys.argv[1:] if argv is None else argv)
    first = args_list[0] if args_list and not args_list[0].startswith("-") else None
    parser, verbs = build_parser(first)
    args = parser.parse_args(args_list)
    if not args.verb:
        parser.print_help()
        return 2
    try:
        if args.json is not None:
            check_writable(args.json, "--json")  # before the verb writes anything else
        with terminate_as_interrupt():  # issue 23: kill cleans up like Ctrl-C
            result = verbs[args.verb].run(args)
        if args.json is not None and result is not None:
            write_text(args.json, jsonutil.dumps(result) + "\n", "--json")
    except ToolkitError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("interrupted", file=sys.stderr)
        return 130
    return int(getattr(args, "exit_status", 0))  # a verb sets it for a completed run that failed (estimate: 3)

