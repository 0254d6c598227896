"""Ensemble measurements of the force network (Secs. II-VII of Snoeijer et al. 2004) as accumulators.

Design
------
Following MDAnalysis' ``AnalysisBase`` and freud's compute objects, an
:class:`EnsembleMeasurement` is a set of *accumulators*, one per observable
family; each owns its bins (made from the :class:`~granstat.analysis.AnalysisConfig`),
its fill (:meth:`Accumulator.accumulate`, which adds one packing), its merge and
the names under which its results are stored.  Results are read as attributes::

    m = EnsembleMeasurement(config).accumulate(read_packings("amorphous.h5"))
    m.forces.f_bulk            # Histogram of the bulk f = F / <F>_slice (Fig. 2a)
    m.weights.w_bulk           # Histogram of w by n_c (Figs. 5, 6)
    m.depth.nc_depth           # rho_{n_c}(h) counts (the crystal's depth dependence)

The verb is the same everywhere: ``accumulate`` *adds* packings (so batches can be
measured separately and merged, bit-exactly: :meth:`EnsembleMeasurement.merge`);
:meth:`granstat.analysis.ContactNetwork.compute` *replaces* (one packing at a time).

Each packing is first turned into a :class:`PackingView` -- its contact network,
the slice-rescaled forces and weights, the region masks and the n_c counts, in
the definitions of :mod:`granstat.analysis` -- which every accumulator reads, so a
definition is applied in exactly one place.  Adding an observable means adding
one accumulator class (its results, its fill) and listing it in
:data:`ACCUMULATORS`; the file format and the merge follow.

Stored results are :class:`~granstat.stats.Histogram` (per-realization counts),
:class:`~granstat.stats.Means` (one vector per realization) and
:class:`~granstat.stats.Samples` (rows of per-item samples).
"""

from __future__ import annotations

import json
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import ClassVar

import h5py
import numpy as np

from . import units
from .analysis import MAX_NC, AnalysisConfig, ContactNetwork, slice_rescale
from .packing import GeometryError, NotStaticError, Packing, check_measurable
from .io import FormatError, atomic_output, environment, open_checked
from .stats import Histogram, Means, Samples

Result = Histogram | Means | Samples


@dataclass(frozen=True)
class PackingView:
    """What the accumulators read of one packing, computed once (definitions in
    :mod:`granstat.analysis`).  Per contact: ``f``, ``fz`` rescaled per slice of
    contact height, ``contact_slice``, ``bulk_contact``; the layer-to-layer
    contacts ``l2l`` and their ``f_l2l``, ``fz_l2l`` rescaled by their own mean.
    Per particle: ``w`` rescaled per slice, ``particle_slice``, ``bulk_particle``,
    ``bottom``, and ``nc_bulk``, ``nc_bottom`` (n_c under the regions' rules),
    ``nc_all``, ``nb`` (every contact), all clipped at :data:`MAX_NC`."""

    packing: Packing
    net: ContactNetwork
    index: int
    z: np.ndarray
    f: np.ndarray
    fz: np.ndarray
    contact_slice: np.ndarray
    bulk_contact: np.ndarray
    l2l: np.ndarray
    f_l2l: np.ndarray
    fz_l2l: np.ndarray
    w: np.ndarray
    particle_slice: np.ndarray
    bulk_particle: np.ndarray
    bottom: np.ndarray
    nc_bulk: np.ndarray
    nc_bottom: np.ndarray
    nc_all: np.ndarray
    nb: np.ndarray

    @classmethod
    def of(cls, pk: Packing, c: AnalysisConfig, index: int) -> PackingView:
        net = ContactNetwork(c.intralayer_angle).compute(pk)
        z = pk.position[:, 1]
        lo, hi = c.bulk
        f, sc = slice_rescale(net.force, net.contact_height, c.nslices)
        fz = net.force_z * (f / np.where(net.force > 0, net.force, 1.0))
        hc = net.contact_height
        l2l = net.layer_to_layer(c.nc_rule_bottom)
        f_l2l_raw = net.force[l2l]
        f_l2l = f_l2l_raw / f_l2l_raw.mean() if f_l2l_raw.size else f_l2l_raw
        fz_l2l = net.force_z[l2l] / f_l2l_raw.mean() if f_l2l_raw.size else f_l2l_raw
        w, sp = slice_rescale(net.weights, z, c.nslices)
        return cls(packing=pk, net=net, index=index, z=z, f=f, fz=fz, contact_slice=sc,
                   bulk_contact=(hc >= lo) & (hc < hi), l2l=l2l, f_l2l=f_l2l, fz_l2l=fz_l2l, w=w,
                   particle_slice=sp, bulk_particle=(z >= lo) & (z < hi), bottom=net.is_bottom,
                   nc_bulk=np.minimum(net.n_above(c.nc_rule_bulk), MAX_NC),
                   nc_bottom=np.minimum(net.n_above(c.nc_rule_bottom), MAX_NC),
                   nc_all=np.minimum(net.n_above("none"), MAX_NC),
                   nb=np.minimum(net.n_below("none"), MAX_NC))


class Accumulator:
    """One observable family: its results (attributes named in :attr:`names`, which are also
    their names in the measurement file), made empty from the config, filled one packing at a
    time by :meth:`accumulate`, combined exactly by :meth:`merge`."""

    names: ClassVar[tuple[str, ...]] = ()

    def __init__(self, config: AnalysisConfig):
        self.config = config
        for name, value in self._empty(config).items():
            setattr(self, name, value)

    def _empty(self, c: AnalysisConfig) -> dict[str, Result]:
        raise NotImplementedError

    def accumulate(self, v: PackingView) -> None:
        raise NotImplementedError

    def results(self) -> dict[str, Result]:
        """The stored results by name (the measurement file's groups)."""
        return {name: getattr(self, name) for name in self.names}

    def _replace(self, results: dict[str, Result]) -> Accumulator:
        out = object.__new__(type(self))
        out.config = self.config
        for name, value in self._empty(self.config).items():
            setattr(out, name, results.get(name, value))
        return out

    def merge(self, other: Accumulator) -> Accumulator:
        mine, theirs = self.results(), other.results()
        return self._replace({k: v.merge(theirs[k]) for k, v in mine.items()})


def _f_edges(c: AnalysisConfig) -> np.ndarray:
    return np.linspace(0.0, c.f_max, c.f_bins + 1)


def _w_edges(c: AnalysisConfig) -> np.ndarray:
    return np.linspace(0.0, c.w_max, c.w_bins + 1)


def _phi_edges(c: AnalysisConfig) -> np.ndarray:
    return np.linspace(0.0, np.pi, c.phi_bins + 1)


_INT_EDGES = np.arange(-0.5, MAX_NC + 1.0)
_K = MAX_NC + 1


class ForceStatistics(Accumulator):
    """Contact forces (Sec. II-B, Figs. 2-4): P(f), P(f_z) (linear and logarithmic bins) and the
    angles phi, in the bulk (by contact height) and for the layer-to-layer contacts, and the
    per-realization means of f_z."""

    names = ("f_bulk", "f_l2l", "fz_bulk", "fz_l2l", "fz_bulk_log", "fz_l2l_log", "phi_bulk", "phi_l2l",
             "fz_mean_bulk", "fz_mean_l2l")

    def _empty(self, c):
        fz_edges = np.linspace(0.0, c.f_max, c.fz_bins + 1)
        fz_log = np.logspace(-3, 1, 41)
        return {"f_bulk": Histogram.empty(_f_edges(c)), "f_l2l": Histogram.empty(_f_edges(c)),
                "fz_bulk": Histogram.empty(fz_edges), "fz_l2l": Histogram.empty(fz_edges),
                "fz_bulk_log": Histogram.empty(fz_log), "fz_l2l_log": Histogram.empty(fz_log),
                "phi_bulk": Histogram.empty(_phi_edges(c)), "phi_l2l": Histogram.empty(_phi_edges(c)),
                "fz_mean_bulk": Means.empty((1,)), "fz_mean_l2l": Means.empty((1,))}

    def accumulate(self, v):
        b = v.bulk_contact
        self.f_bulk.add_realization(v.f[b])
        self.f_l2l.add_realization(v.f_l2l)
        self.fz_bulk.add_realization(v.fz[b])
        self.fz_l2l.add_realization(v.fz_l2l)
        self.fz_bulk_log.add_realization(v.fz[b])
        self.fz_l2l_log.add_realization(v.fz_l2l)
        self.phi_bulk.add_realization(v.net.angle[b])
        self.phi_l2l.add_realization(v.net.angle[v.l2l])
        self.fz_mean_bulk.add_realization([v.fz[b].mean() if b.any() else np.nan], v.index)
        self.fz_mean_l2l.add_realization([v.fz_l2l.mean() if v.fz_l2l.size else np.nan], v.index)


class ForceReadings(Accumulator):
    """P(f) under the readings of two claims the paper's words leave open (Secs. II-B, IV-A):
    the bulk P(f) without the intralayer contacts (``analysis.intralayer_angle``; the horizontal
    contacts within a crystal row), the P(f) of the contacts in ``analysis.deep_region`` with
    and without them, and the layer-to-layer P(f) under the topological bottom rule.  Forces are
    rescaled per slice by the mean of the contacts kept (layer-to-layer: by their own mean)."""

    names = ("f_bulk_no_intralayer", "f_deep", "f_deep_no_intralayer", "f_l2l_topological")

    def _empty(self, c):
        return {name: Histogram.empty(_f_edges(c)) for name in self.names}

    def accumulate(self, v):
        c, net = self.config, v.net
        hc = net.contact_height
        dlo, dhi = c.deep_region
        lo, hi = c.bulk
        deep = (hc >= dlo) & (hc < dhi)
        self.f_deep.add_realization(v.f[deep])
        keep = ~net.intralayer("angle")
        f_keep, _ = slice_rescale(net.force[keep], hc[keep], c.nslices)
        hk = hc[keep]
        self.f_bulk_no_intralayer.add_realization(f_keep[(hk >= lo) & (hk < hi)])
        self.f_deep_no_intralayer.add_realization(f_keep[(hk >= dlo) & (hk < dhi)])
        topo = net.force[net.layer_to_layer("topological")]
        self.f_l2l_topological.add_realization(topo / topo.mean() if topo.size else topo)


class WeightStatistics(Accumulator):
    """Weights and contact numbers (Secs. II-C, III, Figs. 5-6, Table II): P(w) by n_c in the
    bulk, at the bottom and in the extra slices, P(w) by (n_c, n_b), rho_{n_c n_b}, the bulk
    <n_c + n_b>, and the samples of every bottom particle: (w, n_c) and (N_j, n_c, m_j g)."""

    names = ("w_bulk", "w_bottom", "w_bulk_ncnb", "ncnb_bulk", "coordination_bulk", "bottom_weights",
             "bottom_wall_forces")

    def _empty(self, c):
        out = {"w_bulk": Histogram.empty(_w_edges(c), (_K,)), "w_bottom": Histogram.empty(_w_edges(c), (_K,)),
               "w_bulk_ncnb": Histogram.empty(_w_edges(c), (_K, _K)),
               "ncnb_bulk": Histogram.empty(_INT_EDGES, (_K,)), "coordination_bulk": Means.empty((1,)),
               "bottom_weights": Samples.empty(2), "bottom_wall_forces": Samples.empty(3),
               "slices": {(lo, hi): Histogram.empty(_w_edges(c), (_K,)) for lo, hi in c.extra_weight_slices}}
        return out

    def results(self):
        out = super().results()
        for (lo, hi), h in self.slices.items():
            out["w_" + self.config.slice_name(lo, hi)] = h
        return out

    def _replace(self, results):
        out = super()._replace(results)
        out.slices = {(lo, hi): results.get("w_" + self.config.slice_name(lo, hi), h)
                      for (lo, hi), h in out.slices.items()}
        return out

    def slice(self, lo: float, hi: float) -> Histogram:
        """P(w) by n_c in the extra slice ``lo <= h < hi`` (``analysis.extra_weight_slices``)."""
        return self.slices[(float(lo), float(hi))]

    def accumulate(self, v):
        pk, net, bp = v.packing, v.net, v.bulk_particle
        self.w_bulk.add_realization(v.w[bp], v.nc_bulk[bp])
        wb = net.weights[v.bottom]
        self.w_bottom.add_realization(wb / wb.mean() if wb.size else wb, v.nc_bottom[v.bottom])
        if wb.size:
            self.bottom_weights.add(np.column_stack([wb / wb.mean(), v.nc_bottom[v.bottom]]))
            self.bottom_wall_forces.add(np.column_stack([net.wall_forces[v.bottom], v.nc_bottom[v.bottom],
                                                         pk.mass[v.bottom] * units.GRAVITY]))
        for (lo, hi), h in self.slices.items():
            sel = (v.z >= lo) & (v.z < hi)
            ws = net.weights[sel]
            h.add_realization(ws / ws.mean() if ws.size else ws, v.nc_bulk[sel])
        self.w_bulk_ncnb.add_realization(v.w[bp], v.nc_all[bp] * _K + v.nb[bp])
        self.ncnb_bulk.add_realization(v.nb[bp], v.nc_all[bp])
        ncnb = v.nc_all[bp] + v.nb[bp]
        self.coordination_bulk.add_realization([np.mean(ncnb) if ncnb.size else np.nan], v.index)


class SortedAngles(Accumulator):
    """Fig. 8: the angles of the contacts from above of bulk particles with n_c = 1, 2, 3, sorted
    per particle (rank 0 = smallest angle); intralayer contacts (bulk rule) excluded."""

    names = ("phi_sorted_nc1", "phi_sorted_nc2", "phi_sorted_nc3")

    def _empty(self, c):
        return {f"phi_sorted_nc{m}": Histogram.empty(_phi_edges(c), (m,)) for m in (1, 2, 3)}

    def by_nc(self, n_c: int) -> Histogram:
        """The sorted angles of particles with ``n_c`` contacts from above (1, 2 or 3)."""
        return getattr(self, f"phi_sorted_nc{n_c}")

    def accumulate(self, v):
        net = v.net
        keep = ~net.intralayer(self.config.nc_rule_bulk)
        low = net.lower[keep]
        phis = net.angle[keep]
        order = np.lexsort((phis, low))
        low, phis = low[order], phis[order]
        nc_of_low = v.nc_bulk[low]
        in_bulk = v.bulk_particle[low]
        first = np.r_[0, np.flatnonzero(np.diff(low)) + 1]
        rank = np.arange(low.size) - np.repeat(first, np.diff(np.r_[first, low.size]))
        for m in (1, 2, 3):
            sel = in_bulk & (nc_of_low == m)
            self.by_nc(m).add_realization(phis[sel], rank[sel])


class RuleSensitivity(Accumulator):
    """rho_{n_c} at the bottom and in the bulk under every n_c rule of ``analysis.rule_variants``
    (the intralayer rule the paper's missing footnote leaves open); group = variant index."""

    names = ("rho_bottom_rules", "rho_bulk_rules")

    def _empty(self, c):
        return {name: Histogram.empty(_INT_EDGES, (len(c.rule_variants),)) for name in self.names}

    def region(self, region: str) -> Histogram:
        """``"bulk"`` or ``"bottom"``."""
        if region not in ("bulk", "bottom"):
            raise ValueError(f"unknown region {region!r}; choose 'bulk' or 'bottom'")
        return self.rho_bulk_rules if region == "bulk" else self.rho_bottom_rules

    def accumulate(self, v):
        vals_bottom, grp_bottom, vals_bulk, grp_bulk = [], [], [], []
        for g, rule in enumerate(self.config.rule_variants):
            ncv = np.minimum(v.net.n_above(rule), MAX_NC)
            vals_bottom.append(ncv[v.bottom])
            grp_bottom.append(np.full(int(v.bottom.sum()), g))
            vals_bulk.append(ncv[v.bulk_particle])
            grp_bulk.append(np.full(int(v.bulk_particle.sum()), g))
        self.rho_bottom_rules.add_realization(np.concatenate(vals_bottom), np.concatenate(grp_bottom))
        self.rho_bulk_rules.add_realization(np.concatenate(vals_bulk), np.concatenate(grp_bulk))


class DepthProfiles(Accumulator):
    """Sec. IV-A: n_c (bulk rule) and n_c + n_b (every contact) per height bin of
    ``analysis.depth_bin`` (group = bin), and n_c in ``analysis.deep_region``; bottom particles
    excluded."""

    names = ("nc_depth", "ncnb_depth", "rho_deep")

    def _empty(self, c):
        bins = c.depth_edges.size - 1
        return {"nc_depth": Histogram.empty(_INT_EDGES, (bins,)),
                "ncnb_depth": Histogram.empty(np.arange(-0.5, 2 * MAX_NC + 1.0), (bins,)),
                "rho_deep": Histogram.empty(_INT_EDGES, (1,))}

    def accumulate(self, v):
        c = self.config
        above_floor = ~v.bottom
        depth_bin = np.searchsorted(c.depth_edges, v.z, side="right") - 1
        in_range = above_floor & (depth_bin >= 0) & (depth_bin < c.depth_edges.size - 1)
        self.nc_depth.add_realization(v.nc_bulk[in_range], depth_bin[in_range])
        self.ncnb_depth.add_realization((v.nc_all + v.nb)[in_range], depth_bin[in_range])
        dlo, dhi = c.deep_region
        deep = above_floor & (v.z >= dlo) & (v.z < dhi)
        self.rho_deep.add_realization(v.nc_bulk[deep], np.zeros(int(deep.sum()), np.int64))


class SliceMoments(Accumulator):
    """Sec. VII-A, Fig. 11: per 1-d slice and realization, <w^2>, <f^2> and the particle count;
    the raw (count, sum, sum of squares) of W and F per slice (for the rescaling over the whole
    ensemble); the top surface as column mean and as maximum."""

    names = ("slice_w2", "slice_f2", "slice_particles", "top_surface", "top_surface_max", "slice_raw_w",
             "slice_raw_f")

    def _empty(self, c):
        ns = c.nslices
        return {"slice_w2": Means.empty((ns,)), "slice_f2": Means.empty((ns,)),
                "slice_particles": Means.empty((ns,)), "top_surface": Means.empty((1,)),
                "top_surface_max": Means.empty((1,)),
                "slice_raw_w": Means.empty((3, ns)), "slice_raw_f": Means.empty((3, ns))}

    def accumulate(self, v):
        ns = self.config.nslices
        sp, sc = v.particle_slice, v.contact_slice
        cnt_p = np.bincount(sp, minlength=ns)
        cnt_c = np.bincount(sc, minlength=ns)
        with np.errstate(invalid="ignore", divide="ignore"):
            w2 = np.bincount(sp, weights=v.w * v.w, minlength=ns) / cnt_p
            f2 = np.bincount(sc, weights=v.f * v.f, minlength=ns) / cnt_c
        w2[cnt_p < 1] = np.nan
        f2[cnt_c < 1] = np.nan
        self.slice_w2.add_realization(w2, v.index)
        self.slice_f2.add_realization(f2, v.index)
        self.slice_particles.add_realization(cnt_p.astype(float), v.index)
        self.top_surface.add_realization([v.net.top_surface], v.index)
        self.top_surface_max.add_realization([float(v.z.max())], v.index)
        for acc, raw, s_idx in ((self.slice_raw_w, v.net.weights, sp), (self.slice_raw_f, v.net.force, sc)):
            acc.add_realization(np.stack([np.bincount(s_idx, minlength=ns).astype(float),
                                          np.bincount(s_idx, weights=raw, minlength=ns),
                                          np.bincount(s_idx, weights=raw * raw, minlength=ns)]), v.index)


class Overlaps(Accumulator):
    """The largest particle-particle and particle-wall overlap of each realization (d)."""

    names = ("max_overlap", "max_wall_overlap")

    def _empty(self, c):
        return {name: Means.empty((1,)) for name in self.names}

    def accumulate(self, v):
        pk = v.packing
        self.max_overlap.add_realization([v.net.overlap.max() if v.net.overlap.size else np.nan], v.index)
        dw = pk.radius[pk.wall_particles] - v.z[pk.wall_particles]
        self.max_wall_overlap.add_realization([dw.max() if dw.size else np.nan], v.index)


class Scatter(Accumulator):
    """Fig. 3: (f, phi) of up to ``analysis.scatter_per_packing`` contacts per packing, bulk and
    layer-to-layer, drawn with a generator seeded by the packing's seed (deterministic)."""

    names = ("scatter_bulk", "scatter_l2l")

    def _empty(self, c):
        return {name: Samples.empty(2) for name in self.names}

    def accumulate(self, v):
        rng = np.random.default_rng(int(v.packing.attrs.get("seed", 0)) % (2**63))
        b = v.bulk_contact
        for acc, ff, ph in ((self.scatter_bulk, v.f[b], v.net.angle[b]),
                            (self.scatter_l2l, v.f_l2l, v.net.angle[v.l2l])):
            take = min(self.config.scatter_per_packing, ff.size)
            idx = np.sort(rng.choice(ff.size, size=take, replace=False)) if take else np.zeros(0, int)
            acc.add(np.column_stack([ff[idx], ph[idx]]))


ACCUMULATORS: dict[str, type[Accumulator]] = {
    "forces": ForceStatistics, "force_readings": ForceReadings, "weights": WeightStatistics, "sorted_angles": SortedAngles,
    "rules": RuleSensitivity, "depth": DepthProfiles, "slices": SliceMoments, "overlaps": Overlaps,
    "scatter": Scatter,
}
"""The observable families of an :class:`EnsembleMeasurement`, by attribute name."""


class EnsembleMeasurement:
    """Mergeable measurement of an ensemble of packings: the accumulators of
    :data:`ACCUMULATORS` as attributes (``m.forces``, ``m.force_readings``, ``m.weights``, ``m.sorted_angles``,
    ``m.rules``, ``m.depth``, ``m.slices``, ``m.overlaps``, ``m.scatter``).

    ``accumulate(packings)`` adds packings; ``merge`` combines two measurements
    exactly; ``save``/``load`` round-trip through HDF5.
    """

    forces: ForceStatistics
    force_readings: ForceReadings
    weights: WeightStatistics
    sorted_angles: SortedAngles
    rules: RuleSensitivity
    depth: DepthProfiles
    slices: SliceMoments
    overlaps: Overlaps
    scatter: Scatter

    def __init__(self, config: AnalysisConfig | None = None, realizations: int = 0,
                 accumulators: dict[str, Accumulator] | None = None):
        self.config = config or AnalysisConfig()
        self.realizations = int(realizations)
        self.absent: tuple[str, ...] = ()
        """Results a partially loaded file lacked (:meth:`load`); empty otherwise."""
        for name, cls in ACCUMULATORS.items():
            setattr(self, name, (accumulators or {}).get(name) or cls(self.config))

    def __repr__(self) -> str:
        return f"EnsembleMeasurement(realizations={self.realizations}, families={list(ACCUMULATORS)})"

    def accumulators(self) -> dict[str, Accumulator]:
        return {name: getattr(self, name) for name in ACCUMULATORS}

    def results(self) -> dict[str, Result]:
        """Every stored result by its name in the measurement file."""
        out: dict[str, Result] = {}
        for acc in self.accumulators().values():
            out.update(acc.results())
        return out

    def accumulate(self, packings: Iterable[Packing | tuple[int, Packing]], source: str = "") -> EnsembleMeasurement:
        """Measure and add every packing; items are packings or ``(realization index, packing)``
        pairs (as :func:`granstat.io.read_packings` yields them).  Without an index,
        realizations are numbered in order.  A packing that is not static, or whose contacts
        contradict its geometry (:func:`~granstat.packing.check_measurable`, with
        ``config.static_tolerance`` and ``config.contact_tolerance``), raises
        :class:`~granstat.packing.NotStaticError` or :class:`~granstat.packing.GeometryError`,
        its message naming ``source`` (the file, say) and the realization."""
        accs = self.accumulators().values()
        for item in packings:
            index, pk = item if isinstance(item, tuple) else (self.realizations, item)
            try:
                check_measurable(pk, self.config.static_tolerance, self.config.contact_tolerance)
            except (NotStaticError, GeometryError) as exc:
                raise type(exc)(f"{source + ': ' if source else ''}realization {index}: {exc}") from None
            view = PackingView.of(pk, self.config, int(index))
            for acc in accs:
                acc.accumulate(view)
            self.realizations += 1
        return self

    def merge(self, other: EnsembleMeasurement) -> EnsembleMeasurement:
        if self.config != other.config:
            raise ValueError("cannot merge measurements made with different analysis configs")
        if self.absent or other.absent:
            raise ValueError(f"cannot merge a partially loaded measurement (without "
                             f"{', '.join(self.absent or other.absent)})")
        theirs = other.accumulators()
        return EnsembleMeasurement(self.config, self.realizations + other.realizations,
                                   {k: acc.merge(theirs[k]) for k, acc in self.accumulators().items()})

    def save(self, path: str | Path, meta: dict | None = None) -> None:
        if self.absent:  # its empty results would be read back as measured
            raise ValueError(f"{path}: cannot save a partially loaded measurement (without {', '.join(self.absent)})")
        with atomic_output(path) as tmp:
            with h5py.File(tmp, "w") as f:
                f.attrs["format"] = "granstat.measurement"
                f.attrs["format_version"] = 1
                f.attrs["environment"] = json.dumps(environment(), sort_keys=True)
                f.attrs["config"] = json.dumps(self.config.to_dict(), sort_keys=True)
                f.attrs["meta"] = json.dumps(meta or {}, sort_keys=True)
                f.attrs["realizations"] = self.realizations
                for k, v in sorted(self.results().items()):
                    g = f.create_group(k)
                    g.attrs["kind"] = "samples" if isinstance(v, Samples) else type(v).__name__
                    for name, arr in v.to_arrays().items():
                        g.create_dataset(name, data=arr)

    @classmethod
    def load(cls, path: str | Path, partial: bool = False) -> EnsembleMeasurement:
        """The measurement saved at ``path``.

        A file must hold every result of :data:`ACCUMULATORS`: one written before an observable
        was added lacks it, and read as empty it would give that observable from no packing while
        ``realizations`` counts them all.  Such a file raises :class:`~granstat.io.FormatError`
        naming the file and the results it lacks (measure its packings again), unless ``partial``
        (for comparing runs of two versions on the results both have): the missing results are
        then empty, and named in :attr:`absent`."""
        kinds = {"samples": Samples, "Histogram": Histogram, "Means": Means}
        with open_checked(path, "granstat.measurement") as f:
            cfg = AnalysisConfig.from_dict(json.loads(f.attrs["config"]))
            stored = {k: kinds[g.attrs["kind"]].from_arrays({n: g[n][()] for n in g}) for k, g in f.items()}
            realizations = int(f.attrs["realizations"])
        out = cls(cfg, realizations)
        absent = tuple(sorted(set(out.results()) - set(stored)))
        if absent and not partial:
            raise FormatError(f"{path}: no {', '.join(absent)} (written by a granstat that did not measure "
                              f"{'it' if len(absent) == 1 else 'them'}): measure its packings again")
        for name, acc in out.accumulators().items():
            setattr(out, name, acc._replace({k: v for k, v in stored.items() if k in acc.results()}))
        out.absent = absent
        return out
