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
Each realization runs in a worker thread (:mod:`granstat.interrupt`) and reads a stop flag at
the start of each layer, so that Ctrl-C or SIGTERM stop a large run within one layer.

Recorded per layer ``t`` (over all sites of all realizations): histograms of
``w = W / <W>_t`` and of the bond quantity ``q w`` rescaled to unit mean
(Sec. VI-A: ``P(qw) = exp(-qw)``; at every layer, or at every ``histogram_every``-th and the
last, which spares a third of the time when only the moments are wanted), the moments ``<w^2>`` and ``<(q w)^2>``
(w rescaled, q raw, the quantity of Sec. VII-B), the layer total of ``W``
(conservation), and the fractions ``rho_{n_c}`` of sites with ``n_c``
incoming bonds.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numba
import numpy as np

from .interrupt import run_interruptibly
from .qmodel_result import QModelResult  # noqa: F401 (what the q-model returns)

LATTICES = {"2d": (2, 1), "2d3": (3, 1), "3d": (3, 2)}  # name: (bonds per site, lateral dims)
_CHUNK = 8192
MIN_LAYERS = 2
MIN_SIZE = 3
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
def _draw_q(nb, key, s, p):
    """The q's of site ``s`` (Dirichlet(1, ..., 1) over its ``nb`` bonds) and
    its number of bonds.  With probability ``p`` (``nb = 3`` only) one bond,
    chosen at random, is cut (q = -1) and the other two share the weight as
    ``(u, 1 - u)`` (Sec. VI-B).

    Branch-free (``_blend``): the cut decision is random, so as a branch it
    is mispredicted about 2p(1 - p) of the time; as branches it ran ~15 %
    slower at p = 0.3 (bench/qmodel_throughput.py)."""
    if nb == 2:
        u = _uniform(key, s, 0)
        return u, 1.0 - u, -1.0, 2
    u1, u2 = _uniform_pair(key, s, 0)
    lo = min(u1, u2)
    hi = max(u1, u2)
    if p == 0.0:  # the same in every site of the layer: predicted
        return lo, hi - lo, 1.0 - hi, 3
    u3, u4 = _uniform_pair(key, s, 1)
    cut = 1.0 * (u3 < p)
    which = min(int(u4 * 3.0), 2)
    c0 = 1.0 * (which == 0)
    c1 = 1.0 * (which == 1)
    c2 = 1.0 * (which == 2)
    q0 = _blend(lo, _blend(u1, -1.0, c0), cut)
    q1 = _blend(hi - lo, _blend(_blend(1.0 - u1, u1, c0), -1.0, c1), cut)
    q2 = _blend(1.0 - hi, _blend(1.0 - u1, -1.0, c2), cut)
    return q0, q1, q2, 3 - int(cut)


@numba.njit(inline="always")
def _blend(a, b, f):
    """``a`` if ``f == 0.0``, ``b`` if ``f == 1.0``, exactly (for finite a, b),
    without a branch."""
    return a * (1.0 - f) + b * f


@numba.njit(inline="always")
def _parents(kind, L, nsites, s, b):
    """The sites of the layer above whose bond ``k`` = 0, 1, 2 ends on ``s``.

    ``b`` is the position of ``s`` inside its row (``s % L``; 3D site
    ``(a, b)`` has index ``a L + b``), passed in so that no division is needed.
    2d: site i feeds i (k = 0) and i + 1 (k = 1).  2d3: i - 1, i, i + 1.
    3d: (a, b), (a + 1, b), (a, b + 1)."""
    if kind == 0:
        return s, s - 1 + (nsites if s == 0 else 0), s
    if kind == 1:
        return s + 1 - (nsites if s == nsites - 1 else 0), s, s - 1 + (nsites if s == 0 else 0)
    return s, s - L + (nsites if s < L else 0), s - 1 + (L if b == 0 else 0)


@numba.njit(parallel=True, cache=True)
def _run(kind, nb, L, nsites, layers, p_layer, injection, key0, w_edges_max, qw_edges_max, nbins,
         hist_row, w_hist, qw_hist, w2, qw2, total, rho, stop):
    """One realization, one pass over the sites per layer; returns 0, or 1 if ``stop[0]`` was set
    (by another thread: :func:`granstat.interrupt.run_interruptibly`) before the last layer, which
    it reads at the start of each layer.

    The pass for layer ``t`` records the statistics of layer ``t`` at site
    ``s``, computes ``W`` of site ``s`` in layer ``t + 1`` from its parents
    (Eq. qmodeldef) and draws the q's of site ``s`` in layer ``t + 1``; the
    normalisations it needs (<W>_t and the number of bonds of layer t) come
    from the previous pass.  Partial sums are kept per chunk of sites and
    reduced in chunk order, so the result does not depend on the threads.

    The histograms of layer ``t`` go to row ``hist_row[t]`` of ``w_hist`` and ``qw_hist``;
    layers with ``hist_row[t] < 0`` are not histogrammed (their moments still are).  The
    histograms' binning and scattered increments are about a third of a pass's time."""
    W = np.ones(nsites)
    Wn = np.empty(nsites)
    q = np.empty((nsites, nb))
    qn = np.empty((nsites, nb))
    nchunks = (nsites + _CHUNK - 1) // _CHUNK
    part_sum = np.zeros(nchunks)
    part_w2 = np.zeros(nchunks)
    part_qw2 = np.zeros(nchunks)
    part_nbond = np.zeros(nchunks, dtype=np.int64)
    part_wh = np.zeros((nchunks, nbins + 1), dtype=np.int64)
    part_qh = np.zeros((nchunks, nbins + 2), dtype=np.int64)  # last bin: cut bonds, discarded
    part_rho = np.zeros((nchunks, nb + 1), dtype=np.int64)
    mg = 1.0 if injection else 0.0
    wscale = nbins / w_edges_max
    qscale = nbins / qw_edges_max
    # q's of the top layer
    key = _mix(key0 + _U64(1) * _U64(0xA24BAED4963EE407))
    for c in numba.prange(nchunks):
        nbond = 0
        for s in range(c * _CHUNK, min((c + 1) * _CHUNK, nsites)):
            q0, q1, q2, n = _draw_q(nb, key, s, p_layer[0])
            q[s, 0] = q0
            q[s, 1] = q1
            if nb == 3:
                q[s, 2] = q2
            nbond += n
        part_nbond[c] = nbond
    tot = float(nsites)
    for t in range(layers):
        if stop[0] != 0:
            return 1
        nbonds = 0
        for c in range(nchunks):
            nbonds += part_nbond[c]
        mean_w = tot / nsites
        inv_mean = 1.0 / mean_w
        # bond quantity q w with w = W/<W>; its mean over bonds is nsites / nbonds
        inv_mean_qw = nbonds / nsites
        last = t == layers - 1
        keyn = _mix(key0 + _U64(t + 2) * _U64(0xA24BAED4963EE407))
        pn = p_layer[t + 1] if not last else 0.0
        row = hist_row[t]
        record = row >= 0
        for c in numba.prange(nchunks):
            s0 = c * _CHUNK
            s1 = min(s0 + _CHUNK, nsites)
            a2 = 0.0
            b2 = 0.0
            acc = 0.0
            nbond = 0
            if record:
                for b in range(nbins + 1):
                    part_wh[c, b] = 0
                    part_qh[c, b] = 0
            for k in range(nb + 1):
                part_rho[c, k] = 0
            b = s0 % L
            for s in range(s0, s1):
                # statistics of layer t
                w = W[s] * inv_mean
                a2 += w * w
                if record:
                    part_wh[c, min(int(w * wscale), nbins)] += 1
                for k in range(nb):  # cut bonds (q < 0) go to the discarded bin, branch-free
                    qq = q[s, k]
                    qw = qq * w
                    kept = qq >= 0.0
                    b2 += (1.0 * kept) * (qw * qw)
                    if record:
                        ib = min(int(qw * inv_mean_qw * qscale), nbins)
                        part_qh[c, kept * ib + (1 - kept) * (nbins + 1)] += 1
                if not last:
                    # W of layer t + 1 from the parents, counting incoming bonds n_c
                    p0, p1, p2 = _parents(kind, L, nsites, s, b)
                    v = mg
                    nc = 0
                    qq = q[p0, 0]
                    v += (1.0 * (qq >= 0.0)) * (qq * W[p0])
                    nc += qq >= 0.0
                    qq = q[p1, 1]
                    v += (1.0 * (qq >= 0.0)) * (qq * W[p1])
                    nc += qq >= 0.0
                    if nb == 3:
                        qq = q[p2, 2]
                        v += (1.0 * (qq >= 0.0)) * (qq * W[p2])
                        nc += qq >= 0.0
                    Wn[s] = v
                    acc += v
                    part_rho[c, nc] += 1
                    # q's of layer t + 1
                    q0, q1, q2, n = _draw_q(nb, keyn, s, pn)
                    qn[s, 0] = q0
                    qn[s, 1] = q1
                    if nb == 3:
                        qn[s, 2] = q2
                    nbond += n
                b += 1
                if b == L:
                    b = 0
            part_w2[c] = a2
            part_qw2[c] = b2
            part_sum[c] = acc
            part_nbond[c] = nbond
        a2 = 0.0
        b2 = 0.0
        for c in range(nchunks):
            a2 += part_w2[c]
            b2 += part_qw2[c]
            if record:
                for b in range(nbins + 1):
                    w_hist[row, b] += part_wh[c, b]
                    qw_hist[row, b] += part_qh[c, b]
        w2[t] = a2 / nsites
        qw2[t] = b2 / nbonds
        total[t] = tot
        if last:
            break
        tot = 0.0
        for c in range(nchunks):
            tot += part_sum[c]
            for k in range(nb + 1):
                rho[t + 1, k] += part_rho[c, k]
        W, Wn = Wn, W
        q, qn = qn, q
    return 0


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
    histogram_every: int = 1
    """P(w) and P(qw) are histogrammed at every ``histogram_every``-th depth and at the last
    layer (:meth:`histogram_depths`); the moments, totals and rho's at every depth."""

    def __post_init__(self) -> None:
        if isinstance(self.histogram_every, bool) or not isinstance(self.histogram_every, (int, np.integer)) \
                or self.histogram_every < 1:
            raise ValueError(f"q-model histogram_every must be an integer >= 1, got {self.histogram_every!r}")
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

    def histogram_depths(self, layers: int) -> np.ndarray:
        """The depths ``t`` whose P(w) and P(qw) are recorded: 0, ``histogram_every``, ... and
        the last layer, ``layers - 1``."""
        return np.union1d(np.arange(0, layers, self.histogram_every), [layers - 1]).astype(np.int64)

    def memory_bytes(self, layers: int, size: int, realizations: int = 1) -> int:
        """Bytes of the arrays :meth:`run` holds at once: the weights and the q's of two layers
        (8 bytes a site each, and a q per bond) and the per-layer records."""
        nb, _ = LATTICES[self.lattice]
        two_layers = 2 * self.sites_per_layer(size) * (1 + nb) * 8
        rows = len(self.histogram_depths(layers))
        records = (2 * rows * (self.nbins + 1) + layers * (nb + 1)) * 8 + 3 * realizations * layers * 8
        return two_layers + records

    def run(self, layers: int, size: int, seed: int, realizations: int = 1,
            progress: Callable[[int, int], None] | None = None) -> QModelResult:
        """Run ``realizations`` independent columns of ``layers`` layers with
        linear size ``size`` (``size`` sites per layer in 2D, ``size**2`` in 3D);
        ``progress(done, total)`` is called after each realization."""
        if layers < MIN_LAYERS:
            raise ValueError(f"layers must be >= {MIN_LAYERS}, got {layers}")
        if size < MIN_SIZE:
            raise ValueError(f"size must be >= {MIN_SIZE}, got {size}")
        if realizations < 1:
            raise ValueError(f"realizations must be >= 1, got {realizations}")
        if seed < 0:
            raise ValueError(f"seed must be >= 0, got {seed}")
        nb, _ = LATTICES[self.lattice]
        kind = {"2d": 0, "2d3": 1, "3d": 2}[self.lattice]
        nsites = self.sites_per_layer(size)
        p_layer = np.full(layers, float(self.p))
        if self.p_bottom is not None:
            p_layer[layers - 2] = self.p_bottom
        depths = self.histogram_depths(layers)
        hist_row = np.full(layers, -1, dtype=np.int64)
        hist_row[depths] = np.arange(len(depths))
        w_hist = np.zeros((len(depths), self.nbins + 1), dtype=np.int64)
        qw_hist = np.zeros((len(depths), self.nbins + 1), dtype=np.int64)
        rho = np.zeros((layers, nb + 1), dtype=np.int64)
        w2 = np.zeros((realizations, layers))
        qw2 = np.zeros((realizations, layers))
        total = np.zeros((realizations, layers))
        stop = np.zeros(1, dtype=np.int64)
        threads = numba.get_num_threads()  # the caller's: numba's setting is per thread

        def realization(r: int, key0: np.uint64) -> int:
            numba.set_num_threads(threads)
            return _run(kind, nb, size, nsites, layers, p_layer, self.injection, key0, self.w_max, self.qw_max,
                        self.nbins, hist_row, w_hist, qw_hist, w2[r], qw2[r], total[r], rho, stop)

        for r in range(realizations):
            key0 = np.random.SeedSequence([int(seed), r]).generate_state(1, dtype=np.uint64)[0]
            run_interruptibly(lambda: realization(r, key0), stop, name="granstat-qmodel")
            if progress is not None:
                progress(r + 1, realizations)
        return QModelResult(self.lattice, self.injection, float(self.p), self.p_bottom, nsites,
                            np.linspace(0, self.w_max, self.nbins + 1), np.linspace(0, self.qw_max, self.nbins + 1),
                            w_hist, qw_hist, w2, qw2, total, rho, size=int(size), seed=int(seed),
                            histogram_depths=depths)
