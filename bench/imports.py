"""What loading each part of granstat costs: the start-up every workflow job and command pays.

For each entry point (what a measure job, a figure or table job, a pack job, the workflow's
parse and the command line import), the median over REPEATS fresh interpreters of the time to
import it -- with the first packing for the engine, whose cached kernels load on the first call --
beside ``import numpy`` in the same interpreters as the baseline, and whether numba was loaded.
Only the engine and the q-model need numba (loading it and its compiled code costs about a second
per process); the analysis, the file formats, the importers and LAMMPS' decks run on numpy.

Usage: python bench/imports.py [REPEATS]   (default 5)
"""

from __future__ import annotations

import statistics
import subprocess
import sys

ENTRY_POINTS = {
    "granstat.units": "import granstat.units",
    "granstat.packing": "import granstat.packing",
    "measure job (analysis, measurement, io)":
        "import granstat.analysis, granstat.measurement, granstat.io",
    "workflow parse (analysis, lammps, params)": "import granstat.analysis, granstat.lammps, granstat.params",
    "importers": "import granstat.importers",
    "command line (granstat.cli)": "import granstat.cli",
    "engine + first packing (pack job)":
        "from granstat.engine import PackingParams, make_packing; make_packing(PackingParams(n=20, width=5.0), 0)",
    "q-model": "import granstat.qmodel",
    "figures (granstat.plots)": "import granstat.plots",
    "tables (granstat.reproduction)": "import granstat.reproduction",
}

PROBE = """
import sys, time
t0 = time.perf_counter()
import numpy
t1 = time.perf_counter()
{code}
t2 = time.perf_counter()
print(t1 - t0, t2 - t1, "numba" in sys.modules)
"""


def measure(code: str) -> tuple[float, float, bool] | str:
    """(seconds of ``import numpy``, seconds of ``code`` after it, whether numba got loaded) in a
    fresh interpreter, or the last line of its error."""
    res = subprocess.run([sys.executable, "-c", PROBE.format(code=code)], capture_output=True, text=True)
    if res.returncode != 0:
        return (res.stderr.strip().splitlines() or ["failed"])[-1]
    out = res.stdout.split()
    return float(out[0]), float(out[1]), out[2] == "True"


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    measure(ENTRY_POINTS["engine + first packing (pack job)"])  # the kernels compiled into the cache
    print(f"median of {repeats} fresh interpreters; the baseline is `import numpy` in the same ones")
    for name, code in ENTRY_POINTS.items():
        runs = [measure(code) for _ in range(repeats)]
        if isinstance(runs[0], str):
            print(f"  {name:44s} does not import: {runs[0]}")
            continue
        base = statistics.median(r[0] for r in runs)
        took = statistics.median(r[1] for r in runs)
        numba = "loads numba" if runs[0][2] else "no numba"
        print(f"  {name:44s} {1e3 * took:7.0f} ms  ({took / base:5.1f}x `import numpy`, {1e3 * base:.0f} ms)  {numba}")


if __name__ == "__main__":
    main()
