"""Batched time propagation: output-error simulation and the constant-gain filter pass.

Both integrate the state equations with 4th-order Runge-Kutta over one sample interval (Jategaonkar, Flight
Vehicle System Identification, 2nd ed., AIAA 2015, Sec. 3.3): u(k) at the first stage, the mid-step input u(k+½)
at the two middle stages, u(k+1) at the last. u(k+½) is the argument ``um`` (N − 1, nu), the maneuver's
``Maneuver.u_mid`` by its input rule (``toolkit.estimation.input_rule``); without it, the textbook code's
½(u(k) + u(k+1)). Every propagation (numpy, generated Python, numba) reads the same ``um``. Every call works
on a leading batch axis B of parameter vectors, so all perturbed-parameter runs of one Gauss-Newton step
share a single time loop. Where the model can be traced, both run as generated scalar code instead
(numba, ``toolkit.estimation.accel.jit``, or generated Python, ``toolkit.estimation.accel.kernel``; same
arithmetic, checked against the numpy loop at first use).
"""

from __future__ import annotations

import numpy as np

from toolkit.estimation.accel import jit as _jit
from toolkit.estimation.accel import kernel as _kernel
from toolkit.estimation.input_rule import midpoints
from toolkit.estimation.model import Model, freeze

VERIFY_RTOL = 1e-9  # kernel vs numpy loop on the first samples: both are IEEE double, only libm ulps differ


def mid_inputs(u: np.ndarray, um: np.ndarray | None) -> np.ndarray:
    """The mid-step inputs (N − 1, nu) of a propagation: ``um`` as given, or the linear rule's when None."""
    if um is None:
        return midpoints(u)
    if um.shape != (u.shape[0] - 1, *u.shape[1:]):
        raise ValueError(f"mid-step inputs of shape {um.shape} for inputs of shape {u.shape}")
    return um


def _compiled(model: Model, time: np.ndarray, u: np.ndarray, z: np.ndarray | None, x0: np.ndarray,
              theta: np.ndarray, gain: np.ndarray | None, um: np.ndarray | None) -> np.ndarray | None:
    """Outputs from the compiled kernel, or None (numpy path): kernels off, model not traceable, kernel not
    in agreement with the numpy loop at first use, or a float exception in this pass."""
    if not _kernel.enabled():
        return None
    k: _jit.JitKernel | _kernel.Kernel | None = _jit.jit_for(model) if _jit.wanted(time.size) else None
    if k is None:
        k = _kernel.kernel_for(model)
    if k is None:
        return None
    if k.verified is None:
        k.verified = _verify(k, model, time, u, z, x0, theta, gain, um)
        if k.verified is None:  # a float exception on the first samples: undecided, numpy for this pass
            return None
    if not k.verified:
        return None
    return k.filter_outputs(time, u, z, x0, theta, gain, um)


def _verify(k: _jit.JitKernel | _kernel.Kernel, model: Model, time: np.ndarray, u: np.ndarray, z: np.ndarray | None,
            x0: np.ndarray, theta: np.ndarray, gain: np.ndarray | None, um: np.ndarray | None) -> bool | None:
    """The kernel reproduces the numpy filter loop on the first samples (with a gain when there is data);
    None when a float operation fails there (no verdict)."""
    n = min(time.size, 4)
    umn = mid_inputs(u, um)[:n - 1]
    th = np.asarray(theta[:1], float)
    x = np.broadcast_to(x0, (theta.shape[0], model.nx))[:1]
    checks: list[np.ndarray | None] = [None]
    if z is not None:
        checks.append(gain[:1] if gain is not None and np.any(gain[:1]) else np.full((1, model.nx, model.ny), 1e-3))
    with np.errstate(all="ignore"):
        for K in checks:
            zz = z[:n] if z is not None else np.zeros((n, model.ny))
            try:
                ref = _filter_one(model, time[:n], u[:n], zz, x[0], th[0],
                                  np.zeros((model.nx, model.ny)) if K is None else K[0],
                                  float((time[n - 1] - time[0]) / (n - 1)), umn)
            except (ArithmeticError, ValueError):  # the one-row numpy loop runs on Python floats too
                return None
            got = k.filter_outputs(time[:n], u[:n], zz, x, th, K, umn)
            if got is None:
                return None
            if got.shape != (1, n, model.ny) or not np.allclose(
                    got[0], ref, rtol=VERIFY_RTOL, atol=VERIFY_RTOL * (np.max(np.abs(ref)) + 1e-300)):
                return False
    return True


def rk4_step(model: Model, t: float, x: np.ndarray, dt: float, u1: np.ndarray, u12: np.ndarray,
             u2: np.ndarray, theta: np.ndarray) -> np.ndarray:
    """One RK4 step of ẋ = f(t, x, u, θ) from x (B, nx) over dt (book Sec. 3.3, Eq. 3.31)."""
    f = model.f
    h2 = 0.5 * dt
    k1 = f(t, x, u1, theta)
    k2 = f(t + h2, x + h2 * k1, u12, theta)
    k3 = f(t + h2, x + h2 * k2, u12, theta)
    k4 = f(t + dt, x + dt * k3, u2, theta)
    return x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)


def simulate_states(model: Model, time: np.ndarray, u: np.ndarray, x0: np.ndarray,
                    theta: np.ndarray, um: np.ndarray | None = None) -> np.ndarray:
    """Open-loop states (B, N, nx) from x0 (B, nx) with parameters θ (B, np); inputs u (N, nu), mid-step inputs
    um (N − 1, nu) (module docstring; None: the linear rule)."""
    n = time.size
    dt = float((time[-1] - time[0]) / (n - 1))
    b = theta.shape[0]
    um = mid_inputs(u, um)
    if model.linear is not None:
        return _states_linear(model, u, np.broadcast_to(x0, (b, model.nx)), theta, dt, um)
    if b == 1:
        return _states_one(model, time, u, np.broadcast_to(x0, (1, model.nx))[0], theta[0], dt, um)[None]
    theta = freeze(theta)
    X = np.empty((b, n, model.nx))
    u3 = u[:, None, :]
    uavg = um[:, None, :]
    x = np.broadcast_to(x0, (b, model.nx)).astype(float)
    X[:, 0] = x
    for k in range(n - 1):
        x = rk4_step(model, time[k], x, dt, u3[k], uavg[k], u3[k + 1], theta)
        X[:, k + 1] = x
    return X


def simulate_outputs(model: Model, time: np.ndarray, u: np.ndarray, x0: np.ndarray,
                     theta: np.ndarray, um: np.ndarray | None = None) -> np.ndarray:
    """Open-loop model outputs (B, N, ny): states by RK4 (mid-step inputs ``um``, module docstring), then g over the
    whole record in one call."""
    # linear models without numba: the matrix recursion of simulate_states is faster than generated Python
    if model.linear is None or (_kernel.enabled() and _jit.wanted(time.size) and _jit.jit_for(model) is not None):
        out = _compiled(model, time, u, None, x0, np.atleast_2d(theta), None, um)
        if out is not None:
            return out
    X = simulate_states(model, time, u, x0, theta, um)
    return model.g(time[None, :], X, u[None, :, :], theta[:, None, :])


def filter_pass(model: Model, time: np.ndarray, u: np.ndarray, z: np.ndarray, x0: np.ndarray,
                theta: np.ndarray, gain: np.ndarray, um: np.ndarray | None = None) -> np.ndarray:
    """Constant-gain extended Kalman filter outputs (B, N, ny) (book Eqs. 5.45-5.47).

    y_k = g(x̃_k, u_k); x̂_k = x̃_k + K (z_k − y_k); x̃_{k+1} = RK4 from x̂_k (mid-step inputs ``um``, module
    docstring); x̃_1 = x0. ``gain`` (B, nx, ny).
    """
    out = _compiled(model, time, u, z, x0, theta, gain, um)
    if out is not None:
        return out
    n = time.size
    dt = float((time[-1] - time[0]) / (n - 1))
    b = theta.shape[0]
    um = mid_inputs(u, um)
    if b == 1:
        return _filter_one(model, time, u, z, np.broadcast_to(x0, (1, model.nx))[0], theta[0], gain[0], dt, um)[None]
    theta = freeze(theta)
    Y = np.empty((b, n, model.ny))
    u3 = u[:, None, :]
    uavg = um[:, None, :]
    x = np.broadcast_to(x0, (b, model.nx)).astype(float)
    g = model.g
    kt = np.ascontiguousarray(np.swapaxes(gain, 1, 2))  # (B, ny, nx): x̂ = x̃ + e @ Kᵀ
    for k in range(n):
        y = g(time[k], x, u3[k], theta)
        Y[:, k] = y
        if k == n - 1:
            break
        e = z[k] - y
        xh = x + np.matmul(e[:, None, :], kt)[:, 0]
        x = rk4_step(model, time[k], xh, dt, u3[k], uavg[k], u3[k + 1], theta)
    return Y


def _states_one(model: Model, time: np.ndarray, u: np.ndarray, x0: np.ndarray, theta: np.ndarray,
                dt: float, uavg: np.ndarray) -> np.ndarray:
    """simulate_states for one parameter vector: 1-D arrays, so model code runs on scalars (faster)."""
    n = time.size
    theta = freeze(theta)
    X = np.empty((n, model.nx))
    x = np.array(x0, float)
    X[0] = x
    for k in range(n - 1):
        x = rk4_step(model, time[k], x, dt, u[k], uavg[k], u[k + 1], theta)
        X[k + 1] = x
    return X


def _filter_one(model: Model, time: np.ndarray, u: np.ndarray, z: np.ndarray, x0: np.ndarray,
                theta: np.ndarray, gain: np.ndarray, dt: float, uavg: np.ndarray) -> np.ndarray:
    """filter_pass for one parameter vector (1-D arrays; same arithmetic as the batched loop)."""
    n = time.size
    theta = freeze(theta)
    Y = np.empty((n, model.ny))
    x = np.array(x0, float)
    g = model.g
    use_gain = bool(np.any(gain))
    for k in range(n):
        y = g(time[k], x, u[k], theta)
        Y[k] = y
        if k == n - 1:
            break
        xh = x + gain @ (z[k] - y) if use_gain else x
        x = rk4_step(model, time[k], xh, dt, u[k], uavg[k], u[k + 1], theta)
    return Y


def rk4_linear_maps(A: np.ndarray, dt: float) -> tuple[np.ndarray, ...]:
    """The RK4 step above, for ẋ = A x + v(t), as matrices: x⁺ = Φ x + G1 v1 + G12 v½ + G2 v2.

    Obtained by applying the RK4 formulas to identity matrices, so the linear recursion reproduces the
    step of ``rk4_step`` exactly (to rounding) with inputs v1 = v(t_k), v½ = v(t_k+½), v2 = v(t_k+1).
    """
    nx = A.shape[-1]
    eye = np.broadcast_to(np.eye(nx), A.shape)
    zero = np.zeros_like(A)
    h2 = 0.5 * dt

    def step(x: np.ndarray, v1: np.ndarray, v12: np.ndarray, v2: np.ndarray) -> np.ndarray:
        k1 = A @ x + v1
        k2 = A @ (x + h2 * k1) + v12
        k3 = A @ (x + h2 * k2) + v12
        k4 = A @ (x + dt * k3) + v2
        return x + (dt / 6.0) * (k1 + 2.0 * (k2 + k3) + k4)

    return (step(eye, zero, zero, zero), step(zero, eye, zero, zero), step(zero, zero, eye, zero),
            step(zero, zero, zero, eye))


def _states_linear(model: Model, u: np.ndarray, x0: np.ndarray, theta: np.ndarray, dt: float,
                   um: np.ndarray) -> np.ndarray:
    """simulate_states for models given by A, B, bx entries: the same RK4 step as a linear recursion."""
    A, B, _, _, bx, _ = model.linear.matrices(theta)  # (b, nx, nx), (b, nx, nu), (b, nx, 1)
    Phi, G1, G12, G2 = rk4_linear_maps(A, dt)
    v = np.einsum("bij,nj->bni", B, u) + bx[:, None, :, 0]  # (b, N, nx): B u_k + bx
    vavg = np.einsum("bij,nj->bni", B, um) + bx[:, None, :, 0]  # B u_k+½ + bx
    d = (np.einsum("bij,bnj->bni", G1, v[:, :-1]) + np.einsum("bij,bnj->bni", G12, vavg)
         + np.einsum("bij,bnj->bni", G2, v[:, 1:]))
    n = u.shape[0]
    X = np.empty((theta.shape[0], n, model.nx))
    x = np.array(x0, float)
    X[:, 0] = x
    PhiT = np.swapaxes(Phi, 1, 2)
    for k in range(n - 1):
        x = np.matmul(x[:, None, :], PhiT)[:, 0] + d[:, k]
        X[:, k + 1] = x
    return X
