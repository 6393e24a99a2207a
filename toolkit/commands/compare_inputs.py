"""``compare-inputs``: rank input designs by Cramér-Rao bounds and Monte Carlo, under a stated normalization."""

from __future__ import annotations

import argparse
from pathlib import Path

from toolkit.errors import InputError

VERB = "compare-inputs"
HELP = "rank input designs (CRB and Monte Carlo with FE/OE) under equal peak input, energy or output excursion"


def add_arguments(p: argparse.ArgumentParser) -> None:
    p.add_argument("study", type=Path, help="TOML with a [compare] table, or a study spec (its default comparison)")
    p.add_argument("--runs", type=int, help="Monte Carlo runs per design (0: CRB only); overrides the file")
    p.add_argument("--normalization", choices=("equal_peak_input", "equal_energy", "equal_peak_output", "all"),
                   help="overrides the file; 'all' runs the three")
    p.add_argument("--scheduler", metavar="ADDRESS", help="Dask scheduler address (default: local processes)")
    p.add_argument("--workers", type=int, help="local worker processes (default from the file, 2)")
    p.add_argument("--seed", type=int, help="master seed (overrides the file)")
    p.add_argument("--methods", nargs="+", choices=("fem", "oem", "fd-oem", "fd-eem"), metavar="METHOD",
                   help="estimators scored per design: fem, oem and the frequency-domain fd-oem, fd-eem on the "
                        "band 0.1-1.5 Hz (docs/frequency.md); overrides the file's methods")
    p.add_argument("--run-dir", type=Path, help="where finished runs are kept (default reports/<study>/compare-<hash>)")
    p.add_argument("--figure-dir", type=Path, help="where the comparison figures go (default: the run directory)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def run(args: argparse.Namespace) -> dict:
    from toolkit.atomic import check_folder
    from toolkit.design.compare import NORMALIZATIONS
    from toolkit.design.study_compare import load_configs
    from toolkit.manifest import source_fingerprint, spec_hash
    from toolkit.paths import project_root

    for option, folder in (("--run-dir", args.run_dir), ("--figure-dir", args.figure_dir)):
        if folder is not None:
            check_folder(folder, option)  # before the Monte Carlo whose results go there
    over: dict = {}
    if args.runs is not None:
        if args.runs < 0:
            raise InputError(f"--runs must be ≥ 0, got {args.runs}")
        over["runs"] = args.runs
    if args.workers is not None:
        if args.workers < 0:
            raise InputError(f"--workers must be ≥ 0, got {args.workers}")
        over["workers"] = args.workers
    if args.seed is not None:
        over["seed"] = args.seed
    if args.methods:
        over["methods"] = tuple(dict.fromkeys(args.methods))
    axes = [c.with_(**over) if over else c for c in load_configs(args.study)]
    norms = [args.normalization or axes[0].normalization]
    if norms == ["all"]:
        norms = list(NORMALIZATIONS)
    # the default folder is named by the settings and the toolkit's code: a new version starts a new folder
    # (an explicit --run-dir made by other code is refused by the runner, naming it)
    base = args.run_dir or (project_root() / "reports" / args.study.stem /
                            f"compare-{spec_hash({**_hash_key(axes), 'code': source_fingerprint()})[:12]}")
    results = [_one_normalization(axes, norm, Path(base), args) for norm in norms]
    return results[0] if len(results) == 1 else {"comparisons": results}


def _hash_key(axes: list) -> dict:
    """What the default run folder is named by: one comparison's run settings, or every axis's."""
    return axes[0].run_json() if len(axes) == 1 else {"axes": [c.run_json() for c in axes]}


def _one_normalization(axes: list, norm: str, base: Path, args: argparse.Namespace) -> dict:
    """Every axis under one normalization: one axis as before, several under ``axes`` with the common facts."""
    import time

    from toolkit.design.compare import compare
    from toolkit.report.input_plots import comparison_figure, rmse_figure, save_figure

    t0 = time.perf_counter()
    out = []
    for c in axes:
        c = c.with_(normalization=norm)
        folder = base / c.plant["model"] if len(axes) > 1 else base
        res = compare(c, folder if c.runs > 0 else None, scheduler=args.scheduler, progress=not args.no_progress)
        _print(res)
        fig_dir = Path(args.figure_dir or folder)
        res["figure"] = str(save_figure(comparison_figure(res), fig_dir / f"compare_{norm}.png"))
        if c.runs > 0:
            res["figure_rmse"] = str(save_figure(rmse_figure(res), fig_dir / f"rmse_{norm}.png"))
        out.append(res)
    if len(out) == 1:
        return out[0]
    own = ("model", "structure", "surfaces", "other_axes", "priors")  # per axis
    plant = {k: v for k, v in out[0]["plant"].items() if k not in (*own, "table", "label")}
    plant["models"] = {r["axis"]: {k: r["plant"].get(k) for k in own[1:]} for r in out}
    return {"plant": plant, "runs": min(r["runs"] for r in out), "normalization": norm,
            "methods": out[0]["methods"], "axes": {r["axis"]: r for r in out},
            "elapsed_s": time.perf_counter() - t0}


def _print(res: dict) -> None:
    plant = res["plant"]
    print(f"{res['axis']} axis on {plant.get('label', plant.get('kind'))}")
    print(f"normalization {res['normalization']}, runs {res['runs']}: ranking {res['ranking_verdict']}")
    print(f"  ({res['ranking_normalization']}; statistic {res['ranking_criterion']})")
    if plant.get("priors"):
        print(f"  a priori information: {plant['priors']}")
    names = list(res["primary"])
    print(f"  {'design':<14}{'energy':>10}{'peak°':>7}{'rpf':>6}  " + "".join(f"{n:>10}" for n in names))
    for d in res["designs"]:
        cells = []
        for n in names:
            p = d["parameters"][n]
            val = p["rmse"] if p["rmse"] is not None else p["crb"]
            cells.append(f"{100 * val / abs(p['truth']):9.2f}%")
        print(f"  {d['name']:<14}{d['energy']:>10.3g}{d['peak'] * 57.29577951308232:>7.2f}{d['rpf']:>6.2f}  "
              + "".join(cells))
    print("  (cells: " + ("FE RMSE" if res["runs"] else "CRB") + " / |truth|)")
    if res["runs"]:
        print(f"  {'design':<14}{'param':>10}{'bias/σ':>9}{'σ/CRB':>8}{'cover':>7}   (filter error | output error)")
        for d in res["designs"]:
            for n in names:
                p = d["parameters"][n]
                cells = []
                for m in ("fem", "oem"):
                    st = p.get(m) or {}
                    b, r, c = st.get("bias_over_std"), st.get("sigma_ratio"), st.get("coverage")
                    cells.append(("" if b is None else f"{b:+9.2f}") + ("" if r is None else f"{r:8.2f}")
                                 + ("" if c is None else f"{c:7.2f}"))
                print(f"  {d['name']:<14}{n:>10}" + " |".join(cells))
