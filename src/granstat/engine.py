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
  :func:`granstat.kernels.run`, with named settings and a named state
  (:mod:`granstat.kernels`), compiled without ``fastmath`` (it made runs
  irreproducible) and single-threaded (one packing per core scales
  perfectly at this N).  Everything is deterministic given the seed.
  It runs in a worker thread (:func:`run_kernel`), so that Ctrl-C or SIGTERM
  stop it within a few milliseconds instead of when the packing is done.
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
* Time step: ``dt = t_c / steps_per_collision`` (8) where ``t_c`` is the Hertz
  collision time (:func:`granstat.units.hertz_collision_time`) of an impact, capped at
  ``1 / steps_per_static_period`` (13) of the small-oscillation period of the stiffest
  *static* contact.  A collision starts from zero overlap, where the Hertz stiffness is
  singular, and needs more steps than the near-harmonic oscillation of a loaded contact.
  Without ``adaptive_dt`` both are worst cases: two ``r_min`` grains meeting at the free-fall
  speed ``sqrt(2 g H_gas)`` from the top of the gas (impacts reach ~9 % overlap at the paper's
  softness), and two ``r_min`` grains at the bottom carrying ``4 N <m> g / width`` (about 2-4 %
  overlap; :attr:`PackingParams.dt_cap`).  With ``adaptive_dt`` (the default) both follow what
  is happening: ``t_c`` is the shortest collision time, with each pair's own reduced mass and
  radius and relative speed, of the pairs of the Verlet list that can meet before the step is
  next recomputed (every :data:`granstat.kernels.IMPACT_EVERY` steps and at every rebuild; a
  pair outside the list cannot touch before the next rebuild), and of the grains that can reach
  the floor by then; the cap is that of the stiffest contact present, pair or wall, under twice
  its load (:data:`granstat.params.STATIC_LOAD_MARGIN`), measured at every static check (the
  worst-case cap until the first).  The integration error of a collision depends on the pair only
  through the damping time over its collision time, and that of a loaded contact only on its
  steps per period and damping ratio, so both criteria hold for every pair as they were tested
  (:class:`PackingParams`).  The step is ~1.8x the fixed one while a falling gas is young; in
  the feed's deposit, whose impacts come at ~5.4 d per time unit, it is ~1.2x the worst-case
  cap (the paper's deposit: 37.0k instead of 43.6k steps, medians).  FIRE's maximum step is
  1/6 of the worst-case static period (:attr:`PackingParams.fire_dt_max`): FIRE has no damping
  term, and its step is bounded by the stability of the fastest mode of the contact network.
* Deposition (``deposition``): ``fall``, the gas falls from rest all at once, so the deposit is
  hit ever harder as it grows (up to ``sqrt(2 g H_gas)``, and ``H_gas`` grows as the square of
  ``gas_spacing`` at fixed N: a more dilute gas also means harder impacts); ``feed``, the gas is
  carried down rigidly at ``feed_speed`` and each grain is released, with its gas velocity on top,
  once it is ``feed_height`` above the top of the grains at rest on the deposit (or is struck):
  the impact speed stays ``~ sqrt(feed_speed^2 + 2 g feed_height)`` while ``gas_spacing`` sets the
  flux, so the dilute limit is a limit of vanishing flux at fixed impacts.  It costs a deposit
  time ``H_gas / feed_speed``.  The contact statistics of the feed are close to their dilute
  limit at ``gas_spacing`` 3.0 (against 4.0 the crystal and the bottom layer hold; a few bulk
  numbers still move at the paper's precision), those of the fall have none at the bottom
  (README, Preparation): the workflow's paper config uses the feed.  The grains the feed carries
  cost little: their pairs with each other are left out of the Verlet list, and those high above
  everything else are left out of every loop until the next rebuild (the fed gas is indexed from
  the bottom up, so they are a block of indices; :func:`granstat.kernels.run`).
* Verlet list: a pair is listed within ``r_i + r_j`` plus the reaches of the two particles, and
  the list is rebuilt once any particle has moved further than its reach: half of ``skin``, or
  for a particle moving faster than a free fall through one diameter at the rebuild the distance
  it moves in ``kernels.REACH_STEPS`` (40) steps at that speed, up to half of ``fast_skin``.  The
  falling gas then falls up to ``fast_skin / 2`` between rebuilds instead of ``skin / 2``; a
  wider reach lists more pairs but changes no force.  Where most listed pairs
  are still apart (a dilute or falling gas), the forces are summed over a contact list compacted
  from the Verlet list every few steps, which gives the same bits
  (:func:`granstat.kernels.contact_list`).
* Floor: frictionless and flat; ``floor_damping`` adds a viscous tangential
  force ``-k_n delta^{1/2} (floor_damping A) v_x`` to the wall contact, which
  vanishes at rest and so changes no static state.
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

import math

import numpy as np

from . import kernels, units
from .interrupt import run_interruptibly
from .kernels import Status
from .packing import Packing, PackingError, net_force_residual  # noqa: F401 (what the engine makes)
from .params import DEPOSITIONS, GASES, PROTOCOLS, PackingParams  # noqa: F401 (the engine's parameters)


# ----------------------------------------------------------------------------
# Python driver
# ----------------------------------------------------------------------------

def initial_gas(params: PackingParams, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Random, non-overlapping dilute gas (``params.gas``): radii uniform in [r_min, r_max];
    centres on a jittered square lattice of spacing ``gas_spacing * 2 r_max`` (random
    lattice-site order, filled from the bottom), or uniform in the same box, ``r_max <= z <=
    gas_height``, at the same mean density; Gaussian velocities of std ``gas_speed`` with the
    centre-of-mass x velocity removed.  Returns (pos, vel, radius).  For the ``feed`` deposition
    the grains are indexed from the bottom up, the order in which the feed releases them, so
    that the grains still high up are a block of indices the stepping loop can leave out
    (:func:`granstat.kernels.run`)."""
    n = params.n
    radius = rng.uniform(params.r_min, params.r_max, size=n)
    if params.gas == "random":
        x, z = _random_positions(params, radius, rng)
    else:
        x, z = _lattice_positions(params, radius, rng)
    vel = rng.normal(0.0, params.gas_speed, size=(n, 2))
    mass = units.mass_of_radius(radius)
    # math.fsum: exactly rounded, so the same on every CPU (numpy's reductions follow its SIMD width)
    vel[:, 0] -= math.fsum(mass * vel[:, 0]) / math.fsum(mass)
    pos = np.column_stack([x % params.width, z])
    if params.deposition == "feed":
        order = np.argsort(z, kind="stable")
        pos, vel, radius = pos[order], vel[order], radius[order]
    return pos, vel, radius


def initial_feed(params: PackingParams, position: np.ndarray,
                 velocity: np.ndarray) -> tuple[kernels.Feed | None, np.ndarray]:
    """The :class:`granstat.kernels.Feed` of the ``feed`` deposition and the gas's starting
    velocities: every grain carried from its height in ``position``, at ``(0, -feed_speed)``,
    keeping ``velocity`` for its release.  ``(None, velocity)`` for the ``fall`` deposition."""
    if params.deposition != "feed":
        return None, velocity
    feed = kernels.Feed(np.ones(params.n, np.bool_), velocity[:, 0].copy(), velocity[:, 1].copy(),
                        np.ascontiguousarray(position[:, 1], dtype=np.float64).copy())
    return feed, np.column_stack([np.zeros(params.n), np.full(params.n, -params.feed_speed)])


def _lattice_positions(params: PackingParams, radius: np.ndarray, rng: np.random.Generator):
    n = params.n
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
    return x, z


def _random_positions(params: PackingParams, radius: np.ndarray, rng: np.random.Generator):
    """Random sequential placement: each centre uniform in ``[0, width) x [r_max, gas_height]``,
    redrawn while it overlaps one already placed (periodic in x; the gas is dilute, so redraws
    are rare)."""
    width, top, cell = params.width, params.gas_height, 2.0 * params.r_max
    ncx = max(1, int(width // cell))
    cw = width / ncx
    grid: dict[tuple[int, int], list[int]] = {}
    x = np.empty(params.n)
    z = np.empty(params.n)
    for i in range(params.n):
        for _ in range(10_000):
            xi, zi = rng.uniform(0.0, width), rng.uniform(params.r_max, top)
            cx, cz = int(xi // cw) % ncx, int(zi // cell)
            clear = True
            for dx in (-1, 0, 1):
                for dz in (-1, 0, 1):
                    for j in grid.get(((cx + dx) % ncx, cz + dz), ()):
                        sep = units.minimum_image(x[j] - xi, width)
                        if sep * sep + (z[j] - zi) ** 2 < (radius[i] + radius[j]) ** 2:
                            clear = False
            if clear:
                break
        else:
            raise ValueError(f"gas_spacing {params.gas_spacing} too dense for a random gas")
        x[i], z[i] = xi, zi
        grid.setdefault((cx, cz), []).append(i)
    return x, z


_STATUS_TEXT = {
    Status.STEP_CAP: "did not reach the static criterion within max_steps",
    Status.NAN: "blew up (NaN in the state)",
    Status.LEFT_BOX: "blew up (a particle left the box)",
    Status.STOPPED: "was stopped (its state's stop flag set)",
}


def kernel_settings(params: PackingParams, *, dt: float | None = None, max_steps: int | None = None,
                    static_criterion: bool = True) -> kernels.KernelSettings:
    """The :class:`granstat.kernels.KernelSettings` of ``params``.  ``dt`` fixes the MD step
    (no adaptation); ``static_criterion=False`` runs exactly ``max_steps`` steps of MD."""
    fixed = dt is not None
    dt_md = float(dt) if fixed else (params.dt_cap if params.adaptive_dt else params.dt)
    return kernels.KernelSettings(
        width=float(params.width), skin=float(params.skin), fast_skin=float(params.fast_skin), e_star=float(params.e_star),
        damping_time=float(params.damping_time), floor_damping_time=float(params.floor_damping * params.damping_time),
        dt_md=dt_md,
        adaptive_dt=bool(params.adaptive_dt and not fixed), collision_step_unit=params.collision_step_unit,
        static_step_unit=params.static_step_unit,
        feed_speed=float(params.feed_speed), feed_height=float(params.feed_height),
        feed_rigid_margin=float(params.fast_skin), free_fall_frame=params.deposition == "fall",
        relist=params.deposition == "fall",
        fire=params.protocol == "fire" and static_criterion, settle_ke=float(params.settle_ke),
        ke_tol=float(params.ke_tol) if static_criterion else -1.0,
        force_tol=float(params.force_tol) if static_criterion else -1.0,
        hold_checks=int(params.hold_checks) if static_criterion else 1,
        check_every=int(params.check_every) if static_criterion else max(1, int(max_steps or 1)),
        max_steps=int(params.max_steps if max_steps is None else max_steps),
        z_ceiling=2.0 * params.gas_height + 50.0 if static_criterion else 1e12,
        fire_dt_max=float(params.fire_dt_max), fire_dt_min=float(params.fire_dt_min_fraction * params.dt),
        fire_alpha0=float(params.fire_alpha0), fire_f_inc=float(params.fire_f_inc),
        fire_f_dec=float(params.fire_f_dec), fire_f_alpha=float(params.fire_f_alpha),
        fire_n_min=int(params.fire_n_min))


def run_kernel(grains: kernels.Grains, nb: kernels.VerletList, settings: kernels.KernelSettings,
               state: np.ndarray, feed: kernels.Feed) -> Status:
    """:func:`granstat.kernels.run` in a worker thread (:func:`granstat.interrupt.run_interruptibly`),
    so that Ctrl-C or SIGTERM stop it within :data:`granstat.kernels.STOP_EVERY` steps instead of
    when the packing is done (hours for a large one).  The same bits as a call in this thread."""
    return Status(run_interruptibly(lambda: kernels.run(grains, nb, settings, state, feed), state["stop"]))


def _run(grains: kernels.Grains, settings: kernels.KernelSettings, state: np.ndarray, capacity: int,
         feed: kernels.Feed | None = None) -> Status:
    """Run the kernel to the end, doubling the Verlet-list buffers whenever they overflow (which
    does not change the trajectory)."""
    feed = kernels.no_feed(grains.x.size) if feed is None else feed
    while True:
        status = run_kernel(grains, kernels.verlet_buffers(grains.x.size, capacity), settings, state, feed)
        if status != Status.NB_OVERFLOW:
            return status
        capacity *= 2


def make_packing(params: PackingParams, seed: int, *, label: str = "", neighbor_capacity: int | None = None) -> Packing:
    """Generate one static packing from a seeded dilute gas (Sec. II-A).

    Raises :class:`PackingError` (naming ``label``, the seed and the residual)
    if the static criterion is not reached.  ``neighbor_capacity`` is the
    initial size of the Verlet-list buffers (default ``16 N``); they double
    whenever the list overflows, which does not change the packing.
    """
    rng = np.random.default_rng(seed)
    pos, vel, radius = initial_gas(params, rng)
    feed, vel = initial_feed(params, pos, vel)
    g = _grains(pos, vel, radius, params)
    x, z, radius, mass = g.x, g.z, g.radius, g.mass
    settings = kernel_settings(params)
    state = kernels.new_state(settings.dt_md, params.fire_alpha0)
    cap = 16 * params.n if neighbor_capacity is None else max(int(neighbor_capacity), 1)
    status = _run(g, settings, state, cap, feed)
    st = state[0]
    steps = int(st["steps"])
    ke, res = float(st["kinetic_energy"]), float(st["force_residual"])
    if status != Status.STATIC:
        where = f"{label} " if label else ""
        raise PackingError(
            f"packing {where}(seed {seed}) {_STATUS_TEXT[status]} after {steps} steps: "
            f"kinetic energy per particle {ke:.3g} (tol {params.ke_tol:g}), "
            f"max force residual {res:.3g} m g (tol {params.force_tol:g})")
    x %= params.width
    cp, cf = kernels.contacts(x, z, radius, params.e_star, params.width)
    wall = np.flatnonzero(z < radius).astype(np.int32)
    wall_force = units.hertz_force(radius[wall] - z[wall], radius[wall], params.e_star)
    attrs = dict(engine="granstat", seed=int(seed), r_min=params.r_min, r_max=params.r_max,
                 deformation=params.deformation, protocol=params.protocol, dt=settings.dt_md,
                 adaptive_dt=bool(params.adaptive_dt), gas=params.gas, gas_spacing=float(params.gas_spacing),
                 deposition=params.deposition, steps=steps,
                 fall_steps=int(st["fall_end"]),
                 fire_steps=int(steps - st["fire_start"]) if params.protocol == "fire" else 0,
                 kinetic_energy_per_particle=ke, max_force_residual=res)
    if params.deposition == "feed":
        attrs.update(feed_speed=float(params.feed_speed), feed_height=float(params.feed_height))
    return Packing(position=np.column_stack([x, z]), radius=radius, mass=mass, contact_pairs=cp,
                   contact_force=cf, wall_particles=wall, wall_force=wall_force, width=float(params.width),
                   attrs=attrs)


# ----------------------------------------------------------------------------
# Low-level access for tests and users: forces, fixed-length MD, energy
# ----------------------------------------------------------------------------

def _grains(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray,
            params: PackingParams) -> kernels.Grains:
    """Fresh contiguous :class:`granstat.kernels.Grains` for the kernels."""
    def col(a, k):
        return np.ascontiguousarray(a[:, k], dtype=np.float64).copy()

    radius = np.ascontiguousarray(radius, dtype=np.float64)
    mass = np.asarray(units.mass_of_radius(radius), dtype=np.float64)
    kn_wall = np.asarray(units.hertz_prefactor(params.e_star, radius), dtype=np.float64)
    return kernels.Grains(col(position, 0), col(position, 1), col(velocity, 0), col(velocity, 1), radius, mass,
                          kn_wall)


def compute_forces(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: PackingParams,
                   damping: bool = True) -> np.ndarray:
    """Total force (contacts, wall, gravity) on each particle, shape (N, 2),
    exactly as the MD kernel computes it."""
    g = _grains(position, velocity, radius, params)
    nb = kernels.verlet_buffers(radius.size, max(64, 32 * radius.size))
    x_ref, z_ref = np.empty_like(g.x), np.empty_like(g.z)
    if kernels.build_neighbors(g, nb, float(params.width), float(params.skin), float(params.fast_skin), float(params.dt),
                               float(params.e_star), x_ref, z_ref, np.zeros(radius.size, np.bool_), np.inf) < 0:
        raise RuntimeError("neighbour list overflow")
    fx, fz = np.zeros_like(g.x), np.zeros_like(g.z)
    a = params.damping_time if damping else 0.0
    kernels.forces(g, nb, a, a * params.floor_damping, fx, fz)
    return np.column_stack([fx, fz])


def simulate(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: PackingParams,
             steps: int, dt: float | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Run ``steps`` steps of the MD kernel (velocity Verlet, the packing's
    forces, damping from ``params``) from the given state, at the fixed step ``dt``
    (default ``params.dt``); returns the final (position, velocity).  Raises
    :class:`PackingError` if the state blows up."""
    g = _grains(position, velocity, radius, params)
    dt = params.dt if dt is None else float(dt)
    settings = kernel_settings(params, dt=dt, max_steps=int(steps), static_criterion=False)
    state = kernels.new_state(dt, 0.0)
    status = _run(g, settings, state, max(64, 32 * radius.size))
    if status not in (Status.STEP_CAP, Status.STATIC):
        raise PackingError(f"simulation {_STATUS_TEXT.get(status, 'failed')} after {state[0]['steps']} steps")
    return np.column_stack([g.x, g.z]), np.column_stack([g.vx, g.vz])


def total_energy(position: np.ndarray, velocity: np.ndarray, radius: np.ndarray, params: PackingParams) -> float:
    """Kinetic + gravitational + elastic energy; the elastic energy of a Hertz
    contact is ``(2/5) k_n delta^{5/2}``."""
    mass = units.mass_of_radius(radius)
    ke = 0.5 * np.sum(mass * np.sum(velocity**2, axis=1))
    pe = np.sum(mass * units.GRAVITY * position[:, 1])
    x = position[:, 0] % params.width
    cp, _ = kernels.contacts(x, np.ascontiguousarray(position[:, 1]), np.ascontiguousarray(radius),
                             params.e_star, params.width)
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
