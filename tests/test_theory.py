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


def _paper_table_one() -> dict:
    """The printed outputs of Table I, from config/paper_values.yaml (the one transcription)."""
    import yaml
    from pathlib import Path

    values = yaml.safe_load((Path(__file__).resolve().parents[1] / "config/paper_values.yaml").read_text())["values"]
    return {v["key"]: v["value"] for v in values if v["key"].startswith("table1_") and v["key"] != "table1_alpha_rms"}


@pytest.mark.parametrize("deformation", [25, 30, 37, 45])
def test_table_one_from_the_papers_inputs(deformation):
    """granstat.reproduction.table_one recomputes Table I from the paper's printed inputs
    (gamma, rho_0, rho_1). They are rounded (the paper computed from raw data): every printed
    output must lie within the range that the rounding of the inputs allows, and near the
    central value."""
    from granstat.reproduction import table_one

    row = table_one().set_index("deformation_percent").loc[deformation]
    printed = _paper_table_one()
    for key, suffix in (("nc_rho2_eq_rho3", "nc_eq"), ("alpha_rho2_eq_rho3", "alpha_eq"),
                        ("nc_rho3_zero", "nc_zero"), ("alpha_rho3_zero", "alpha_zero")):
        value = printed[f"table1_{deformation}_{suffix}"]
        assert abs(row[key] - value) <= row[key + "_range"] + 0.005, (key, value, row[key], row[key + "_range"])
        assert abs(row[key] - value) < 0.05 * value


def test_top_layer_second_moment_from_polydispersity():
    # Sec. VII-A: "<w^2> ~ 1.11" for radii uniform in 0.4-0.6
    assert theory.top_w2_polydisperse(0.4, 0.6) == pytest.approx(1.11, abs=0.005)
    rng = np.random.default_rng(0)
    m = rng.uniform(0.4, 0.6, 10**6) ** 3
    assert theory.top_w2_polydisperse(0.4, 0.6) == pytest.approx(np.mean(m**2) / np.mean(m) ** 2, rel=1e-3)
