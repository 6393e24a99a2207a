"""Brief C of session 14: what one output's filter-error innovations follow. For the fits that
``bench_corrected_bounds`` pickled (OUT), the flight flown again and per estimation maneuver the output's innovation
mean and rms, the share of its variance below about 1 Hz (a 1 s moving average), and its correlation with every model
input (and |β|, β²) and with the other outputs' innovations. On the J3Cub in light turbulence the ax innovations
follow |β| (−0.96): the sideslip drag the gust structures do not carry (docs/study.md, "Residual-corrected bounds of
the EKF filter error").

``.venv/bin/python -m benchmarks.bench_innovation_regressors SPEC STRUCTURE OUT OUTPUT SEED [SEED ...]``
"""

from __future__ import annotations

import pickle
import sys
from pathlib import Path

import numpy as np

from benchmarks.bench_corrected_bounds import problem_of, setup

SMOOTH_SAMPLES = 50  # 1 s at the study's 50 Hz: the moving average whose variance is the "below 1 Hz" share


def main(argv: list[str]) -> None:
    spec_path, structure, out, output, *seeds = argv
    for seed in seeds:
        case = setup(Path(spec_path), structure, int(seed))
        res = pickle.loads((Path(out) / f"{structure}_{seed}.pkl").read_bytes())["result"]
        prob = problem_of(case, res)
        m = prob.model
        j = m.outputs.index(output)
        for k, man in enumerate(prob.maneuvers):
            e = res.residuals[k]
            v = e[:, j]
            low = np.convolve(v - v.mean(), np.ones(SMOOTH_SAMPLES) / SMOOTH_SAMPLES, mode="same")
            regs = {n: man.u[:, i] for i, n in enumerate(m.inputs)}
            if "beta" in regs:
                regs["|beta|"], regs["beta^2"] = np.abs(regs["beta"]), regs["beta"] ** 2
            regs.update({f"{o} innovation": e[:, i] for i, o in enumerate(m.outputs) if i != j})
            cells = [f"{n} {np.corrcoef(v, x)[0, 1]:+.2f}" for n, x in regs.items() if np.std(x) > 0]
            print(f"seed {seed} {man.name}: {output} innovation mean {v.mean():+.4f}, rms {v.std():.4f}, "
                  f"{low.var() / v.var():.2f} of its variance below ~1 Hz; correlation with " + ", ".join(cells),
                  flush=True)


if __name__ == "__main__":
    main(sys.argv[1:])
