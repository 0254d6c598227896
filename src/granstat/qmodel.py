"""The q-model (Coppersmith et al., PRE 53, 4673 (1996)) with random connectivity
and injection, as used in Secs. VI and VII of Snoeijer et al., PRE 70, 011301 (2004).

Weights propagate layer by layer, depth ``t = 0`` at the top, Eq. (qmodeldef)::

    W_j^{(t+1)} = mg + sum_i q_ij W_i^{(t)},     sum_j q_ij = 1   (Eq. qconstraint)

with ``mg = 1`` (``injection=True``) or ``mg = 0`` and a homogeneous top layer
``W = 1`` (``injection=False``).  Lateral boundaries are periodic.

Lattices (``lattice=``)
    ``"2d"``   N = 2 supporting sites: site i feeds i and i+1 of the layer below.
    ``"2d3"``  the 2D square lattice of Fig. 10a: site i feeds i-1, i, i+1.
    ``"3d"``   the paper's fcc stacking: L x L triangular layers, site (a, b)
               feeds (a, b), (a+1, b), (a, b+1) below and receives from three.

q-distribution: uniform on the simplex (Dirichlet(1, ..., 1)), drawn from sorted
uniforms.  Random connectivity (Sec. VI-B): with probability ``p`` a site cuts
one of its three bonds at random and splits its weight over the other two with
a uniform q; ``p_bottom`` (if given) replaces ``p`` for the transmission into
the last layer (the paper: p = 0.3 in the bulk, 0.9 into the bottom layer).

Determinism: random numbers are a counter-based hash (splitmix64) of
``(seed, layer, site, draw)``, and every reduction is done over fixed chunks
of sites in chunk order, so results are bit-identical for any thread count.

Recorded per layer ``t`` (over all sites of all realizations): histograms of
``w = W / <W>_t`` and of the bond quantity ``q w`` rescaled to unit mean
(Sec. VI-A: ``P(qw) = exp(-qw)``), the moments ``<w^2>`` and ``<(q w)^2>``
(w rescaled, q raw, the quantity of Sec. VII-B), the layer total of ``W``
(conservation), and the fractions ``rho_{n_c}`` of sites with ``n_c``
incoming bonds.
"""

from __future__ import annotations

from dataclasses import dataclass

import numba
import numpy as np

LATTICES = {"2d": (2, 1), "2d3": (3, 1), "3d": (3, 2)}  # name: (bonds per site, lateral dims)
_CHUNK = 8192
_U64 = np.uint64


@numba.njit(inline="always")
def _mix(z):
    z = (z ^ (z >> _U64(30))) * _U64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> _U64(27))) * _U64(0x94D049BB133111EB)
    return z ^ (z >> _U64(31))


@numba.njit(inline="always")
def _uniform(key, site, draw):
    """Uniform in [0, 1) (53 bits) from a hash of (key, site, draw)."""
    z = _mix(key + _U64(site) * _U64(0x9E3779B97F4A7C15) + _U64(draw) * _U64(0xD1B54A32D192ED69))
    return (z >> _U64(11)) * (1.0 / 9007199254740992.0)


@numba.njit(inline="always")
def _uniform_pair(key, site, draw):
    """Two independent uniforms in (0, 1) (32 bits each) from one hash."""
    z = _mix(key + _U64(site) * _U64(0x9E3779B97F4A7C15) + _U64(draw) * _U64(0xD1B54A32D192ED69))
    return ((z >> _U64(32)) + 0.5) * (1.0 / 4294967296.0), ((z & _U64(0xFFFFFFFF)) + 0.5) * (1.0 / 4294967296.0)


@numba.njit(inline="always")
def _child(kind, L, s, k):
    if kind == 0:  # 2d, N = 2
        return (s + k) % L
    if kind == 1:  # 2d3
        return (s + k - 1 + L) % L
    a = s // L
    b = s % L
    if k == 1:
        a = (a + 1) % L
    elif k == 2:
        b = (b + 1) % L
    return a * L + b


@numba.njit(inline="always")
def _parent(kind, L, s, k):
    if kind == 0:
        return (s - k + L) % L
    if kind == 1:
        return (s - k + 1 + L) % L
    a = s // L
    b = s % L
    if k == 1:
        a = (a - 1 + L) % L
    elif k == 2:
        b = (b - 1 + L) % L
    return a * L + b


@numba.njit(parallel=True, cache=True)
def _run(kind, nb, L, nsites, layers, p_layer, injection, key0, w_edges_max, qw_edges_max, nbins,
         w_hist, qw_hist, w2, qw2, total, rho):
    W = np.ones(nsites)
    Wn = np.empty(nsites)
    q = np.empty((nsites, nb))
    nchunks = (nsites + _CHUNK - 1) // _CHUNK
    part_sum = np.zeros(nchunks)
    part_w2 = np.zeros(nchunks)
    part_qw2 = np.zeros(nchunks)
    part_nbond = np.zeros(nchunks, dtype=np.int64)
    part_wh = np.zeros((nchunks, nbins + 1), dtype=np.int64)
    part_qh = np.zeros((nchunks, nbins + 1), dtype=np.int64)
    part_rho = np.zeros((nchunks, nb + 1), dtype=np.int64)
    mg = 1.0 if injection else 0.0
    wscale = nbins / w_edges_max
    qscale = nbins / qw_edges_max
    for c in range(nchunks):
        part_sum[c] = 0.0
    tot = float(nsites)
    for t in range(layers):
        key = _mix(key0 + _U64(t + 1) * _U64(0xA24BAED4963EE407))
        p = p_layer[t]
        mean_w = tot / nsites
        inv_mean = 1.0 / mean_w
        # 1. q's of layer t (cut bonds get q = -1)
        for c in numba.prange(nchunks):
            s0 = c * _CHUNK
            s1 = min(s0 + _CHUNK, nsites)
            nbond = 0
            for s in range(s0, s1):
                if nb == 2:
                    u = _uniform(key, s, 0)
                    q[s, 0] = u
                    q[s, 1] = 1.0 - u
                    nbond += 2
                else:
                    u1, u2 = _uniform_pair(key, s, 0)
                    lo = min(u1, u2)
                    hi = max(u1, u2)
                    u3 = 1.0
                    u4 = 0.0
                    if p > 0.0:
                        u3, u4 = _uniform_pair(key, s, 1)
                    if u3 < p:
                        # cut bond `cut`; the other two share the weight as (u1, 1 - u1)
                        cut = min(int(u4 * 3.0), 2)
                        q[s, 0] = -1.0 if cut == 0 else u1
                        q[s, 1] = -1.0 if cut == 1 else (u1 if cut == 0 else 1.0 - u1)
                        q[s, 2] = -1.0 if cut == 2 else 1.0 - u1
                        nbond += 2
                    else:
                        q[s, 0] = lo
                        q[s, 1] = hi - lo
                        q[s, 2] = 1.0 - hi
                        nbond += 3
            part_nbond[c] = nbond
        nbonds = 0
        for c in range(nchunks):
            nbonds += part_nbond[c]
        # bond quantity q w with w = W/<W>; its mean over bonds is nsites / nbonds
        inv_mean_qw = nbonds / nsites
        # 2. statistics of layer t
        for c in numba.prange(nchunks):
            s0 = c * _CHUNK
            s1 = min(s0 + _CHUNK, nsites)
            a2 = 0.0
            b2 = 0.0
            for b in range(nbins + 1):
                part_wh[c, b] = 0
                part_qh[c, b] = 0
            for s in range(s0, s1):
                w = W[s] * inv_mean
                a2 += w * w
                ib = int(w * wscale)
                if ib > nbins:
                    ib = nbins
                part_wh[c, ib] += 1
                for k in range(nb):
                    qq = q[s, k]
                    if qq >= 0.0:
                        qw = qq * w
                        b2 += qw * qw
                        ib = int(qw * inv_mean_qw * qscale)
                        if ib > nbins:
                            ib = nbins
                        part_qh[c, ib] += 1
            part_w2[c] = a2
            part_qw2[c] = b2
        a2 = 0.0
        b2 = 0.0
        for c in range(nchunks):
            a2 += part_w2[c]
            b2 += part_qw2[c]
            for b in range(nbins + 1):
                w_hist[t, b] += part_wh[c, b]
                qw_hist[t, b] += part_qh[c, b]
        w2[t] = a2 / nsites
        qw2[t] = b2 / nbonds
        total[t] = tot
        if t == layers - 1:
            break
        # 3. propagate to layer t+1, counting incoming bonds n_c
        for c in numba.prange(nchunks):
            s0 = c * _CHUNK
            s1 = min(s0 + _CHUNK, nsites)
            acc = 0.0
            for k in range(nb + 1):
                part_rho[c, k] = 0
            for s in range(s0, s1):
                v = mg
                nc = 0
                for k in range(nb):
                    ps = _parent(kind, L, s, k)
                    qq = q[ps, k]
                    if qq >= 0.0:
                        v += qq * W[ps]
                        nc += 1
                Wn[s] = v
                acc += v
                part_rho[c, nc] += 1
            part_sum[c] = acc
        tot = 0.0
        for c in range(nchunks):
            tot += part_sum[c]
            for k in range(nb + 1):
                rho[t + 1, k] += part_rho[c, k]
        W, Wn = Wn, W
    return 0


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


@dataclass(frozen=True)
class QModel:
    """The q-model of Sec. VI, configured once and run for any size and seed."""

    lattice: str = "3d"
    p: float = 0.0
    injection: bool = True
    p_bottom: float | None = None
    nbins: int = 120
    w_max: float = 6.0
    qw_max: float = 12.0

    def __post_init__(self) -> None:
        if self.lattice not in LATTICES:
            raise ValueError(f"unknown q-model lattice {self.lattice!r}; choose one of {sorted(LATTICES)}")
        for key in ("p", "p_bottom"):
            v = getattr(self, key)
            if v is not None and not 0.0 <= v <= 1.0:
                raise ValueError(f"q-model {key} must be in [0, 1], got {v!r}")
        if LATTICES[self.lattice][0] == 2 and (self.p > 0 or (self.p_bottom or 0) > 0):
            raise ValueError("random connectivity (p > 0) needs a lattice with three bonds per site ('2d3' or '3d')")

    def sites_per_layer(self, size: int) -> int:
        return size ** LATTICES[self.lattice][1]

    def run(self, layers: int, size: int, seed: int, realizations: int = 1) -> QModelResult:
        """Run ``realizations`` independent columns of ``layers`` layers with
        linear size ``size`` (``size`` sites per layer in 2D, ``size**2`` in 3D)."""
        if layers < 2:
            raise ValueError(f"layers must be >= 2, got {layers}")
        if size < 3:
            raise ValueError(f"size must be >= 3, got {size}")
        nb, _ = LATTICES[self.lattice]
        kind = {"2d": 0, "2d3": 1, "3d": 2}[self.lattice]
        nsites = self.sites_per_layer(size)
        p_layer = np.full(layers, float(self.p))
        if self.p_bottom is not None:
            p_layer[layers - 2] = self.p_bottom
        w_hist = np.zeros((layers, self.nbins + 1), dtype=np.int64)
        qw_hist = np.zeros((layers, self.nbins + 1), dtype=np.int64)
        rho = np.zeros((layers, nb + 1), dtype=np.int64)
        w2 = np.zeros((realizations, layers))
        qw2 = np.zeros((realizations, layers))
        total = np.zeros((realizations, layers))
        for r in range(realizations):
            key0 = np.random.SeedSequence([int(seed), r]).generate_state(1, dtype=np.uint64)[0]
            _run(kind, nb, size, nsites, layers, p_layer, self.injection, key0, self.w_max, self.qw_max,
                 self.nbins, w_hist, qw_hist, w2[r], qw2[r], total[r], rho)
        return QModelResult(self.lattice, self.injection, float(self.p), self.p_bottom, nsites,
                            np.linspace(0, self.w_max, self.nbins + 1), np.linspace(0, self.qw_max, self.nbins + 1),
                            w_hist, qw_hist, w2, qw2, total, rho)
