"""Packing engine: molecular dynamics of 2D packings of Hertzian spheres under gravity.

Implements the ensemble generator of Sec. II-A of Snoeijer et al., PRE 70,
011301 (2004): frictionless 3D spheres whose centres move in a vertical
plane, periodic in ``x``, above a rigid frictionless flat wall at ``z = 0``,
deposited from a dilute gas and brought to rest by a dissipative force that
acts only while two particles (or a particle and the wall) overlap.  Units
and conventions are those of :mod:`granstat.units`.

Design
------
* State is a handful of flat ``float64`` arrays (positions, velocities,
  forces); parameters are an immutable, validated :class:`PackingParams`.
* The whole stepping loop -- velocity Verlet, Verlet neighbour list with a
  skin built from a cell list, static checks and FIRE -- is one numba kernel,
  :func:`_run_kernel`, compiled without ``fastmath`` (it made runs
  irreproducible) and single-threaded (one packing per core scales
  perfectly at this N).  Everything is deterministic given the seed.
* Forces (per contact, with ``n`` the unit vector from ``i`` to ``j`` and
  ``delta = r_i + r_j - |x_j - x_i|``)::

      F_n = k_n (delta^{3/2} + A delta^{1/2} d(delta)/dt),   F_n >= 0

  a Hertz-consistent viscoelastic law (Kuwabara & Kono 1987; Brilliantov
  et al. 1996) whose damping is proportional to the contact stiffness, so
  the damping-to-stiffness ratio is the same at every overlap.  ``A`` is set
  by ``damping_ratio``: the damping ratio of a mean particle resting on the
  wall, ``A = 3 zeta / omega_ref``, with ``omega_ref = sqrt(1.5 / deformation)``
  the small-oscillation frequency of that contact.  The total normal force is
  clipped at zero (never attractive).  The damping uses the half-step
  velocities of velocity Verlet.
* Time step: ``dt = t_c / steps_per_collision`` where ``t_c`` is the Hertz
  collision time (:func:`granstat.units.hertz_collision_time`) of two
  ``r_min`` grains meeting at the largest free-fall speed of the gas,
  ``sqrt(2 g H_gas)`` -- the stiffest contacts of the run (impacts reach
  ~9 % overlap at the paper's softness).  It is capped at 1/20 of the
  oscillation period of the stiffest *static* contact, two ``r_min`` grains at
  the bottom carrying ``4 N <m> g / width`` (about 2-4 % overlap at the
  paper's softness).  FIRE's maximum step is 1/10 of that period: the explicit
  damping term, not only the Hertz period, limits the step.
* Protocols: ``md`` is the paper's, damped MD until static.  ``fire`` runs the
  same MD until the deposit has settled (kinetic energy per particle below
  ``settle_ke``, held over ``hold_checks`` checks) and then relaxes with FIRE
  (Bitzek et al., PRL 97, 170201 (2006)) on the same forces; plain MD spends
  most of its steps damping slow collective modes that FIRE removes in a few
  thousand steps.  FIRE follows FIRE 2.0 (Guenole et al., Comput. Mater. Sci.
  175, 109584 (2020)) where it matters: it minimises the conservative energy
  (elastic + gravity; the viscous term would make F.v < 0 by itself), and on
  F.v <= 0 it steps back half a step, stops, and halves dt but never below
  ``fire_dt_min_fraction * dt`` -- without that floor dt collapsed to zero and
  froze a few packings in 2200 with unbalanced forces.
* Static criterion, checked every ``check_every`` steps and required at
  ``hold_checks`` consecutive checks (a single check can land on the turning
  point of a slow oscillation): kinetic energy per particle below ``ke_tol``
  (in m g d) and ``max_i |sum_j F_ij + m_i g| / (m_i g)`` below ``force_tol``,
  evaluated with the elastic forces only.  A run that does not get there
  within ``max_steps``, or blows up, raises :class:`PackingError`; nothing is
  ever returned as static that is not.
* The net ``x`` momentum is conserved (periodic ``x``, frictionless floor), so
  the initial centre-of-mass ``x`` velocity is removed: a drift never dies.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from dataclasses import dataclass, field

import numba
import numpy as np

from . import units

PROTOCOLS = ("md", "fire")

class Status(enum.IntEnum):
    """Exit codes of the stepping kernel :func:`_run_kernel`."""

    STATIC = 0
    """The static criterion held at ``hold_checks`` consecutive checks."""
    STEP_CAP = 1
    """``max_steps`` reached first."""
    NAN = 2
    """Blew up: NaN in the state."""
    LEFT_BOX = 3
    """Blew up: a particle fell through the floor or flew above the ceiling."""
    NB_OVERFLOW = 4
    """The Verlet list outgrew its buffers; called again with larger ones, the kernel resumes exactly."""


_GRAVITY = units.GRAVITY  # a compile-time constant of the kernels (numba freezes globals)

# the kernel's compile-time constants
_STATIC, _STEP_CAP, _NAN, _LEFT_BOX, _NB_OVERFLOW = (int(v) for v in Status)
# Phases: MD deposition, FIRE relaxation.
_PHASE_MD, _PHASE_FIRE = 0, 1


class PackingError(RuntimeError):
    """A packing did not reach the static criterion, or the run blew up."""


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
    steps_per_collision: float = 20.0
    """Time steps per Hertz collision time of the stiffest impact."""
    skin: float = 0.3
    """Verlet-list skin."""
    gas_spacing: float = 1.25
    """Lattice spacing of the initial gas, in units of ``2 r_max``."""
    gas_speed: float = 0.5
    """Standard deviation of each initial velocity component."""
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
    """Step cap; a run that is not static by then raises :class:`PackingError`."""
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
        if not self.r_min > 0:
            bad("r_min", f"must be > 0, got {self.r_min!r}")
        if not self.r_max >= self.r_min:
            bad("r_min", f"r_min={self.r_min} exceeds r_max={self.r_max}")
        if self.protocol not in PROTOCOLS:
            bad("protocol", f"unknown protocol {self.protocol!r}; choose one of {PROTOCOLS}")
        if not self.deformation > 0 or self.deformation > 0.05:
            bad("deformation", f"must be in (0, 0.05], got {self.deformation!r}")
        if not self.skin > 0:
            bad("skin", f"must be > 0, got {self.skin!r}")
        min_width = 3.0 * (2.0 * self.r_max + self.skin)
        if not self.width >= min_width:
            bad("width", f"must be at least 3 cells = {min_width:.3g} for r_max={self.r_max}, got {self.width!r}")
        if not self.gas_spacing >= 1.0:
            bad("gas_spacing", f"must be >= 1 (no initial overlaps), got {self.gas_spacing!r}")
        for key in ("damping_ratio", "gas_speed"):
            if not getattr(self, key) >= 0:
                bad(key, f"must be >= 0, got {getattr(self, key)!r}")
        for key in ("ke_tol", "force_tol", "settle_ke", "steps_per_collision"):
            if not getattr(self, key) > 0:
                bad(key, f"must be > 0, got {getattr(self, key)!r}")
        for key in ("hold_checks", "check_every", "max_steps", "fire_n_min"):
            if int(getattr(self, key)) < 1:
                bad(key, f"must be >= 1, got {getattr(self, key)!r}")

    # Derived quantities -------------------------------------------------
    @property
    def e_star(self) -> float:
        """Contact modulus ``E*`` (:func:`granstat.units.effective_modulus`)."""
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
        m_min = float(units.mass_of_radius(self.r_min))
        r_eff = self.r_min / 2.0
        f_static = 4.0 * self.n / self.width  # ~4x the mean weight on a bottom grain
        delta = (f_static / units.hertz_prefactor(self.e_star, r_eff)) ** (2.0 / 3.0)
        return units.hertz_period(m_min / 2.0, r_eff, self.e_star, delta)

    @property
    def dt(self) -> float:
        """MD time step (see the module docstring)."""
        m_min = float(units.mass_of_radius(self.r_min))
        v_impact = math.sqrt(2.0 * units.GRAVITY * self.gas_height)
        t_c = units.hertz_collision_time(m_min / 2.0, self.r_min / 2.0, self.e_star, v_impact)
        return min(t_c / self.steps_per_collision, self._stiffest_static_period() / 20.0)

    @property
    def fire_dt_max(self) -> float:
        """FIRE's maximum step: 1/10 of the stiffest static contact's period."""
        return self._stiffest_static_period() / 10.0

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


@dataclass(frozen=True)
class Packing:
    """A static packing and its contact forces (the ``granstat.packings`` record;
    units of :mod:`granstat.units`, format in ``docs/packing-format.md``).

    ``contact_force[k]`` is the force exerted ON ``contact_pairs[k, 0]``
    BY ``contact_pairs[k, 1]``; ``wall_force[k]`` is the upward force of the
    wall on ``wall_particles[k]``; ``width`` is the period of the box in ``x``.
    ``attrs`` is optional provenance (engine, seed, protocol, steps, softness,
    residual, ...): what the packing *is* never depends on it.
    """

    position: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    contact_pairs: np.ndarray
    contact_force: np.ndarray
    wall_particles: np.ndarray
    wall_force: np.ndarray
    width: float
    attrs: dict = field(default_factory=dict)
    wall_force_x: np.ndarray | None = None
    """Horizontal (friction) force of the wall on ``wall_particles``; ``None``
    for a frictionless floor, granstat's and the paper's."""

    @property
    def n(self) -> int:
        return int(self.radius.shape[0])


# ----------------------------------------------------------------------------
# numba kernels
# ----------------------------------------------------------------------------

@numba.njit(cache=True)
def _build_neighbors(x, z, r, width, skin, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, e_star, x_ref, z_ref):
    """Half Verlet list (j > i) from a cell list; periodic in x.

    Wraps ``x`` into [0, width) first.  The lateral image shift of each pair is
    stored, so the list stays valid while particles move less than skin/2.
    Returns the number of pairs, or -1 if ``nb_j`` is too small.

    The cells are a counting sort: the members of each cell lie contiguously
    in *descending* index order, so the scan for partners ``j > i`` in a cell
    stops at the first ``j <= i``.  The pairs of each ``i`` come in a fixed
    order (cell offsets dz, dx = -1, 0, 1, then descending ``j``), which fixes
    the summation order of the forces and so the trajectory, bit for bit.
    """
    n = x.shape[0]
    r_max = 0.0
    z_lo = 1e300
    z_hi = -1e300
    for i in range(n):
        xi = x[i]
        # one period at most since the last rebuild; the branches give the same bits as %
        if xi < 0.0 and xi >= -width:
            xi += width
        elif xi >= width and xi < 2.0 * width:
            xi -= width
        elif not (0.0 <= xi < width):
            xi = xi % width
        x[i] = xi
        x_ref[i] = xi
        z_ref[i] = z[i]
        if r[i] > r_max:
            r_max = r[i]
        if z[i] < z_lo:
            z_lo = z[i]
        if z[i] > z_hi:
            z_hi = z[i]
    cell = 2.0 * r_max + skin
    ncx = int(width // cell)
    cw = width / ncx
    ncz = int((z_hi - z_lo) // cell) + 1
    ncell = ncx * ncz
    cell_start = np.zeros(ncell + 1, dtype=np.int64)
    members = np.empty(n, dtype=np.int64)
    cx = np.empty(n, dtype=np.int64)
    cz = np.empty(n, dtype=np.int64)
    for i in range(n):
        ix = int(x[i] / cw)
        if ix >= ncx:
            ix = ncx - 1
        iz = int((z[i] - z_lo) / cell)
        if iz >= ncz:
            iz = ncz - 1
        cx[i] = ix
        cz[i] = iz
        cell_start[iz * ncx + ix + 1] += 1
    for c in range(ncell):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for i in range(n - 1, -1, -1):
        c = cz[i] * ncx + cx[i]
        members[fill[c]] = i
        fill[c] += 1
    cap = nb_j.shape[0]
    k = 0
    for i in range(n):
        nb_start[i] = k
        xi = x[i]
        zi = z[i]
        ri = r[i]
        for dzc in range(-1, 2):
            jz = cz[i] + dzc
            if jz < 0 or jz >= ncz:
                continue
            for dxc in range(-1, 2):
                jx = cx[i] + dxc
                shift = 0.0
                if jx < 0:
                    jx += ncx
                    shift = -width
                elif jx >= ncx:
                    jx -= ncx
                    shift = width
                c = jz * ncx + jx
                for a in range(cell_start[c], cell_start[c + 1]):
                    j = members[a]
                    if j <= i:
                        break
                    dx = x[j] + shift - xi
                    dz = z[j] - zi
                    rc = ri + r[j] + skin
                    if dx * dx + dz * dz < rc * rc:
                        if k >= cap:
                            return -1
                        nb_j[k] = j
                        nb_shift[k] = shift
                        nb_sumr[k] = ri + r[j]
                        nb_kn[k] = (4.0 / 3.0) * e_star * math.sqrt(ri * r[j] / (ri + r[j]))
                        k += 1
    nb_start[n] = k
    return k


@numba.njit(cache=True)
def _forces(x, z, vx, vz, r, m, kn_wall, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, a_damp, fx, fz):
    """Total force (contacts, wall, gravity) on every particle.

    With ``a_damp = 0`` this is the elastic force plus gravity, the quantity
    whose balance defines a static packing.
    """
    n = x.shape[0]
    for i in range(n):
        fx[i] = 0.0
        fz[i] = 0.0
    for i in range(n):
        xi = x[i]
        zi = z[i]
        vxi = vx[i]
        vzi = vz[i]
        fxi = 0.0
        fzi = -m[i] * _GRAVITY
        for k in range(nb_start[i], nb_start[i + 1]):
            j = nb_j[k]
            dx = x[j] + nb_shift[k] - xi
            dz = z[j] - zi
            d2 = dx * dx + dz * dz
            s = nb_sumr[k]
            if d2 < s * s:
                d = math.sqrt(d2)
                delta = s - d
                nx = dx / d
                nz = dz / d
                # rate of overlap growth: d(delta)/dt = -(v_j - v_i) . n
                vn = (vx[j] - vxi) * nx + (vz[j] - vzi) * nz
                fn = nb_kn[k] * math.sqrt(delta) * (delta - a_damp * vn)
                if fn > 0.0:
                    fxi -= fn * nx
                    fzi -= fn * nz
                    fx[j] += fn * nx
                    fz[j] += fn * nz
        delta = r[i] - zi
        if delta > 0.0:
            fn = kn_wall[i] * math.sqrt(delta) * (delta - a_damp * vzi)
            if fn > 0.0:
                fzi += fn
        fx[i] += fxi
        fz[i] += fzi


@numba.njit(cache=True)
def _static_measures(x, z, vx, vz, r, m, kn_wall, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, fx_el, fz_el):
    """(kinetic energy per particle, max_i |F_el,i + m_i g| / (m_i g))."""
    n = x.shape[0]
    _forces(x, z, vx, vz, r, m, kn_wall, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, 0.0, fx_el, fz_el)
    ke = 0.0
    res = 0.0
    for i in range(n):
        ke += 0.5 * m[i] * (vx[i] * vx[i] + vz[i] * vz[i])
        ri = math.sqrt(fx_el[i] * fx_el[i] + fz_el[i] * fz_el[i]) / m[i]
        if ri > res:
            res = ri
    return ke / n, res


@numba.njit(cache=True)
def _run_kernel(x, z, vx, vz, r, m, kn_wall, e_star, width, skin, a_damp, dt_md, dt_max,
                protocol_fire, settle_ke, ke_tol, force_tol, hold_checks, check_every, max_steps,
                z_ceiling, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, fstate, istate, fire_par):
    """Advance the packing until static, the step cap, or a blow-up.

    The integrator state lives in ``fstate`` = [dt, alpha, ke, res] and
    ``istate`` = [steps, phase, hold, n_positive, rebuilds, fire_start,
    mid_step].  Returns a :class:`Status` code.  A neighbour-list overflow
    returns after the drift of a step with ``mid_step = 1`` and every other
    piece of state saved; called again with larger neighbour buffers, the
    kernel rebuilds the list and finishes that step, so an overflow changes
    nothing (tested).
    """
    n = x.shape[0]
    fx = np.zeros(n)
    fz = np.zeros(n)
    fxe = np.zeros(n)
    fze = np.zeros(n)
    x_ref = np.empty(n)
    z_ref = np.empty(n)
    inv_m = 1.0 / m
    alpha0, f_inc, f_dec, f_alpha, n_min = fire_par[0], fire_par[1], fire_par[2], fire_par[3], int(fire_par[4])
    dt_min = fire_par[5]
    half_skin2 = 0.25 * skin * skin
    if _build_neighbors(x, z, r, width, skin, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, e_star, x_ref, z_ref) < 0:
        return _NB_OVERFLOW
    istate[4] += 1
    mid_step = istate[6] == 1
    istate[6] = 0
    if not mid_step:
        _forces(x, z, vx, vz, r, m, kn_wall, nb_start, nb_j, nb_shift, nb_sumr, nb_kn,
                a_damp if istate[1] == _PHASE_MD else 0.0, fx, fz)
    dt = fstate[0]
    alpha = fstate[1]
    while istate[0] < max_steps:
        if mid_step:  # resuming after an overflow: the half kick and drift of this step are done
            mid_step = False
        else:
            # --- velocity Verlet: half kick, drift ---
            need = False
            for i in range(n):
                vx[i] += 0.5 * dt * fx[i] * inv_m[i]
                vz[i] += 0.5 * dt * fz[i] * inv_m[i]
                x[i] += dt * vx[i]
                z[i] += dt * vz[i]
                ddx = x[i] - x_ref[i]
                ddz = z[i] - z_ref[i]
                if ddx * ddx + ddz * ddz > half_skin2:
                    need = True
            if need:
                for i in range(n):
                    if not (z[i] == z[i]) or not (x[i] == x[i]):
                        fstate[0] = dt
                        return _NAN
                    if z[i] < -r[i] or z[i] > z_ceiling:
                        fstate[0] = dt
                        return _LEFT_BOX
                if _build_neighbors(x, z, r, width, skin, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, e_star,
                                    x_ref, z_ref) < 0:
                    fstate[0] = dt
                    fstate[1] = alpha
                    istate[6] = 1
                    return _NB_OVERFLOW
                istate[4] += 1
        # FIRE minimises the conservative energy: no viscous term in that phase
        a_eff = a_damp if istate[1] == _PHASE_MD else 0.0
        _forces(x, z, vx, vz, r, m, kn_wall, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, a_eff, fx, fz)
        for i in range(n):
            vx[i] += 0.5 * dt * fx[i] * inv_m[i]
            vz[i] += 0.5 * dt * fz[i] * inv_m[i]
        istate[0] += 1
        # --- FIRE velocity mixing ---
        if istate[1] == _PHASE_FIRE:
            p = 0.0
            vv = 0.0
            ff = 0.0
            for i in range(n):
                p += fx[i] * vx[i] + fz[i] * vz[i]
                vv += vx[i] * vx[i] + vz[i] * vz[i]
                ff += fx[i] * fx[i] + fz[i] * fz[i]
            if p > 0.0:
                scale = alpha * math.sqrt(vv / ff) if ff > 0.0 else 0.0
                for i in range(n):
                    vx[i] = (1.0 - alpha) * vx[i] + scale * fx[i]
                    vz[i] = (1.0 - alpha) * vz[i] + scale * fz[i]
                istate[3] += 1
                if istate[3] > n_min:
                    dt = min(dt * f_inc, dt_max)
                    alpha *= f_alpha
            else:
                # uphill: step back half a step, stop, shrink dt but not below dt_min (FIRE 2.0)
                istate[3] = 0
                for i in range(n):
                    x[i] -= 0.5 * dt * vx[i]
                    z[i] -= 0.5 * dt * vz[i]
                    vx[i] = 0.0
                    vz[i] = 0.0
                dt = max(dt * f_dec, dt_min)
                alpha = alpha0
        # --- checks ---
        if istate[0] % check_every == 0:
            for i in range(n):
                if not (z[i] == z[i]) or not (x[i] == x[i]) or not (vz[i] == vz[i]):
                    fstate[0] = dt
                    return _NAN
                if z[i] < -r[i] or z[i] > z_ceiling:
                    fstate[0] = dt
                    return _LEFT_BOX
            ke, res = _static_measures(x, z, vx, vz, r, m, kn_wall, nb_start, nb_j, nb_shift, nb_sumr, nb_kn, fxe, fze)
            fstate[2] = ke
            fstate[3] = res
            if istate[1] == _PHASE_MD and protocol_fire:
                if ke < settle_ke:
                    istate[2] += 1
                else:
                    istate[2] = 0
                if istate[2] >= hold_checks:
                    istate[1] = _PHASE_FIRE
                    istate[2] = 0
                    istate[3] = 0
                    istate[5] = istate[0]
                    alpha = alpha0
                    dt = dt_md
            else:
                if ke < ke_tol and res < force_tol:
                    istate[2] += 1
                else:
                    istate[2] = 0
                if istate[2] >= hold_checks:
                    fstate[0] = dt
                    fstate[1] = alpha
                    return _STATIC
    fstate[0] = dt
    fstate[1] = alpha
    return _STEP_CAP


@numba.njit(cache=True)
def _contacts(x, z, r, e_star, width):
    """All overlapping pairs (i < j) with the elastic force on i by j, and the
    wall contacts with the wall's upward force.  Brute force over a cell-free
    O(N^2/2) loop is avoided by sorting on z."""
    n = x.shape[0]
    order = np.argsort(z)
    r_max = r.max()
    pairs_i = []
    pairs_j = []
    fxs = []
    fzs = []
    for a in range(n):
        i = order[a]
        for b in range(a + 1, n):
            j = order[b]
            if z[j] - z[i] > 2.0 * r_max:
                break
            dx = x[j] - x[i]
            dx -= width * round(dx / width)
            dz = z[j] - z[i]
            s = r[i] + r[j]
            d2 = dx * dx + dz * dz
            if d2 < s * s:
                d = math.sqrt(d2)
                delta = s - d
                fn = (4.0 / 3.0) * e_star * math.sqrt(r[i] * r[j] / s) * delta * math.sqrt(delta)
                lo, hi, sign = (i, j, 1.0) if i < j else (j, i, -1.0)
                # force on i by j is -fn * n_ij, with n_ij from i to j
                pairs_i.append(lo)
                pairs_j.append(hi)
                fxs.append(-sign * fn * dx / d)
                fzs.append(-sign * fn * dz / d)
    m_pairs = len(pairs_i)
    cp = np.empty((m_pairs, 2), dtype=np.int32)
    cf = np.empty((m_pairs, 2), dtype=np.float64)
    for k in range(m_pairs):
        cp[k, 0] = pairs_i[k]
        cp[k, 1] = pairs_j[k]
        cf[k, 0] = fxs[k]
        cf[k, 1] = fzs[k]
    return cp, cf


# ----------------------------------------------------------------------------
# Python driver
# ----------------------------------------------------------------------------

def initial_gas(params: PackingParams, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random, non-overlapping dilute gas: radii uniform in [r_min, r_max],
    centres on a jittered square lattice of spacing ``gas_spacing * 2 r_max``
    (random lattice-site order), Gaussian velocities of std ``gas_speed``
    with the centre-of-mass x velocity removed.  Returns (pos, vel, radius)."""
    n = params.n
    radius = rng.uniform(params.r_min, params.r_max, size=n)
    a = 2.0 * params.r_max * params.gas_spacing
    cols = params.gas_columns
    rows = -(-n // cols)
    site = rng.permutation(rows * cols)[:n]
    site.sort()  # fill from the bottom: the lowest rows are complete
    col = site % cols
    row = site // cols
    ax = params.width / cols
    jitter_x = (ax - 2.0 * radius) / 2.0
    jitter_z = (a - 2.0 * radius) / 2.0
    x = (col + 0.5) * ax + rng.uniform(-1.0, 1.0, size=n) * jitter_x
    z = params.r_max + 0.5 * (a - 2.0 * params.r_max) + row * a + rng.uniform(-1.0, 1.0, size=n) * jitter_z
    vel = rng.normal(0.0, params.gas_speed, size=(n, 2))
    mass = units.mass_of_radius(radius)
    vel[:, 0] -= np.sum(mass * vel[:, 0]) / np.sum(mass)
    return np.column_stack([x % params.width, z]), vel, radius


_STATUS_TEXT = {
    Status.STEP_CAP: "did not reach the static criterion within max_steps",
    Status.NAN: "blew up (NaN in the state)",
    Status.LEFT_BOX: "blew up (a particle left the box)",
}


def make_packing(params: PackingParams, seed: int, *, label: str = "", neighbor_capacity: int | None = None) -> Packing:
    """Generate one static packing from a seeded dilute gas (Sec. II-A).

    Raises :class:`PackingError` (naming ``label``, the seed and the residual)
    if the static criterion is not reached.  ``neighbor_capacity`` is the
    initial size of the Verlet-list buffers (default ``16 N``); they double
    whenever the list overflows, which does not change the packing.
    """
    rng = np.random.default_rng(seed)
    pos, vel, radius = initial_gas(params, rng)
    x, z, vx, vz, radius, mass, kn_wall = _state_arrays(pos, vel, radius, params)
    e_star = params.e_star
    n = params.n
    cap = 16 * n if neighbor_capacity is None else max(int(neighbor_capacity), 1)
    fstate = np.array([params.dt, params.fire_alpha0, np.inf, np.inf])
    istate = np.zeros(7, dtype=np.int64)
    fire_par = np.array([params.fire_alpha0, params.fire_f_inc, params.fire_f_dec, params.fire_f_alpha,
                         float(params.fire_n_min), params.fire_dt_min_fraction * params.dt])
    z_ceiling = 2.0 * params.gas_height + 50.0
    while True:
        nb_start, nb_j, nb_shift, nb_sumr, nb_kn = _neighbor_buffers(n, cap)
        status = _run_kernel(x, z, vx, vz, radius, mass, kn_wall, e_star, params.width, params.skin,
                             params.damping_time, params.dt, params.fire_dt_max, params.protocol == "fire",
                             params.settle_ke, params.ke_tol, params.force_tol, params.hold_checks,
                             params.check_every, params.max_steps, z_ceiling, nb_start, nb_j, nb_shift,
                             nb_sumr, nb_kn, fstate, istate, fire_par)
        status = Status(status)
        if status != Status.NB_OVERFLOW:
            break
        cap *= 2
    steps = int(istate[0])
    ke, res = float(fstate[2]), float(fstate[3])
    if status != Status.STATIC:
        where = f"{label} " if label else ""
        raise PackingError(
            f"packing {where}(seed {seed}) {_STATUS_TEXT[status]} after {steps} steps: "
            f"kinetic energy per particle {ke:.3g} (tol {params.ke_tol:g}), "
            f"max force residual {res:.3g} m g (tol {params.force_tol:g})")
    x %= params.width
    cp, cf = _contacts(x, z, radius, e_star, params.width)
    wall = np.flatnonzero(z < radius).astype(np.int32)
    delta_w = radius[wall] - z[wall]
    wall_force = kn_wall[wall] * delta_w**1.5
    attrs = dict(engine="granstat", seed=int(seed), r_min=params.r_min, r_max=params.r_max,
                 deformation=params.deformation, protocol=params.protocol, dt=params.dt, steps=steps,
                 fire_steps=int(steps - istate[5]) if params.protocol == "fire" else 0,
                 kinetic_energy_per_particle=ke, max_force_residual=res)
    return Packing(position=np.column_stack([x, z]), radius=radius, mass=mass, contact_pairs=cp,
                   contact_force=cf, wall_particles=wall, wall_force=wall_force, width=float(params.width),
                   attrs=attrs)


def net_force_residual(packing: Packing) -> np.ndarray:
    """|sum of stored contact and wall forces + m g| / (m g) per particle:
    the force balance of a static packing, from its stored forces alone."""
    n = packing.n
    f = np.zeros((n, 2))
    f[:, 1] -= packing.mass * units.GRAVITY
    i, j = packing.contact_pairs[:, 0], packing.contact_pairs[:, 1]
    np.add.at(f, i, packing.contact_force)
    np.add.at(f, j, -packing.contact_force)
    np.add.at(f[:, 1], packing.wall_particles, packing.wall_force)
    if packing.wall_force_x is not None:
        np.add.at(f[:, 0], packing.wall_particles, packing.wall_force_x)
    return np.hypot(f[:, 0], f[:, 1]) / (packing.mass * units.GRAVITY)


# ----------------------------------------------------------------------------
# Low-level access for tests and users: forces, fixed-length MD, energy
# ----------------------------------------------------------------------------

def _state_arrays(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: PackingParams):
    """Fresh contiguous (x, z, vx, vz, radius, mass, k_n of the wall) for the kernels."""
    def col(a, k):
        return np.ascontiguousarray(a[:, k], dtype=np.float64).copy()

    radius = np.ascontiguousarray(radius, dtype=np.float64)
    mass = np.asarray(units.mass_of_radius(radius), dtype=np.float64)
    kn_wall = np.asarray(units.hertz_prefactor(params.e_star, radius), dtype=np.float64)
    return col(position, 0), col(position, 1), col(velocity, 0), col(velocity, 1), radius, mass, kn_wall


def _neighbor_buffers(n: int, cap: int):
    """(nb_start, nb_j, nb_shift, nb_sumr, nb_kn) for a Verlet list of at most ``cap`` pairs."""
    return np.zeros(n + 1, np.int64), np.zeros(cap, np.int64), np.zeros(cap), np.zeros(cap), np.zeros(cap)


def compute_forces(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: PackingParams,
                   damping: bool = True) -> np.ndarray:
    """Total force (contacts, wall, gravity) on each particle, shape (N, 2),
    exactly as the MD kernel computes it."""
    x, z, vx, vz, radius, mass, kn_wall = _state_arrays(position, velocity, radius, params)
    s, j, sh, sr, kn = _neighbor_buffers(radius.size, max(64, 32 * radius.size))
    xr, zr = np.empty_like(x), np.empty_like(z)
    if _build_neighbors(x, z, radius, params.width, params.skin, s, j, sh, sr, kn, params.e_star, xr, zr) < 0:
        raise RuntimeError("neighbour list overflow")
    fx, fz = np.zeros_like(x), np.zeros_like(z)
    _forces(x, z, vx, vz, radius, mass, kn_wall, s, j, sh, sr, kn, params.damping_time if damping else 0.0, fx, fz)
    return np.column_stack([fx, fz])


def simulate(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: PackingParams,
             steps: int, dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run ``steps`` steps of the MD kernel (velocity Verlet, the packing's
    forces, damping from ``params``) from the given state; returns the final
    (position, velocity).  Raises :class:`PackingError` if the state blows up."""
    x, z, vx, vz, radius, mass, kn_wall = _state_arrays(position, velocity, radius, params)
    s, j, sh, sr, kn = _neighbor_buffers(radius.size, max(64, 32 * radius.size))
    dt = params.dt if dt is None else float(dt)
    fstate = np.array([dt, 0.0, np.inf, np.inf])
    istate = np.zeros(7, dtype=np.int64)
    fire_par = np.zeros(6)
    status = _run_kernel(x, z, vx, vz, radius, mass, kn_wall, params.e_star, params.width, params.skin,
                         params.damping_time, dt, dt, False, 0.0, -1.0, -1.0, 1, max(1, steps), int(steps),
                         1e12, s, j, sh, sr, kn, fstate, istate, fire_par)
    status = Status(status)
    if status not in (Status.STEP_CAP, Status.STATIC):
        raise PackingError(f"simulation {_STATUS_TEXT.get(status, 'failed')} after {istate[0]} steps")
    return np.column_stack([x, z]), np.column_stack([vx, vz])


def total_energy(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: PackingParams) -> float:
    """Kinetic + gravitational + elastic energy; the elastic energy of a Hertz
    contact is ``(2/5) k_n delta^{5/2}``."""
    mass = units.mass_of_radius(radius)
    ke = 0.5 * np.sum(mass * np.sum(velocity**2, axis=1))
    pe = np.sum(mass * units.GRAVITY * position[:, 1])
    x = position[:, 0] % params.width
    cp, _ = _contacts(x, np.ascontiguousarray(position[:, 1]), np.ascontiguousarray(radius), params.e_star,
                      params.width)
    el = 0.0
    if cp.size:
        i, j = cp[:, 0], cp[:, 1]
        dx = x[j] - x[i]
        dx = units.minimum_image(dx, params.width)
        d = np.hypot(dx, position[j, 1] - position[i, 1])
        delta = radius[i] + radius[j] - d
        el += np.sum(0.4 * units.hertz_prefactor(params.e_star, units.reduced_radius(radius[i], radius[j])) * delta**2.5)
    dw = np.maximum(radius - position[:, 1], 0.0)
    el += np.sum(0.4 * units.hertz_prefactor(params.e_star, radius) * dw**2.5)
    return float(ke + pe + el)
