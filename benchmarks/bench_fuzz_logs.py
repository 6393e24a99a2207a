"""Issue 23 acceptance 2, exhaustively: the log readers truncated at every offset (or every STRIDE-th).

The default suite samples offsets with hypothesis (tests/unit/test_io_fuzz.py); a read costs 5-40 ms, so every
offset of the 64 kB ArduPlane fixture is ~20 min of one core. ``SYSID_FUZZ_STRIDE`` (default 29: ~2 min on the
shared machine) sets the step; 1 is every offset. Prints per reader: cuts tried, clean reads, reads with a
warning, LogErrors, and any other exception or lost span outside the intact log's time range (must be 0).
"""

from __future__ import annotations

import math
import os
import tempfile
import time
import warnings
from collections import Counter
from collections.abc import Callable
from pathlib import Path

from toolkit.errors import LogError
from toolkit.paths import shared_data_root

REAL_LOG = "logs/ardupilot_plane_test.BIN"


def _sweep(data: bytes, reader: Callable, suffix: str, span: tuple[float, float], stride: int, tmp: Path) -> Counter:
    out: Counter = Counter()
    p = tmp / f"cut{suffix}"
    for n in range(0, len(data), stride):
        p.write_bytes(data[:n])
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            try:
                log = reader(p)
            except LogError:
                out["LogError"] += 1
                continue
            except Exception as exc:  # counted: the property is that this never happens
                out[f"UNEXPECTED {type(exc).__name__}"] += 1
                continue
        out["warning" if caught else "clean"] += 1
        for sp in log.lost:
            if not ((math.isnan(sp.t0) or span[0] <= sp.t0 <= sp.t1) and sp.t1 <= span[1]):
                out["SPAN OUTSIDE"] += 1
    out["cuts"] = len(range(0, len(data), stride))
    return out


def main() -> None:
    from toolkit.io import export_record
    from toolkit.io.dataflash import read_dataflash
    from toolkit.io.tlog import read_tlog
    from toolkit.simulate import simulate, trim

    stride = int(os.environ.get("SYSID_FUZZ_STRIDE", "29"))
    with tempfile.TemporaryDirectory(prefix="sysid_fuzz_") as d:
        tmp = Path(d)
        log = shared_data_root() / REAL_LOG
        if log.is_file():
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")
                span = read_dataflash(log).span
            t = time.perf_counter()
            res = _sweep(log.read_bytes(), read_dataflash, ".bin", span, stride, tmp)
            print(f"   dataflash {log.name} ({log.stat().st_size} B), stride {stride}: {dict(res)} "
                  f"({time.perf_counter() - t:.1f} s)")
        else:
            print(f"   {log} missing: the DataFlash sweep is skipped")
        rec = simulate(trim("trainer", 18.0, 100.0, 0.0), None, 3.0)
        path = export_record(rec, "tlog", tmp / "sim.tlog")
        data, span = path.read_bytes(), read_tlog(path).span
        t = time.perf_counter()
        res = _sweep(data, read_tlog, ".tlog", span, max(1, stride // 4), tmp)
        print(f"   tlog of a 3 s JSBSim flight ({len(data)} B), stride {max(1, stride // 4)}: {dict(res)} "
              f"({time.perf_counter() - t:.1f} s)")


if __name__ == "__main__":
    main()
