"""Ensemble-level results derived from an aggregated :class:`~granstat.measurement.EnsembleMeasurement`.

One function per result the paper reports, reading the accumulators of
:class:`~granstat.measurement.EnsembleMeasurement` (or one of their histograms); the figures (:mod:`granstat.plots`)
and the comparison table (:mod:`granstat.reproduction`) both use them, so each
number is computed in exactly one place.  Every result comes with a standard
error from realization-to-realization scatter (see :mod:`granstat.stats`);
where a result is a function of several histogram bins, the error is
propagated with the delta method from the per-bin scatter, neglecting
cross-bin covariance (stated where used).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .measurement import EnsembleMeasurement
from .stats import Histogram, TailFit, fit_exponential_tail
from .theory import pfz_from_pf

TAIL_FROM = {"f": 1.5, "fz": 1.0, "w": 1.5}
"""Default lower end of the exponential tail fits of P(f), P'(f_z) and P(w) (in units of the mean)."""
TAIL_WINDOWS = ((1.0, 0.5), (1.5, 1.0), (2.0, 1.5), (2.5, 2.0))
"""(start of the P(w) fit, start of the P'(f_z) fit): the windows over which Eq. (pwtails) is read;
the second is :data:`TAIL_FROM`."""


@dataclass(frozen=True)
class Value:
    value: float
    err: float


def rho_nc(m: EnsembleMeasurement, region: str, rule: str | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Fractions rho_{n_c} (n_c = 0..6) in ``region`` ("bulk" or "bottom")
    under ``rule`` (default: the configured rule of the region), with errors."""
    c = m.config
    rule = rule or (c.nc_rule_bulk if region == "bulk" else c.nc_rule_bottom)
    h = m.rules.region(region)
    dens, err = h.density()
    g = c.variant_index(rule)
    if h.total()[g] == 0:  # no particle in the region: the fractions are not determined
        return np.full_like(dens[g], np.nan), np.full_like(err[g], np.nan)
    return dens[g], err[g]


def pdf(h: Histogram) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(bin centres, density, error) of a 1-D histogram, or of the total of a
    grouped one (e.g. P(w) summed over n_c)."""
    dens, err = h.summed().density()
    return h.centers, dens, err


def decomposition(h: Histogram) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Components rho_{n_c} P_{n_c}(w) of Eq. (pwdecomp) of a P(w) grouped by n_c:
    (centres, dens[n_c], err[n_c])."""
    dens, err = h.density(h.total().sum())
    return h.centers, dens, err


def pnc_rescaled(h: Histogram, n_c: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """P_{n_c}(w) rescaled to <w> = 1 (Fig. 6): x = w / <w>_{n_c}, density <w> P(<w> x)."""
    dens, err = h.density()
    mean = h.mean_value()[n_c]
    return h.centers / mean, dens[n_c] * mean, err[n_c] * mean


def pdf_nc(h: Histogram, n_c: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """P_{n_c}(w) of a P(w) grouped by n_c, normalised on its own (w in units of the region's
    mean weight)."""
    dens, err = h.density()
    return h.centers, dens[n_c], err[n_c]


def mean_w_nc(h: Histogram) -> np.ndarray:
    """<w>_{n_c} for each n_c (bin-centre mean) of a P(w) grouped by n_c."""
    return h.mean_value()


def tail(h: Histogram, x_lo: float, n_c: int | None = None) -> TailFit:
    """Exponential tail rate of a measured distribution from ``x_lo`` on (documented fit,
    stats.fit_exponential_tail; :data:`TAIL_FROM` gives the default starts), of P_{n_c}(w)
    if ``n_c`` is given."""
    x, dens, err = pdf(h) if n_c is None else pdf_nc(h, n_c)
    return fit_exponential_tail(x, dens, err, x_lo)


def mean_from_hist(h: Histogram, mask: np.ndarray | None = None, fn=lambda x: x) -> Value:
    """Mean of fn(x) over binned samples, error by the delta method from the per-bin scatter."""
    x = fn(h.centers)
    c = h.counts.astype(float)
    r = max(h.realizations, 1)
    var_c = np.maximum(h.counts_sq / r - (c / r) ** 2, 0) * r * r / max(r - 1, 1)
    if mask is not None:
        c, x, var_c = c[mask], x[mask], var_c[mask]
    n = c.sum()
    mean = float(np.sum(c * x) / n)
    err = float(np.sqrt(np.sum((x - mean) ** 2 * var_c)) / n)
    return Value(mean, err)


def peak_position(h: Histogram, lo: float = 0.2, hi: float = 2.0) -> Value:
    """Location of the maximum of P(f) (the paper's "small peak around f = 0.7"):
    weighted parabola through the bins within 0.3 of the highest bin in [lo, hi]."""
    x, dens, err = pdf(h)
    sel = (x >= lo) & (x <= hi)
    if not np.any(dens[sel] > 0):  # no force in [lo, hi]: no peak to find
        return Value(np.nan, np.nan)
    k = np.flatnonzero(sel)[np.argmax(dens[sel])]
    near = np.abs(x - x[k]) <= 0.3 + 1e-9
    w = 1.0 / np.maximum(err[near], 1e-12) ** 2
    coef, cov = np.polyfit(x[near], dens[near], 2, w=np.sqrt(w), cov="unscaled")
    a, b = coef[0], coef[1]
    if a >= 0:
        return Value(float(x[k]), float(np.diff(x[:2])[0]))
    peak = -b / (2 * a)
    grad = np.array([b / (2 * a * a), -1 / (2 * a), 0.0])
    return Value(float(peak), float(np.sqrt(grad @ cov @ grad)))


def shape_chi2(a: Histogram, b: Histogram, x_max: float = 4.0) -> Value:
    """chi^2/dof of two measured distributions below ``x_max`` (:func:`granstat.stats.histogram_chi2`):
    "indistinguishable" is 1.  Its error is that of a noncentral chi^2 with ``dof`` degrees of
    freedom and noncentrality ``lambda = chi^2 - dof`` (the squared distance of the two true
    distributions in units of the errors), ``sqrt(2 (dof + 2 lambda)) / dof``: ``sqrt(2 / dof)`` for
    one distribution, and larger, as the sampling scatter of ``chi^2`` is, for two different ones."""
    from .stats import histogram_chi2

    chi2, dof = histogram_chi2(a, b, x_max)
    dof = max(dof, 1)
    lam = max(chi2 - dof, 0.0)
    return Value(chi2 / dof, float(np.sqrt(2.0 * (dof + 2.0 * lam)) / dof))


JACKKNIFE_MIN_BATCHES = 5
"""Fewest batches per ensemble for :func:`shape_chi2_jackknife` (with fewer the jackknife's own
scatter exceeds ~30 %; the readings then keep :func:`shape_chi2`'s error)."""


def shape_chi2_jackknife(batches_a: Sequence[Histogram], batches_b: Sequence[Histogram],
                         x_max: float = 4.0) -> Value:
    """:func:`shape_chi2` of the merged batches of two independent ensembles, with the error of a
    delete-one-batch jackknife over the batches of each, added in quadrature: ``var = sum over the
    two ensembles of (n - 1)/n sum_i (c_(i) - mean c_(.))^2``, ``c_(i)`` the reading without batch
    ``i``.  Batches are independent, so this is the reading's sampling scatter whatever the
    correlations between the bins of one packing, which the noncentral-chi2 error ignores: where
    two distributions differ by many errors, ``chi2 - dof`` is a sum of the bins' differences
    times their fluctuations, and a packing whose forces all shift moves every bin one way (the
    crystal's readings scattered ~2.5x their noncentral error between runs of the same physics)."""
    if min(len(batches_a), len(batches_b)) < JACKKNIFE_MIN_BATCHES:
        raise ValueError(f"shape_chi2_jackknife: needs >= {JACKKNIFE_MIN_BATCHES} batches per ensemble, "
                         f"got {len(batches_a)} and {len(batches_b)}")
    whole = [_merged(batches_a), _merged(batches_b)]
    value = shape_chi2(whole[0], whole[1], x_max).value
    var = 0.0
    for side, batches in enumerate((batches_a, batches_b)):
        readings = []
        for left_out in _leave_one_out(batches):
            pair = list(whole)
            pair[side] = left_out
            readings.append(shape_chi2(pair[0], pair[1], x_max).value)
        n = len(readings)
        var += (n - 1) / n * float(np.sum((np.asarray(readings) - np.mean(readings)) ** 2))
    return Value(value, float(np.sqrt(var)))


def _merged(batches: Sequence[Histogram]) -> Histogram:
    out = batches[0]
    for h in batches[1:]:
        out = out.merge(h)
    return out


def _leave_one_out(batches: Sequence[Histogram]) -> list[Histogram]:
    """The merge of all batches but one, for each one (prefix and suffix merges: O(n))."""
    n = len(batches)
    empty = Histogram.empty(batches[0].edges, batches[0].counts.shape[:-1])
    prefix, suffix = [empty], [empty]
    for i in range(n):
        prefix.append(prefix[-1].merge(batches[i]))
        suffix.append(suffix[-1].merge(batches[n - 1 - i]))
    return [prefix[i].merge(suffix[n - 1 - i]) for i in range(n)]


def plateau_ratio(h: Histogram, peak: tuple[float, float] = (0.3, 1.2), low: tuple[float, float] = (0.1, 0.2)) -> Value:
    """Height of the maximum of P(f) in ``peak`` over its mean height in ``low`` (Sec. II-B: the bulk
    P(f) has a small peak, the layer-to-layer one "becomes a plateau": a ratio of 1); error from
    the two bins' errors.  Not determined (NaN) if no force falls in ``low`` or in ``peak``, as in
    a small sample."""
    x, dens, err = pdf(h)
    in_peak = (x >= peak[0]) & (x <= peak[1])
    k = np.flatnonzero(in_peak)[np.argmax(dens[in_peak])]
    in_low = (x >= low[0]) & (x <= low[1])
    lo, lo_err = float(dens[in_low].mean()), float(np.sqrt(np.sum(err[in_low] ** 2)) / in_low.sum())
    if not (lo > 0.0 and dens[k] > 0.0):
        return Value(np.nan, np.nan)
    ratio = float(dens[k] / lo)
    return Value(ratio, float(ratio * np.hypot(err[k] / dens[k], lo_err / lo)))


RESCALINGS = ("realization", "ensemble")
"""How forces and weights are rescaled within a slice (Sec. II-B; the paper's words allow both):
by the slice's mean in each realization (granstat's default), or over the whole ensemble."""


def slice_profile(m: EnsembleMeasurement, rescaling: str = "realization") -> dict[str, np.ndarray]:
    """<w^2>(h) and <f^2>(h) per 1-d slice (Fig. 11), slice centres and mean particle counts.
    ``rescaling="ensemble"`` divides by the slice's mean over all realizations: then
    <x^2> = <X^2>_slice / <X>_slice^2 over the pooled samples, with a jackknife error over
    realizations."""
    sl = m.slices
    cnt, _ = sl.slice_particles.mean()
    if rescaling == "realization":
        w2, w2e = sl.slice_w2.mean()
        f2, f2e = sl.slice_f2.mean()
    elif rescaling == "ensemble":
        (w2, w2e), (f2, f2e) = (_pooled_second_moment(raw) for raw in (sl.slice_raw_w, sl.slice_raw_f))
    else:
        raise ValueError(f"unknown rescaling {rescaling!r}; choose one of {RESCALINGS}")
    h = np.arange(w2.size) + 0.5
    return {"h": h, "w2": w2, "w2_err": w2e, "f2": f2, "f2_err": f2e, "count": cnt}


def _pooled_second_moment(raw) -> tuple[np.ndarray, np.ndarray]:
    """<X^2>/<X>^2 per slice over the pooled samples of all realizations, jackknife error."""
    order = np.argsort(raw.index, kind="stable")
    v = raw.values[order]  # (realizations, 3, slices): count, sum, sum of squares
    tot = v.sum(axis=0)
    with np.errstate(invalid="ignore", divide="ignore"):
        full = tot[2] * tot[0] / tot[1] ** 2
        r = v.shape[0]
        if r < 2:
            return full, np.full_like(full, np.nan)
        loo = (tot[None] - v)
        jk = loo[:, 2] * loo[:, 0] / loo[:, 1] ** 2
        err = np.sqrt((r - 1) / r * np.nansum((jk - jk.mean(axis=0)) ** 2, axis=0))
    full = np.where(tot[0] > 0, full, np.nan)
    return full, np.where(tot[0] > 0, err, np.nan)


TOP_SURFACES = ("column-mean", "maximum")
"""Definitions of the top surface (the paper puts it "near h = 46" without saying how): the mean
over 1-d columns of the highest particle centre (granstat's default), or the highest centre."""


def top_surface(m: EnsembleMeasurement, definition: str = "column-mean") -> Value:
    if definition not in TOP_SURFACES:
        raise ValueError(f"unknown top-surface definition {definition!r}; choose one of {TOP_SURFACES}")
    v, e = (m.slices.top_surface if definition == "column-mean" else m.slices.top_surface_max).mean()
    return Value(float(v[0]), float(e[0]))


def bulk_value(m: EnsembleMeasurement, key: str, rescaling: str = "realization") -> Value:
    """Mean of a slice profile over the bulk slices, error from the slices' errors."""
    prof = slice_profile(m, rescaling)
    lo, hi = m.config.bulk
    sel = (prof["h"] > lo) & (prof["h"] < hi) & np.isfinite(prof[key])
    if not sel.any():  # no bulk slice holds a particle
        return Value(np.nan, np.nan)
    return Value(float(np.mean(prof[key][sel])), float(np.sqrt(np.sum(prof[key + "_err"][sel] ** 2)) / sel.sum()))


def top_slice(m: EnsembleMeasurement) -> int:
    """Topmost slice holding at least half the bulk slices' mean particle count."""
    prof = slice_profile(m)
    lo, hi = m.config.bulk
    bulk_count = np.nanmean(prof["count"][(prof["h"] > lo) & (prof["h"] < hi)])
    full = np.flatnonzero(np.nan_to_num(prof["count"]) >= 0.5 * bulk_count)
    return int(full.max())


def relaxation_depth(m: EnsembleMeasurement, key: str, fraction: float = 0.9, rescaling: str = "realization",
                     top_definition: str = "column-mean") -> Value:
    """Depth below the top surface where <x^2>(h) - 1 first reaches ``fraction`` of
    its bulk value, scanning down from the top (Sec. VII-A: "approximately 10
    particle diameters").  Error: the top surface's scatter plus half a slice."""
    prof = slice_profile(m, rescaling)
    bulk = bulk_value(m, key, rescaling).value
    top = top_surface(m, top_definition)
    k = top_slice(m)
    target = 1.0 + fraction * (bulk - 1.0)
    for j in range(k, -1, -1):
        if np.isfinite(prof[key][j]) and prof[key][j] >= target:
            return Value(float(top.value - prof["h"][j]), float(np.hypot(top.err, 0.5)))
    return Value(np.nan, np.nan)


def pfz_prediction(m: EnsembleMeasurement, fz: np.ndarray) -> np.ndarray:
    """Eq. (pfzdiv) applied to the measured bulk P(f) (the solid line of Fig. 4)."""
    h = m.forces.f_bulk
    dens, _ = h.density()
    return pfz_from_pf(fz, (h.edges, dens))


def ncnb_table(m: EnsembleMeasurement, kmax: int = 4) -> tuple[np.ndarray, np.ndarray]:
    """rho_{n_c n_b} in the bulk (Table II), every contact counted: (fractions, errors), [n_c, n_b]."""
    h = m.weights.ncnb_bulk
    dens, err = h.density(h.total().sum())
    if h.total().sum() == 0:  # no particle in the bulk
        dens, err = np.full_like(dens, np.nan), np.full_like(err, np.nan)
    return dens[: kmax + 1, : kmax + 1], err[: kmax + 1, : kmax + 1]


def coordination(m: EnsembleMeasurement) -> Value:
    v, e = m.weights.coordination_bulk.mean()
    return Value(float(v[0]), float(e[0]))


def tails_check(m: EnsembleMeasurement, region: str, w_from: float | None = None,
                fz_from: float | None = None) -> dict[str, Value]:
    """Eq. (pwtails): measured tail rate gamma of P(w) against alpha <n_c> and the
    corrected alpha sum_{n_c} rho_{n_c} <w>_{n_c} / <w>_1 (Sec. V-A).

    ``alpha`` is the tail rate of P'(f_z) with f_z in units of its own mean
    (f_z histograms are in units of <F>, so alpha = rate * <f_z>).  For the
    bottom, P'(f_z) of the layer-to-layer forces is used.  The fits start at
    ``w_from`` and ``fz_from`` (default :data:`TAIL_FROM`)."""
    if region not in ("bulk", "bottom"):
        raise ValueError(f"unknown region {region!r}; choose 'bulk' or 'bottom'")
    bulk = region == "bulk"
    fz_fit = tail(m.forces.fz_bulk if bulk else m.forces.fz_l2l, TAIL_FROM["fz"] if fz_from is None else fz_from)
    fz_mean, fz_mean_e = (m.forces.fz_mean_bulk if bulk else m.forces.fz_mean_l2l).mean()
    alpha = fz_fit.rate * fz_mean[0]
    alpha_err = float(np.hypot(fz_fit.rate_err * fz_mean[0], fz_fit.rate * fz_mean_e[0]))
    w_hist = m.weights.w_bulk if bulk else m.weights.w_bottom
    w_fit = tail(w_hist, TAIL_FROM["w"] if w_from is None else w_from)
    rho, rho_e = rho_nc(m, region)
    nc = np.arange(rho.size)
    mean_nc = float(np.sum(rho * nc))
    mean_nc_e = float(np.sqrt(np.sum((rho_e * nc) ** 2)))
    wmean = mean_w_nc(w_hist)
    n_eff = float(np.nansum(rho[1:] * wmean[1:]) / wmean[1]) if wmean[1] > 0 else np.nan
    return {"alpha": Value(alpha, alpha_err), "gamma": Value(w_fit.rate, w_fit.rate_err),
            "mean_nc": Value(mean_nc, mean_nc_e), "alpha_mean_nc": Value(alpha * mean_nc, alpha_err * mean_nc),
            "n_eff": Value(n_eff, np.nan), "alpha_n_eff": Value(alpha * n_eff, alpha_err * n_eff)}


def paper_numbers(m: EnsembleMeasurement, kmax: int = 4) -> dict[str, tuple[np.ndarray, np.ndarray]]:
    """The paper's headline numbers of one measured ensemble, each as (value, error)
    arrays, under the names ``granstat analyse`` prints: bulk and bottom
    rho_{n_c} (n_c = 0..kmax; Fig. 5), Table II in percent ([n_c][n_b]), the
    bulk <n_c + n_b>, the top surface, the bulk <f^2> and <w^2> (Fig. 11) and
    the position of the peak of the bulk P(f) (Sec. II-B)."""
    out: dict[str, tuple[np.ndarray, np.ndarray]] = {}
    for region in ("bulk", "bottom"):
        rho, err = rho_nc(m, region)
        out[f"rho_{region}"] = (rho[: kmax + 1], err[: kmax + 1])
    frac, err = ncnb_table(m, kmax)
    out["table2_pct"] = (100 * frac, 100 * err)
    for name, v in (("coordination_bulk", coordination(m)), ("top_surface", top_surface(m)),
                    ("f2_bulk", bulk_value(m, "f2")), ("w2_bulk", bulk_value(m, "w2")),
                    ("pf_peak", peak_position(m.forces.f_bulk))):
        out[name] = (np.array(v.value), np.array(v.err))
    return out


def log_binned(t: np.ndarray, y: np.ndarray, err: np.ndarray, per_decade: int = 10
               ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Averages of ``y`` in logarithmic bins of ``t`` (``per_decade`` per decade): bin-mean
    t, mean y and its error ``sqrt(sum err^2) / count`` (the per-point errors of a q-model
    depth profile are independent between layers only approximately; this is the error of
    the mean if they were)."""
    t, y, err = (np.asarray(a, float) for a in (t, y, err))
    ok = (t > 0) & np.isfinite(y)
    t, y, err = t[ok], y[ok], err[ok]
    lo = np.floor(np.log10(t.min()) * per_decade) / per_decade
    hi = np.ceil(np.log10(t.max()) * per_decade) / per_decade + 1.0 / per_decade
    edges = np.logspace(lo, hi, int(round((hi - lo) * per_decade)) + 1)
    k = np.digitize(t, edges) - 1
    out_t, out_y, out_e = [], [], []
    for b in np.unique(k):
        sel = k == b
        out_t.append(t[sel].mean())
        out_y.append(y[sel].mean())
        out_e.append(np.sqrt(np.sum(err[sel] ** 2)) / sel.sum())
    return np.array(out_t), np.array(out_y), np.array(out_e)


def depth_profile(m: EnsembleMeasurement, kmax: int = 4) -> dict[str, np.ndarray]:
    """rho_{n_c}(h) (bulk n_c rule) and <n_c + n_b>(h) (every contact) in height bins of
    ``analysis.depth_bin``, bottom particles excluded: ``h_lo, h_hi, particles`` (per
    realization), ``rho`` and ``rho_err`` (bins, kmax + 1), ``coordination`` and its error.
    Bins holding fewer than one particle per realization are NaN."""
    edges = m.config.depth_edges
    nc, ncnb = m.depth.nc_depth, m.depth.ncnb_depth
    nb = edges.size - 1
    dens, err = nc.density()
    count = nc.total() / max(nc.realizations, 1)
    coord = np.full(nb, np.nan)
    coord_err = np.full(nb, np.nan)
    for g in range(nb):
        if count[g] >= 1.0:
            v = mean_from_hist(ncnb.group(g))
            coord[g], coord_err[g] = v.value, v.err
    rho, rho_err = dens[:, : kmax + 1].copy(), err[:, : kmax + 1].copy()
    rho[count < 1.0] = np.nan
    rho_err[count < 1.0] = np.nan
    return {"h_lo": edges[:-1], "h_hi": edges[1:], "particles": count, "rho": rho, "rho_err": rho_err,
            "coordination": coord, "coordination_err": coord_err}


def rho_deep(m: EnsembleMeasurement) -> tuple[np.ndarray, np.ndarray]:
    """rho_{n_c} (bulk n_c rule) in ``analysis.deep_region`` (default 1 <= h < 10, above the bottom layer)."""
    dens, err = m.depth.rho_deep.density()
    return dens[0], err[0]
