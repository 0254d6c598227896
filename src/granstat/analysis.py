"""Force-network analysis of static packings (Secs. II-V of Snoeijer et al. 2004).

Definitions (written down once; units of :mod:`granstat.units`)
---------------------------------------------------------------
* **Contact force** ``F_ij`` (stored in the packing), magnitude ``F``; its
  **angle** ``phi`` in [0, pi] with the horizontal axis is the angle of the
  line from the lower to the upper particle centre (Sec. II-C); its vertical
  component ``F_z = |(F_ij)_z|``.
* **Above / below**: a partner whose centre is higher / lower.  ``n_above``
  (the paper's ``n_c``) counts contacts from above, ``n_below`` (``n_b``)
  contacts from below, the wall counting as one from below.
* **Weight**, Eq. (defweight): ``W_j = m_j g + sum over contacts from above of
  F_z`` -- the downward vertical force the particles above exert on ``j``.
  In a static packing it equals the upward force from below
  (:attr:`ContactNetwork.weights_from_below`).
* **Bottom particles** touch the wall.  **Intralayer** contacts are the
  "almost horizontal" ones (Fig. 5 caption): rule ``"angle"`` -- within
  ``intralayer_angle`` degrees of horizontal (default 20; real intralayer
  contacts at the bottom lie within ~12 deg, layer-to-layer ones near 60 deg);
  rule ``"topological"`` -- between two bottom particles; rule ``"none"``.
  The weight always includes every contact from above; the rule only
  decides which contacts count in ``n_c``.  For a bottom particle the weight
  is *not* the wall force an experiment measures: the wall force is
  ``N_j = W_j - (F_z from intralayer neighbours below j)``
  (:meth:`ContactNetwork.wall_forces`).
  **Layer-to-layer** forces join a bottom particle to a partner above it
  that is not intralayer.
* **Slices**: one diameter thick, ``k <= h < k+1``, by particle centre for
  weights and by contact point for forces.  Within each slice of each
  realization forces are rescaled by the slice's mean ``F`` and weights by
  its mean ``W``: ``f = F/<F>``, ``f_z = F_z/<F>``, ``w = W/<W>``.  The bottom
  particles' weights are rescaled by their own mean, layer-to-layer forces
  by theirs.  Region ``bulk`` is ``10 <= h < 30``.
* **Top surface** of a realization: the mean, over 1-diameter-wide columns,
  of the highest particle centre in the column (the paper puts it near h=46).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from . import units
from .packing import CONTACT_TOLERANCE, STATIC_TOLERANCE, Packing

NC_RULES = ("none", "angle", "topological")
MAX_NC = 6  # n_c, n_b are clipped at this value in histograms


class ContactNetwork:
    """Contact geometry, forces and weights of one static packing.

    Usage: ``net = ContactNetwork(intralayer_angle=20).compute(packing)``; the
    results are read-only properties (arrays must not be modified).
    """

    def __init__(self, intralayer_angle: float = 20.0):
        if not 0.0 <= intralayer_angle < 90.0:
            raise ValueError(f"intralayer_angle must be in [0, 90) degrees, got {intralayer_angle!r}")
        self.intralayer_angle = float(intralayer_angle)
        self._p: Packing | None = None

    def compute(self, packing: Packing) -> ContactNetwork:
        self._p = packing
        p = packing
        width = p.width
        a = p.contact_pairs[:, 0].astype(np.int64)
        b = p.contact_pairs[:, 1].astype(np.int64)
        pos = p.position
        dx = units.minimum_image(pos[b, 0] - pos[a, 0], width)
        dz = pos[b, 1] - pos[a, 1]
        b_higher = dz >= 0
        self._lower = np.where(b_higher, a, b)
        self._upper = np.where(b_higher, b, a)
        sgn = np.where(b_higher, 1.0, -1.0)
        ux, uz = sgn * dx, sgn * dz  # from lower to upper centre, uz >= 0
        self._phi = np.arctan2(uz, ux)
        self._force = np.hypot(p.contact_force[:, 0], p.contact_force[:, 1])
        self._force_z = np.abs(p.contact_force[:, 1])
        dist = np.hypot(dx, dz)
        overlap = p.radius[a] + p.radius[b] - dist
        with np.errstate(invalid="ignore", divide="ignore"):
            along = np.where(dist > 0, (p.radius[a] - 0.5 * overlap) / dist, 0.5)
        self._contact_height = pos[a, 1] + along * dz
        self._overlap = overlap
        n = p.n
        self._is_bottom = np.zeros(n, bool)
        self._is_bottom[p.wall_particles] = True
        theta = np.deg2rad(self.intralayer_angle)
        self._angle_intralayer = (self._phi < theta) | (self._phi > np.pi - theta)
        self._topo_intralayer = self._is_bottom[a] & self._is_bottom[b]
        # per-particle results are computed here, not cached lazily: a second
        # compute() on another packing must never return the first one's
        # (a weighted bincount of no contacts is integer zeros: the float sums are asked for)
        self._weights = p.mass * units.GRAVITY + np.bincount(self._lower, weights=self._force_z,
                                                             minlength=n).astype(np.float64, copy=False)
        wb = np.bincount(self._upper, weights=self._force_z, minlength=n).astype(np.float64, copy=False)
        wb[p.wall_particles] += p.wall_force
        self._weights_from_below = wb
        self._top_surface = _top_surface(p)
        return self

    def __repr__(self) -> str:
        if self._p is None:
            return f"ContactNetwork(intralayer_angle={self.intralayer_angle:g}, not computed)"
        return (f"ContactNetwork(intralayer_angle={self.intralayer_angle:g}, particles={self._p.n}, "
                f"contacts={self._force.size}, bottom={int(self._is_bottom.sum())})")

    def _need(self) -> Packing:
        if self._p is None:
            raise RuntimeError("call compute(packing) first")
        return self._p

    # --- per contact ---------------------------------------------------
    @property
    def lower(self) -> np.ndarray:
        """Index of the lower particle of each contact."""
        self._need()
        return self._lower

    @property
    def upper(self) -> np.ndarray:
        self._need()
        return self._upper

    @property
    def force(self) -> np.ndarray:
        """|F_ij| per contact."""
        self._need()
        return self._force

    @property
    def force_z(self) -> np.ndarray:
        """|(F_ij)_z| per contact: the downward push of the upper on the lower particle."""
        self._need()
        return self._force_z

    @property
    def angle(self) -> np.ndarray:
        """phi in [0, pi]: angle of the lower-to-upper line with the horizontal (Sec. II-C)."""
        self._need()
        return self._phi

    @property
    def overlap(self) -> np.ndarray:
        """delta = r_i + r_j - |x_j - x_i| per contact (the deformation, in d)."""
        self._need()
        return self._overlap

    @property
    def contact_height(self) -> np.ndarray:
        """Height of the contact point (used to slice forces)."""
        self._need()
        return self._contact_height

    def intralayer(self, rule: str) -> np.ndarray:
        """Mask of contacts that are intralayer under ``rule``: ``"none"``,
        ``"topological"``, ``"angle"`` (this network's ``intralayer_angle``) or
        ``"angle:DEG"`` (another angle)."""
        self._need()
        name, _, deg = rule.partition(":")
        if name == "none" and not deg:
            return np.zeros(self._phi.shape, bool)
        if name == "angle":
            if not deg:
                return self._angle_intralayer
            theta = np.deg2rad(float(deg))
            return (self._phi < theta) | (self._phi > np.pi - theta)
        if name == "topological" and not deg:
            return self._topo_intralayer
        raise ValueError(f"unknown n_c rule {rule!r}; choose one of {NC_RULES} or 'angle:DEG'")

    def layer_to_layer(self, rule: str = "angle") -> np.ndarray:
        """Contacts between a bottom particle and a partner above it that are
        not intralayer under ``rule`` (Fig. 2b)."""
        self._need()
        return self._is_bottom[self._lower] & ~self.intralayer(rule)

    # --- per particle --------------------------------------------------
    @property
    def is_bottom(self) -> np.ndarray:
        """Particles touching the wall."""
        self._need()
        return self._is_bottom

    @property
    def weights(self) -> np.ndarray:
        """W_j = m_j g + sum of F_z from contacts above, Eq. (defweight)."""
        self._need()
        return self._weights

    @property
    def weights_from_below(self) -> np.ndarray:
        """Upward vertical force from below (contacts and wall); equals
        :attr:`weights` in a static packing."""
        self._need()
        return self._weights_from_below

    @property
    def wall_forces(self) -> np.ndarray:
        """N_j: the upward force of the wall on each particle (zero off the wall),
        what a carbon-paper experiment measures.  In a static packing
        ``N_j = W_j - F_z`` of the contacts from below ``j`` (for a bottom
        particle: its lower intralayer neighbours), so ``N_j <= W_j``."""
        p = self._need()
        out = np.zeros(p.n)
        out[p.wall_particles] = p.wall_force
        return out

    def n_above(self, rule: str = "none") -> np.ndarray:
        """n_c: contacts from above, intralayer contacts under ``rule`` excluded."""
        p = self._need()
        keep = ~self.intralayer(rule)
        return np.bincount(self._lower[keep], minlength=p.n)

    def n_below(self, rule: str = "none") -> np.ndarray:
        """n_b: contacts from below, the wall included, intralayer contacts
        under ``rule`` excluded."""
        p = self._need()
        keep = ~self.intralayer(rule)
        nb = np.bincount(self._upper[keep], minlength=p.n)
        nb[p.wall_particles] += 1
        return nb

    @property
    def top_surface(self) -> float:
        """Mean over 1-d-wide columns of the highest particle centre."""
        self._need()
        return self._top_surface


def _top_surface(p: Packing) -> float:
    """Mean over 1-d-wide columns of the highest particle centre."""
    ncol = max(1, int(round(p.width)))
    col = np.minimum((p.position[:, 0] / p.width * ncol).astype(np.int64), ncol - 1)
    top = np.full(ncol, -np.inf)
    np.maximum.at(top, col, p.position[:, 1])
    return float(np.mean(top[np.isfinite(top)]))


def slice_rescale(values: np.ndarray, heights: np.ndarray, nslices: int) -> tuple[np.ndarray, np.ndarray]:
    """Divide each value by the mean of its 1-d slice; returns (rescaled, slice index)."""
    s = np.floor(heights).astype(np.int64)
    s = np.clip(s, 0, nslices - 1)
    tot = np.bincount(s, weights=values, minlength=nslices)
    cnt = np.bincount(s, minlength=nslices)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = tot / cnt
    return values / mean[s], s


@dataclass(frozen=True)
class AnalysisConfig:
    """What to measure and how (the ``analysis`` section of the workflow config)."""

    bulk: tuple[float, float] = (10.0, 30.0)
    """Bulk region, lo <= h < hi (the paper's 10 < h < 30)."""
    extra_weight_slices: tuple[tuple[float, float], ...] = ((2.0, 3.0),)
    """Further regions whose P(w) is measured (Fig. 5a: 2 < h < 3)."""
    nc_rule_bulk: str = "none"
    nc_rule_bottom: str = "angle"
    intralayer_angle: float = 20.0
    rule_variants: tuple[str, ...] = ("none", "topological", "angle:12", "angle:15", "angle:20", "angle:30")
    """n_c rules whose bottom/bulk rho_{n_c} are recorded for the sensitivity report."""
    f_max: float = 8.0
    f_bins: int = 80
    fz_bins: int = 160
    w_max: float = 6.0
    w_bins: int = 60
    phi_bins: int = 36
    nslices: int = 64
    depth_bin: float = 2.5
    """Width (d) of the height bins of the depth profiles rho_{n_c}(h) and <n_c + n_b>(h)."""
    depth_max: float = 50.0
    """Upper end (d) of the depth profiles."""
    deep_region: tuple[float, float] = (1.0, 10.0)
    """The deep part of a packing, lo <= h < hi, above the bottom layer: where the paper's
    crystal numbers hold (Sec. IV-A leaves the region unstated)."""
    scatter_per_packing: int = 16
    static_tolerance: float = STATIC_TOLERANCE
    """Largest force residual per particle (m g) of a packing that is measured
    (:func:`granstat.packing.check_static`): a packing whose forces do not balance, such as one
    written with the other sign convention of ``contact_force``, is refused, not measured."""
    contact_tolerance: float = CONTACT_TOLERANCE
    """Largest mismatch, as a fraction of ``r_i + r_j``, between a measured packing's contacts and
    its geometry (:func:`granstat.packing.check_contact_geometry`): a file with the wrong width, or
    radii given as diameters, is refused, not measured."""

    def __post_init__(self) -> None:
        for key in ("static_tolerance", "contact_tolerance"):
            if not getattr(self, key) > 0:
                raise ValueError(f"analysis.{key}: must be > 0, got {getattr(self, key)!r}")
        for key in ("nc_rule_bulk", "nc_rule_bottom"):
            if getattr(self, key) not in NC_RULES:
                raise ValueError(f"analysis.{key}: unknown rule {getattr(self, key)!r}; choose one of {NC_RULES}")
        for v in self.rule_variants:
            name, _, ang = v.partition(":")
            if name not in NC_RULES or (ang and name != "angle"):
                raise ValueError(f"analysis.rule_variants: bad entry {v!r} (use 'none', 'topological' or 'angle:DEG')")
        needed = [f"angle:{self.intralayer_angle:g}" if r == "angle" else r
                  for r in (self.nc_rule_bulk, self.nc_rule_bottom)]
        missing = tuple(r for r in needed if r not in self.rule_variants)
        if missing:
            object.__setattr__(self, "rule_variants", self.rule_variants + tuple(dict.fromkeys(missing)))
        if not self.bulk[0] < self.bulk[1]:
            raise ValueError(f"analysis.bulk: lower bound must be below upper bound, got {self.bulk}")
        if not self.deep_region[0] < self.deep_region[1]:
            raise ValueError(f"analysis.deep_region: lower bound must be below upper bound, got {self.deep_region}")
        if not (self.depth_bin > 0 and self.depth_max > self.depth_bin):
            raise ValueError(f"analysis.depth_bin / depth_max: need 0 < depth_bin < depth_max, got "
                             f"{self.depth_bin}, {self.depth_max}")

    @property
    def depth_edges(self) -> np.ndarray:
        """Edges of the height bins of the depth profiles: 0, depth_bin, ..., >= depth_max."""
        return np.arange(0.0, self.depth_max + 0.5 * self.depth_bin, self.depth_bin)

    @classmethod
    def from_dict(cls, d: dict) -> AnalysisConfig:
        d = dict(d)
        if "bulk" in d:
            d["bulk"] = tuple(float(x) for x in d["bulk"])
        if "extra_weight_slices" in d:
            d["extra_weight_slices"] = tuple(tuple(float(x) for x in s) for s in d["extra_weight_slices"])
        if "rule_variants" in d:
            d["rule_variants"] = tuple(d["rule_variants"])
        if "deep_region" in d:
            d["deep_region"] = tuple(float(x) for x in d["deep_region"])
        known = set(cls.__dataclass_fields__)
        unknown = sorted(set(d) - known)
        if unknown:
            raise ValueError(f"unknown analysis key(s): {', '.join(unknown)}")
        return cls(**d)

    def to_dict(self) -> dict:
        return {k: (list(v) if isinstance(v, tuple) else v) for k, v in self.__dict__.items()}

    def variant_index(self, rule: str) -> int:
        """Index in ``rule_variants`` of a configured rule ("angle" means this
        config's ``intralayer_angle``)."""
        key = f"angle:{self.intralayer_angle:g}" if rule == "angle" else rule
        return self.rule_variants.index(key)

    def slice_name(self, lo: float, hi: float) -> str:
        return f"h{lo:g}-{hi:g}"
