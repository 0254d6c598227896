"""A static packing: the record the engines make and the analysis reads, and its force balance.

:class:`Packing` is the in-memory form of the ``granstat.packings`` record (``docs/packing-format.md``;
units and conventions of :mod:`granstat.units`).  Every source of packings -- granstat's engine
(:mod:`granstat.engine`), LAMMPS (:mod:`granstat.lammps`), the importers
(:mod:`granstat.importers`), the HDF5 files (:mod:`granstat.io`) -- gives one, and everything
downstream reads only this.  The module needs numpy alone, so that the analysis loads without
the engine's numba kernels.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from . import units


class PackingError(RuntimeError):
    """A packing did not reach the static criterion, or the run blew up (either engine)."""


class NotStaticError(ValueError):
    """A packing's stored forces do not balance (:func:`check_static`)."""


STATIC_TOLERANCE = 1e-3
"""Largest force residual ``|net force| / (m g)`` of a particle (:func:`net_force_residual`) of a
packing that the importers and the analysis accept as static.  granstat's engine stops at a
residual of ~1e-9; a packing whose contact forces have the wrong sign reads ~100."""


@dataclass(frozen=True)
class Packing:
    """A static packing and its contact forces (the ``granstat.packings`` record;
    units of :mod:`granstat.units`, format in ``docs/packing-format.md``).

    ``contact_force[k]`` is the force exerted ON ``contact_pairs[k, 0]``
    BY ``contact_pairs[k, 1]``; ``wall_force[k]`` is the upward force of the
    wall on ``wall_particles[k]``; ``width`` is the period of the box in ``x``.
    ``attrs`` is optional provenance (engine, seed, protocol, steps, softness,
    residual, ...): what the packing *is* never depends on it.
    """

    position: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    contact_pairs: np.ndarray
    contact_force: np.ndarray
    wall_particles: np.ndarray
    wall_force: np.ndarray
    width: float
    attrs: dict = field(default_factory=dict)
    wall_force_x: np.ndarray | None = None
    """Horizontal (friction) force of the wall on ``wall_particles``; ``None``
    for a frictionless floor, granstat's and the paper's."""

    @property
    def n(self) -> int:
        return int(self.radius.shape[0])


def net_force_residual(packing: Packing) -> np.ndarray:
    """|sum of stored contact and wall forces + m g| / (m g) per particle:
    the force balance of a static packing, from its stored forces alone."""
    n = packing.n
    f = np.zeros((n, 2))
    f[:, 1] -= packing.mass * units.GRAVITY
    i, j = packing.contact_pairs[:, 0], packing.contact_pairs[:, 1]
    np.add.at(f, i, packing.contact_force)
    np.add.at(f, j, -packing.contact_force)
    np.add.at(f[:, 1], packing.wall_particles, packing.wall_force)
    if packing.wall_force_x is not None:
        np.add.at(f[:, 0], packing.wall_particles, packing.wall_force_x)
    return np.hypot(f[:, 0], f[:, 1]) / (packing.mass * units.GRAVITY)


def check_static(packing: Packing, tolerance: float = STATIC_TOLERANCE) -> None:
    """Raise :class:`NotStaticError` unless every particle's stored forces balance to within
    ``tolerance`` of its weight: the analysis of Secs. II-V (the weights of Eq. defweight, the
    wall forces) presupposes a static packing."""
    residual = net_force_residual(packing)
    k = int(np.argmax(residual))
    if residual[k] > tolerance:
        raise NotStaticError(f"not static: worst force residual {residual[k]:.3g} m g (particle {k}) exceeds "
                             f"{tolerance:g}")
