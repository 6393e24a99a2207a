"""A compiled filter pass for the study's ``lon_nonlinear`` structure (numba), for the plant option
``kernel = "numba"``: the same nonlinear filter error (``toolkit.estimation.fem``, its iteration, gains and
Gauss-Newton step unchanged), with its constant-gain filter passes (``toolkit.estimation.simulate.filter_pass``:
RK4 with the textbook input rule, Kalman update y → x̂ = x̃ + K(z − y)) run by a compiled loop over the batch rows
and samples instead of numpy on small arrays.

The model equations are those of ``toolkit.study_structures.lon_nonlinear`` (point-mass longitudinal model in
stability axes, Jategaonkar 2015, Eqs. 5.86-5.89, with the α̇ term solved in closed form), written out once more
for the compiler; ``tests/unit/test_design_kernels.py`` holds them equal to the structure's own functions (the
passes agree bit for bit on the trainer). A structure whose parameters, states or inputs differ is refused.

numba is optional: ``available()`` says whether it is installed; without it the option is an InputError.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any

import numpy as np

from toolkit.errors import InputError
from toolkit.units import G0

LON_STATES = ("V", "alpha", "theta", "q")
LON_INPUTS = ("de", "thrust")
LON_OUTPUTS = ("V", "alpha", "theta", "q", "qdot", "ax", "az")  # the kernel computes all; the model picks


def available() -> bool:
    try:
        import numba  # noqa: F401
    except ImportError:
        return False
    return True


@functools.lru_cache(maxsize=1)
def _compiled() -> Callable[..., np.ndarray]:
    """The compiled batched pass (compiled once per process, on first use)."""
    import numba

    @numba.njit(cache=False)
    def coef(x: Any, u: Any, th: Any, cs: Any, out: Any) -> None:  # pragma: no cover - compiled
        # th: CD0 CDalpha CDalpha2 CL0 CLalpha CLq CLadot CLde Cm0 Cmalpha Cmq Cmadot Cmde (LON_PARAMETERS)
        sm, scy, m, cbar, rho, alpha0, g0 = cs[0], cs[1], cs[2], cs[3], cs[4], cs[5], cs[6]
        V, al, the, q = x[0], x[1], x[2], x[3]
        de, T = u[0], u[1]
        qbar = 0.5 * rho * V * V
        k = cbar / (2.0 * V)
        dal = al - alpha0
        CD = th[0] + th[1] * al + th[2] * dal * dal
        CLr = th[3] + th[4] * al + th[5] * q * k + th[7] * de
        a0 = (-sm * qbar * CLr - T * math.sin(al) / m + g0 * math.cos(al - the)) / V + q
        ald = a0 / (1.0 + sm * qbar * th[6] * k / V)
        CL = CLr + th[6] * ald * k
        qd = scy * qbar * (th[8] + th[9] * al + th[10] * q * k + th[11] * ald * k + th[12] * de)
        sa, ca = math.sin(al), math.cos(al)
        out[0] = -sm * qbar * CD + T * math.cos(al) / m + g0 * math.sin(al - the)  # V̇
        out[1] = ald
        out[2] = q
        out[3] = qd
        # outputs V, α, θ, q, q̇, ax, az
        out[4] = V
        out[5] = al
        out[6] = the
        out[7] = q
        out[8] = qd
        out[9] = sm * qbar * (CL * sa - CD * ca) + T / m
        out[10] = sm * qbar * (-CL * ca - CD * sa)

    @numba.njit(cache=False)
    def fpass(u: Any, z: Any, x0: Any, theta: Any, gain: Any, dt: float, cs: Any,
              pick: Any) -> Any:  # pragma: no cover - compiled
        nb, n, ny = theta.shape[0], u.shape[0], pick.shape[0]
        Y = np.empty((nb, n, ny))
        o = np.empty(11)
        x = np.empty(4)
        xh = np.empty(4)
        xt = np.empty(4)
        k1 = np.empty(4)
        k2 = np.empty(4)
        k3 = np.empty(4)
        um = np.empty(2)
        h2 = 0.5 * dt
        for b in range(nb):
            th = theta[b]
            for i in range(4):
                x[i] = x0[b, i]
            for kk in range(n):
                coef(x, u[kk], th, cs, o)
                for j in range(ny):
                    Y[b, kk, j] = o[4 + pick[j]]
                if kk == n - 1:
                    break
                for i in range(4):
                    s = 0.0
                    for j in range(ny):
                        s += (z[kk, j] - Y[b, kk, j]) * gain[b, i, j]
                    xh[i] = x[i] + s
                um[0] = 0.5 * (u[kk, 0] + u[kk + 1, 0])
                um[1] = 0.5 * (u[kk, 1] + u[kk + 1, 1])
                coef(xh, u[kk], th, cs, o)
                for i in range(4):
                    k1[i] = o[i]
                    xt[i] = xh[i] + h2 * o[i]
                coef(xt, um, th, cs, o)
                for i in range(4):
                    k2[i] = o[i]
                    xt[i] = xh[i] + h2 * o[i]
                coef(xt, um, th, cs, o)
                for i in range(4):
                    k3[i] = o[i]
                    xt[i] = xh[i] + dt * o[i]
                coef(xt, u[kk + 1], th, cs, o)
                for i in range(4):
                    x[i] = xh[i] + (dt / 6.0) * (k1[i] + 2.0 * (k2[i] + k3[i]) + o[i])
        return Y

    return fpass


def check_lon_model(model: Any) -> tuple[np.ndarray, np.ndarray]:
    """(constants, output pick) of a lon_nonlinear model; InputError when the kernel does not describe it."""
    from toolkit.study_structures import LON_PARAMETERS

    if (model.parameters != LON_PARAMETERS or model.states != LON_STATES or model.inputs != LON_INPUTS
            or any(n not in LON_OUTPUTS for n in model.outputs)):
        raise InputError(f"kernel 'numba' describes the lon_nonlinear structure only ({', '.join(LON_STATES)}; "
                         f"inputs {', '.join(LON_INPUTS)}); model '{model.name}' differs")
    c = model.constants
    cs = np.array([c["S"] / c["m"], c["S"] * c["cbar"] / c["Iyy"], c["m"], c["cbar"], c["rho"], c["alpha0"],
                   c.get("g", G0)])
    return cs, np.array([LON_OUTPUTS.index(n) for n in model.outputs], dtype=np.int64)


def lon_filter_pass(model: Any, u: np.ndarray, z: np.ndarray, x0: np.ndarray, theta: np.ndarray, gain: np.ndarray,
                    dt: float) -> np.ndarray:
    """``filter_pass`` of ``toolkit.estimation.simulate`` for a lon_nonlinear model, compiled: outputs (B, N, ny)."""
    cs, pick = check_lon_model(model)
    nb = theta.shape[0]
    return _compiled()(np.ascontiguousarray(u, float), np.ascontiguousarray(z, float),
                       np.ascontiguousarray(np.broadcast_to(x0, (nb, len(LON_STATES))), float),
                       np.ascontiguousarray(theta, float), np.ascontiguousarray(gain, float), float(dt), cs, pick)


def filter_error_compiled(problem: Any, options: Any = None) -> Any:
    """The nonlinear filter error (``fem_relaxation.run_filter_error``, unchanged) with compiled filter passes."""
    if not available():
        raise InputError("plant.kernel 'numba' needs the numba package (pip install numba)")
    from toolkit.estimation.accel.blas import single_threaded_blas
    from toolkit.estimation.fem_options import FEMOptions
    from toolkit.estimation.fem_relaxation import FilterError, run_filter_error

    check_lon_model(problem.model)

    class CompiledFilterError(FilterError):
        def outputs(self, rows: np.ndarray, K: list[np.ndarray]) -> list[np.ndarray]:
            out = []
            for k, m in enumerate(self.p.maneuvers):
                theta, _, x0 = self.p.split(rows, k)
                out.append(lon_filter_pass(self.p.model, m.u, m.z, x0, theta, K[k], m.dt))
            return out

    opt = options or FEMOptions()
    with single_threaded_blas():
        return run_filter_error(problem, opt, CompiledFilterError(problem, opt), "fem")
