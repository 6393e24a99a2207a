"""Layering contract (CONVENTIONS.md "Layering", /work/shared/notes/architecture.md), checked from the source.

Every area of ``toolkit`` sits in one layer of ``LAYERS`` (bottom first) and imports only from its own layer and
those below; function-level imports count (``tests/importgraph.py``). The heavy third-party packages live in one
area each, and the numeric core reaches none of them, not even through another toolkit module. The self-tests run
the same checker on a package written to ``tmp_path`` that breaks each rule.
"""

from __future__ import annotations

from pathlib import Path

from tests.importgraph import (
    Layer,
    external_violations,
    import_graph,
    layer_violations,
    reaches,
    unplaced,
    write_package,
)

TOOLKIT = Path(__file__).resolve().parents[2] / "toolkit"
HOME = {"jsbsim": "simulate", "pymavlink": "io", "matplotlib": "report"}
CORE = ("estimation", "inputs", "predict", "sensors")

# Bottom first. "study" (the study package, issue 18) sits above the simulator and the numeric core, "pipeline"
# above "report", the CLI on top.
LAYERS = (
    Layer("errors", ("errors", "")),
    Layer("foundation: units, names, files", ("units", "channels", "paths", "atomic", "jsonutil", "tomlfile", "limits",
                                              "milspec", "gravity")),
    Layer("records: time histories, manifests, aircraft folders", ("timehistory", "manifest", "aircraft")),
    Layer("numeric core", CORE, independent=True),
    Layer("case files", ("cases",)),
    Layer("simulator and logs", ("simulate", "io"), independent=True),
    Layer("study", ("study",)),
    Layer("report", ("report",)),
    Layer("study runs and input-design comparison", ("pipeline", "design"), independent=True),
    Layer("CLI verbs", ("commands",)),
    Layer("CLI", ("cli",)),
    Layer("entry point", ("__main__",)),
)


def test_every_area_has_a_layer() -> None:
    assert not unplaced(import_graph(TOOLKIT), LAYERS), "place these in LAYERS"


def test_no_import_runs_up_the_layers() -> None:
    bad = layer_violations(import_graph(TOOLKIT), LAYERS)
    assert not bad, "\n".join(bad)


def test_heavy_packages_imported_only_in_their_layer() -> None:
    bad = external_violations(import_graph(TOOLKIT), HOME)
    assert not bad, "\n".join(bad)


def test_numeric_core_is_free_of_simulator_logs_and_plotting() -> None:
    graph = import_graph(TOOLKIT)
    bad = [line for mod in graph.files if mod.split(".")[1:2] and mod.split(".")[1] in CORE
           for line in reaches(graph, mod, HOME)]
    assert not bad, "\n".join(sorted(set(bad)))


def test_filter_error_formulations_sit_below_their_dispatcher() -> None:
    """fem (the dispatcher) imports fem_relaxation, fem_exact, fem_ekf; none of the estimation modules but the
    package's ``__init__`` imports it back (the case files are toolkit.cases, above the core)."""
    graph = import_graph(TOOLKIT)
    users = sorted(m for m in graph.files if m.startswith("toolkit.estimation")
                   and "toolkit.estimation.fem" in graph.internal(m))
    assert set(users) <= {"toolkit.estimation"}, users
    assert {"toolkit.estimation.fem_relaxation", "toolkit.estimation.fem_exact",
            "toolkit.estimation.fem_ekf"} <= graph.internal("toolkit.estimation.fem")


# ------------------------------------------------------------------------------------- the checker itself
SMALL = (Layer("base", ("base", "")), Layer("core", ("core", "other"), independent=True), Layer("top", ("top",)))


def test_checker_finds_a_function_level_import_that_runs_up(tmp_path: Path) -> None:
    root = write_package(tmp_path, {
        "base.py": "X = 1\n",
        "top.py": "from pkg import base\n",
        "core/__init__.py": "",
        "core/solver.py": "from pkg.base import X\n\n\ndef late():\n    from pkg.top import base  # runs up\n"
                          "    return base\n",
    })
    bad = layer_violations(import_graph(root), SMALL)
    assert len(bad) == 1, bad
    assert "pkg.core.solver imports pkg.top at solver.py:5 (function-level)" in bad[0]
    assert "'top' is above 'core'" in bad[0]


def test_checker_finds_an_import_across_independent_areas(tmp_path: Path) -> None:
    root = write_package(tmp_path, {"core.py": "from . import other\n", "other.py": "", "base.py": ""})
    bad = layer_violations(import_graph(root), SMALL)
    assert bad == ["pkg.core imports pkg.other at core.py:1: 'core' and 'other' are independent areas of layer "
                   "'core'"]


def test_checker_accepts_downward_imports_and_names_unplaced_areas(tmp_path: Path) -> None:
    root = write_package(tmp_path, {"base.py": "", "top.py": "from pkg.base import *\nimport pkg.core\n",
                               "core.py": "from .base import thing\n", "stray.py": ""})
    graph = import_graph(root)
    assert layer_violations(graph, SMALL) == []
    assert unplaced(graph, SMALL) == ["pkg.stray"]


def test_checker_follows_the_package_to_a_forbidden_library(tmp_path: Path) -> None:
    root = write_package(tmp_path, {"core.py": "def f():\n    from pkg import plots\n",
                               "plots.py": "import matplotlib.pyplot as plt\n"})
    graph = import_graph(root)
    assert external_violations(graph, {"matplotlib": "report"}) == [
        "pkg.plots imports matplotlib.pyplot at plots.py:1 (allowed only in pkg.report)"]
    assert reaches(graph, "pkg.core", ["matplotlib"]) == [
        "pkg.core reaches matplotlib.pyplot through pkg.core -> pkg.plots"]
