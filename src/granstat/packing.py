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


class GeometryError(ValueError):
    """A packing's contacts contradict its positions and radii (:func:`check_contact_geometry`)."""


CONTACT_TOLERANCE = 0.02
"""Largest accepted mismatch between a packing's contacts and its geometry, as a fraction of a
pair's ``r_i + r_j`` (:func:`check_contact_geometry`): a pair with a force no further apart than
``(1 + tol) (r_i + r_j)``, and a pair without one no closer than ``(1 - tol) (r_i + r_j)``.  The
paper's particles overlap by ~0.1 % of a diameter (the most loaded ~1.5 %), so 2 % leaves room for
positions printed to 6 digits and for measured (experimental) positions, while a wrong box width,
length unit or radius column breaks it by far: half the period stacks particles 97 % into each
other, radii given as diameters overlap every neighbour by half."""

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


def overlapping_pairs(position: np.ndarray, radius: np.ndarray, width: float) -> np.ndarray:
    """Every pair ``(i, j)``, ``i < j``, whose discs overlap (centre distance below ``r_i + r_j``,
    periodic in ``x`` with period ``width``), shape (M, 2), sorted.  numpy alone (the analysis
    loads no numba): the particles sorted by height, each tested against those that follow it
    within ``2 r_max`` in height, as flat arrays of candidate pairs, ~1e6 at a time."""
    n = radius.shape[0]
    order = np.argsort(position[:, 1], kind="stable")
    xs, zs, rs = position[order, 0], position[order, 1], radius[order]
    reach = 2.0 * float(radius.max()) if n else 0.0
    after = np.searchsorted(zs, zs + reach, side="left") - np.arange(n) - 1  # candidates after each
    starts = np.cumsum(after) - after
    found = [np.zeros((0, 2), np.int64)]
    lo = 0
    while lo < n:
        hi = int(np.searchsorted(starts, starts[lo] + 1_000_000, side="left"))
        hi = max(hi, lo + 1)
        counts = after[lo:hi]
        a = np.repeat(np.arange(lo, hi), counts)
        b = a + 1 + np.arange(a.size) - np.repeat(starts[lo:hi] - starts[lo], counts)
        dx = units.minimum_image(xs[b] - xs[a], width)
        dz = zs[b] - zs[a]
        s = rs[a] + rs[b]
        hit = dx * dx + dz * dz < s * s
        found.append(np.sort(np.column_stack([order[a[hit]], order[b[hit]]]), axis=1))
        lo = hi
    pairs = np.concatenate(found).astype(np.int64)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _distances(position: np.ndarray, pairs: np.ndarray, width: float) -> np.ndarray:
    """Centre distance of each pair (periodic in ``x``)."""
    d = position[pairs[:, 1]] - position[pairs[:, 0]]
    return np.hypot(units.minimum_image(d[:, 0], width), d[:, 1])


def check_contact_geometry(packing: Packing, tolerance: float = CONTACT_TOLERANCE,
                           labels: np.ndarray | None = None) -> None:
    """Raise :class:`GeometryError` unless the contacts agree with the geometry to ``tolerance``
    (:data:`CONTACT_TOLERANCE`): every pair with a force touches, and every two overlapping
    particles push (an overlap of repulsive particles always does).  The message names the
    worst pair (by index, or by ``labels[index]``: a source's own ids), with its distance and
    ``r_i + r_j``."""
    pos, rad, w = packing.position, packing.radius, packing.width
    name = (lambda i: i) if labels is None else (lambda i: labels[i])
    cp = packing.contact_pairs.astype(np.int64)
    if cp.shape[0]:
        dist = _distances(pos, cp, w)
        reach = rad[cp[:, 0]] + rad[cp[:, 1]]
        gap = dist / reach - 1.0
        k = int(np.argmax(gap))
        if gap[k] > tolerance:
            raise GeometryError(f"particles {name(cp[k, 0])} and {name(cp[k, 1])} have a contact force but are {dist[k]:.6g} d "
                                f"apart, {100 * gap[k]:.3g} % beyond their radii ({reach[k]:.6g} d)")
    near = overlapping_pairs(pos, rad, w)
    if near.shape[0]:
        n = np.int64(packing.n)
        listed = np.isin(near[:, 0] * n + near[:, 1], cp[:, 0] * n + cp[:, 1])
        overlap = np.where(listed, 0.0, 1.0 - _distances(pos, near, w) / (rad[near[:, 0]] + rad[near[:, 1]]))
        k = int(np.argmax(overlap))
        if overlap[k] > tolerance:
            raise GeometryError(f"particles {name(near[k, 0])} and {name(near[k, 1])} overlap by {100 * overlap[k]:.3g} % of their "
                                f"radii's sum with no force between them")


def check_static(packing: Packing, tolerance: float = STATIC_TOLERANCE) -> None:
    """Raise :class:`NotStaticError` unless every particle's stored forces balance to within
    ``tolerance`` of its weight: the analysis of Secs. II-V (the weights of Eq. defweight, the
    wall forces) presupposes a static packing."""
    residual = net_force_residual(packing)
    k = int(np.argmax(residual))
    if residual[k] > tolerance:
        raise NotStaticError(f"not static: worst force residual {residual[k]:.3g} m g (particle {k}) exceeds "
                             f"{tolerance:g}")


def check_measurable(packing: Packing, static_tolerance: float = STATIC_TOLERANCE,
                     contact_tolerance: float = CONTACT_TOLERANCE) -> None:
    """What the analysis asks of a packing before measuring it: static (:func:`check_static`) and
    its contacts those of its geometry (:func:`check_contact_geometry`); each error says which
    tolerance decides and the likeliest slip of a writer."""
    try:
        check_static(packing, static_tolerance)
    except NotStaticError as exc:
        raise NotStaticError(f"{exc} (analysis.static_tolerance, analyse --tolerance): the analysis needs static "
                             "packings; is contact_force the force on contact_pairs[k, 0] by contact_pairs[k, 1] "
                             "(docs/packing-format.md)?") from None
    try:
        check_contact_geometry(packing, contact_tolerance)
    except GeometryError as exc:
        raise GeometryError(f"{exc} (analysis.contact_tolerance, analyse --contact-tolerance): the wrong width, or "
                            "radii given as diameters?") from None
