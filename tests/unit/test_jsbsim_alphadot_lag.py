"""JSBSim's α̇ is one frame late (a simulator fact the Monte Carlo's integration rate rests on; issue 4, docs/study.md
"Longitudinal model in turbulence", item 15).

FGAuxiliary computes ``aero/alphadot-rad_sec`` = (u_a·ẇ − w_a·u̇)/(u_a² + w_a²) from the current frame's air-relative
velocities and the body accelerations of the *previous* frame (FGAccelerations runs after the aerodynamics). The
aerodynamic α̇ terms (CLα̇, Cmα̇) therefore act one integration step late. In turbulence the gusts make α̇ rough
(its frame-to-frame change has an sd of 0.015 rad/s at 1000 Hz, 7 % of α̇'s own sd); a delay Δt in the Cmα̇ term acts
like ΔCmα = Cmα̇·(c̄/2V)·ω²·Δt, and at 1000 Hz it moved the Monte Carlo's Cmα, Cmq, Cmδe by −0.4 to −0.55 σ_CRB.
"""

from __future__ import annotations

import numpy as np
import pytest

from toolkit.units import FT

# The accelerations JSBSim uses are the ones it reports (double precision): the lagged formula holds to round-off.
ROUND_OFF = 1e-12
# With the current frame's accelerations instead, the formula misses α̇ by its frame-to-frame change: > 1e-5 rad/s
# in the first frames of an elevator step through the servo (measured 1.4e-3 at 1000 Hz, lagged: 2e-17).
CURRENT_FRAME_MISS = 1e-5


@pytest.mark.jsbsim
def test_alphadot_uses_the_previous_frames_accelerations() -> None:
    pytest.importorskip("jsbsim")
    from toolkit.simulate.trim import trimmed_fdm

    fdm, _, _ = trimmed_fdm("trainer", 17.9, 100.0, rate_hz=1000.0, parameters={"fcs/servo/enabled": 1})
    fdm["fcs/elevator-ext-rad"] = np.radians(2.0)
    rows = []
    for _ in range(60):
        fdm.run()
        rows.append([fdm[p] for p in ("velocities/u-aero-fps", "velocities/w-aero-fps", "accelerations/udot-ft_sec2",
                                      "accelerations/wdot-ft_sec2", "aero/alphadot-rad_sec")])
    u, w, ud, wd, ad = (np.array(c) * (FT if i < 4 else 1.0) for i, c in enumerate(zip(*rows, strict=True)))
    uw2 = u * u + w * w
    lagged = (u[1:] * wd[:-1] - w[1:] * ud[:-1]) / uw2[1:]
    current = (u * wd - w * ud) / uw2
    assert np.max(np.abs(ad[1:] - lagged)) < ROUND_OFF * max(1.0, np.max(np.abs(ad)))
    assert np.max(np.abs(ad[1:] - current[1:])) > CURRENT_FRAME_MISS
