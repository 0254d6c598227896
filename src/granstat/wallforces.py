"""Contact-geometry estimates from a sample of particle-wall forces (Sec. IV-B).

The paper reads three numbers off a measured wall-force distribution P(w)
(``w = F / <F>``; Eqs. pncscaling, pwdecomp, pwtails) and turns them into a
row of Table I:

* ``rho_0``: the fraction of particles with no contact from above, "the
  height of the delta-peak times the bin width".
* ``rho_1``: from ``lim_{w -> 0+} P(w) = rho_1 P_1(0)``, "after subtracting
  the delta-like data points", with ``P_1(0) = 0.5`` (the paper's choice; its
  footnote is missing from the source).  Only ``rho_1 P_1(0) = P(0+)`` is a
  property of the data: ``rho_1`` is as good as the assumed ``P_1(0)``.
* ``gamma``: the exponential tail rate of P(w) (:func:`granstat.stats.fit_exponential_tail`).

The delta peak is not at ``w = 0``: a particle with no contact from above
still presses its own weight ``m g`` on the wall, ``w_0 = m g / <F>`` (a few
per cent of ``<F>`` under a pile of ~45 layers), broadened by polydispersity
and by almost horizontal (intralayer) contacts.  Counting the first bin, as
the paper's recipe does, therefore depends on the bin width and on how far
the peak is smeared.  The estimator here instead fits the small-w part of
P(w), ``0 <= w < w_fit``, by binned Poisson maximum likelihood on fine bins,
as a peak of finite width plus a smooth continuum::

    P(w) = rho_0 G(w) + (G * C)(w),   C(x) = a + b x + c x^2 + d x^3  (x >= 0)

for ``0 <= w < w_fit``: ``G = N(mu, sigma)`` is the own-weight peak of the
n_c = 0 particles, and the continuum ``C`` of the particles with forces from
above is convolved with the same ``G``, because each of them presses its own
weight on the wall too (Eq. defweight; the paper's ``lim_{w -> 0}`` neglects
``m g``, Eq. trafo).  ``rho_0`` is the peak's weight, ``P(0+) = C(0) = a`` and
``rho_1 = a / P_1(0)``.  Errors are the spread of
the estimates over bootstrap resamples of the forces.

It says when the data do not determine a number: a fraction whose bootstrap
spread exceeds :data:`UNDETERMINED_SPREAD` is reported as not determined, so are
``rho_0`` and ``P(0+)`` when no peak stands clear of ``w = 0`` (:data:`PEAK_RESOLUTION`) or too few
forces lie below ``w_fit`` for the fit (:data:`MIN_SMALL_W`), ``rho_0`` when the fit and every
resample put no weight in the peak (on its bound, where the resamples give no error), and
estimates outside their physical range (``rho in [0, 1]``,
``rho_0 + rho_1 <= 1``, ``<n_c> >= 0``) are flagged with the reason and never
passed on to Table I.  ``rho_2`` and ``rho_3`` cannot be determined from
wall forces at all (Sec. IV-B); Table I's two scenarios, ``rho_2 = rho_3``
and ``rho_3 = 0``, stand in for them (:func:`granstat.theory.rubber_table`).

The estimator is validated on samples whose truth is known (synthetic
mixtures, q-model bottoms, the simulated bottom's wall forces with their
counted ``n_c``): :func:`granstat.reproduction.wall_force_validation`.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy import optimize, special

from . import theory
from .stats import Histogram, fit_exponential_tail

UNDETERMINED_SPREAD = 0.05
"""A fraction rho whose bootstrap standard deviation exceeds this (1/20 of its
range [0, 1]) is reported as not determined by the data."""

PEAK_RESOLUTION = 2.0
"""The n_c = 0 peak is resolved from ``w = 0`` when its fitted position is at least this many
widths above it.  Otherwise the data show no own-weight peak (the paper's ``m g -> 0``), and the
fit trades a peak at ``w ~ 0`` against the continuum's value there: on 40 samples of a pure
exponential (rho_0 = 0, P(0+) = 1) the fitted peak sat at 0.0-1.5 widths with a weight of up to
0.14, and P(0+) came out at 0.77 on average with a spread of 0.26 between samples (their bootstrap
errors 0.05-0.27; 0.03 on the validation table's sample).  Resolved peaks fitted at 2.3-2.6 widths
(own weight 0.05 +- 0.02 <F_c>, 40 samples), 3.5-5.4 (0.02 +- 0.005), 4.4 on the simulated bottom,
8-9 on the q-model bottoms."""

BOOTSTRAP = 200
"""Bootstrap resamples behind each error.  On the simulated bottom's 25469 wall forces the error of
rho_0 from 40 resamples scattered by +-25 % from one block of resamples to the next (0.0007-0.0012
in ten blocks of 40), against 0.00099 from 200 and 0.00104 from 400."""

MIN_SAMPLES = 200
"""Fewest forces the estimator accepts: below this the small-w fit has a few
counts per bin."""

MIN_SMALL_W = 50
"""Fewest forces below ``w_fit`` that the small-w fit takes.  It has seven parameters (the peak's
weight, position and width, and the continuum's four coefficients); with fewer forces there --
forces all near their mean, or a sensor that records nothing small -- its answer is where it
started (300 equal forces gave rho_0 = 0.000 +- 0.000, with a "peak" at the start's w = 0.05, and
a bootstrap that cannot spread what no resample holds), so rho_0 and P(0+) are then not
determined."""

INPUT_FORMAT_HELP = """\
Input: delimited text (CSV by default), one particle-wall force per row, in any
unit (the forces are divided by their mean). With a header row, --column names
the column; without one (detected: the first row is all numbers), columns are
numbered from 0. --column is required when several columns are numeric. Use
--sep ';' and --decimal ',' for files with decimal commas. Rows with an empty
or non-finite force are dropped and counted; negative forces are an error."""


@dataclass(frozen=True)
class ForceSample:
    """Forces read from a file, with what was read and from where."""

    forces: np.ndarray
    column: str
    header: bool
    rows: int
    dropped: int

    def describe(self) -> str:
        head = "header row" if self.header else "no header row"
        return (f"{self.forces.size} forces from column {self.column!r} ({head}, {self.rows} rows"
                + (f", {self.dropped} empty or non-finite dropped" if self.dropped else "") + ")")


def read_force_column(path: str | Path, column: str | None = None, sep: str = ",", decimal: str = ".") -> ForceSample:
    """Read one column of forces from delimited text (see :data:`INPUT_FORMAT_HELP`);
    :class:`ValueError` names the file and the problem."""
    import pandas as pd

    path = Path(path)
    if not path.is_file():
        raise ValueError(f"{path}: no such file")
    sep = "\t" if sep in ("\\t", "tab") else sep
    try:
        raw = pd.read_csv(path, header=None, sep=sep, decimal=decimal, dtype=str, skip_blank_lines=True,
                          comment="#", engine="python")
    except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as exc:
        why = str(exc).strip().splitlines()[0] if str(exc).strip() else "empty"
        raise ValueError(f"{path}: cannot read as delimited text with --sep {sep!r} ({why})") from None
    if raw.empty:
        raise ValueError(f"{path}: no rows")

    def numeric(series):
        text = series.str.strip()
        if decimal == ",":
            text = text.str.replace(",", ".", regex=False)
        return pd.to_numeric(text, errors="coerce")

    first = numeric(raw.iloc[0])
    header = bool(first.isna().any())
    if header:
        names = [str(v).strip() for v in raw.iloc[0]]
        body = raw.iloc[1:].reset_index(drop=True)
    else:
        names = [str(k) for k in range(raw.shape[1])]
        body = raw
    body.columns = names
    values = {name: numeric(body[name]) for name in names}
    is_numeric = [n for n in names if values[n].notna().sum() > 0 and values[n].notna().mean() >= 0.9]
    if column is None:
        if not is_numeric:
            hint = "" if sep != "," or raw.shape[1] > 1 else "; if it uses ';' and decimal commas pass --sep ';' --decimal ','"
            raise ValueError(f"{path}: no numeric column{hint}")
        if len(is_numeric) > 1:
            raise ValueError(f"{path}: {len(is_numeric)} numeric columns ({', '.join(is_numeric)}); choose one with --column")
        column = is_numeric[0]
    elif column not in names:
        raise ValueError(f"{path}: no column {column!r} (columns: {', '.join(names)})")
    col = values[column]
    text = body[column].fillna("").str.strip()
    bad = col.isna() & (text != "")
    if bad.any():
        row = int(np.flatnonzero(bad.to_numpy())[0]) + (2 if header else 1)
        raise ValueError(f"{path}: column {column!r} row {row}: {body[column].iloc[row - (2 if header else 1)]!r} "
                         f"is not a number (wrong --sep or --decimal?)")
    forces = col.to_numpy(dtype=np.float64)
    finite = np.isfinite(forces)
    forces = forces[finite]
    if np.any(forces < 0):
        raise ValueError(f"{path}: column {column!r} has negative forces (the wall only pushes)")
    return ForceSample(forces, column, header, int(body.shape[0]), int((~finite).sum()))


@dataclass(frozen=True)
class Estimate:
    """A number with its error; ``determined`` is False when the data cannot fix it."""

    value: float
    error: float
    determined: bool = True

    def text(self, digits: int = 3) -> str:
        if not self.determined:
            return "not determined" + (f" (bootstrap spread +- {self.error:.2g})" if math.isfinite(self.error) else "")
        return f"{self.value:.{digits}f} +- {self.error:.{digits}f}"


@dataclass(frozen=True)
class WallForceEstimate:
    """Estimates from one sample of wall forces; read-only."""

    samples: int
    rho0: Estimate
    rho1: Estimate
    p_zero: Estimate
    """P(0+) = rho_1 P_1(0), the data's own number."""
    p1_zero: float
    """The assumed P_1(0)."""
    peak_position: float
    """Fitted position mu of the n_c = 0 peak, in units of <F>."""
    peak_width: float
    gamma: Estimate
    tail_range: tuple[float, float] = (math.nan, math.nan)
    """Window [lo, hi] of w on which gamma was fitted."""
    table_row: dict = field(default_factory=dict)
    """Table I row (<n_c>, alpha-hat for both scenarios), empty when not computable."""
    flags: tuple[str, ...] = ()
    """Reasons why an estimate is unphysical or not determined."""
    bootstrap: int = BOOTSTRAP
    """Bootstrap resamples behind each error."""

    @property
    def unphysical(self) -> bool:
        return any(f.startswith("unphysical") for f in self.flags)

    def as_dict(self) -> dict:
        out: dict = {"samples": self.samples, "bootstrap": self.bootstrap, "p1_zero_assumed": self.p1_zero,
                     "peak_position": self.peak_position, "peak_width": self.peak_width}
        for name in ("rho0", "rho1", "p_zero", "gamma"):
            e = getattr(self, name)
            out[name] = e.value if e.determined else math.nan
            out[name + "_err"] = e.error
            out[name + "_determined"] = e.determined
        for k in ("nc_rho2_eq_rho3", "alpha_rho2_eq_rho3", "nc_rho3_zero", "alpha_rho3_zero"):
            out[k] = float(self.table_row.get(k, math.nan))
        out["flags"] = "; ".join(self.flags)
        return out

    def report(self) -> str:
        lines = [f"samples            {self.samples}   (errors: spread over {self.bootstrap} bootstrap resamples)",
                 f"rho_0              {self.rho0.text()}   "
                 + (f"(n_c = 0 peak at w = {self.peak_position:.3f}, width {self.peak_width:.3f})"
                    if math.isfinite(self.peak_position) else "(no small-w fit)"),
                 f"P(0+)              {self.p_zero.text()}   (= rho_1 P_1(0))",
                 f"rho_1              {self.rho1.text()}   (assuming P_1(0) = {self.p1_zero:g})",
                 f"gamma              {self.gamma.text(2)}",
                 "rho_2, rho_3       not determined by wall forces (Sec. IV-B)"]
        if self.table_row:
            r = self.table_row
            lines.append(f"rho_2 = rho_3      <n_c> = {r['nc_rho2_eq_rho3']:.2f}, alpha = {r['alpha_rho2_eq_rho3']:.2f}")
            lines.append(f"rho_3 = 0          <n_c> = {r['nc_rho3_zero']:.2f}, alpha = {r['alpha_rho3_zero']:.2f}")
        else:
            lines.append("Table I row        not computed (see the notes)")
        lines += [f"note: {f}" for f in self.flags]
        return "\n".join(lines)


def _small_w_density(theta: np.ndarray, w: np.ndarray) -> np.ndarray:
    """``rho0 G(w) + (G * C)(w)``: the n_c = 0 peak G = N(mu, sigma) and the
    continuum ``C(x) = a + b x + c x^2 + d x^3`` (x >= 0) convolved with the same
    G, because every particle presses its own weight on the wall on top of the
    forces from above.  The convolution is exact (moments of a truncated normal)."""
    rho0, mu, sigma, a, b, c, d = theta
    u = w - mu
    t = u / sigma
    cdf = 0.5 * special.erfc(-t / math.sqrt(2.0))
    pdf = np.exp(-0.5 * t * t) / math.sqrt(2.0 * math.pi)
    s2 = sigma * sigma
    cont = (a * cdf + b * (u * cdf + sigma * pdf) + c * ((u * u + s2) * cdf + u * sigma * pdf)
            + d * ((u**3 + 3 * u * s2) * cdf + (u * u + 2 * s2) * sigma * pdf))
    peak_mass = 0.5 * special.erfc(-mu / (sigma * math.sqrt(2.0)))  # the peak's mass on w >= 0
    return rho0 * pdf / (sigma * peak_mass) + cont


def _small_w_model(theta: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """Probability mass per bin of :func:`_small_w_density` (Simpson's rule per bin)."""
    mid = 0.5 * (edges[1:] + edges[:-1])
    f_e, f_m = _small_w_density(theta, edges), _small_w_density(theta, mid)
    return np.diff(edges) * (f_e[:-1] + 4 * f_m + f_e[1:]) / 6.0


def _fit_small_w(counts: np.ndarray, n_total: int, edges: np.ndarray, start: np.ndarray | None = None) -> np.ndarray:
    """Binned Poisson maximum likelihood of :func:`_small_w_model` (``counts`` on ``edges``)."""
    w_fit, h = edges[-1], edges[1] - edges[0]
    grid = np.linspace(0.0, w_fit, 41)

    def nll(theta):
        mass = _small_w_model(theta, edges)
        poly = theta[3] + grid * (theta[4] + grid * (theta[5] + grid * theta[6]))
        penalty = 1e6 * np.sum(np.minimum(poly, 0.0) ** 2)  # the continuum is a density: >= 0
        lam = np.maximum(n_total * mass, 1e-300)
        return float(np.sum(lam - counts * np.log(lam))) + penalty

    density = counts / n_total / h
    starts = []
    if start is not None:  # a bootstrap resample starts from the fit to the data
        starts.append(start)
    else:
        tail = density[len(density) // 2:].mean()
        for mu0 in (edges[np.argmax(counts[: max(3, len(counts) // 4)])] + h / 2, 0.1 * w_fit):
            for s0 in (2 * h, 0.05 * w_fit):
                rho_guess = max(float(np.sum(density[: max(1, int((mu0 + 2 * s0) / h))] - tail) * h), 1e-3)
                starts.append(np.array([min(rho_guess, 0.9), mu0, s0, tail, 0.0, 0.0, 0.0]))
    bounds = [(0.0, 1.0), (0.0, 0.5 * w_fit), (0.5 * h, 0.25 * w_fit), (0.0, None)] + [(None, None)] * 3
    best = None
    for x0 in starts:
        res = optimize.minimize(nll, x0, method="L-BFGS-B", bounds=bounds)
        if best is None or res.fun < best.fun:
            best = res
    return best.x


def estimate_from_wall_forces(forces: np.ndarray, bin_width: float = 0.05, tail_min: float = 1.5,
                              p1_zero: float = 0.5, w_fit: float = 0.5, fine_bin: float = 0.005,
                              bootstrap: int = BOOTSTRAP, seed: int = 0) -> WallForceEstimate:
    """Estimate rho_0, P(0+), rho_1, gamma and the Table I row from wall forces
    (see the module docstring).  ``bin_width`` is the histogram bin of the tail
    fit; the small-w fit uses bins of ``fine_bin`` on ``[0, w_fit)`` (units of
    <F>).  Errors: standard deviation over ``bootstrap`` resamples (:data:`BOOTSTRAP`; seeded
    by ``seed``: the same forces give the same answer)."""
    forces = np.asarray(forces, dtype=np.float64).ravel()
    forces = forces[np.isfinite(forces)]
    if forces.size < MIN_SAMPLES:
        raise ValueError(f"need at least {MIN_SAMPLES} finite wall forces, got {forces.size}")
    if np.any(forces < 0):
        raise ValueError("wall forces must be non-negative")
    if not forces.mean() > 0:
        raise ValueError("all wall forces are zero")
    if not 0 < fine_bin < w_fit / 20:
        raise ValueError(f"fine_bin must be in (0, w_fit/20), got {fine_bin}")
    if bootstrap < 2:
        raise ValueError(f"bootstrap must be >= 2 (a spread needs two resamples), got {bootstrap}")
    w = forces / forces.mean()
    n = w.size
    edges = np.arange(0.0, w_fit + 0.5 * fine_bin, fine_bin)
    counts = np.histogram(w, edges)[0].astype(np.float64)
    small = int(counts.sum())
    if small >= MIN_SMALL_W:
        theta = _fit_small_w(counts, n, edges)
        # bootstrap: resample the forces (multinomial on the fine bins plus everything above w_fit)
        rng = np.random.default_rng(seed)
        probs = np.append(counts, n - small) / n
        boot = np.array([_fit_small_w(rng.multinomial(n, probs)[:-1].astype(np.float64), n, edges, theta)
                         for _ in range(bootstrap)])
        spread = boot.std(axis=0, ddof=1)
    else:
        theta = spread = np.full(7, np.nan)
    rho0_v, p0_v = float(theta[0]), float(theta[3])
    rho0_e, p0_e = float(spread[0]), float(spread[3])
    rho1_v, rho1_e = p0_v / p1_zero, p0_e / p1_zero
    flags: list[str] = []
    resolved = bool(theta[1] >= PEAK_RESOLUTION * theta[2])
    # no weight in the peak in the fit and in every resample: rho_0 sits on its bound, where the
    # resamples cannot spread, and a spread of 0 would pass for an exact zero
    at_bound = rho0_v == 0.0 and rho0_e == 0.0
    rho0 = Estimate(rho0_v, rho0_e, resolved and not at_bound and rho0_e <= UNDETERMINED_SPREAD)
    rho1 = Estimate(rho1_v, rho1_e, resolved and rho1_e <= UNDETERMINED_SPREAD)
    if small < MIN_SMALL_W:
        flags.append(f"rho_0 and P(0+) not determined: {small} of {n} forces below w = {w_fit:g}, fewer than "
                     f"the {MIN_SMALL_W} the small-w fit needs")
    elif not resolved:
        flags.append(f"rho_0 and P(0+) not determined: no n_c = 0 peak resolved from w = 0 (fitted at "
                     f"w = {theta[1]:.3f} with width {theta[2]:.3f}, fewer than {PEAK_RESOLUTION:g} widths "
                     f"above it), so the peak and the continuum's value at w = 0 are not separable")
    elif at_bound:
        flags.append("rho_0 not determined: the fit, and every bootstrap resample, puts no weight in an n_c = 0 "
                     "peak (rho_0 = 0 on its bound, where the resamples give no error): the data bound rho_0 "
                     "from above, they do not fix it")
    elif not rho0.determined:
        flags.append(f"rho_0 not determined: the n_c = 0 peak is not resolved from the continuum "
                     f"(bootstrap spread {rho0_e:.2g} > {UNDETERMINED_SPREAD})")
    if resolved and not rho1.determined:
        flags.append(f"rho_1 not determined (bootstrap spread {rho1_e:.2g} > {UNDETERMINED_SPREAD})")
    # the tail
    h = Histogram.empty(np.arange(0.0, max(8.0, w.max() + bin_width), bin_width))
    for chunk in np.array_split(w, min(20, max(2, n // 50))):  # pseudo-realizations for the error bars
        h.add_realization(chunk)
    dens, err = h.density()
    fit = fit_exponential_tail(h.centers, dens, err, tail_min)
    gamma_ok = np.isfinite(fit.rate) and fit.rate > 0 and fit.rate_err <= 0.2 * fit.rate
    gamma = Estimate(float(fit.rate), float(fit.rate_err), bool(gamma_ok))
    if not gamma_ok:
        flags.append(f"gamma not determined: {fit.bins} tail bins above w = {tail_min:g}, rate {fit.rate:.3g} "
                     f"+- {fit.rate_err:.2g}")
    # physical range (two standard errors of slack)
    if rho1_v - 2 * rho1_e > 1.0:
        flags.append(f"unphysical: rho_1 = {rho1_v:.2f} > 1: P(0+) = {p0_v:.2f} exceeds the assumed "
                     f"P_1(0) = {p1_zero:g}, the data contradict that assumption (try --p1-zero)")
    if rho0_v + rho1_v - 2 * math.hypot(rho0_e, rho1_e) > 1.0:
        flags.append(f"unphysical: rho_0 + rho_1 = {rho0_v + rho1_v:.2f} > 1")
    row: dict = {}
    if rho0.determined and rho1.determined and gamma.determined and not any(f.startswith("unphysical") for f in flags):
        row = {k: float(v) for k, v in theory.rubber_table(gamma.value, rho0_v, min(rho1_v, 1.0 - rho0_v)).items()}
        if min(row["nc_rho2_eq_rho3"], row["nc_rho3_zero"]) < 0:
            flags.append("unphysical: <n_c> < 0")
            row = {}
    return WallForceEstimate(n, rho0, rho1, Estimate(p0_v, p0_e, rho1.determined), float(p1_zero),
                             float(theta[1]), float(theta[2]), gamma, (float(fit.x_lo), float(fit.x_hi)), row,
                             tuple(flags), bootstrap)


# --- samples whose truth is known, for validation ------------------------------------------

@dataclass(frozen=True)
class KnownSample:
    """Wall forces with the truth they were drawn from."""

    name: str
    forces: np.ndarray
    rho: np.ndarray
    """True fractions rho_{n_c}, n_c = 0, 1, ..."""
    p1_zero: float = math.nan
    """True P_1(0) in units of the sample mean (NaN if unknown)."""
    gamma: float = math.nan
    """True tail rate on the fit window (NaN if there is no independent truth)."""
    rho0_own_weight: float = math.nan
    """Fraction of particles whose wall force is their own weight alone (within
    5 %): what a delta peak can show.  Below ``rho[0]`` when n_c = 0 particles
    carry loads through intralayer contacts (NaN if unknown)."""


def synthetic_mixture(rho: np.ndarray, n: int, rng: np.random.Generator, own_weight: float = 0.02,
                      own_weight_spread: float = 0.005, own_weight_included: bool = True,
                      name: str = "") -> KnownSample:
    """Eq. (pwdecomp) with known parts, in units of the mean force per contact:
    the forces from above are 0 for n_c = 0 and Gamma(n_c, 1) for n_c >= 1 (the
    small-w scaling of Eq. pncscaling, P_1(0) = 1, tail exp(-F)); every particle
    adds its own weight, normal with mean ``own_weight`` and spread
    ``own_weight_spread`` (Eq. defweight; ``own_weight_included=False`` leaves
    it out for the n_c >= 1 particles, the paper's m g -> 0 limit).  The truth
    is returned in units of the sample mean, as the estimator sees it:
    P_1(0) = <F>, and the asymptotic tail rate <F> (:func:`mixture_tail_rate`
    gives it on a finite window)."""
    rho = np.asarray(rho, float)
    kind = rng.choice(rho.size, size=n, p=rho / rho.sum())
    f = np.abs(rng.normal(own_weight, own_weight_spread, n))
    if not own_weight_included:
        f[kind > 0] = 0.0
    for k in range(1, rho.size):
        sel = kind == k
        f[sel] += rng.gamma(k, 1.0, sel.sum())
    mean = f.mean()
    label = name or (f"mixture rho = {np.round(rho, 3).tolist()}, own weight {own_weight:g} "
                     f"+- {own_weight_spread:g}")
    return KnownSample(label, f, rho, p1_zero=mean, gamma=mean, rho0_own_weight=float(rho[0]))


def mixture_tail_rate(sample: KnownSample, lo: float, hi: float) -> float:
    """The exact tail rate of a :func:`synthetic_mixture` on the window [lo, hi]
    of w: the slope of ln P(w) of the exact density, fitted there (the
    Gamma(n_c) prefactors w^(n_c - 1) make it differ from the asymptotic rate)."""
    from scipy import stats as sps

    mean = float(sample.forces.mean())
    w = np.linspace(lo, hi, 200)
    dens = sum(r * sps.gamma.pdf(w * mean, k) * mean for k, r in enumerate(sample.rho) if k >= 1)
    # weighted as the tail fit weights ln P of a histogram: by the counts, ~ P
    return float(-np.polyfit(w, np.log(dens), 1, w=np.sqrt(dens))[0])


def qmodel_bottom_sample(p: float, p_bottom: float, layers: int, size: int, realizations: int,
                         seed: int) -> KnownSample:
    """The bottom layer of the 3D q-model with injection (Sec. VI-B, Fig. 10):
    random connectivity ``p`` in the bulk and ``p_bottom`` into the bottom,
    whose fractions are known exactly, rho_k = C(3, k) (1 - p_b/3)^k (p_b/3)^(3-k).
    Sites with n_c = 0 carry only their injected weight, w = 1/<W> = 1/layers:
    the delta peak of a real pile.  Forces are drawn uniformly within the
    fine bins (1/400 of the mean) of the recorded histogram."""
    from .qmodel import QModel

    res = QModel(lattice="3d", p=p, p_bottom=p_bottom, injection=True, nbins=2400, w_max=6.0).run(
        layers, size, seed, realizations)
    last = res.w_hist[-1]
    counts = last[:-1]
    rng = np.random.default_rng(seed)
    lo = np.repeat(res.w_edges[:-1], counts)
    w = lo + rng.random(lo.size) * np.diff(res.w_edges)[0]
    w = np.concatenate([w, np.full(int(last[-1]), res.w_edges[-1])])  # overflow: counted at the top edge
    k = np.arange(4)
    q = p_bottom / 3.0
    rho = special.comb(3, k) * (1 - q) ** k * q ** (3 - k)
    return KnownSample(f"q-model bottom (3D, p = {p:g}, p_bottom = {p_bottom:g}, t = {layers})", w, rho,
                       rho0_own_weight=float(rho[0]))
