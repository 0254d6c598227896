"""Analytic results of the paper (Snoeijer et al., PRE 70, 011301 (2004)).

* :func:`pfz_from_pf` -- Eq. (pfzdiv): the distribution of vertical force
  components for isotropic angles, with the inverse-square-root singularity
  integrated exactly.
* :func:`q_model_pw`, :func:`q_model_w2` -- Eq. (qpw) and its second moment.
* :func:`random_connectivity_rho` -- rho_{n_c} of the q-model with cut bonds (Sec. VI-B).
* :func:`rubber_table` -- Table I (Sec. IV-B): <n_c> and alpha-hat = gamma/<n_c>.
"""

from __future__ import annotations

from collections.abc import Callable
from math import comb, factorial

import numpy as np
from scipy import integrate


def pfz_from_pf(fz: np.ndarray, pf: Callable[[np.ndarray], np.ndarray] | tuple[np.ndarray, np.ndarray]) -> np.ndarray:
    """P'(f_z) = (2/pi) int_{f_z}^inf P(f) / sqrt(f^2 - f_z^2) df, Eq. (pfzdiv).

    ``pf`` is either a callable ``P(f)`` or a histogram ``(edges, density)``.
    For a callable the substitution ``f = f_z cosh u`` removes the singularity:
    ``P'(f_z) = (2/pi) int_0^inf P(f_z cosh u) du``.  For a histogram (P
    constant on each bin) the integral is exact:
    ``int_a^b df / sqrt(f^2 - f_z^2) = acosh(b/f_z) - acosh(max(a, f_z)/f_z)``.
    """
    fz = np.atleast_1d(np.asarray(fz, dtype=np.float64))
    out = np.zeros_like(fz)
    if callable(pf):
        for k, z in enumerate(fz):
            if z <= 0:
                out[k] = np.inf
                continue
            with np.errstate(over="ignore"):  # cosh(u) overflows to inf, where P(inf) = 0
                val, _ = integrate.quad(lambda u: pf(np.array(z * np.cosh(u)))[()], 0.0, np.inf, limit=200)
            out[k] = 2.0 / np.pi * val
        return out
    edges, dens = (np.asarray(a, dtype=np.float64) for a in pf)
    a, b = edges[:-1], edges[1:]
    for k, z in enumerate(fz):
        if z <= 0:
            out[k] = np.inf
            continue
        sel = b > z
        lo = np.maximum(a[sel], z)
        out[k] = 2.0 / np.pi * np.sum(dens[sel] * (np.arccosh(b[sel] / z) - np.arccosh(lo / z)))
    return out


def q_model_pw(w: np.ndarray, n_c: int) -> np.ndarray:
    """Stationary q-model weight distribution for the uniform q-distribution,
    Eq. (qpw): P_{n_c}(w) = n_c^{n_c} / (n_c - 1)! w^{n_c - 1} exp(-n_c w)."""
    w = np.asarray(w, dtype=np.float64)
    return n_c**n_c / factorial(n_c - 1) * w ** (n_c - 1) * np.exp(-n_c * w)


def q_model_w2(n_c: int) -> float:
    """<w^2> of Eq. (qpw): (n_c + 1) / n_c (3/2 for N = 2, 4/3 for N = 3)."""
    return (n_c + 1) / n_c


def random_connectivity_rho(p: float, bonds: int = 3) -> np.ndarray:
    """rho_k = C(3, k) (1 - p/3)^k (p/3)^{3-k}: each incoming bond is missing
    with probability p/3 (Sec. VI-B, Fig. 10)."""
    miss = p / bonds
    return np.array([comb(bonds, k) * (1 - miss) ** k * miss ** (bonds - k) for k in range(bonds + 1)])


def mean_nc_scenarios(rho0: float, rho1: float) -> tuple[float, float]:
    """<n_c> for the two scenarios of Table I: rho_2 = rho_3, and rho_3 = 0."""
    rest = 1.0 - rho0 - rho1
    return rho1 + 2.5 * rest, rho1 + 2.0 * rest


def rubber_table(gamma: np.ndarray, rho0: np.ndarray, rho1: np.ndarray) -> dict[str, np.ndarray]:
    """Table I: <n_c> and alpha-hat = gamma / <n_c> (Eq. pwtails) for both scenarios."""
    gamma, rho0, rho1 = (np.asarray(a, dtype=np.float64) for a in (gamma, rho0, rho1))
    nc_eq, nc_zero = mean_nc_scenarios(rho0, rho1)
    return {"nc_rho2_eq_rho3": nc_eq, "alpha_rho2_eq_rho3": gamma / nc_eq,
            "nc_rho3_zero": nc_zero, "alpha_rho3_zero": gamma / nc_zero}


def top_w2_polydisperse(r_min: float, r_max: float) -> float:
    """<w^2> of the top layer when weights are the particles' own masses
    (m ~ r^3, r uniform): <r^6> / <r^3>^2 (Sec. VII-A quotes 1.11 for 0.4-0.6)."""
    r6 = (r_max**7 - r_min**7) / 7 / (r_max - r_min)
    r3 = (r_max**4 - r_min**4) / 4 / (r_max - r_min)
    return r6 / r3**2
