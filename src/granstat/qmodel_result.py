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
    ``rho`` counts are summed over realizations.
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

    @property
    def layers(self) -> int:
        return int(self.w2.shape[1])

    def parameters(self) -> dict:
        """Every parameter of the run that produced this result (seed included)."""
        return {"lattice": self.lattice, "injection": bool(self.injection), "p": self.p,
                "p_bottom": self.p_bottom, "sites": self.sites, "size": self.size, "seed": self.seed,
                "layers": self.layers, "realizations": self.realizations}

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

    def p_w(self, layer: int) -> np.ndarray:
        """P(w) in ``layer`` (density on ``w_edges``)."""
        return self._density(self.w_hist[layer], self.w_edges)

    def p_qw(self, layer: int) -> np.ndarray:
        """P(qw/<qw>) for the bonds leaving ``layer``."""
        return self._density(self.qw_hist[layer], self.qw_edges)

    def rho(self, layer: int) -> np.ndarray:
        """Fractions rho_{n_c} (n_c = 0..bonds) in ``layer`` (>= 1)."""
        c = self.rho_counts[layer]
        return c / c.sum()

    def w2_mean(self) -> tuple[np.ndarray, np.ndarray]:
        """<w^2>(t) averaged over realizations and its standard error."""
        r = self.realizations
        sem = self.w2.std(axis=0, ddof=1) / np.sqrt(r) if r > 1 else np.full(self.w2.shape[1], np.nan)
        return self.w2.mean(axis=0), sem
