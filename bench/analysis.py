"""Analysis benchmark: time to measure one 1180-particle packing (all of Secs. II-V).

Generates PACKINGS paper-system packings (fire protocol), then times
EnsembleMeasurement.compute per packing (median of REPEATS passes) and the
merge of two measurements, and extrapolates to the paper's 2 x 1100 packings.
Usage: python bench/analysis.py [PACKINGS] [REPEATS]
"""

import sys
import time

import numpy as np

from granstat.measurement import EnsembleMeasurement
from granstat.engine import PackingParams
from granstat.ensemble import pack_realizations


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 10
    repeats = int(sys.argv[2]) if len(sys.argv) > 2 else 5
    packings = list(pack_realizations(PackingParams(), "bench-analysis", range(n)))
    EnsembleMeasurement().accumulate(packings[:1])  # warm
    per = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        m = EnsembleMeasurement().accumulate(packings)
        per.append((time.perf_counter() - t0) / n)
    t0 = time.perf_counter()
    m.merge(m)
    merge = time.perf_counter() - t0
    ms = 1e3 * float(np.median(per))
    print(f"measure one 1180-particle packing: {ms:.2f} ms (median of {repeats} passes over {n} packings)")
    print(f"merge two measurements: {1e3 * merge:.1f} ms")
    print(f"extrapolated: 2 x 1100 packings measured in {2200 * ms / 1e3:.1f} s on one core")


if __name__ == "__main__":
    main()
