"""A study spec for any aircraft that trims (``new-study``): cruise, maneuvers, models, briefing limits.

Every number is derived from the simulator and says where it came from (a comment beside it in the spec):

- **cruise**: given, or the middle of the level-flight envelope found by trimming a speed ladder at the altitude
  (speeds that trim with the throttle inside (0, 1) and α in the model's linear lift range), unless another speed of
  the envelope has CL(α) and Cm(α) linear over a wider α range (``cruise_speed``: a table breakpoint beside the trim
  is identified instead of the derivative);
- **models**: ``lon_nonlinear`` with the model-structure check's candidates from what the aircraft and the air add
  (``lon_candidates``: a propeller, the power effects; turbulence, the gust states), ``lat_gust`` in turbulence,
  ``lat_linear`` checked against ``lat_gust`` in calm air (``CALM_LATERAL_LINES``);
  the shipped specs' Monte Carlo (``MONTE_CARLO_RUNS``);
- **timing**: the truth's linear model at the cruise (``truth_modes``; roll subsidence from its lateral matrix):
  Δt = k/ω_n with Jategaonkar's rules (*Flight Vehicle System Identification*, 2nd ed., 2015, Sect. 2.5.2:
  doublet ω_n·Δt ≈ 2.3, Eq. 2.9; 3-2-1-1 ≈ 1.6, Eq. 2.11; ``toolkit.inputs.OMEGA_DT``);
- **amplitudes**: each maneuver is flown once in calm air from the trim and scaled until the excursions stay in
  the linear range (Δα within ``LINEAR_FRACTION`` of the α range where CL(α) stays within ``LINEAR_CL_REL`` of a line
  fitted over it) and inside the briefing limits (bank, pitch, load factor, airspeed); then it must also stand above the
  turbulence the spec flies (:func:`gust_response_rms`, the rehearsal without input): the calm-air peak of the
  maneuver's response channel (α, p, β) at least ``SIGNAL_TO_TURBULENCE`` × the gust-driven rms of that channel
  over windows of the maneuver's length. Where the linear range gives less, the amplitude is raised to that ratio
  and only the briefing limits, the surface travel and the stall margin bound it (the comment says so): an input
  that drowns in the gusts identifies nothing, a small nonlinearity biases a little (input-design guidance:
  amplitudes large for a good signal-to-noise ratio, small enough to stay linear — Jategaonkar 2015, Sect. 2.5;
  Morelli & Klein 2016, Ch. 9; neither gives a number, the ratio is chosen below);
- **briefing limits**: from the envelope (airspeed), the surface travel (probed through the FCS) and the fixed
  margins below.

No study-layer code runs here; the written text is validated by the study spec loader before it is returned.
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass, field

import numpy as np

from toolkit.errors import InputError, ToolkitError, TrimError
from toolkit.inputs import OMEGA_DT, Constraints, design_input
from toolkit.simulate.linear import truth_matrices, truth_modes
from toolkit.simulate.run import simulate
from toolkit.simulate.trim import ENGINE_STOPPED, TrimPoint, surface_map_cached, trim, trimmed_fdm
from toolkit.simulate.truth import Truth, _Evaluator, truth
from toolkit.study.propulsion import propellers
from toolkit.study.spec import validate_text
from toolkit.timehistory import TimeHistory
from toolkit.units import DEG, FT, G0, KT

DEFAULT_ALTITUDE_FT = 3000.0  # when not given: a test altitude for a light aircraft (the c172p spec's)
SPEC_LIMITS = (5.0, 150.0)  # the study spec's airspeed range [m/s] (toolkit/spec.py SCHEMA)
SPEC_CEILING_M = 6000.0  # the study spec's altitude limit
LADDER_POINTS = 24  # speeds tried between SPEC_LIMITS (geometric): envelope resolution about 16 %
ALPHA_TRIM_MAX_DEG = 12.0  # a trim above this α is not cruise (near the stall of most wings)
LINEAR_CL_REL = 0.05  # CL(α) within 5 % of its tangent: the lift is "linear" (the models are linear in α)
LINEAR_STEPS_DEG = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0)
LINEAR_SAMPLES = 9  # CL samples over trim ± Δα for the fitted line: every 0.125 Δα, finer than the tables' breakpoints
LINEAR_FRACTION = 0.7  # use 70 % of that α range: the 3-2-1-1's peak overshoots the calm-air probe's
BANK_FRACTION = 0.5  # lateral maneuvers stay within half the briefing bank limit
PITCH_FRACTION = 0.5
LOAD_MARGIN = 0.5  # load factor excursion at most half the way from 1 g to the briefing limits
SPEED_FRACTION = 0.05  # airspeed change during a maneuver at most 5 % of the cruise speed (linear model in V)
MIN_AMPLITUDE_DEG = 0.3
# Signal above turbulence: the input's calm-air peak response at least 3x the gust-driven rms of the same channel
# (3 sigma of a Gaussian gust response: 99.7 % of the turbulence's samples lie below the input's peak). Chosen; the
# handbooks ask for a "good signal-to-noise ratio" without a number (module docstring).
SIGNAL_TO_TURBULENCE = 3.0
RESPONSE_CHANNEL = {"elevator": "alpha", "aileron": "p", "rudder": "beta"}  # what each maneuver excites first
GUST_WINDOWS = 8  # windows of the maneuver's length averaged for the gust rms (about 10 % scatter of the rms)
GUST_SEED = 1  # the rehearsal's turbulence seed for sizing (any fixed seed: the rms is a property of the level)
NOMINAL = {"elevator": 2.0, "aileron": 5.0, "rudder": 5.0}  # start amplitudes [deg] (the c172p spec's 2 / 4 / 5)
TRAVEL_FRACTION = 0.3  # never more than 30 % of the surface travel
# raised above the turbulence an input may use half the travel: the other half stays for the pilot's recovery
TURBULENCE_TRAVEL_FRACTION = 0.5
# briefing margins (a rehearsal card, not an operating limitation: the flight manual's values win)
BANK_MAX_DEG = 45.0
PITCH_MAX_DEG = 20.0
LOAD_FACTOR = (0.0, 2.5)  # inside the normal category's -1.52..3.8 (14 CFR 23.337) with margin
STALL_MARGIN = 1.2  # lowest card airspeed: 1.2 x the slowest level trim (about 1.3 Vs, the trim sits above Vs)
# The cruise when none is given (cruise_speed): the middle of the envelope unless another speed between 1.3 x the
# slowest trim (the card's minimum is 1.2 x, STALL_MARGIN, and a maneuver moves the speed by up to 5 %) and 0.95 x the
# fastest has a wider linear alpha range; ranges count up to +-2 deg (chosen: the c172p's shipped 2-deg elevator
# 3-2-1-1 moves alpha about that much, and stands 3.5 x above light turbulence's alpha), beyond it the middle wins.
CRUISE_LOW, CRUISE_HIGH = 1.3, 0.95
CRUISE_CANDIDATES = 12
LINEAR_ENOUGH_DEG = 2.0
MONTE_CARLO_RUNS = 20  # the shipped specs' (trainer, c172p) count; the verdicts read the Monte Carlo's statistics
# The longitudinal model-structure check (toolkit/study/structure_check.py, docs/study.md "Power effects and the
# model-structure check"): lon_nonlinear is the spec's structure, the candidates what the aircraft and the air add:
# a propeller gives the power effects (slipstream on the elevator, the thrust line's moment), turbulence the gust
# states; the lowest BIC on the flight is estimated. The c172p's list is the propeller aircraft's in turbulence.
# In calm air every aircraft's check also has the elevator's drag alone (lon_drag: what every elevator adds, without
# the slipstream; the J3Cub's calm air: the drag is lon_power's BIC gain, the slipstream its Cmα/Cmq error); in
# turbulence the gust structures explain the flight by thousands in BIC (J3Cub: 8812), no gust-free one wins there.
DRAG_CANDIDATES = ("lon_drag",)
# σ of the priors on CLq, CLα̇, Cmα̇ (the prediction's value at the trim): the DATCOM-style prediction's rms error on
# these three over the four shipped aircraft, (truth − prediction)/prediction, is 98 % (53 % without the J3Cub, whose
# CLα̇ and Cmα̇ the prediction puts 62 % and 70 % below its model; the t6texan2's model has CLq = CLα̇ = 0 where the
# prediction gives 9.3 and 2.8): a prior narrower than the prediction's error sets CLα and Cmα, which short-period
# data tell from the α̇ terms only through k·Zα (docs/study.md, "The J3Cub's longitudinal axis"). Measured, not chosen.
PREDICTION_PRIOR_REL_STD = 1.0
POWER_CANDIDATES = ("lon_slipstream", "lon_power")
GUST_CANDIDATES = ("lon_gust",)
# With a propeller in turbulence also all six gusts as states with the EKF (lon_gust6_power, the c172p's winner: the
# lateral gusts that bank and heading wander rotate into the x-z plane). J3Cub, light, study seed: lon_gust_power
# stops at its iteration limit with Cmα +11σ, lon_gust6_power converges, BIC 1211 lower, Cmα −3.0σ (30 % priors),
# −5.3σ (100 %): better, not yet within 3σ on every seed (docs/study.md, "The J3Cub's longitudinal axis").
GUST_POWER_CANDIDATES = ("lon_gust_power", "lon_gust6_power")
# In calm air the lateral model is lat_linear checked against lat_gust (the sideslip as a state, the aileron's
# potentiometer smoothed, measurement biases; no gust states without turbulence): the check's BIC picks by evidence.
# FE, three seeds: J3Cub lat_gust 18,400 below (lat_linear Lda -3.6, -3.1 sigma on two; lat_gust within 1.9 sigma);
# t6texan2 lat_linear 16,000 below (lat_gust diverges there): docs/study.md, "Calm air re-measured".
CALM_LATERAL_LINES = ['structure = "lat_linear"', 'candidates = ["lat_gust"]             # the lowest BIC is estimated '
                      '(docs/study.md, "Calm air re-measured")']


@dataclass
class Envelope:
    altitude_m: float
    trimmed: list[float] = field(default_factory=list)  # speeds [m/s] that trim in cruise
    failures: dict[float, str] = field(default_factory=dict)

    def span(self) -> tuple[float, float]:
        """Slowest and fastest speed [m/s] that trimmed."""
        return min(self.trimmed), max(self.trimmed)


def level_envelope(aircraft: str, altitude_m: float, points: int = LADDER_POINTS) -> Envelope:
    """Speeds of a geometric ladder of ``points`` over ``SPEC_LIMITS`` that trim level with 0 < throttle < 1 and α
    below ``ALPHA_TRIM_MAX_DEG``."""
    env = Envelope(altitude_m)
    for v in np.geomspace(*SPEC_LIMITS, points):
        try:
            tp = trim(aircraft, float(v), altitude_m)
        except TrimError as exc:
            env.failures[float(v)] = str(exc)
            continue
        if 0.0 < tp.controls["throttle"] < 1.0 and abs(tp.state["alpha"]) < ALPHA_TRIM_MAX_DEG * DEG:
            env.trimmed.append(float(v))
    if not env.trimmed:
        raise TrimError(f"aircraft '{aircraft}' trims at no speed between {SPEC_LIMITS[0]:g} and {SPEC_LIMITS[1]:g} "
                        f"m/s at {altitude_m:.0f} m; e.g. {_telling_failure(env.failures)}")
    return env


def _telling_failure(failures: dict[float, str]) -> str:
    """The failed trim that says most: one with an engine not running (its cause at any speed), else the one nearest
    the middle of the ladder (the slowest speeds fail on the stall, which says nothing of the aircraft's set-up)."""
    if not failures:
        return "no speed trimmed inside the limits"
    mid = math.sqrt(SPEC_LIMITS[0] * SPEC_LIMITS[1])
    engine = {v: m for v, m in failures.items() if ENGINE_STOPPED in m}
    pool = engine or failures
    return pool[min(pool, key=lambda v: abs(math.log(v / mid)))]


def linear_alpha_range(tp: TrimPoint) -> float:
    """Largest Δα [rad] (of ``LINEAR_STEPS_DEG``) over which the model's CL and Cm (about the c.g.) each stay within
    ``LINEAR_CL_REL`` of a straight line fitted (least squares, ``LINEAR_SAMPLES`` points) over trim ± Δα, measured
    against the change the line gives over Δα. A line over the range, not the tangent at the trim: a table breakpoint
    just beside the trim (DHC6: CL(α) kink 0.1° above it) changes the tangent, not the lift over the maneuver's
    range. Cm too: the structures are linear in α in the pitching moment as well, and a pitch table's breakpoint
    (J3Cub: the propwash moment's α table starts at α = -0.57°, 0.7° above the 63-KTAS trim) biases Cmα where CL
    stays straight."""
    ev = _Evaluator(tp)
    a0 = tp.state["alpha"]
    qs = ev.base["qbar"] * ev.props.get("metrics/Sw-sqft")
    cbar = ev.props.get("metrics/cbarw-ft")

    def coeffs(a: float) -> tuple[float, float]:
        e = ev.evaluate({"ic/alpha-rad": a})
        X, _, Z, _, M, _ = e["F"]
        return float((X * math.sin(e["alpha"]) - Z * math.cos(e["alpha"])) / qs), float(M / (qs * cbar))

    good = 0.0
    for d in LINEAR_STEPS_DEG:
        da = np.linspace(-d * DEG, d * DEG, LINEAR_SAMPLES)
        c = np.array([coeffs(a0 + x) for x in da])
        straight = True
        for j in range(2):
            slope, icpt = np.polyfit(da, c[:, j], 1)
            straight &= bool(float(np.max(np.abs(c[:, j] - (icpt + slope * da))))
                             <= LINEAR_CL_REL * abs(slope * d * DEG))
        if not straight:
            break
        good = d * DEG
    return good if good > 0 else LINEAR_STEPS_DEG[0] * DEG


def cruise_speed(aircraft: str, altitude_m: float, env: Envelope) -> tuple[float, str]:
    """The cruise [m/s] when none is given, and where it came from: of the middle of the level envelope and
    ``CRUISE_CANDIDATES`` whole-knot speeds between ``CRUISE_LOW`` x its slowest and ``CRUISE_HIGH`` x its fastest
    trim, the one whose ``linear_alpha_range`` is largest (counted up to ``LINEAR_ENOUGH_DEG``), the nearest the
    middle among equals. A trim beside a table breakpoint identifies the breakpoint, not the derivative."""
    lo, hi = env.span()
    mid = round((lo + hi) / 2 / KT) * KT
    ladder = {round(float(x) / KT) * KT for x in np.linspace(CRUISE_LOW * lo, CRUISE_HIGH * hi, CRUISE_CANDIDATES)}
    speeds = [mid, *sorted(ladder - {mid})]
    ranges: dict[float, float] = {}
    for v in speeds:
        try:
            tp = trim(aircraft, v, altitude_m)
        except TrimError:
            continue
        if 0.0 < tp.controls["throttle"] < 1.0 and abs(tp.state["alpha"]) < ALPHA_TRIM_MAX_DEG * DEG:
            ranges[v] = linear_alpha_range(tp)
    src = (f"middle of the level-flight envelope {lo / KT:.0f}-{hi / KT:.0f} KTAS found by trimming {LADDER_POINTS} "
           f"speeds at this altitude")
    if mid not in ranges:
        return mid, src
    best = max(ranges, key=lambda v: (min(ranges[v], LINEAR_ENOUGH_DEG * DEG) + 1e-9, -abs(v - mid)))
    if best == mid:
        return mid, src + f"; its lift and pitch are linear over +-{ranges[mid] / DEG:.1f} deg"
    return best, (src + f" is {mid / KT:.0f} KTAS, but CL and Cm are linear there over +-{ranges[mid] / DEG:.1f} deg "
                  f"only; of {len(ranges)} speeds {CRUISE_LOW:g}-{CRUISE_HIGH:g} x the envelope this is the nearest "
                  f"with +-{min(ranges[best], LINEAR_ENOUGH_DEG * DEG) / DEG:.1f} deg")


@dataclass
class Maneuver:
    name: str
    surface: str
    design: str
    target: str
    omega: float
    step_s: float
    amplitude_deg: float
    use: str
    repeats: int
    free_response_s: float
    peaks: dict[str, float] = field(default_factory=dict)
    why: str = ""


def _roll_mode(t: Truth) -> float:
    """|λ| of the roll subsidence: the fastest real eigenvalue of the truth's lateral matrix."""
    _, lat = truth_matrices(t)
    eig = np.linalg.eigvals(lat)
    real = [abs(e.real) for e in eig if abs(e.imag) < 1e-9 and abs(e.real) > 1e-6]
    if not real:
        raise ToolkitError(f"aircraft '{t.aircraft}': no roll subsidence in the truth's lateral model")
    return max(real)


def _fly(tp: TrimPoint, m: Maneuver, rate_hz: float) -> dict[str, float]:
    """Peaks of one repeat flown in calm air: Δα, Δθ, |φ| [rad], |Δnz| [g], |ΔV|/V."""
    ch = {"elevator": "de", "aileron": "da", "rudder": "dr"}[m.surface]
    d = design_input(m.design, amplitude=m.amplitude_deg * DEG, dt=1.0 / rate_hz, surfaces=(ch,), step_s=m.step_s,
                     constraints=Constraints(quiet_before_s=1.0, quiet_after_s=m.free_response_s), name=m.name)
    sig = d.signals[ch]
    t = d.dt * np.arange(sig.size)
    chans = {c: (sig if c == ch else np.zeros_like(sig)) for c in ("de", "da", "dr")}
    rec = simulate(tp, TimeHistory(t, chans, {c: "rad" for c in chans}, {}), float(t[-1]))
    s = tp.state
    return {"alpha": float(np.max(np.abs(rec["alpha"] - s["alpha"]))),
            "theta": float(np.max(np.abs(rec["theta"] - s["theta"]))),
            "phi": float(np.max(np.abs(rec["phi"]))),
            "nz": float(np.max(np.abs(-rec["az"] / G0 - tp.gravity_mps2 / G0))),
            "V": float(np.max(np.abs(rec["V"] - s["V"])) / s["V"]),
            "p": float(np.max(np.abs(rec["p"]))), "beta": float(np.max(np.abs(rec["beta"] - s["beta"])))}


def _duration(m: Maneuver) -> float:
    """Length [s] of one repeat as ``_fly`` flies it: quiet 1 s, the input, the free response."""
    steps = {"doublet": 2, "3211": 7}.get(m.design, 7)
    return 1.0 + steps * m.step_s + m.free_response_s


def gust_response_rms(tp: TrimPoint, level: str, window_s: float, seed: int = GUST_SEED) -> dict[str, float]:
    """Rms of α, β [rad] and p [rad/s] flown from the trim with no input in turbulence ``level``.

    JSBSim's turbulence builds up over about 2 L/V (``toolkit.simulate.Turbulence``): the first 2 L/V (L of MIL-F-8785C
    at the altitude, ``toolkit.milspec.scale_lengths``) are skipped, then ``GUST_WINDOWS`` windows of ``window_s``
    are detrended (a straight line each: the slow phugoid and spiral drift that the estimator's start values and
    biases absorb) and their mean square averaged."""
    from toolkit.milspec import scale_lengths
    from toolkit.simulate.run import Turbulence

    settle = 2.0 * max(scale_lengths(tp.altitude_m)) / tp.speed_mps
    rec = simulate(tp, None, settle + GUST_WINDOWS * window_s, turbulence=Turbulence(severity=level), seed=seed)
    t = rec.time
    out = {}
    for ch in ("alpha", "beta", "p"):
        ms = []
        for k in range(GUST_WINDOWS):
            sel = (t >= settle + k * window_s) & (t < settle + (k + 1) * window_s)
            if np.count_nonzero(sel) < 3:
                continue
            x, tt = rec[ch][sel], t[sel]
            res = x - np.polyval(np.polyfit(tt - tt[0], x, 1), tt - tt[0])
            ms.append(float(np.mean(res ** 2)))
        out[ch] = math.sqrt(float(np.mean(ms))) if ms else 0.0
    return out


def _size(tp: TrimPoint, m: Maneuver, travel_deg: float, dalpha_lin: float, rate_hz: float) -> None:
    """Scale the amplitude down until the flown excursions meet every limit (at most 6 passes)."""
    limits = {"alpha": LINEAR_FRACTION * dalpha_lin, "theta": PITCH_FRACTION * PITCH_MAX_DEG * DEG,
              "phi": BANK_FRACTION * BANK_MAX_DEG * DEG, "nz": LOAD_MARGIN * (LOAD_FACTOR[1] - 1.0),
              "V": SPEED_FRACTION}
    m.amplitude_deg = min(NOMINAL[m.surface], TRAVEL_FRACTION * travel_deg)
    reason = f"start {m.amplitude_deg:.1f} deg (min of {NOMINAL[m.surface]:g} deg and 30 % of the travel)"
    for _ in range(6):
        m.peaks = _fly(tp, m, rate_hz)
        worst = max(m.peaks[k] / limits[k] for k in limits)
        if worst <= 1.0:
            break
        key = max(limits, key=lambda k: m.peaks[k] / limits[k])
        m.amplitude_deg = max(MIN_AMPLITUDE_DEG, round(0.9 * m.amplitude_deg / worst, 1))
        reason = f"scaled to {m.amplitude_deg:.1f} deg by the {key} limit"
        if m.amplitude_deg == MIN_AMPLITUDE_DEG:
            break
    m.why = (f"{reason}; flown in calm air: dalpha {m.peaks['alpha'] / DEG:.2f} deg (linear range "
             f"{limits['alpha'] / DEG:.2f}), phi {m.peaks['phi'] / DEG:.1f} deg, dnz {m.peaks['nz']:.2f} g, "
             f"dV {100 * m.peaks['V']:.1f} %")


def raise_above_turbulence(amplitude_deg: float, peak: float, gust_rms: float, ceiling_deg: float,
                           ratio: float = SIGNAL_TO_TURBULENCE) -> float:
    """The amplitude [deg] whose calm-air peak response is ``ratio`` × the gust rms, if that is more than
    ``amplitude_deg`` (the response is linear in the amplitude for these small inputs), never above ``ceiling_deg``.

    ``peak`` is the response at ``amplitude_deg``; returns ``amplitude_deg`` when it already stands out (or nothing
    responds)."""
    if peak <= 0.0 or gust_rms <= 0.0 or peak >= ratio * gust_rms:
        return amplitude_deg
    return round(min(ceiling_deg, amplitude_deg * ratio * gust_rms / peak), 1)


def _size_turbulence(tp: TrimPoint, m: Maneuver, travel_deg: float, gust: dict[str, float], level: str,
                     rate_hz: float) -> None:
    """Raise the amplitude above the spec's turbulence (``raise_above_turbulence``), bounded by the briefing limits,
    ``TURBULENCE_TRAVEL_FRACTION`` of the surface travel and the stall margin (α + Δα below ``ALPHA_TRIM_MAX_DEG``),
    not by the linear range."""
    ch = RESPONSE_CHANNEL[m.surface]
    sigma = gust[ch]
    unit = "deg/s" if ch == "p" else "deg"
    before = m.peaks[ch] / sigma if sigma > 0 else math.inf
    note = (f"; turbulence: {ch} rms {sigma / DEG:.2f} {unit} ({level}, no input), input peak {m.peaks[ch] / DEG:.2f}"
            f" {unit} = {before:.1f} x")
    if before >= SIGNAL_TO_TURBULENCE:
        m.why += note + f" (>= {SIGNAL_TO_TURBULENCE:g}: kept)"
        return
    safe = {"theta": PITCH_FRACTION * PITCH_MAX_DEG * DEG, "phi": BANK_FRACTION * BANK_MAX_DEG * DEG,
            "nz": LOAD_MARGIN * (LOAD_FACTOR[1] - 1.0), "V": SPEED_FRACTION,
            "alpha": max(0.0, ALPHA_TRIM_MAX_DEG * DEG - abs(tp.state["alpha"]))}
    ceiling = TURBULENCE_TRAVEL_FRACTION * travel_deg
    a_lin = m.amplitude_deg
    m.amplitude_deg = raise_above_turbulence(a_lin, m.peaks[ch], sigma, ceiling)
    if m.amplitude_deg <= a_lin:
        m.amplitude_deg = a_lin
        m.why += note + f" (< {SIGNAL_TO_TURBULENCE:g}, but the ratio's amplitude rounds to {a_lin:.1f} deg: kept)"
        return
    bound = "the ratio"
    for _ in range(6):
        m.peaks = _fly(tp, m, rate_hz)
        worst = max(m.peaks[k] / safe[k] for k in safe)
        if worst <= 1.0:
            break
        bound = max(safe, key=lambda k: m.peaks[k] / safe[k]) + " limit"
        m.amplitude_deg = max(a_lin, round(0.9 * m.amplitude_deg / worst, 1))
        if m.amplitude_deg == a_lin:
            break
    if m.amplitude_deg >= ceiling - 0.05:
        bound = f"{TURBULENCE_TRAVEL_FRACTION:.0%} of the travel"
    m.why += (note + f" < {SIGNAL_TO_TURBULENCE:g}: raised {a_lin:.1f} -> {m.amplitude_deg:.1f} deg (bound: {bound}), "
              f"now {m.peaks[ch] / sigma:.1f} x, dalpha {m.peaks['alpha'] / DEG:.2f} deg, phi "
              f"{m.peaks['phi'] / DEG:.1f} deg: beyond the linear range where the gusts require it")


def new_study_text(aircraft: str, speed_mps: float | None = None, altitude_m: float | None = None,
                   turbulence: str = "light") -> str:
    """The TOML text of a study spec for ``aircraft`` (see the module docstring); validated before it is returned.

    ``turbulence``: the spec's level ("none", "light", "moderate", "severe"); the amplitudes are raised above it."""
    if turbulence not in ("none", "light", "moderate", "severe"):
        raise InputError(f"turbulence '{turbulence}' is not one of none, light, moderate, severe")
    alt = altitude_m if altitude_m is not None else DEFAULT_ALTITUDE_FT * FT
    if not 0.0 <= alt <= SPEC_CEILING_M:
        raise InputError(f"altitude {alt:.0f} m is outside the study spec's 0..{SPEC_CEILING_M:g} m")
    env = level_envelope(aircraft, alt)
    if speed_mps is None:
        v, v_src = cruise_speed(aircraft, alt, env)
    else:
        v = speed_mps
        v_src = "given (--speed-kts)"
        if not SPEC_LIMITS[0] <= v <= SPEC_LIMITS[1]:
            raise InputError(f"speed {v:.1f} m/s is outside the study spec's {SPEC_LIMITS[0]:g}..{SPEC_LIMITS[1]:g}")
    tp = trim(aircraft, v, alt)
    th = truth(tp)
    modes = truth_modes(th)
    for need in ("short_period", "dutch_roll"):
        if need not in modes:
            raise ToolkitError(f"aircraft '{aircraft}': the truth's linear model at {v / KT:.0f} KTAS has no {need} "
                               f"mode (modes: {', '.join(modes) or 'none'}); cannot time the maneuvers")
    roll = _roll_mode(th)
    dalpha = linear_alpha_range(tp)
    fdm, _, ac = trimmed_fdm(aircraft, tp.speed_mps, tp.altitude_m, rate_hz=tp.rate_hz)
    surfaces = surface_map_cached(fdm, ac)
    travel = {name: min(abs(s.min_rad), abs(s.max_rad)) / DEG for s in surfaces.values()
              for name in [{"de": "elevator", "da": "aileron", "dr": "rudder"}[s.channel]]}
    sp, dr = modes["short_period"], modes["dutch_roll"]
    plan = [("elevator_3211", "elevator", "3211", "short_period", sp.omega_n, "estimation", 2, 4.0),
            ("elevator_doublet_check", "elevator", "doublet", "short_period", sp.omega_n, "validation", 1, 4.0),
            ("aileron_doublet", "aileron", "doublet", "roll", roll, "estimation", 2, 4.0),
            ("rudder_doublet", "rudder", "doublet", "dutch_roll", dr.omega_n, "estimation", 2, 6.0),
            ("rudder_doublet_check", "rudder", "doublet", "dutch_roll", dr.omega_n, "validation", 1, 6.0)]
    rate = tp.rate_hz
    maneuvers = []
    gusts: dict[float, dict[str, float]] = {}
    for name, surface, design, target, omega, use, repeats, free in plan:
        m = Maneuver(name, surface, design, target, omega, round(OMEGA_DT[design] / omega, 3), 0.0, use, repeats,
                     free)
        _size(tp, m, travel[surface], dalpha, rate)
        if turbulence != "none":
            w = round(_duration(m), 1)
            if w not in gusts:
                gusts[w] = gust_response_rms(tp, turbulence, w)
            _size_turbulence(tp, m, travel[surface], gusts[w], turbulence, rate)
        maneuvers.append(m)
    text = _render(aircraft, ac.geometry_path is not None, tp, th, env, v_src, modes, roll, dalpha, travel,
                   maneuvers, turbulence, lon_candidates(bool(propellers(aircraft)), turbulence))

    validate_text(text, f"<new-study {aircraft}>")
    return text


def lon_candidates(has_propeller: bool, turbulence: str) -> tuple[str, ...]:
    """The longitudinal structure check's candidates for an aircraft with or without a propeller in ``turbulence``
    (``DRAG_CANDIDATES`` in calm air, ``POWER_CANDIDATES`` with a propeller, ``GUST_CANDIDATES`` in turbulence,
    ``GUST_POWER_CANDIDATES`` with both)."""
    gusts = turbulence != "none"
    return ((() if gusts else DRAG_CANDIDATES) + (POWER_CANDIDATES if has_propeller else ())
            + (GUST_CANDIDATES if gusts else ()) + (GUST_POWER_CANDIDATES if gusts and has_propeller else ()))


def _lon_structure_lines(candidates: tuple[str, ...], turbulence: str) -> list[str]:
    """The longitudinal model's ``structure`` and ``candidates`` lines with the comment saying why."""
    if not candidates:
        return ['structure = "lon_nonlinear"          # no candidate adds a term']
    why = []
    if any(c in DRAG_CANDIDATES for c in candidates):
        why.append("calm air: the elevator's drag alone (lon_drag), without the slipstream")
    if any(c in POWER_CANDIDATES for c in candidates):
        why.append("the model's propeller: slipstream on the elevator, thrust-line moment (lon_slipstream, lon_power)")
    if turbulence != "none":
        why.append(f"{turbulence} turbulence: gust states (lon_gust"
                   + (", with the power terms lon_gust_power, all six gusts with the EKF lon_gust6_power)"
                      if "lon_gust6_power" in candidates else ")"))
    quoted = ", ".join(f'"{c}"' for c in candidates)
    pad = "                                     # "
    return ['structure = "lon_nonlinear"          # the point-mass structure, checked against what the aircraft adds:',
            f"candidates = [{quoted}]",
            *(pad + w for w in why),
            pad + "the lowest BIC on the flight is estimated and scored; the report names what lon_nonlinear",
            pad + 'lacks (docs/study.md, "Power effects and the model-structure check", "Gust states at any altitude")']


def _render(aircraft: str, has_geometry: bool, tp: TrimPoint, th: Truth, env: Envelope, v_src: str,
            modes: dict, roll: float, dalpha: float, travel: dict[str, float], maneuvers: list[Maneuver],
            turbulence: str = "light", candidates: tuple[str, ...] = ()) -> str:
    v, h = tp.speed_mps, tp.altitude_m
    slow, fast = env.span()
    # the card's band must hold the cruise: a jet whose slowest trim inside SPEC_LIMITS is near the top of them
    # gets the band clipped below the cruise (the comment says so)
    v_lo = min(max(STALL_MARGIN * slow, SPEC_LIMITS[0]), 0.95 * v)
    v_hi = min(max(fast, v * 1.05), 200.0)
    lo_src = (f"{STALL_MARGIN:g} x the slowest level trim found ({slow / KT:.0f} KTAS)"
              if v_lo < 0.95 * v else f"5 % below the cruise ({STALL_MARGIN:g} x the slowest trim is above it)")
    sp, dr, ph = modes["short_period"], modes["dutch_roll"], modes.get("phugoid")
    seed = zlib.crc32(aircraft.encode()) & 0x7FFFFFFF
    lines = [
        f"# Study spec for '{aircraft}', written by `python -m toolkit new-study` from the simulator (toolkit",
        "# /study/template.py): every number says where it came from. Edit freely; run with",
        f"# `make study AIRCRAFT={aircraft}` (or `python -m toolkit study THIS_FILE`). Schema: docs/study.md.",
        f"# Trim at the cruise: alpha {tp.state['alpha'] / DEG:.2f} deg, elevator {tp.controls['de'] / DEG:.2f} deg, "
        f"throttle {tp.controls['throttle']:.2f}.",
        f"# Truth's modes: short period {sp.omega_n:.2f} rad/s zeta {sp.zeta:.2f}; dutch roll {dr.omega_n:.2f} rad/s "
        f"zeta {dr.zeta:.2f}; roll subsidence {roll:.2f} 1/s"
        + (f"; phugoid {ph.omega_n:.3f} rad/s" if ph else "") + ".",
        f"# Linear range: CL(alpha) and Cm(alpha) within {LINEAR_CL_REL:.0%} of a line fitted over "
        f"+-{dalpha / DEG:.1f} deg about the trim.",
        "",
        "[study]",
        f'aircraft = "{aircraft}"',
        f'title = "{aircraft}: longitudinal and lateral-directional identification rehearsal"',
        f'description = "Cruise at {v:.1f} m/s ({v / KT:.0f} KTAS), {h:.0f} m ({h / FT:.0f} ft). Elevator 3-2-1-1, '
        'aileron and rudder doublets timed from the truth\'s modes; one elevator and one rudder doublet kept back '
        'for validation."',
        "",
        "[[conditions]]",
        'name = "cruise"',
        f"airspeed_mps = {v:.2f}        # {v / KT:.1f} KTAS: {v_src}",
        f"altitude_m = {h:.1f}          # {h / FT:.0f} ft above sea level",
        "ground_elevation_m = 0.0",
        "flight_path_deg = 0.0",
        'configuration = "as the model loads (gear and flaps as defined), throttle for level flight"',
        "",
        "[sensors]",
        'suite = "fti"                 # air-data boom with alpha/beta vanes: the lateral model needs beta',
        "rate_hz = 50.0",
        "",
        "[turbulence]",
        f'level = "{turbulence}"' + " " * (15 - len(turbulence))
        + ('# calm air: the amplitudes come from the linear range alone' if turbulence == "none" else
           f"# MIL-F-8785C {turbulence} (light: W20 15 kt); the amplitudes stand {SIGNAL_TO_TURBULENCE:g}x above its "
           "gusts"),
        "",
    ]
    for m in maneuvers:
        lines += [
            "[[maneuvers]]",
            f'name = "{m.name}"',
            f'surface = "{m.surface}"',
            f'design = "{m.design}"',
            f"amplitude_deg = {m.amplitude_deg:.1f}   # {m.why}",
            f'target_mode = "{m.target}"',
            f"step_s = {m.step_s:.3f}          # omega_n dt = {OMEGA_DT[m.design]:g} (Jategaonkar 2015, Sect. 2.5.2) "
            f"on the truth's {m.target.replace('_', ' ')} ({m.omega:.2f} rad/s)",
            f"repeats = {m.repeats}",
            f"free_response_s = {m.free_response_s:.1f}",
            f'use = "{m.use}"',
            "",
        ]
    priors = ("prediction" if has_geometry else None)
    pct = f"{100 * PREDICTION_PRIOR_REL_STD:.0f} %"
    lon_priors = (["# the alpha-dot terms can hardly be told from the q terms with multistep elevator inputs, and CLq",
                   f"# is swamped by CLalpha: they lean on the DATCOM-style prediction (geometry.toml) with {pct}, the",
                   "# prediction's measured rms error on these terms over the shipped aircraft (docs/study.md, J3Cub)",
                   "[models.priors]",
                   *(f'{n} = {{ source = "prediction", rel_std = {PREDICTION_PRIOR_REL_STD!r} }}'
                     for n in ("CLq", "CLadot", "Cmadot"))]
                  if priors else ["priors = {}                        # no geometry.toml: no prediction to lean on"])
    lines += [
        "# Models and primaries: what a short-period 3-2-1-1 and roll / dutch-roll doublets excite (Jategaonkar",
        "# 2015, Sect. 2.5): the static and damping derivatives of each axis and the primary control terms.",
        "[[models]]",
        'name = "longitudinal"',
        *_lon_structure_lines(candidates, turbulence),
        'maneuvers = ["elevator_3211", "elevator_doublet_check"]',
        'methods = ["fem", "oem"]',
        'primary = ["CLalpha", "Cmalpha", "Cmq", "Cmde"]',
        *lon_priors,
        "",
        "[[models]]",
        'name = "lateral"',
        *(['structure = "lat_gust"                # in turbulence: sideslip and rotary gusts as states (light, FE, '
           'study seed,',
           '                                     # t6texan2 all four within 2.4 sigma, J3Cub 3 of 4 (Ndr -3.3); '
           'docs/study.md)']
          if turbulence != "none" else CALM_LATERAL_LINES),
        'maneuvers = ["aileron_doublet", "rudder_doublet", "rudder_doublet_check"]',
        'methods = ["fem", "oem"]',
        'primary = ["Lp", "Lda", "Nv", "Ndr"]',
        "priors = {}",
        "",
        "[estimation]",
        "max_iterations = 15",
        "tolerance = 1e-4",
        'start = "eem"',
        "",
        "[monte_carlo]",
        f"runs = {MONTE_CARLO_RUNS}                  # the shipped specs' count: the verdicts and the GO / NO-GO",
        "                           # read the Monte Carlo's bias and scatter (docs/study.md); 0: the study seed alone",
        "",
        "[seeds]",
        f"master = {seed}            # crc32 of the aircraft name: a fixed, per-aircraft seed",
        "",
        "# Briefing limits: a rehearsal card, not an operating limitation (the flight manual's values win).",
        "[briefing]",
        f'card_prefix = "{"".join(ch for ch in aircraft.upper() if ch.isalnum())[:6] or "ST"}"',
        'control_mode = "MANUAL"',
        'recovery_mode = "MANUAL"',
        'trigger = "pilot-flown, counted inputs; event marker on the stick button"',
        "log_rate_hz = 50.0",
        "first_run_amplitude_pct = 50.0",
        f"airspeed_min_mps = {v_lo:.1f}         # {lo_src}",
        f"airspeed_max_mps = {v_hi:.1f}         # the fastest level trim found ({fast / KT:.0f} KTAS) or the cruise"
        " + 5 %",
        f"altitude_floor_m = {min(300.0, 0.5 * h):.0f}           # AGL: 1000 ft, or half the test altitude below it",
        f"altitude_ceiling_m = {min(SPEC_CEILING_M, h + 1000.0):.0f}       # the test altitude + 1000 m",
        f"bank_max_deg = {BANK_MAX_DEG:g}",
        f"pitch_max_deg = {PITCH_MAX_DEG:g}",
        f"load_factor_min = {LOAD_FACTOR[0]:g}",
        f"load_factor_max = {LOAD_FACTOR[1]:g}            # inside the normal category's 3.8 (14 CFR 23.337)",
        "wind_max_mps = 12.0",
        f'turbulence_max = "{turbulence if turbulence != "none" else "light"}"   # the spec level (calm: light)',
        "vlos_range_m = 3000.0",
        "battery_min_pct = 0.0",
        "",
        "[briefing.surface_throw_deg]            # the smaller of the two stops, probed through the FCS",
        *(f"{k} = {min(60.0, max(1.0, travel[k])):.1f}" for k in ("elevator", "aileron", "rudder")),
        "",
    ]
    return "\n".join(lines)
