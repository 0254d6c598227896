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

from .engine import Packing, PackingParams, make_packing


def realization_seed(ensemble: str, index: int, base_seed: int = 0) -> int:
    """64-bit seed of realization ``index`` of ``ensemble``."""
    if index < 0:
        raise ValueError(f"realization index must be >= 0, got {index}")
    key = zlib.crc32(ensemble.encode("utf-8"))
    ss = np.random.SeedSequence([int(base_seed), key, int(index)])
    return int(ss.generate_state(1, dtype=np.uint64)[0])


def pack_realizations(params: PackingParams, ensemble: str, indices: Sequence[int], base_seed: int = 0,
                      progress: Callable[[str], None] | None = None) -> Iterator[tuple[int, Packing]]:
    """Generate the packings ``indices`` of ``ensemble``, one at a time."""
    for index in indices:
        seed = realization_seed(ensemble, index, base_seed)
        t0 = time.perf_counter()
        pk = make_packing(params, seed, label=f"{ensemble}/{index:05d}")
        if progress is not None:
            progress(f"{ensemble}/{index:05d}: {packing_summary(pk)}, {time.perf_counter() - t0:.2f} s")
        yield index, pk


def packing_summary(pk: Packing) -> str:
    """One line on how a packing from :func:`granstat.engine.make_packing` came to rest."""
    a = pk.attrs
    return (f"{a['steps']} steps ({a['fire_steps']} FIRE), KE/N {a['kinetic_energy_per_particle']:.2e}, "
            f"residual {a['max_force_residual']:.2e}, {len(pk.contact_pairs)} contacts")


def stderr_progress(line: str) -> None:
    print(line, file=sys.stderr, flush=True)
