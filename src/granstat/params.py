"""Parameters of an ensemble of packings: :class:`PackingParams` (Sec. II-A of Snoeijer et
al., PRE 70, 011301 (2004)), validated on construction, and the names of the protocols, gases and
depositions.

The physics they parametrise is documented in :mod:`granstat.engine`, which makes the packings
(and re-exports these names); units are those of :mod:`granstat.units`.  This module loads
neither numba nor the engine, so that a command line can check its parameters at once.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

import numpy as np

PROTOCOLS = ("md", "fire")
GASES = ("lattice", "random")
DEPOSITIONS = ("fall", "feed")
STATIC_LOAD_MARGIN = 2.0
"""The adaptive step's cap (:attr:`PackingParams.static_step_unit`) resolves the stiffest contact
present at a static check under twice its load, so that it holds until the next check (every
``check_every`` steps) while loads grow or a force pulse passes: the paper's deposit grows by ~5 grains (0.5 %)
between checks.  At twice the load the frequency is ``2^{1/6}`` = 1.12 times higher, so a
contact whose load did double would still get 11.6 steps per period."""
NEIGHBOR_CELLS_PER_PARTICLE = 1024
"""The cells of the neighbour list over the initial gas may number at most this many per particle
(and :data:`NEIGHBOR_CELLS_MIN` whatever the number of particles).  The list is a counting sort
over cells of ``2 r_max + skin`` covering the box's width and the particles' height
(:func:`granstat.kernels.build_neighbors`), and every build passes over all of them, so a box or
a gas far wider or higher than its grains need makes a run whose builds alone take hours (or
whose cell count overflows), each beyond the reach of a signal until it ends.  A gas
needs about ``(2 r_max gas_spacing / (2 r_max + skin))^2`` cells a particle: the paper's
(``gas_spacing`` 3) 7.6k cells for 1180 particles, ~6 a particle, a gas at spacing 10 ~64, and
1024 allow spacings up to ~40, ten times the dilute limit of the contact statistics (README,
Preparation)."""
NEIGHBOR_CELLS_MIN = 2**22
"""The cells allowed whatever the number of particles (a few milliseconds a build)."""
PHYSICS_KEYS = ("n", "r_min", "r_max", "width", "deformation", "damping_ratio", "floor_damping", "protocol", "gas",
                "gas_spacing", "deposition", "feed_speed", "feed_height", "engine", "friction", "rolling_friction")
"""The generating parameters (a packing file's ``parameters``) that set what a packing is -- its
system, its physics and its preparation -- rather than how precisely it is computed (the step,
the skins, the static criterion): packings that differ in one belong to different ensembles."""


@dataclass(frozen=True)
class PackingParams:
    """Parameters of one ensemble of packings (Sec. II-A).

    All lengths in mean diameters, times in ``sqrt(d/g)``, energies in ``m g d``.
    """

    n: int = 1180
    """Number of particles."""
    r_min: float = 0.4
    """Smallest radius; radii are uniform in ``[r_min, r_max]``."""
    r_max: float = 0.6
    width: float = 24.0
    """Period of the box in ``x``."""
    deformation: float = 1e-3
    """Overlap / d of a mean particle resting on the wall under its own weight."""
    protocol: str = "fire"
    """``"md"`` (damped MD until static, the paper's) or ``"fire"``."""
    damping_ratio: float = 0.2
    """Damping ratio of a mean particle's wall contact (sets ``A``)."""
    floor_damping: float = 0.0
    """Tangential damping of the floor contact, in units of its normal damping: the force
    ``-k_n delta^{1/2} (floor_damping A) v_x`` (zero at rest, so it changes no static state; it
    removes the zero mode of a grain sliding on the frictionless floor, which can keep ``md``
    from ever reaching ``ke_tol``).  Acts in MD only, like the normal damping."""
    steps_per_collision: float = 8.0
    """Time steps per Hertz collision time of the impact with the shortest one (of each impact's
    own pair: its reduced mass and radius and its speed).  The integration error of a
    collision is that of its restitution coefficient (the damping acts on half-step velocities and
    the contact opens and closes between steps): at 8 the restitution of every pair of radii at
    impact speeds 0.3--37 lies within 7.5 % of its ``dt -> 0`` limit (5 % at 13, 3.5 % at 20),
    far below what would move the contact statistics (``damping_ratio`` 0.05 to 0.6, restitution
    ~0.6 to ~0.1, does not).  Below ~6.5 a fast collision of two small grains gains energy.  The
    error depends on the pair only through ``A / t_c``, the damping time over the collision time
    (the only dimensionless number of a damped Hertz collision), which those pairs and speeds
    span (tested at 8 steps of each pair's own collision time)."""
    steps_per_static_period: float = 13.0
    """Time steps per small-oscillation period of the stiffest static contact: the cap of the MD
    step, :attr:`dt_cap` for the stiffest contact a packing can have, or with ``adaptive_dt`` that
    of the stiffest contact present (its load doubled; :data:`STATIC_LOAD_MARGIN`).  A loaded
    contact oscillates almost harmonically: at 13 steps
    per period (``omega dt = 0.48``) velocity Verlet follows its converged damped oscillation to
    within 2.1 % of the initial excess after half and one period, at the damping ratio of the
    stiffest static contact (~0.8, the damping being proportional to the stiffness) as at 0.2
    (tested); 6 steps per period blow the stiff one up."""
    adaptive_dt: bool = True
    """MD step from the impacts the Verlet list allows and the contacts present (see
    :mod:`granstat.engine`); ``False``: the fixed step ``dt`` of the worst-case impact of the whole
    fall, capped at :attr:`dt_cap`."""
    skin: float = 0.3
    """Verlet-list skin."""
    fast_skin: float = 2.0
    """The longest Verlet-list skin of a pair: a particle moving faster than a free fall through
    one diameter at the rebuild (the falling gas) reaches as far as it moves in
    ``kernels.REACH_STEPS`` steps, up to ``fast_skin / 2``, through a wider cell scan; it sets how
    far the gas falls between rebuilds and changes no force (:func:`granstat.kernels.build_neighbors`)."""
    gas_spacing: float = 3.0
    """Mean spacing of the initial gas (the lattice spacing of the ``lattice`` gas), in units of
    ``2 r_max``: with the ``feed`` deposition 3.0 is close to the dilute limit of the contact
    statistics (README, Preparation)."""
    gas: str = "random"
    """Positions of the initial gas: ``"lattice"`` (a jittered square lattice of spacing
    ``gas_spacing * 2 r_max``) or ``"random"`` (uniform, non-overlapping, in the same box at the
    same mean density: no columns and no regular rows, which at large ``gas_spacing`` imprint
    their period on the bottom layer)."""
    gas_speed: float = 0.5
    """Standard deviation of each initial velocity component."""
    deposition: str = "fall"
    """How the gas reaches the floor: ``"fall"``, all of it falls from rest at once (the deposit
    is hit at up to ``sqrt(2 g H_gas)``); ``"feed"``, the gas is carried down rigidly at
    ``feed_speed`` and each grain falls freely from ``feed_height`` above the deposit
    (:mod:`granstat.engine`, Deposition).  The workflow's paper config uses ``feed``, which has a dilute limit
    (the fall has none at the bottom); ``fall`` stays the default here because LAMMPS can run it too."""
    feed_speed: float = 5.0
    """``feed``: speed at which the gas is carried down (sets the flux, ``feed_speed`` times the gas density)."""
    feed_height: float = 2.0
    """``feed``: height above the top of the deposit at which a grain is released."""
    ke_tol: float = 1e-12
    """Static criterion: kinetic energy per particle (m g d)."""
    force_tol: float = 1e-4
    """Static criterion: max_i |net force on i| / (m_i g)."""
    hold_checks: int = 3
    """Consecutive checks at which the static criterion must hold."""
    check_every: int = 200
    """Steps between static checks."""
    settle_ke: float = 1e-2
    """``fire`` protocol: KE per particle below which the deposit counts as settled and
    FIRE takes over.  1e-2 gives contact statistics indistinguishable from ``md``
    (bench/compare_protocols.py) at ~1/20 of the steps."""
    max_steps: int = 10_000_000
    """Step cap; a run that is not static by then raises :class:`granstat.packing.PackingError`."""
    fire_alpha0: float = 0.1
    fire_f_inc: float = 1.1
    fire_f_dec: float = 0.5
    fire_f_alpha: float = 0.99
    fire_n_min: int = 5
    fire_dt_min_fraction: float = 0.02
    """FIRE's smallest step, as a fraction of the MD step (FIRE 2.0's 0.02)."""

    def __post_init__(self) -> None:
        def bad(key: str, why: str) -> None:
            raise ValueError(f"invalid packing parameter {key!r}: {why}")

        if not isinstance(self.n, (int, np.integer)) or self.n <= 0:
            bad("n", f"must be a positive integer, got {self.n!r}")
        for f in dataclasses.fields(self):
            value = getattr(self, f.name)
            if isinstance(value, float) and not math.isfinite(value):
                bad(f.name, f"must be finite, got {value!r}")
        if not self.r_min > 0:
            bad("r_min", f"must be > 0, got {self.r_min!r}")
        if not self.r_max >= self.r_min:
            bad("r_min", f"r_min={self.r_min} exceeds r_max={self.r_max}")
        if self.gas not in GASES:
            bad("gas", f"unknown initial gas {self.gas!r}; choose one of {GASES}")
        if self.deposition not in DEPOSITIONS:
            bad("deposition", f"unknown deposition {self.deposition!r}; choose one of {DEPOSITIONS}")
        if self.protocol not in PROTOCOLS:
            bad("protocol", f"unknown protocol {self.protocol!r}; choose one of {PROTOCOLS}")
        if not self.deformation > 0 or self.deformation > 0.05:
            bad("deformation", f"must be in (0, 0.05], got {self.deformation!r}")
        if not self.skin > 0:
            bad("skin", f"must be > 0, got {self.skin!r}")
        if not self.fast_skin >= self.skin:
            bad("fast_skin", f"must be >= skin = {self.skin!r}, got {self.fast_skin!r}")
        min_width = 3.0 * (2.0 * self.r_max + self.skin)
        if not self.width >= min_width:
            bad("width", f"must be at least 3 cells = {min_width:.3g} for r_max={self.r_max}, got {self.width!r}")
        if not self.gas_spacing >= 1.0:
            bad("gas_spacing", f"must be >= 1 (no initial overlaps), got {self.gas_spacing!r}")
        cell = 2.0 * self.r_max + self.skin
        columns = self.width // cell
        cells = columns * (self.gas_height // cell + 1)
        allowed = max(NEIGHBOR_CELLS_MIN, NEIGHBOR_CELLS_PER_PARTICLE * self.n)
        if cells > allowed:
            limit = (f"the {allowed:.3g} allowed for {self.n} particles ({NEIGHBOR_CELLS_PER_PARTICLE} a particle, "
                     f"at least {NEIGHBOR_CELLS_MIN:.3g})")
            if columns > allowed:
                bad("width", f"a box {self.width:g} wide spans {columns:.3g} columns of neighbour-list cells, "
                             f"more than {limit}")
            bad("gas_spacing", f"the initial gas, {self.n} particles at spacing {self.gas_spacing:g} in a box "
                               f"{self.width:g} wide, is {self.gas_height:.3g} high and spans {cells:.3g} "
                               f"neighbour-list cells, more than {limit}: a denser gas or a wider box")
        for key in ("damping_ratio", "gas_speed", "floor_damping", "feed_height"):
            if not getattr(self, key) >= 0:
                bad(key, f"must be >= 0, got {getattr(self, key)!r}")
        for key in ("ke_tol", "force_tol", "settle_ke", "steps_per_collision", "steps_per_static_period",
                    "feed_speed"):
            if not getattr(self, key) > 0:
                bad(key, f"must be > 0, got {getattr(self, key)!r}")
        for key in ("hold_checks", "check_every", "max_steps", "fire_n_min"):
            if int(getattr(self, key)) < 1:
                bad(key, f"must be >= 1, got {getattr(self, key)!r}")

    # Derived quantities -------------------------------------------------
    # (granstat.units is imported on the first derived quantity: making and checking parameters,
    # as the command line does before any work, loads nothing but this module)
    @property
    def e_star(self) -> float:
        """Contact modulus ``E*`` (:func:`granstat.units.effective_modulus`)."""
        from . import units

        return units.effective_modulus(self.deformation)

    @property
    def damping_time(self) -> float:
        """Viscoelastic time constant ``A`` of the force law."""
        omega_ref = math.sqrt(1.5 / self.deformation)
        return 3.0 * self.damping_ratio / omega_ref

    @property
    def gas_columns(self) -> int:
        return max(1, int(self.width // (2.0 * self.r_max * self.gas_spacing)))

    @property
    def gas_height(self) -> float:
        a = 2.0 * self.r_max * self.gas_spacing
        rows = -(-self.n // self.gas_columns)
        return rows * a + self.r_max

    def _stiffest_static_period(self) -> float:
        from . import units

        m_min = float(units.mass_of_radius(self.r_min))
        r_eff = self.r_min / 2.0
        f_static = 4.0 * self.n / self.width  # ~4x the mean weight on a bottom grain
        delta = (f_static / units.hertz_prefactor(self.e_star, r_eff)) ** (2.0 / 3.0)
        return units.hertz_period(m_min / 2.0, r_eff, self.e_star, delta)

    def collision_step(self, v_impact: float) -> float:
        """``t_c / steps_per_collision`` for two ``r_min`` grains meeting at ``v_impact``."""
        from . import units

        m_min = float(units.mass_of_radius(self.r_min))
        t_c = units.hertz_collision_time(m_min / 2.0, self.r_min / 2.0, self.e_star, v_impact)
        return t_c / self.steps_per_collision

    @property
    def collision_step_unit(self) -> float:
        """The adaptive step of an impact, over ``(m_eff^2 / (R_eff v))^{1/5}``: the Hertz
        collision time (:func:`granstat.units.hertz_collision_time`) of a pair with reduced mass
        ``m_eff`` and radius ``R_eff`` meeting at ``v``, over ``steps_per_collision``."""
        from . import units

        return units.hertz_collision_time(1.0, 1.0, self.e_star, 1.0) / self.steps_per_collision

    @property
    def static_step_unit(self) -> float:
        """The adaptive step's cap, over ``(k_n delta^{1/2} / m_eff)^{-1/2}`` of the stiffest
        contact present: ``1 / steps_per_static_period`` of the small-oscillation period
        :func:`granstat.units.hertz_period` of that contact under :data:`STATIC_LOAD_MARGIN` times
        its load (the stiffness ``(3/2) k_n delta^{1/2}`` grows as the load to the 1/3)."""
        return 2.0 * math.pi / math.sqrt(1.5 * STATIC_LOAD_MARGIN ** (1.0 / 3.0)) / self.steps_per_static_period

    @property
    def dt_cap(self) -> float:
        """Largest MD step: the stiffest static contact's period over ``steps_per_static_period``."""
        return self._stiffest_static_period() / self.steps_per_static_period

    @property
    def dt(self) -> float:
        """The fixed MD time step, for the worst-case impact of the fall (:mod:`granstat.engine`)."""
        from . import units

        if self.deposition == "feed":  # released feed_height above the deposit, into a gap of it
            v_impact = math.sqrt(self.feed_speed**2 + 2.0 * units.GRAVITY * (self.feed_height + 2.0))
        else:
            v_impact = math.sqrt(2.0 * units.GRAVITY * self.gas_height)
        return min(self.collision_step(v_impact), self.dt_cap)

    @property
    def fire_dt_max(self) -> float:
        """FIRE's maximum step: 1/6 of the stiffest static contact's period (:attr:`dt_cap`'s).

        FIRE runs without damping, so only the stability of velocity Verlet bounds its step,
        ``dt < T / pi`` for the fastest normal mode of the contact network, which is faster than
        its stiffest single contact: on the paper's system FIRE held at 1/4 of that contact's
        period and blew up at 1/3 (docs/performance.md)."""
        return self._stiffest_static_period() / 6.0

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


_TRUE = ("1", "true", "yes", "on")
_FALSE = ("0", "false", "no", "off")


def parse_override(item: str) -> tuple[str, object]:
    """A ``key=value`` override of a :class:`PackingParams` field, as ``(key, value)`` with the value
    converted to the field's type (booleans: ``1/0``, ``true/false``, ``yes/no``, ``on/off``).

    Raises ``ValueError`` with a one-line message naming the item for an unknown key, an empty or
    unconvertible value; whether the value is allowed is checked when the parameters are made."""
    key, sep, value = item.partition("=")
    key, value = key.strip(), value.strip()
    field = PackingParams.__dataclass_fields__.get(key)
    if not sep or field is None:
        raise ValueError(f"{item!r}: not key=value with a PackingParams key")
    default = field.default
    if not value:
        raise ValueError(f"{item!r}: no value for {key}")
    if isinstance(default, str):
        return key, value
    if isinstance(default, bool):
        if value.lower() in _TRUE:
            return key, True
        if value.lower() in _FALSE:
            return key, False
        raise ValueError(f"{item!r}: {key} is a boolean (1/0, true/false)")
    try:
        number = float(value)
        if isinstance(default, int):
            if not number.is_integer():
                raise ValueError
            return key, int(number)
        return key, number
    except ValueError:
        kind = "an integer" if isinstance(default, int) else "a number"
        raise ValueError(f"{item!r}: {key} is {kind}") from None
