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

``--baseline REV`` (with ``--run``) first makes the same run with the code of another revision
(``REV``, e.g. the commit a performance target was set against), in a temporary git worktree with
its own numba cache, and then this tree's: the one comparison this machine's drift leaves exact is
between runs made the same hour, so it prints both wall times and their ratio.  Both trees'
kernels are compiled before their clocks start, the yardstick runs before, between and after, and
the worktree is removed at the end (kept, and named, if its run fails).

``--order`` (with ``--baseline``) sets the sequence of the runs, ``A`` for the baseline and ``B``
for this tree: ``AB`` by default, ``ABA`` or ``ABBA`` to cancel a drift of the machine's speed
that is linear in time (its ratio is then the mean of this tree's wall times over the mean of the
baseline's). The first ``B`` run makes ``results``; a later one runs this tree's ``HEAD`` in a
temporary worktree, so the tree must then have no uncommitted change to a tracked file.

Usage: python bench/workflow.py [--run [--baseline REV [--order AB...]]] [RESULTS_DIR]   (default
``results``, where a run that has not happened yet is only reported; ``--run`` makes ``results``)
"""

from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from collections import defaultdict
from pathlib import Path

from _git import ROOT, git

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


def _git(*args: str) -> str:
    return git("bench/workflow.py", *args)


def _paper_run(tree: Path, env: dict[str, str]) -> float:
    """Wall seconds of ``snakemake --cores <all> all`` in ``tree`` (its kernels compiled first,
    outside the clock); exits naming the tree if it fails."""
    warm = "import granstat; getattr(granstat, 'warm_up', lambda: None)()"
    if subprocess.call([sys.executable, "-c", warm], cwd=tree, env=env, stdout=subprocess.DEVNULL):
        raise SystemExit(f"bench/workflow.py: {tree}: granstat does not import (or compile) there")
    snakemake = Path(sys.executable).parent / "snakemake"
    cores = str(os.cpu_count() or 1)
    print(f"{tree}: snakemake --cores {cores} all (the paper config) ...", flush=True)
    t0 = time.perf_counter()
    rc = subprocess.call([str(snakemake), "--cores", cores, "all"], cwd=tree, env=env, stdout=subprocess.DEVNULL,
                         stderr=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    if rc:
        raise SystemExit(f"bench/workflow.py: snakemake failed in {tree} (exit status {rc}); its log is under "
                         f"{tree / '.snakemake/log'}")
    return wall


def _minutes(wall: float) -> str:
    m, s = divmod(round(wall), 60)
    return f"{m} min {s:02d} s ({wall:.0f} s)"


def timed_run(results: Path, baseline: str | None = None, order: str = "AB") -> None:
    """The paper-scale run into ``results`` (which must not exist), bracketed by the yardstick;
    with ``baseline``, that revision's runs and this tree's in ``order`` (module docstring), each
    run but the first of this tree in a temporary worktree."""
    from engine import LAMMPS_REFERENCE, lammps_executable, yardstick

    if results.resolve() != (ROOT / "results").resolve():
        raise SystemExit("bench/workflow.py: --run makes the workflow's own results directory; give no RESULTS_DIR")
    rev = _git("rev-parse", "--verify", "--quiet", f"{baseline}^{{commit}}") if baseline else None
    if results.exists():
        raise SystemExit(f"bench/workflow.py: {results} exists: move it away first (a timed run starts from nothing)")
    if not rev:
        order = "B"
    head = None
    if order.count("B") > 1:
        if _git("status", "--porcelain", "--untracked-files=no"):
            raise SystemExit(f"bench/workflow.py: --order {order} runs this tree's HEAD again in a worktree, but "
                             "the tree has uncommitted changes: commit them first")
        head = _git("rev-parse", "HEAD")
    lmp = lammps_executable()
    if not lmp:
        print("LAMMPS not installed (apt-get install lammps): the run is not scaled", flush=True)

    def sticks() -> list[float]:
        return [yardstick(lmp) for _ in range(YARDSTICK_RUNS)] if lmp else []

    def report(name: str, wall: float, around: list[float]) -> None:
        line = f"{name}: wall time {_minutes(wall)} on {os.cpu_count() or 1} cores"
        if around:
            y = statistics.median(around)
            line += (f"; the yardstick before and after: {', '.join(f'{v:.3g}' for v in around)} particle-steps/s "
                     f"(median {y:.3g}); scaled to the reference machine ({LAMMPS_REFERENCE:.2g}): "
                     f"{wall * y / LAMMPS_REFERENCE / 60:.1f} min (from {wall * min(around) / LAMMPS_REFERENCE / 60:.1f} "
                     f"to {wall * max(around) / LAMMPS_REFERENCE / 60:.1f} by the slowest and the fastest run)")
        print(line, flush=True)

    walls: dict[str, list[float]] = {"A": [], "B": []}
    scaled: dict[str, list[float]] = {"A": [], "B": []}
    before = sticks()
    for step, who in enumerate(order, 1):
        if who == "B" and not walls["B"]:
            tree, env = ROOT, dict(os.environ, PYTHONPATH=str(ROOT / "src"))  # this tree's granstat, installed or not
        else:
            commit = rev if who == "A" else head
            tree = Path(tempfile.mkdtemp(prefix="granstat-timed-")) / commit[:12]
            _git("worktree", "add", "--detach", str(tree), commit)
            env = dict(os.environ, PYTHONPATH=str(tree / "src"), NUMBA_CACHE_DIR=str(tree / ".numba-cache"))
        wall = _paper_run(tree, env)
        after = sticks()
        name = f"baseline {rev[:12]}" if who == "A" else ("this tree" if rev else "paper run")
        report(f"{name} (run {step} of {order})" if len(order) > 2 else name, wall, before + after)
        if tree != ROOT:
            _git("worktree", "remove", "--force", str(tree))
            shutil.rmtree(tree.parent, ignore_errors=True)
        walls[who].append(wall)
        if before + after:
            scaled[who].append(wall * statistics.median(before + after))
        before = after
    if rev:
        ratio = statistics.mean(walls["B"]) / statistics.mean(walls["A"])
        line = f"this tree / baseline {rev[:12]}: {ratio:.3f} of the wall time, the same day"
        if len(order) > 2:
            line += f" (the mean of its {len(walls['B'])} runs over the mean of the baseline's {len(walls['A'])}, {order})"
        if scaled["A"]:
            line += (f"; {statistics.mean(scaled['B']) / statistics.mean(scaled['A']):.3f} with each run scaled by "
                     "the median of its yardstick runs")
        print(line, flush=True)


def main() -> None:
    args = sys.argv[1:]
    usage = "usage: [--run [--baseline REV [--order AB...]]] [RESULTS_DIR]"
    run = "--run" in args
    args = [a for a in args if a != "--run"]
    baseline = None
    if "--baseline" in args:
        at = args.index("--baseline")
        if not run or at + 1 >= len(args) or args[at + 1].startswith("-"):
            raise SystemExit(f"bench/workflow.py: --baseline needs --run and a revision ({usage})")
        baseline = args.pop(at + 1)
        args.pop(at)
    order = "AB"
    if "--order" in args:
        at = args.index("--order")
        if baseline is None or at + 1 >= len(args):
            raise SystemExit(f"bench/workflow.py: --order needs --baseline and a sequence of A and B ({usage})")
        order = args.pop(at + 1)
        args.pop(at)
        if not (set(order) <= {"A", "B"} and "A" in order and "B" in order and len(order) <= 6):
            raise SystemExit(f"bench/workflow.py: --order {order!r}: expected 2 to 6 letters A (the baseline) and "
                             f"B (this tree), at least one of each, e.g. ABA")
    if len(args) > 1 or any(a.startswith("-") for a in args):
        raise SystemExit(f"bench/workflow.py: bad arguments {sys.argv[1:]} ({usage})")
    results = Path(args[0]) if args else ROOT / "results"
    if run:
        timed_run(results, baseline, order)
    if not (results / "benchmarks").is_dir():
        if args:
            raise SystemExit(f"bench/workflow.py: {results / 'benchmarks'}: no such directory")
        print(f"{results / 'benchmarks'}: no benchmark files yet (run the workflow first)")
        return
    summary(results)


if __name__ == "__main__":
    try:
        main()
    except BrokenPipeError:  # the summary piped into a reader that stopped early (``| head``)
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        sys.exit(141)
