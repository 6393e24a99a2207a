"""No import cycle among toolkit modules, function-level and type-checking imports included (issue 18,
acceptance 2). A late import inside a function only hides a cycle from the interpreter: the modules still need
each other, and neither can be understood, tested or moved alone."""

from __future__ import annotations

from pathlib import Path

from tests.importgraph import components, cycles, describe_cycle, import_graph, write_package

TOOLKIT = Path(__file__).resolve().parents[2] / "toolkit"


def test_no_import_cycle_among_toolkit_modules() -> None:
    graph = import_graph(TOOLKIT)
    found = [f"{', '.join(comp)}: {describe_cycle(graph, path)}"
             for comp, path in zip(components(graph), cycles(graph), strict=True)]
    assert not found, "import cycles:\n" + "\n".join(found)


def test_checker_finds_a_cycle_hidden_in_a_function(tmp_path: Path) -> None:
    """a -> b at module level, b -> c, c -> a only inside a function (what fem <-> fem_exact did)."""
    root = write_package(tmp_path, {
        "a.py": "from pkg import b\n",
        "b.py": "from pkg.c import run\n",
        "c.py": "def run():\n    from pkg.a import b  # late\n    return b\n",
        "d.py": "from pkg import a\n",  # imports into the cycle, is not part of it
    })
    graph = import_graph(root)
    assert components(graph) == [["pkg.a", "pkg.b", "pkg.c"]]
    assert cycles(graph) == [["pkg.a", "pkg.b", "pkg.c", "pkg.a"]]
    assert describe_cycle(graph, cycles(graph)[0]) == (
        "pkg.a -> pkg.b (a.py:1) -> pkg.c (b.py:1) -> pkg.a (c.py:2, function-level)")


def test_checker_counts_type_checking_imports_and_self_imports(tmp_path: Path) -> None:
    root = write_package(tmp_path, {
        "x.py": "from typing import TYPE_CHECKING\nif TYPE_CHECKING:\n    from pkg.y import Y\n",
        "y.py": "from pkg.x import *\n",
        "z.py": "import pkg.z\n",
    })
    assert cycles(import_graph(root)) == [["pkg.x", "pkg.y", "pkg.x"], ["pkg.z", "pkg.z"]]


def test_checker_accepts_a_diamond(tmp_path: Path) -> None:
    root = write_package(tmp_path, {"top.py": "from pkg import left, right\n", "left.py": "from pkg import base\n",
                               "right.py": "def f():\n    from pkg import base\n", "base.py": ""})
    assert cycles(import_graph(root)) == []
