"""GO / NO-GO for the flight as briefed, from what the rehearsal showed, with its reasons and the list of ways the
rehearsal differs from the real flight.

GO needs every one of: each model's primary method converged; every primary derivative within
``PRIMARY_SIGMA`` of the simulator truth in the rehearsal flight; where the study flew a Monte Carlo, every
primary's bias below ``MC_BIAS_SIGMA`` of its scatter and its scatter within ``MC_RATIO_BAND`` of the mean
Cramér-Rao bound (the bound tells the truth about the accuracy); the proof of match on every validation maneuver
(Theil U ≤ THEIL_OK) on an input unlike the estimation inputs; every card flyable inside its knock-it-off limits
with the margin of ``toolkit.report.cards``; and a rehearsal that flew the data system of the flight (the sensor
suite ``ardupilot``: the log the briefing asks for, as ``[sensors] suite`` or in ``[sensors] compare``). The
Monte Carlo judged is the flight's data system's when it was flown; where it fails, the reasons name the flown
data systems that fix it (``toolkit.report.data_systems``). What is missing is a NO-GO reason: no evidence is no
GO.
"""

from __future__ import annotations

from dataclasses import dataclass

from toolkit.report.cards import MARGIN_ENTRY, card_mode, limit_rows
from toolkit.report.content import StudyReport
from toolkit.report.data_systems import FLIGHT_SUITE, MC_BIAS_SIGMA, MC_RATIO_BAND, fixes, judged_rows, suites
from toolkit.report.tables import THEIL_OK, validation_passed

PRIMARY_SIGMA = 3.0  # the study's ACCEPT rule (issue 6): 99.7 % of a Gaussian estimate
__all__ = ["FLIGHT_SUITE", "MC_BIAS_SIGMA", "MC_RATIO_BAND", "PRIMARY_SIGMA", "Decision", "decide"]


@dataclass(frozen=True)
class Decision:
    go: bool
    reasons: tuple[str, ...]  # why NO-GO (empty for GO)
    evidence: tuple[str, ...]  # what holds
    differences: tuple[str, ...]  # rehearsal vs the flight as briefed

    @property
    def word(self) -> str:
        return "GO" if self.go else "NO-GO"


def _primary_method(rep: StudyReport) -> dict[str, str]:
    out: dict[str, str] = {}
    for c in rep.scorecards:
        out.setdefault(c.model, c.method)  # the first method of each model is its result (filter error)
    return out


def _estimation_checks(rep: StudyReport, reasons: list[str], evidence: list[str]) -> None:
    main = _primary_method(rep)
    for fit, card in zip(rep.fits, rep.scorecards, strict=True):
        if main.get(card.model) != card.method:
            continue
        label = f"{card.model} {card.method.upper()}"
        if not fit.converged:
            reasons.append(f"{label} did not converge ({fit.reason})")
            continue
        off = [f"{r.name} {r.error_sigma:+.1f}σ" for r in card.primary
               if r.error_sigma is not None and abs(r.error_sigma) > PRIMARY_SIGMA]
        if off:
            reasons.append(f"{label}: primary derivatives beyond {PRIMARY_SIGMA:g}σ of truth: {', '.join(off)}")
        elif card.primary:
            evidence.append(f"{label}: {len(card.primary)} of {len(card.primary)} primaries within "
                            f"{PRIMARY_SIGMA:g}σ of truth (one flight)")
        else:
            reasons.append(f"{label}: the spec names no primary derivative to judge the model by")


def judged_suite(rep: StudyReport) -> str:
    """The data system whose Monte Carlo the decision reads: the flight's (``FLIGHT_SUITE``) when it was flown, as
    the planned suite or as a compared one, else the planned suite."""
    return FLIGHT_SUITE if FLIGHT_SUITE in suites(rep) else rep.spec.sensor_suite


def _monte_carlo_checks(rep: StudyReport, reasons: list[str], evidence: list[str]) -> None:
    mc = rep.monte_carlo or {}
    suite = judged_suite(rep)
    if not suites(rep):
        reasons.append("no Monte Carlo of the rehearsal: the verdict rests on one noise realisation "
                       "([monte_carlo] runs = 0)")
        return
    bad = []
    for r in judged_rows(rep, suite):
        std, bias, ratio = r.get("std"), r.get("bias"), r.get("std_over_crb")
        if std and bias is not None and abs(bias) > MC_BIAS_SIGMA * std:
            bad.append(f"{r['name']} bias {bias / std:+.2f} σ_emp")
        if ratio is not None and not MC_RATIO_BAND[0] <= ratio <= MC_RATIO_BAND[1]:
            bad.append(f"{r['name']} σ_emp/CRB {ratio:.2f}")
    label = f"Monte Carlo ({mc.get('runs', 0)} runs, data system '{suite}')"
    if bad:
        reasons.append(f"{label}: {'; '.join(bad)}")
        reasons.extend(f"fix: {f}" for f in fixes(rep, suite))
    else:
        evidence.append(f"{label}: every primary unbiased (< {MC_BIAS_SIGMA:g} σ) "
                        f"and its bound honest ({MC_RATIO_BAND[0]:g}–{MC_RATIO_BAND[1]:g})")


def _validation_checks(rep: StudyReport, reasons: list[str], evidence: list[str]) -> None:
    if not rep.validations:
        reasons.append("no validation maneuver: the model's prediction is not proved on data it was not fitted to")
        return
    failed = [f"{v.model}/{v.maneuver}" for v in rep.validations if not validation_passed(v)]
    if failed:
        reasons.append(f"proof of match fails (Theil U > {THEIL_OK:g}) on {', '.join(failed)}")
    est = {(m.surface, m.design) for m in rep.spec.maneuvers if m.use == "estimation"}
    alike = sorted({m.name for m in rep.spec.maneuvers if m.use == "validation" and (m.surface, m.design) in est})
    if alike:
        reasons.append(f"validation on inputs of the estimation's own shape ({', '.join(alike)}): it cannot tell a "
                       "biased model from a right one; validate on a dissimilar input")
    elif not failed:
        evidence.append("proof of match on dissimilar validation inputs")


def _card_checks(rep: StudyReport, reasons: list[str]) -> None:
    br = rep.spec.briefing
    for i, m in enumerate(rep.maneuvers, start=1):
        rows = limit_rows(rep, m)
        out = [r.quantity for r in rows if r.exceeded]
        close = [r.quantity for r in rows if r.close and not r.exceeded]
        if out:
            reasons.append(f"card {br.card_prefix}-{i:02d} ({m.spec.name}) NOT FLYABLE AS PLANNED: the rehearsal "
                           f"broke the {', '.join(out)} limit")
        if close:
            reasons.append(f"card {br.card_prefix}-{i:02d} ({m.spec.name}): predicted "
                           f"{', '.join(close)} within the knock-it-off margin (× {MARGIN_ENTRY:g})")


def differences(rep: StudyReport) -> tuple[str, ...]:
    """How the rehearsal differs from the flight as briefed."""
    spec, br = rep.spec, rep.spec.briefing
    out = []
    if spec.sensor_suite != FLIGHT_SUITE:
        flown = " (its Monte Carlo flew the ArduPilot log too)" if FLIGHT_SUITE in suites(rep) else ""
        out.append(f"data system{flown}: the single rehearsal flight recorded suite '{spec.sensor_suite}' at "
                   f"{spec.sensor_rate_hz:g} Hz; "
                   "the flight records an ArduPilot log (servo outputs 25 Hz, airspeed 10 Hz, no vanes unless "
                   "fitted)")
    if any("thrust" in f.input_names for f in rep.fits) and spec.sensor_suite != FLIGHT_SUITE:
        out.append("thrust: the estimator was given the simulator's thrust; the flight knows only the throttle")
    modes = {card_mode(m, br.control_mode) for m in rep.maneuvers}
    held = [m.spec.name for m in rep.maneuvers if m.spec.other_axes == "wings_level"]
    if held:
        out.append(f"control: the rehearsal held the other axes with the model's own holds ({', '.join(held)}); the "
                   f"flight flies {'/'.join(sorted(modes))} with ArduPilot's loops")
    actuated = any(n.startswith("actuator:") for n in rep.notes)
    how = ("behind the rehearsal actuator (see the notes)" if actuated
           else "as the aircraft's own flight-control system moves them")
    from toolkit.study.stages import servo_lags

    read = ("the logged servo outputs, as the flight will" if servo_lags(spec.sensor_suite)
            else "the surfaces' measured positions")
    out.append(f"input: the rehearsal moved the surfaces {how} and the estimator read {read}; the flight's script "
               "commands PWM through the servo (lag, deadband, calibration) and the log records the servo outputs")
    out.append(f"air: the rehearsal flew '{spec.turbulence_level}' Dryden turbulence; the day's air is what it is "
               f"(briefed limit: {br.turbulence_max})")
    return tuple(out)


def decide(rep: StudyReport) -> Decision:
    reasons: list[str] = []
    evidence: list[str] = []
    _estimation_checks(rep, reasons, evidence)
    _monte_carlo_checks(rep, reasons, evidence)
    _validation_checks(rep, reasons, evidence)
    _card_checks(rep, reasons)
    if FLIGHT_SUITE not in (rep.spec.sensor_suite, *suites(rep)):
        reasons.append(f"the rehearsal did not fly the flight's data system (suite '{rep.spec.sensor_suite}', not "
                       f"'{FLIGHT_SUITE}'; fly it with [sensors] suite or compare): the accuracy of the flight as "
                       "briefed is not shown")
    return Decision(not reasons, tuple(reasons), tuple(evidence), differences(rep))
