"""The paper system and its falling gas, as the engine's benchmarks time them, defined once.

``bench/engine.py`` times the package against LAMMPS on these states, ``bench/kernel_profile.py``
an instrumented copy of the package and ``bench/kernel_ab.py`` two copies side by side.  Each
passes its own ``granstat.engine`` module, so that the parameters are instances of that copy's
own :class:`PackingParams`.
"""

from __future__ import annotations

import dataclasses
from types import ModuleType

import numpy as np
from compare_protocols import load_ensembles

THROUGHPUT_STEPS = 20000
"""Steps of each throughput measurement: the falling gas is the first this many of its fall."""
GAS_SEED = 1
"""Seed of the falling gas's initial gas."""


def paper_params(engine: ModuleType, overrides: dict | None = None):
    """The paper system (the workflow's ``amorphous`` ensemble, config/config.yaml) as
    ``engine.PackingParams``, with ``overrides`` of its keys."""
    geometry, _ = load_ensembles()["amorphous"]
    return engine.PackingParams(**{**geometry, **(overrides or {})})


def falling_gas(engine: ModuleType, params) -> tuple:
    """``params`` with the ``fall`` deposition, and its initial gas (seed :data:`GAS_SEED`) as
    ``(position, velocity, radius)``: the falling gas is the first :data:`THROUGHPUT_STEPS` steps
    from it at the fall's fixed step."""
    fall = dataclasses.replace(params, deposition="fall")
    return (fall, *engine.initial_gas(fall, np.random.default_rng(GAS_SEED)))
