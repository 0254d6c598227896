"""Packing-engine benchmark on the paper system (1180 particles, radii 0.4-0.6, width 24).

Prints, on one thread:
  * numba compile time (first call, cache disabled for the measurement);
  * MD throughput in particle-steps per second on the depositing gas;
  * steps and wall time per static packing, median over SEEDS seeds, for `fire` and `md`;
  * where LAMMPS (`lmp`, Debian package `lammps`) is installed: the same system in LAMMPS
    (pair_style granular hertz + viscoelastic damping, fix wall/gran, fix enforce2d), its
    throughput and the ratio to granstat, measured in the same run, and the per-packing wall
    times scaled to the machine the targets were set on (LAMMPS as the yardstick).

Usage: python bench/engine.py [SEEDS] [MD_SEEDS]
"""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from granstat import units
from granstat.engine import PackingError, PackingParams, initial_gas, make_packing, simulate

PAPER = PackingParams(n=1180, r_min=0.4, r_max=0.6, width=24.0, deformation=1e-3)

LAMMPS_REFERENCE = 1.1e7
"""LAMMPS particle-steps/s on this system on one core of the reference machine on which the
performance targets in the README were set.  Wall times are also printed scaled to that speed, with LAMMPS, measured in the
same run, as the yardstick: the speed of a shared virtual machine drifts by 30-40 % from day
to day (LAMMPS itself measured 8.3e6 and 1.14e7 here on two days)."""


def compile_time() -> float:
    """Time the first call of the kernels in a fresh interpreter without the cache."""
    code = ("import time; t=time.perf_counter(); from granstat.engine import PackingParams, make_packing; "
            "make_packing(PackingParams(n=20, width=5.0), 0); print(time.perf_counter()-t)")
    env = dict(os.environ, NUMBA_CACHE_DIR=tempfile.mkdtemp(prefix="nbcache-"))
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True)
    return float(out.stdout.strip())


def md_throughput(steps: int = 20000) -> float:
    """Particle-steps per second of plain MD on the paper system (deposition phase)."""
    rng = np.random.default_rng(1)
    pos, vel, r = initial_gas(PAPER, rng)
    simulate(pos, vel, r, PAPER, 10)  # warm
    t0 = time.perf_counter()
    simulate(pos, vel, r, PAPER, steps)
    return PAPER.n * steps / (time.perf_counter() - t0)


def packings(protocol: str, seeds: int) -> tuple[float, float, int]:
    params = PackingParams(**{**PAPER.to_dict(), "protocol": protocol})
    steps, times, failed = [], [], 0
    for s in range(seeds):
        t0 = time.perf_counter()
        try:
            pk = make_packing(params, seed=1000 + s)
        except PackingError as exc:
            print(f"    {protocol} seed {1000 + s}: {exc}", flush=True)
            failed += 1
            continue
        times.append(time.perf_counter() - t0)
        steps.append(pk.attrs["steps"])
    return float(np.median(steps)) if steps else np.nan, float(np.median(times)) if times else np.nan, failed


LAMMPS_INPUT = """\
units lj
dimension 2
atom_style sphere
boundary p f p
comm_modify vel yes
read_data {data}
pair_style granular
pair_coeff * * hertz {kn:.10g} {eta:.10g} damping viscoelastic tangential linear_nohistory 0.0 0.0
fix grav all gravity 1.0 vector 0 -1 0
fix nve all nve/sphere disc
fix wall all wall/gran granular hertz {kn:.10g} {eta:.10g} damping viscoelastic tangential linear_nohistory 0.0 0.0 yplane 0.0 NULL
fix 2d all enforce2d
neighbor {skin} bin
neigh_modify delay 0 every 1 check yes
timestep {dt:.10g}
thermo {steps}
run {steps}
"""


def lammps_throughput(lmp: str, steps: int = 20000) -> float:
    """Particle-steps per second of LAMMPS on the same deposition (same gas, dt, skin)."""
    rng = np.random.default_rng(1)
    pos, vel, r = initial_gas(PAPER, rng)
    m = units.mass_of_radius(r)
    with tempfile.TemporaryDirectory() as tmp:
        data = Path(tmp) / "gas.data"
        top = PAPER.gas_height * 2.0 + 50.0
        lines = ["granstat gas", "", f"{PAPER.n} atoms", "1 atom types", "",
                 f"0 {PAPER.width} xlo xhi", f"-1 {top} ylo yhi", "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
        for i in range(PAPER.n):  # 2D LAMMPS: density is mass per area
            lines.append(f"{i + 1} 1 {2 * r[i]:.12g} {m[i] / (np.pi * r[i] ** 2):.12g} {pos[i, 0]:.12g} {pos[i, 1]:.12g} 0")
        lines += ["", "Velocities", ""]
        lines += [f"{i + 1} {vel[i, 0]:.12g} {vel[i, 1]:.12g} 0 0 0 0" for i in range(PAPER.n)]
        data.write_text("\n".join(lines) + "\n")
        # F = k_N sqrt(R) delta^3/2 with k_N = 4E*/3; LAMMPS' viscoelastic damping is
        # eta_n0 a m_eff, matched to granstat's k_n A a at the mean pair mass m_eff = 1/2
        kn = 4.0 / 3.0 * PAPER.e_star
        eta = kn * PAPER.damping_time / 0.5
        inp = Path(tmp) / "in.granstat"
        inp.write_text(LAMMPS_INPUT.format(data=data, kn=kn, eta=eta, skin=PAPER.skin, dt=PAPER.dt, steps=steps))
        t0 = time.perf_counter()
        subprocess.run([lmp, "-in", str(inp), "-log", "none", "-screen", "none"], cwd=tmp, check=True,
                       env=dict(os.environ, OMP_NUM_THREADS="1"))
        elapsed = time.perf_counter() - t0
    return PAPER.n * steps / elapsed


def main() -> None:
    seeds = int(sys.argv[1]) if len(sys.argv) > 1 else 8
    md_seeds = int(sys.argv[2]) if len(sys.argv) > 2 else seeds
    print(f"paper system: N={PAPER.n}, radii {PAPER.r_min}-{PAPER.r_max}, width {PAPER.width}, "
          f"dt={PAPER.dt:.4g}, FIRE dt_max={PAPER.fire_dt_max:.4g}")
    print(f"numba compile time (no cache): {compile_time():.1f} s")
    ours = md_throughput()
    print(f"granstat MD throughput, 1 thread: {ours:.3g} particle-steps/s")
    lmp = shutil.which("lmp") or shutil.which("lmp_serial")
    theirs = None
    if lmp:
        theirs = lammps_throughput(lmp)
        print(f"LAMMPS ({lmp}) same system, 1 process: {theirs:.3g} particle-steps/s; "
              f"granstat / LAMMPS = {ours / theirs:.2f}")
    else:
        print("LAMMPS not installed (apt-get install lammps): no cross-check")
    for protocol, n in (("fire", seeds), ("md", md_seeds)):
        if n == 0:
            continue
        steps, wall, failed = packings(protocol, n)
        print(f"protocol {protocol:>4}: median {steps:.0f} steps, {wall:.2f} s per static packing "
              f"({n - failed}/{n} static)", flush=True)
        if theirs:
            print(f"    scaled to the reference machine (LAMMPS {LAMMPS_REFERENCE:.2g} particle-steps/s): "
                  f"{wall * theirs / LAMMPS_REFERENCE:.2f} s", flush=True)


if __name__ == "__main__":
    main()
