"""Filter error for linear models with analytic sensitivities (book Sec. 5.2-5.4; ``ml_fem_lin2``).

ẋ = A x + B u + bx + F w, y = C x + D u + by, all matrices affine in θ (``toolkit.estimation.linear``).
Discretisation: exact for inputs linear between samples (first-order hold; Franklin, Powell & Workman,
Digital Control of Dynamic Systems, 3rd ed., Sec. 6.3.2), which is what the RK4 rule of the nonlinear code
integrates, via the matrix exponential of [[A, B̃, 0], [0, 0, I/Δt], [0, 0, 0]]·Δt with B̃ = [B, bx]. With a
maneuver's ``input_rule = "cubic"`` (``toolkit.estimation.input_rule``) the input over a step is the parabola through
u_k, the rule's mid-step input u_k+½ and u_k+1, u(τΔt) = u_k + (Δu_k + 4c_k) τ − 4c_k τ² with c_k = u_k+½ − ½(u_k +
u_k+1), again exact, by one more block row of the exponential (the τ² term); the linear rule (c = 0) keeps the
first-order hold's three blocks, so its numbers do not change.
Sensitivities: ∂Φ/∂θ, ∂Γ/∂θ by the Fréchet derivative of that exponential; ∂P/∂θ from the Lyapunov
equation obtained by differentiating the Riccati equation,
    Ā ∂P + ∂P Āᵀ = −(∂A P + P ∂Aᵀ − P ∂W P + ∂(FFᵀ)),   Ā = A − P W,  W = Cᵀ R⁻¹ C / Δt,
then ∂K = ∂P Cᵀ R⁻¹ + P ∂Cᵀ R⁻¹ (differentiated Eq. 5.48), and the state/output sensitivity recursions of the
filter (differentiated Eqs. 5.5-5.7). No finite-difference step. The iteration (R schedule, F compensation,
diag(KC) ≤ 1, halving) is the one of the nonlinear filter error.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from toolkit.errors import InputError
from toolkit.estimation import stats
from toolkit.estimation.accel.blas import single_threaded_blas
from toolkit.estimation.fem_options import FEMOptions
from toolkit.estimation.fem_relaxation import Evaluation, FilterError, constrain_kc, run_filter_error
from toolkit.estimation.input_rule import LINEAR
from toolkit.estimation.problem import Problem
from toolkit.estimation.result import EstimationResult
from toolkit.estimation.riccati import riccati_p


def _scipy_linalg() -> Any:
    import scipy.linalg  # lazy: keeps the start-up of the nonlinear methods free of scipy

    return scipy.linalg


def _foh_block(A: np.ndarray, Bt: np.ndarray, dt: float, order: int = 1) -> np.ndarray:
    """The block matrix whose exponential gives Φ and the input maps of a polynomial input of ``order`` (1: the
    first-order hold; 2: a parabola over the step) in normalised time τ = t/Δt."""
    nx, nb = Bt.shape
    n = nx + (order + 1) * nb
    Mb = np.zeros((n, n))
    Mb[:nx, :nx] = A * dt
    Mb[:nx, nx:nx + nb] = Bt * dt
    for j in range(order):
        Mb[nx + j * nb:nx + (j + 1) * nb, nx + (j + 1) * nb:nx + (j + 2) * nb] = np.eye(nb)
    return Mb


def _input_terms(u: np.ndarray, u_mid: np.ndarray, quadratic: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray | None]:
    """ũ_k = [u_k, 1] (N, nu + 1), the τ coefficient w_k = Δũ_k + 4c_k and the τ² one (as the exponential's
    τ²/2 block) q_k = −8c_k (None for the first-order hold), the last row zero (no step after the last sample)."""
    n = u.shape[0]
    ut = np.hstack([u, np.ones((n, 1))])
    w = np.vstack([ut[1:] - ut[:-1], np.zeros((1, ut.shape[1]))])
    if not quadratic:
        return ut, w, None
    c = np.zeros_like(ut)
    c[:-1, :-1] = u_mid - 0.5 * (u[:-1] + u[1:])
    return ut, w + 4.0 * c, -8.0 * c


class LinearFilterError(FilterError):
    """Cost and analytic Gauss-Newton system for linear models."""

    def __init__(self, problem: Problem, opt: FEMOptions) -> None:
        super().__init__(problem, opt)
        if problem.model.linear is None:
            raise InputError(f"model '{problem.model.name}' is not linear: the linear filter error needs a model "
                             "given by A, B, C, D entries (use method 'fem')")
        self.sys = problem.model.linear

    # ------------------------------------------------------------------ one maneuver
    def _matrices(self, values: np.ndarray, k: int) -> dict:
        theta, F, x0 = self.p.split(values[None], k)
        assert F is not None  # FilterError.__init__ refused a problem without process noise
        A, B, C, D, bx, by = (m[0] for m in self.sys.matrices(theta))
        m = self.p.maneuvers[k]
        Bt = np.hstack([B, bx])
        quadratic = m.input_rule != LINEAR
        Mb = _foh_block(A, Bt, m.dt, 2 if quadratic else 1)
        E = _scipy_linalg().expm(Mb)
        nx, nb = Bt.shape
        ut, w, q = _input_terms(m.u, m.u_mid, quadratic)
        return dict(A=A, C=C, D=D, by=by[:, 0], F=F[0], x0=x0[0], Mb=Mb, Phi=E[:nx, :nx],
                    G0=E[:nx, nx:nx + nb], G1=E[:nx, nx + nb:nx + 2 * nb], G2=E[:nx, nx + 2 * nb:], ut=ut, w=w, q=q,
                    Bt=Bt)

    def _pass(self, mt: dict, K: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """Nominal filter: predicted x̃ (N, nx), corrected x̂, outputs y (N, ny), innovations e."""
        m = self.p.maneuvers[k]
        ut = mt["ut"]
        drive = ut @ mt["G0"].T + mt["w"] @ mt["G1"].T  # (N, nx)
        if mt["q"] is not None:
            drive += mt["q"] @ mt["G2"].T
        yu = m.u @ mt["D"].T + mt["by"]  # (N, ny)
        C, Phi = mt["C"], mt["Phi"]
        n = m.n
        xt = np.empty((n, C.shape[1]))
        xh = np.empty_like(xt)
        x = mt["x0"].copy()
        AdT = (Phi @ (np.eye(C.shape[1]) - K @ C)).T
        PKT = (Phi @ K).T
        ez = (m.z - yu) @ PKT  # Φ K (z − D u − by)
        for i in range(n):
            xt[i] = x
            x = x @ AdT + ez[i] + drive[i]
        y = xt @ C.T + yu
        e = m.z - y
        xh[:] = xt + e @ K.T
        return xt, xh, y, e

    def gains(self, rows: np.ndarray, RI: np.ndarray, k: int) -> tuple[np.ndarray, np.ndarray]:
        K, C = [], []
        for r in np.atleast_2d(rows):
            mt = self._matrices(r, k)
            P = riccati_p(mt["A"][None], mt["C"][None], mt["F"][None], RI, self.p.maneuvers[k].dt,
                          self.opt.riccati)[0]
            K.append(P @ mt["C"].T * RI[None, :])
            C.append(mt["C"])
        return np.array(K), np.array(C)

    def evaluate(self, values: np.ndarray, RI: np.ndarray | None) -> Evaluation:
        Ys, Es, Ks, Cs = [], [], [], []
        for k in range(len(self.p.maneuvers)):
            mt = self._matrices(values, k)
            if RI is None:
                K = np.zeros((self.p.model.nx, self.p.model.ny))
            else:
                K = self.gains(values[None], RI, k)[0][0]
            _, _, y, e = self._pass(mt, K, k)
            Ys.append(y)
            Es.append(e)
            Ks.append(K)
            Cs.append(mt["C"])
        R = stats.residual_covariance(Es)
        return Evaluation(stats.cost_det(R), R, Ys, Es, Ks, Cs)

    # ------------------------------------------------------------------ analytic sensitivities
    def _directions(self, k: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Unit directions of the free entries in θ_sys (p, np), F (p, nx), x0 (p, nx) for maneuver k."""
        idx = self.p.free_index
        model = self.p.model
        Ds = (self.p.sys_index[k][None, :] == idx[:, None]).astype(float)
        nidx = self.p.noise_index
        DF = (nidx[None, :] == idx[:, None]).astype(float) if nidx is not None else np.zeros((idx.size, model.nx))
        Dx = (self.p.x0_index[k][None, :] == idx[:, None]).astype(float)
        return Ds, DF, Dx

    def sensitivities(self, values: np.ndarray, ev: Evaluation, RI: np.ndarray, k: int):
        """Innovation-output sensitivities (N, ny, p) and ∂diag(KC)/∂θ (nx, p) for maneuver k."""
        mt = self._matrices(values, k)
        m = self.p.maneuvers[k]
        K, C, A, Phi = ev.K[k], mt["C"], mt["A"], mt["Phi"]
        nx = A.shape[0]
        Ds, DF, Dx = self._directions(k)
        s = self.sys

        def dmat(aff) -> np.ndarray:
            return np.einsum("pj,jab->pab", Ds, aff.basis)

        dA, dB, dC, dD, dbx, dby = (dmat(getattr(s, n)) for n in ("A", "B", "C", "D", "bx", "by"))
        F = mt["F"]
        dQ = np.einsum("pi,ij->pij", 2.0 * F[None, :] * DF, np.eye(nx))
        # ∂P by Lyapunov equations
        P = riccati_p(A[None], C[None], F[None], RI, m.dt, self.opt.riccati)[0]
        W = C.T @ (RI[:, None] * C) / m.dt
        Abar = A - P @ W
        dW = (np.swapaxes(dC, 1, 2) @ (RI[:, None] * C) + (C.T * RI[None, :]) @ dC) / m.dt
        Om = dA @ P + P @ np.swapaxes(dA, 1, 2) - P @ dW @ P + dQ
        dP = np.array([_scipy_linalg().solve_continuous_lyapunov(Abar, -o) for o in Om])
        dK = (dP @ C.T + P @ np.swapaxes(dC, 1, 2)) * RI[None, None, :]
        grad_kc = (np.einsum("pij,ji->pi", dK, C) + np.einsum("ij,pji->pi", K, dC)).T
        # ∂Φ, ∂Γ0, ∂Γ1 by the Fréchet derivative of the block exponential
        nb = mt["Bt"].shape[1]
        dBt = np.concatenate([dB, dbx], axis=2)
        frechet = []
        for j in range(Ds.shape[0]):
            dMb = np.zeros_like(mt["Mb"])
            dMb[:nx, :nx] = dA[j] * m.dt
            dMb[:nx, nx:nx + nb] = dBt[j] * m.dt
            frechet.append(_scipy_linalg().expm_frechet(mt["Mb"], dMb, compute_expm=False))
        dE = np.array(frechet)
        dPhi, dG0, dG1 = dE[:, :nx, :nx], dE[:, :nx, nx:nx + nb], dE[:, :nx, nx + nb:nx + 2 * nb]
        xt, xh, _, e = self._pass(mt, K, k)
        ut = mt["ut"]
        # terms known before the recursion: (p, N, ·)
        pre_y = (np.einsum("pab,nb->pna", dC, xt) + np.einsum("pab,nb->pna", dD, m.u) + dby[:, None, :, 0])
        pre_x = (np.einsum("pab,nb->pna", dPhi, xh) + np.einsum("pab,nb->pna", dG0, ut)
                 + np.einsum("pab,nb->pna", dG1, mt["w"]))
        if mt["q"] is not None:
            pre_x += np.einsum("pab,nb->pna", dE[:, :nx, nx + 2 * nb:], mt["q"])
        pre_k = np.einsum("pab,nb->pna", dK, e)
        # dx̃_{k+1} = Φ (dx̃ + ∂K e − K dy) + pre_x,  dy = pre_y + C dx̃
        AdT = (Phi @ (np.eye(nx) - K @ C)).T
        drive = (pre_k - pre_y @ K.T) @ Phi.T + pre_x  # (p, N, nx)
        dxt = np.empty((Ds.shape[0], m.n, nx))
        d = Dx.copy()
        for i in range(m.n):
            dxt[:, i] = d
            d = d @ AdT + drive[:, i]
        dy = pre_y + dxt @ C.T  # (p, N, ny)
        return np.moveaxis(dy, 0, -1), grad_kc

    def gauss_newton(self, values: np.ndarray, ev: Evaluation, RI: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        S, grads, kc0 = [], [], []
        for k in range(len(self.p.maneuvers)):
            s, g = self.sensitivities(values, ev, RI, k)
            S.append(s)
            grads.append(g)
            kc0.append(np.einsum("ij,ji->i", ev.K[k], ev.C[k]))
        ne = stats.normal_equations(S, ev.E, RI, self.prior, values[self.p.free_index])
        idx = self.p.free_index
        delta, _ = stats.bounded_step(ne.M, ne.G, self.p.free_names, values[idx], self.p.lower[idx],
                                      self.p.upper[idx])
        if self.opt.constrain_kc:
            delta = constrain_kc(delta, ne.M, np.concatenate(kc0), np.concatenate(grads, axis=0))
        return delta, ne.M


def filter_error_linear(problem: Problem, options: FEMOptions | None = None,
                        progress: Callable[[int, float], None] | None = None) -> EstimationResult:
    """Filter error for linear models with analytic sensitivities and Lyapunov-equation gain gradients."""
    opt = options or FEMOptions()
    _scipy_linalg()  # load scipy (and its BLAS) before limiting the BLAS threads
    # a diverging trial step gives inf/nan, which the iteration detects and halves: numpy's warnings about it are noise
    with single_threaded_blas(), np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        return run_filter_error(problem, opt, LinearFilterError(problem, opt), "fem-linear", progress)
