"""``estimate``: run equation error, output error or filter error on a TOML case file."""

from __future__ import annotations

import argparse
import math
import time
import warnings
from pathlib import Path

from toolkit.cases import estimate, load_case, start_from_equation_error
from toolkit.errors import ToolkitWarning

VERB = "estimate"
HELP = "estimate model parameters from a case file (filter error, output error, equation error)"
DESCRIPTION = ("Estimate the free parameters of a case file (maneuvers/reference/*.toml) and print a table of "
               "estimates with Cramér-Rao standard deviations. Methods: fem (nonlinear filter error), "
               "fem-linear (linear model, analytic sensitivities), oem (output error), eem (equation error).")


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("case", type=Path, help="case file (TOML)")
    p.add_argument("--method", choices=("fem", "fem-linear", "oem", "eem"), default="fem")
    p.add_argument("--start-from-eem", action="store_true",
                   help="start from the equation-error estimates instead of the case file's start values")
    p.add_argument("--plots", type=Path, metavar="DIR", help="write measured-vs-estimated, convergence and cost "
                                                              "figures here")


def _fmt(x: float | None) -> str:
    return "-" if x is None or not math.isfinite(x) else f"{x:.6g}"


def run(args: argparse.Namespace) -> dict:
    case = load_case(args.case)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", ToolkitWarning)
        t0 = time.perf_counter()
        if args.start_from_eem:
            case = start_from_equation_error(case)
        result = estimate(case, args.method)
        elapsed = time.perf_counter() - t0
    out = result.to_dict()
    out["elapsed_s"] = elapsed
    out["case"] = case.name
    out["warnings"] = [str(w.message) for w in caught if issubclass(w.category, ToolkitWarning)]
    print(f"{case.name}: {args.method}, {'converged' if result.converged else 'NOT CONVERGED'} after "
          f"{result.iterations} iterations ({result.stop_reason}); cost det R = {result.cost:.6g}; {elapsed:.2f} s")
    print(f"{'parameter':<14}{'estimate':>14}{'std':>12}{'std %':>9}  ")
    for name, v in out["parameters"].items():
        flag = "" if v["free"] else "  (fixed)"
        pct = "-" if v["std_percent"] is None else f"{v['std_percent']:.2f}"
        print(f"{name:<14}{_fmt(v['value']):>14}{_fmt(v['std']):>12}{pct:>9}{flag}")
    print("R (residual variances): " + ", ".join(f"{k} {v:.4g}" for k, v in out["R"].items()))
    for row in out.get("priors", []):  # a priori weighting (issue 8): how far the data moved each constrained one
        print(f"prior {row['name']}: {_fmt(row['prior'])} ± {_fmt(row['prior_std'])} -> {_fmt(row['value'])} ± "
              f"{_fmt(row['posterior_std'])} (σ_post/σ_prior {row['std_ratio']:.3f}, "
              f"shift {row['shift_sigmas']:+.2f} σ)")
    for w in out["warnings"]:
        print(f"warning: {w}")
    if args.plots is not None:
        from toolkit.report.estimation_plots import write_estimation_plots

        paths = write_estimation_plots(result, args.plots, f"{case.name}_{args.method}")
        out["plots"] = [str(p) for p in paths]
        print(f"figures: {', '.join(str(p) for p in paths)}")
    return out
