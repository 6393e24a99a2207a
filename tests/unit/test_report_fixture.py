"""Report-test fixture (no tests here): a small real study result, a linear short-period model simulated with
sensor noise and identified by output error (Gauss-Newton, finite-difference sensitivities): real numbers.

Model (Jategaonkar 2015, Sect. 9.16, the short-period example of input_design.md §4):
α̇ = Zw·α + (1 + Zq)·q + Zde·de,  q̇ = Mw·α + Mq·q + Mde·de; outputs α, q.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from toolkit.manifest import build_manifest
from toolkit.report.content import ManeuverRecord, Mode, StudyReport, response_excursions
from toolkit.study.scoring import Fit, ValidationRecord, score
from toolkit.study.spec import load_study_spec
from toolkit.timehistory import TimeHistory
from toolkit.units import DEG, G0

ROOT = Path(__file__).resolve().parents[2]
TRUTH = {"Zw": -0.867, "Zde": -0.11, "Mw": -3.49, "Mq": -2.04, "Mde": -5.09}
NAMES = tuple(TRUTH)
DT = 0.02
NOISE = np.array([0.1 * DEG, 0.2 * DEG])  # α, q measurement noise σ (input_design.md §4)


def multistep(pattern: list[int], step_s: float, amp: float, quiet_s: float, total_s: float) -> tuple:
    t = np.arange(0.0, total_s, DT)
    u = np.zeros_like(t)
    for k, v in enumerate(pattern):
        a, b = quiet_s + k * step_s, quiet_s + (k + 1) * step_s
        u[(t >= a - 1e-9) & (t < b - 1e-9)] = v * amp
    return t, u


def simulate(theta: np.ndarray, u: np.ndarray) -> np.ndarray:
    zw, zde, mw, mq, mde = theta
    a = np.array([[zw, 1.0], [mw, mq]])
    b = np.array([zde, mde])
    # exact zero-order-hold discretisation through the augmented matrix exponential
    from scipy.linalg import expm

    m = np.zeros((3, 3))
    m[:2, :2], m[:2, 2] = a, b
    e = expm(m * DT)
    phi, gam = e[:2, :2], e[:2, 2]
    x = np.zeros(2)
    y = np.empty((u.size, 2))
    for k, uk in enumerate(u):
        y[k] = x
        x = phi @ x + gam * uk
    return y


def output_error(z: np.ndarray, u: np.ndarray, theta0: np.ndarray, iters: int = 8) -> dict:
    theta = theta0.copy()
    hist, costs = [theta.copy()], []
    for _ in range(iters + 1):
        y = simulate(theta, u)
        e = z - y
        r = np.diag(np.mean(e**2, axis=0))
        costs.append(float(np.linalg.det(r)))
        if len(costs) > iters:
            break
        sens = np.empty((u.size, 2, theta.size))
        for j in range(theta.size):
            d = 1e-6 * abs(theta[j]) or 1e-6
            tp = theta.copy()
            tp[j] += d
            sens[:, :, j] = (simulate(tp, u) - y) / d
        rinv = np.linalg.inv(r)
        info = np.einsum("kij,il,klm->jm", sens, rinv, sens)
        grad = np.einsum("kij,il,kl->j", sens, rinv, e)
        theta = theta + np.linalg.solve(info, grad)
        hist.append(theta.copy())
    cov = np.linalg.inv(info)
    std = np.sqrt(np.diag(cov))
    return {"theta": hist[-1], "std": std,
            "corr": cov / np.outer(std, std), "hist": np.array(hist[: len(costs)]), "cost": np.array(costs), "y": y}


def build_report(seed: int = 7) -> StudyReport:
    rng = np.random.default_rng(seed)
    spec = load_study_spec(ROOT / "maneuvers" / "trainer.toml")
    omega = math.sqrt(2.04 * 0.867 + 3.49)
    truth = np.array(list(TRUTH.values()))
    man_e = spec.maneuver("elevator_3211")
    man_v = spec.maneuver("elevator_doublet_check")
    dt_3211, dt_dbl = 1.6 / omega, 2.3 / omega
    t, u = multistep([1, 1, 1, -1, -1, 1, -1], dt_3211, man_e.amplitude_rad, 1.0, 12.0)
    z = simulate(truth, u) + rng.standard_normal((u.size, 2)) * NOISE
    oe = output_error(z, u, truth * 1.3)
    fit = Fit(model="longitudinal", structure="lon_nonlinear", method="oem", converged=True,
              reason="relative cost change < 1e-4", iterations=oe["hist"].shape[0] - 1, cost=float(oe["cost"][-1]),
              names=NAMES, values=oe["theta"], std=oe["std"], correlation=oe["corr"], param_history=oe["hist"],
              cost_history=oe["cost"], time=t, output_names=("alpha", "q"), output_units=("rad", "rad/s"),
              measured=z, estimated=simulate(oe["theta"], u), input_names=("de",), input_units=("rad",),
              inputs=u[:, None], segments=(("elevator_3211", 0, t.size),), settings={"tolerance": 1e-4},
              start_values=dict(zip(NAMES, truth * 1.3, strict=True)))
    prediction = {k: 1.15 * v for k, v in TRUTH.items()}
    card = score(fit, TRUTH, prediction, primary=("Mw", "Mq", "Mde"))
    tv, uv = multistep([1, -1], dt_dbl, man_v.amplitude_rad, 1.0, 8.0)
    zv = simulate(truth, uv) + rng.standard_normal((uv.size, 2)) * NOISE
    val = ValidationRecord("longitudinal", "oem", man_v.name, tv, ("alpha", "q"), ("rad", "rad/s"), zv,
                           simulate(oe["theta"], uv))
    records = []
    for m, (tt, uu, step) in ((man_e, (t, u, dt_3211)), (man_v, (tv, uv, dt_dbl))):
        y = simulate(truth, uu)
        theta_att = np.cumsum(y[:, 1]) * DT
        az = -G0 * (1 + 17.9 * (truth[0] * y[:, 0] + truth[1] * uu) / -G0)
        th = TimeHistory(tt, {"alpha": y[:, 0], "q": y[:, 1], "theta": theta_att, "az": az},
                         {"alpha": "rad", "q": "rad/s", "theta": "rad", "az": "m/s^2"})
        rule = "ω_n·Δt = 1.6 (3-2-1-1)" if m.design == "3211" else "ω_n·Δt = 2.3 (doublet)"
        records.append(ManeuverRecord(m, tt, uu, step, omega, rule, response_excursions(th), th))
    manifest = build_manifest(seeds={"master": spec.seed, "fixture": seed}, spec_sha256=spec.sha256)
    return StudyReport(spec=spec, run_id="test-run", manifest=manifest,
                       trim={"V": 17.9, "alpha": 0.05, "theta": 0.05, "de": -0.03, "throttle": 0.42},
                       modes=(Mode("short period", omega, 0.63),), maneuvers=tuple(records), fits=(fit,),
                       scorecards=(card,), validations=(val,), truth=TRUTH, prediction=prediction,
                       stage_seconds={"fixture": 0.1}, notes=("fixture: numpy short-period model",))
