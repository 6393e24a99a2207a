"""A card script's SIDX message through a log (issue 24, acceptance 4): the trainer flies the script's own
commanded elevator (the script run against the stand-in of the ArduPilot bindings, which says it is not
ArduPilot), the record carries the script's SIDX fields, the exported DataFlash log holds SIDX, and ingest finds
each pass of the maneuver by its id and cuts the record there."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from toolkit.errors import LogError
from toolkit.inputs.multistep import doublet
from toolkit.io import export_record, ingest, list_segments, parse_segment
from toolkit.io.segments import PAD_BEFORE_S
from toolkit.io.servos import servos_for
from toolkit.report.lua_script import ScriptLimits, build_card_script, write_lua
from toolkit.timehistory import TimeHistory

pytestmark = pytest.mark.jsbsim
STANDIN = Path(__file__).parent / "data" / "ardupilot_standin.lua"
MANEUVER_ID = 3
PRESSES_MS = (2000, 10000)  # two passes: the 50 % build-up, then full amplitude
HOLD_MS = 4500  # the switch is held through the input (1 s) and the free response (3 s)
RECORD_HZ = 100.0
TIME_TOL_S = 0.05  # segment edges: the script's 20 ms loop plus the log's 10 ms grid, with margin


@pytest.fixture(scope="module")
def flown(tmp_path_factory: pytest.TempPathFactory) -> tuple[Path, dict[int, tuple[float, float]], float]:
    lua = shutil.which("lua5.4")
    if lua is None:
        msg = "lua5.4 is needed (apt-get install lua5.4; .ci/run installs it)"
        if os.environ.get("SYSID_REQUIRE_SHARED") == "1":
            pytest.fail(msg)
        pytest.skip(msg)
    from toolkit.simulate import simulate, trim

    tmp = tmp_path_factory.mktemp("cardlog")
    amp = math.radians(3.0)
    design = doublet(amp, 0.01, step_s=0.5)
    sig = design.signals["de"]
    servo = servos_for("trainer").by_channel()["de"]
    cs = build_card_script(card_id="TR-03", maneuver_id=MANEUVER_ID, name="elevator_doublet", surface="elevator",
                           time=np.arange(sig.size) * design.dt, signal=sig, servo=servo, passes=(0.5, 1.0),
                           free_response_s=3.0,
                           limits=ScriptLimits(math.radians(45), math.radians(25), 0.0, 2.5, 12.0, 28.0),
                           control_mode="MANUAL", recovery_mode="FBWA", switch_rc=6)
    script = write_lua(cs, tmp / "TR-03.lua")
    out = subprocess.run([lua, str(STANDIN), str(script), "20000", ",".join(map(str, PRESSES_MS)),
                          ",".join(str(p + HOLD_MS) for p in PRESSES_MS), "-1", "0", "0"],
                         capture_output=True, text=True, check=True, timeout=60).stdout
    logs = [line.split() for line in out.splitlines() if line.startswith("LOG") and " SIDX " in line]
    t_log = np.array([float(r[1]) / 1000 for r in logs])
    fields = np.array([[float(x) for x in r[3:9]] for r in logs])  # Id Pass Step St Defl PWM
    t = np.arange(0.0, 20.0, 1.0 / RECORD_HZ)
    k = np.searchsorted(t_log, t, side="right") - 1  # zero-order hold of the script's last record
    live = (k >= 0) & (t <= t_log[np.clip(k, 0, None)] + 0.03)  # the script logs every loop while a pass runs
    held = np.where(live[:, None], fields[np.clip(k, 0, None)], 0.0)
    held[held[:, 3] > 2, :] = 0.0  # after done/abort the script is idle (state 0)
    de = np.where(held[:, 3] == 1, np.radians(held[:, 4]), 0.0)
    tp = trim("trainer", speed_mps=17.9, altitude_m=121.9)
    rec = simulate(tp, TimeHistory(t, {"de": de}, {"de": "rad"}), 20.0, seed=5, rate_hz=400,
                   record_hz=RECORD_HZ)
    names = ("sidx_id", "sidx_pass", "sidx_step", "sidx_state", "sidx_defl")
    ch = {n: np.interp(rec.time, t, held[:, j], left=0.0, right=0.0) for j, n in enumerate(names)}
    ch = {n: np.round(v) if n != "sidx_defl" else v for n, v in ch.items()}
    rec = rec.with_channels(ch, {n: "-" if n != "sidx_defl" else "deg" for n in names})
    path = export_record(rec, "dataflash", tmp / "flight.bin", aircraft="trainer")
    passes = {}
    for p in (1, 2):
        sel = fields[:, 1] == p
        passes[p] = (float(t_log[sel][0]), float(t_log[sel][-1]))
    return path, passes, amp


def test_ingest_finds_each_pass_by_its_id(flown) -> None:
    path, passes, _ = flown
    _, segs = list_segments(path)
    scripted = [g for g in segs if g.maneuver_id]
    assert [(g.maneuver_id, g.pass_number) for g in scripted] == [(MANEUVER_ID, 1), (MANEUVER_ID, 2)]
    for g in scripted:
        a, b = passes[g.pass_number]
        assert abs(g.t0 - (a - PAD_BEFORE_S)) < TIME_TOL_S and abs(g.t1 - b) < TIME_TOL_S, (g, a, b)
        assert g.source == "card script (SIDX)" and "elevator" in g.inputs


def test_ingest_cuts_the_record_at_the_maneuver(flown) -> None:
    path, passes, amp = flown
    th = ingest(path, "trainer", segment=parse_segment(f"id:{MANEUVER_ID}/2"))
    a, b = passes[2]
    assert abs(th.time[0] - (a - PAD_BEFORE_S)) < TIME_TOL_S and abs(th.time[-1] - b) < TIME_TOL_S
    de = th["de"] - th["de"][0]
    assert abs(np.max(np.abs(de)) - amp) < 0.1 * amp  # the full-amplitude pass (the build-up is half of it)
    with pytest.raises(LogError, match="no card-script segment of maneuver id 9"):
        ingest(path, "trainer", segment=parse_segment("id:9"))
