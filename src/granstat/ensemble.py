"""Ensembles of realizations: deterministic seeds and batches.

A realization's seed depends only on (base seed, ensemble name, realization
index), through :class:`numpy.random.SeedSequence`, so a packing does not
depend on the batch size or on which job produced it.
"""

from __future__ import annotations

import sys
import time
import zlib
from collections.abc import Callable, Iterator, Sequence

import numpy as np

from .engine import Packing, PackingError, PackingParams, make_packing


def realization_seed(ensemble: str, index: int, base_seed: int = 0) -> int:
    """64-bit seed of realization ``index`` of ``ensemble``."""
    if index < 0:
        raise ValueError(f"realization index must be >= 0, got {index}")
    key = zlib.crc32(ensemble.encode("utf-8"))
    ss = np.random.SeedSequence([int(base_seed), key, int(index)])
    return int(ss.generate_state(1, dtype=np.uint64)[0])


ENGINES = ("granstat", "lammps")
"""Packing engines: granstat's numba engine (:func:`granstat.engine.make_packing`) and LAMMPS
(:func:`granstat.lammps.make_packing_lammps`)."""


def packing_maker(engine: str = "granstat", friction: float = 0.0,
                  rolling_friction: float = 0.1) -> Callable[..., Packing]:
    """``make(params, seed, label=...)`` of one engine; friction (LAMMPS only) as in
    :class:`granstat.lammps.Friction`."""
    if engine == "granstat":
        if friction:
            raise ValueError("friction needs engine 'lammps' (granstat's engine is frictionless, as the paper)")
        return make_packing
    if engine == "lammps":
        from .lammps import Friction, find_lmp, make_packing_lammps

        lmp = find_lmp()
        fr = Friction(friction, rolling_friction) if friction else None
        return lambda params, seed, label="": make_packing_lammps(params, seed, label=label, friction=fr, lmp=lmp)
    raise ValueError(f"unknown engine {engine!r}; choose one of {ENGINES}")


def pack_realizations(params: PackingParams, ensemble: str, indices: Sequence[int], base_seed: int = 0,
                      progress: Callable[[str], None] | None = None,
                      make: Callable[..., Packing] = make_packing,
                      skip_failed: bool = False) -> Iterator[tuple[int, Packing]]:
    """Generate the packings ``indices`` of ``ensemble``, one at a time, with the
    engine ``make`` (:func:`packing_maker`).  A packing that misses the static
    criterion raises :class:`~granstat.packing.PackingError`, or, with
    ``skip_failed``, is reported through ``progress`` and left out."""
    for index in indices:
        seed = realization_seed(ensemble, index, base_seed)
        t0 = time.perf_counter()
        try:
            pk = make(params, seed, label=f"{ensemble}/{index:05d}")
        except PackingError as exc:
            if not skip_failed:
                raise
            if progress is not None:
                progress(f"{ensemble}/{index:05d}: SKIPPED, {exc}")
            continue
        if progress is not None:
            progress(f"{ensemble}/{index:05d}: {packing_summary(pk)}, {time.perf_counter() - t0:.2f} s")
        yield index, pk


def packing_summary(pk: Packing) -> str:
    """One line on how a packing came to rest (either engine)."""
    a = pk.attrs
    fire = f" ({a['fire_steps']} FIRE)" if a.get("fire_steps") else ""
    return (f"{a.get('engine', 'granstat')}: {a['steps']} steps{fire}, KE/N {a['kinetic_energy_per_particle']:.2e}, "
            f"residual {a['max_force_residual']:.2e}, {len(pk.contact_pairs)} contacts")


def stderr_progress(line: str) -> None:
    print(line, file=sys.stderr, flush=True)
