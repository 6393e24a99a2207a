"""``estimate``: run equation error, output error or filter error on a TOML case file."""

from __future__ import annotations

import argparse
import math
import sys
import time
import warnings
from pathlib import Path
from typing import Any

from toolkit.cases import Case, estimate, load_case, start_from_equation_error
from toolkit.commands import NOT_CONVERGED
from toolkit.errors import InputError, ToolkitWarning

VERB = "estimate"
HELP = "estimate model parameters from a case file (filter error, output error, equation error)"
DESCRIPTION = ("Estimate the free parameters of a case file (maneuvers/reference/*.toml) and print a table of "
               "estimates with Cramér-Rao standard deviations and the residual-corrected ones (Morelli & Klein, "
               "the method `validate` uses). Methods: fem (nonlinear filter error), fem-linear (linear model, "
               "analytic sensitivities), oem (output error), eem (equation error); in the frequency domain "
               "(docs/frequency.md) fd-oem (output error) and fd-eem (Fourier-transform regression). Exit status: "
               "0 converged, 3 not converged (the reason on stderr), 2 bad input or usage; warnings go to stderr.")
CORRECTED = ("fem", "fem-linear", "oem")  # methods with time-domain output sensitivities for the corrected bounds


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", type=Path, help="case file (TOML)")
    p.add_argument("--method", choices=("fem", "fem-linear", "oem", "eem", "fd-eem", "fd-oem"), default="fem")
    p.add_argument("--band-hz", nargs=2, type=float, metavar=("F0", "F1"), default=None,
                   help="frequency band of fd-eem/fd-oem (default 0.1 1.5 Hz; docs/frequency.md)")
    p.add_argument("--delay", action="append", metavar="INPUT", default=None,
                   help="fd-oem: estimate a time delay of this input (repeatable)")
    p.add_argument("--start-from-eem", action="store_true",
                   help="start from the equation-error estimates instead of the case file's start values")
    p.add_argument("--plain-bounds", action="store_true",
                   help="skip the residual-corrected bounds (one more sensitivity evaluation; time-domain "
                        "oem, fem and fem-linear only)")
    p.add_argument("--plots", type=Path, metavar="DIR", help="write measured-vs-estimated, convergence and cost "
                                                              "figures here")


def _fmt(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.6g}"


def _in_case_order(params: dict[str, Any], case: Case) -> dict[str, Any]:
    """Parameters as the case file lists them ([parameters], per-maneuver copies beside their name), then the
    process noise and initial states."""
    rank = {n: i for i, n in enumerate(case.parameter_order)}
    big = len(rank)
    return dict(sorted(params.items(), key=lambda kv: rank.get(kv[0].split("@")[0], big)))


def _corrected(result: Any, case: Case, out: dict[str, Any]) -> None:
    """std_corrected and std_ratio per free parameter (toolkit.estimation.validation.residuals)."""
    from toolkit.estimation.validation.residuals import corrected_bounds

    bounds = corrected_bounds(result, case.problem)
    if bounds is None:
        return
    for n, a, b in zip(bounds.names, bounds.plain, bounds.coloured, strict=True):
        out["parameters"][n]["std_corrected"] = float(b)
        out["parameters"][n]["std_ratio"] = float(b / a) if a > 0 else None
    out["bounds"] = "residual-corrected (Morelli & Klein 1997, lags up to 3x the decorrelation lag)"


def _sign_free_noise(out: dict[str, Any]) -> None:
    """Process noise as the model uses it: F enters only as F Fᵀ, so its sign carries no information."""
    for v in out["parameters"].values():
        if v["kind"] == "noise":
            v["value"] = abs(v["value"])
    if out.get("F"):
        out["F"] = {k: abs(v) for k, v in out["F"].items()}


def _warnings(caught: list, converged: bool) -> list[str]:
    """The run's warnings; a "did not converge" of an inner pass is not the run's verdict when it converged."""
    out = []
    for w in caught:
        if not issubclass(w.category, ToolkitWarning):
            continue
        text = str(w.message)
        if converged and "did not converge" in text:
            text = f"an intermediate pass stopped early ({text}); the final pass converged"
        out.append(text)
    return out


def _print_table(out: dict[str, Any], method: str) -> None:
    corrected = any("std_corrected" in v for v in out["parameters"].values())
    head = f"{'parameter':<14}{'estimate':>14}{'std (CRB)':>12}"
    head += f"{'corrected':>12}{'ratio':>7}{'corr %':>8}" if corrected else f"{'std %':>9}"
    print(head)
    for name, v in out["parameters"].items():
        flag = "" if v["free"] else "  (fixed)"
        line = f"{name:<14}{_fmt(v['value']):>14}{_fmt(v['std']):>12}"
        if corrected:
            sc = v.get("std_corrected")
            pct = "-" if sc is None or not v["value"] else f"{100 * sc / abs(v['value']):.2f}"
            ratio = "-" if v.get("std_ratio") is None else f"{v['std_ratio']:.2f}"
            line += f"{_fmt(sc):>12}{ratio:>7}{pct:>8}"
        else:
            line += f"{'-' if v['std_percent'] is None else format(v['std_percent'], '.2f'):>9}"
        print(line + flag)
    if method == "eem":  # the outputs that are states are fitted exactly by construction: their R is no residual
        eqs, var = out["settings"].get("equations", []), out["settings"].get("equation_variance", [])
        print("equation residual variances: " + ", ".join(f"{e} {v:.4g}" for e, v in zip(eqs, var, strict=False)))
    else:
        print("R (residual variances): " + ", ".join(f"{k} {v:.4g}" for k, v in out["R"].items()))


def run(args: argparse.Namespace) -> dict:
    case = load_case(args.case)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ToolkitWarning)
        t0 = time.perf_counter()
        if args.start_from_eem:
            case = start_from_equation_error(case)
        if args.method.startswith("fd-"):  # frequency domain (issue 25)
            from toolkit.estimation.frequency.cases import estimate_case

            result = estimate_case(case, args.method, band_hz=args.band_hz, delays=args.delay)
        else:
            if args.band_hz is not None or args.delay:
                raise InputError(f"--band-hz and --delay apply to fd-eem and fd-oem, not to {args.method}")
            result = estimate(case, args.method)
        out = result.to_dict()
        if args.method in CORRECTED and not args.plain_bounds:
            _corrected(result, case, out)
        elapsed = time.perf_counter() - t0
    out["parameters"] = _in_case_order(out["parameters"], case)
    _sign_free_noise(out)
    out["elapsed_s"] = elapsed
    out["case"] = case.name
    out["notes"] = list(case.notes)
    out["warnings"] = _warnings(caught, result.converged)
    verdict = f"converged after {result.iterations} iterations" if result.converged else \
        f"NOT CONVERGED after {result.iterations} iterations"
    print(f"{case.name}: {args.method}, {verdict} ({result.stop_reason}); cost det R = {result.cost:.6g}; "
          f"{elapsed:.2f} s")
    _print_table(out, args.method)
    for row in out.get("priors", []):  # a priori weighting (issue 8): how far the data moved each constrained one
        print(f"prior {row['name']}: {_fmt(row['prior'])} ± {_fmt(row['prior_std'])} -> {_fmt(row['value'])} ± "
              f"{_fmt(row['posterior_std'])} (σ_post/σ_prior {row['std_ratio']:.3f}, "
              f"shift {row['shift_sigmas']:+.2f} σ)")
    for n in case.notes:
        print(f"note: {n}")
    for w in out["warnings"]:
        print(f"warning: {w}", file=sys.stderr)
    if args.plots is not None:
        from toolkit.report.estimation_plots import write_estimation_plots

        paths = write_estimation_plots(result, args.plots, f"{case.name}_{args.method}")
        out["plots"] = [str(p) for p in paths]
        print(f"figures: {', '.join(str(p) for p in paths)}")
    if not result.converged:
        print(f"error: {args.method} did not converge: {result.stop_reason}", file=sys.stderr)
        args.exit_status = NOT_CONVERGED
    return out
