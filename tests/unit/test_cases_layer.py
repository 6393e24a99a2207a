"""Case-file I/O sits above the numeric core (issue 18): nothing in toolkit/estimation imports toolkit.cases."""

from __future__ import annotations

import ast
from pathlib import Path

ESTIMATION = Path(__file__).resolve().parents[2] / "toolkit" / "estimation"


def _imported(path: Path) -> set[str]:
    out: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and not node.level:
            out.add(node.module)
    return out


def test_numeric_core_does_not_import_the_case_package() -> None:
    bad = [f"{p.relative_to(ESTIMATION.parent)} imports {m}" for p in ESTIMATION.rglob("*.py")
           for m in _imported(p) if m == "toolkit.cases" or m.startswith("toolkit.cases.")]
    assert not bad, "\n".join(bad)
    assert not (ESTIMATION / "case.py").exists(), "case-file I/O belongs in toolkit/cases, no shim at the old path"
