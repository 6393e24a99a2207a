"""Compiled filter kernels: the constant-gain filter pass as generated straight-line Python.

The filter pass (book Eqs. 5.45-5.47, RK4 with the textbook input rule of Sec. 3.3) spends nearly all its
time in numpy's per-call overhead: a model function on arrays of 16 rows costs the same ~0.5 µs per
operation as on one row, and one time step makes about 200 such calls. Here the model functions are traced
once (``toolkit.estimation.accel.trace``) and the whole pass — observation equations, gain correction and the four
RK4 stages — is generated as one Python function on local float variables: parameter-only terms are computed
once per row, input-only terms once per call for all rows, and every step is a few hundred float operations
with no array allocation. On the HFB-320 case a row costs ~2 ms instead of ~27 ms for the numpy loop on one
row, and a 16-row batch ~32 ms of CPU instead of 150-210 ms for the batched numpy loop (docs/estimation.md,
"Speed"). Models from ``linear_model`` are built from their named matrix entries instead of traced.

The arithmetic is the model's own, in the model's order (IEEE double both ways); only transcendental
functions come from ``math`` instead of numpy, so results agree with the numpy path to rounding. A model
that cannot be traced keeps the numpy path (``kernel_for`` returns None). Set the environment variable
``SYSID_KERNELS=0`` or use ``use_kernels(False)`` to force the numpy path.
"""

from __future__ import annotations

import contextlib
import itertools
import math
import os
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np

from toolkit.estimation.accel.parallel import Remote, split_rows
from toolkit.estimation.accel.trace import INFIX, SCALAR, Graph, P, Sym, T, U, UntraceableError, X, trace, trace_linear
from toolkit.estimation.input_rule import midpoints
from toolkit.estimation.model import Model

MAX_INLINE_DEPTH = 24  # deeper single-use expressions get a variable (long sums of big linear models)
_FLOAT_ERRORS = (ArithmeticError, ValueError)  # Python floats raise where numpy returns inf/nan
_TOKENS = itertools.count(1)  # names of kernels and data sets for the worker process (never reused)
_COMPILED: dict[str, tuple[int, dict[str, Any]]] = {}  # source -> (token, namespace)
_enabled = os.environ.get("SYSID_KERNELS", "1") != "0"
FUNCS = {"sin", "cos", "tan", "asin", "acos", "atan", "sinh", "cosh", "tanh", "exp", "expm1", "log", "log10",
          "log1p", "sqrt", "atan2", "hypot"}


def enabled() -> bool:
    return _enabled


@contextlib.contextmanager
def use_kernels(flag: bool) -> Iterator[None]:
    """Switch the compiled kernels on or off inside the block (tests compare both paths)."""
    global _enabled
    before, _enabled = _enabled, bool(flag)
    try:
        yield
    finally:
        _enabled = before


def literal(v: float) -> str:
    if math.isnan(v):
        return "_nan"
    if math.isinf(v):
        return "_inf" if v > 0 else "(-_inf)"
    r = repr(v)
    return f"({r})" if v < 0 else r


def expression(n: Sym, a: list[str]) -> str:
    """The Python expression of node ``n`` on the names (or literals) ``a`` of its arguments (also numba's source,
    ``toolkit.estimation.accel.jit``)."""
    op = n.op
    if op in INFIX:
        return f"({a[0]} {op} {a[1]})"
    if op == "**":
        b = n.args[1]
        if b.op == "const" and b.value == 2.0:
            return f"({a[0]} * {a[0]})"
        return f"_pow({a[0]}, {a[1]})"
    if op == "neg":
        return f"(-{a[0]})"
    if op == "abs":
        return f"abs({a[0]})"
    if op == "square":
        return f"({a[0]} * {a[0]})"
    if op == "clip":
        return f"_clip({a[0]}, {a[1]}, {a[2]})"
    if op in ("sign", "inside"):  # derivatives of abs and clip (accel.derivative)
        return f"_{op}({', '.join(a)})"
    if op in FUNCS:
        return f"{op}({', '.join(a)})"
    raise UntraceableError(f"operation {op}")  # pragma: no cover - every traced op is listed above


class _Emitter:
    """Emits the code of one traced function (f or g) for one evaluation point (a stage)."""

    def __init__(self, tag: str, graph: Graph, outputs: list[Sym]) -> None:
        self.tag, self.graph, self.outputs = tag, graph, outputs
        self.need = graph.needed(outputs)
        nodes = graph.nodes
        self.kind: dict[int, str] = {}
        for i in self.need:
            n = nodes[i]
            if n.op == "const":
                self.kind[i] = "const"
            elif n.op == "in":
                self.kind[i] = "x" if n.dep & X else ("p" if n.dep == P else "ctx")
            elif n.dep & X or (n.dep & P and n.dep & (T | U)):
                self.kind[i] = "body"
            elif n.dep == P:
                self.kind[i] = "pre"
            else:
                self.kind[i] = "ctx"
        out_idx = {o.index for o in outputs}
        # input-only nodes that body nodes or outputs read: precomputed per time step (the "context")
        self.frontier = [i for i in self.need if self.kind[i] == "ctx" and (
            i in out_idx or any(self.kind.get(j) == "body" and any(a.index == i for a in nodes[j].args)
                                for j in self.need))]
        uses: dict[int, int] = {}
        for j in self.need:
            if self.kind[j] == "body":
                n = nodes[j]
                twice = n.op == "square" or (n.op == "**" and n.args[1].op == "const" and n.args[1].value == 2.0)
                for a in n.args:  # x·x reads its argument twice: never inline that argument
                    uses[a.index] = uses.get(a.index, 0) + (2 if twice else 1)
        for o in outputs:
            uses[o.index] = uses.get(o.index, 0) + 2  # outputs are always named
        self.uses = uses

    def _expr(self, n: Sym, names: dict[int, str]) -> str:
        return expression(n, [names[x.index] for x in n.args])

    def base_names(self, xnames: Sequence[str] | None, ctx: str) -> dict[int, str]:
        """Names of constants, states, parameters, pre-computed and context nodes for one stage."""
        nodes = self.graph.nodes
        names: dict[int, str] = {}
        for i in self.need:
            k, n = self.kind[i], nodes[i]
            if k == "const":
                names[i] = literal(n.value)
            elif k == "x" and xnames is not None:
                names[i] = xnames[int(n.value[1:])]
            elif k == "p":
                names[i] = n.value
            elif k == "pre":
                names[i] = f"{self.tag}p{i}"
        for j, i in enumerate(self.frontier):
            names[i] = f"{self.tag}{ctx}c{j}"
        return names

    def preamble(self) -> list[str]:
        """Parameter-only nodes: once per row."""
        nodes = self.graph.nodes
        names = self.base_names(None, "")
        lines = []
        for i in self.need:
            if self.kind[i] == "pre":
                lines.append(f"{names[i]} = {self._expr(nodes[i], names)}")
        return lines

    def context_unpack(self, ctx: str, source: str) -> list[str]:
        if not self.frontier:
            return []
        names = ", ".join(f"{self.tag}{ctx}c{j}" for j in range(len(self.frontier)))
        return [f"{names}, = {source}"]

    def body(self, xnames: Sequence[str], ctx: str, stage: str) -> tuple[list[str], list[str]]:
        """Lines of one evaluation and the names (or literals) of its outputs."""
        nodes = self.graph.nodes
        names = self.base_names(xnames, ctx)
        depth: dict[int, int] = {}  # nesting of inlined expressions (the parser allows 200 parentheses)
        lines = []
        for i in self.need:
            if self.kind[i] != "body":
                continue
            e = self._expr(nodes[i], names)
            d = 1 + max((depth.get(a.index, 0) for a in nodes[i].args), default=0)
            if self.uses.get(i, 0) == 1 and d < MAX_INLINE_DEPTH:
                names[i], depth[i] = e, d  # used once: inline
            else:
                v = f"{self.tag}{stage}_{i}"
                lines.append(f"{v} = {e}")
                names[i] = v
        return lines, [names[o.index] for o in self.outputs]  # outputs are never inlined (uses ≥ 2)

    def context_function(self, name: str, nu: int) -> list[str]:
        """``name(TS, US)``: the frontier values at every (t, u) pair, a list of tuples."""
        nodes = self.graph.nodes
        names: dict[int, str] = {}
        lines = [f"def {name}(TS, US):", "    out = []", "    app = out.append",
                 "    for t, uu in zip(TS, US):"]
        if nu:
            lines.append(f"        {', '.join(f'u{j}' for j in range(nu))}, = uu")
        for i in self.need:
            if self.kind[i] != "ctx":
                continue
            n = nodes[i]
            if n.op == "in":
                names[i] = n.value
            else:
                for a in n.args:
                    if a.op == "const":
                        names[a.index] = literal(a.value)
                names[i] = f"w{i}"
                lines.append(f"        w{i} = {self._expr(n, names)}")
        vals = ", ".join(names[i] for i in self.frontier)
        lines.append(f"        app(({vals}{',' if len(self.frontier) == 1 else ''}))")
        lines.append("    return out")
        return lines


def _indent(lines: list[str], n: int) -> list[str]:
    return [" " * n + ln for ln in lines]


def _source(model: Model, ef: _Emitter, eg: _Emitter, gain: bool, name: str) -> list[str]:
    nx, ny = model.nx, model.ny
    ps = ", ".join(f"p{j}" for j in range(len(model.parameters)))
    S = [f"s{i}" for i in range(nx)]
    L = [f"def {name}(THS, X0S, KS, Z, CG, C1, CM, C4, n, dt):", "    h2 = 0.5 * dt", "    h6 = dt / 6.0",
         "    result = []", "    for TH, X0, KF in zip(THS, X0S, KS):"]
    if ps:
        L.append(f"        {ps}, = TH")
    L += _indent(ef.preamble() + eg.preamble(), 8)
    L.append(f"        {', '.join(S)}, = X0")
    if gain:
        L.append(f"        {', '.join(f'k{i}_{j}' for i in range(nx) for j in range(ny))}, = KF")
    L += ["        Y = []", "        app = Y.extend  # flat: one row is N·ny floats"]

    def g_block(source: str) -> tuple[list[str], list[str]]:
        lines = eg.context_unpack("g", source)
        body, outs = eg.body(S, "g", "g")
        return lines + body + [f"app(({', '.join(outs)}{',' if ny == 1 else ''}))"], outs

    gl, youts = g_block("cg_")
    loop = list(gl)
    if gain:
        loop.append(f"{', '.join(f'z{j}' for j in range(ny))}, = zk_")
        loop += [f"e{j} = z{j} - {youts[j]}" for j in range(ny)]
        for i in range(nx):
            terms = " + ".join(f"k{i}_{j} * e{j}" for j in range(ny))
            loop.append(f"s{i} = s{i} + ({terms})")
    stage_in = {"1": S, "2": [f"xa{i}" for i in range(nx)], "3": [f"xb{i}" for i in range(nx)],
                "4": [f"xc{i}" for i in range(nx)]}
    ctx_of = {"1": "1", "2": "m", "3": "m", "4": "4"}
    src_of = {"1": "c1_", "m": "cm_", "4": "c4_"}  # loop variables: the trailing _ keeps them apart
    d: dict[str, list[str]] = {}
    for s in "1234":
        c = ctx_of[s]
        if s != "3":
            loop += ef.context_unpack(c, src_of[c])
        body, outs = ef.body(stage_in[s], c, s)
        loop += body
        d[s] = outs
        nxt = {"1": ("xa", "h2"), "2": ("xb", "h2"), "3": ("xc", "dt")}.get(s)
        if nxt:
            loop += [f"{nxt[0]}{i} = s{i} + {nxt[1]} * {d[s][i]}" for i in range(nx)]
    loop += [f"s{i} = s{i} + h6 * ({d['1'][i]} + 2.0 * ({d['2'][i]} + {d['3'][i]}) + {d['4'][i]})" for i in range(nx)]
    L.append(f"        for cg_, c1_, cm_, c4_{', zk_' if gain else ''} in zip(CG, C1, CM, C4{', Z' if gain else ''}):")
    L += _indent(loop, 12)  # C1, CM, C4 have n - 1 entries: the last sample gets only the observation below
    last, _ = g_block("CG[n - 1]")
    L += _indent(last, 8)
    L += ["        result.append(Y)", "    return result"]
    return L


def namespace(source: str) -> dict[str, Any]:
    """Compile generated kernel source; its functions by name (also run by the worker process)."""
    ns: dict[str, Any] = {"_math": math, "_pow": SCALAR["**"], "_clip": SCALAR["clip"], "_nan": math.nan,
                          "_inf": math.inf}
    exec(compile(source, "<kernel>", "exec"), ns)
    return ns


class Kernel:
    """The generated filter pass of one model (see the module docstring)."""

    def __init__(self, model: Model) -> None:
        gf, gg = Graph(), Graph()
        args = []
        for gr in (gf, gg):
            args.append((gr.input("t", T), gr.inputs("x", model.nx, X), gr.inputs("u", model.nu, U),
                         gr.inputs("p", len(model.parameters), P)))
        if model.linear is not None:  # matrix products do not trace: build the sums from the named entries
            fout = trace_linear(model.linear, gf, *args[0][1:], "f")
            gout = trace_linear(model.linear, gg, *args[1][1:], "g")
        else:
            fout = trace(model.f, gf, *args[0], model.nx)
            gout = trace(model.g, gg, *args[1], model.ny)
        self.model = model
        ef, eg = _Emitter("f", gf, fout), _Emitter("g", gg, gout)
        lines = []
        for fn in (_source(model, ef, eg, True, "run_gain"), _source(model, ef, eg, False, "run_open"),
                   ef.context_function("ctx_f", model.nu), eg.context_function("ctx_g", model.nu)):
            used = sorted(f for f in FUNCS if any(f"{f}(" in ln for ln in fn))
            lines += fn[:1] + [f"    {f} = _math.{f}" for f in used] + fn[1:]  # local names: faster than globals
        self.source = "\n".join(lines) + "\n"
        hit = _COMPILED.get(self.source)  # the same model loaded again (a case file read twice): same code
        if hit is None:
            if len(_COMPILED) > 32:
                _COMPILED.clear()
            hit = _COMPILED[self.source] = (next(_TOKENS), namespace(self.source))
        self.token, ns = hit
        self._ns = ns
        self._gain, self._open, self._ctx_f, self._ctx_g = ns["run_gain"], ns["run_open"], ns["ctx_f"], ns["ctx_g"]
        self.verified: bool | None = None  # set by the first use (toolkit.estimation.simulate)
        self._ctx_cache: dict[tuple[int, int, int], tuple[np.ndarray, np.ndarray, np.ndarray | None, int, tuple]] = {}
        self._z_cache: dict[int, tuple[np.ndarray, int, list]] = {}

    def filter_outputs(self, time: np.ndarray, u: np.ndarray, z: np.ndarray | None, x0: np.ndarray,
                       theta: np.ndarray, gain: np.ndarray | None, um: np.ndarray | None = None) -> np.ndarray | None:
        """Outputs (B, N, ny) of the filter pass (open loop when ``gain`` is None or zero), mid-step inputs ``um``
        (N − 1, nu; None: the linear rule, ``toolkit.estimation.input_rule``); None when a float
        operation fails (division by zero, math domain, overflow): the caller then runs the numpy path,
        which returns inf/nan as before."""
        n = time.size
        dt = float((time[-1] - time[0]) / (n - 1))
        b = theta.shape[0]
        try:
            ctoken, (CG, C1, CM, C4) = self._contexts(time, u, dt, um)
        except _FLOAT_ERRORS:
            return None
        X0 = np.broadcast_to(x0, (b, self.model.nx)).tolist()
        TH = theta.tolist()
        if gain is not None and np.any(gain):
            assert z is not None
            ztoken, Z = self._measured(z)
            KS, func = gain.reshape(b, -1).tolist(), "run_gain"
        else:
            ztoken, Z, KS, func = 0, None, [()] * b, "run_open"
        run = self._gain if func == "run_gain" else self._open
        data = (Z, CG, C1, CM, C4, n, dt)

        def rows(lo: int, hi: int) -> tuple[list, list, list]:
            return TH[lo:hi], X0[lo:hi], KS[lo:hi]

        remote = Remote(self.token, self.source, namespace, func, (ctoken, ztoken, n, dt), data, rows, self._ns)
        out = split_rows(lambda lo, hi: run(*rows(lo, hi), *data), b, n * self.model.ny, _FLOAT_ERRORS, remote)
        return None if out is None else out.reshape(b, n, self.model.ny)

    def _measured(self, z: np.ndarray) -> tuple[int, list]:
        """z as nested lists, cached per maneuver (with a token naming it for the worker process)."""
        hit = self._z_cache.get(id(z))
        if hit is not None and hit[0] is z:
            return hit[1], hit[2]
        if len(self._z_cache) > 16:
            self._z_cache.clear()
        entry = (z, next(_TOKENS), z.tolist())
        self._z_cache[id(z)] = entry
        return entry[1], entry[2]

    def _contexts(self, time: np.ndarray, u: np.ndarray, dt: float,
                  um: np.ndarray | None) -> tuple[int, tuple[list, list, list, list]]:
        """Input-only terms at every step for g and the three RK4 input points, cached per maneuver (the
        arrays of a maneuver, its ``u_mid`` too, are the same objects in every pass)."""
        key = (id(time), id(u), id(um))
        hit = self._ctx_cache.get(key)
        if hit is not None and hit[0] is time and hit[1] is u and hit[2] is um:
            return hit[3], hit[4]
        h2 = 0.5 * dt
        t = time.tolist()
        ul = u.tolist()
        t1 = t[:-1]
        mid = midpoints(u) if um is None else um
        ctx = (self._ctx_g(t, ul), self._ctx_f(t1, ul[:-1]), self._ctx_f([tk + h2 for tk in t1], mid.tolist()),
               self._ctx_f([tk + dt for tk in t1], ul[1:]))
        if len(self._ctx_cache) > 16:
            self._ctx_cache.clear()
        token = next(_TOKENS)
        self._ctx_cache[key] = (time, u, um, token, ctx)
        return token, ctx


_CACHE: dict[int, tuple[Model, Any]] = {}


def per_model(cache: dict[int, tuple[Model, Any]], model: Model, build: Callable[[Model], Any]) -> Any:
    """``build(model)`` once per model object (None when the model cannot be traced or generated)."""
    hit = cache.get(id(model))
    if hit is not None and hit[0] is model:
        return hit[1]
    try:
        k = build(model)
    except UntraceableError:
        k = None
    except (SyntaxError, RecursionError, MemoryError):  # pragma: no cover - a model too big to generate
        k = None
    if len(cache) > 32:
        cache.clear()
    cache[id(model)] = (model, k)
    return k


def kernel_for(model: Model) -> Kernel | None:
    """The compiled kernel of ``model`` (built once per model object), or None when it cannot be traced."""
    k: Kernel | None = per_model(_CACHE, model, Kernel)
    return k
