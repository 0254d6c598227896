"""Contact-geometry estimates from a sample of particle-wall forces (Sec. IV-B).

The paper reads three numbers off a measured wall-force distribution P(w)
(w = F / <F>) and turns them into a row of Table I:

* ``rho_0``: the delta-peak at w = 0 (particles with no contact from above),
  "the height of the delta-peak times the bin width".  Here: the fraction of
  samples in the first bin ``[0, bin_width)`` minus the continuous part's
  share of that bin (``P(0+) * bin_width``), so that small weights of
  ``n_c = 1`` particles are not counted as delta-peak.
* ``rho_1``: from ``lim_{w -> 0+} P(w) = rho_1 P_1(0)`` with ``P_1(0) = 0.5``
  (the paper's choice; its footnote is missing from the source; pass
  ``p1_zero`` to change it).  ``P(0+)`` is the intercept of a quadratic fit
  to the density on ``[bin_width, plateau_max]`` (``P_2(w) ~ w`` makes it
  rise linearly; the quadratic term absorbs the curvature of the
  components), and the continuous part's share of the first bin is the
  integral of that fit over ``[0, bin_width)``.
* ``gamma``: the exponential tail rate of P(w), fitted for ``w >= tail_min``
  (:func:`granstat.stats.fit_exponential_tail`).

Then :func:`granstat.theory.rubber_table` gives <n_c> and alpha-hat for the
two scenarios rho_2 = rho_3 and rho_3 = 0.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import theory
from .stats import Histogram, fit_exponential_tail


@dataclass(frozen=True)
class WallForceEstimate:
    samples: int
    gamma: float
    gamma_err: float
    rho0: float
    rho1: float
    p_zero: float
    nc_rho2_eq_rho3: float
    alpha_rho2_eq_rho3: float
    nc_rho3_zero: float
    alpha_rho3_zero: float

    def as_dict(self) -> dict:
        return dict(self.__dict__)


def estimate_from_wall_forces(forces: np.ndarray, bin_width: float = 0.05, plateau_max: float = 0.4,
                              tail_min: float = 1.5, p1_zero: float = 0.5) -> WallForceEstimate:
    """Estimate (gamma, rho_0, rho_1) and the Table I row from wall forces."""
    forces = np.asarray(forces, dtype=np.float64).ravel()
    forces = forces[np.isfinite(forces)]
    if forces.size < 10:
        raise ValueError(f"need at least 10 finite wall forces, got {forces.size}")
    if np.any(forces < 0):
        raise ValueError("wall forces must be non-negative")
    w = forces / forces.mean()
    edges = np.arange(0.0, max(8.0, w.max() + bin_width), bin_width)
    h = Histogram.empty(edges)
    # one pseudo-realization per chunk of samples gives error bars for the tail fit
    for chunk in np.array_split(w, min(20, max(2, w.size // 50))):
        h.add_realization(chunk)
    dens, err = h.density()
    c = h.centers
    sel = (c > bin_width) & (c <= plateau_max)
    if sel.sum() < 4:
        raise ValueError(f"plateau_max={plateau_max} leaves fewer than 4 bins of width {bin_width} to fit P(0+)")
    poly = np.polynomial.Polynomial.fit(c[sel], dens[sel], 2).convert()
    p_zero = max(float(poly(0.0)), 0.0)
    first_bin = float(poly.integ()(bin_width) - poly.integ()(0.0))
    rho0 = max(float(h.counts[0]) / w.size - max(first_bin, 0.0), 0.0)
    rho1 = p_zero / p1_zero
    fit = fit_exponential_tail(c, dens, err, tail_min)
    row = theory.rubber_table(fit.rate, rho0, rho1)
    return WallForceEstimate(int(w.size), fit.rate, fit.rate_err, rho0, rho1, p_zero,
                             *(float(row[k]) for k in ("nc_rho2_eq_rho3", "alpha_rho2_eq_rho3",
                                                       "nc_rho3_zero", "alpha_rho3_zero")))
