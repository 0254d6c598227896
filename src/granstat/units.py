"""Units and conventions, written down once and used everywhere in granstat.

The paper (Snoeijer, van Hecke, Somfai, van Saarloos, PRE 70, 011301 (2004),
Sec. II-A) simulates 3D Hertzian spheres whose centres move in a vertical
plane.  granstat uses the following reduced units:

* **length**: the mean particle diameter, ``d = 1`` (so the mean radius is 0.5);
* **gravity**: ``g = 1``, pointing in the ``-z`` direction;
* **mass**: ``m = (2 r)^3`` (density chosen so that a particle of the mean
  radius 0.5 has ``m = 1``; masses are proportional to the radius cubed);
* **force**: the weight ``m g`` of a mean particle, i.e. 1;
* **time**: ``sqrt(d / g)``;
* **heights** ``z`` (the paper's ``h``) are measured from the rigid bottom
  wall at ``z = 0``; the box is periodic in ``x`` with period ``width``.

Elasticity (normal Hertz law, no tangential force)::

    F = (4/3) E* sqrt(R_eff) delta^{3/2},  R_eff = r_i r_j / (r_i + r_j)

with ``R_eff = r_i`` for a sphere on the flat wall.  ``E*`` is fixed by one
dimensionless number, ``deformation``: the overlap ``delta / d`` of a mean
particle (r = 0.5, m g = 1) resting on the wall under its own weight
(1e-3 in the paper, 1e-4 for its "harder particles").
"""

from __future__ import annotations

import numpy as np

GRAVITY: float = 1.0
"""Gravitational acceleration, in units of g."""

MEAN_RADIUS: float = 0.5
"""Radius of the mean particle (the unit of length is its diameter)."""


# The shared contact geometry and Hertz prefactor are numpy expressions of IEEE-rounded
# operations only: called on arrays (and floats) by the analysis and the plots, and compiled from
# the same source into the engine's kernels on scalars (granstat.kernels), so that every module
# uses the same arithmetic, bit for bit, and none but the engine needs numba to load.

def minimum_image(dx: np.ndarray | float, width: float) -> np.ndarray | float:
    """The periodic minimum image of an x separation: ``dx - width rint(dx / width)`` (ties to even),
    in ``[-width/2, width/2]`` (the box is periodic in x only)."""
    return dx - width * np.rint(dx / width)


def mass_of_radius(radius: np.ndarray | float) -> np.ndarray | float:
    """Particle mass ``m = (2 r)^3`` (a mean particle has unit mass).

    Two products, not ``** 3``: numpy's SIMD loops for ``power`` (like those for ``exp`` and
    ``log``) round differently on CPUs with and without AVX-512, and a last bit of a mass is enough
    for a chaotic deposit to end in another packing; products are rounded the same everywhere."""
    d = 2.0 * np.asarray(radius, dtype=np.float64)
    return d * d * d


def effective_modulus(deformation: float) -> float:
    """Contact modulus ``E*`` such that a mean particle on the wall deforms by
    ``deformation`` (in units of d) under its own weight.

    Solves ``1 = (4/3) E* sqrt(0.5) deformation^{3/2}`` (Sec. II-A: "particles
    that deform 0.1% under their own weight").
    """
    if not deformation > 0:
        raise ValueError(f"deformation must be > 0, got {deformation!r}")
    return 1.0 / ((4.0 / 3.0) * np.sqrt(MEAN_RADIUS) * deformation**1.5)


def hertz_prefactor(e_star: float, r_eff: np.ndarray | float) -> np.ndarray | float:
    """``k_n = (4/3) E* sqrt(R_eff)``: the Hertz law reads ``F = k_n delta^{3/2}``."""
    return (4.0 / 3.0) * e_star * np.sqrt(r_eff)


def hertz_force(delta: np.ndarray | float, r_eff: np.ndarray | float, e_star: float) -> np.ndarray | float:
    """Elastic normal Hertz force for overlap ``delta`` (zero without overlap).  ``delta^{3/2}`` as
    ``delta * sqrt(delta)``, as in the kernels: no SIMD ``power`` (see :func:`mass_of_radius`)."""
    delta = np.maximum(np.asarray(delta, dtype=np.float64), 0.0)
    return hertz_prefactor(e_star, r_eff) * delta * np.sqrt(delta)


def reduced_radius(r_i: np.ndarray | float, r_j: np.ndarray | float) -> np.ndarray | float:
    """``R_eff = r_i r_j / (r_i + r_j)``."""
    return r_i * r_j / (r_i + r_j)


def hertz_collision_time(m_eff: float, r_eff: float, e_star: float, v_impact: float) -> float:
    """Duration of an elastic Hertz collision (Landau & Lifshitz, Theory of
    Elasticity, Sec. 9): ``t_c = 2.868 (m_eff^2 / (R_eff E*^2 v))^{1/5}``."""
    return 2.868 * (m_eff**2 / (r_eff * e_star**2 * v_impact)) ** 0.2


def hertz_period(m_eff: float, r_eff: float, e_star: float, delta: float) -> float:
    """Period ``2 pi / omega`` of small oscillations of a Hertz contact held at
    overlap ``delta``: the linearised stiffness is ``(3/2) k_n delta^{1/2}``."""
    stiffness = 1.5 * hertz_prefactor(e_star, r_eff) * np.sqrt(delta)
    return float(2.0 * np.pi * np.sqrt(m_eff / stiffness))
