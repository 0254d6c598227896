"""Where the time of a workflow run goes: the wall time of every job, summed per rule.

Reads the benchmark files snakemake writes for every job (``results/benchmarks/<rule>/...tsv``,
column ``s``: the job's wall time in seconds) and prints, per rule, the number of jobs, their
summed wall time and its share, with the pack and measure jobs also per ensemble.  A job holds
as many cores as its rule's ``threads`` (workflow/rules/*.smk; one, but two for ``qmodel``), so
the wall time of a run on C cores is at least the sum of job-seconds times threads over C.

Usage: python bench/workflow.py [RESULTS_DIR]   (default ``results``, where a run that has not
happened yet is only reported)
"""

from __future__ import annotations

import sys
from collections import defaultdict
from pathlib import Path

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


def main() -> None:
    results = Path(sys.argv[1] if len(sys.argv) > 1 else "results")
    benchmarks = results / "benchmarks"
    if not benchmarks.is_dir():
        if len(sys.argv) > 1:
            raise SystemExit(f"bench/workflow.py: {benchmarks}: no such directory")
        print(f"{benchmarks}: no benchmark files yet (run the workflow first)")
        return
    jobs = job_seconds(benchmarks)
    rules = [k for k in jobs if "/" not in k]
    total = sum(sum(jobs[k]) for k in rules)
    print(f"{results}: {sum(len(jobs[k]) for k in rules)} jobs, {total:.0f} job-seconds (wall time of each job, summed)")
    for rule in sorted(rules, key=lambda k: -sum(jobs[k])):
        t = jobs[rule]
        print(f"  {rule:<12} {len(t):4d} jobs {sum(t):8.0f} s ({100 * sum(t) / total:4.1f} %), "
              f"median {sorted(t)[len(t) // 2]:.1f} s, longest {max(t):.1f} s")
        for group in sorted(k for k in jobs if k.startswith(rule + "/")):
            print(f"    {group.split('/', 1)[1]:<12} {len(jobs[group]):4d} jobs {sum(jobs[group]):8.0f} s")


if __name__ == "__main__":
    main()
