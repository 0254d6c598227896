"""Where the time of a workflow run goes, and (``--run``) a timed paper-scale run.

Reads the benchmark files snakemake writes for every job (``results/benchmarks/<rule>/...tsv``,
column ``s``: the job's wall time in seconds) and prints, per rule, the number of jobs, their
summed wall time and its share, with the pack and measure jobs also per ensemble.  A job holds
as many cores as its rule's ``threads`` (workflow/rules/*.smk; one, but two for ``qmodel``), so
the wall time of a run on C cores is at least the sum of job-seconds times threads over C.

``--run`` first makes the run: ``snakemake --cores <all> all`` on the paper config, from an empty
``results`` (it refuses to start if ``results`` exists: move it away; nothing is overwritten),
timed, with LAMMPS' yardstick of ``bench/engine.py`` run three times just before and three times
just after it, and prints the wall time also scaled to the reference machine of the performance
targets (the yardstick at :data:`engine.LAMMPS_REFERENCE`) by the median of the six.

Usage: python bench/workflow.py [--run] [RESULTS_DIR]   (default ``results``, where a run that
has not happened yet is only reported; ``--run`` makes ``results``)
"""

from __future__ import annotations

import os
import statistics
import subprocess
import sys
import time
from collections import defaultdict
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
YARDSTICK_RUNS = 3
"""Runs of the yardstick before and after a timed run."""


def job_seconds(benchmarks: Path) -> dict[str, list[float]]:
    """Wall seconds of each job, keyed by ``rule`` and, for jobs one level deeper, by
    ``rule/group`` (e.g. ``pack/amorphous``)."""
    out: dict[str, list[float]] = defaultdict(list)
    for tsv in sorted(benchmarks.rglob("*.tsv")):
        rows = tsv.read_text().splitlines()
        if len(rows) < 2 or not rows[0].startswith("s\t"):
            raise SystemExit(f"bench/workflow.py: {tsv}: not a snakemake benchmark file")
        seconds = float(rows[-1].split("\t")[0])
        parts = tsv.relative_to(benchmarks).parts
        out[parts[0]].append(seconds)
        if len(parts) > 2:
            out[f"{parts[0]}/{parts[1]}"].append(seconds)
    return out


def summary(results: Path) -> None:
    jobs = job_seconds(results / "benchmarks")
    rules = [k for k in jobs if "/" not in k]
    total = sum(sum(jobs[k]) for k in rules)
    print(f"{results}: {sum(len(jobs[k]) for k in rules)} jobs, {total:.0f} job-seconds (wall time of each job, summed)")
    for rule in sorted(rules, key=lambda k: -sum(jobs[k])):
        t = jobs[rule]
        print(f"  {rule:<12} {len(t):4d} jobs {sum(t):8.0f} s ({100 * sum(t) / total:4.1f} %), "
              f"median {sorted(t)[len(t) // 2]:.1f} s, longest {max(t):.1f} s")
        for group in sorted(k for k in jobs if k.startswith(rule + "/")):
            print(f"    {group.split('/', 1)[1]:<12} {len(jobs[group]):4d} jobs {sum(jobs[group]):8.0f} s")


def timed_run(results: Path) -> None:
    """The paper-scale run into ``results`` (which must not exist), bracketed by the yardstick."""
    from engine import LAMMPS_REFERENCE, lammps_executable, yardstick

    if results.resolve() != (ROOT / "results").resolve():
        raise SystemExit("bench/workflow.py: --run makes the workflow's own results directory; give no RESULTS_DIR")
    if results.exists():
        raise SystemExit(f"bench/workflow.py: {results} exists: move it away first (a timed run starts from nothing)")
    lmp = lammps_executable()
    if not lmp:
        print("LAMMPS not installed (apt-get install lammps): the run is not scaled", flush=True)
    sticks = [yardstick(lmp) for _ in range(YARDSTICK_RUNS)] if lmp else []
    snakemake = Path(sys.executable).parent / "snakemake"
    cores = str(os.cpu_count() or 1)
    print(f"snakemake --cores {cores} all (the paper config) ...", flush=True)
    t0 = time.perf_counter()
    rc = subprocess.call([str(snakemake), "--cores", cores, "all"], cwd=ROOT, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    if rc:
        raise SystemExit(f"bench/workflow.py: snakemake failed (exit status {rc}); its log is under .snakemake/log")
    sticks += [yardstick(lmp) for _ in range(YARDSTICK_RUNS)] if lmp else []
    m, s = divmod(round(wall), 60)
    line = f"wall time {m} min {s:02d} s ({wall:.0f} s) on {cores} cores"
    if sticks:
        y = statistics.median(sticks)
        scaled = wall * y / LAMMPS_REFERENCE
        line += (f"; the yardstick before and after: {', '.join(f'{v:.3g}' for v in sticks)} particle-steps/s "
                 f"(median {y:.3g}); scaled to the reference machine ({LAMMPS_REFERENCE:.2g}): "
                 f"{scaled / 60:.1f} min (from {wall * min(sticks) / LAMMPS_REFERENCE / 60:.1f} to "
                 f"{wall * max(sticks) / LAMMPS_REFERENCE / 60:.1f} by the slowest and the fastest run)")
    print(line, flush=True)


def main() -> None:
    args = sys.argv[1:]
    run = "--run" in args
    args = [a for a in args if a != "--run"]
    if len(args) > 1 or any(a.startswith("-") for a in args):
        raise SystemExit(f"bench/workflow.py: bad arguments {sys.argv[1:]} (usage: [--run] [RESULTS_DIR])")
    results = Path(args[0]) if args else ROOT / "results"
    if run:
        timed_run(results)
    if not (results / "benchmarks").is_dir():
        if args:
            raise SystemExit(f"bench/workflow.py: {results / 'benchmarks'}: no such directory")
        print(f"{results / 'benchmarks'}: no benchmark files yet (run the workflow first)")
        return
    summary(results)


if __name__ == "__main__":
    main()
