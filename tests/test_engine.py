"""Physics of the packing engine (Sec. II-A): Hertz law, conservation laws,
periodicity, static force balance, determinism, parameter validation."""

import math

import numpy as np
import pytest

from granstat import units
from granstat.engine import (PackingError, PackingParams, compute_forces, make_packing, net_force_residual,
                             simulate, total_energy)


def test_effective_modulus_gives_the_stated_deformation():
    for deformation in (1e-3, 1e-4):
        e_star = units.effective_modulus(deformation)
        # a mean particle (r = 0.5, m g = 1) on the wall: R_eff = r
        assert units.hertz_force(deformation, 0.5, e_star) == pytest.approx(1.0, rel=1e-12)


def test_the_kernels_compile_the_contact_geometry_of_units_to_the_same_bits():
    """The kernels' minimum image, Hertz prefactor and reduced radius are
    :mod:`granstat.units`' functions compiled by numba: on scalars they give the bits numpy gives
    on arrays (the analysis' arithmetic), including the ties of the rounding of the image."""
    import numba

    from granstat import kernels

    rng = np.random.default_rng(2)
    width = 24.0
    dx = np.concatenate([rng.uniform(-60, 60, 4000), (np.arange(-5, 6) + 0.5) * width,
                         np.arange(-5, 6) * width, rng.normal(0.0, 1e-9, 50)])
    r_i, r_j = rng.uniform(0.4, 0.6, 2000), rng.uniform(0.4, 0.6, 2000)
    e_star = PackingParams().e_star

    @numba.njit
    def compiled(dx, width, r_i, r_j, e_star):
        image, kn, r_eff = np.empty_like(dx), np.empty_like(r_i), np.empty_like(r_i)
        for k in range(dx.shape[0]):
            image[k] = kernels.minimum_image(dx[k], width)
        for k in range(r_i.shape[0]):
            r_eff[k] = kernels.reduced_radius(r_i[k], r_j[k])
            kn[k] = kernels.hertz_prefactor(e_star, r_eff[k])
        return image, kn, r_eff

    image, kn, r_eff = compiled(dx, width, r_i, r_j, e_star)
    assert np.abs(image).max() <= width / 2
    for got, want in ((image, units.minimum_image(dx, width)), (r_eff, units.reduced_radius(r_i, r_j)),
                      (kn, units.hertz_prefactor(e_star, units.reduced_radius(r_i, r_j)))):
        np.testing.assert_array_equal(got.view(np.int64), want.view(np.int64))


@pytest.mark.parametrize("delta", [1e-4, 3e-3, 2e-2])
def test_pair_force_is_hertz_law(delta):
    params = PackingParams(n=2, width=10.0)
    r = np.array([0.45, 0.55])
    pos = np.array([[3.0, 20.0], [3.0 + r.sum() - delta, 20.0]])
    f = compute_forces(pos, np.zeros((2, 2)), r, params)
    expected = units.hertz_force(delta, units.reduced_radius(r[0], r[1]), params.e_star)
    mass = units.mass_of_radius(r)
    # horizontal: equal and opposite Hertz forces; vertical: gravity only
    assert f[0, 0] == pytest.approx(-expected, rel=1e-12)
    assert f[1, 0] == pytest.approx(expected, rel=1e-12)
    np.testing.assert_allclose(f[:, 1], -mass, rtol=1e-12)


def test_damping_acts_only_while_overlapping_and_never_attracts():
    params = PackingParams(n=2, width=10.0, damping_ratio=0.5)
    r = np.array([0.5, 0.5])
    apart = np.array([[3.0, 20.0], [4.01, 20.0]])
    v = np.array([[1.0, 0.0], [-1.0, 0.0]])  # approaching fast
    assert np.allclose(compute_forces(apart, v, r, params)[:, 0], 0.0)
    touching = np.array([[3.0, 20.0], [4.0 - 1e-6, 20.0]])
    separating = -v * 100.0  # large separation speed: damping would make F < 0
    f = compute_forces(touching, separating, r, params)
    assert np.allclose(f[:, 0], 0.0)  # clipped at zero, not attractive


def test_particle_resting_on_the_wall_deforms_by_deformation():
    for deformation in (1e-3, 1e-4):
        params = PackingParams(n=1, width=6.0, r_min=0.5, r_max=0.5, deformation=deformation)
        pk = make_packing(params, seed=1)
        delta = 0.5 - pk.position[0, 1]
        assert delta == pytest.approx(deformation, rel=1e-4)
        assert pk.wall_force[0] == pytest.approx(1.0, rel=1e-4)


def _collision(dt: float):
    params = PackingParams(n=2, width=20.0, damping_ratio=0.0)
    r = np.array([0.45, 0.55])
    pos = np.array([[5.0, 50.0], [6.2, 50.0]])
    vel = np.array([[1.0, 0.0], [-1.0, 0.0]])
    e0 = total_energy(pos, vel, r, params)
    steps = int(round(0.6 / dt))
    energies = []
    p, v = pos, vel
    chunk = max(1, steps // 60)
    for _ in range(60):
        p, v = simulate(p, v, r, params, chunk, dt=dt)
        energies.append(total_energy(p, v, r, params))
    return e0, np.array(energies), v


def test_undamped_collision_conserves_energy_and_error_scales_as_dt_squared():
    dt = 2e-4
    e0, e1, v1 = _collision(dt)
    _, e2, _ = _collision(dt / 2)
    err1 = np.max(np.abs(e1 - e0)) / abs(e0)
    err2 = np.max(np.abs(e2 - e0)) / abs(e0)
    assert err1 < 1e-6  # stated tolerance: relative energy error below 1e-6 at dt = 2e-4
    # velocity Verlet: halving dt divides the energy error by ~4
    assert 3.0 < err1 / err2 < 5.0
    # elastic head-on collision: the particles bounce back
    assert v1[0, 0] < 0 < v1[1, 0]


def _restitution(r_a: float, r_b: float, v: float, steps_per_collision: float) -> float:
    """Restitution coefficient of a damped head-on collision at relative speed ``v`` (gravity acts
    on both grains alike), at the adaptive MD step of this impact, ``steps_per_collision`` steps
    per the pair's own collision time."""
    params = PackingParams(n=2, width=20.0, steps_per_collision=steps_per_collision)
    r = np.array([r_a, r_b])
    m = units.mass_of_radius(r)
    m_eff, r_eff = float(m[0] * m[1] / m.sum()), r_a * r_b / (r_a + r_b)
    t_c = units.hertz_collision_time(m_eff, r_eff, params.e_star, v)
    dt = params.collision_step_unit * (m_eff**2 / (r_eff * v)) ** 0.2  # the engine's step at this impact
    assert dt == pytest.approx(t_c / steps_per_collision, rel=1e-12)
    gap = 2e-3
    pos = np.array([[5.0, 100.0], [5.0 + r_a + r_b + gap, 100.0]])
    vel = np.array([[m[1] * v / m.sum(), 0.0], [-m[0] * v / m.sum(), 0.0]])  # centre of mass at rest
    _, v_out = simulate(pos, vel, r, params, int(np.ceil((gap / v + 3.0 * t_c) / dt)), dt=dt)
    return float((v_out[1, 0] - v_out[0, 0]) / v)


@pytest.mark.parametrize("r_a, r_b, v", [(0.4, 0.4, 5.4), (0.4, 0.4, 37.0), (0.6, 0.6, 1.0), (0.4, 0.6, 20.0),
                                        (0.6, 0.6, 0.3), (0.5, 0.5, 5.4)])
def test_a_collision_at_the_default_step_restitutes_within_7_5_percent_of_its_converged_value(r_a, r_b, v):
    """The default ``steps_per_collision`` resolves a damped Hertz collision: its restitution
    coefficient lies within 7.5 % of the ``dt -> 0`` limit, which a step 40x finer gives to 0.5 %.
    The pairs span the damping time over the collision time, ``A / t_c``, from the shortest
    collision (two small grains at the fall's fastest impact) to the longest (two large ones
    meeting slowly), at 8 steps of each one's own collision time."""
    converged = _restitution(r_a, r_b, v, 520.0)
    assert abs(_restitution(r_a, r_b, v, 2080.0) / converged - 1) < 5e-3
    assert 0.1 < converged < 0.5  # damping_ratio 0.2: a strongly inelastic collision
    assert abs(_restitution(r_a, r_b, v, PackingParams().steps_per_collision) / converged - 1) < 0.075
    if r_a == r_b == PackingParams().r_min:  # the pair that sets the step: a coarse one fails it
        assert abs(_restitution(r_a, r_b, v, 5.0) / converged - 1) > 0.075


def _loaded_oscillation(damping_ratio: float, steps_per_period: float, steps: tuple[int, ...],
                        refine: int = 1) -> np.ndarray:
    """A mean grain resting on the wall (the contact that defines ``damping_ratio``), released 30 %
    deeper than its equilibrium overlap: its overlap less the equilibrium one, in units of that
    initial excess, after each of ``steps`` MD steps of ``1 / steps_per_period`` of its
    small-oscillation period, each step integrated as ``refine`` steps."""
    params = PackingParams(n=1, width=20.0, damping_ratio=damping_ratio)
    r = 0.5
    m = float(units.mass_of_radius(r))
    delta_eq = (m * units.GRAVITY / units.hertz_prefactor(params.e_star, r)) ** (2.0 / 3.0)
    dt = units.hertz_period(m, r, params.e_star, delta_eq) / steps_per_period / refine
    out = []
    for k in steps:
        pos, _ = simulate(np.array([[5.0, r - 1.3 * delta_eq]]), np.zeros((1, 2)), np.array([r]), params,
                          k * refine, dt=dt)
        out.append((r - pos[0, 1] - delta_eq) / (0.3 * delta_eq))
    return np.array(out)


def test_a_loaded_contact_oscillates_and_relaxes_at_the_step_cap_as_at_dt_to_zero():
    """The MD step's cap, ``1 / steps_per_static_period`` of the stiffest static contact's period,
    integrates the damped oscillation of a loaded contact: at that many steps per period its overlap
    after half a period and a period lies within 3 % of the initial excess of its ``dt -> 0`` value
    (80 times finer steps), both at the damping ratio of the reference contact (0.2) and at that of
    the stiffest static contact (the damping is proportional to the stiffness, ``zeta ~ omega``:
    ~0.8 at the paper's softness), which 6 steps per period cannot integrate."""
    params = PackingParams()
    omega_ref = math.sqrt(1.5 / params.deformation)
    zeta_stiffest = params.damping_ratio * (2.0 * math.pi / params._stiffest_static_period()) / omega_ref
    assert 0.5 < zeta_stiffest < 1.0
    per_period = params.steps_per_static_period
    steps = (int(per_period // 2), int(per_period))
    for zeta in (params.damping_ratio, zeta_stiffest):
        converged = _loaded_oscillation(zeta, per_period, steps, refine=80)
        assert abs(converged[0]) > 0.1  # it is still moving
        assert np.all(np.abs(_loaded_oscillation(zeta, per_period, steps) - converged) < 0.03)
    coarse = _loaded_oscillation(zeta_stiffest, 6.0, (3, 6))
    assert not np.all(np.abs(coarse - _loaded_oscillation(zeta_stiffest, 6.0, (3, 6), refine=80)) < 0.03)


def test_pair_across_the_periodic_boundary_feels_the_same_force():
    params = PackingParams(n=2, width=8.0)
    r = np.array([0.5, 0.42])
    delta = 5e-3
    d = r.sum() - delta
    inside = np.array([[3.0, 10.0], [3.0 + 0.6 * d, 10.0 + 0.8 * d]])
    across = np.array([[params.width - 0.1, 10.0], [(params.width - 0.1 + 0.6 * d) % params.width, 10.0 + 0.8 * d]])
    f_in = compute_forces(inside, np.zeros((2, 2)), r, params)
    f_across = compute_forces(across, np.zeros((2, 2)), r, params)
    np.testing.assert_allclose(f_across, f_in, rtol=1e-12, atol=1e-12)
    assert abs(f_in[1, 0]) > 1.0  # the contact is really there


def test_x_momentum_is_conserved():
    params = PackingParams(n=60, width=8.0)
    rng = np.random.default_rng(3)
    from granstat.engine import initial_gas

    pos, vel, r = initial_gas(params, rng)
    vel[:, 0] += 0.3  # a drift: periodic x and a frictionless floor never remove it
    m = units.mass_of_radius(r)
    p0 = np.sum(m * vel[:, 0])
    _, v = simulate(pos, vel, r, params, 20000)
    assert np.sum(m * v[:, 0]) == pytest.approx(p0, rel=1e-10, abs=1e-10)


@pytest.mark.parametrize("protocol", ["fire", "md"])
def test_small_packing_is_static_and_its_stored_forces_balance(protocol):
    params = PackingParams(n=150, width=8.0, protocol=protocol)
    pk = make_packing(params, seed=11)
    assert pk.attrs["kinetic_energy_per_particle"] < params.ke_tol
    residual = net_force_residual(pk)
    assert residual.max() < 1e-4
    # every particle is accounted for and the wall carries the whole weight
    assert np.sum(pk.wall_force) == pytest.approx(np.sum(pk.mass), rel=1e-4)
    assert np.all(pk.contact_pairs[:, 0] < pk.contact_pairs[:, 1])
    assert np.all((pk.position[:, 0] >= 0) & (pk.position[:, 0] < params.width))


def test_same_seed_gives_identical_arrays(small_params, small_packing):
    again = make_packing(small_params, seed=7)
    for key in ("position", "radius", "contact_pairs", "contact_force", "wall_particles", "wall_force"):
        np.testing.assert_array_equal(getattr(again, key), getattr(small_packing, key))
    other = make_packing(small_params, seed=8)
    assert not np.array_equal(other.position, small_packing.position)


def test_step_cap_raises_with_label_and_residual():
    params = PackingParams(n=150, width=8.0, protocol="md", max_steps=2000)
    with pytest.raises(PackingError, match=r"amorphous/00003.*residual"):
        make_packing(params, seed=1, label="amorphous/00003")


def test_blow_up_raises_instead_of_returning():
    params = PackingParams(n=150, width=8.0, protocol="md", gas_speed=500.0)
    with pytest.raises(PackingError, match="blew up"):
        make_packing(params, seed=1)


@pytest.mark.parametrize("kwargs, key", [
    (dict(r_min=0.6, r_max=0.4), "r_min"),
    (dict(n=0), "n"),
    (dict(n=-5), "n"),
    (dict(width=2.0), "width"),
    (dict(protocol="verlet"), "protocol"),
    (dict(deformation=-1e-3), "deformation"),
    (dict(fast_skin=0.1), "fast_skin"),
    (dict(width=float("inf")), "width"),
    (dict(feed_speed=float("inf")), "feed_speed"),
    (dict(deformation=float("nan")), "deformation"),
    (dict(width=1e308), "width"),  # its columns of cells overflow the kernel's integers
    (dict(n=10, width=5.0, gas_spacing=1e6), "gas_spacing"),  # a gas 1.2e7 d high: 2.4e7 cells
])
def test_bad_parameters_name_the_key(kwargs, key):
    with pytest.raises(ValueError, match=f"'{key}'"):
        PackingParams(**kwargs)


def test_the_neighbour_list_cells_allowed_scale_with_the_particles():
    """A gas needs ~(2 r_max gas_spacing / cell)^2 cells a particle: a few particles may spread
    over NEIGHBOR_CELLS_MIN cells, many over NEIGHBOR_CELLS_PER_PARTICLE each, and the paper's gas
    at spacing 10, far more dilute than its dilute limit, stays far inside."""
    from granstat.params import NEIGHBOR_CELLS_MIN, NEIGHBOR_CELLS_PER_PARTICLE

    def cells(p):
        cell = 2.0 * p.r_max + p.skin
        return (p.width // cell) * (p.gas_height // cell + 1)

    few = PackingParams(n=10, width=5.0, gas_spacing=1.5e5)
    assert NEIGHBOR_CELLS_PER_PARTICLE * few.n < cells(few) <= NEIGHBOR_CELLS_MIN
    with pytest.raises(ValueError, match="'gas_spacing'.*neighbour-list cells"):
        PackingParams(n=10, width=5.0, gas_spacing=2e5)
    many = PackingParams(n=100_000, width=2000.0, gas_spacing=30.0)
    assert NEIGHBOR_CELLS_MIN < cells(many) <= NEIGHBOR_CELLS_PER_PARTICLE * many.n
    with pytest.raises(ValueError, match="'gas_spacing'.*neighbour-list cells"):
        PackingParams(n=100_000, width=2000.0, gas_spacing=60.0)
    assert cells(PackingParams(gas_spacing=10.0)) < 100 * PackingParams().n


def test_a_packing_resumed_across_neighbour_list_overflows_equals_an_uninterrupted_one(small_params):
    """Buffers of 50 pairs overflow four times (50 -> 800); each overflow returns mid-step and the
    kernel finishes that step when called again, so the packing is the same to the last bit."""
    from granstat.engine import make_packing

    a = make_packing(small_params, 3)
    b = make_packing(small_params, 3, neighbor_capacity=50)
    assert a.attrs["steps"] == b.attrs["steps"]
    for key in ("position", "contact_pairs", "contact_force", "wall_particles", "wall_force"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


def test_an_interrupt_stops_the_kernel_within_stop_every_steps_and_leaves_no_thread(ctrl_c_after):
    """Ctrl-C (here from a timer thread, as a signal handler raises it in the main thread) is
    handled while the kernel runs in its worker thread: the kernel sees ``stop`` at its next
    multiple of STOP_EVERY steps and returns long before its 10^8 steps (~a minute for 30
    grains), and the interrupt propagates.  Were the flag's read hoisted out of the loop, or the
    kernel to hold the GIL, the run would end at max_steps and this would fail."""
    import threading

    from granstat import kernels
    from granstat.engine import _grains, initial_gas, kernel_settings, run_kernel

    params = PackingParams(n=30, width=6.0)
    pos, vel, r = initial_gas(params, np.random.default_rng(0))
    g = _grains(pos, vel, r, params)
    settings = kernel_settings(params, dt=params.dt, max_steps=10**8, static_criterion=False)
    run_kernel(g, kernels.verlet_buffers(params.n, 64 * params.n), settings._replace(max_steps=10),
               kernels.new_state(params.dt, 0.0), kernels.no_feed(params.n))  # loaded: the interrupt comes mid-run
    state = kernels.new_state(params.dt, 0.0)
    ctrl_c_after(1.0)
    with pytest.raises(KeyboardInterrupt):
        run_kernel(g, kernels.verlet_buffers(params.n, 64 * params.n), settings, state, kernels.no_feed(params.n))
    steps = int(state[0]["steps"])
    assert 0 < steps < 10**8 and steps % kernels.STOP_EVERY == 0 and state[0]["stop"] == 1
    assert not [t for t in threading.enumerate() if t.name == "granstat-kernel"]
    assert np.all(np.isfinite(g.x)) and np.all(np.isfinite(g.vz))  # a whole step's state


def test_packings_made_in_threads_are_the_same_bits_as_made_in_turn(small_params):
    """The kernel releases the GIL: packings can be made in parallel threads, each with its own
    arrays, and nothing is shared between them that could change a bit."""
    from concurrent.futures import ThreadPoolExecutor

    seeds = (5, 6, 7, 8)
    in_turn = [make_packing(small_params, s) for s in seeds]
    with ThreadPoolExecutor(2) as pool:
        in_threads = list(pool.map(lambda s: make_packing(small_params, s), seeds))
    for a, b in zip(in_turn, in_threads):
        np.testing.assert_array_equal(a.position, b.position)
        np.testing.assert_array_equal(a.contact_force, b.contact_force)
        assert a.attrs["steps"] == b.attrs["steps"]


def test_status_codes_are_named():
    from granstat.engine import Status

    assert Status(0) is Status.STATIC and Status.NB_OVERFLOW == 4


def _sliding_grain(floor_damping: float):
    """A grain resting on the floor (its own weight's overlap), sliding along it at v_x = 0.3."""
    params = PackingParams(n=1, width=6.0, r_min=0.5, r_max=0.5, floor_damping=floor_damping)
    pos = np.array([[3.0, 0.5 - params.deformation]])
    vel = np.array([[0.3, 0.0]])
    return params, simulate(pos, vel, np.array([0.5]), params, 20000)


def test_the_frictionless_floor_keeps_a_sliding_grain_sliding():
    _, (_, v) = _sliding_grain(0.0)
    assert v[0, 0] == pytest.approx(0.3, rel=1e-12)  # the md protocol's zero mode


def test_floor_damping_stops_a_sliding_grain_and_leaves_its_rest_state_alone():
    params, (p, v) = _sliding_grain(1.0)
    # v_x decays at the rate k_n delta^1/2 A / m = A (m g / delta) / m, ~15 per sqrt(d/g) here
    assert abs(v[0, 0]) < 1e-6
    # at rest the tangential damping is zero: the forces of any state at rest are unchanged
    rest = np.array([[3.0, 0.5 - 0.8 * params.deformation], [4.2, 0.5 - params.deformation]])
    damped = compute_forces(rest, np.zeros((2, 2)), np.array([0.5, 0.5]), params)
    plain = compute_forces(rest, np.zeros((2, 2)), np.array([0.5, 0.5]),
                           PackingParams(n=1, width=6.0, r_min=0.5, r_max=0.5))
    np.testing.assert_array_equal(damped, plain)


def test_the_adaptive_step_resolves_the_fastest_impact_and_saves_steps():
    """The adaptive MD step follows the fastest relative speed in the Verlet list: a packing
    takes fewer MD steps than at the fixed worst-case step and is as static (FIRE, which does
    not use the MD step, is left out of the count)."""
    fixed = PackingParams(n=150, width=8.0, gas_spacing=2.0, adaptive_dt=False)
    adaptive = PackingParams(n=150, width=8.0, gas_spacing=2.0, adaptive_dt=True)
    a, b = make_packing(fixed, 5), make_packing(adaptive, 5)
    assert b.attrs["steps"] - b.attrs["fire_steps"] < a.attrs["steps"] - a.attrs["fire_steps"]
    assert net_force_residual(b).max() < adaptive.force_tol
    assert adaptive.dt < adaptive.dt_cap  # the fixed step is the worst case; the cap bounds both
    # the step at unit impact speed is the collision time over steps_per_collision
    assert adaptive.collision_step(1.0) * np.sqrt(2 * adaptive.gas_height) ** -0.2 == pytest.approx(
        adaptive.collision_step(np.sqrt(2 * adaptive.gas_height)), rel=1e-12)


def _stiffness_matrix(pk, e_star):
    """The Hessian of the elastic energy of a static packing's contacts and wall contacts, (2N, 2N)
    in (x_0, z_0, x_1, ...): per contact ``dF/d(delta)`` along the normal and ``-F / d`` across it."""
    x, z, r = pk.position[:, 0], pk.position[:, 1], pk.radius
    k = np.zeros((2 * r.size, 2 * r.size))
    for i, j in pk.contact_pairs:
        dx = units.minimum_image(x[j] - x[i], pk.width)
        dz = z[j] - z[i]
        d = math.hypot(dx, dz)
        normal = np.array([dx, dz]) / d
        kn = units.hertz_prefactor(e_star, units.reduced_radius(r[i], r[j]))
        delta = r[i] + r[j] - d
        nn = np.outer(normal, normal)
        block = 1.5 * kn * math.sqrt(delta) * nn - kn * delta**1.5 / d * (np.eye(2) - nn)
        for a, b, sign in ((i, i, 1), (j, j, 1), (i, j, -1), (j, i, -1)):
            k[2 * a:2 * a + 2, 2 * b:2 * b + 2] += sign * block
    for i in pk.wall_particles:
        k[2 * i + 1, 2 * i + 1] += 1.5 * units.hertz_prefactor(e_star, r[i]) * math.sqrt(r[i] - z[i])
    return k


@pytest.mark.parametrize("r_min, r_max", [(0.4, 0.6), (0.49, 0.51)])
def test_fires_largest_step_is_stable_on_the_fastest_mode_of_a_static_contact_network(r_min, r_max):
    """FIRE runs without damping, so velocity Verlet's stability, ``dt < 2 / omega_max`` for the
    fastest normal mode of the contact network, bounds its step: ``fire_dt_max`` keeps a margin
    of 1.5 below it on a static amorphous and a static crystalline packing (the network's
    stiffness from its contacts, checked against finite differences of the engine's own forces)."""
    params = PackingParams(n=150, width=8.0, r_min=r_min, r_max=r_max)
    pk = make_packing(params, 7)
    k = _stiffness_matrix(pk, params.e_star)
    rng = np.random.default_rng(3)
    zero = np.zeros_like(pk.position)
    for _ in range(3):
        u = rng.normal(size=pk.position.shape) * 1e-7
        df = (compute_forces(pk.position + u, zero, pk.radius, params, damping=False)
              - compute_forces(pk.position - u, zero, pk.radius, params, damping=False)) / 2.0
        np.testing.assert_allclose(df.ravel(), -k @ u.ravel(), rtol=0, atol=1e-4 * np.abs(k @ u.ravel()).max())
    inv_sqrt_m = np.repeat(units.mass_of_radius(pk.radius), 2) ** -0.5
    omega_max = math.sqrt(np.linalg.eigvalsh(k * np.outer(inv_sqrt_m, inv_sqrt_m)).max())
    margin = 2.0 / omega_max / params.fire_dt_max
    assert margin > 1.5, margin


def _verlet(position, velocity, radius, params, capacity=64):
    """The kernels' grains and a plain Verlet list (no carried grains) of ``params`` for a state,
    with room for ``capacity`` pairs per particle."""
    from granstat import kernels
    from granstat.engine import _grains

    g = _grains(position, velocity, radius, params)
    nb = kernels.verlet_buffers(radius.size, capacity * radius.size)
    kernels.build_neighbors(g, nb, params.width, params.skin, params.fast_skin, params.dt, params.e_star, np.empty(radius.size),
                            np.empty(radius.size), np.zeros(radius.size, np.bool_), np.inf)
    return g, nb


@pytest.mark.parametrize("r_a, r_b", [(0.4, 0.4), (0.6, 0.6), (0.4, 0.6)])
def test_the_adaptive_step_is_the_impacting_pairs_own_collision_time(r_a, r_b):
    """Two grains about to meet at ``v``: the adaptive step is their own Hertz collision time
    (reduced mass and radius) over ``steps_per_collision``, so a pair of large grains gets a longer
    step than two small ones at the same speed; a pair further apart than the step's horizon sets
    no step; a grain falling onto the wall gets the wall's collision time."""
    from granstat import kernels

    params = PackingParams(n=3, width=12.0)
    r = np.array([r_a, r_b, 0.5])
    m = units.mass_of_radius(r)
    v = 3.0
    horizon = 0.1
    pos = np.array([[3.0, 20.0], [3.0 + r_a + r_b + 0.5 * horizon * v, 20.0], [8.0, 30.0]])
    vel = np.array([[v, 0.0], [0.0, 0.0], [0.0, 0.0]])
    g, nb = _verlet(pos, vel, r, params)
    q = kernels.shortest_collision(g, nb, 1.0 / m, kernels.collision_weights(g), horizon)
    m_eff, r_eff = m[0] * m[1] / (m[0] + m[1]), r_a * r_b / (r_a + r_b)
    t_c = units.hertz_collision_time(m_eff, r_eff, params.e_star, v)
    assert params.collision_step_unit * q ** -0.1 == pytest.approx(t_c / params.steps_per_collision, rel=1e-12)
    assert kernels.shortest_collision(g, nb, 1.0 / m, kernels.collision_weights(g), 0.25 * horizon) == 0.0  # not within the horizon
    # a grain falling onto the wall: R_eff = r, m_eff = m
    pos = np.array([[3.0, 20.0], [6.0, 20.0], [8.0, 0.5 + 0.01]])
    vel = np.array([[0.0, 0.0], [0.0, 0.0], [0.0, -2.0]])
    g, nb = _verlet(pos, vel, r, params)
    q = kernels.shortest_collision(g, nb, 1.0 / m, kernels.collision_weights(g), horizon)
    t_c = units.hertz_collision_time(m[2], 0.5, params.e_star, 2.0)
    assert params.collision_step_unit * q ** -0.1 == pytest.approx(t_c / params.steps_per_collision, rel=1e-12)
    # the largest radii get the longest collision time at a given speed
    small = units.hertz_collision_time(units.mass_of_radius(0.4) / 2, 0.2, params.e_star, v)
    large = units.hertz_collision_time(units.mass_of_radius(0.6) / 2, 0.3, params.e_star, v)
    assert large > 1.4 * small


def test_no_pair_collides_faster_than_the_bound_of_its_grains():
    """The adaptive step tests a pair against the larger of its two grains' collision weights
    (``(R_eff / m_eff^2)^2`` of a grain with itself) before computing its own: no pair of radii
    from 0.05 to 5 has a larger weight, so no impact is skipped that could set the step."""
    from granstat import kernels
    from granstat.engine import _grains

    rng = np.random.default_rng(0)
    r = np.exp(rng.uniform(np.log(0.05), np.log(5.0), 400))
    g = _grains(np.zeros((r.size, 2)), np.zeros((r.size, 2)), r, PackingParams())
    bound = kernels.collision_weights(g)
    i, j = np.triu_indices(r.size, 1)
    r_eff = r[i] * r[j] / (r[i] + r[j])
    inv_m_eff = 1.0 / g.mass[i] + 1.0 / g.mass[j]
    w = (r_eff * inv_m_eff**2) ** 2
    assert np.all(w <= np.maximum(bound[i], bound[j]) * (1 + 1e-12))
    np.testing.assert_allclose(bound, (0.5 * r * (2.0 / g.mass) ** 2) ** 2, rtol=1e-14)


def test_the_shortest_collision_is_the_largest_q_of_every_pair_that_can_meet():
    """The adaptive step's input, found by a loop that skips the pairs that cannot beat the
    largest ``Q`` so far and takes the rows from the last down, is the largest ``Q`` of every
    listed pair that touches or is within the horizon, and of every grain near the wall moving
    down, each computed here on its own: the same number to the bit, in a jittered gas whose
    fastest grain is the first, the last or one in the middle of the index range."""
    from granstat import kernels

    rng = np.random.default_rng(3)
    nx, nz = 12, 30
    params = PackingParams(n=nx * nz, width=nx * 1.1)
    grid = np.stack(np.meshgrid(np.arange(nx) * 1.1 + 0.55, np.arange(nz) * 1.1 + 0.45), -1).reshape(-1, 2)
    for order in ("up", "down", "random"):
        pos = grid + rng.uniform(-0.1, 0.1, grid.shape)
        r = rng.uniform(0.4, 0.6, len(pos))
        speed = {"up": np.linspace(0.1, 4.0, len(pos)), "down": np.linspace(4.0, 0.1, len(pos)),
                 "random": rng.uniform(0.1, 4.0, len(pos))}[order]
        vel = rng.normal(size=pos.shape) * speed[:, None]
        fastest = {"up": len(pos) - 1, "down": 0, "random": len(pos) // 2}[order]
        vel[fastest] = [-30.0, -30.0]  # the impact that sets the step: a small grain, towards
        r[fastest] = 0.4  # its lower-left neighbours
        g, nb = _verlet(pos, vel, r, params)
        inv_m = 1.0 / g.mass
        horizon = 0.05
        q = kernels.shortest_collision(g, nb, inv_m, kernels.collision_weights(g), horizon)
        n_pairs = int(nb.start[len(pos)])
        i, j = nb.i[:n_pairs].astype(np.int64), nb.j[:n_pairs].astype(np.int64)
        dvx, dvz = g.vx[j] - g.vx[i], g.vz[j] - g.vz[i]
        dv2 = dvx * dvx + dvz * dvz
        dx, dz = g.x[j] + nb.shift[:n_pairs] - g.x[i], g.z[j] - g.z[i]
        gap = np.sqrt(dx * dx + dz * dz) - nb.sum_radii[:n_pairs]
        meets = (gap <= 0.0) | (gap * gap < horizon * horizon * dv2)
        inv_m_eff = inv_m[i] + inv_m[j]
        w = units.reduced_radius(g.radius[i], g.radius[j]) * inv_m_eff * inv_m_eff
        candidates = [0.0, *(dv2 * (w * w))[meets]]
        wall_gap = g.z - g.radius
        falls = (g.vz < 0.0) & ((wall_gap <= 0.0) | (wall_gap * wall_gap < horizon * horizon * g.vz * g.vz))
        w_wall = g.radius * inv_m * inv_m
        candidates += list((g.vz * g.vz * (w_wall * w_wall))[falls])
        assert np.count_nonzero(meets) > 50, order
        assert q == max(candidates), order


def test_the_step_cap_resolves_the_stiffest_contact_present_under_twice_its_load():
    """In a static packing the adaptive step's cap is ``1 / steps_per_static_period`` of the
    small-oscillation period of its stiffest contact, pair or wall, under twice its load, as
    :func:`granstat.units.hertz_period` gives it from the packing's own contact forces; it lies
    above the cap for the stiffest contact a packing can have, which assumes four times the mean
    load of a bottom grain on two of the smallest grains."""
    from granstat import kernels
    from granstat.params import STATIC_LOAD_MARGIN

    params = PackingParams(n=300, width=12.0)
    pk = make_packing(params, 4)
    g, nb = _verlet(pk.position, np.zeros_like(pk.position), pk.radius, params)
    stiff = kernels.stiffest_contact(g, nb, 1.0 / pk.mass)
    cap = params.static_step_unit / math.sqrt(stiff)
    # the same from the packing's forces: overlap under twice the load of each contact
    i, j = pk.contact_pairs[:, 0], pk.contact_pairs[:, 1]
    r_eff = pk.radius[i] * pk.radius[j] / (pk.radius[i] + pk.radius[j])
    m_eff = pk.mass[i] * pk.mass[j] / (pk.mass[i] + pk.mass[j])
    f = np.linalg.norm(pk.contact_force, axis=1)
    w = pk.wall_particles
    r_eff = np.concatenate([r_eff, pk.radius[w]])
    m_eff = np.concatenate([m_eff, pk.mass[w]])
    f = np.concatenate([f, pk.wall_force])
    delta = (STATIC_LOAD_MARGIN * f / units.hertz_prefactor(params.e_star, r_eff)) ** (2.0 / 3.0)
    periods = [units.hertz_period(me, re, params.e_star, d) for me, re, d in zip(m_eff, r_eff, delta)]
    assert cap == pytest.approx(min(periods) / params.steps_per_static_period, rel=1e-6)
    assert params.dt_cap < cap < 2.0 * params.dt_cap
    # nothing touches: the cap for the stiffest contact a packing can have
    from granstat.engine import initial_gas

    pos, vel, r = initial_gas(params, np.random.default_rng(4))
    gas, nb = _verlet(pos, vel, r, params)
    assert kernels.stiffest_contact(gas, nb, 1.0 / units.mass_of_radius(r)) == 0.0


def test_kernel_state_is_named_and_reports_the_fall():
    from granstat import kernels

    state = kernels.new_state(1e-3, 0.1)
    assert state.dtype == kernels.KERNEL_STATE and state[0]["steps"] == 0
    pk = make_packing(PackingParams(n=150, width=8.0), 2)
    assert 0 < pk.attrs["fall_steps"] < pk.attrs["steps"] - pk.attrs["fire_steps"]


def test_the_random_gas_fills_its_box_without_overlaps_at_the_lattice_density():
    from granstat.engine import initial_gas

    params = PackingParams(gas="random", gas_spacing=3.0)
    pos, vel, r = initial_gas(params, np.random.default_rng(4))
    again, _, _ = initial_gas(params, np.random.default_rng(4))
    np.testing.assert_array_equal(pos, again)
    assert np.all((pos[:, 0] >= 0) & (pos[:, 0] < params.width))
    assert pos[:, 1].min() >= params.r_max and pos[:, 1].max() <= params.gas_height
    i, j = np.triu_indices(params.n, 1)
    dx = units.minimum_image(pos[j, 0] - pos[i, 0], params.width)
    assert np.all(np.hypot(dx, pos[j, 1] - pos[i, 1]) >= r[i] + r[j])
    # uniform in height: a quarter of the grains in each quarter of the box
    quarters = np.histogram(pos[:, 1], bins=4, range=(params.r_max, params.gas_height))[0]
    assert np.all(np.abs(quarters - params.n / 4) < 4 * np.sqrt(params.n / 4))
    assert abs(np.sum(units.mass_of_radius(r) * vel[:, 0])) < 1e-9


@pytest.mark.parametrize("damped", [True, False])
def test_the_vectorised_force_loop_is_the_contact_law_summed_in_the_order_of_the_list(damped):
    """:func:`granstat.kernels.forces` gathers the overlapping pairs and evaluates the contact law
    four at a time; the forces must be, to the bit, those of one plain loop over the Verlet list
    (written here in Python) that skips the pairs that do not touch, on a compressed, moving pile
    with overlaps of every size, pairs that separate fast enough for the damped force to vanish,
    and grains on the floor.  Without damping (FIRE, the static measures) the loop does not read
    the velocities, and must still give the bits of the full law with ``A = 0``."""
    from granstat import kernels

    params = PackingParams(n=300, width=12.0, floor_damping=0.5)
    rng = np.random.default_rng(8)
    radius = rng.uniform(params.r_min, params.r_max, params.n)
    pos = np.column_stack([rng.uniform(0, 12.0, params.n), rng.uniform(0.3, 0.3 + params.n * 0.75 / 12.0, params.n)])
    vel = rng.normal(0.0, 2.0, (params.n, 2))
    g, nb = _verlet(pos, vel, radius, params, capacity=100)
    a, a_floor = (params.damping_time, params.floor_damping * params.damping_time) if damped else (0.0, 0.0)
    fx, fz = np.zeros(params.n), np.zeros(params.n)
    kernels.forces(g, nb, a, a_floor, fx, fz)
    x, z, vx, vz = (v.tolist() for v in (g.x, g.z, g.vx, g.vz))
    ref_x, ref_z = [0.0] * params.n, [0.0] * params.n
    touching = clipped = 0
    for i in range(params.n):
        fxi, fzi = 0.0, -float(g.mass[i]) * units.GRAVITY
        for k in range(int(nb.start[i]), int(nb.start[i + 1])):
            j, s, kn = int(nb.j[k]), float(nb.sum_radii[k]), float(nb.kn[k])
            dx, dz = x[j] + float(nb.shift[k]) - x[i], z[j] - z[i]
            d2 = dx * dx + dz * dz
            if d2 < s * s:
                touching += 1
                d = math.sqrt(d2)
                inv_d = 1.0 / d
                delta = s - d
                vn = ((vx[j] - vx[i]) * dx + (vz[j] - vz[i]) * dz) * inv_d
                fn = kn * math.sqrt(delta) * (delta - a * vn)
                if fn > 0.0:
                    f = fn * inv_d
                    fxi -= f * dx
                    fzi -= f * dz
                    ref_x[j] += f * dx
                    ref_z[j] += f * dz
                else:
                    clipped += 1
        delta = float(g.radius[i]) - z[i]
        if delta > 0.0:
            kw = float(g.kn_wall[i])
            fn = kw * math.sqrt(delta) * (delta - a * vz[i])
            if fn > 0.0:
                fzi += fn
            if a_floor > 0.0:
                fxi -= kw * math.sqrt(delta) * a_floor * vx[i]
        ref_x[i] += fxi
        ref_z[i] += fzi
    assert touching > 300 and (clipped > 10 if damped else clipped == 0) and int(nb.start[-1]) > touching + 100
    assert (g.z < g.radius).sum() >= 3
    np.testing.assert_array_equal(fx, ref_x)
    np.testing.assert_array_equal(fz, ref_z)


@pytest.mark.parametrize("width", [24.0, 9.0])
def test_the_verlet_list_holds_every_pair_that_can_touch_before_the_next_rebuild(width):
    """The guarantee of :class:`granstat.kernels.VerletList`: after every particle moves by at most
    its reach (half the skin; for a fast one the distance it moves in ``REACH_STEPS`` steps, up to
    half ``fast_skin``), every touching pair is listed, once.  Grains at rest, at a few diameters
    per time unit and at thirty give reaches from ``skin / 2`` to the longest, so pairs of two
    different reaches are tested.  The narrow box cuts the fast scan short (it may not wrap onto a
    column of cells twice)."""
    from granstat import kernels

    params = PackingParams(n=400, width=width, fast_skin=2.0)
    rng = np.random.default_rng(5)
    radius = rng.uniform(params.r_min, params.r_max, params.n)
    pos = np.column_stack([rng.uniform(0, width, params.n), rng.uniform(0.6, 0.6 + params.n * 1.6 / width, params.n)])
    u = rng.random(params.n)
    vel = rng.normal(0.0, 1.0, (params.n, 2)) * np.where(u < 0.2, 0.1, np.where(u < 0.4, 3.0, 30.0))[:, None]
    g, nb = _verlet(pos, vel, radius, params, capacity=200)
    npairs = nb.start[params.n]
    reach = nb.reach.copy()
    longest = reach.max()
    if width < 10:
        assert longest < params.fast_skin / 2
    else:
        assert longest == params.fast_skin / 2
    speed = np.hypot(vel[:, 0], vel[:, 1])
    fast = speed > kernels.FALL_SPEED
    np.testing.assert_array_equal(reach[~fast], params.skin / 2)
    np.testing.assert_allclose(reach[fast], np.clip(kernels.REACH_STEPS * params.dt * speed[fast], params.skin / 2,
                                                    longest), rtol=1e-12)
    assert (reach > params.skin / 2).sum() > 200 and (reach == params.skin / 2).sum() > 50
    assert (reach == longest).sum() > 50 and ((reach > params.skin / 2) & (reach < longest)).sum() > 50
    listed = {(min(i, j), max(i, j)) for i in range(params.n) for j in nb.j[nb.start[i]:nb.start[i + 1]]}
    assert len(listed) == npairs, "a pair listed twice"
    # exactly the pairs closer than r_i + r_j + reach_i + reach_j are listed
    dx = units.minimum_image(g.x[None, :] - g.x[:, None], width)
    d = np.hypot(dx, g.z[None, :] - g.z[:, None])
    cutoff = radius[:, None] + radius[None, :] + reach[:, None] + reach[None, :]
    i, j = np.nonzero(np.triu(d < cutoff, 1))
    assert {(a, b) for a, b in zip(i, j)} == listed
    # move each particle by its full reach in a random direction, then find the touching pairs
    angle = rng.uniform(0, 2 * np.pi, params.n)
    x = g.x + 0.999999 * reach * np.cos(angle)
    z = g.z + 0.999999 * reach * np.sin(angle)
    dx = units.minimum_image(x[None, :] - x[:, None], width)
    d = np.hypot(dx, z[None, :] - z[:, None])
    i, j = np.nonzero(np.triu(d < radius[:, None] + radius[None, :], 1))
    assert len(i) > 20
    assert {(a, b) for a, b in zip(i, j)} <= listed


def _falling_onto_a_pile(n_pile=300, n_gas=300, width=24.0, seed=8):
    """A pile at rest (some of it stirred), a dilute gas falling onto it at ~25 d per time unit
    with a thermal spread, and a few grains bounced up into the gas: positions, velocities, radii."""
    rng = np.random.default_rng(seed)
    radius = rng.uniform(0.4, 0.6, n_pile + n_gas)
    pile = np.column_stack([rng.uniform(0, width, n_pile), rng.uniform(0.5, 0.5 + n_pile * 0.9 / width, n_pile)])
    gas = np.column_stack([rng.uniform(0, width, n_gas), rng.uniform(16.0, 16.0 + n_gas * 8.0 / width, n_gas)])
    v_pile = rng.normal(0.0, 0.05, (n_pile, 2)) * np.where(rng.random(n_pile) < 0.2, 40.0, 1.0)[:, None]
    v_gas = rng.normal(0.0, 0.5, (n_gas, 2)) + [0.0, -25.0]
    bounced = rng.random(n_gas) < 0.03
    v_gas[bounced] = rng.normal(0.0, 3.0, (bounced.sum(), 2)) + [0.0, 5.0]
    return np.vstack([pile, gas]), np.vstack([v_pile, v_gas]), radius


def _listed_pairs(nb, n):
    """Every pair of a Verlet list, its rows and the pairs after them, as (min, max) index pairs
    (a list: a pair listed twice shows twice)."""
    k = int(nb.start[n]) + int(nb.n_tail[0])
    return [(min(int(a), int(b)), max(int(a), int(b))) for a, b in zip(nb.i[:k], nb.j[:k])]


def _pairs_within(x, z, radius, reach, in_frame, margin, width):
    """The pairs closer than r_i + r_j + reach_i + reach_j, plus ``margin`` for a pair of a grain
    in the free-fall frame and one in the lab (the rule of granstat.kernels.build_neighbors)."""
    dx = units.minimum_image(x[None, :] - x[:, None], width)
    d = np.hypot(dx, z[None, :] - z[:, None])
    cross = in_frame[:, None] != in_frame[None, :]
    cutoff = radius[:, None] + radius[None, :] + reach[:, None] + reach[None, :] + np.where(cross, margin, 0.0)
    i, j = np.nonzero(np.triu(d < cutoff, 1))
    return set(zip(i.tolist(), j.tolist()))


def _touching_after_moves(x_ref, z_ref, radius, reach, in_frame, frame_dz, width, rng):
    """The touching pairs after every grain has moved by just under its reach, in a random
    direction, from its reference -- a grain in the free-fall frame also by ``frame_dz`` down."""
    angle = rng.uniform(0, 2 * np.pi, radius.size)
    x = x_ref + 0.999999 * reach * np.cos(angle)
    z = z_ref + 0.999999 * reach * np.sin(angle) + in_frame * frame_dz
    dx = units.minimum_image(x[None, :] - x[:, None], width)
    i, j = np.nonzero(np.triu(np.hypot(dx, z[None, :] - z[:, None]) < radius[:, None] + radius[None, :], 1))
    return set(zip(i.tolist(), j.tolist()))


def test_the_free_fall_frame_and_a_partial_relisting_keep_every_pair_that_can_touch():
    """The list with the free-fall frame (:func:`granstat.kernels.build_neighbors`): the grains
    falling with the gas are in the frame at the reach ``FRAME_REACH``, the pile and the bounced
    grains are not, and exactly the pairs of the rule are listed (``margin`` added across the two
    frames).  After :func:`granstat.kernels.relist` has re-listed some grains that moved too far --
    in the pile, in the gas still falling with it and in the gas struck to rest -- the rule holds at
    the new references, no pair is listed twice, and every pair that touches after each grain has
    moved by its reach from its reference (the frame by its margin) is listed."""
    from granstat import kernels
    from granstat.engine import _grains

    params = PackingParams(n=600, width=24.0)
    pos, vel, radius = _falling_onto_a_pile()
    n = radius.size
    g = _grains(pos, vel, radius, params)
    nb = kernels.verlet_buffers(n, 100 * n)
    x_ref, z_ref = np.empty(n), np.empty(n)
    k, cells = kernels._build_neighbors(g, nb, params.width, params.skin, params.fast_skin, params.dt, params.e_star,
                                        x_ref, z_ref, np.zeros(n, np.bool_), np.inf, True)
    assert k == nb.start[n] and nb.n_tail[0] == 0
    in_frame = nb.in_frame.copy()
    v_frame, margin = nb.frame
    gas = np.arange(n) >= 300
    falling = gas & (np.abs(vel[:, 1] + 25.0) < 3.0)
    assert abs(v_frame + 25.0) < 0.2 and margin == kernels.FRAME_MARGIN
    assert in_frame[~gas].sum() == 0 and in_frame[gas & ~falling].sum() == 0  # neither the pile nor bounced ones
    assert in_frame[falling].sum() > 150 and (falling & (in_frame == 0)).sum() > 5  # some kept by the band
    np.testing.assert_array_equal(nb.reach[in_frame == 1], kernels.FRAME_REACH)
    listed = _listed_pairs(nb, n)
    assert len(set(listed)) == len(listed)
    rule = _pairs_within(g.x, g.z, radius, nb.reach, in_frame, margin, params.width)
    assert set(listed) == rule
    crossing = [(a, b) for a, b in listed if in_frame[a] != in_frame[b]]
    assert len(crossing) > 10 and sum(in_frame[a] == in_frame[b] == 1 for a, b in listed) > 10

    # the frame falls 0.8 d; some grains go further than their reach: one of the frame stays in
    # it, one stops on the pile (and leaves it), pile grains are struck
    rng = np.random.default_rng(9)
    frame_dz = -0.8
    frame_vz = v_frame - 0.3
    struck = rng.choice(np.flatnonzero(~gas), 4, replace=False)
    d = np.hypot(units.minimum_image(g.x[:300] - g.x[struck, None], params.width), g.z[:300] - g.z[struck, None])
    d[np.arange(4), struck] = np.inf
    struck = np.concatenate([struck, np.argmin(d, axis=1)])  # and a neighbour of each: pairs of two re-listed
    moved = np.unique(np.concatenate([struck, rng.choice(np.flatnonzero(in_frame == 1), 6, replace=False)]))
    x, z = g.x.copy(), g.z.copy()
    z[in_frame == 1] += frame_dz
    angle = rng.uniform(0, 2 * np.pi, moved.size)
    x[moved] += 1.5 * nb.reach[moved] * np.cos(angle)
    z[moved] += 1.5 * nb.reach[moved] * np.sin(angle)
    g.x[:], g.z[:] = x, z
    stays, stops = moved[in_frame[moved] == 1][:3], moved[in_frame[moved] == 1][3:]
    g.vz[stays] = frame_vz
    g.vx[stops], g.vz[stops] = 0.0, 0.0
    g.vx[moved[~gas[moved]]], g.vz[moved[~gas[moved]]] = 2.0, 0.0  # struck: fast grains
    rl = kernels.relisting_buffers(n, nb.j.shape[0])
    assert kernels.relist(g, nb, cells, rl, moved, moved.size, x_ref, z_ref, params.dt, params.skin, params.width,
                          params.e_star, frame_vz, frame_dz)
    assert nb.n_tail[0] > 0
    now = nb.in_frame.copy()
    assert np.all(now[stays] == 1) and np.all(now[stops] == 0)
    np.testing.assert_array_equal(x_ref[moved], x[moved])
    np.testing.assert_array_equal(z_ref[stays], z[stays] - frame_dz)  # in the frame
    np.testing.assert_array_equal(z_ref[stops], z[stops])
    assert np.all(nb.reach[moved[~gas[moved]]] > params.skin / 2)  # struck: the reach of their speed
    listed = _listed_pairs(nb, n)
    assert len(set(listed)) == len(listed), "a pair listed twice"
    assert _pairs_within(x_ref, z_ref, radius, nb.reach, now, margin, params.width) <= set(listed)
    for dz in (frame_dz, -0.999999 * margin, 0.999999 * margin):
        touching = _touching_after_moves(x_ref, z_ref, radius, nb.reach, now, dz, params.width, rng)
        assert len(touching) > 100
        assert touching <= set(listed)


def test_the_contact_list_holds_every_pair_that_can_touch_and_gives_the_same_forces_to_the_bit():
    """:func:`granstat.kernels.contact_list` keeps the pairs of the Verlet list that can touch
    before some particle has moved further than its reach in it (which grows with its speed), in
    the order of the Verlet list: on a compressed pile stirred at two speeds, every pair that
    touches after each particle has moved by its full reach is kept, far fewer pairs are kept than
    listed, and the force loop gives the same forces on either list, to the bit, with and without
    damping.  At rest it keeps too many pairs to be worth it, and says so."""
    from granstat import kernels

    params = PackingParams(n=400, width=12.0, floor_damping=0.5)
    rng = np.random.default_rng(11)
    radius = rng.uniform(params.r_min, params.r_max, params.n)
    pos = np.column_stack([rng.uniform(0, 12.0, params.n), rng.uniform(0.3, 0.3 + params.n * 0.8 / 12.0, params.n)])
    vel = rng.normal(0.0, 1.0, (params.n, 2)) * np.where(rng.random(params.n) < 0.3, 10.0, 0.05)[:, None]
    g, nb = _verlet(pos, vel, radius, params, capacity=100)
    npairs = nb.start[params.n]
    near = kernels.contact_buffers(nb)
    x_near, z_near, near2 = np.empty(params.n), np.empty(params.n), np.empty(params.n)
    assert kernels.contact_list(g, nb, near, params.dt, x_near, z_near, near2)  # worth it here
    kept = int(near.start[-1])
    reach = near.reach.copy()
    np.testing.assert_array_equal(near2, reach**2)
    np.testing.assert_array_equal(x_near, g.x)
    assert np.all((reach >= kernels.CONTACT_SKIN / 2) & (reach <= nb.reach))
    assert reach.max() > 2 * reach.min()
    assert 0 < kept < kernels.CONTACT_FRACTION * npairs
    listed = [(i, j) for i in range(params.n) for j in nb.j[nb.start[i]:nb.start[i + 1]]]
    kept_pairs = [(int(near.i[k]), int(near.j[k])) for k in range(kept)]
    assert kept_pairs == [p for p in listed if p in set(kept_pairs)], "the Verlet list's order"
    assert all(near.start[i] <= k < near.start[i + 1] for k, (i, _) in enumerate(kept_pairs))
    angle = rng.uniform(0, 2 * np.pi, params.n)
    x = g.x + 0.999999 * reach * np.cos(angle)
    z = g.z + 0.999999 * reach * np.sin(angle)
    dx = units.minimum_image(x[None, :] - x[:, None], params.width)
    i, j = np.nonzero(np.triu(np.hypot(dx, z[None, :] - z[:, None]) < radius[:, None] + radius[None, :], 1))
    assert len(i) > 200
    assert {(a, b) for a, b in zip(i, j)} <= {(min(a, b), max(a, b)) for a, b in kept_pairs}
    for a, a_floor in ((0.0, 0.0), (params.damping_time, params.floor_damping * params.damping_time)):
        f_listed = np.zeros(params.n), np.zeros(params.n)
        f_kept = np.zeros(params.n), np.zeros(params.n)
        kernels.forces(g, nb, a, a_floor, *f_listed)
        kernels.forces(g, near, a, a_floor, *f_kept)
        np.testing.assert_array_equal(f_kept[0], f_listed[0])
        np.testing.assert_array_equal(f_kept[1], f_listed[1])
        assert np.count_nonzero(f_kept[0]) > params.n / 2
    # a static packing: most listed pairs touch, so the contact list is not worth it, never stale
    pile_params = PackingParams(n=200, width=10.0)
    pile = make_packing(pile_params, 3)
    g, nb = _verlet(pile.position, np.zeros_like(pile.position), pile.radius, pile_params, capacity=100)
    npairs = nb.start[200]
    near = kernels.contact_buffers(nb)
    near2 = np.empty(200)
    assert not kernels.contact_list(g, nb, near, params.dt, np.empty(200), np.empty(200), near2)
    kept = int(near.start[-1])
    assert kept >= kernels.CONTACT_FRACTION * npairs and kept >= len(pile.contact_pairs)
    assert np.all(near2 == np.inf)


def test_the_fast_skin_changes_no_force_only_the_rebuilds():
    """At a fixed step the trajectory of a falling gas with a wide skin for the falling grains is
    that of the plain list to rounding (only the order of the force sums differs), with fewer
    rebuilds; a missed contact would show as a difference of the order of an overlap."""
    from granstat import kernels
    from granstat.engine import _grains, _run, initial_gas, kernel_settings

    ends = {}
    for fast_skin in (0.3, 2.0):
        params = PackingParams(n=300, width=12.0, fast_skin=fast_skin)
        pos, vel, radius = initial_gas(params, np.random.default_rng(3))
        g = _grains(pos, vel, radius, params)
        # 5.5 time units: the gas reaches the floor; every rebuild a full one, without the frame
        settings = kernel_settings(params, dt=params.dt, max_steps=int(5.5 / params.dt), static_criterion=False)
        settings = settings._replace(free_fall_frame=False, relist=False)
        state = kernels.new_state(params.dt, 0.0)
        assert _run(g, settings, state, 16 * params.n) == kernels.Status.STEP_CAP
        ends[fast_skin] = (np.column_stack([g.x % params.width, g.z]), int(state[0]["rebuilds"]))
    (a, rebuilds_a), (b, rebuilds_b) = ends[0.3], ends[2.0]
    assert a[:, 1].min() < 1.0  # the gas has reached the floor: there were impacts
    assert np.abs(a - b).max() < 1e-8
    assert rebuilds_b < 0.5 * rebuilds_a


def test_the_free_fall_frame_and_partial_relisting_change_no_force_only_the_rebuilds():
    """At a fixed step a gas thrown down at 15 d per time unit -- faster than ``FRAME_FALL`` from
    the start -- that piles up on the floor for three time units follows, with the free-fall frame
    and partial re-listing, the trajectory of the plain list (one skin, every rebuild a full one)
    to rounding, with a twentieth of the full rebuilds; a missed contact would show as a
    difference of the order of an overlap.  (Later, the pile's collisions amplify the rounding
    of any two summation orders of the forces to O(1): 1e-7 after four time units.)"""
    from granstat import kernels
    from granstat.engine import _grains, _run, initial_gas, kernel_settings

    ends = {}
    for fast in (False, True):
        params = PackingParams(n=600, width=24.0, fast_skin=2.0 if fast else 0.3)
        pos, vel, radius = initial_gas(params, np.random.default_rng(12))
        vel[:, 1] -= 15.0
        g = _grains(pos, vel, radius, params)
        settings = kernel_settings(params, dt=params.dt, max_steps=int(3.0 / params.dt), static_criterion=False)
        settings = settings._replace(free_fall_frame=fast, relist=fast)
        state = kernels.new_state(params.dt, 0.0)
        assert _run(g, settings, state, 16 * params.n) == kernels.Status.STEP_CAP
        ends[fast] = (np.column_stack([g.x % params.width, g.z]), state[0].copy())
    (a, plain), (b, fast) = ends[False], ends[True]
    assert (a[:, 1] < 5.0).sum() > 50  # a pile on the floor
    assert fast["frame_builds"] > 10 and fast["relists"] > 200 and plain["relists"] == plain["frame_builds"] == 0
    assert fast["rebuilds"] < 0.1 * plain["rebuilds"]
    assert np.abs(a - b).max() < 1e-8


def test_the_feed_carries_the_gas_rigidly_and_releases_it_above_the_deposit():
    """``feed`` deposition: a carried grain moves straight down at ``feed_speed`` and feels no
    force; a grain is released only below the release level (``feed_height`` above the top of
    the deposit at rest) or when struck, and then moves with its gas velocity added."""
    from granstat import kernels
    from granstat.engine import _grains, _run, initial_feed, initial_gas, kernel_settings

    params = PackingParams(n=300, width=12.0, deposition="feed", feed_speed=4.0, feed_height=2.0)
    pos, vel, radius = initial_gas(params, np.random.default_rng(2))
    assert np.all(np.diff(pos[:, 1]) >= 0)  # indexed bottom-up, the order of release
    feed, start = initial_feed(params, pos, vel)
    g = _grains(pos, start, radius, params)
    settings = kernel_settings(params, max_steps=4000)._replace(ke_tol=-1.0, force_tol=-1.0, fire=False)
    state = kernels.new_state(settings.dt_md, 0.0)
    assert _run(g, settings, state, 16 * params.n, feed) == kernels.Status.STEP_CAP
    st = state[0]
    carried = feed.carried
    assert 0 < st["carried"] == carried.sum() < params.n
    # the carried grains have moved rigidly: same x, z lowered by the same distance
    drop = pos[carried, 1] - g.z[carried]
    np.testing.assert_allclose(drop, drop[0], rtol=0, atol=1e-9)
    np.testing.assert_array_equal(g.x[carried] % params.width, pos[carried, 0] % params.width)
    assert np.all(g.vz[carried] == -params.feed_speed) and np.all(g.vx[carried] == 0.0)
    # every carried grain is above the release level, which is feed_height above the deposit
    assert g.z[carried].min() >= st["release_level"] - 1e-12
    # ... (it only rises, so a transient heap may have lifted it: by less than three diameters;
    # 2.3 in this run)
    here = np.column_stack([g.x, g.z])
    f = compute_forces(here, np.column_stack([g.vx, g.vz]), radius, params)
    touched = (f[:, 0] != 0) | (f[:, 1] != -units.mass_of_radius(radius))
    resting = ~carried & touched & (np.hypot(g.vx, g.vz) < 0.1 * np.sqrt(2 * units.GRAVITY))
    top = (g.z + radius)[resting].max()
    assert top + params.feed_height - 1e-9 <= st["release_level"] < top + params.feed_height + 3.0
    # the released grains are slower than the fall from the top of the gas would make them
    assert np.hypot(g.vx, g.vz)[~carried].max() < 2 * np.sqrt(params.feed_speed**2 + 2 * 9.0)


def test_pairs_of_carried_grains_high_above_the_release_level_are_left_out_of_the_verlet_list():
    """The list with carried grains is the plain list without exactly the pairs of two carried
    grains both above ``carried_above``, every other pair in the same order."""
    from granstat import kernels
    from granstat.engine import _grains, initial_gas

    params = PackingParams(n=300, width=12.0, gas_spacing=1.3)
    pos, vel, radius = initial_gas(params, np.random.default_rng(4))
    carried = pos[:, 1] > 10.0
    lists = {}
    for above, mask in ((np.inf, np.zeros(params.n, np.bool_)), (20.0, carried)):
        g = _grains(pos, vel * 10.0, radius, params)
        nb = kernels.verlet_buffers(params.n, 100 * params.n)
        k = kernels.build_neighbors(g, nb, params.width, params.skin, params.fast_skin, params.dt, params.e_star,
                                    np.empty(params.n), np.empty(params.n), mask, above)
        lists[above] = [(i, j) for i in range(params.n) for j in nb.j[nb.start[i]:nb.start[i + 1]]]
        assert len(lists[above]) == k
    rigid = carried & (pos[:, 1] > 20.0)
    kept = [(i, j) for i, j in lists[np.inf] if not (rigid[i] and rigid[j])]
    assert lists[20.0] == kept
    assert len(kept) < len(lists[np.inf]) - 50


def test_leaving_the_rigid_feed_out_of_the_verlet_list_changes_no_force():
    """At a fixed step a fed deposit with the pairs of carried grains left out of the list
    follows the trajectory with every pair listed to
    rounding, through more than a hundred releases; a released grain missing a partner would show as a
    difference of the order of an overlap."""
    from granstat import kernels
    from granstat.engine import _grains, _run, initial_feed, initial_gas, kernel_settings

    # a dense, hot gas and no margin: released grains hit carried ones all the time
    params = PackingParams(n=300, width=12.0, deposition="feed", gas_spacing=1.1, gas_speed=2.0)
    pos, vel, radius = initial_gas(params, np.random.default_rng(6))
    ends = {}
    for margin in (0.0, np.inf):
        feed, start = initial_feed(params, pos, vel)
        g = _grains(pos, start, radius, params)
        settings = kernel_settings(params, dt=params.dt, max_steps=int(2.3 / params.dt),  # 2.3 time units
                                   static_criterion=False)._replace(feed_rigid_margin=margin)
        state = kernels.new_state(params.dt, 0.0)
        assert _run(g, settings, state, 16 * params.n, feed) == kernels.Status.STEP_CAP
        ends[margin] = (np.column_stack([g.x % params.width, g.z, g.vx, g.vz]), int(state[0]["carried"]))
    (a, carried_a), (b, carried_b) = ends[0.0], ends[np.inf]
    assert carried_a == carried_b and 50 < params.n - carried_a < params.n - 50
    assert np.abs(a - b).max() < 1e-8


def test_the_release_levels_maximum_on_the_bits_is_the_maximum_of_the_doubles():
    """The feed's bookkeeping takes the release level's maximum as integers (it vectorises): of
    positive, negative, tiny, huge and infinite doubles, and of the level alone, it returns the
    largest value, the very same double."""
    from granstat import kernels

    rng = np.random.default_rng(7)
    for n in (0, 1, 2, 7, 100, 1001):
        for scale in (1e-310, 1e-3, 1.0, 1e300):
            rows = np.empty(n + 1)
            rows[:] = rng.normal(size=n + 1) * scale
            if n > 3:
                rows[rng.integers(n)] = rng.choice([np.inf, -np.inf, 0.0])
            expected = rows.max()
            got = kernels._max_as_ordered(rows, rows.view(np.int64), n)
            assert got == expected and np.signbit(got) == np.signbit(expected), (n, scale)
            assert rows[n] == expected
    rows = np.array([-3.0, -1.0, -2.0, -5.0])  # every row below zero: the ordering of negatives
    assert kernels._max_as_ordered(rows, rows.view(np.int64), 3) == -1.0


def test_the_feed_releases_the_same_grains_whatever_order_the_gas_is_indexed_in():
    """The stepping loop's test for releases stops at the first carried grain above the release
    level when the gas is indexed bottom-up (as ``initial_gas`` indexes it) and tests every grain
    otherwise: the same gas, shuffled, releases the same grains and follows the same trajectory
    (to the rounding of another order of the force sums)."""
    from granstat import kernels
    from granstat.engine import _grains, _run, initial_feed, initial_gas, kernel_settings

    params = PackingParams(n=300, width=12.0, deposition="feed", gas_spacing=1.5)
    pos, vel, radius = initial_gas(params, np.random.default_rng(6))
    ends = []
    for order in (np.arange(params.n), np.random.default_rng(0).permutation(params.n)):
        feed, start = initial_feed(params, pos[order], vel[order])
        g = _grains(pos[order], start, radius[order], params)
        settings = kernel_settings(params, dt=params.dt, max_steps=int(4.0 / params.dt), static_criterion=False)
        state = kernels.new_state(params.dt, 0.0)
        assert _run(g, settings, state, 16 * params.n, feed) == kernels.Status.STEP_CAP
        back = np.argsort(order)
        ends.append((np.column_stack([g.x % params.width, g.z, g.vx, g.vz])[back], feed.carried[back]))
    (a, carried_a), (b, carried_b) = ends
    assert 50 < params.n - carried_a.sum() < params.n - 50  # dozens of releases
    np.testing.assert_array_equal(carried_a, carried_b)
    assert np.abs(a - b).max() < 1e-6


def test_a_fed_deposit_comes_to_rest_in_force_balance_and_repeats_bit_for_bit():
    params = PackingParams(n=150, width=8.0, deposition="feed", feed_speed=4.0)
    a, b = make_packing(params, 4), make_packing(params, 4)
    assert net_force_residual(a).max() < params.force_tol
    assert a.attrs["deposition"] == "feed" and a.attrs["feed_speed"] == 4.0
    for key in ("position", "contact_pairs", "contact_force", "wall_force"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


_PACKING_DIGEST = """
import hashlib
from granstat.engine import PackingParams, make_packing
pk = make_packing(PackingParams(n=150, width=8.0, deposition="feed"), 11)
h = hashlib.sha256()
for a in (pk.position, pk.radius, pk.mass, pk.contact_pairs, pk.contact_force, pk.wall_force):
    h.update(a.tobytes())
print(h.hexdigest())
"""


def test_a_packing_is_the_same_bytes_whichever_simd_loops_numpy_picks():
    """numpy picks its loops by CPU (AVX-512, AVX2, SSE), and some of them (power, exp, log) round
    differently: a packing must not depend on which, since a last bit anywhere in a chaotic deposit
    ends in another packing.  Compared here with numpy's optional CPU features switched off; on a
    CPU with AVX-512 this is the comparison that matters."""
    import os
    import subprocess
    import sys

    plain = os.environ.copy()
    plain.pop("NPY_DISABLE_CPU_FEATURES", None)
    baseline = dict(plain, NPY_DISABLE_CPU_FEATURES="AVX512F AVX512CD AVX512_SKX AVX512_CLX AVX512_CNL "
                                                    "AVX512_ICL AVX512_SPR AVX2 FMA3 F16C AVX")
    digests = [subprocess.run([sys.executable, "-c", _PACKING_DIGEST], env=env, capture_output=True, text=True,
                              check=True).stdout.split()[-1] for env in (plain, baseline)]
    assert len(digests[0]) == 64 and digests[0] == digests[1]
