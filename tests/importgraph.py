"""The import graph of a package read from its source (no import side effects), for the layering and cycle tests.

Every ``import`` and ``from ... import`` statement counts wherever it stands: at module level, inside a function
(the late imports that used to hide cycles) or under ``if TYPE_CHECKING`` (a cycle of type-only imports is still a
cycle of the design). ``from pkg import name`` is an edge to the submodule ``pkg.name`` when that module exists,
else to ``pkg``. Importing a submodule also runs its parents' ``__init__``; that implicit edge is not counted
(every module would then depend on its own package's ``__init__``, which imports it back).
"""

from __future__ import annotations

import ast
import itertools
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path


@dataclass(frozen=True)
class Import:
    """One import statement's target as seen from module ``source`` (line ``line`` of its file)."""

    source: str
    target: str  # a module of the package, or a dotted name outside it (``numpy``, ``jsbsim.FGFDMExec``)
    line: int
    late: bool  # inside a function body


@dataclass
class ImportGraph:
    """Modules of one package (dotted names), their files, and the imports each one makes."""

    package: str
    files: dict[str, Path] = field(default_factory=dict)
    imports: dict[str, list[Import]] = field(default_factory=dict)

    def internal(self, module: str) -> set[str]:
        """The package's modules that ``module`` imports."""
        return {i.target for i in self.imports.get(module, []) if i.target in self.files}


def module_name(root: Path, path: Path) -> str:
    """``root/pkg/a/b.py`` -> ``pkg.a.b``; a package's ``__init__.py`` is the package."""
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


class _Collector(ast.NodeVisitor):
    def __init__(self, module: str, is_package: bool, known: set[str]) -> None:
        self.module = module
        self.base = module if is_package else module.rpartition(".")[0]
        self.known = known
        self.depth = 0
        self.found: list[Import] = []

    def _function(self, node: ast.FunctionDef | ast.AsyncFunctionDef | ast.Lambda) -> None:
        self.depth += 1
        self.generic_visit(node)
        self.depth -= 1

    visit_FunctionDef = _function
    visit_AsyncFunctionDef = _function
    visit_Lambda = _function

    def _add(self, target: str, node: ast.stmt) -> None:
        self.found.append(Import(self.module, target, node.lineno, self.depth > 0))

    def visit_Import(self, node: ast.Import) -> None:
        for alias in node.names:
            self._add(alias.name, node)

    def visit_ImportFrom(self, node: ast.ImportFrom) -> None:
        if node.level:
            parts = self.base.split(".")
            parts = parts[: len(parts) - (node.level - 1)]
            base = ".".join(parts + ([node.module] if node.module else []))
        else:
            base = node.module or ""
        for alias in node.names:
            sub = f"{base}.{alias.name}"
            self._add(sub if sub in self.known else base, node)


def import_graph(root: Path) -> ImportGraph:
    """Parse every ``*.py`` under the package directory ``root``."""
    graph = ImportGraph(root.name)
    for path in sorted(root.rglob("*.py")):
        graph.files[module_name(root, path)] = path
    known = set(graph.files)
    for mod, path in graph.files.items():
        tree = ast.parse(path.read_text(encoding="utf-8"), filename=str(path))
        collector = _Collector(mod, path.name == "__init__.py", known)
        collector.visit(tree)
        graph.imports[mod] = collector.found
    return graph


# ----------------------------------------------------------------------------------------------- layers
@dataclass(frozen=True)
class Layer:
    """Areas of the package at one height. An area is the first name below the package (``estimation`` for
    ``toolkit.estimation.fem``, ``spec`` for ``toolkit.spec``; ``""`` for the package's own ``__init__``).
    ``independent``: its areas import none of each other."""

    name: str
    areas: tuple[str, ...]
    independent: bool = False


def area_of(package: str, module: str) -> str:
    parts = module.split(".")
    assert parts[0] == package, module
    return parts[1] if len(parts) > 1 else ""


def unplaced(graph: ImportGraph, layers: Sequence[Layer]) -> list[str]:
    """Modules whose area is in no layer (a new area must be placed before it can be checked)."""
    placed = {a for layer in layers for a in layer.areas}
    return sorted(m for m in graph.files if area_of(graph.package, m) not in placed)


def layer_violations(graph: ImportGraph, layers: Sequence[Layer]) -> list[str]:
    """Every import that runs up the layer order, or across two independent areas of one layer."""
    height = {a: (i, layer) for i, layer in enumerate(layers) for a in layer.areas}
    bad = []
    for mod in sorted(graph.imports):
        src = area_of(graph.package, mod)
        if src not in height:
            continue
        for imp in _distinct(graph.imports[mod]):
            if imp.target not in graph.files:
                continue
            dst = area_of(graph.package, imp.target)
            if dst == src or dst not in height:
                continue
            (hs, ls), (hd, _) = height[src], height[dst]
            where = f"{graph.files[mod].name}:{imp.line}{' (function-level)' if imp.late else ''}"
            if hd > hs:
                bad.append(f"{mod} imports {imp.target} at {where}: layer '{layers[hd].name}' is above "
                           f"'{ls.name}'")
            elif hd == hs and ls.independent:
                bad.append(f"{mod} imports {imp.target} at {where}: '{src}' and '{dst}' are independent areas "
                           f"of layer '{ls.name}'")
    return bad


def _distinct(imports: list[Import]) -> list[Import]:
    """One entry per (target, line): ``from pkg import a, b`` with neither a submodule names ``pkg`` twice."""
    seen: set[tuple[str, int]] = set()
    out = []
    for imp in imports:
        if (imp.target, imp.line) not in seen:
            seen.add((imp.target, imp.line))
            out.append(imp)
    return out


def external_violations(graph: ImportGraph, home: Mapping[str, str]) -> list[str]:
    """Imports of a third-party package (``jsbsim``) outside the one area allowed to import it (``simulate``)."""
    bad = []
    for mod in sorted(graph.imports):
        for imp in _distinct(graph.imports[mod]):
            top = imp.target.split(".")[0]
            if top in home and area_of(graph.package, mod) != home[top]:
                bad.append(f"{mod} imports {imp.target} at {graph.files[mod].name}:{imp.line} "
                           f"(allowed only in {graph.package}.{home[top]})")
    return bad


def reaches(graph: ImportGraph, start: str, forbidden: Iterable[str]) -> list[str]:
    """Paths by which module ``start`` reaches a forbidden third-party package through the package's imports."""
    forbidden = set(forbidden)
    bad, seen, stack = [], {start}, [(start, (start,))]
    while stack:
        cur, path = stack.pop()
        for imp in graph.imports.get(cur, []):
            if imp.target.split(".")[0] in forbidden:
                bad.append(f"{start} reaches {imp.target} through {' -> '.join(path)}")
            elif imp.target in graph.files and imp.target not in seen:
                seen.add(imp.target)
                stack.append((imp.target, (*path, imp.target)))
    return bad


# ----------------------------------------------------------------------------------------------- cycles
def components(graph: ImportGraph) -> list[list[str]]:
    """Strongly connected components of more than one module, or a module importing itself (sorted names)."""
    return sorted(sorted(c) for c in _tarjan(graph))


def cycles(graph: ImportGraph) -> list[list[str]]:
    """One closed path through each component of ``components``."""
    return sorted(_closed_path(graph, set(c)) for c in _tarjan(graph))


def _tarjan(graph: ImportGraph) -> list[list[str]]:
    """Tarjan's strongly connected components, iterative (no recursion limit on a deep package)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    on_stack: set[str] = set()
    stack: list[str] = []
    found: list[list[str]] = []
    counter = 0
    for root in sorted(graph.files):
        if root in index:
            continue
        work = [(root, iter(sorted(graph.internal(root))))]
        index[root] = low[root] = counter
        counter += 1
        stack.append(root)
        on_stack.add(root)
        while work:
            node, children = work[-1]
            child = next(children, None)
            if child is not None:
                if child not in index:
                    index[child] = low[child] = counter
                    counter += 1
                    stack.append(child)
                    on_stack.add(child)
                    work.append((child, iter(sorted(graph.internal(child)))))
                elif child in on_stack:
                    low[node] = min(low[node], index[child])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[node])
            if low[node] == index[node]:
                comp = []
                while True:
                    w = stack.pop()
                    on_stack.discard(w)
                    comp.append(w)
                    if w == node:
                        break
                if len(comp) > 1 or node in graph.internal(node):
                    found.append(comp)
    return found


def _closed_path(graph: ImportGraph, comp: set[str]) -> list[str]:
    """A shortest cycle through the component's first module (breadth-first inside the component)."""
    start = min(comp)
    prev: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for node in frontier:
            for child in sorted(graph.internal(node) & comp):
                if child == start:
                    path = [node]
                    while path[-1] != start:
                        path.append(prev[path[-1]])
                    return [start, *reversed(path[:-1]), start] if node != start else [start, start]
                if child not in prev:
                    prev[child] = node
                    nxt.append(child)
        frontier = nxt
    return sorted(comp)


def describe_cycle(graph: ImportGraph, path: list[str]) -> str:
    """``a -> b (b.py:12, function-level) -> a`` with where each step's import stands."""
    steps = [path[0]]
    for a, b in itertools.pairwise(path):
        imp = next(i for i in graph.imports[a] if i.target == b)
        steps.append(f"{b} ({graph.files[a].name}:{imp.line}{', function-level' if imp.late else ''})")
    return " -> ".join(steps)


def write_package(parent: Path, files: dict[str, str], name: str = "pkg") -> Path:
    """A package ``name`` under ``parent`` with the given files (relative path -> text) and an empty ``__init__``:
    the real violations the checkers' self-tests run on."""
    root = parent / name
    for rel, text in {"__init__.py": "", **files}.items():
        (root / rel).parent.mkdir(parents=True, exist_ok=True)
        (root / rel).write_text(text, encoding="utf-8")
    return root
