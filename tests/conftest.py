"""Shared test helpers.

``shared_file(rel)`` finds a reference file under the shared data root (``$SYSID_DATA`` or
``../shared/data`` beside the project). When it is missing the test is skipped with a reason naming the
file — except under ``SYSID_REQUIRE_SHARED=1`` (set by ``.ci/run``), where a missing reference file fails
the run.

``model_sde(model, time, u, x0, theta, F, rng, sub)`` makes a state history with the model's own equations and
white process noise: RK4 substeps with the filter's input rule (linear between samples) plus the Wiener increments
√h·F·n per substep (additive noise: exact in the noise to the order of the drift). Returns the outputs (N, ny).
"""

from __future__ import annotations

import os
from collections.abc import Callable
from pathlib import Path

import numpy as np
import pytest

from toolkit.paths import shared_data_root

ROOT = Path(__file__).resolve().parent.parent


def require_shared(rel: str) -> Path:
    path = shared_data_root() / rel
    if not path.is_file():
        msg = f"reference file {path} is missing (set SYSID_DATA to the shared data folder)"
        if os.environ.get("SYSID_REQUIRE_SHARED") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    return path


@pytest.fixture
def shared_file() -> Callable[[str], Path]:
    return require_shared


@pytest.fixture
def project_root() -> Path:
    return ROOT


def _model_sde(model, time: np.ndarray, u: np.ndarray, x0: np.ndarray, theta: np.ndarray, F: np.ndarray,
               rng: np.random.Generator, sub: int = 10) -> np.ndarray:
    n = time.size
    h = float(time[1] - time[0]) / sub
    x, th = np.asarray(x0, float)[None].copy(), np.asarray(theta, float)[None]
    y = np.empty((n, model.ny))
    for k in range(n):
        y[k] = model.g(time[k], x, u[None, k], th)[0]
        if k == n - 1:
            break
        du = u[k + 1] - u[k]
        for j in range(sub):
            ua, ub, uc = ((u[k] + du * (j + f) / sub)[None] for f in (0.0, 0.5, 1.0))
            k1 = model.f(0.0, x, ua, th)
            k2 = model.f(0.0, x + 0.5 * h * k1, ub, th)
            k3 = model.f(0.0, x + 0.5 * h * k2, ub, th)
            k4 = model.f(0.0, x + h * k3, uc, th)
            x = x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4) + np.sqrt(h) * F * rng.standard_normal(model.nx)
    return y


@pytest.fixture
def model_sde() -> Callable[..., np.ndarray]:
    return _model_sde
