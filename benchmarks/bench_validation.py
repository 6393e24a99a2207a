"""Time of ``toolkit.estimation.validation.validate`` on the reference cases (in-process CPU and wall), and the
coloured-residual bounds alone, FFT form against the written-out lag loop it replaced (issue 8).

No target was set in the issue; the figures show that validation costs less than the estimation it checks.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parent.parent
CASES = ROOT / "maneuvers" / "reference"


def _timed(fn):  # (wall, cpu, value)
    t0, c0 = time.perf_counter(), time.process_time()
    v = fn()
    return time.perf_counter() - t0, time.process_time() - c0, v


def _lag_loop(S: np.ndarray, v: np.ndarray, RI: np.ndarray, L: int) -> np.ndarray:
    """The direct sum over lags (the first implementation), for the speed ratio only."""
    A = S * RI[None, :, None]
    n, _, p = A.shape
    B = np.zeros((p, p))
    for k in range(L + 1):
        Rk = v[: n - k].T @ v[k:] / (n - k)
        Y = np.einsum("ab,iap->ibp", Rk, A[: n - k])
        T = Y.reshape(-1, p).T @ A[k:].reshape(-1, p)
        B += T if k == 0 else T + T.T
    return 0.5 * (B + B.T)


def main() -> None:
    from toolkit.cases import estimate, load_case, split_case
    from toolkit.estimation.validation import validate
    from toolkit.estimation.validation.residuals import coloured_middle

    rows = [("hfb320_lon.toml", "fem", 40.0), ("hfb320_lon.toml", "oem", 40.0), ("dhc2_lat.toml", "fem-linear", None),
            ("dhc2_lat.toml", "oem", None)]
    for case, method, split in rows:
        c = load_case(CASES / case)
        if split is not None:
            c = split_case(c, split)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            _, ce, res = _timed(lambda c=c, m=method: estimate(c, m))
            wv, cv, rep = _timed(lambda c=c, r=res: validate(r, c.problem, c.validation))
        print(f"   {case:<16} {method:<11} estimate CPU {ce:5.2f} s; validate wall {wv:5.2f} s, CPU {cv:5.2f} s "
              f"({cv / ce:.2f}x the estimation); {rep.verdict()}")
    rng = np.random.default_rng(0)
    n, ny, p = 1600, 5, 22
    S, v, RI = rng.normal(size=(n, ny, p)), rng.normal(size=(n, ny)), np.ones(ny)
    _, cf, Bf = _timed(lambda: coloured_middle(S, v, RI, max_lag=n - 1))
    _, cl, Bl = _timed(lambda: _lag_loop(S, v, RI, n - 1))
    err = float(np.max(np.abs(Bf - Bl)) / np.max(np.abs(Bl)))
    print(f"   coloured middle matrix, N {n}, ny {ny}, p {p}, all lags: FFT CPU {cf:.3f} s, lag loop {cl:.2f} s "
          f"-> {cl / cf:.0f}x; max relative difference {err:.1e}")


if __name__ == "__main__":
    main()
