"""Analytic results: Eq. (pfzdiv) and (pfzlog), Table I, top-layer polydispersity."""

import numpy as np
import pytest
from scipy import special

from granstat import theory


def test_pfzdiv_of_exponential_is_bessel_k0():
    fz = np.array([0.01, 0.1, 0.5, 1.0, 2.0, 4.0])
    expected = 2 / np.pi * special.k0(fz)
    np.testing.assert_allclose(theory.pfz_from_pf(fz, lambda f: np.exp(-f)), expected, rtol=1e-7)
    # histogram form: exact integral over piecewise-constant bins
    edges = np.linspace(0, 40, 8001)
    dens = (np.exp(-edges[:-1]) - np.exp(-edges[1:])) / np.diff(edges)
    np.testing.assert_allclose(theory.pfz_from_pf(fz, (edges, dens)), expected, rtol=2e-3)


def test_pfzdiv_preserves_normalisation():
    edges = np.linspace(0, 10, 401)
    centers = 0.5 * (edges[1:] + edges[:-1])
    dens = centers * np.exp(-centers) / np.sum(centers * np.exp(-centers) * np.diff(edges))
    fz = np.linspace(1e-4, 10, 20001)
    pfz = theory.pfz_from_pf(fz, (edges, dens))
    assert np.trapezoid(pfz, fz) == pytest.approx(1.0, abs=5e-3)
    # <f_z> = <f> <sin phi> = (2/pi) <f> for isotropic angles
    assert np.trapezoid(fz * pfz, fz) == pytest.approx(2 / np.pi * np.sum(centers * dens * np.diff(edges)), rel=5e-3)


def test_small_fz_logarithmic_divergence_eq_pfzlog():
    # P'(f_z) = -(2/pi) P(0) ln f_z + O(1): the slope against ln f_z tends to -(2/pi) P(0)
    p0 = 1.0
    fz = np.array([1e-5, 1e-4])
    pfz = theory.pfz_from_pf(fz, lambda f: p0 * np.exp(-f))
    slope = (pfz[1] - pfz[0]) / np.log(fz[1] / fz[0])
    assert slope == pytest.approx(-2 / np.pi * p0, rel=1e-3)


# Table I of the paper: deformation, gamma, rho0, rho1, <n_c>, alpha (rho2 = rho3), <n_c>, alpha (rho3 = 0)
TABLE_I = [
    (25, 2.4, 0.23, 0.58, 1.05, 2.29, 0.96, 2.51),
    (30, 2.6, 0.21, 0.26, 1.60, 1.63, 1.33, 1.96),
    (37, 2.8, 0.14, 0.18, 1.88, 1.49, 1.54, 1.81),
    (45, 3.8, 0.00, 0.05, 2.42, 1.57, 1.95, 1.95),
]


@pytest.mark.parametrize("row", TABLE_I)
def test_table_one_from_the_papers_inputs(row):
    """The printed inputs are rounded (the paper computed from raw data): every
    printed output must lie within the range the input rounding allows."""
    _, gamma, rho0, rho1, *printed = row
    grid = np.array(np.meshgrid(gamma + np.array([-0.05, 0.05]), rho0 + np.array([-0.005, 0.005]),
                                rho1 + np.array([-0.005, 0.005]))).reshape(3, -1)
    grid[1:] = np.maximum(grid[1:], 0.0)
    out = theory.rubber_table(*grid)
    keys = ("nc_rho2_eq_rho3", "alpha_rho2_eq_rho3", "nc_rho3_zero", "alpha_rho3_zero")
    central = theory.rubber_table(gamma, rho0, rho1)
    for key, value in zip(keys, printed):
        lo, hi = out[key].min(), out[key].max()
        assert lo - 0.005 <= value <= hi + 0.005, (key, value, lo, hi)
        assert abs(central[key] - value) < 0.05 * value  # and close to the central value


def test_top_layer_second_moment_from_polydispersity():
    # Sec. VII-A: "<w^2> ~ 1.11" for radii uniform in 0.4-0.6
    assert theory.top_w2_polydisperse(0.4, 0.6) == pytest.approx(1.11, abs=0.005)
    rng = np.random.default_rng(0)
    m = rng.uniform(0.4, 0.6, 10**6) ** 3
    assert theory.top_w2_polydisperse(0.4, 0.6) == pytest.approx(np.mean(m**2) / np.mean(m) ** 2, rel=1e-3)
