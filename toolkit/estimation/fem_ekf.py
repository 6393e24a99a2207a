"""Filter error with a time-varying extended Kalman filter: the exact likelihood along the trajectory.

``fem_exact`` evaluates the exact Gaussian likelihood with the *steady-state* gain of the model linearised at the
first sample (the textbook's constant-gain filter, book Sec. 5.5). When the record leaves that point far behind —
an 18 s record of a small aircraft in moderate turbulence swings its airspeed by ±20 % and its pitch attitude by
10° through the phugoid — the constant gain is no longer the filter of the model, its innovations are neither white
nor of covariance B, and the filter is not the best one: on data made by the trainer's ``lon_gust`` model itself
(40 flights, 18 s, moderate turbulence) the constant gain's Cmq scattered 1.41 times its Cramér-Rao bound (1.11
with the gusts halved), this filter's 0.79 — the scatter itself 43 % smaller (1.16 % → 0.67 % of the truth; Cmδe
0.70 → 0.55 %) at about the same bound (docs/notes/2026-12-study.md, "Longitudinal model in turbulence", item 17).
It costs 3-4 times the constant-gain pass (a covariance step per sample and parameter row).

Here the filter is the extended Kalman filter of the same model (Jazwinski, *Stochastic Processes and Filtering
Theory*, Academic Press, 1970, Sec. 8.3; Jategaonkar, *Flight Vehicle System Identification*, 2nd ed., AIAA 2015,
Sec. 7.2), run for every parameter vector:

    y_k = g(x̃_k, u_k),  C_k = ∂g/∂x at x̃_k,  B_k = C_k P_k C_kᵀ + G Gᵀ,  K_k = P_k C_kᵀ B_k⁻¹,
    x̂_k = x̃_k + K_k (z_k − y_k),  P̂_k = (I − K_k C_k) P_k (I − K_k C_k)ᵀ + K_k G Gᵀ K_kᵀ  (Joseph form),
    A_k = ∂f/∂x at x̂_k, u_k,  Φ_k = e^{A_k Δt},  P_{k+1} = Φ_k P̂_k Φ_kᵀ + Qd_k,  x̃_{k+1} = RK4 from x̂_k,

with P_1 the steady-state a-priori covariance at the first sample (the constant-gain filter's, so both filters agree
at the start; ``steady_covariance`` solves its DARE for all rows at once by doubling) and the negative
log-likelihood L = ½ Σ_k (e_kᵀ B_k⁻¹ e_k + ln det B_k). The scoring, bounds, iteration and Cramér-Rao bounds are
those of ``fem_exact`` with B_k per sample:

    ∇_j = Σ_k e_kᵀ B_k⁻¹ ∂e_k/∂θ_j + ½ Σ_k tr(B_k⁻¹ ∂B_k/∂θ_j (I − B_k⁻¹ e_k e_kᵀ)),
    M_ij = Σ_k ∂e_kᵀ/∂θ_i B_k⁻¹ ∂e_k/∂θ_j + ½ Σ_k tr(B_k⁻¹ ∂B_k/∂θ_i B_k⁻¹ ∂B_k/∂θ_j).

The Jacobians C_k, A_k are the traced model's analytic ones (``accel.derivative``: the chain rule on the model's
expression graph, the same nodes on the numpy and the numba path); a model that cannot be traced keeps central
differences with the linearisation step (``riccati.linearise``'s rule) at every sample. Φ_k is the square of the
4th-order Taylor polynomial of e^{A_k Δt/2}, Qd_k = ∫ e^{Aτ} Q e^{Aᵀτ} dτ by Simpson's rule over the step with those
half-step factors (positive semi-definite by construction, ``_transition``); both are exact to O((‖A‖Δt)⁴) relative
or better. A row whose filter fails (no steady state at the start, a singular or non-finite B_k) gets NaN
innovations: ``fem_exact`` takes such a trial point as a cost increase and
such a difference backwards; an indefinite B_k of the evaluated point makes its likelihood infinite (Cholesky).
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from toolkit.estimation import riccati_batch
from toolkit.estimation.accel import derivative as _derivative
from toolkit.estimation.accel import jit as _jit
from toolkit.estimation.accel import kernel as _kernel
from toolkit.estimation.fem_exact import ExactFilterError
from toolkit.estimation.model import Model, freeze
from toolkit.estimation.problem import Maneuver
from toolkit.estimation.riccati import linearise
from toolkit.estimation.simulate import mid_inputs, rk4_step


def _stack(x: np.ndarray, dx: float) -> np.ndarray:
    """x (B, nx) -> (B, 2 nx + 1, nx): x + dx e_i, x − dx e_i, x."""
    nx = x.shape[1]
    eye = np.eye(nx) * dx
    return np.concatenate([x[:, None, :] + eye, x[:, None, :] - eye, x[:, None, :]], axis=1)


steady_covariance = riccati_batch.steady_covariance  # the EKF's P_1: the constant-gain filter's, by doubling


def _central(func: Callable[..., np.ndarray], t: float, x: np.ndarray, uk: np.ndarray, th3: np.ndarray,
             dx: float) -> tuple[np.ndarray, np.ndarray]:
    """func (B, n) and its state Jacobian (B, n, nx) by central differences at x ± dx e_i (one batched call)."""
    nx = x.shape[1]
    d = func(t, _stack(x, dx), uk, th3)  # (B, 2nx+1, n)
    return d[:, -1], np.swapaxes((d[:, :nx] - d[:, nx:2 * nx]) / (2 * dx), 1, 2)


def _taylor4(Ad: np.ndarray) -> np.ndarray:
    """I + M + M²/2 + M³/6 + M⁴/24 for M (B, n, n): e^M to 4th order (what RK4 does to ẋ = A x), as
    (M² (I/2 + M/6 + M²/24) + I) + M (Paterson & Stockmeyer 1973: two matrix products, Horner's nesting three)."""
    eye = np.eye(Ad.shape[-1])
    M2 = Ad @ Ad
    return M2 @ ((0.5 * eye + Ad / 6.0) + M2 / 24.0) + eye + Ad


def _transition(A: np.ndarray, FF: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Φ = e^{AΔt} and Qd = ∫0^Δt e^{Aτ} Q e^{Aᵀτ} dτ by Simpson's rule, for A (B, n, n), diag Q = FF (B, n).

    Simpson's weights are positive, so Qd is positive semi-definite by construction (a truncated Taylor series of
    the integral is not: with Q on the gust states only, its Δt² cross terms made Qd indefinite by 10⁻⁷ against
    Q Δt ≈ 10⁻², and the covariance lost its positive definiteness within 300 samples); its error is O(Δt⁵)."""
    half = _taylor4(A * (0.5 * dt))
    phi = half @ half
    Q = FF[:, :, None] * np.eye(A.shape[-1])
    mid = half @ Q @ np.swapaxes(half, 1, 2)
    end = phi @ Q @ np.swapaxes(phi, 1, 2)
    qd = (dt / 6.0) * (Q + 4.0 * mid + end)
    return phi, 0.5 * (qd + np.swapaxes(qd, 1, 2))


def ekf_pass(model: Model, time: np.ndarray, u: np.ndarray, z: np.ndarray, x0: np.ndarray, theta: np.ndarray,
             F: np.ndarray, sigma: np.ndarray, dx: float,
             um: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Outputs (B, N, ny), innovations (B, N, ny), their covariances (B, N, ny, ny) and the time-mean gain
    (B, nx, ny) of the extended Kalman filter (module docstring) for parameter rows θ (B, np), process-noise σ
    F (B, nx), measurement-noise σ (B, ny). A row whose filter fails (no steady state at the start, a singular or
    non-finite B_k) has NaN innovations. Mid-step inputs ``um`` (N − 1, nu) as ``simulate.filter_pass``."""
    n, nx, ny = time.size, model.nx, model.ny
    dt = float((time[-1] - time[0]) / (n - 1))
    nb = theta.shape[0]
    x = np.array(np.broadcast_to(x0, (nb, nx)), float)
    A0, C0 = linearise(model, x, u[0], theta, float(time[0]), dx)
    P = steady_covariance(A0, C0, F, sigma, dt)
    bad = ~np.all(np.isfinite(P), axis=(1, 2))
    P[bad] = np.eye(nx)
    R = sigma**2  # (B, ny)
    FF = F * F
    um = mid_inputs(u, um)
    jk = _jit.jit_for(model) if _kernel.enabled() and _jit.wanted(n) else None
    if jk is not None:  # the same loop compiled (toolkit.estimation.accel.jit_loops.ekf)
        Y, E, Bs, Ksum = jk.ekf(time, u, z, x, theta, FF, R, P, bad, dx, dt, um)
        E[bad] = np.nan
        return Y, E, Bs, Ksum / max(n - 1, 1)
    th = freeze(theta)
    th3 = theta[:, None, :]
    Y = np.empty((nb, n, ny))
    E = np.empty((nb, n, ny))
    Bs = np.empty((nb, n, ny, ny))
    Ksum = np.zeros((nb, nx, ny))
    u3 = u[:, None, :]
    uavg = um[:, None, :]
    eye_y = np.eye(ny)
    eye_x = np.eye(nx)
    jac = _derivative.numpy_jacobians(model)  # the Jacobians the numba loop compiles; None: central differences
    for k in range(n):
        t = float(time[k])
        uk = u[k][None, None, :]
        y, C = jac[1](t, x, u[k], theta) if jac is not None else _central(model.g, t, x, uk, th3, dx)
        PCt = P @ np.swapaxes(C, 1, 2)  # (B, nx, ny)
        Bk = C @ PCt + R[:, :, None] * eye_y
        Bk = 0.5 * (Bk + np.swapaxes(Bk, 1, 2))
        e = z[k][None] - y
        Y[:, k], E[:, k], Bs[:, k] = y, e, Bk
        if k == n - 1:
            break
        K = _gain(PCt, Bk, bad)
        Ksum += K
        xh = x + np.einsum("bij,bj->bi", K, e)
        IKC = eye_x - K @ C  # Joseph form: P̂ stays positive definite where P − K B Kᵀ loses it to rounding
        Ph = IKC @ P @ np.swapaxes(IKC, 1, 2) + (K * R[:, None, :]) @ np.swapaxes(K, 1, 2)
        A = jac[0](t, xh, u[k], theta)[1] if jac is not None else _central(model.f, t, xh, uk, th3, dx)[1]
        phi, qd = _transition(A, FF, dt)
        P = phi @ Ph @ np.swapaxes(phi, 1, 2) + qd
        P = 0.5 * (P + np.swapaxes(P, 1, 2))
        P[bad] = np.eye(nx)
        x = rk4_step(model, t, xh, dt, u3[k], uavg[k], u3[k + 1], th)
    E[bad] = np.nan
    return Y, E, Bs, Ksum / max(n - 1, 1)


def _gain(PCt: np.ndarray, Bk: np.ndarray, bad: np.ndarray) -> np.ndarray:
    """K = P Cᵀ B⁻¹ (B, nx, ny); a row whose B is singular or not finite is marked in ``bad`` (in place) and gets
    K = 0 and B = I from there on (its innovations are discarded)."""
    fin = np.all(np.isfinite(Bk), axis=(1, 2)) & np.all(np.isfinite(PCt), axis=(1, 2))
    bad |= ~fin
    Bk[bad] = np.eye(Bk.shape[1])
    PCt[bad] = 0.0
    try:
        return np.swapaxes(np.linalg.solve(Bk, np.swapaxes(PCt, 1, 2)), 1, 2)
    except np.linalg.LinAlgError:
        K = np.zeros_like(PCt)
        for b in range(Bk.shape[0]):
            try:
                K[b] = np.linalg.solve(Bk[b], PCt[b].T).T
            except np.linalg.LinAlgError:
                bad[b] = True
        return K


class EKFFilterError(ExactFilterError):
    """``ExactFilterError`` with the time-varying extended Kalman filter (module docstring)."""

    def filter(self, m: Maneuver, theta: np.ndarray, F: np.ndarray, x0: np.ndarray,
               sigma: np.ndarray) -> tuple[np.ndarray, ...]:
        Y, E, B, K = ekf_pass(self.p.model, m.time, m.u, m.z, x0, theta, F, sigma, self.dx, m.u_mid)
        return E, B, Y, K

    def terms(self, e: np.ndarray, B: np.ndarray, ep: np.ndarray, bp: np.ndarray,
              d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """One maneuver's share of ∇L and M with B_k per sample: B (N, ny, ny), bp (p, N, ny, ny).

        With B_k = L_k L_kᵀ (Cholesky) every term is a product of whitened quantities: T = L⁻¹ ∂e/∂v, w = L⁻¹ e and
        the symmetric G_i = L⁻¹ ∂B_i L⁻ᵀ give eᵀB⁻¹∂e = wᵀT, tr(B⁻¹∂B_i) = tr G_i, eᵀB⁻¹∂B_iB⁻¹e = wᵀG_i w and
        tr(B⁻¹∂B_i B⁻¹∂B_j) = vec G_i · vec G_j: one (p, N·ny²) product, no transposed copies (27 ms a call
        against 34-48 for ``_terms_inverse``, 21 rows, 1801 samples, 6 outputs, one thread; the same to 1.4e-14).
        B_k of an evaluated point is positive definite (its likelihood is finite: ``fem_exact._nll``'s Cholesky);
        where Cholesky fails anyway, ``_terms_inverse`` (B⁻¹ itself) gives the same sums."""
        try:
            Li = np.linalg.inv(np.linalg.cholesky(B))  # L⁻¹ (N, ny, ny)
        except np.linalg.LinAlgError:
            return self._terms_inverse(e, B, ep, bp, d)
        p = d.size
        S = (ep - e[None]) / d[:, None, None]  # ∂e_k/∂v_j (p, N, ny)
        dB = (bp - B[None]) / d[:, None, None, None]  # (p, N, ny, ny)
        G = Li @ dB @ np.swapaxes(Li, 1, 2)  # (p, N, ny, ny)
        w = np.einsum("kab,kb->ka", Li, e)
        T = np.einsum("kab,ikb->ika", Li, S).reshape(p, -1)
        grad = T @ w.reshape(-1)
        grad += 0.5 * (np.einsum("ikaa->i", G) - np.einsum("ka,ikac,kc->i", w, G, w))
        Gf = G.reshape(p, -1)
        return grad, T @ T.T + 0.5 * (Gf @ Gf.T)

    def _terms_inverse(self, e: np.ndarray, B: np.ndarray, ep: np.ndarray, bp: np.ndarray,
                       d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``terms`` by B_k⁻¹ (any invertible B_k)."""
        S = (ep - e[None]) / d[:, None, None]  # ∂e_k/∂v_j (p, N, ny)
        dB = (bp - B[None]) / d[:, None, None, None]  # (p, N, ny, ny)
        Bi = np.linalg.inv(B)  # (N, ny, ny)
        SB = np.einsum("ika,kab->ikb", S, Bi)
        M = np.einsum("ikb,jkb->ij", SB, S)
        w = np.einsum("kab,kb->ka", Bi, e)  # B_k⁻¹ e_k
        # B_k⁻¹ ∂B_k/∂v_i (p, N, ny, ny): one (ny, ny) @ (ny, p·ny) product per sample (einsum "kab,ikbc->ikac" cost
        # 0.08-0.12 s per call with 24 rows, 1801 samples, 7 outputs; this 0.013 s; the same to 2e-16)
        p_, n_, ny_ = dB.shape[0], dB.shape[1], dB.shape[2]
        BidB = np.moveaxis((Bi @ np.moveaxis(dB, 0, 2).reshape(n_, ny_, p_ * ny_)).reshape(n_, ny_, p_, ny_), 2, 0)
        grad = np.einsum("ikb,kb->i", SB, e)
        grad += 0.5 * (np.einsum("ikaa->i", BidB) - np.einsum("ka,ikab,kb->i", w, dB, w))
        # Σ_k tr(B⁻¹∂B_i B⁻¹∂B_j) as one matrix product over the flattened (k, a, b): the einsum "ikab,jkba->ij"
        # cost 0.13-0.17 s per call (24 rows, 1801 samples, 7 outputs), this 0.03 s; the same sums to 1.6e-15
        flat = BidB.reshape(BidB.shape[0], -1)
        M += 0.5 * (flat @ np.swapaxes(BidB, 2, 3).reshape(BidB.shape[0], -1).T)
        return grad, M
