"""A change to the engine against another revision, in one process: is it faster, and the same bits?

This machine's speed drifts by up to 20 % within minutes, so two runs of ``bench/engine.py`` cannot
tell a 3 % change from the drift.  This script imports both codes into one interpreter -- the
package of revision ``REV`` (``git archive``) as ``granstat_base`` and this tree's ``src/granstat``
as ``granstat_work``, copied side by side into a temporary directory with a numba cache of their
own (the first run compiles both, ~1.5 min) -- and times them alternately, in the order base,
work, then work, base, and so on, so that a drift and the position in a pair fall on both alike:

  * the falling gas (the paper system's first 20000 steps of the ``fall`` deposition at its fixed
    step, the state ``bench/engine.py`` times against LAMMPS), ``REPS`` times each;
  * ``FED`` packings of the paper config (its ``feed`` deposition, seeds 1000...), each once per code.

For each it prints the median time of both codes, the ratio work / base of the medians and the
spread of the ratios of the pairs, and whether both codes gave the same bits (a SHA-256 of the
falling gas's final positions and velocities; of each packing's positions and radii).  A change
meant to keep the numerics must print ``same bits: yes``; one that changes them needs a
paper-scale ``granstat compare-runs`` instead (README, Performance).

How much to trust a ratio: ``REV = HEAD`` on an unchanged tree compares the code with itself.
Here it gave 1.002, 1.000 and 1.014 in three processes of nine pairs one day, and 0.930 (nine
pairs) and 0.995 (fifteen) in an hour when single pairs spread over 0.87-1.18: run that check in
the same hour, and believe a difference of a few per cent only if it holds over several
processes.  Time whole kernel calls only, as here: a numba function called many times from Python
pays its dispatcher, which is not the same for two copies of a package in one process.

Usage: python bench/kernel_ab.py REV [REPS] [FED]   (REPS 15 and FED 2 by default)
"""

from __future__ import annotations

import hashlib
import io
import os
import shutil
import statistics
import subprocess
import sys
import tarfile
import tempfile
import time
from pathlib import Path

from _git import ROOT, git

WHO = "bench/kernel_ab.py"
CODES = ("base", "work")
"""The two packages, as imported: ``granstat_base`` (revision ``REV``) and ``granstat_work`` (this tree)."""


def parse_args(args: list[str]) -> tuple[str, int, int]:
    """``REV [REPS] [FED]``: the revision as a commit, the falling gas's repetitions (>= 1) and the
    fed packings (>= 0); exits with one line naming the bad argument."""
    usage = "expected REV [REPS] [FED] (a revision, repetitions >= 1, fed packings >= 0)"
    if not 1 <= len(args) <= 3:
        raise SystemExit(f"{WHO}: {usage}, got {' '.join(args)!r}")
    counts = args[1:]
    if any(not a.isdigit() for a in counts) or (counts and int(counts[0]) < 1):
        raise SystemExit(f"{WHO}: {usage}, got {' '.join(args)!r}")
    commit = git(WHO, "rev-parse", "--verify", "--quiet", f"{args[0]}^{{commit}}")
    reps = int(counts[0]) if counts else 15
    fed = int(counts[1]) if len(counts) > 1 else 2
    return commit, reps, fed


def _digest(*arrays) -> str:
    import numpy as np

    return hashlib.sha256(b"".join(np.ascontiguousarray(a).tobytes() for a in arrays)).hexdigest()


def _ratios(times: dict[str, list[float]]) -> str:
    """The medians, their ratio work / base and the range of the pairs' ratios."""
    med = {c: statistics.median(times[c]) for c in CODES}
    pairs = [w / b for b, w in zip(times["base"], times["work"])]
    spread = f"the {len(pairs)} pairs {min(pairs):.3f}-{max(pairs):.3f}" if len(pairs) > 1 else "one pair"
    return (f"base {med['base']:.3f} s, work {med['work']:.3f} s (medians): work / base "
            f"{med['work'] / med['base']:.3f} ({spread})")


def _compare(reps: int, fed: int) -> None:
    """In the interpreter that imports both copies: time, check the bits, print."""
    import dataclasses
    import importlib

    from _states import THROUGHPUT_STEPS, falling_gas, paper_params

    engines = {c: importlib.import_module(f"granstat_{c}.engine") for c in CODES}
    paper = {c: paper_params(e) for c, e in engines.items()}
    gases = {c: falling_gas(e, paper[c]) for c, e in engines.items()}
    fall = {c: gas[0] for c, gas in gases.items()}
    pos, vel, r = gases["base"][1:]
    for c in CODES:  # compiled and warm
        engines[c].simulate(pos, vel, r, fall[c], 10)
        engines[c].make_packing(dataclasses.replace(paper[c], n=40), 0)

    def order(k: int) -> tuple[str, ...]:
        return CODES if k % 2 == 0 else CODES[::-1]

    times: dict[str, list[float]] = {c: [] for c in CODES}
    bits: dict[str, set[str]] = {c: set() for c in CODES}
    for k in range(reps):
        for c in order(k):
            t0 = time.perf_counter()
            x, v = engines[c].simulate(pos, vel, r, fall[c], THROUGHPUT_STEPS)
            times[c].append(time.perf_counter() - t0)
            bits[c].add(_digest(x, v))
    same = len(bits["base"]) == 1 and bits["base"] == bits["work"]
    print(f"falling gas ({THROUGHPUT_STEPS} steps, {reps} pairs): {_ratios(times)}; same bits: {'yes' if same else 'NO'}",
          flush=True)
    if fed == 0:
        return
    times = {c: [] for c in CODES}
    same = True
    for k in range(fed):
        digests = {}
        for c in order(k):
            t0 = time.perf_counter()
            packing = engines[c].make_packing(paper[c], 1000 + k)
            times[c].append(time.perf_counter() - t0)
            digests[c] = _digest(packing.position, packing.radius)
        same = same and digests["base"] == digests["work"]
    print(f"fed packings (seeds 1000-{999 + fed}): {_ratios(times)}; same bits: {'yes' if same else 'NO'}", flush=True)


def copies(commit: str, into: Path) -> None:
    """Revision ``commit``'s ``src/granstat`` as ``into/granstat_base`` and this tree's as
    ``into/granstat_work``: two packages that import side by side (their imports are relative)."""
    archive = git(WHO, "archive", "--format=tar", commit, "src/granstat", text=False)
    with tarfile.open(fileobj=io.BytesIO(archive)) as tar:
        tar.extractall(into, **({"filter": "data"} if hasattr(tarfile, "data_filter") else {}))
    base = into / "granstat_base"
    (into / "src" / "granstat").rename(base)
    (into / "src").rmdir()
    if not (base / "engine.py").exists():
        raise SystemExit(f"{WHO}: {commit[:12]} has no src/granstat/engine.py")
    shutil.copytree(ROOT / "src" / "granstat", into / "granstat_work", ignore=shutil.ignore_patterns("__pycache__"))


def main() -> None:
    if os.environ.get("GRANSTAT_AB_CHILD"):
        _compare(int(sys.argv[1]), int(sys.argv[2]))
        return
    commit, reps, fed = parse_args(sys.argv[1:])
    with tempfile.TemporaryDirectory(prefix="granstat-ab-") as tmp:
        copies(commit, Path(tmp))
        env = dict(os.environ, GRANSTAT_AB_CHILD="1", PYTHONPATH=tmp, NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache"))
        print(f"{commit[:12]} (base) against this tree (work), one thread; compiling both (a numba cache of "
              "their own) ...", flush=True)
        status = subprocess.call([sys.executable, __file__, str(reps), str(fed)], env=env,
                                 cwd=Path(__file__).resolve().parent)
    if status:
        raise SystemExit(f"{WHO}: the comparison failed (exit {status})")


if __name__ == "__main__":
    main()
