"""Derived channels: a small arithmetic grammar, parsed with ``ast`` and walked over a whitelist (never ``eval``).

Grammar (docs/estimation.md "Derived channels")::

    expr   := number | NAME | col(N) | -expr | +expr | expr OP expr | FUNC(expr[, expr]) | si(expr, "UNIT")
              | (expr)
    OP     := + - * / **
    FUNC   := sin cos tan asin acos atan atan2(y, x) sqrt abs exp log hypot(a, b) min(a, b) max(a, b)

``NAME`` is a channel (a ``[data.columns]`` entry, an earlier derived channel, or a named column of the file), in
SI; ``col(N)`` is the file's N-th numbered column as written (no unit); ``si(x, "deg")`` converts x from the
named unit to SI (``toolkit.units.TO_SI``: ``si(col(12), "deg")`` is column 12 in rad). Anything else — attribute
access, subscripts, comparisons, keyword arguments, other names of functions — is refused with the position.
"""

from __future__ import annotations

import ast
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from toolkit.errors import SpecError
from toolkit.units import TO_SI

FUNCTIONS: dict[str, tuple[int, Callable[..., np.ndarray]]] = {
    "sin": (1, np.sin), "cos": (1, np.cos), "tan": (1, np.tan), "asin": (1, np.arcsin), "acos": (1, np.arccos),
    "atan": (1, np.arctan), "atan2": (2, np.arctan2), "sqrt": (1, np.sqrt), "abs": (1, np.abs), "exp": (1, np.exp),
    "log": (1, np.log), "hypot": (2, np.hypot), "min": (2, np.minimum), "max": (2, np.maximum),
}
_BINARY: dict[type, Callable[[np.ndarray, np.ndarray], np.ndarray]] = {
    ast.Add: np.add, ast.Sub: np.subtract, ast.Mult: np.multiply, ast.Div: np.divide, ast.Pow: np.power,
}
_UNARY: dict[type, Callable[[np.ndarray], np.ndarray]] = {ast.USub: np.negative, ast.UAdd: np.positive}


@dataclass(frozen=True)
class Expression:
    """A parsed, checked expression: the channel names and numbered columns it reads."""

    text: str
    tree: ast.expr
    names: frozenset[str]
    columns: frozenset[int]

    def evaluate(self, name: Callable[[str], np.ndarray], column: Callable[[int], np.ndarray]) -> np.ndarray:
        """Value per sample; ``name`` gives a channel in SI, ``column`` a numbered column as written."""
        with np.errstate(all="ignore"):
            return np.asarray(_eval(self.tree, name, column), dtype=float)


def parse(text: object, where: str) -> Expression:
    """Parse and check ``text``; a ``SpecError`` naming ``where`` and the offending part otherwise."""
    if not isinstance(text, str) or not text.strip():
        raise SpecError(f"{where}: an expression must be a non-empty string, got {text!r}")
    try:
        tree = ast.parse(text.strip(), mode="eval").body
    except SyntaxError as exc:
        raise SpecError(f"{where}: '{text}' is not an expression ({exc.msg}, column {exc.offset})") from None
    names: set[str] = set()
    columns: set[int] = set()
    _check(tree, text, where, names, columns)
    return Expression(text, tree, frozenset(names), frozenset(columns))


def _refuse(node: ast.AST, text: str, where: str, what: str) -> SpecError:
    seg = ast.get_source_segment(text.strip(), node) or type(node).__name__
    return SpecError(f"{where}: '{seg}' in '{text}': {what} (allowed: numbers, channel names, col(N), + - * / **, "
                     f"{', '.join(FUNCTIONS)}, si(x, \"UNIT\"))")


def _check(node: ast.AST, text: str, where: str, names: set[str], columns: set[int]) -> None:
    if isinstance(node, ast.Constant):
        if isinstance(node.value, bool) or not isinstance(node.value, int | float):
            raise _refuse(node, text, where, "only numbers are constants")
    elif isinstance(node, ast.Name):
        names.add(node.id)
    elif isinstance(node, ast.UnaryOp):
        if type(node.op) not in _UNARY:
            raise _refuse(node, text, where, "unknown operator")
        _check(node.operand, text, where, names, columns)
    elif isinstance(node, ast.BinOp):
        if type(node.op) not in _BINARY:
            raise _refuse(node, text, where, "unknown operator")
        _check(node.left, text, where, names, columns)
        _check(node.right, text, where, names, columns)
    elif isinstance(node, ast.Call):
        _check_call(node, text, where, names, columns)
    else:
        raise _refuse(node, text, where, "not part of the grammar")


def _check_call(node: ast.Call, text: str, where: str, names: set[str], columns: set[int]) -> None:
    if not isinstance(node.func, ast.Name) or node.keywords:
        raise _refuse(node, text, where, "only plain calls of the listed functions")
    fn, args = node.func.id, node.args
    if fn == "col":
        if len(args) != 1 or not isinstance(args[0], ast.Constant) or isinstance(args[0].value, bool) \
                or not isinstance(args[0].value, int) or args[0].value < 1:
            raise _refuse(node, text, where, "col(N) takes one 1-based integer")
        columns.add(args[0].value)
        return
    if fn == "si":
        if len(args) != 2 or not isinstance(args[1], ast.Constant) or not isinstance(args[1].value, str):
            raise _refuse(node, text, where, 'si(x, "UNIT") takes an expression and a unit name')
        if args[1].value not in TO_SI:
            raise _refuse(node, text, where, f"unknown unit (known: {', '.join(sorted(TO_SI))})")
        _check(args[0], text, where, names, columns)
        return
    if fn not in FUNCTIONS:
        raise _refuse(node, text, where, "unknown function")
    if len(args) != FUNCTIONS[fn][0]:
        raise _refuse(node, text, where, f"{fn} takes {FUNCTIONS[fn][0]} argument(s)")
    for a in args:
        _check(a, text, where, names, columns)


def _eval(node: ast.expr, name: Callable[[str], np.ndarray], column: Callable[[int], np.ndarray]) -> np.ndarray:
    if isinstance(node, ast.Constant):
        assert isinstance(node.value, int | float)  # _check admitted numbers only
        return np.asarray(float(node.value))
    if isinstance(node, ast.Name):
        return name(node.id)
    if isinstance(node, ast.UnaryOp):
        return _UNARY[type(node.op)](_eval(node.operand, name, column))
    if isinstance(node, ast.BinOp):
        return _BINARY[type(node.op)](_eval(node.left, name, column), _eval(node.right, name, column))
    assert isinstance(node, ast.Call) and isinstance(node.func, ast.Name)  # _check admitted nothing else
    fn, args = node.func.id, node.args
    if fn == "col":
        assert isinstance(args[0], ast.Constant) and isinstance(args[0].value, int)
        return column(args[0].value)
    if fn == "si":
        assert isinstance(args[1], ast.Constant)
        return _eval(args[0], name, column) * TO_SI[str(args[1].value)][0]
    return FUNCTIONS[fn][1](*(_eval(a, name, column) for a in args))
