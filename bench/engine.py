"""Packing-engine benchmark on the paper system (the `amorphous` ensemble of config/config.yaml).

Prints, on one thread:
  * numba compile time (first call, cache disabled for the measurement);
  * MD throughput in particle-steps per second on the falling gas (the first 20000 steps of the
    ``fall`` deposition from the initial gas, which LAMMPS can run too) and on a settled pile (a
    static packing of that deposition, 20000 steps: where contacts dominate), for granstat and --
    where `lmp` (Debian package `lammps`) is installed -- for LAMMPS on the same state with the
    same force law, floor, time step and skin (granstat.lammps.deck_header), both measured in this
    run (five runs each, interleaved; medians), and their ratio;
  * for each protocol, with the workflow's preparation, the median over SEEDS seeds of the steps
    per static packing, split into the deposit (until nothing is carried by the feed and no
    particle falls faster than sqrt(2 g d)), the settling (MD after it) and FIRE, and of the wall
    time, also scaled to the reference machine with LAMMPS as the yardstick (LAMMPS on one fixed
    state, :data:`YARDSTICK`; the speed of a shared virtual machine drifts by 30-40 % from day to
    day, and by up to 20 % within minutes, so the yardstick is run again after every
    :data:`YARDSTICK_EVERY` packings and each packing is scaled by the yardstick run next to it).

Usage: python bench/engine.py [SEEDS] [MD_SEEDS] [key=value ...]
(``key=value`` override granstat.params.PackingParams, e.g. ``adaptive_dt=0 gas_spacing=1.25``;
the defaults are those of the workflow's amorphous ensemble).
"""

from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from _states import THROUGHPUT_STEPS, falling_gas, paper_params

from granstat import engine
from granstat.engine import PackingError, PackingParams, make_packing, simulate
from granstat.params import parse_override
from granstat.lammps import deck_header, find_lmp, write_data

LAMMPS_REFERENCE = 1.1e7
"""LAMMPS particle-steps/s on one core of the reference machine on which the performance targets
were set, on :data:`YARDSTICK`: the first 20000 steps of the falling gas of granstat 0.1's
preparation (a lattice gas at spacing 1.25), timed with LAMMPS' start-up included, as then (LAMMPS measured
8.3e6 and 1.14e7 here on two days)."""
YARDSTICK = dict(gas="lattice", gas_spacing=1.25, adaptive_dt=False, deposition="fall")

YARDSTICK_EVERY = 2
"""Packings timed between two runs of the yardstick."""

REPEATS = 5
"""Runs of each throughput measurement (each engine, interleaved; the median is reported).  Five,
not three: on a noisy day one pair's ratio ranged 4.3-7.5 within minutes, and a median of three
moved by ~10 % between runs."""


def compile_time() -> float:
    """Time the first call of the kernels in a fresh interpreter without the cache."""
    code = ("import time; t=time.perf_counter(); from granstat.engine import PackingParams, make_packing; "
            "make_packing(PackingParams(n=20, width=5.0), 0); print(time.perf_counter()-t)")
    env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="nbcache-"))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def states(params: PackingParams) -> tuple[PackingParams, dict[str, tuple[np.ndarray, np.ndarray, np.ndarray]]]:
    """``params`` with the ``fall`` deposition, which both engines run, and the (position,
    velocity, radius) of the falling gas (:func:`_states.falling_gas`) and of a settled pile (a
    static packing of that deposition)."""
    fall, pos, vel, r = falling_gas(engine, params)
    pile = make_packing(fall, 1)
    return fall, {"falling gas": (pos, vel, r),
                  "settled pile": (pile.position, np.zeros_like(pile.position), pile.radius)}


def granstat_throughput(params: PackingParams, state, steps: int = THROUGHPUT_STEPS) -> float:
    pos, vel, r = state
    simulate(pos, vel, r, params, 10)  # compiled and warm
    t0 = time.perf_counter()
    simulate(pos, vel, r, params, steps)
    return len(r) * steps / (time.perf_counter() - t0)


def lammps_throughput(lmp: str, params: PackingParams, state, steps: int = THROUGHPUT_STEPS,
                      subtract_start_up: bool = True) -> float:
    """Particle-steps/s of LAMMPS from the same state, with the same physics and step, minus its start-up
    (measured with a 0-step run) unless ``subtract_start_up`` is false (as :data:`LAMMPS_REFERENCE` was
    measured)."""
    return len(state[2]) * steps / lammps_seconds(lmp, params, state, steps, subtract_start_up)


def lammps_seconds(lmp: str, params: PackingParams, state, steps: int, subtract_start_up: bool = True) -> float:
    """Wall time of ``steps`` steps of LAMMPS from ``state = (position, velocity, radius)`` with the
    physics and step of ``params`` (granstat.lammps.deck_header), minus its start-up (a 0-step run)
    unless ``subtract_start_up`` is false."""
    pos, vel, r = state
    with tempfile.TemporaryDirectory() as tmp:
        write_data(Path(tmp) / "state.data", pos, vel, r, params, "granstat benchmark state")

        def run(n: int) -> float:
            deck = Path(tmp) / f"in.{n}"
            deck.write_text(deck_header(params, data="state.data") + f"thermo {max(n, 1)}\nrun {n}\n")
            t0 = time.perf_counter()
            subprocess.run([lmp, "-in", deck.name, "-log", "none", "-screen", "none"], cwd=tmp, check=True,
                           env=dict(os.environ, OMP_NUM_THREADS="1"))
            return time.perf_counter() - t0

        start_up = run(0) if subtract_start_up else 0.0
        return run(steps) - start_up


def lammps_executable() -> str | None:
    """The LAMMPS granstat runs (:func:`granstat.lammps.find_lmp`), or ``None`` if there is none."""
    try:
        return find_lmp()
    except PackingError:
        return None


def yardstick(lmp: str) -> float:
    """LAMMPS' particle-steps/s on :data:`YARDSTICK`, its start-up included (as
    :data:`LAMMPS_REFERENCE` was measured)."""
    ref, *gas = falling_gas(engine, paper_params(engine, YARDSTICK))
    return lammps_throughput(lmp, ref, gas, subtract_start_up=False)


def packings(params: PackingParams, seeds: int, stick=None) -> dict[str, float]:
    """Medians over ``seeds`` packings of the steps and the wall time; with ``stick`` (a
    function returning LAMMPS' particle-steps/s on :data:`YARDSTICK`), run after every
    :data:`YARDSTICK_EVERY` packings, also the median of each packing's wall time scaled by the
    yardstick run right after it (``scaled``) and the yardstick runs themselves."""
    rows, times, failed, pending, scaled, sticks = [], [], 0, [], [], []
    for s in range(seeds):
        t0 = time.perf_counter()
        try:
            pk = make_packing(params, seed=1000 + s)
        except PackingError as exc:
            print(f"    {params.protocol} seed {1000 + s}: {exc}", flush=True)
            failed += 1
            continue
        times.append(time.perf_counter() - t0)
        pending.append(times[-1])
        a = pk.attrs
        rows.append((a["steps"], a["fall_steps"], a["steps"] - a["fire_steps"] - a["fall_steps"], a["fire_steps"]))
        if stick and (len(pending) == YARDSTICK_EVERY or s == seeds - 1):
            sticks.append(stick())
            scaled += [t * sticks[-1] / LAMMPS_REFERENCE for t in pending]
            pending = []
    med = np.median(np.array(rows), axis=0) if rows else np.full(4, np.nan)
    return dict(steps=med[0], fall=med[1], settle=med[2], fire=med[3],
                wall=float(np.median(times)) if times else np.nan, failed=failed,
                scaled=float(np.median(scaled)) if scaled else np.nan, yardsticks=sticks)


def parse_overrides(items: list[str]) -> dict:
    """The ``key=value`` arguments as PackingParams keywords; a bad one exits with a one-line error."""
    try:
        return dict(parse_override(item) for item in items)
    except ValueError as exc:
        raise SystemExit(f"bench/engine.py: bad override {exc}") from None


def main() -> None:
    numbers = [a for a in sys.argv[1:] if "=" not in a]
    if len(numbers) > 2 or not all(a.isdigit() for a in numbers):
        raise SystemExit(f"bench/engine.py: expected [SEEDS] [MD_SEEDS] [key=value ...], got {' '.join(sys.argv[1:])!r}")
    seeds = int(numbers[0]) if numbers else 8
    md_seeds = int(numbers[1]) if len(numbers) > 1 else seeds
    try:
        params = paper_params(engine, parse_overrides([a for a in sys.argv[1:] if "=" in a]))
    except ValueError as exc:  # a value PackingParams does not allow
        raise SystemExit(f"bench/engine.py: {exc}") from None
    fall, throughput_states = states(params)  # both engines run the fall
    print(f"paper system: N={params.n}, radii {params.r_min}-{params.r_max}, width {params.width}, gas_spacing "
          f"{params.gas_spacing}, deposition {params.deposition}, fixed dt of the fall={fall.dt:.4g}, adaptive dt: {params.adaptive_dt} (cap "
          f"{params.dt_cap:.4g} for the stiffest contact possible, until the contacts present are measured), "
          f"FIRE dt_max={params.fire_dt_max:.4g}")
    print(f"numba compile time (no cache): {compile_time():.1f} s")
    lmp = lammps_executable()
    stick = None
    if lmp:
        def stick() -> float:
            return yardstick(lmp)

        print(f"yardstick: LAMMPS {stick():.3g} particle-steps/s on the falling lattice gas of spacing 1.25 "
              f"(the reference machine: {LAMMPS_REFERENCE:.2g})", flush=True)
    else:
        print("LAMMPS not installed (apt-get install lammps): no yardstick")
    for name, state in throughput_states.items():
        # REPEATS runs of each engine, interleaved, and the median of each: the VM's speed drifts
        # within a minute by more than the difference between two runs of one engine
        ours, theirs = [], []
        for _ in range(REPEATS):
            ours.append(granstat_throughput(fall, state))
            if lmp:
                theirs.append(lammps_throughput(lmp, fall, state))
        line = f"{name}: granstat {np.median(ours):.3g} particle-steps/s (1 thread, fixed dt, median of {REPEATS})"
        if lmp:
            ratios = np.array(ours) / np.array(theirs)
            line += (f"; LAMMPS {np.median(theirs):.3g}; granstat / LAMMPS = {np.median(ours) / np.median(theirs):.2f} "
                     f"(the {REPEATS} interleaved pairs: {', '.join(f'{x:.2f}' for x in ratios)})")
        print(line, flush=True)
    for protocol, n in (("fire", seeds), ("md", md_seeds)):
        if n == 0:
            continue
        r = packings(PackingParams(**{**params.to_dict(), "protocol": protocol}), n, stick)
        print(f"protocol {protocol:>4}: median {r['steps']:.0f} steps (deposit {r['fall']:.0f}, settle {r['settle']:.0f}, "
              f"FIRE {r['fire']:.0f}), {r['wall']:.2f} s per static packing ({n - r['failed']}/{n} static)", flush=True)
        if stick:
            print(f"    scaled to the reference machine (the yardstick at {LAMMPS_REFERENCE:.2g}; each packing by the "
                  f"yardstick run after it, {', '.join(f'{y:.3g}' for y in r['yardsticks'])}): "
                  f"{r['scaled']:.2f} s", flush=True)


if __name__ == "__main__":
    main()
