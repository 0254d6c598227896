"""Where the falling gas's time goes, granstat against LAMMPS: each part of its fall, timed apart.

``bench/engine.py`` times the falling gas (the paper system's first 20000 steps of the ``fall``
deposition at its fixed step) as a whole.  Its parts cost the two engines differently: first a
dilute gas falling from rest with hardly a contact, then the rain onto a growing deposit, then
the deposit struck by the last of it.  This script runs granstat through the 20000 steps once,
keeps the state at the start of each of ``PARTS`` equal parts, and times both engines on each part
from that state -- LAMMPS with the same force law, floor, step and skin
(granstat.lammps.deck_header), minus its start-up -- ``REPEATS`` times, each granstat run next to a
LAMMPS run (the machine's speed drifts within minutes; a pair spans seconds).  Each engine starts a
part with lists of its own, as it starts the whole.

Prints, per part: its steps, the wall time per step of both engines (medians), the median over
the pairs of their ratio (LAMMPS over granstat: how many times faster granstat runs that part),
and the state at the part's start: the highest grain (diameters above the floor) and the fastest
fall (diameters per unit of time, ``sqrt(d / g)``).  The last line is the ratio of the summed
times, as that of the whole is (the parts' ratios weighted by granstat's time in each).

Usage: python bench/phases.py [PARTS] [REPEATS]   (4 and 5 by default; PARTS must divide 20000)
Needs LAMMPS (Debian package ``lammps``).
"""

from __future__ import annotations

import statistics
import sys
import time

from _states import THROUGHPUT_STEPS, falling_gas, paper_params
from engine import lammps_executable, lammps_seconds

from granstat import engine

WHO = "bench/phases.py"


def parse_args(args: list[str]) -> tuple[int, int]:
    """``[PARTS] [REPEATS]``; exits with one line naming the bad argument."""
    usage = f"expected [PARTS] [REPEATS] (PARTS >= 1 dividing {THROUGHPUT_STEPS}, REPEATS >= 1)"
    if len(args) > 2 or any(not a.isdigit() for a in args):
        raise SystemExit(f"{WHO}: {usage}, got {' '.join(args)!r}")
    parts = int(args[0]) if args else 4
    repeats = int(args[1]) if len(args) > 1 else 5
    if parts < 1 or THROUGHPUT_STEPS % parts or repeats < 1:
        raise SystemExit(f"{WHO}: {usage}, got {' '.join(args)!r}")
    return parts, repeats


def main() -> None:
    parts, repeats = parse_args(sys.argv[1:])
    lmp = lammps_executable()
    if lmp is None:
        raise SystemExit(f"{WHO}: LAMMPS is not installed (apt-get install lammps): nothing to compare with")
    fall, pos, vel, r = falling_gas(engine, paper_params(engine))
    steps = THROUGHPUT_STEPS // parts
    engine.simulate(pos, vel, r, fall, 10)  # compiled and warm, whatever PARTS
    starts = [(pos, vel)]
    for _ in range(parts - 1):
        starts.append(engine.simulate(*starts[-1], r, fall, steps))
    print(f"the falling gas of the paper system (N={r.size}, gas_spacing {fall.gas_spacing}, the fall's fixed step "
          f"{fall.dt:.4g}) in {parts} parts of {steps} steps, each from its start; both engines on one thread, "
          f"{repeats} pairs of runs a part:")
    print(f"{'steps':>13}  {'granstat us/step':>16}  {'LAMMPS us/step':>14}  {'LAMMPS / granstat':>17}  "
          f"{'highest grain':>13}  {'fastest fall':>12}")
    total_ours = total_theirs = 0.0
    for k, (p, v) in enumerate(starts):
        ours, theirs = [], []
        for _ in range(repeats):
            t0 = time.perf_counter()
            engine.simulate(p, v, r, fall, steps)
            ours.append(time.perf_counter() - t0)
            theirs.append(lammps_seconds(lmp, fall, (p, v, r), steps))
        a, b = statistics.median(ours), statistics.median(theirs)
        total_ours += a
        total_theirs += b
        ratio = statistics.median(t / o for o, t in zip(ours, theirs))
        print(f"{k * steps:>5d}-{(k + 1) * steps:<7d}  {a / steps * 1e6:16.2f}  {b / steps * 1e6:14.2f}  "
              f"{ratio:17.2f}  {p[:, 1].max():13.1f}  {-v[:, 1].min():12.1f}", flush=True)
    print(f"the {parts} parts together: granstat {total_ours:.3f} s, LAMMPS {total_theirs:.3f} s, "
          f"LAMMPS / granstat {total_theirs / total_ours:.2f}")


if __name__ == "__main__":
    main()
