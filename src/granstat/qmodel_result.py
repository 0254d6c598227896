"""The record of a q-model run, :class:`QModelResult`: per-layer histograms, moments and
connectivity of Secs. VI-VII of Snoeijer et al., PRE 70, 011301 (2004), with the densities and
averages the figures and tables read from it.

numpy only: the figures, the tables and the file formats read q-model results without loading
numba, which only :mod:`granstat.qmodel` (the model itself) needs.  :mod:`granstat.qmodel`
re-exports the class.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class QModelResult:
    """Per-layer results of one or more q-model realizations (read-only arrays).

    ``w2[r, t]`` and ``qw2[r, t]`` are per realization ``r``; histograms and
    ``rho`` counts are summed over realizations.  Row ``i`` of ``w_hist`` and ``qw_hist``
    is depth ``histogram_depths[i]`` (every depth unless the run histogrammed fewer).
    """

    lattice: str
    injection: bool
    p: float
    p_bottom: float | None
    sites: int
    w_edges: np.ndarray
    qw_edges: np.ndarray
    w_hist: np.ndarray
    qw_hist: np.ndarray
    w2: np.ndarray
    qw2: np.ndarray
    total: np.ndarray
    rho_counts: np.ndarray
    size: int | None = None
    """Linear size of a layer (``sites = size`` in 2D, ``size**2`` in 3D)."""
    seed: int | None = None
    histogram_depths: np.ndarray | None = None
    """The depths of the histograms' rows, increasing; ``None``: one row per depth."""

    def __post_init__(self) -> None:
        if self.histogram_depths is None:
            object.__setattr__(self, "histogram_depths", np.arange(self.w2.shape[1]))
        if len(self.histogram_depths) != len(self.w_hist) or len(self.w_hist) != len(self.qw_hist):
            raise ValueError(f"q-model result: {len(self.w_hist)} and {len(self.qw_hist)} histogram rows "
                             f"for {len(self.histogram_depths)} histogram depths")

    @property
    def layers(self) -> int:
        return int(self.w2.shape[1])

    def parameters(self) -> dict:
        """Every parameter of the run that produced this result (seed included)."""
        return {"lattice": self.lattice, "injection": bool(self.injection), "p": self.p,
                "p_bottom": self.p_bottom, "sites": self.sites, "size": self.size, "seed": self.seed,
                "layers": self.layers, "realizations": self.realizations,
                "histogram_every": self.histogram_every}

    @property
    def histogram_every(self) -> int:
        """The spacing of the histogrammed depths (1: every depth), as ``QModel.histogram_every``:
        the depths are its multiples and the last layer."""
        d = self.histogram_depths
        return int(d[1] - d[0]) if len(d) > 1 else 1

    @property
    def depth(self) -> np.ndarray:
        return np.arange(self.w2.shape[1])

    @property
    def realizations(self) -> int:
        return self.w2.shape[0]

    @staticmethod
    def _density(hist: np.ndarray, edges: np.ndarray) -> np.ndarray:
        total = hist.sum(axis=-1, keepdims=True)  # overflow bin included in the norm
        return hist[..., :-1] / np.maximum(total, 1) / np.diff(edges)

    def histogram_row(self, layer: int) -> int:
        """The row of ``w_hist`` and ``qw_hist`` that holds depth ``layer`` (negative: from
        the bottom); ValueError if that depth was not histogrammed."""
        t = int(layer) + (self.layers if layer < 0 else 0)
        i = int(np.searchsorted(self.histogram_depths, t))
        if not 0 <= t < self.layers or i == len(self.histogram_depths) or self.histogram_depths[i] != t:
            raise ValueError(f"depth {layer} was not histogrammed (the run histogrammed every "
                             f"{self.histogram_every}th of {self.layers} depths and the last)")
        return i

    def p_w(self, layer: int) -> np.ndarray:
        """P(w) in ``layer`` (density on ``w_edges``)."""
        return self._density(self.w_hist[self.histogram_row(layer)], self.w_edges)

    def p_qw(self, layer: int) -> np.ndarray:
        """P(qw/<qw>) for the bonds leaving ``layer``."""
        return self._density(self.qw_hist[self.histogram_row(layer)], self.qw_edges)

    def rho(self, layer: int) -> np.ndarray:
        """Fractions rho_{n_c} (n_c = 0..bonds) in ``layer`` (>= 1)."""
        c = self.rho_counts[layer]
        return c / c.sum()

    def w2_mean(self) -> tuple[np.ndarray, np.ndarray]:
        """<w^2>(t) averaged over realizations and its standard error."""
        r = self.realizations
        sem = self.w2.std(axis=0, ddof=1) / np.sqrt(r) if r > 1 else np.full(self.w2.shape[1], np.nan)
        return self.w2.mean(axis=0), sem
