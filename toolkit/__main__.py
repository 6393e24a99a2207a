"""``python -m toolkit <verb>``."""

import os
import sys

if len(sys.argv) > 1 and sys.argv[1] in ("estimate", "design-input", "compare-inputs"):
    # The estimators run OpenBLAS single-threaded anyway (toolkit/estimation/accel/blas.py: tiny matrices). Saying
    # so before numpy is loaded spares OpenBLAS its thread pool set-up, about a third of numpy's import time
    # (0.22 s -> 0.15 s measured on the 2-core machine). A value the user set is kept. design-input: the multisine
    # phase optimiser's L-BFGS on 14 phases took 25 s with OpenBLAS threads on the loaded machine, 2.4 s without.
    # compare-inputs: its workers run single-threaded already (design.runner); its own set-up, the plant's trim and
    # lifting-line prediction, took 0.7-1.4 s CPU with OpenBLAS threads and 0.3-0.5 s without (3 pairs, load 3.1-3.5;
    # the prediction's leggauss(400) alone 1.65 s against 0.016 s in a fresh process at load 5.5).
    os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

from toolkit.cli import main  # after the environment is set

raise SystemExit(main())
