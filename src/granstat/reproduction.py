"""The paper-vs-reproduction table and the paper's two tables.

:func:`reproduced_values` computes, for every key of ``config/paper_values.yaml``,
the reproduced value and its standard error from the aggregated measurements
and q-model results; :func:`comparison_table` sets them beside the paper's
numbers with the deviation in standard errors.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np
import pandas as pd

from . import summary, theory
from .measurement import EnsembleMeasurement
from .qmodel_result import QModelResult
from .stats import Histogram

FIG12_RUNS = ("fig12_inj", "fig12_noinj", "fig12_2d_inj", "fig12_2d_noinj")
"""The q-model runs of Fig. 12: 3D and 2D, with and without injection (config key qmodel.fig12, fig12_2d)."""
QMODEL_RUNS = ("fig10",) + FIG12_RUNS
"""Every q-model run of the workflow (results/qmodel/<run>.h5)."""

TABLE_I_INPUTS = {  # deformation (%): (gamma, rho0, rho1), Table I of the paper (from Ref. [rubber])
    25: (2.4, 0.23, 0.58), 30: (2.6, 0.21, 0.26), 37: (2.8, 0.14, 0.18), 45: (3.8, 0.00, 0.05)}
TABLE_II_ZERO_CELLS = [(0, 0), (0, 1), (0, 3), (0, 4), (1, 0), (2, 0), (3, 0), (3, 4), (4, 0), (4, 3), (4, 4)]


def table_one() -> pd.DataFrame:
    """Table I recomputed from the paper's (gamma, rho0, rho1); ``*_range`` columns give
    the spread the rounding of the printed inputs allows."""
    rows = []
    for deform, (g, r0, r1) in TABLE_I_INPUTS.items():
        row = {"deformation_percent": deform, "gamma": g, "rho0": r0, "rho1": r1}
        out = theory.rubber_table(g, r0, r1)
        grid = np.array(np.meshgrid(g + np.array([-0.05, 0.05]), np.maximum(r0 + np.array([-0.005, 0.005]), 0),
                                    np.maximum(r1 + np.array([-0.005, 0.005]), 0))).reshape(3, -1)
        spread = theory.rubber_table(*grid)
        for k, v in out.items():
            row[k] = float(v)
            row[k + "_range"] = float(0.5 * (spread[k].max() - spread[k].min()))
        rows.append(row)
    return pd.DataFrame(rows)


def simulated_bottom_sample(m: EnsembleMeasurement) -> "wallforces.KnownSample":
    """The simulated bottom as an experiment sees it: the wall forces N_j of every
    bottom particle (not their weights W_j, which include the push of intralayer
    neighbours below), with the truth counted from the contacts: rho_{n_c} under
    the bottom n_c rule and P_1(0), the density of N/<N> of n_c = 1 particles
    on [0, 0.1)."""
    from .wallforces import KnownSample

    samples = m.weights.bottom_wall_forces.rows
    forces, nc, own = samples[:, 0], samples[:, 1].astype(int), samples[:, 2]
    rho = np.bincount(nc, minlength=4) / max(nc.size, 1)
    w1 = forces[nc == 1] / forces.mean() if forces.size else forces
    p1 = float(np.mean(w1 < 0.1) / 0.1) if w1.size else np.nan
    free = float(np.mean(forces < 1.05 * own)) if forces.size else np.nan
    return KnownSample(f"simulated bottom (wall forces, {m.realizations} packings)", forces, rho, p1_zero=p1,
                       rho0_own_weight=free)


def table_one_rows(m: EnsembleMeasurement) -> pd.DataFrame:
    """Table I: the paper's four rows recomputed (:func:`table_one`) and a fifth,
    the estimator (:mod:`granstat.wallforces`) applied to the simulated bottom's
    wall forces, beside the true rho's counted from the contacts."""
    from .wallforces import estimate_from_wall_forces

    sample = simulated_bottom_sample(m)
    try:
        est = estimate_from_wall_forces(sample.forces).as_dict()
    except ValueError as exc:  # too few bottom particles (a small configuration)
        est = {k: np.nan for k in ("gamma", "rho0", "rho1", "nc_rho2_eq_rho3", "alpha_rho2_eq_rho3", "nc_rho3_zero",
                                   "alpha_rho3_zero", "gamma_err", "rho0_err", "rho1_err")}
        est["flags"] = f"not estimated: {exc}"
    row = {"deformation_percent": "simulation (this work)"}
    row.update({k: est[k] for k in ("gamma", "rho0", "rho1", "nc_rho2_eq_rho3", "alpha_rho2_eq_rho3",
                                    "nc_rho3_zero", "alpha_rho3_zero")})
    row.update({"gamma_err": est["gamma_err"], "rho0_err": est["rho0_err"], "rho1_err": est["rho1_err"],
                "true_rho0": float(sample.rho[0]), "true_rho1": float(sample.rho[1]),
                "true_mean_nc": float(np.sum(np.arange(sample.rho.size) * sample.rho)), "notes": est["flags"]})
    return pd.concat([table_one(), pd.DataFrame([row])], ignore_index=True)


VALIDATION_SEED = 20040701


def wall_force_validation(m: EnsembleMeasurement | None, seed: int = VALIDATION_SEED,
                          qmodel_size: int = 64, qmodel_realizations: int = 4) -> pd.DataFrame:
    """The wall-force estimator on samples whose truth is known, one row per
    (sample, quantity): true value, estimate with the paper's P_1(0) = 0.5,
    estimate with the true P_1(0) where it is known, error, z and whether the
    data determined it.  Samples: synthetic mixtures (a narrow and a broadened
    n_c = 0 peak, a pure exponential), q-model bottoms (Fig. 10's connectivity),
    and the simulated bottom of ``m`` (if given)."""
    from . import wallforces as wf

    rng = np.random.default_rng(seed)
    samples = [
        wf.synthetic_mixture([0.1, 0.4, 0.3, 0.2], 20000, rng),
        wf.synthetic_mixture([0.2, 0.5, 0.3, 0.0], 5000, rng),
        wf.synthetic_mixture([0.1, 0.4, 0.3, 0.2], 20000, rng, own_weight=0.05, own_weight_spread=0.02),
        wf.synthetic_mixture([0.0, 1.0, 0.0, 0.0], 20000, rng, own_weight=0.0, own_weight_spread=0.0,
                             name="pure exponential (rho_1 = 1, no own weight)"),
        wf.qmodel_bottom_sample(0.3, 0.9, 50, qmodel_size, qmodel_realizations, seed),
        wf.qmodel_bottom_sample(0.3, 0.3, 50, qmodel_size, qmodel_realizations, seed + 1),
    ]
    rows = []
    if m is not None:
        sim = simulated_bottom_sample(m)
        if sim.forces.size >= wf.MIN_SAMPLES:
            samples.append(sim)
        else:
            rows.append({"sample": sim.name, "n": sim.forces.size, "quantity": "all", "determined": False,
                         "flags": f"fewer than {wf.MIN_SAMPLES} bottom particles: not estimated"})
    for smp in samples:
        est = wf.estimate_from_wall_forces(smp.forces)
        true_p1 = smp.p1_zero
        # rho_1 with the true P_1(0): P(0+) / P_1(0), from the same fit (the fit does not depend on it)
        rho1_true_p1 = est.p_zero.value / true_p1 if np.isfinite(true_p1) and true_p1 > 0 else np.nan
        gamma_true = smp.gamma
        if np.isfinite(gamma_true) and smp.name.startswith(("mixture", "pure")):  # synthetic: exact density
            gamma_true = wf.mixture_tail_rate(smp, *est.tail_range)
        truths = {"rho0": float(smp.rho[0]), "rho0 (own weight only)": smp.rho0_own_weight,
                  "rho1": float(smp.rho[1]), "gamma": gamma_true,
                  "P(0+) = rho_1 P_1(0)": float(smp.rho[1] * true_p1) if np.isfinite(true_p1) else np.nan}
        for q, truth in truths.items():
            e = {"rho0": est.rho0, "rho0 (own weight only)": est.rho0, "rho1": est.rho1, "gamma": est.gamma,
                 "P(0+) = rho_1 P_1(0)": est.p_zero}[q]
            rows.append({"sample": smp.name, "n": smp.forces.size, "quantity": q, "true": truth,
                         "estimate": e.value, "std_error": e.error, "determined": e.determined,
                         "z": (e.value - truth) / e.error if e.error > 0 and np.isfinite(truth) else np.nan,
                         "estimate_true_P1(0)": rho1_true_p1 if q == "rho1" else np.nan,
                         "true_P1(0)": true_p1,
                         "implied_P1(0)": est.p_zero.value / smp.rho[1] if q == "rho1" and smp.rho[1] > 0 else np.nan,
                         "flags": "; ".join(est.flags)})
    return pd.DataFrame(rows)


def table_two(m: EnsembleMeasurement) -> tuple[pd.DataFrame, pd.DataFrame, summary.Value]:
    """Table II: rho_{n_c n_b} in percent (amorphous bulk, every contact), its errors, <n_c + n_b>."""
    frac, err = summary.ncnb_table(m)
    idx = pd.Index(range(frac.shape[0]), name="n_c")
    cols = pd.Index(range(frac.shape[1]), name="n_b")
    return (pd.DataFrame(100 * frac, idx, cols), pd.DataFrame(100 * err, idx, cols), summary.coordination(m))


def resolved_depth(q: QModelResult, limit: float, t_lo: int, nsigma: float = 3.0) -> int:
    """Last depth t of the contiguous run from ``t_lo`` on which |<w^2>^(t) - limit|
    exceeds ``nsigma`` standard errors: beyond it the deviation is noise."""
    w2, err = q.w2_mean()
    ok = np.abs(w2 - limit) > nsigma * np.nan_to_num(err, nan=np.inf)
    t = t_lo
    while t + 1 < w2.size and ok[t + 1]:
        t += 1
    return t


def _relax_exponent(q: QModelResult, limit: float, t_lo: int, t_hi: int) -> summary.Value:
    """Exponent theta of |<w^2>^(t) - limit| ~ t^-theta, weighted fit on [t_lo, t_hi],
    with t_hi cut where the deviation stops being resolved (:func:`resolved_depth`)."""
    w2, err = q.w2_mean()
    t = np.arange(w2.size)
    t_hi = min(t_hi, resolved_depth(q, limit, t_lo))
    if t_hi - t_lo < 3:
        return summary.Value(np.nan, np.nan)
    sel = (t >= t_lo) & (t <= t_hi)
    dev = np.abs(w2[sel] - limit)
    ok = dev > 0
    x, y = np.log(t[sel][ok]), np.log(dev[ok])
    sig = np.nan_to_num(err[sel][ok] / dev[ok], nan=1.0) + 1e-12
    coef, cov = np.polyfit(x, y, 1, w=1 / sig, cov="unscaled")
    resid = (y - np.polyval(coef, x)) / sig
    chi2 = max(float(np.sum(resid**2) / max(ok.sum() - 2, 1)), 1.0)
    return summary.Value(float(-coef[0]), float(np.sqrt(cov[0, 0] * chi2)))


def _extrapolated_limit(q: QModelResult, d: int, t_lo: int) -> summary.Value:
    """<w^2>(t) = a + b t^{-(d-1)/2} fitted per realization on t >= t_lo; a with its error."""
    t = np.arange(t_lo, q.w2.shape[1])
    basis = np.vstack([np.ones(t.size), t ** (-(d - 1) / 2)]).T
    a = np.array([np.linalg.lstsq(basis, w2[t_lo:], rcond=None)[0][0] for w2 in q.w2])
    return summary.Value(float(a.mean()), float(a.std(ddof=1) / np.sqrt(a.size)) if a.size > 1 else np.nan)


def _mapping_exponent(d: int, t_lo: int, t_hi: int) -> float:
    """Effective exponent on [t_lo, t_hi] of Eq. (mapping1) summed exactly:
    (1/(t+1)) sum_{t'=1}^t t'^{-(d-1)/2} (the approximate mapping's own finite-t prediction)."""
    t = np.arange(1, t_hi + 1)
    s = np.cumsum(t ** (-(d - 1) / 2)) / (t + 1)
    sel = t >= t_lo
    return float(-np.polyfit(np.log(t[sel]), np.log(s[sel]), 1)[0])


def qmodel_fits(q: dict[str, QModelResult]) -> pd.DataFrame:
    """Top-down relaxation of <w^2> in the q-model (Sec. VII-B), fitted, not assumed:
    the exponent theta of |<w^2>^(t) - limit| ~ t^-theta on the last resolved decade of depths
    (Eqs. pwrelax, mapping2 predict (d-1)/2 without injection, 1/2 in 2D and log(t)/t in 3D
    with injection), and the slope of t |<w^2>^(t) - 4/3| against ln t in 3D with injection."""
    rows = []
    for run, d, limit, inj in (("fig12_noinj", 3, 4 / 3, False), ("fig12_inj", 3, 4 / 3, True),
                               ("fig12_2d_noinj", 2, 1.5, False), ("fig12_2d_inj", 2, 1.5, True)):
        qq = q[run]
        t_hi = resolved_depth(qq, limit, 5)
        t_lo = max(5, t_hi // 10)
        v = _relax_exponent(qq, limit, t_lo, t_hi)
        predicted = 1.0 if (d == 3 and inj) else (d - 1) / 2
        rows.append({"run": run, "fit": "exponent", "value": v.value, "err": v.err, "t_lo": t_lo, "t_hi": t_hi,
                     "asymptotic_prediction": predicted,
                     "mapping_prediction": _mapping_exponent(d, t_lo, t_hi) if inj else np.nan})
    v = _log_slope(q["fig12_inj"], 4 / 3, 10)
    rows.append({"run": "fig12_inj", "fit": "slope of t|dev| vs ln t", "value": v.value, "err": v.err, "t_lo": 10,
                 "t_hi": q["fig12_inj"].w2.shape[1] - 1, "asymptotic_prediction": np.nan, "mapping_prediction": np.nan})
    return pd.DataFrame(rows)


def _log_slope(q: QModelResult, limit: float, t_lo: int) -> summary.Value:
    """Slope of t |<w^2>^(t) - limit| against ln t for t >= t_lo (Eq. mapping2: log t growth in 3D)."""
    w2, err = q.w2_mean()
    t = np.arange(w2.size)
    sel = t >= t_lo
    y = t[sel] * np.abs(w2[sel] - limit)
    e = t[sel] * np.nan_to_num(err[sel], nan=1.0) + 1e-12
    coef, cov = np.polyfit(np.log(t[sel]), y, 1, w=1 / e, cov="unscaled")
    resid = (y - np.polyval(coef, np.log(t[sel]))) / e
    chi2 = max(float(np.sum(resid**2) / max(sel.sum() - 2, 1)), 1.0)
    return summary.Value(float(coef[0]), float(np.sqrt(cov[0, 0] * chi2)))


def pwtails_ratio(m: EnsembleMeasurement, region: str, w_from: float | None = None,
                  fz_from: float | None = None) -> summary.Value:
    """gamma / (alpha <n_c>), Eq. (pwtails), with the tail fits starting at ``w_from`` and ``fz_from``."""
    c = summary.tails_check(m, region, w_from, fz_from)
    ratio = c["gamma"].value / c["alpha_mean_nc"].value
    rel = np.hypot(c["gamma"].err / c["gamma"].value, c["alpha_mean_nc"].err / c["alpha_mean_nc"].value)
    return summary.Value(float(ratio), float(abs(ratio) * rel))


PF_CRYSTAL_READINGS: dict[str, Callable[[EnsembleMeasurement], Histogram]] = {
    "pf_crystal_vs_amorphous_no_intralayer": lambda m: m.force_readings.f_bulk_no_intralayer,
    "pf_crystal_vs_amorphous_deep": lambda m: m.force_readings.f_deep,
    "pf_crystal_vs_amorphous_deep_no_intralayer": lambda m: m.force_readings.f_deep_no_intralayer,
}
"""Readings of Sec. IV-A's "indistinguishable" P(f) (comparison key -> the P(f) compared, crystal
against amorphous): without the intralayer contacts, in the deep region, and both."""


def reproduced_values(amor: EnsembleMeasurement, crys: EnsembleMeasurement, q: dict[str, QModelResult],
                      batches: tuple[Sequence[EnsembleMeasurement], Sequence[EnsembleMeasurement]] | None = None,
                      ) -> dict[str, tuple[float, float, str]]:
    """key -> (reproduced value, standard error, how it was computed).  ``batches``, the
    measurements of the batches that make ``amor`` and ``crys``, give the crystal-against-amorphous
    chi2 readings a jackknife error over batches (:func:`granstat.summary.shape_chi2_jackknife`;
    without them, or with fewer than :data:`granstat.summary.JACKKNIFE_MIN_BATCHES` per ensemble,
    the error of a noncentral chi2, which is too small where bins co-vary)."""
    out: dict[str, tuple[float, float, str]] = {}
    jackknife = batches is not None and min(map(len, batches)) >= summary.JACKKNIFE_MIN_BATCHES

    def crystal_vs_amorphous(pick: Callable[[EnsembleMeasurement], Histogram], what: str):
        if jackknife:
            value = summary.shape_chi2_jackknife([pick(m) for m in batches[1]], [pick(m) for m in batches[0]])
            return value, (f"chi2/dof of {what}, f < 4; error: jackknife over the {len(batches[1])} + "
                           f"{len(batches[0])} batches")
        return summary.shape_chi2(pick(crys), pick(amor)), f"chi2/dof of {what}, f < 4; error of a noncentral chi2"

    def put(key, v: summary.Value | tuple, note=""):
        val, err = (v.value, v.err) if isinstance(v, summary.Value) else v
        out[key] = (float(val), float(err), note)

    v, e = amor.overlaps.max_overlap.mean()
    put("max_overlap_bulk", (v[0], e[0]), "per-packing max overlap, mean over realizations")
    put("pf_peak_bulk", summary.peak_position(amor.forces.f_bulk), "parabola through the histogram maximum")
    h = amor.forces.phi_l2l
    put("phi_l2l_low", summary.mean_from_hist(h, h.centers < np.pi / 2), "histogram mean, delta-method error")
    put("phi_l2l_high", summary.mean_from_hist(h, h.centers > np.pi / 2), "histogram mean, delta-method error")
    put("sin_phi_l2l", summary.mean_from_hist(h, None, np.sin), "histogram mean, delta-method error")
    for region in ("bulk", "bottom"):
        rho, err = summary.rho_nc(amor, region)
        rule = amor.config.nc_rule_bulk if region == "bulk" else amor.config.nc_rule_bottom
        for k in range(4):
            put(f"rho_{region}_{k}", (rho[k], err[k]), f"n_c rule '{rule}'")
    rho, err = summary.rho_nc(crys, "bulk")
    for k in (1, 2):
        put(f"rho_crystal_{k}", (rho[k], err[k]), f"n_c rule '{crys.config.nc_rule_bulk}'")
    rho, err = summary.rho_nc(crys, "bottom")
    for k in (1, 2):
        put(f"rho_crystal_bottom_{k}", (rho[k], err[k]), f"n_c rule '{crys.config.nc_rule_bottom}'")
    rho, err = summary.rho_deep(crys)
    lo, hi = crys.config.deep_region
    for k in (1, 2):
        put(f"rho_crystal_deep_{k}", (rho[k], err[k]), f"{lo:g} <= h < {hi:g}, n_c rule '{crys.config.nc_rule_bulk}'")
    put("pf_crystal_vs_amorphous", *crystal_vs_amorphous(lambda m: m.forces.f_bulk, "the bulk P(f), every contact"))
    for key, pick in PF_CRYSTAL_READINGS.items():
        put(key, *crystal_vs_amorphous(pick, "P(f)"))
    put("pf_l2l_plateau", summary.plateau_ratio(amor.forces.f_l2l),
        f"max P(f) on [0.3, 1.2] / P(f) on [0.1, 0.2], bottom rule '{amor.config.nc_rule_bottom}'")
    put("pf_l2l_plateau_topological", summary.plateau_ratio(amor.force_readings.f_l2l_topological),
        "max P(f) on [0.3, 1.2] / P(f) on [0.1, 0.2], topological bottom rule")
    t1 = table_one()
    alphas = []
    for _, row in t1.iterrows():
        d = int(row["deformation_percent"])
        for suffix, col in (("nc_eq", "nc_rho2_eq_rho3"), ("alpha_eq", "alpha_rho2_eq_rho3"),
                            ("nc_zero", "nc_rho3_zero"), ("alpha_zero", "alpha_rho3_zero")):
            put(f"table1_{d}_{suffix}", (row[col], row[col + "_range"]),
                "Eq. (pwtails) on the paper's inputs; error = half-range from input rounding")
        alphas += [row["alpha_rho2_eq_rho3"], row["alpha_rho3_zero"]]
    alphas = np.array(alphas)
    put("table1_alpha_rms", (np.sqrt(np.mean((alphas - alphas.mean()) ** 2)) / alphas.mean(), np.nan),
        "rms of the eight alpha-hat about their mean, relative")
    frac, err = summary.ncnb_table(amor)
    for nc in range(5):
        for nb in range(5):
            if (nc, nb) not in TABLE_II_ZERO_CELLS:
                put(f"table2_{nc}_{nb}", (100 * frac[nc, nb], 100 * err[nc, nb]), "percent, every contact counted")
    zs = [(100 * frac[a, b], 100 * err[a, b]) for a, b in TABLE_II_ZERO_CELLS]
    put("table2_zeros", (sum(z[0] for z in zs), np.sqrt(sum(z[1] ** 2 for z in zs))), "percent")
    put("coordination_bulk", summary.coordination(amor), "mean over realizations of the bulk mean")
    q10 = q["fig10"]
    nl = q10.w2.shape[1]
    for region, layer in (("bulk", nl - 2), ("bottom", nl - 1)):
        counts = q10.rho_counts[layer]
        n = counts.sum()
        for k in range(4):
            pk = counts[k] / n
            put(f"q_rho_{region}_{k}", (pk, np.sqrt(pk * (1 - pk) / n)), "binomial error")
    put("top_surface", summary.top_surface(amor), "mean column-top height")
    prof = summary.slice_profile(amor)
    k = summary.top_slice(amor)
    put("top_w2", (prof["w2"][k], prof["w2_err"][k]), f"slice {k} <= h < {k + 1} (topmost with >= half the bulk count)")
    kt = k + 1 if k + 1 < prof["w2"].size and np.isfinite(prof["w2"][k + 1]) else k
    put("top_w2_topmost", (prof["w2"][kt], prof["w2_err"][kt]),
        f"slice {kt} <= h < {kt + 1}, the topmost occupied one ({prof['count'][kt]:.1f} particles per realization)")
    for key in ("w2", "f2"):
        alt = ", ".join(f"{f:g}: {summary.relaxation_depth(amor, key, f).value:.1f}" for f in (0.8, 0.95, 0.99))
        put(f"relax_depth_{key}", summary.relaxation_depth(amor, key),
            f"scan down from the top surface; other fractions of the bulk excess {alt}")
        put(f"relax_depth_{key}_99", summary.relaxation_depth(amor, key, 0.99),
            "scan down from the top surface to 99 % of the bulk excess")
    q3n, q3i, q2n, q2i = q["fig12_noinj"], q["fig12_inj"], q["fig12_2d_noinj"], q["fig12_2d_inj"]
    w2, err = q3n.w2_mean()
    deep = slice(int(0.9 * w2.size), None)
    put("q_w2_3d", (w2[deep].mean(), np.sqrt(np.nansum(err[deep] ** 2)) / err[deep].size), "deepest 10 % of layers")
    put("q_w2_2d", _extrapolated_limit(q2n, 2, 20), "fit a + b t^{-1/2}, t >= 20")
    w2i, erri = q3i.w2_mean()
    t10 = min(10, w2i.size - 1)
    put("q_dev10_rel", (abs(w2i[t10] - 4 / 3) / (4 / 3), erri[t10] * 0.75), f"layer t = {t10}")
    put("q_dev10_inj", ((4 / 3 - w2i[t10]) / (1 / 3), erri[t10] * 3), f"layer t = {t10}")
    width = 1.0 - np.sqrt(max(w2i[t10] - 1.0, 0.0) / (1.0 / 3.0))  # relative to the width sqrt(<w^2> - 1)
    width_err = 0.5 * erri[t10] / np.sqrt(max(w2i[t10] - 1.0, 1e-12) / (1.0 / 3.0)) / (1.0 / 3.0)
    put("q_dev10_width", (width, width_err), f"layer t = {t10}: 1 - sqrt((<w^2> - 1) / (1/3))")
    w2d, errd = q2i.w2_mean()
    put("q_dev10_rel_2d", (abs(w2d[t10] - 1.5) / 1.5, errd[t10] / 1.5), f"layer t = {t10}")
    fits = qmodel_fits(q)
    for key, run in (("q_exp_3d_noinj", "fig12_noinj"), ("q_exp_2d_noinj", "fig12_2d_noinj"),
                     ("q_exp_2d_inj", "fig12_2d_inj")):
        row = fits[(fits["run"] == run) & (fits["fit"] == "exponent")].iloc[0]
        note = f"fit on the last resolved decade {row['t_lo']} <= t <= {row['t_hi']}"
        if np.isfinite(row["mapping_prediction"]):
            note += f"; Eq. (mapping1) summed exactly gives {row['mapping_prediction']:.3f} there"
        put(key, (row["value"], row["err"]), note)
        if key == "q_exp_2d_inj":  # the finite-window fit scored against the finite-t prediction, too
            put("q_exp_2d_inj_finite_t", (row["value"] - row["mapping_prediction"], row["err"]),
                f"fitted exponent minus Eq. (mapping1) summed over the same window ({row['mapping_prediction']:.3f})")
    for region in ("bulk", "bottom"):
        c = summary.tails_check(amor, region)
        windows = [pwtails_ratio(amor, region, w, fz).value for w, fz in summary.TAIL_WINDOWS]
        put(f"pwtails_{region}", pwtails_ratio(amor, region),
            f"gamma={c['gamma'].value:.3f}, alpha={c['alpha'].value:.3f}, <n_c>={c['mean_nc'].value:.3f}; "
            f"corrected alpha*n_eff={c['alpha_n_eff'].value:.3f}; over the fit windows of the sensitivity "
            f"table {np.nanmin(windows):.2f} to {np.nanmax(windows):.2f}")
    return out


def rule_sensitivity(measurements: dict[str, EnsembleMeasurement]) -> pd.DataFrame:
    """rho_{n_c} at the bottom and in the bulk under every recorded intralayer rule
    (the choice the paper's missing footnote [footnc] leaves open)."""
    rows = []
    for ens, m in measurements.items():
        for region in ("bulk", "bottom"):
            configured = m.config.nc_rule_bulk if region == "bulk" else m.config.nc_rule_bottom
            for rule in m.config.rule_variants:
                rho, err = summary.rho_nc(m, region, rule)
                row = {"ensemble": ens, "region": region, "rule": rule,
                       "configured": m.config.variant_index(configured) == m.config.variant_index(rule)}
                for k in range(5):
                    row[f"rho_{k}"] = rho[k]
                    row[f"rho_{k}_err"] = err[k]
                row["mean_nc"] = float(np.sum(np.arange(rho.size) * rho))
                rows.append(row)
    return pd.DataFrame(rows)


DISTRIBUTIONS: dict[str, tuple[Callable[[EnsembleMeasurement], Histogram], float]] = {
    "f_bulk": (lambda m: m.forces.f_bulk, summary.TAIL_FROM["f"]),
    "f_l2l": (lambda m: m.forces.f_l2l, summary.TAIL_FROM["f"]),
    "fz_bulk": (lambda m: m.forces.fz_bulk, summary.TAIL_FROM["fz"]),
    "fz_l2l": (lambda m: m.forces.fz_l2l, summary.TAIL_FROM["fz"]),
    "w_bulk": (lambda m: m.weights.w_bulk, summary.TAIL_FROM["w"]),
    "w_bottom": (lambda m: m.weights.w_bottom, summary.TAIL_FROM["w"]),
}
"""The distributions the tables name: label -> (its histogram in a measurement, the start of its
exponential tail fit)."""


def tail_rates(measurements: dict[str, EnsembleMeasurement]) -> pd.DataFrame:
    """Exponential tail rates of P(f), P'(f_z), P(w) and P_{n_c}(w), with the fit ranges
    (summary.TAIL_FROM; the rate is per unit of the rescaled variable)."""
    rows = []
    for ens, m in measurements.items():
        for name, (pick, x_lo) in DISTRIBUTIONS.items():
            fit = summary.tail(pick(m), x_lo)
            rows.append({"ensemble": ens, "distribution": name, "n_c": "all", "rate": fit.rate,
                         "rate_err": fit.rate_err, "x_lo": fit.x_lo, "x_hi": fit.x_hi, "bins": fit.bins})
        for name in ("w_bulk", "w_bottom"):
            pick, x_lo = DISTRIBUTIONS[name]
            for k in (1, 2, 3):
                fit = summary.tail(pick(m), x_lo, n_c=k)
                rows.append({"ensemble": ens, "distribution": name, "n_c": k, "rate": fit.rate,
                             "rate_err": fit.rate_err, "x_lo": fit.x_lo, "x_hi": fit.x_hi, "bins": fit.bins})
    return pd.DataFrame(rows)


def printed_precision(value: float) -> float:
    """Half a unit of the last digit of a number as printed (0.52 -> 0.005, 46 -> 0.5)."""
    text = repr(float(value))
    decimals = len(text.split(".")[1].rstrip("0")) if "." in text else 0
    return 0.5 * 10.0 ** (-decimals)


SOURCES = {"simulation": "numbers that depend on the packing simulations",
           "qmodel": "the q-model's numbers",
           "arithmetic": "Table I arithmetic: the paper's own printed inputs recomputed"}
"""What a reproduced number depends on (the ``source`` of each entry of config/paper_values.yaml)."""


def headline_counts(df: pd.DataFrame) -> str:
    """'a of b agree' for each source separately: mixing them would count exact arithmetic and the
    q-model together with the simulations."""
    parts = []
    for source, text in SOURCES.items():
        sel = df["source"] == source
        parts.append(f"{text}: {int(df.loc[sel, 'agrees'].sum())} of {int(sel.sum())} agree")
    return "; ".join(parts)


def comparison_table(paper_values: list[dict], reproduced: dict[str, tuple[float, float, str]]) -> pd.DataFrame:
    """One row per paper number: quantity, paper value and its stated precision, reproduced
    value, standard error, and the deviation in units of sqrt(std_error^2 + precision^2);
    ``agrees`` when that is at most 2."""
    rows = []
    for item in paper_values:
        key = item["key"]
        if key not in reproduced:
            raise KeyError(f"paper_values.yaml: no reproduced value for key {key!r}")
        val, err, note = reproduced[key]
        paper = float(item["value"])
        prec = float(item.get("precision", printed_precision(paper)))
        scale = np.hypot(err if np.isfinite(err) else 0.0, prec)
        dev = (val - paper) / scale if scale > 0 else np.nan
        source = item.get("source", "simulation")
        if source not in SOURCES:
            raise KeyError(f"paper_values.yaml: key {key!r}: unknown source {source!r} (one of {', '.join(SOURCES)})")
        rows.append({"key": key, "quantity": item["quantity"], "where": item["where"], "source": source,
                     "reading_of": item.get("reading_of", key),
                     "paper": paper, "paper_precision": prec, "reproduced": val, "std_error": err,
                     "deviation_sigma": dev, "agrees": bool(np.isfinite(dev) and abs(dev) <= 2.0), "method": note})
    return pd.DataFrame(rows)


def compare_runs(a: pd.DataFrame, b: pd.DataFrame) -> pd.DataFrame:
    """Two comparison tables (``comparison_table`` of two runs, e.g. with another
    preparation protocol or softness) side by side: per quantity both values, their
    standard errors and ``z = (b - a) / sqrt(err_a^2 + err_b^2)``, the difference
    in units of its statistical error (NaN where neither value has an error, e.g.
    exact theory).  ``identical`` marks values equal to the last bit: results that do
    not depend on what changed (the q-model, theory).  Quantities present in one
    table only are dropped."""
    m = a[["key", "quantity", "reproduced", "std_error"]].merge(b[["key", "reproduced", "std_error"]], on="key",
                                                               suffixes=("_a", "_b"))
    err = np.hypot(m["std_error_a"].fillna(0.0), m["std_error_b"].fillna(0.0))
    diff = m["reproduced_b"] - m["reproduced_a"]
    m["identical"] = (diff == 0) | (m["reproduced_a"].isna() & m["reproduced_b"].isna())
    m["z"] = np.where((err > 0) & ~m["identical"], diff / err.where(err > 0, 1.0), np.nan)
    return m.rename(columns={"reproduced_a": "a", "reproduced_b": "b", "std_error_a": "err_a", "std_error_b": "err_b"})


def shared_seeds(a: str | os.PathLike, b: str | os.PathLike) -> tuple[int, int]:
    """How many packings of the run in results directory ``b`` (``packings/*/*.h5``) have a seed
    that a packing of run ``a`` has, and how many packings ``b`` holds (0, 0 without packings).
    Runs that share seeds share their noise, as far as their packings agree, so the ``z`` of
    :func:`compare_runs`, whose error is that of independent runs, then understates a change."""
    from .io import read_inventory

    def seeds(run: Path) -> list[int]:
        return [int(row["seed"]) for path in sorted(run.glob("packings/*/*.h5"))
                for row in read_inventory(path) if "seed" in row]

    in_a, in_b = set(seeds(Path(a))), seeds(Path(b))
    return sum(seed in in_a for seed in in_b), len(in_b)


SENSITIVITY_HISTOGRAMS = {"f_bulk": 4.0, "fz_bulk": 4.0, "w_bulk": 4.0, "w_bottom": 4.0, "f_l2l": 4.0}
"""Distributions (:data:`DISTRIBUTIONS`) compared bin by bin by :func:`compare_measurements`, with
the upper end (in units of the mean) of the compared range: beyond it the bins hold a few counts."""


def compare_measurements(a: EnsembleMeasurement, b: EnsembleMeasurement) -> pd.DataFrame:
    """Chi-square per degree of freedom between the distributions of two ensembles
    (:data:`SENSITIVITY_HISTOGRAMS`, :func:`granstat.stats.histogram_chi2`) and the
    difference of the bulk coordination ``<n_c + n_b>`` in standard errors."""
    from .stats import histogram_chi2

    rows = []
    for name, x_max in SENSITIVITY_HISTOGRAMS.items():
        pick, _ = DISTRIBUTIONS[name]
        chi2, dof = histogram_chi2(pick(a), pick(b), x_max)
        rows.append({"quantity": f"P({name})", "statistic": "chi2/dof", "value": chi2 / max(dof, 1), "dof": dof})
    (ca, ea), (cb, eb) = a.weights.coordination_bulk.mean(), b.weights.coordination_bulk.mean()
    rows.append({"quantity": "<n_c + n_b> bulk", "statistic": "z", "value": float((cb[0] - ca[0]) / np.hypot(ea[0], eb[0])),
                 "dof": 1})
    return pd.DataFrame(rows)


def to_markdown(df: pd.DataFrame) -> str:
    """A plain Markdown rendering (no optional dependencies)."""
    cols = ["quantity", "where", "source", "paper", "± stated", "reproduced", "std_error", "deviation", "agrees",
            "explained by"]
    lines = [headline_counts(df) + " -- within two combined uncertainties "
             "(deviation = (reproduced - paper) / sqrt(std_error^2 + stated precision^2)).", "",
             "| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    for _, r in df.iterrows():
        cells = [str(r["quantity"]), str(r["where"]), str(r["source"]), f"{r['paper']:.4g}", f"{r['paper_precision']:.2g}",
                 f"{r['reproduced']:.4g}", f"{r['std_error']:.2g}" if np.isfinite(r["std_error"]) else "-",
                 f"{r['deviation_sigma']:+.1f}" if np.isfinite(r["deviation_sigma"]) else "-",
                 "yes" if r["agrees"] else "**no**", str(r.get("explained_by", ""))]
        lines.append("| " + " | ".join(c.replace("|", "/") for c in cells) + " |")
    return "\n".join(lines) + "\n"


def markdown_table(df: pd.DataFrame, digits: int = 4) -> str:
    """Any table as plain Markdown (floats to ``digits`` significant digits, NaN as '-')."""
    def cell(v) -> str:
        if isinstance(v, (float, np.floating)):
            return "-" if not np.isfinite(v) else f"{v:.{digits}g}"
        return str(v).replace("|", "/")

    lines = ["| " + " | ".join(map(str, df.columns)) + " |", "|" + "---|" * len(df.columns)]
    lines += ["| " + " | ".join(cell(v) for v in row) + " |" for row in df.itertuples(index=False)]
    return "\n".join(lines) + "\n"


def crosscheck(a: EnsembleMeasurement, b: EnsembleMeasurement, seconds_per_packing: dict[str, np.ndarray],
               names: tuple[str, str] = ("granstat", "lammps")) -> pd.DataFrame:
    """The same physics through two engines, number by number: every number of
    :func:`granstat.summary.paper_numbers` of both ensembles with
    ``z = (b - a) / sqrt(err_a^2 + err_b^2)``; the chi2/dof of P(f), P'(f_z) and
    P(w) bulk and bottom (:func:`compare_measurements`); and the wall time per
    packing of each engine (``seconds_per_packing[name]``: one value per job)."""
    na, nb = names
    pa, pb = summary.paper_numbers(a), summary.paper_numbers(b)
    rows = []
    for key, (va, ea) in pa.items():
        vb, eb = pb[key]
        for idx in np.ndindex(va.shape):
            err = float(np.hypot(ea[idx], eb[idx]))
            diff = float(vb[idx] - va[idx])
            rows.append({"quantity": key + ("[" + ",".join(map(str, idx)) + "]" if idx else ""), "statistic": "value",
                         na: float(va[idx]), f"{na}_err": float(ea[idx]), nb: float(vb[idx]), f"{nb}_err": float(eb[idx]),
                         "z": diff / err if err > 0 else (0.0 if diff == 0 else np.nan)})
    for r in compare_measurements(a, b).itertuples():
        if r.statistic == "chi2/dof":
            rows.append({"quantity": r.quantity, "statistic": f"chi2/dof ({r.dof} bins)", "z": np.nan,
                         na: np.nan, nb: np.nan, "chi2_per_dof": float(r.value)})
    for name, m in ((na, a), (nb, b)):
        t = np.asarray(seconds_per_packing.get(name, []), float)
        rows.append({"quantity": f"wall time per packing, {name} (s)", "statistic": "mean over jobs",
                     name: float(t.mean()) if t.size else np.nan,
                     f"{name}_err": float(t.std(ddof=1) / np.sqrt(t.size)) if t.size > 1 else np.nan,
                     "z": np.nan, "packings": m.realizations})
    return pd.DataFrame(rows)


def depth_profiles(measurements: dict[str, EnsembleMeasurement]) -> pd.DataFrame:
    """rho_{n_c}(h) and <n_c + n_b>(h) of every ensemble (:func:`granstat.summary.depth_profile`),
    one row per (ensemble, height bin)."""
    rows = []
    for ens, m in measurements.items():
        p = summary.depth_profile(m)
        for b in range(p["h_lo"].size):
            row = {"ensemble": ens, "h_lo": p["h_lo"][b], "h_hi": p["h_hi"][b], "particles": p["particles"][b]}
            for k in range(p["rho"].shape[1]):
                row[f"rho_{k}"] = p["rho"][b, k]
                row[f"rho_{k}_err"] = p["rho_err"][b, k]
            row["coordination"] = p["coordination"][b]
            row["coordination_err"] = p["coordination_err"][b]
            rows.append(row)
    return pd.DataFrame(rows)


def softness_comparison(paper_values: list[dict], ms: dict[str, EnsembleMeasurement],
                        q: dict[str, QModelResult]) -> pd.DataFrame:
    """Sec. II-A ("harder particles gave similar results"): every simulation number of the
    comparison table for the paper's softness (``ms['amorphous']``, ``ms['crystalline']``)
    against harder particles (``ms['amorphous_hard']``, ``ms['crystalline_hard']``), with
    ``z = (hard - soft) / sqrt(err_soft^2 + err_hard^2)`` (:func:`compare_runs`), each beside
    the paper's value; then the chi2/dof of the main distributions (:func:`compare_measurements`)."""
    soft = comparison_table(paper_values, reproduced_values(ms["amorphous"], ms["crystalline"], q))
    hard = comparison_table(paper_values, reproduced_values(ms["amorphous_hard"], ms["crystalline_hard"], q))
    sim = soft["source"] == "simulation"
    df = compare_runs(soft[sim], hard[hard["source"] == "simulation"]).rename(
        columns={"a": "soft", "err_a": "soft_err", "b": "hard", "err_b": "hard_err"})
    df = df.merge(soft[["key", "paper"]], on="key")
    df["statistic"] = "value"
    rows = [df[["key", "quantity", "statistic", "paper", "soft", "soft_err", "hard", "hard_err", "z"]]]
    for ens in ("amorphous", "crystalline"):
        for r in compare_measurements(ms[ens], ms[f"{ens}_hard"]).itertuples():
            if r.statistic == "chi2/dof":
                rows.append(pd.DataFrame([{"key": f"{ens}_{r.quantity}", "quantity": f"{ens} {r.quantity}",
                                           "statistic": f"chi2/dof ({r.dof} bins)", "z": np.nan,
                                           "chi2_per_dof": float(r.value)}]))
    return pd.concat(rows, ignore_index=True)


def sensitivity_readings(amor: EnsembleMeasurement, crys: EnsembleMeasurement) -> pd.DataFrame:
    """The paper numbers that hang on a definition its missing footnotes leave open, under every
    reading granstat measures: the intralayer rule (angles and topological; bottom rho_{n_c} and
    the crystal's bulk rho_{n_c}), slice rescaling per realization or over the ensemble (second
    moments and relaxation depths), and the top surface as column-mean or maximum (top surface and
    relaxation depths).  One row per (paper key, definition, reading); ``default`` marks the
    reading the comparison table uses."""
    rows = []

    def add(key, definition, reading, v: summary.Value, default):
        rows.append({"key": key, "definition": definition, "reading": reading, "value": v.value, "std_error": v.err,
                     "default": bool(default)})

    for ens, m, region, keys in (("amorphous", amor, "bottom", {k: f"rho_bottom_{k}" for k in range(4)}),
                                 ("crystalline", crys, "bulk", {1: "rho_crystal_1", 2: "rho_crystal_2"})):
        configured = m.config.nc_rule_bulk if region == "bulk" else m.config.nc_rule_bottom
        for rule in m.config.rule_variants:
            rho, err = summary.rho_nc(m, region, rule)
            default = m.config.variant_index(rule) == m.config.variant_index(configured)
            for k, key in keys.items():
                add(key, "intralayer rule", rule, summary.Value(float(rho[k]), float(err[k])), default)
    for rescaling in summary.RESCALINGS:
        default = rescaling == "realization"
        add("f2_bulk", "slice rescaling", rescaling, summary.bulk_value(amor, "f2", rescaling), default)
        add("w2_bulk", "slice rescaling", rescaling, summary.bulk_value(amor, "w2", rescaling), default)
        prof = summary.slice_profile(amor, rescaling)
        k = summary.top_slice(amor)
        add("top_w2", "slice rescaling", rescaling, summary.Value(float(prof["w2"][k]), float(prof["w2_err"][k])), default)
        for key in ("w2", "f2"):
            add(f"relax_depth_{key}", "slice rescaling", rescaling, summary.relaxation_depth(amor, key, 0.9, rescaling),
                default)
    for w_from, fz_from in summary.TAIL_WINDOWS:
        default = (w_from, fz_from) == (summary.TAIL_FROM["w"], summary.TAIL_FROM["fz"])
        for region in ("bulk", "bottom"):
            add(f"pwtails_{region}", "tail-fit window", f"w >= {w_from:g}, f_z >= {fz_from:g}",
                pwtails_ratio(amor, region, w_from, fz_from), default)
    for top in summary.TOP_SURFACES:
        default = top == "column-mean"
        add("top_surface", "top surface", top, summary.top_surface(amor, top), default)
        for key in ("w2", "f2"):
            add(f"relax_depth_{key}", "top surface", top, summary.relaxation_depth(amor, key, 0.9, top_definition=top),
                default)
    return pd.DataFrame(rows)


def explain(comparison: pd.DataFrame, readings: pd.DataFrame) -> pd.DataFrame:
    """Adds ``explained_by`` to a comparison table: for a number that does not agree, every
    other reading that does -- a definition of :func:`sensitivity_readings`, or another row that
    reads the same statement of the paper (``reading_of`` in config/paper_values.yaml: a second
    reading of its words, another region it leaves unstated, the finite-depth prediction) -- and
    'unexplained' where none does.  Agreement as in :func:`comparison_table`: within two
    combined uncertainties."""
    out = comparison.copy()
    explained = []
    for r in comparison.itertuples():
        if r.agrees:
            explained.append("")
            continue
        found = []
        for a in readings[(readings["key"] == r.key) & ~readings["default"]].itertuples():
            sc = np.hypot(a.std_error if np.isfinite(a.std_error) else 0.0, r.paper_precision)
            if sc > 0 and abs(a.value - r.paper) <= 2 * sc:
                found.append(f"{a.definition}: {a.reading} gives {a.value:.4g}")
        same = comparison[(comparison["reading_of"] == r.reading_of) & (comparison["key"] != r.key)
                          & comparison["agrees"]]
        found += [f"another reading: {alt.quantity} gives {alt.reproduced:.4g}" for alt in same.itertuples()]
        found = "; ".join(found) or "unexplained"
        explained.append(found)
    out["explained_by"] = explained
    return out
