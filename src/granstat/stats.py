"""Mergeable statistics: histograms and means over realizations.

Everything measured on a batch of packings merges exactly with the
measurement of another batch (``a.merge(b)`` equals the measurement on the
union): histograms are integer counts, per-realization quantities are kept
row by row, so batches are measured independently and in parallel and the
result does not depend on the batching.  Error bars come from realization-to-realization scatter: each
object also accumulates the sum of squares of its per-realization
contributions.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass
class Histogram:
    """Counts on fixed bins, summed over realizations.

    ``counts[..., k]`` counts samples in ``[edges[k], edges[k+1])``; samples
    outside the range go to ``outside`` (kept for the normalisation).  Leading
    axes (``shape``) index sub-populations, e.g. ``n_c``.  ``counts_sq`` holds
    the sum over realizations of the squared per-realization counts, and
    ``total_sq`` the same for the counts summed over the sub-populations
    (needed for the error of the total: the sub-populations co-vary).
    """

    edges: np.ndarray
    counts: np.ndarray
    counts_sq: np.ndarray
    outside: np.ndarray
    realizations: int = 0
    total_sq: np.ndarray | None = None

    def __post_init__(self) -> None:
        if self.total_sq is None:
            self.total_sq = np.zeros(self.edges.size - 1)

    @classmethod
    def empty(cls, edges: np.ndarray, shape: tuple[int, ...] = ()) -> Histogram:
        edges = np.asarray(edges, dtype=np.float64)
        nb = edges.size - 1
        return cls(edges, np.zeros(shape + (nb,), np.int64), np.zeros(shape + (nb,), np.float64),
                   np.zeros(shape, np.int64), 0, np.zeros(nb))

    @property
    def widths(self) -> np.ndarray:
        return np.diff(self.edges)

    @property
    def centers(self) -> np.ndarray:
        return 0.5 * (self.edges[1:] + self.edges[:-1])

    def bin_index(self, values: np.ndarray) -> np.ndarray:
        """Bin of each value (-1 outside the range)."""
        idx = np.searchsorted(self.edges, values, side="right") - 1
        idx[(idx < 0) | (idx >= self.edges.size - 1)] = -1
        return idx

    def add_realization(self, values: np.ndarray, group: np.ndarray | None = None) -> None:
        """Add one realization's samples; ``group`` (flat index into the leading
        shape) says which sub-population each sample belongs to."""
        values = np.asarray(values, dtype=np.float64).ravel()
        nb = self.edges.size - 1
        ngroups = int(np.prod(self.counts.shape[:-1], dtype=np.int64))
        if group is None:
            group = np.zeros(values.size, np.int64)
        group = np.asarray(group, np.int64).ravel()
        idx = self.bin_index(values)
        inside = idx >= 0
        c = np.bincount(group[inside] * nb + idx[inside], minlength=ngroups * nb).reshape(self.counts.shape)
        o = np.bincount(group[~inside], minlength=ngroups).reshape(self.outside.shape)
        self.counts += c
        self.counts_sq += c.astype(np.float64) ** 2
        self.total_sq += c.reshape(-1, nb).sum(axis=0).astype(np.float64) ** 2
        self.outside += o
        self.realizations += 1

    def merge(self, other: Histogram) -> Histogram:
        if not np.array_equal(self.edges, other.edges) or self.counts.shape != other.counts.shape:
            raise ValueError("cannot merge histograms with different bins")
        return Histogram(self.edges, self.counts + other.counts, self.counts_sq + other.counts_sq,
                         self.outside + other.outside, self.realizations + other.realizations,
                         self.total_sq + other.total_sq)

    def summed(self) -> Histogram:
        """The histogram of all sub-populations together (with correct errors);
        an ungrouped histogram is its own sum."""
        if self.counts.ndim == 1:
            return self
        nb = self.edges.size - 1
        return Histogram(self.edges, self.counts.reshape(-1, nb).sum(axis=0), self.total_sq.copy(),
                         np.int64(self.outside.sum()), self.realizations, self.total_sq.copy())

    def group(self, g: int) -> Histogram:
        """The histogram of sub-population ``g`` alone (first axis of a grouped histogram)."""
        if self.counts.ndim == 1:
            raise ValueError("an ungrouped histogram has no sub-populations")
        return Histogram(self.edges, self.counts[g].copy(), self.counts_sq[g].copy(), np.int64(self.outside[g]),
                         self.realizations, self.counts_sq[g].copy())

    def total(self) -> np.ndarray:
        """Number of samples per sub-population (inside and outside the range)."""
        return self.counts.sum(axis=-1) + self.outside

    def density(self, norm: np.ndarray | float | None = None) -> tuple[np.ndarray, np.ndarray]:
        """Probability density per bin and its standard error.

        ``norm`` is the number of samples the density is normalised to (default:
        each sub-population's own total); pass the grand total to get the
        components ``rho_k P_k`` of a decomposition.
        """
        total = self.total() if norm is None else np.asarray(norm, dtype=np.float64)
        total = np.maximum(np.asarray(total, dtype=np.float64), 1.0)[..., None]
        dens = self.counts / total / self.widths
        r = max(self.realizations, 1)
        mean = self.counts / r
        var = np.maximum(self.counts_sq / r - mean**2, 0.0) * (r / max(r - 1, 1))
        err = np.sqrt(r * var) / total / self.widths
        return dens, err

    def mean_value(self) -> np.ndarray:
        """Mean of the binned samples (bin centres; samples outside ignored)."""
        c = self.counts
        return (c * self.centers).sum(axis=-1) / np.maximum(c.sum(axis=-1), 1)

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"edges": self.edges, "counts": self.counts, "counts_sq": self.counts_sq,
                "outside": self.outside, "realizations": np.int64(self.realizations), "total_sq": self.total_sq}

    @classmethod
    def from_arrays(cls, d: dict) -> Histogram:
        return cls(np.asarray(d["edges"]), np.asarray(d["counts"]), np.asarray(d["counts_sq"]),
                   np.asarray(d["outside"]), int(d["realizations"]), np.asarray(d["total_sq"]))


def histogram_chi2(a: Histogram, b: Histogram, x_max: float | None = None) -> tuple[float, int]:
    """Chi-square of the difference of two independent estimates of the same
    density: ``sum (P_a - P_b)^2 / (err_a^2 + err_b^2)`` over the bins where
    both are non-empty (and whose centre is below ``x_max``), and that number
    of bins.  Sub-populations of grouped histograms are summed first.  Under
    the hypothesis that both samples come from one distribution, chi2 ~ dof
    (bins are treated as independent: the normalisation constraint is ignored)."""
    a, b = a.summed(), b.summed()
    if not np.array_equal(a.edges, b.edges):
        raise ValueError("histogram_chi2: the histograms have different bin edges")
    (pa, ea), (pb, eb) = a.density(), b.density()
    sel = (a.counts > 0) & (b.counts > 0) & (ea**2 + eb**2 > 0)
    if x_max is not None:
        sel &= a.centers < x_max
    return float(np.sum((pa[sel] - pb[sel]) ** 2 / (ea[sel] ** 2 + eb[sel] ** 2))), int(sel.sum())


@dataclass
class Means:
    """Per-realization values of one or more quantities.

    The values are kept (one row per realization, with its realization index)
    rather than summed, so that a merge is a concatenation and every reduction
    runs over the rows in realization order: the result is bit-identical
    whatever the batching.  NaN entries mark slots without data (e.g. a slice
    that is empty in that realization).
    """

    values: np.ndarray
    index: np.ndarray

    @classmethod
    def empty(cls, shape: tuple[int, ...]) -> Means:
        return cls(np.zeros((0,) + tuple(shape)), np.zeros(0, np.int64))

    def add_realization(self, values: np.ndarray, index: int) -> None:
        v = np.asarray(values, dtype=np.float64).reshape((1,) + self.values.shape[1:])
        self.values = np.concatenate([self.values, v])
        self.index = np.append(self.index, np.int64(index))

    def merge(self, other: Means) -> Means:
        if self.values.shape[1:] != other.values.shape[1:]:
            raise ValueError("cannot merge means of different shapes")
        idx = np.concatenate([self.index, other.index])
        order = np.argsort(idx, kind="stable")
        return Means(np.concatenate([self.values, other.values])[order], idx[order])

    @property
    def n(self) -> np.ndarray:
        return np.isfinite(self.values).sum(axis=0)

    def mean(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean over realizations and its standard error (NaN where n < 2)."""
        order = np.argsort(self.index, kind="stable")
        v = self.values[order]
        n = np.isfinite(v).sum(axis=0).astype(np.float64)
        with np.errstate(invalid="ignore", divide="ignore"):
            m = np.nansum(v, axis=0) / n
            var = np.nansum((v - m) ** 2, axis=0) / (n - 1)
            err = np.sqrt(var / n)
        m = np.where(n >= 1, m, np.nan)
        err = np.where(n >= 2, err, np.nan)
        return m, err

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"values": self.values, "index": self.index}

    @classmethod
    def from_arrays(cls, d: dict) -> Means:
        return cls(np.asarray(d["values"], dtype=np.float64), np.asarray(d["index"], dtype=np.int64))



@dataclass
class Samples:
    """Rows of per-item samples (e.g. one row per bottom particle), appended packing by packing;
    merged by stacking, in order."""

    rows: np.ndarray

    @classmethod
    def empty(cls, columns: int) -> Samples:
        return cls(np.zeros((0, columns)))

    def __len__(self) -> int:
        return int(self.rows.shape[0])

    def add(self, rows: np.ndarray) -> None:
        self.rows = np.vstack([self.rows, rows])

    def merge(self, other: Samples) -> Samples:
        return Samples(np.vstack([self.rows, other.rows]))

    def to_arrays(self) -> dict[str, np.ndarray]:
        return {"samples": self.rows}

    @classmethod
    def from_arrays(cls, d: dict) -> Samples:
        return cls(np.asarray(d["samples"]))


@dataclass(frozen=True)
class TailFit:
    """``P(x) ~ A exp(-rate x)`` fitted on ``[x_lo, x_hi]``."""

    rate: float
    rate_err: float
    x_lo: float
    x_hi: float
    bins: int


def fit_exponential_tail(centers: np.ndarray, density: np.ndarray, err: np.ndarray, x_lo: float,
                         min_count_rel: float = 1e-3) -> TailFit:
    """Weighted least-squares fit of ``ln P`` against ``x`` for ``x >= x_lo``.

    The tail is cut where the density falls below ``min_count_rel`` times its
    maximum (or where a bin is empty); weights are ``(P / dP)^2`` (the error of
    ``ln P``).  This is the documented tail fit used for every decay rate.
    """
    x = np.asarray(centers, float)
    p = np.asarray(density, float)
    e = np.asarray(err, float)
    ok = (x >= x_lo) & (p > 0) & (e > 0) & (p >= min_count_rel * np.nanmax(p))
    # stop at the first bin that fails after the fit range starts
    idx = np.flatnonzero(x >= x_lo)
    stop = idx[np.argmax(~ok[idx])] if np.any(~ok[idx]) else x.size
    sel = ok & (np.arange(x.size) < stop)
    if sel.sum() < 3:
        return TailFit(np.nan, np.nan, x_lo, np.nan, int(sel.sum()))
    y = np.log(p[sel])
    w = (p[sel] / e[sel]) ** 2
    xs = x[sel]
    a = np.vstack([np.ones_like(xs), xs]).T
    cov = np.linalg.inv(a.T @ (a * w[:, None]))
    coef = cov @ (a.T @ (w * y))
    resid = y - a @ coef
    dof = max(sel.sum() - 2, 1)
    chi2 = float(np.sum(w * resid**2) / dof)
    rate_err = float(np.sqrt(cov[1, 1] * max(chi2, 1.0)))
    return TailFit(float(-coef[1]), rate_err, float(xs.min()), float(xs.max()), int(sel.sum()))
