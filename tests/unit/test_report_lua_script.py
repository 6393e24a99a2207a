"""The card's ArduPilot Lua script: valid Lua, and run against a stand-in of the bindings it uses
(tests/unit/data/ardupilot_standin.lua, which says plainly that it is not ArduPilot) it emits the designed PWM
sequence within one loop period, flies the passes in order, aborts on release and on a knock-it-off limit."""

from __future__ import annotations

import math
import os
import shutil
import subprocess
from pathlib import Path

import numpy as np
import pytest

from toolkit.errors import InputError
from toolkit.inputs.multistep import s3211
from toolkit.io.servos import servos_for
from toolkit.report.lua_script import ScriptLimits, build_card_script, pass_factors, write_lua

STANDIN = Path(__file__).parent / "data" / "ardupilot_standin.lua"
LUA = shutil.which("lua5.4")
LUAC = shutil.which("luac5.4")


@pytest.fixture(autouse=True)
def _lua_interpreter() -> None:
    """Lua 5.4 from the system packages; under .ci/run (SYSID_REQUIRE_SHARED=1) its absence fails the run."""
    if LUA is None or LUAC is None:
        msg = "lua5.4 and luac5.4 are needed (apt-get install lua5.4; .ci/run installs it)"
        if os.environ.get("SYSID_REQUIRE_SHARED") == "1":
            pytest.fail(msg)
        pytest.skip(msg)

LOOP_MS = 20
JITTER_MS = 3  # the stand-in's largest scheduling jitter: a step edge may come one period plus this late
LIMITS = ScriptLimits(bank_max_rad=math.radians(30), pitch_max_rad=math.radians(25), nz_min=0.0, nz_max=2.5,
                      airspeed_min_mps=12.0, airspeed_max_mps=26.0)
TRIM_US = 1480  # the stand-in's elevator output at the press (SERVO function 19)


def _card(tmp_path: Path, repeats: int = 2) -> tuple[Path, object, np.ndarray, np.ndarray]:
    design = s3211(math.radians(3.0), 0.01, step_s=0.17)
    sig = design.signals["de"]
    time = np.arange(sig.size) * design.dt
    servo = servos_for("trainer").by_channel()["de"]
    cs = build_card_script(card_id="TR-01", maneuver_id=7, name="elevator_3211", surface="elevator", time=time,
                           signal=sig, servo=servo, passes=pass_factors(repeats, True, 50.0), free_response_s=2.0,
                           limits=LIMITS, control_mode="MANUAL", recovery_mode="FBWA", switch_rc=6,
                           loop_hz=1000 / LOOP_MS, source="test")
    path = write_lua(cs, tmp_path / "TR-01.lua")
    return path, cs, time, sig


def _run(script: Path, end_ms: int, press_ms: str | int, release_ms: str | int, bank_at_ms: int = -1,
         bank_deg: float = 0, mode: int = 0) -> list[list[str]]:
    out = subprocess.run([LUA, str(STANDIN), str(script), str(end_ms), str(press_ms), str(release_ms),
                          str(bank_at_ms), str(bank_deg), str(mode)], capture_output=True, text=True, check=True,
                         timeout=60)
    return [line.split() for line in out.stdout.splitlines()]


def test_script_is_valid_lua(tmp_path: Path) -> None:
    path, *_ = _card(tmp_path)
    subprocess.run([LUAC, "-p", str(path)], check=True, capture_output=True, timeout=30)


def _check_pass(ovr: list[tuple[int, int]], press: int, factor: float, cs, time: np.ndarray,
                sig: np.ndarray) -> None:
    """Every override of the pass that starts at ``press`` equals the design (scaled by ``factor``) at that
    instant from the pass's first override, or a neighbouring step's value within one loop of an edge; every step
    is flown; after the input the surface is held at trim."""
    servo = servos_for("trainer").by_channel()["de"]
    late = (LOOP_MS + JITTER_MS) / 1000
    mine = [(t, p) for t, p in ovr if press <= t < press + cs.input_ms + cs.free_response_ms + 500]
    assert mine, f"no servo override after the press at {press} ms"
    t_start = mine[0][0]
    assert t_start <= press + LOOP_MS + JITTER_MS
    nz = np.flatnonzero(np.abs(sig) > 0)
    t_des = time[nz[0]:nz[-1] + 1] - time[nz[0]]
    pwm_des = np.round(servo.pwm(factor * sig[nz[0]:nz[-1] + 1])).astype(int) - int(servo.trim_us) + TRIM_US
    input_s = cs.input_ms / 1000
    flown = set()
    for t_ms, pwm in mine:
        tau = (t_ms - t_start) / 1000
        if tau >= input_s + late:
            assert pwm == TRIM_US, f"{tau:.3f} s after the start, in the free response, {pwm} us is not trim"
            continue
        allowed = set(pwm_des[(t_des >= tau - late) & (t_des <= tau + 1e-9)])
        if tau >= input_s - late:
            allowed.add(TRIM_US)
        assert pwm in allowed, f"at {tau:.3f} s the script sent {pwm} us, the design {sorted(allowed)}"
        flown.add(pwm)
    assert set(pwm_des) <= flown, f"steps not flown: {sorted(set(pwm_des) - flown)}"


def test_emitted_sequence_matches_the_design_within_one_loop(tmp_path: Path) -> None:
    path, cs, time, sig = _card(tmp_path)
    presses, releases = (1000, 6000), (5000, 10000)
    rows = _run(path, end_ms=11000, press_ms=",".join(map(str, presses)), release_ms=",".join(map(str, releases)))
    ovr = [(int(r[1]), int(r[3])) for r in rows if r[0] == "OVR"]
    _check_pass(ovr, presses[0], 0.5, cs, time, sig)  # the build-up at 50 %
    _check_pass(ovr, presses[1], 1.0, cs, time, sig)  # then full amplitude
    logs = [r for r in rows if r[0] == "LOG" and r[2] == "SIDX"]
    assert {r[3] for r in logs} == {"7"}  # maneuver id
    assert [r[4] for r in logs if r[6] == "4"][:1] == ["1"] and "2" in {r[4] for r in logs if r[6] == "4"}


def test_passes_in_order_with_alternate_polarity(tmp_path: Path) -> None:
    _path, cs, *_ = _card(tmp_path, repeats=2)
    assert cs.pass_factors == (0.5, 1.0, -1.0)
    # a real pwm table: the full pass about twice the build-up, the third its mirror (nonlinear calibration)
    first = max(cs.pass_pwm[1], key=abs)
    assert abs(first) > 1.8 * max(abs(x) for x in cs.pass_pwm[0])
    assert np.sign(cs.pass_pwm[2][0]) == -np.sign(cs.pass_pwm[1][0])


def test_release_during_the_input_aborts(tmp_path: Path) -> None:
    path, _cs, *_ = _card(tmp_path)
    press, release = 1000, 1300  # inside the 1.19 s 3-2-1-1
    rows = _run(path, end_ms=4000, press_ms=press, release_ms=release)
    ovr = [(int(r[1]), int(r[3]), int(r[4])) for r in rows if r[0] == "OVR"]
    late = [o for o in ovr if o[0] > release + LOOP_MS + JITTER_MS]
    assert late == [], f"overrides after the release: {late[:3]}"
    last = [o for o in ovr if o[0] >= release]
    assert last and last[-1][1] == TRIM_US and last[-1][2] <= LOOP_MS
    assert any(r[0] == "MODE" and r[2] == "5" for r in rows), "no switch to FBWA on the abort"
    assert any(r[0] == "TXT" and "ABORT" in r[3] for r in rows)
    assert any(r[0] == "LOG" and r[6] == "3" for r in rows), "abort state not logged"


def test_knock_it_off_limit_aborts_and_a_wrong_mode_does_not_start(tmp_path: Path) -> None:
    path, *_ = _card(tmp_path)
    rows = _run(path, end_ms=4000, press_ms=1000, release_ms=3500, bank_at_ms=1400, bank_deg=40)
    assert any(r[0] == "TXT" and "bank_40" in r[3] for r in rows)
    assert not [r for r in rows if r[0] == "OVR" and 1400 + 2 * LOOP_MS < int(r[1])]
    rows = _run(path, end_ms=3000, press_ms=1000, release_ms=2500, mode=5)
    assert not [r for r in rows if r[0] == "OVR"]
    assert any(r[0] == "TXT" and "not_started" in r[3] for r in rows)


def test_bad_card_settings_are_refused() -> None:
    servo = servos_for("trainer").by_channel()["de"]
    t = np.arange(10) * 0.01
    kw = dict(card_id="X", maneuver_id=1, name="m", surface="elevator", time=t, signal=np.ones(10), servo=servo,
              passes=(1.0,), free_response_s=1.0, limits=LIMITS, control_mode="MANUAL", recovery_mode="FBWA",
              switch_rc=6)
    with pytest.raises(InputError, match="maneuver id 300"):
        build_card_script(**{**kw, "maneuver_id": 300})
    with pytest.raises(InputError, match="no ArduPilot servo function for surface 'flap'"):
        build_card_script(**{**kw, "surface": "flap"})
    with pytest.raises(InputError, match="has no input"):
        build_card_script(**{**kw, "signal": np.zeros(10)})


def test_every_card_of_a_study_gets_its_script(tmp_path: Path) -> None:
    """card_scripts on a real study report: one script per maneuver card, valid Lua, ids in card order, the
    wings-level maneuvers flown in FBWA (the roll loop holds the wings while the script moves the elevator)."""
    from test_report_fixture import build_report

    from toolkit.report.lua_script import card_scripts

    rep = build_report()
    scripts = card_scripts(rep, servos_for("trainer").by_channel())
    assert list(scripts) == [f"TR-{i:02d}.lua" for i in range(1, len(rep.maneuvers) + 1)]
    for (name, cs), m in zip(scripts.items(), rep.maneuvers, strict=True):
        assert cs.maneuver_id == int(name[3:5])
        assert cs.control_mode == ("FBWA" if m.spec.other_axes == "wings_level" else rep.spec.briefing.control_mode)
        path = write_lua(cs, tmp_path / name)
        subprocess.run([LUAC, "-p", str(path)], check=True, capture_output=True, timeout=30)


def test_a_card_without_servo_calibration_has_no_script_and_says_so() -> None:
    """An aircraft whose calibration lacks a surface (or has none) gets no script for that card, and its card tells
    the pilot to fly the counts by hand instead of naming a script that does not exist."""
    from test_report_fixture import build_report

    from toolkit.report.cards import maneuver_cards
    from toolkit.report.lua_script import card_scripts

    rep = build_report()
    cal = servos_for("trainer").by_channel()
    assert card_scripts(rep, {k: v for k, v in cal.items() if k != "de"}) == {}  # the fixture's cards: elevator
    for card in maneuver_cards(rep, ()):
        assert card.script == "" and any("NO SCRIPT" in line for line in card.input_lines)
    named = maneuver_cards(rep, tuple(card_scripts(rep, cal)))
    assert all(c.script == f"{c.card_id}.lua" and "HOLD the switch" in c.input_lines[1] for c in named)
