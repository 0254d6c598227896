"""Where the packing kernel's time goes: clock reads around each part of its stepping loop.

`granstat.kernels.run` carries no timers (they would cost the loop), so this script copies the
package into a temporary directory, inserts reads of the CPU's cycle counter
(``llvm.readcyclecounter``) around each part of the loop and inside the Verlet-list build, and
runs that copy with a numba cache of its own (so the first run compiles, ~1 min).  The timers
read the clock and add to counters; they change no arithmetic, and the script checks that the
instrumented copy gives the same bits as the package itself on the falling gas.

Prints, on one thread:
  * the falling gas (the paper system's first 20000 steps of the ``fall`` deposition at its fixed
    step, the state ``bench/engine.py`` times against LAMMPS);
  * ``FED`` packings of the paper config (its ``feed`` deposition, seeds 1000...), summed;

and for each, the share of the loop's time of: the force pass (``force``), the full Verlet-list
builds (``build``, with the build's own parts per build: everything before the scans, and the
scans of the slow grains, the fast ones and those of the free-fall frame, with how many of each),
the re-listings (``relist``), the half kick, drift and reach tests (``drift``), finding the grains
beyond their reach and the rebuild's triggers (``over``), the contact-list compactions
(``compact``), the second half kick (``kick``), the adaptive step (``adapt``), the feed's
bookkeeping (``book``), FIRE's velocity mixing (``fire``) and the static checks (``check``);
what called each full build (the free-fall frame's margin, more grains beyond their reach than a
re-listing takes, a re-listing that hit its limits); the pairs per force call and how many of
them touch; and how the force calls' time splits into the gather of the pairs' separations, the
contact law and the sums per grain (:func:`granstat.kernels.forces`).  The pair count is taken by
a loop of this script's own, timed apart and left out of every share.

The shares include the clock reads themselves, whose cost the script measures and prints (11 ns a
read here, ~2.5 % of the loop and ~6 % of a full build, which reads the clock once a grain).
Usage: python bench/kernel_profile.py [FED]   (default 4; 0 for the falling gas only)
"""

from __future__ import annotations

import hashlib
import os
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src"

PARTS = ("force", "build", "relist", "drift", "over", "compact", "kick", "adapt", "book", "fire", "check")
"""The parts of the stepping loop timed, in the order printed (the module docstring)."""
COUNTERS = ("total", "count", "why_margin", "why_over", "why_relist", "pairs_forced", "pairs_touch")

_TIMER = '''
from llvmlite import ir as _ir
from numba.core import cgutils as _cgutils, types as _types
from numba.core.extending import intrinsic as _intrinsic


@_intrinsic
def _clock(typingctx):
    """The CPU's cycle counter (bench/kernel_profile.py)."""
    def codegen(context, builder, signature, args):
        fn = _cgutils.get_or_insert_function(builder.module, _ir.FunctionType(_ir.IntType(64), []),
                                             "llvm.readcyclecounter")
        return builder.call(fn, [])
    return _types.int64(), codegen


@numba.njit
def _clock_cost(reads):
    """Counter ticks per read of :func:`_clock`, from ``reads`` reads in a row."""
    t0 = _clock()
    last = t0
    for _ in range(reads):
        last = _clock()
    return (last - t0) / reads
'''

# (anchor, replacement): each anchor must occur exactly once in granstat/kernels.py
EDITS = [
    ("import numba\n", "import numba\n" + _TIMER),
    ('    ("stop", np.int64),\n])',
     '    ("stop", np.int64),\n' + "".join(f'    ("t_{k}", np.int64),\n' for k in PARTS + COUNTERS) + "])"),
    # the build's own parts go into slots 1.. of the Verlet list's n_tail (only slot 0 is read)
    ("np.array([0.0, np.inf]),\n                      np.zeros(1, np.int64))",
     "np.array([0.0, np.inf]),\n                      np.zeros(16, np.int64))"),
    ("    x, z, vx, vz, r = g.x, g.z, g.vx, g.vz, g.radius\n    reach = nb.reach\n    n = x.shape[0]\n    r_max = 0.0\n",
     "    _tb = _clock()\n    x, z, vx, vz, r = g.x, g.z, g.vx, g.vz, g.radius\n    reach = nb.reach\n    n = x.shape[0]\n"
     "    r_max = 0.0\n"),
    # the force call's own parts (gather, contact law, sums) into slots 10-12 of the list's n_tail
    # (the contact list's too: its slots are added to the Verlet list's on return)
    ("nb.in_frame, np.array([0.0, np.inf]), np.zeros(1, np.int64))",
     "nb.in_frame, np.array([0.0, np.inf]), np.zeros(16, np.int64))"),
    ("    w = nb.work\n    _pair_separations(", "    w = nb.work\n    _tf = _clock()\n    _pair_separations("),
    ("    _pair_forces(w[0], w[1], w[2]", "    _tg = _clock()\n    nb.n_tail[10] += _tg - _tf\n    _pair_forces(w[0], w[1], w[2]"),
    ("    _sum_pair_forces(g.z,", "    _tf = _clock()\n    nb.n_tail[11] += _tf - _tg\n    _sum_pair_forces(g.z,"),
    ("        _sum_tail_forces(nb.start[g.x.shape[0]], nb.n_tail[0], nb.i, nb.j, w[3], w[4], fx, fz)\n",
     "        _sum_tail_forces(nb.start[g.x.shape[0]], nb.n_tail[0], nb.i, nb.j, w[3], w[4], fx, fz)\n"
     "    nb.n_tail[12] += _clock() - _tf\n"),
    ("    nb.n_tail[0] = 0\n    # above[c]", "    prof = nb.n_tail.copy()\n    nb.n_tail[0] = 0\n    # above[c]"),
    ("    for i in range(n):\n        nb.start[i] = k\n        above[cz[i] * ncx + cx[i]] -= np.uint64(1)\n",
     "    prof[1] += _clock() - _tb\n    _tp = _clock()\n    cat = 0\n    for i in range(n):\n        _tq = _clock()\n"
     "        prof[2 + cat] += _tq - _tp\n        _tp = _tq\n        nb.start[i] = k\n"
     "        above[cz[i] * ncx + cx[i]] -= np.uint64(1)\n"),
    ("        if in_frame[i] != 0.0:\n            # falling with the gas",
     "        cat = 2 if in_frame[i] != 0.0 else (1 if fast_i else 0)\n        prof[6 + cat] += 1\n"
     "        if in_frame[i] != 0.0:\n            # falling with the gas"),
    ("    nb.start[n] = k\n    return k, cells",
     "    prof[2 + cat] += _clock() - _tp\n    nb.n_tail[1:] = prof[1:]\n    nb.start[n] = k\n    return k, cells"),
    # the stepping loop
    ("    status = _STEP_CAP\n    while st.steps < s.max_steps:\n",
     "    status = _STEP_CAP\n    _tt = _clock()\n    while st.steps < s.max_steps:\n"),
    ("            if st.phase == _PHASE_MD:\n                if not s.adaptive_dt:",
     "            _t2 = _clock()\n            if st.phase == _PHASE_MD:\n                if not s.adaptive_dt:"),
    ("            # --- velocity Verlet: half kick, drift ---\n",
     "            st.t_adapt += _clock() - _t2\n            # --- velocity Verlet: half kick, drift ---\n"),
    ("            if st.carried > 0:\n                st.feed_drop += dt * s.feed_speed\n",
     "            _t1 = _clock()\n            if st.carried > 0:\n                st.feed_drop += dt * s.feed_speed\n"),
    ("            if abs(frame_dz) > frame_margin:\n                need = True  # every pair of the two frames\n",
     "            st.t_drift += _clock() - _t1\n            _t1 = _clock()\n            if abs(frame_dz) > frame_margin:\n"
     "                need = True  # every pair of the two frames\n                st.t_why_margin += 1\n"),
    ("            elif beyond:\n                need = True\n",
     "            elif beyond:\n                need = True\n                st.t_why_over += not need_before_over\n"),
    ("            n_over = 0\n            if beyond and not need and s.relist:",
     "            n_over = 0\n            need_before_over = need\n            if beyond and not need and s.relist:"),
    ("            if n_over > 0 and not need:\n",
     "            st.t_over += _clock() - _t1\n            if n_over > 0 and not need:\n"),
    ("                if (s.relist and n_over <= RELIST_MAX\n",
     "                _t1 = _clock()\n                if (s.relist and n_over <= RELIST_MAX\n"),
    ("                    st.relists += 1\n", "                    st.relists += 1\n                    st.t_relist += _clock() - _t1\n"),
    ("                else:\n                    need = True\n            elif n_over > 0:\n                need = True\n",
     "                else:\n                    st.t_relist += _clock() - _t1\n                    need = True\n"
     "                    if n_over > RELIST_MAX or not s.relist:\n                        st.t_why_over += 1\n"
     "                    else:\n                        st.t_why_relist += 1\n"
     "            elif n_over > 0:\n                need = True\n"),
    ("            if need:\n                _place_carried(z, feed, st.feed_drop, n_live, n)\n",
     "            if need:\n                _t1 = _clock()\n                _place_carried(z, feed, st.feed_drop, n_live, n)\n"),
    ("                stale = on_contacts or st.rebuilds % CONTACT_RETEST == 0\n",
     "                stale = on_contacts or st.rebuilds % CONTACT_RETEST == 0\n                st.t_build += _clock() - _t1\n"),
    ("            if stale:\n                on_contacts = contact_list(g, nb, near, dt, x_near, z_near, near2, frame_vz)\n",
     "            if stale:\n                _t1 = _clock()\n"
     "                on_contacts = contact_list(g, nb, near, dt, x_near, z_near, near2, frame_vz)\n"
     "                st.t_compact += _clock() - _t1\n"),
    ("        # FIRE minimises the conservative energy: no viscous term in that phase\n        md = st.phase == _PHASE_MD\n",
     "        # FIRE minimises the conservative energy: no viscous term in that phase\n        md = st.phase == _PHASE_MD\n"
     "        _t1 = _clock()\n"),
    ("        n_kick = n\n",
     "        st.t_force += _clock() - _t1\n        _t1 = _clock()\n        _l = near if on_contacts else nb\n"
     "        _np = _l.start[n] + _l.n_tail[0]\n        st.t_pairs_forced += _np\n        for _k in range(_np):\n"
     "            if _l.work[3, _k] != 0.0 or _l.work[4, _k] != 0.0:\n                st.t_pairs_touch += 1\n"
     "        st.t_count += _clock() - _t1\n        _t1 = _clock()\n        n_kick = n\n"),
    ("        for i in range(n_kick):\n", "        st.t_book += _clock() - _t1\n        _t1 = _clock()\n        for i in range(n_kick):\n"),
    ("        frame_vz -= 0.5 * dt * _GRAVITY\n        st.steps += 1\n",
     "        frame_vz -= 0.5 * dt * _GRAVITY\n        st.t_kick += _clock() - _t1\n        st.steps += 1\n"),
    ("        # --- FIRE velocity mixing ---\n", "        # --- FIRE velocity mixing ---\n        _t1 = _clock()\n"),
    ("        # --- checks ---\n", "        st.t_fire += _clock() - _t1\n        # --- checks ---\n        _t1 = _clock()\n"),
    ("        if st.steps % STOP_EVERY == 0 and st.stop != 0:",
     "        st.t_check += _clock() - _t1\n        if st.steps % STOP_EVERY == 0 and st.stop != 0:"),
    ("    _place_carried(z, feed, st.feed_drop, n_live, n)\n    st.dt = dt\n",
     "    st.t_total += _clock() - _tt\n    nb.n_tail[10:13] += near.n_tail[10:13]\n"
     "    _place_carried(z, feed, st.feed_drop, n_live, n)\n    st.dt = dt\n"),
]


def instrumented(source: str) -> str:
    """``granstat/kernels.py`` with the clock reads of :data:`EDITS`; raises ``ValueError`` naming
    the first anchor that is not in ``source`` exactly once (the kernel has changed: update it)."""
    for anchor, replacement in EDITS:
        count = source.count(anchor)
        if count != 1:
            first = anchor.strip().splitlines()[0]
            raise ValueError(f"the anchor {first!r} occurs {count} times in kernels.py, not once")
        source = source.replace(anchor, replacement)
    return source


READS_PER_STEP = 26
"""Clock reads of the instrumented loop in a step without a build or a re-listing (:data:`EDITS`);
a full build adds one per grain and three."""


def _report(label: str, states: list, builds_parts, wall: float, calls: int, read_ticks: float) -> None:
    """Print the shares of the loop's time of the kernel states ``states`` (summed), the build's
    parts (the Verlet lists' ``n_tail`` slots), and what called the full builds; ``wall`` is the
    loop's time in seconds, ``calls`` the kernel calls (each starts with a full build) and
    ``read_ticks`` the cost of one clock read in counter ticks."""
    import numpy as np

    tot = sum(int(st["t_total"]) - int(st["t_count"]) for st in states)
    part = {k: sum(int(st[f"t_{k}"]) for st in states) for k in PARTS}
    get = {k: sum(int(st[k]) for st in states) for k in ("steps", "rebuilds", "relists", "compactions")}
    why = {k: sum(int(st[f"t_why_{k}"]) for st in states) for k in ("margin", "over", "relist")}
    us = wall / tot * 1e6  # microseconds per cycle-counter tick
    print(f"{label}: {wall:.3f} s in the loop, {get['steps']} steps, {get['rebuilds']} full builds, "
          f"{get['relists']} re-listings, {get['compactions']} compactions")
    print("    " + ", ".join(f"{k} {part[k] / tot * 100:.1f} %" for k in PARTS)
          + f", the rest {(tot - sum(part.values())) / tot * 100:.1f} %")
    b = max(get["rebuilds"], 1)
    p = np.sum(builds_parts, axis=0)
    print(f"    per full build {part['build'] / b * us:.0f} us: before the scans {p[1] / b * us:.0f} us; scans of the "
          f"slow grains {p[2] / b * us:.0f} us ({p[6] / b:.0f} grains), the fast {p[3] / b * us:.0f} us ({p[7] / b:.0f}), "
          f"the free-fall frame's {p[4] / b * us:.0f} us ({p[8] / b:.0f}); per re-listing "
          f"{part['relist'] / max(get['relists'], 1) * us:.1f} us, per compaction "
          f"{part['compact'] / max(get['compactions'], 1) * us:.1f} us, the force pass {part['force'] / get['steps'] * us:.2f} us a step")
    other = get["rebuilds"] - calls - sum(why.values())
    print(f"    full builds called by the free-fall frame's margin {why['margin']}, by grains beyond their reach "
          f"(more than a re-listing takes, or without re-listing) {why['over']}, by a re-listing at its limits "
          f"{why['relist']}, by the feed {other}, and {calls} to start")
    forced = sum(int(st["t_pairs_forced"]) for st in states)
    touch = sum(int(st["t_pairs_touch"]) for st in states)
    print(f"    pairs per force call {forced / get['steps']:.0f}, touching {touch / get['steps']:.0f} "
          f"({touch / max(forced, 1) * 100:.0f} %), {part['force'] * us * 1e3 / max(forced, 1):.2f} ns a listed pair "
          f"(the per-grain sums, wall and gravity included)")
    split = p[10:13] / max(int(np.sum(p[10:13])), 1) * 100
    print(f"    of the force calls' time (the static checks' calls included): the gather {split[0]:.0f} %, the contact "
          f"law {split[1]:.0f} %, the sums per grain (weight and wall included) {split[2]:.0f} %")
    reads = READS_PER_STEP * get["steps"] + sum(int(p[6] + p[7] + p[8]) for p in builds_parts) + 3 * get["rebuilds"]
    print(f"    the clock reads themselves: {read_ticks * us * 1e3:.0f} ns each, ~{reads * read_ticks / tot * 100:.1f} % of the "
          f"loop (in the shares above; ~{read_ticks * us * (p[6] + p[7] + p[8]) / b:.0f} us of each full build)", flush=True)


def _run_profile(fed: int) -> None:
    """In the interpreter that imports the instrumented copy: run and print."""
    import time

    import numpy as np
    from _states import THROUGHPUT_STEPS, falling_gas, paper_params

    from granstat import engine, kernels

    paper = paper_params(engine)
    fall, pos, vel, r = falling_gas(engine, paper)

    def run_falling_gas(steps):
        g = engine._grains(pos, vel, r, fall)
        settings = engine.kernel_settings(fall, dt=fall.dt, max_steps=steps, static_criterion=False)
        state = kernels.new_state(fall.dt, 0.0)
        nb = kernels.verlet_buffers(r.size, 32 * r.size)
        t0 = time.perf_counter()
        kernels.run(g, nb, settings, state, kernels.no_feed(r.size))
        return time.perf_counter() - t0, state[0], nb, g

    run_falling_gas(10)  # compiled
    read_ticks = kernels._clock_cost(1_000_000)
    wall, st, nb, g = run_falling_gas(THROUGHPUT_STEPS)
    loop = wall * (1 - int(st["t_count"]) / int(st["t_total"]))
    digest = hashlib.sha256(np.concatenate([g.x, g.z, g.vx, g.vz]).tobytes()).hexdigest()
    _report(f"falling gas (the first {THROUGHPUT_STEPS} steps of the fall deposition, fixed step)", [st], [nb.n_tail.copy()], loop, 1, read_ticks)
    print(f"FALLING-GAS-BITS {digest}", flush=True)
    if fed == 0:
        return
    states, parts, walls = [], [], []
    original = engine._run

    def recording_run(grains, settings, state, capacity, feed=None):
        feed = kernels.no_feed(grains.x.size) if feed is None else feed
        while True:
            nb = kernels.verlet_buffers(grains.x.size, capacity)
            t0 = time.perf_counter()
            status = kernels.run(grains, nb, settings, state, feed)
            walls.append((time.perf_counter() - t0) * (1 - int(state[0]["t_count"]) / max(int(state[0]["t_total"]), 1)))
            parts.append(nb.n_tail.copy())
            if status != kernels.Status.NB_OVERFLOW:
                states.append(state[0].copy())
                return engine.Status(status)
            capacity *= 2

    engine._run = recording_run
    try:
        for seed in range(1000, 1000 + fed):
            engine.make_packing(paper, seed)
    finally:
        engine._run = original
    _report(f"fed packings of the paper config (seeds 1000-{999 + fed}, summed)", states, parts, sum(walls), len(walls), read_ticks)


def _plain_bits() -> str:
    """The falling gas's final state from the package itself (not the copy), for the bit check."""
    code = ("import hashlib, numpy as np, sys; sys.path.insert(0, 'bench');"
            "from _states import THROUGHPUT_STEPS, falling_gas, paper_params; from granstat import engine;"
            "p, pos, vel, r = falling_gas(engine, paper_params(engine));"
            "x, v = engine.simulate(pos, vel, r, p, THROUGHPUT_STEPS);"
            "print(hashlib.sha256(np.concatenate([x[:, 0], x[:, 1], v[:, 0], v[:, 1]]).tobytes()).hexdigest())")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True,
                         cwd=Path(__file__).resolve().parent.parent)
    return out.stdout.strip().splitlines()[-1]


def main() -> None:
    args = sys.argv[1:]
    if len(args) > 1 or (args and not args[0].isdigit()):
        raise SystemExit(f"bench/kernel_profile.py: expected [FED] (a number of fed packings), got {' '.join(args)!r}")
    fed = int(args[0]) if args else 4
    if os.environ.get("GRANSTAT_PROFILE_CHILD"):
        _run_profile(fed)
        return
    try:
        source = instrumented((SRC / "granstat" / "kernels.py").read_text())
    except ValueError as exc:
        raise SystemExit(f"bench/kernel_profile.py: {exc}") from None
    with tempfile.TemporaryDirectory(prefix="granstat-profile-") as tmp:
        shutil.copytree(SRC / "granstat", Path(tmp) / "granstat", ignore=shutil.ignore_patterns("__pycache__"))
        (Path(tmp) / "granstat" / "kernels.py").write_text(source)
        env = dict(os.environ, GRANSTAT_PROFILE_CHILD="1", PYTHONPATH=tmp,
                   NUMBA_CACHE_DIR=str(Path(tmp) / "numba-cache"))
        print("compiling the instrumented kernels (a numba cache of their own) ...", flush=True)
        out = subprocess.run([sys.executable, __file__, str(fed)], env=env, cwd=Path(__file__).resolve().parent,
                             capture_output=True, text=True)
    if out.returncode != 0:
        sys.stderr.write(out.stderr)
        raise SystemExit(f"bench/kernel_profile.py: the instrumented run failed (exit {out.returncode})")
    lines = out.stdout.splitlines()
    bits = [ln.split()[-1] for ln in lines if ln.startswith("FALLING-GAS-BITS")]
    print("\n".join(ln for ln in lines if not ln.startswith("FALLING-GAS-BITS")))
    same = bits and bits[0] == _plain_bits()
    print("the instrumented falling gas gives the same bits as the package: " + ("yes" if same else "NO"))


if __name__ == "__main__":
    main()
