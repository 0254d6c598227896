"""The packing engine's numba kernels and the named structures they share.

:mod:`granstat.engine` holds the physics parameters and the Python API; this module holds the
compiled stepping loop it drives.  The design follows jax-md's minimisers: the loop reads
*immutable settings* (a typed named tuple of scalars, :class:`KernelSettings`) and advances a
*named mutable state* (a one-element record array of dtype :data:`KERNEL_STATE`), and returns a
:class:`Status` code, so that everything the loop knows survives a return and a call with the same
arguments continues where it stopped.

Structures
----------
* :class:`Grains` -- the per-particle arrays (positions, velocities, radius, mass, the Hertz
  prefactor of the wall contact); the kernels update positions and velocities in place.
* :class:`VerletList` -- a Verlet list in CSR form, each pair once, with per-pair constants
  (image shift, sum of radii, Hertz prefactor) and each particle's *reach*, how far it may move
  before the list must be rebuilt: half the skin, or for a particle moving faster than
  :data:`FALL_SPEED` at the rebuild the distance it moves in :data:`REACH_STEPS` steps, up to half
  of ``fast_skin`` (see :func:`build_neighbors`); for a grain of a gas that falls all at once, a
  reach measured from a common free fall (the *free-fall frame*).  The pairs of the particles
  re-listed since the last build (:func:`relist`) follow the rows.  The same
  structure holds the *contact list* compacted from it (:func:`contact_list`), on which the
  force loop runs.
* :class:`Cells`, :class:`Relisting` -- the cell list of the last build and the scratch with
  which :func:`relist` finds a particle's partners.
* :class:`Feed` -- the grains still carried down by the feed, the heights at which it took them,
  and the velocities they get when they are released (the ``feed`` deposition,
  :mod:`granstat.engine`).
* :class:`KernelSettings` -- every scalar the loop reads, derived from
  :class:`granstat.params.PackingParams` by :func:`granstat.engine.kernel_settings`.
* :data:`KERNEL_STATE` -- ``dt``, FIRE's ``alpha``, the last static measures, the step and phase
  counters, ``mid_step`` (an overflow of the Verlet list returned between drift and force), and
  ``stop``, which another thread sets to ask the loop to return (:data:`STOP_EVERY`).

Speed
-----
The force loop is bound by its two square roots and one division per contact: it gathers the
pairs' separations into contiguous rows and evaluates the contact law there without branches, so
that LLVM vectorises it (:func:`forces`).  Indices into the per-particle arrays are unsigned
(:class:`VerletList`), which spares numba's test for a negative index.  Neither changes a bit of
a trajectory (tested against the single branchy loop they replace).  The force loop runs on a
*contact list*, the pairs of the Verlet list that can touch within the next few steps, compacted
from it whenever a particle has moved further than its speed-dependent reach in it
(:func:`contact_list`): the Verlet list's skin, wide for falling grains so that the list is
rarely rebuilt, then costs one pass every few steps instead of three every step.  A pair left out
would have added ``+0.0`` and the pairs keep their order, so the forces are the same bits
(tested).  The grains the feed carries high above everything else are a block at the end of the
index range (a fed gas is indexed bottom-up) that every loop leaves out until the next rebuild
(:func:`run`); a carried grain's height is ``z_start - feed_drop`` whether it is frozen or not,
so when a frozen grain is brought up to date changes no bit either.

The ``fall`` deposition (a gas falling all at once) adds two things to the list, both changing
the order of the force sums and so the trajectory's last bits, not its forces (tested against
the plain list): the grains falling with the gas get their reach in a free-fall frame, where
they move at their gas velocities only (:func:`build_neighbors`), and a rebuild that a few
particles call for -- a grain striking the deposit, a grain struck -- re-lists only them
(:func:`relist`): a full build every few dozen steps becomes one every hundred or so.

Forces and the time step are documented in :mod:`granstat.engine`; the shared physics (the Hertz
prefactor, the reduced radius, the periodic minimum image) are the functions of
:mod:`granstat.units`, compiled into these kernels from the same source that the analysis runs
on arrays with numpy (IEEE-rounded operations only: the same bits).  All kernels are compiled
without ``fastmath`` and are single-threaded, so a trajectory is the same to the last bit on
every machine and core count.
"""

from __future__ import annotations

import enum
import math
from typing import NamedTuple

import numba
import numpy as np

from . import units

# the contact geometry of granstat.units, compiled from the same source: the same arithmetic as
# the analysis uses on arrays
minimum_image = numba.njit(cache=True, error_model="numpy")(units.minimum_image)
hertz_prefactor = numba.njit(cache=True, error_model="numpy")(units.hertz_prefactor)
reduced_radius = numba.njit(cache=True, error_model="numpy")(units.reduced_radius)


class Status(enum.IntEnum):
    """Exit codes of the stepping kernel :func:`run`."""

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
    STOPPED = 5
    """Asked to return (``stop`` of :data:`KERNEL_STATE` set by another thread while the kernel ran,
    which releases the GIL): the state is that of a whole step, but the loop's lists are not
    saved, so a call that continues from it is not the same trajectory to the bit."""


class Phase(enum.IntEnum):
    """What the stepping loop is doing."""

    MD = 0
    """Damped molecular dynamics (deposition and settling)."""
    FIRE = 1
    """FIRE relaxation of the conservative energy."""


# numba freezes module globals as compile-time constants
_GRAVITY = units.GRAVITY
_STATIC, _STEP_CAP, _NAN, _LEFT_BOX, _NB_OVERFLOW, _STOPPED = (int(v) for v in Status)
_PHASE_MD, _PHASE_FIRE = int(Phase.MD), int(Phase.FIRE)


class Grains(NamedTuple):
    """Per-particle arrays (float64, length N); ``x`` and ``z`` are centre positions."""

    x: np.ndarray
    z: np.ndarray
    vx: np.ndarray
    vz: np.ndarray
    radius: np.ndarray
    mass: np.ndarray
    kn_wall: np.ndarray
    """Hertz prefactor ``k_n`` of the particle's contact with the flat wall (``R_eff = r``)."""


class VerletList(NamedTuple):
    """Verlet list: the partners of ``i`` are ``j[start[i]:start[i + 1]]``, each pair listed once,
    and the ``n_tail[0]`` pairs from ``start[N]`` on, re-listed since (:func:`relist`)."""

    start: np.ndarray
    """Offsets of each particle's partners, ``uint64``."""
    j: np.ndarray
    """Partner indices, ``uint32``.  Both are unsigned because numba indexes an array with an
    unsigned index without the test for a negative (wrap-around) index: in the force loop the
    tests on ``j`` and on the pair slot ``k`` cost ~25 % (packings are the same bits either way)."""
    shift: np.ndarray
    """Periodic image shift in x added to ``x[j]``."""
    sum_radii: np.ndarray
    kn: np.ndarray
    """Hertz prefactor of the pair."""
    reach: np.ndarray
    """Per particle (length N): the displacement since the last build beyond which the list must
    be rebuilt.  A pair is listed if closer than ``r_i + r_j + reach_i + reach_j``, so a pair that
    is not listed cannot touch before one of the two has moved further than its reach."""
    i: np.ndarray
    """The particle each pair is listed under (``uint32``; ``i[k]`` is constant over
    ``start[i]:start[i + 1]``), for the force loop's flat passes over the pairs."""
    work: np.ndarray
    """Scratch of the force loop, shape ``(5, capacity)`` (:func:`forces`)."""
    n_live: np.ndarray
    """Shape (1,): the particles from ``n_live[0]`` on are *frozen* -- carried grains too far above
    everything else to have a partner, or be released, before the next rebuild -- and the force
    loop skips them (their force stays zero).  :func:`build_neighbors` sets it to N, :func:`run`
    lowers it (:func:`_frozen_from`)."""
    in_frame: np.ndarray
    """Per particle (length N, ``1.0`` or ``0.0``): whether its reach is measured in the
    *free-fall frame* (a grain falling with the gas, :func:`build_neighbors`) instead of the lab's."""
    frame: np.ndarray
    """Shape (2,): the free-fall frame's vertical velocity when the list was made and its
    *margin*, how far the frame may move relative to the lab before the list is stale (``inf``
    without a grain in the frame).  A pair of a grain in the frame and one in the lab is listed
    if closer than ``r_i + r_j + reach_i + reach_j + margin``."""
    n_tail: np.ndarray
    """Shape (1,): the pairs listed after the rows, ``i[k], j[k]`` for ``start[N] <= k <
    start[N] + n_tail[0]`` (:func:`relist`; zero after a build)."""


class Feed(NamedTuple):
    """The feed of the ``feed`` deposition: a carried grain moves down at ``feed_speed``, feels no
    force and is released -- gets its velocity ``(vx, vz - feed_speed)`` and from then on moves
    freely -- once it is below ``feed_height`` above the deposit's surface or is touched.

    A carried grain is at height ``z_start - feed_drop``, ``feed_drop`` (:data:`KERNEL_STATE`)
    being the distance the feed has moved, the sum of ``dt feed_speed`` over the steps.  The
    stepping loop leaves the grains high above everything else, from an index on, out of every
    loop until the next rebuild (:func:`run`): indexed bottom-up, as
    :func:`granstat.engine.initial_gas` indexes a fed gas, most of the feed is such a block."""

    carried: np.ndarray
    """Per particle (bool): still carried."""
    vx: np.ndarray
    vz: np.ndarray
    """The gas velocities a grain gets, on top of the feed's, when it is released."""
    z_start: np.ndarray
    """Per particle: the height at which the feed took it (``feed_drop = 0``)."""


def no_feed(n: int) -> Feed:
    """A :class:`Feed` that carries nothing (the whole gas falls from rest)."""
    return Feed(np.zeros(n, np.bool_), np.zeros(n), np.zeros(n), np.zeros(n))


class KernelSettings(NamedTuple):
    """Every scalar the stepping loop reads (units of :mod:`granstat.units`)."""

    width: float
    skin: float
    fast_skin: float
    """The longest skin of a pair: a particle moving faster than :data:`FALL_SPEED` at the rebuild
    reaches as far as it moves in :data:`REACH_STEPS` steps, up to ``fast_skin / 2`` (instead of
    ``skin / 2``)."""
    e_star: float
    damping_time: float
    """``A`` of the viscoelastic force law."""
    floor_damping_time: float
    """Time constant of the floor's tangential damping (0: none)."""
    dt_md: float
    """MD step: the fixed one, or the adaptive one's cap until a static check has measured the
    contacts present (the cap for the stiffest contact a packing can have)."""
    adaptive_dt: bool
    """MD step from the impacts the Verlet list allows and the contacts present (:func:`_adaptive_step`)."""
    collision_step_unit: float
    """Adaptive step of an impact: ``collision_step_unit * (m_eff^2 / (R_eff v))^{1/5}``, the
    pair's Hertz collision time over ``steps_per_collision``."""
    static_step_unit: float
    """The adaptive step's cap: ``static_step_unit * (k_n delta^{1/2} / m_eff)^{-1/2}`` of the
    stiffest contact present (:func:`stiffest_contact`)."""
    feed_speed: float
    """Speed at which the :class:`Feed` carries its grains down."""
    feed_height: float
    """Height above the deposit's surface at which the feed releases its grains."""
    feed_rigid_margin: float
    """Pairs of carried grains higher than this above the release level are left out of the
    Verlet list (they move rigidly; ``inf`` lists them all, as :func:`run` gives the same
    trajectory either way)."""
    free_fall_frame: bool
    """Measure the reach of the grains that fall with the gas from a common free fall
    (:func:`build_neighbors`): the ``fall`` deposition, whose gas falls all at once."""
    relist: bool
    """When a few particles have moved further than their reach, re-list them alone
    (:func:`relist`) instead of rebuilding the Verlet list."""
    fire: bool
    """The ``fire`` protocol: FIRE takes over once the deposit has settled."""
    settle_ke: float
    ke_tol: float
    force_tol: float
    hold_checks: int
    check_every: int
    max_steps: int
    z_ceiling: float
    fire_dt_max: float
    fire_dt_min: float
    fire_alpha0: float
    fire_f_inc: float
    fire_f_dec: float
    fire_f_alpha: float
    fire_n_min: int


KERNEL_STATE = np.dtype([
    ("dt", np.float64),
    ("alpha", np.float64),
    ("kinetic_energy", np.float64),
    ("force_residual", np.float64),
    ("steps", np.int64),
    ("phase", np.int64),
    ("hold", np.int64),
    ("n_positive", np.int64),
    ("rebuilds", np.int64),
    ("compactions", np.int64),
    ("relists", np.int64),
    ("frame_builds", np.int64),
    ("contact_steps", np.int64),
    ("fire_start", np.int64),
    ("fall_end", np.int64),
    ("mid_step", np.int64),
    ("carried", np.int64),
    ("release_level", np.float64),
    ("feed_drop", np.float64),
    ("dt_static", np.float64),
    ("stop", np.int64),
])
"""The stepping loop's mutable state (a record array of length 1): step ``dt``, FIRE's ``alpha``,
the last static measures (kinetic energy per particle, max force residual), the step counter,
the :class:`Phase`, the number of consecutive checks that held, FIRE's count of downhill steps,
the Verlet-list rebuilds (``frame_builds`` of them with a free-fall frame), its partial ones (:func:`relist`), the compactions of the contact list and the steps whose forces
ran on it (:func:`contact_list`), the step at which FIRE started, the first check at which no particle
fell faster than :data:`FALL_SPEED` (the end of the fall; a diagnostic), whether a call returned
between drift and force (:attr:`Status.NB_OVERFLOW`), the number of grains the :class:`Feed`
still carries, the height below which it releases them and the distance it has moved them, and
the adaptive MD step's cap from the contacts present at the last static check (``dt_static``),
and ``stop``: set to 1 by another thread, it makes :func:`run` return :attr:`Status.STOPPED` within
:data:`STOP_EVERY` steps."""

STOP_EVERY = 256
"""Steps between two reads of ``stop`` (:data:`KERNEL_STATE`) in :func:`run`: a few milliseconds
of a paper-size packing, so that a signal handled by the caller's thread stops the kernel at once."""


def new_state(dt: float, alpha: float) -> np.ndarray:
    """A fresh :data:`KERNEL_STATE` at step 0 in the MD phase, at the step ``dt`` (also the
    adaptive step's cap until the first static check)."""
    state = np.zeros(1, dtype=KERNEL_STATE)
    state[0]["dt"] = dt
    state[0]["alpha"] = alpha
    state[0]["kinetic_energy"] = np.inf
    state[0]["force_residual"] = np.inf
    state[0]["dt_static"] = dt
    return state


def verlet_buffers(n: int, capacity: int) -> VerletList:
    """Empty Verlet-list buffers for ``n`` particles and at most ``capacity`` pairs."""
    return VerletList(np.zeros(n + 1, np.uint64), np.zeros(capacity, np.uint32), np.zeros(capacity),
                      np.zeros(capacity), np.zeros(capacity), np.zeros(n), np.zeros(capacity, np.uint32),
                      np.zeros((5, capacity)), np.full(1, n, np.int64), np.zeros(n), np.array([0.0, np.inf]),
                      np.zeros(1, np.int64))


FALL_SPEED = math.sqrt(2.0 * units.GRAVITY)
"""Speed of a free fall through one diameter: the fall of the gas has ended at the first check
at which no particle falls faster (``fall_end`` of :data:`KERNEL_STATE`)."""

REACH_STEPS = 40
"""A fast particle's reach in the Verlet list is the distance it moves in this many steps at its
speed at the rebuild, between ``skin / 2`` and ``fast_skin / 2`` (:func:`build_neighbors`)."""


FRAME_MARGIN = 3.0
"""How far the free-fall frame may move relative to the lab, in mean diameters, before the
pairs of the two frames must be listed again (a full build; :func:`build_neighbors`)."""
FRAME_SPEED = 2.0 * FALL_SPEED
"""A grain moving within this speed of the free-fall frame falls with the gas (:func:`_free_fall_frame`)."""
FRAME_FALL = 4.0 * FALL_SPEED
"""The free-fall frame is used only while the gas falls faster than this: slower, a common
motion is rather that of a deposit (which may sink or bounce as a whole) than a free fall."""
FRAME_REACH = 0.5
"""The reach of a grain in the free-fall frame, in mean diameters (at least ``skin / 2``, at most
the longest reach): it moves in the frame at its gas velocity (:func:`build_neighbors`)."""


@numba.njit(cache=True, error_model="numpy")
def _top_of_open(z, carried, carried_above):
    """The highest centre of the grains that are not rigidly carried (above ``carried_above``):
    a rigid grain further above than a pair's cutoff has no partner."""
    z_open = -1e300
    for i in range(z.shape[0]):
        if not (carried[i] and z[i] > carried_above) and z[i] > z_open:
            z_open = z[i]
    return z_open


@numba.njit(inline="always")
def _list_pair(nb, k, i, j, shift, ri, rj, e_star):
    """Write the pair ``(i, j)`` with its image shift and constants into slot ``k`` of ``nb``."""
    nb.i[k] = i
    nb.j[k] = j
    nb.shift[k] = shift
    nb.sum_radii[k] = ri + rj
    nb.kn[k] = hertz_prefactor(e_star, reduced_radius(ri, rj))


@numba.njit(inline="always")
def _copy_pair(src, a, dst, k):
    """Copy pair ``a`` of the list ``src`` into slot ``k`` of ``dst``."""
    dst.i[k] = src.i[a]
    dst.j[k] = src.j[a]
    dst.shift[k] = src.shift[a]
    dst.sum_radii[k] = src.sum_radii[a]
    dst.kn[k] = src.kn[a]


@numba.njit(inline="always")
def _column_span(ix, k, x, cutoff, cw):
    """The columns of cells a scan from ``x`` in column ``ix`` visits: at most ``k`` to either
    side, and none wholly further than ``cutoff`` (columns of width ``cw``; may lie beyond the box)."""
    return max(ix - k, math.floor((x - cutoff) / cw)), min(ix + k, math.floor((x + cutoff) / cw))


@numba.njit(inline="always")
def _row_beyond(row_bottom, cell, z, cutoff):
    """Whether the row of cells ``row_bottom .. row_bottom + cell`` lies wholly further than
    ``cutoff`` from the height ``z``."""
    return max(row_bottom - z, z - (row_bottom + cell)) > cutoff


@numba.njit(inline="always")
def _cell_run(run, row, lo, hi, ncx, width):
    """The cells of columns ``lo..hi`` of the row of cells starting at cell ``row`` (``lo >= -ncx``,
    ``hi < 2 ncx``: at most one period beyond the box) as three runs of contiguous cells -- the
    columns wrapped from the left, those in the box, those wrapped from the right, in this
    order -- with their image shift: run ``run`` is the cells ``c0..c1`` (none if ``c1 < c0``)."""
    if run == 0:
        if lo >= 0:
            return row, row - 1, 0.0
        return row + lo + ncx, row + ncx - 1, -width
    if run == 1:
        return row + max(lo, 0), row + min(hi, ncx - 1), 0.0
    if hi < ncx:
        return row, row - 1, 0.0
    return row, row + hi - ncx, width


@numba.njit(cache=True, error_model="numpy")
def _free_fall_frame(g, nb, carried, cx, cz, ncx, ncz, cell, k_max, band):
    """Choose the grains of the free-fall frame (:func:`build_neighbors`); returns how many.

    The frame's velocity is vertical: the mean ``v_z`` of the free grains within
    :data:`FALL_SPEED` of the commonest fall speed (the fullest of the bins of width
    :data:`FALL_SPEED` of the ``v_z`` below ``-FALL_SPEED``, ``nb.frame[0]``), and there is a
    frame only if it falls faster than :data:`FRAME_FALL`.  A grain is in the frame
    (``nb.in_frame``) if it moves within :data:`FRAME_SPEED` of it and lies further than ``band``
    (the longest cutoff of a pair of the two frames) above the floor and, as far as the cells
    within ``band`` tell, from every grain that does not: a grain about to strike the deposit then
    stays in the lab frame, where its impact spends its own reach, not the frame's."""
    vx, vz, z, r = g.vx, g.vz, g.z, g.radius
    in_frame = nb.in_frame
    n = z.shape[0]
    nb.frame[0] = 0.0
    for i in range(n):
        in_frame[i] = 0.0
    v_low = 0.0
    for i in range(n):
        if not carried[i] and vz[i] < v_low:
            v_low = vz[i]
    nbins = int(-v_low / FALL_SPEED)  # bin b holds -(b + 1) FALL_SPEED <= v_z < -b FALL_SPEED
    if nbins < 2:
        return 0
    counts = np.zeros(nbins + 1, dtype=np.int64)
    for i in range(n):
        if not carried[i] and vz[i] < -FALL_SPEED:
            counts[min(int(-vz[i] / FALL_SPEED), nbins)] += 1
    fullest = 1
    for b in range(2, nbins + 1):
        if counts[b] > counts[fullest]:
            fullest = b
    v_mode = -(fullest + 0.5) * FALL_SPEED
    total = 0.0
    count = 0
    for i in range(n):
        if not carried[i] and abs(vz[i] - v_mode) < FALL_SPEED:
            total += vz[i]
            count += 1
    v_frame = total / count  # count >= counts[fullest] > 0
    if not v_frame < -FRAME_FALL:
        return 0
    # the grains that move with neither frame, counted per cell and per row of cells
    slow2 = FRAME_SPEED * FRAME_SPEED
    other = np.zeros(ncx * ncz, dtype=np.int32)
    other_rows = np.zeros(ncz + 1, dtype=np.int64)
    for i in range(n):
        dvz = vz[i] - v_frame
        if carried[i] or not vx[i] * vx[i] + dvz * dvz < slow2:
            other[cz[i] * ncx + cx[i]] += 1
            other_rows[cz[i] + 1] = 1
        elif z[i] - r[i] > band:
            in_frame[i] = 1.0  # a candidate, until the test of its neighbouring cells below
    for c in range(ncz):
        other_rows[c + 1] += other_rows[c]
    k_band = min(math.ceil(band / cell), k_max)
    n_frame = 0
    for i in range(n):
        if in_frame[i] == 0.0:
            continue
        lo = max(cz[i] - k_band, 0)
        hi = min(cz[i] + k_band, ncz - 1)
        near = False
        if other_rows[hi + 1] != other_rows[lo]:
            for jz in range(lo, hi + 1):
                if other_rows[jz + 1] == other_rows[jz]:
                    continue
                for d in range(-k_band, k_band + 1):
                    jx = cx[i] + d
                    if jx < 0:
                        jx += ncx
                    elif jx >= ncx:
                        jx -= ncx
                    if other[jz * ncx + jx] != 0:
                        near = True
                        break
                if near:
                    break
        if near:
            in_frame[i] = 0.0
        else:
            n_frame += 1
    if n_frame > 0:
        nb.frame[0] = v_frame
    return n_frame


class Cells(NamedTuple):
    """The cell list a Verlet list was built from (:func:`build_neighbors`), kept for
    :func:`relist`: the members of cell ``c`` are ``members[start[c]:start[c + 1]]`` (in
    descending index order), cells ``iz * ncx + ix``, the particles' cells ``cx, cz``, at their
    positions at the build."""

    start: np.ndarray
    members: np.ndarray
    cx: np.ndarray
    cz: np.ndarray
    geometry: np.ndarray
    """``z_lo`` (the bottom of the lowest row), the row height ``cell``, the column width ``cw``,
    ``ncx``, ``ncz``, ``r_max``, the longest reach allowed (``fast_skin / 2`` or shorter, in a
    narrow box), the widest scan in columns ``k_max``, the longest reach of any particle
    now (raised by :func:`relist`) and the reach of a grain in the free-fall frame."""
    frame_rows: np.ndarray
    """Shape ``(2, ncz + 1)``: per frame (0 the lab's, 1 the free fall's), the rows of cells that
    hold one of its grains, as a running count from the bottom (all zero without a free-fall
    frame): row ``iz`` holds one if ``frame_rows[f, iz + 1] > frame_rows[f, iz]``."""


@numba.njit(cache=True, error_model="numpy")
def build_neighbors(g, nb, width, skin, fast_skin, dt, e_star, x_ref, z_ref, carried, carried_above,
                    free_fall_frame=False):
    """Verlet list from a cell list (:func:`_build_neighbors`); returns the number of pairs, or -1
    if the buffers of ``nb`` are too small."""
    return _build_neighbors(g, nb, width, skin, fast_skin, dt, e_star, x_ref, z_ref, carried, carried_above,
                            free_fall_frame)[0]


@numba.njit(cache=True, error_model="numpy")
def _build_neighbors(g, nb, width, skin, fast_skin, dt, e_star, x_ref, z_ref, carried, carried_above,
                     free_fall_frame):
    """Verlet list from a cell list; periodic in x.

    Wraps ``x`` into [0, width) first and stores each pair's lateral image shift, so the list
    stays valid while no particle has moved further than its reach (:class:`VerletList`).
    Returns the number of pairs, or -1 if the buffers of ``nb`` are too small, and the
    :class:`Cells`.

    Reach: ``skin / 2``; for a particle moving faster than :data:`FALL_SPEED` (a *fast* one), the
    distance it moves in :data:`REACH_STEPS` steps of ``dt`` at its speed, at least ``skin / 2``
    and at most ``fast_skin / 2`` (shortened so that no scan wraps onto a column of cells twice).
    A falling gas otherwise triggers a rebuild every ``skin / 2`` of fall, however dilute it is;
    and a reach that grows with the speed spares the grains struck in the deposit, which move at a
    few diameters per time unit, a scan as wide as that of a grain falling at thirty.

    Cells have the size of the longest slow-pair cutoff, ``2 r_max + skin``, and are a counting
    sort: the members of each cell lie contiguously in *descending* index order, so the scan of
    a slow particle for slow partners ``j > i`` in a cell reads only its first members, as many as
    the cell has above ``i`` (counted down as ``i`` rises; no test of ``j`` ends the scan).  A pair
    with a fast particle is found from the one with the longer reach (of two equal reaches, the
    lower index), which scans the cells within its cutoff ``2 (r_max + reach_i)``, and is listed
    under it.  The pairs of each ``i`` come in a fixed order (cell offsets
    in z, then x, then descending ``j``), which fixes the summation order of the forces and so
    the trajectory, bit for bit; with no fast particle the list is that of a single skin.

    A pair of two grains of the :class:`Feed` (``carried``) that are both above ``carried_above``
    is not listed: the feed moves them rigidly, so they cannot touch while both are carried (the
    stepping loop rebuilds the list before either can be released, :func:`run`).  Pass no carried
    grain for a plain list.

    The free-fall frame (``free_fall_frame``): a gas that falls all at once moves, grain for grain,
    with a common free fall, and two of its grains approach each other only at their gas
    velocities.  The grains falling with the gas (:func:`_free_fall_frame`) then have the reach
    :data:`FRAME_REACH` measured from the frame, which starts at the gas's velocity at the rebuild
    and falls freely (:func:`run` follows it); they list their pairs among themselves (each under
    the lower index, from the cells within ``2 (r_max + FRAME_REACH)``), and their pairs with
    every grain of the lab frame -- found from their side, in the rows of cells within ``2 r_max
    + FRAME_REACH + max(reach) + margin`` that hold a lab grain -- with the frame's *margin*
    (:data:`FRAME_MARGIN`) added to the cutoff (``VerletList.frame``).  The list then holds while
    no grain has moved further than its reach in its frame and the frame no further than its
    margin, whatever the frame's motion: a frame that falls differently from a grain only makes
    that grain leave its reach sooner.  Without it every falling grain scans the wide cells of a
    fast one, and its pairs with its neighbours in the gas, listed at the fast reach, fill the
    force loop; and a grain of the gas leaves a reach measured in the lab within a few dozen
    steps, all of them at once.
    """
    x, z, vx, vz, r = g.x, g.z, g.vx, g.vz, g.radius
    reach = nb.reach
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
    slow_reach = 0.5 * skin
    fast_reach = 0.5 * fast_skin
    k_max = (ncx - 1) // 2  # the widest scan that does not wrap onto a column of cells twice
    if fast_reach > 0.5 * (k_max * cell - 2.0 * r_max):
        fast_reach = 0.5 * (k_max * cell - 2.0 * r_max)
        if not fast_reach > 1.001 * slow_reach:  # a box too narrow for a wider scan
            fast_reach = slow_reach
    fast_v2 = FALL_SPEED * FALL_SPEED
    span = REACH_STEPS * dt
    n_fast = 0
    for i in range(n):
        v2 = vx[i] * vx[i] + vz[i] * vz[i]
        reach[i] = slow_reach
        if fast_reach > slow_reach and v2 > fast_v2:
            reach[i] = min(max(span * math.sqrt(v2), slow_reach), fast_reach)
            if reach[i] > slow_reach:
                n_fast += 1
    ncell = ncx * ncz
    cell_start = np.zeros(ncell + 1, dtype=np.uint64)  # unsigned, as VerletList.start
    members = np.empty(n, dtype=np.uint32)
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
        cell_start[iz * ncx + ix + 1] += np.uint64(1)
    for c in range(ncell):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    for i in range(n - 1, -1, -1):
        c = cz[i] * ncx + cx[i]
        members[fill[c]] = i
        fill[c] += np.uint64(1)
    in_frame = nb.in_frame
    frame_reach = max(min(FRAME_REACH, fast_reach), slow_reach)
    margin = 0.0
    if free_fall_frame:
        # no scan may wrap onto a column of cells twice
        margin = min(FRAME_MARGIN, k_max * cell - (2.0 * r_max + frame_reach + fast_reach))
    n_frame = 0
    if margin > slow_reach:
        n_frame = _free_fall_frame(g, nb, carried, cx, cz, ncx, ncz, cell, k_max,
                                   2.0 * r_max + frame_reach + fast_reach + margin)
    elif nb.frame[1] < np.inf:  # the last build's frame
        for i in range(n):
            in_frame[i] = 0.0
        nb.frame[0] = 0.0
    nb.frame[1] = np.inf
    if n_frame > 0:
        nb.frame[1] = margin
        n_fast = 0
        for i in range(n):
            if in_frame[i] != 0.0:
                reach[i] = frame_reach
            elif reach[i] > slow_reach:
                n_fast += 1
    # the rows of cells that hold a grain of each frame (Cells.frame_rows)
    frame_rows = np.zeros((2, ncz + 1), dtype=np.int64)
    lab_reach = slow_reach
    if n_frame > 0:
        for i in range(n):
            if in_frame[i] == 0.0:
                frame_rows[0, cz[i] + 1] = 1
                if reach[i] > lab_reach:
                    lab_reach = reach[i]
            else:
                frame_rows[1, cz[i] + 1] = 1
        for f in range(2):
            for c in range(ncz):
                frame_rows[f, c + 1] += frame_rows[f, c]
    lab_rows = frame_rows[0]
    # widened against the rounding of the cell bounds, as fast_cutoff below
    cross_cutoff = (2.0 * r_max + frame_reach + lab_reach + margin) * (1.0 + 1e-12) + 1e-9
    k_cross = min(math.ceil(cross_cutoff / cell), k_max)
    frame_cutoff = (2.0 * (r_max + frame_reach)) * (1.0 + 1e-12) + 1e-9
    k_frame = min(math.ceil(frame_cutoff / cell), k_max)
    h_max = slow_reach
    for i in range(n):
        if reach[i] > h_max:
            h_max = reach[i]
    cells = Cells(cell_start, members, cx, cz,
                  np.array([z_lo, cell, cw, ncx, ncz, r_max, fast_reach, k_max, h_max, frame_reach]), frame_rows)
    nb.n_tail[0] = 0
    # above[c]: how many members of cell c have an index above the particle being scanned (the
    # first ones: a cell lists its members in descending order), kept as i rises
    above = np.empty(ncell, dtype=np.uint64)
    for c in range(ncell):
        above[c] = cell_start[c + 1] - cell_start[c]
    nb.n_live[0] = n
    z_open = _top_of_open(z, carried, carried_above)
    beyond = r_max + fast_reach  # the longest reach (fast_reach >= slow_reach)
    cap = nb.j.shape[0]
    k = 0
    for i in range(n):
        nb.start[i] = k
        above[cz[i] * ncx + cx[i]] -= np.uint64(1)
        xi = x[i]
        zi = z[i]
        ri = r[i]
        reach_i = reach[i]
        fast_i = reach_i > slow_reach
        rigid_i = carried[i] and zi > carried_above
        if rigid_i and zi - z_open > ri + reach_i + beyond:
            continue
        if in_frame[i] != 0.0:
            # falling with the gas: the members j > i of the frame within 2 (r_max + frame_reach)
            lo, hi = _column_span(cx[i], k_frame, xi, frame_cutoff, cw)
            for jz in range(max(cz[i] - k_frame, 0), min(cz[i] + k_frame, ncz - 1) + 1):
                if _row_beyond(z_lo + jz * cell, cell, zi, frame_cutoff):
                    continue
                row = jz * ncx
                for run in range(3):
                    c0, c1, shift = _cell_run(run, row, lo, hi, ncx, width)
                    for a in range(cell_start[c0], cell_start[c1 + 1]):
                        j = members[a]
                        if j <= i or in_frame[j] == 0.0:
                            continue  # listed under j, or a lab grain: the scan below
                        dx = x[j] + shift - xi
                        dz = z[j] - zi
                        rc = ri + r[j] + (reach_i + reach[j])
                        if dx * dx + dz * dz < rc * rc:
                            if k >= cap:
                                return -1, cells
                            _list_pair(nb, k, i, j, shift, ri, r[j], e_star)
                            k += 1
            # and every lab grain within the cross cutoff, in the rows that hold one
            lo_row = max(cz[i] - k_cross, 0)
            hi_row = min(cz[i] + k_cross, ncz - 1)
            if lab_rows[hi_row + 1] == lab_rows[lo_row]:
                continue
            lo, hi = _column_span(cx[i], k_cross, xi, cross_cutoff, cw)
            for jz in range(lo_row, hi_row + 1):
                if lab_rows[jz + 1] == lab_rows[jz]:
                    continue
                if _row_beyond(z_lo + jz * cell, cell, zi, cross_cutoff):
                    continue
                row = jz * ncx
                for run in range(3):
                    c0, c1, shift = _cell_run(run, row, lo, hi, ncx, width)
                    for a in range(cell_start[c0], cell_start[c1 + 1]):
                        j = members[a]
                        if in_frame[j] != 0.0:
                            continue
                        dx = x[j] + shift - xi
                        dz = z[j] - zi
                        rc = ri + r[j] + (reach_i + reach[j] + margin)
                        if dx * dx + dz * dz < rc * rc:
                            if k >= cap:
                                return -1, cells
                            _list_pair(nb, k, i, j, shift, ri, r[j], e_star)
                            k += 1
            continue
        if not fast_i:
            # cell by cell, the members j > i of each
            plain = n_fast == 0 and n_frame == 0 and not rigid_i
            for dzc in range(-1, 2):
                jz = cz[i] + dzc
                if jz < 0 or jz >= ncz:
                    continue
                row = jz * ncx
                for run in range(3):
                    jx = cx[i] - 1 + run
                    shift = 0.0
                    if jx < 0:
                        jx += ncx
                        shift = -width
                    elif jx >= ncx:
                        jx -= ncx
                        shift = width
                    c = row + jx
                    for a in range(cell_start[c], cell_start[c] + above[c]):
                        j = members[a]
                        if not plain:
                            if reach[j] > slow_reach or in_frame[j] != 0.0:
                                continue  # listed under the fast j, or under j in the free-fall frame
                            if rigid_i and carried[j] and z[j] > carried_above:
                                continue  # moved together by the feed
                        dx = x[j] + shift - xi
                        dz = z[j] - zi
                        rc = ri + r[j] + (reach_i + reach[j])
                        if dx * dx + dz * dz < rc * rc:
                            if k >= cap:
                                return -1, cells
                            _list_pair(nb, k, i, j, shift, ri, r[j], e_star)
                            k += 1
            continue
        # a fast particle lists its pairs with every particle of a shorter reach (and with those
        # of the same reach above it), all within 2 (r_max + reach_i): it scans the cells within
        # that cutoff, each row as runs of contiguous members: the cells wrapped to the left, those
        # within the box, those wrapped to the right (the same order as cell by cell); a row
        # further from i than the cutoff holds no partner and is skipped, and so is a column of
        # cells, which leaves the list and its order as they are
        k_fast = min(math.ceil((2.0 * r_max + 2.0 * reach_i) / cell), k_max)
        # widened against the rounding of the cell bounds (a grain may lie an ulp outside the row
        # it is sorted into)
        fast_cutoff = (2.0 * (r_max + reach_i)) * (1.0 + 1e-12) + 1e-9
        lo, hi = _column_span(cx[i], k_fast, xi, fast_cutoff, cw)
        for dzc in range(-k_fast, k_fast + 1):
            jz = cz[i] + dzc
            if jz < 0 or jz >= ncz:
                continue
            if _row_beyond(z_lo + jz * cell, cell, zi, fast_cutoff):
                continue
            row = jz * ncx
            for run in range(3):
                c0, c1, shift = _cell_run(run, row, lo, hi, ncx, width)
                for a in range(cell_start[c0], cell_start[c1 + 1]):
                    j = members[a]
                    # every partner of a shorter reach, and those of the same reach j > i (not
                    # one in the free-fall frame: it lists its pairs with the lab)
                    if reach[j] > reach_i or (reach[j] == reach_i and j <= i) or in_frame[j] != 0.0:
                        continue
                    if rigid_i and carried[j] and z[j] > carried_above:
                        continue  # moved together by the feed
                    dx = x[j] + shift - xi
                    dz = z[j] - zi
                    rc = ri + r[j] + (reach_i + reach[j])
                    if dx * dx + dz * dz < rc * rc:
                        if k >= cap:
                            return -1, cells
                        _list_pair(nb, k, i, j, shift, ri, r[j], e_star)
                        k += 1
    nb.start[n] = k
    return k, cells


RELIST_MAX = 64
"""A rebuild of the Verlet list re-lists only the particles that have moved further than their
reach (:func:`relist`) if there are at most this many, and while the particles re-listed since
the last full build are at most a quarter of all (:func:`run`)."""


class Relisting(NamedTuple):
    """Scratch of :func:`relist`, kept by the stepping loop between two full builds.

    The pairs of a particle are found in its row, through ``by_partner`` (the rows' pairs
    counting-sorted by partner, made at the first re-listing after a build) and, for the pairs
    listed after the rows, in a chain through ``tail_next`` from ``tail_head``."""

    by_partner_start: np.ndarray
    """Length N + 1: the pairs of the rows whose partner ``j`` is ``q`` are
    ``by_partner[by_partner_start[q]:by_partner_start[q + 1]]``."""
    by_partner: np.ndarray
    """Pair slots of the rows, sorted by partner."""
    tail_head: np.ndarray
    """Per particle: its first pair after the rows (index from ``start[N]``), or -1."""
    tail_next: np.ndarray
    """Per pair after the rows, ``2 t`` for its particle ``i`` and ``2 t + 1`` for ``j``: the next
    pair of that particle, or -1."""
    mark: np.ndarray
    """Per particle: the ``stamp`` of the last particle re-listed that it is a partner of."""
    relisted: np.ndarray
    """The particles re-listed since the last build, in the order of their first re-listing
    (``counts[0]`` of them)."""
    is_relisted: np.ndarray
    counts: np.ndarray
    """``[particles re-listed, stamp, whether by_partner is made, whether the last call took a
    grain out of the free-fall frame]``."""


@numba.njit(cache=True, error_model="numpy")
def relisting_buffers(n, capacity):
    """Empty :class:`Relisting` scratch for ``n`` particles and a Verlet list of ``capacity`` pairs."""
    return Relisting(np.zeros(n + 1, np.int64), np.zeros(capacity, np.int64), np.full(n, -1, np.int64),
                     np.full(2 * capacity, -1, np.int64), np.full(n, -1, np.int64), np.zeros(n, np.int64),
                     np.zeros(n, np.bool_), np.zeros(4, np.int64))


@numba.njit(cache=True, error_model="numpy")
def _fresh_relisting(nb, rl, n):
    """Reset ``rl`` after a full build: no particle re-listed, no pair after the rows, and the
    rows' pairs sorted by partner."""
    for a in range(rl.counts[0]):
        rl.is_relisted[rl.relisted[a]] = False
    rl.counts[0] = 0
    for q in range(n + 1):
        rl.by_partner_start[q] = 0
    for q in range(n):
        rl.tail_head[q] = -1
    npairs = nb.start[n]
    for k in range(npairs):
        rl.by_partner_start[nb.j[k] + 1] += 1
    for q in range(n):
        rl.by_partner_start[q + 1] += rl.by_partner_start[q]
    fill = rl.by_partner_start[:-1].copy()
    for k in range(npairs):
        q = nb.j[k]
        rl.by_partner[fill[q]] = k
        fill[q] += 1
    rl.counts[2] = 1


@numba.njit(cache=True, error_model="numpy")
def _list_tail_pair(nb, rl, i, j, shift, ri, rj, e_star):
    """Append the pair ``(i, j)`` after the rows and chain it to both; ``False`` if full."""
    n = rl.tail_head.shape[0]
    t = nb.n_tail[0]
    k = nb.start[n] + t
    if k >= nb.j.shape[0]:
        return False
    _list_pair(nb, k, i, j, shift, ri, rj, e_star)
    rl.tail_next[2 * t] = rl.tail_head[i]
    rl.tail_head[i] = t
    rl.tail_next[2 * t + 1] = rl.tail_head[j]
    rl.tail_head[j] = t
    nb.n_tail[0] = t + 1
    return True


@numba.njit(cache=True, error_model="numpy")
def relist(g, nb, cells, rl, over, n_over, x_ref, z_ref, dt, skin, width, e_star, frame_vz, frame_dz):
    """Re-list the particles ``over[:n_over]`` (ascending), which have moved further than their
    reach, instead of rebuilding the whole Verlet list; returns ``False`` -- and a full build is
    due -- if a buffer is full or a scan would be wider than the cells allow.

    The list holds every pair closer than ``r_i + r_j + reach_i + reach_j`` (plus the free-fall
    frame's margin for a pair of the two frames, :func:`build_neighbors`) at the particles'
    *reference* positions ``x_ref, z_ref``, their positions when they were last listed, in their
    frames, so a pair that is not listed cannot touch while each particle is within its reach of
    its reference.  Re-listing ``s`` keeps that: its reference becomes its position now -- in the
    free-fall frame, which falls at ``frame_vz`` and has fallen ``frame_dz`` since the build, if
    it was in it and still moves within :data:`FRAME_SPEED` of it (its reach stays
    :data:`FRAME_REACH`), else in the lab frame with its reach set from its speed as at a build
    (``rl.counts[3]`` says whether a grain left the frame) -- and every pair it
    makes under the rule at the new reference -- with the
    particles in the cells of the build at their references, and with those re-listed since,
    explicitly -- that is not listed yet is added after the rows (``nb.n_tail``).  A pair listed
    before stays (it adds ``+0.0`` while apart), so each pair is listed once.  Deterministic: the
    same state gives the same list, in the same order."""
    x, z, vx, vz, r = g.x, g.z, g.vx, g.vz, g.radius
    n = x.shape[0]
    geo = cells.geometry
    z_lo, cell, cw = geo[0], geo[1], geo[2]
    ncx, ncz = int(geo[3]), int(geo[4])
    r_max, fast_reach, k_max = geo[5], geo[6], int(geo[7])
    slow_reach = 0.5 * skin
    in_frame = nb.in_frame
    reach = nb.reach
    margin = nb.frame[1]
    cross = margin if margin < np.inf else 0.0  # no grain in the frame: no pair of two frames
    if rl.counts[2] == 0:
        _fresh_relisting(nb, rl, n)
    fast_v2 = FALL_SPEED * FALL_SPEED
    span = REACH_STEPS * dt
    tail_max = max(nb.start[n] // 4, 64)  # beyond it the force loop would pay more than a build
    rl.counts[3] = 0
    for a in range(n_over):
        s = over[a]
        if (rl.counts[0] >= n // 4 and not rl.is_relisted[s]) or nb.n_tail[0] > tail_max:
            return False
        xs = x[s]
        zs = z[s]
        h = slow_reach
        dvz = vz[s] - frame_vz
        if in_frame[s] != 0.0 and vx[s] * vx[s] + dvz * dvz < FRAME_SPEED * FRAME_SPEED:
            zs -= frame_dz  # still falling with the gas: its reference in the frame
            h = geo[9]
        else:
            if in_frame[s] != 0.0:
                rl.counts[3] = 1
            in_frame[s] = 0.0
            v2 = vx[s] * vx[s] + vz[s] * vz[s]
            if fast_reach > slow_reach and v2 > fast_v2:
                h = min(max(span * math.sqrt(v2), slow_reach), fast_reach)
        frame_s = in_frame[s]
        reach[s] = h
        if h > geo[8]:
            geo[8] = h
        cutoff = (2.0 * r_max + h + geo[8] + cross) * (1.0 + 1e-12) + 1e-9
        # a partner in the frame of s is closer than this, without the margin: a row of cells
        # that holds no grain of the other frame is scanned within it
        own_cutoff = (2.0 * r_max + h + geo[8]) * (1.0 + 1e-12) + 1e-9
        other_rows = cells.frame_rows[0 if frame_s != 0.0 else 1]
        k_scan = math.ceil(cutoff / cell)
        if k_scan > k_max:
            return False
        x_ref[s] = xs
        z_ref[s] = zs
        if not rl.is_relisted[s]:
            rl.is_relisted[s] = True
            rl.relisted[rl.counts[0]] = s
            rl.counts[0] += 1
        # mark the partners s has
        rl.counts[1] += 1
        stamp = rl.counts[1]
        for k in range(nb.start[s], nb.start[s + 1]):
            rl.mark[nb.j[k]] = stamp
        for b in range(rl.by_partner_start[s], rl.by_partner_start[s + 1]):
            rl.mark[nb.i[rl.by_partner[b]]] = stamp
        t = rl.tail_head[s]
        tail = nb.start[n]
        while t >= 0:
            if nb.i[tail + t] == s:
                rl.mark[nb.j[tail + t]] = stamp
                t = rl.tail_next[2 * t]
            else:
                rl.mark[nb.i[tail + t]] = stamp
                t = rl.tail_next[2 * t + 1]
        rl.mark[s] = stamp
        rs = r[s]
        # its reference in the box, and the whole periods between (the cells' frame)
        m = math.floor(xs / width)
        xw = xs - m * width
        period = m * width
        ix = min(max(int(xw / cw), 0), ncx - 1)
        iz = int(math.floor((zs - z_lo) / cell))
        lo, hi = _column_span(ix, k_scan, xw, cutoff, cw)
        lo_own, hi_own = _column_span(ix, k_scan, xw, own_cutoff, cw)
        for jz in range(max(iz - k_scan, 0), min(iz + k_scan, ncz - 1) + 1):
            if _row_beyond(z_lo + jz * cell, cell, zs, cutoff):
                continue
            c_lo, c_hi = lo, hi
            if other_rows[jz + 1] == other_rows[jz]:
                if _row_beyond(z_lo + jz * cell, cell, zs, own_cutoff):
                    continue
                c_lo, c_hi = lo_own, hi_own
            row = jz * ncx
            for run in range(3):
                c0, c1, shift = _cell_run(run, row, c_lo, c_hi, ncx, width)
                for c in range(cells.start[c0], cells.start[c1 + 1]):
                    j = cells.members[c]
                    if rl.mark[j] == stamp or rl.is_relisted[j]:
                        continue  # listed already, or re-listed: its reference is not in the cells
                    dx = x_ref[j] + shift - xw
                    dz = z_ref[j] - zs
                    rc = rs + r[j] + (h + reach[j])
                    if in_frame[j] != frame_s:
                        rc += cross
                    if dx * dx + dz * dz < rc * rc:
                        if not _list_tail_pair(nb, rl, s, j, shift + period, rs, r[j], e_star):
                            return False
                        rl.mark[j] = stamp
        for b in range(rl.counts[0]):
            j = rl.relisted[b]
            dz = z_ref[j] - zs
            # rc <= cutoff: a grain further in height than that is no partner, and the test
            # spares the image shift's division of most of them
            if rl.mark[j] == stamp or abs(dz) >= cutoff:
                continue
            dxi = x_ref[j] - xs
            shift = -width * math.floor(dxi / width + 0.5)
            dx = dxi + shift
            rc = rs + r[j] + (h + reach[j])
            if in_frame[j] != frame_s:
                rc += cross
            if dx * dx + dz * dz < rc * rc:
                if not _list_tail_pair(nb, rl, s, j, shift, rs, r[j], e_star):
                    return False
                rl.mark[j] = stamp
    return True


CONTACT_SKIN = 0.05
"""Skin of the contact list of a slow particle (:func:`contact_list`), in mean diameters."""
CONTACT_STEPS = 8
"""A moving particle's reach in the contact list is the distance it moves in this many steps at
its speed at the compaction (at least ``CONTACT_SKIN / 2``, at most its Verlet-list reach)."""
CONTACT_FRACTION = 0.6
"""The contact list is used only if it keeps fewer than this fraction of the Verlet list's pairs:
in a pile most listed pairs touch (~80 %), and compacting would cost more than it spares."""
CONTACT_RETEST = 8
"""After a compaction that was not worth it, the stepping loop compacts again at every
``CONTACT_RETEST``-th rebuild only (:func:`run`)."""


@numba.njit(cache=True, error_model="numpy")
def contact_buffers(nb):
    """An empty contact list for the Verlet list ``nb``: the same buffers, sharing its scratch."""
    n = nb.reach.shape[0]
    cap = nb.j.shape[0]
    return VerletList(np.zeros(n + 1, np.uint64), np.zeros(cap, np.uint32), np.zeros(cap), np.zeros(cap),
                      np.zeros(cap), np.zeros(n), np.zeros(cap, np.uint32), nb.work, np.full(1, n, np.int64),
                      nb.in_frame, np.array([0.0, np.inf]), np.zeros(1, np.int64))


@numba.njit(cache=True, error_model="numpy")
def contact_list(g, nb, near, dt, x_near, z_near, near2, frame_vz=0.0):
    """Compact the Verlet list ``nb`` into the contact list ``near``: the pairs that can touch
    before some particle has moved further than its reach in ``near`` (:data:`CONTACT_STEPS`,
    :data:`CONTACT_SKIN`); the positions at which it was made go into ``x_near, z_near`` and the
    squared reaches into ``near2``.  Returns whether the force loop should run on it: if it keeps
    :data:`CONTACT_FRACTION` of the pairs or more, ``near2`` is set to ``inf`` (it never goes
    stale) and the force loop runs on ``nb`` until the next rebuild.

    The Verlet list of a dilute or falling gas holds many more pairs that are still far apart (a
    skin of 0.3, and of 2 for a falling grain) than pairs that touch.  The pairs keep their order,
    and a pair of the Verlet list that does not touch adds ``+0.0`` to every sum (no partial sum
    of a force is ever ``-0.0``), so the forces are the same to the bit on either list (tested),
    and which list the loop runs on changes nothing but the time.

    A grain of the free-fall frame (``nb.in_frame``, :func:`build_neighbors`) has its reach from
    its speed relative to the frame, which falls at ``frame_vz`` now, and a pair of the two frames
    the contact list's margin, as far as the frame moves in :data:`CONTACT_STEPS` steps (at most
    the Verlet list's), added to its cutoff (``near.frame``)."""
    x, z, vx, vz = g.x, g.z, g.vx, g.vz
    n = x.shape[0]
    h = near.reach
    h_min = 0.5 * CONTACT_SKIN
    in_frame = nb.in_frame
    for i in range(n):
        vzi = vz[i] - in_frame[i] * frame_vz  # - 0.0 in the lab frame: the same bits
        hi = CONTACT_STEPS * dt * math.sqrt(vx[i] * vx[i] + vzi * vzi)
        hi = min(max(hi, h_min), nb.reach[i])
        h[i] = hi
        near2[i] = hi * hi
        x_near[i] = x[i]
        z_near[i] = z[i]
    margin = nb.frame[1]
    if margin < np.inf:
        margin = min(max(CONTACT_STEPS * dt * abs(frame_vz), h_min), margin)
    near.frame[0] = frame_vz
    near.frame[1] = margin
    k = 0
    for i in range(n):
        near.start[i] = k
        xi = x[i]
        zi = z[i]
        hi = h[i]
        fi = in_frame[i]
        for a in range(nb.start[i], nb.start[i + 1]):
            j = nb.j[a]
            dx = x[j] + nb.shift[a] - xi
            dz = z[j] - zi
            rc = nb.sum_radii[a] + (hi + h[j])
            if fi != in_frame[j]:
                rc += margin
            if dx * dx + dz * dz < rc * rc:
                _copy_pair(nb, a, near, k)
                k += 1
    near.start[n] = k
    near.n_live[0] = nb.n_live[0]
    # the re-listed pairs after the rows (relist), also in their order
    tail = nb.start[n]
    for a in range(tail, tail + nb.n_tail[0]):
        i = nb.i[a]
        j = nb.j[a]
        dx = x[j] + nb.shift[a] - x[i]
        dz = z[j] - z[i]
        rc = nb.sum_radii[a] + (h[i] + h[j])
        if in_frame[i] != in_frame[j]:
            rc += margin
        if dx * dx + dz * dz < rc * rc:
            _copy_pair(nb, a, near, k)
            k += 1
    near.n_tail[0] = k - near.start[n]
    if k >= CONTACT_FRACTION * (tail + nb.n_tail[0]):
        for i in range(n):
            near2[i] = np.inf  # not worth it: the Verlet list until the next rebuild
        near.frame[1] = np.inf
        return False
    return True


@numba.njit(cache=True, error_model="numpy")
def _extend_contacts(nb, near, tail_from):
    """Append the pairs :func:`relist` added to ``nb`` from its ``tail_from``-th pair after the
    rows to the contact list ``near``, all of them: a pair that is kept although it cannot touch
    before the next compaction adds ``+0.0``, and the pairs ``near`` left out still cannot touch
    before it."""
    n = nb.reach.shape[0]
    k = near.start[n] + near.n_tail[0]
    for a in range(nb.start[n] + tail_from, nb.start[n] + nb.n_tail[0]):
        _copy_pair(nb, a, near, k)
        k += 1
    near.n_tail[0] = k - near.start[n]


@numba.njit(cache=True, error_model="numpy")
def forces(g, nb, a_damp, a_floor, fx, fz):
    """Total force (contacts, wall, gravity) on every particle, into ``fx, fz``.

    With ``a_damp = a_floor = 0`` this is the elastic force plus gravity, the
    quantity whose balance defines a static packing; ``a_floor`` is the time
    constant of the floor's tangential damping ``-k_n delta^{1/2} a_floor v_x``.

    Three passes, so that the square roots and the division of the contact law, which bound
    the loop, run as many pairs at a time as the CPU's vectors hold (four with AVX2, eight with
    AVX-512; IEEE-exact either way, so the same bits): gather each pair's separation and relative
    velocity into ``nb.work`` (:func:`_pair_separations`), the contact law on those contiguous
    rows without branches (:func:`_pair_forces`), and the sums per particle in the order of the
    Verlet list (:func:`_sum_pair_forces`).  Each force is the same expression as in a single
    branchy loop and is summed in the same order, so the trajectory is the same to the bit; a pair
    that does not touch adds ``+0.0``, which changes no sum.
    """
    npairs = nb.start[g.x.shape[0]] + nb.n_tail[0]
    w = nb.work
    _pair_separations(g.x, g.z, g.vx, g.vz, nb.i, nb.j, nb.shift, npairs, w[0], w[1], w[2], a_damp != 0.0)
    _pair_forces(w[0], w[1], w[2], nb.sum_radii, nb.kn, a_damp, npairs, w[3], w[4])
    _sum_pair_forces(g.z, g.vx, g.vz, g.radius, g.mass, g.kn_wall, nb.start, nb.j, w[3], w[4], a_damp, a_floor,
                     nb.n_live[0], fx, fz)
    if nb.n_tail[0] > 0:
        _sum_tail_forces(nb.start[g.x.shape[0]], nb.n_tail[0], nb.i, nb.j, w[3], w[4], fx, fz)


@numba.njit(cache=True, error_model="numpy")
def _pair_separations(x, z, vx, vz, pi, pj, shift, npairs, dx, dz, approach, damped):
    """Per pair ``k``: ``x_j - x_i`` (with the image shift), ``z_j - z_i`` and, if ``damped``,
    ``(v_j - v_i) . (x_j - x_i)``, the rate of separation times the distance (without damping
    the contact law does not read it).  One row for the relative velocity instead of two spares
    the loops a store and two loads a pair; the product is the contact law's own expression, so
    the bits are the same."""
    for k in range(npairs):
        i = pi[k]
        j = pj[k]
        dxk = x[j] + shift[k] - x[i]
        dzk = z[j] - z[i]
        dx[k] = dxk
        dz[k] = dzk
        if damped:
            approach[k] = (vx[j] - vx[i]) * dxk + (vz[j] - vz[i]) * dzk


@numba.njit(cache=True, error_model="numpy")
def _pair_forces(dx, dz, approach, sum_radii, kn, a_damp, npairs, fxk, fzk):
    """Per pair: the force on ``j`` by ``i``, ``F_n n`` with ``F_n = k_n delta^{1/2} (delta - A
    d(delta)/dt)`` clipped at zero (module :mod:`granstat.engine`), and ``+0.0`` for a pair that
    does not overlap.  Branch-free within the loop, so that it vectorises; with ``a_damp = 0``
    (FIRE, the static measures) the relative velocity is not read, which gives the same bits
    (``delta - 0 vn = delta``) and spares a sixth of the force loop's time."""
    damped = a_damp != 0.0
    for k in range(npairs):
        dxk = dx[k]
        dzk = dz[k]
        d2 = dxk * dxk + dzk * dzk
        s = sum_radii[k]
        d = math.sqrt(d2)
        inv_d = 1.0 / d  # one division: n = (dx, dz) / d
        delta = s - d if d2 < s * s else 0.0
        elastic = kn[k] * math.sqrt(max(delta, 0.0))
        if damped:
            # rate of overlap growth: d(delta)/dt = -(v_j - v_i) . n
            vn = approach[k] * inv_d
            fn = elastic * (delta - a_damp * vn)
        else:
            fn = elastic * delta
        f = max(fn, 0.0) * inv_d  # F_n n = f (dx, dz)
        fxk[k] = f * dxk
        fzk[k] = f * dzk


@numba.njit(cache=True, error_model="numpy")
def _sum_pair_forces(z, vx, vz, r, m, kn_wall, start, pj, fxk, fzk, a_damp, a_floor, n_live, fx, fz):
    """The pair forces summed per particle in the order of the Verlet list (which fixes the
    trajectory bit for bit), plus the wall and gravity; zero on the frozen particles."""
    for i in range(z.shape[0]):
        fx[i] = 0.0
        fz[i] = 0.0
    for i in range(n_live):
        fxi = 0.0
        fzi = -m[i] * _GRAVITY
        for k in range(start[i], start[i + 1]):
            j = pj[k]
            fxi -= fxk[k]
            fzi -= fzk[k]
            fx[j] += fxk[k]
            fz[j] += fzk[k]
        delta = r[i] - z[i]
        if delta > 0.0:
            fn = kn_wall[i] * math.sqrt(delta) * (delta - a_damp * vz[i])
            if fn > 0.0:
                fzi += fn
            if a_floor > 0.0:
                fxi -= kn_wall[i] * math.sqrt(delta) * a_floor * vx[i]
        fx[i] += fxi
        fz[i] += fzi


@numba.njit(cache=True, error_model="numpy")
def _sum_tail_forces(tail, n_tail, pi, pj, fxk, fzk, fx, fz):
    """Add the forces of the re-listed pairs after the rows (:func:`relist`), in their order."""
    for k in range(tail, tail + n_tail):
        i = pi[k]
        j = pj[k]
        fx[i] -= fxk[k]
        fz[i] -= fzk[k]
        fx[j] += fxk[k]
        fz[j] += fzk[k]


@numba.njit(cache=True, error_model="numpy")
def collision_weights(g):
    """Per particle, ``(R_eff / m_eff^2)^2`` of a pair of two such grains: with masses as the cube
    of the radius, no pair has a larger one than its smaller grain with itself (at a radius ratio
    ``t = r_j / r_i >= 1`` it is ``t / (1 + t) (1 + t^{-3})^2 / 2 <= 1`` of it), so this is the
    bound :func:`shortest_collision` tests a pair against before it computes the pair's own."""
    r, m = g.radius, g.mass
    w = np.empty(r.shape[0])
    for i in range(r.shape[0]):
        wi = 0.5 * r[i] * (2.0 / m[i]) * (2.0 / m[i])
        w[i] = wi * wi
    return w


@numba.njit(cache=True, error_model="numpy")
def shortest_collision(g, nb, inv_m, bound, horizon):
    """The impact with the shortest Hertz collision time that the coming steps can see, the
    adaptive time step's input: the largest ``Q = v^2 (R_eff / m_eff^2)^2`` (the collision time
    goes as ``Q^{-1/10}``; :func:`_adaptive_step`) over the pairs of the Verlet list (a pair not
    in the list cannot touch before the next rebuild) that touch or are closer than ``horizon v``,
    ``v = |v_j - v_i|`` and ``R_eff``, ``m_eff`` the pair's reduced radius and mass, and over the
    particles closer to the wall than ``horizon |v_z|`` and moving down (``R_eff = r``,
    ``m_eff = m``).  ``0`` if none.  A pair is tested only if it could beat the largest ``Q`` so
    far at the larger of its two grains' ``bound`` (:func:`collision_weights`).  The rows are taken
    from the last down: a fed gas is indexed bottom-up (:func:`_bottom_up`), so the grains falling
    onto the deposit, whose impacts set the step, come first, and most pairs of the pile then fail
    that test before their distance is computed; a maximum is the same in any order."""
    x, z, vx, vz, r = g.x, g.z, g.vx, g.vz, g.radius
    h2 = horizon * horizon
    q_max = 0.0
    for i in range(nb.n_live[0] - 1, -1, -1):  # a frozen grain is far above everything
        xi = x[i]
        zi = z[i]
        vxi = vx[i]
        vzi = vz[i]
        bi = bound[i]
        for k in range(nb.start[i], nb.start[i + 1]):
            j = nb.j[k]
            dvx = vx[j] - vxi
            dvz = vz[j] - vzi
            dv2 = dvx * dvx + dvz * dvz
            if dv2 * max(bi, bound[j]) > q_max:
                dx = x[j] + nb.shift[k] - xi
                dz = z[j] - zi
                gap = math.sqrt(dx * dx + dz * dz) - nb.sum_radii[k]
                if gap <= 0.0 or gap * gap < h2 * dv2:
                    inv_m_eff = inv_m[i] + inv_m[j]
                    w = reduced_radius(r[i], r[j]) * inv_m_eff * inv_m_eff
                    if dv2 * (w * w) > q_max:
                        q_max = dv2 * (w * w)
        gap = zi - r[i]
        if vzi < 0.0 and (gap <= 0.0 or gap * gap < h2 * vzi * vzi):
            w = r[i] * inv_m[i] * inv_m[i]
            if vzi * vzi * (w * w) > q_max:
                q_max = vzi * vzi * (w * w)
    # the re-listed pairs (relist)
    tail = nb.start[x.shape[0]]
    for k in range(tail, tail + nb.n_tail[0]):
        a = nb.i[k]
        b = nb.j[k]
        dvx = vx[b] - vx[a]
        dvz = vz[b] - vz[a]
        dv2 = dvx * dvx + dvz * dvz
        dx = x[b] + nb.shift[k] - x[a]
        dz = z[b] - z[a]
        gap = math.sqrt(dx * dx + dz * dz) - nb.sum_radii[k]
        if gap <= 0.0 or gap * gap < h2 * dv2:
            inv_m_eff = inv_m[a] + inv_m[b]
            w = reduced_radius(r[a], r[b]) * inv_m_eff * inv_m_eff
            if dv2 * (w * w) > q_max:
                q_max = dv2 * (w * w)
    return q_max


@numba.njit(cache=True, error_model="numpy")
def stiffest_contact(g, nb, inv_m):
    """The largest ``k_n delta^{1/2} / m_eff`` (two thirds of the squared small-oscillation
    frequency) over the contacts present, pairs of the Verlet list (its rows and the re-listed
    pairs after them; a frozen grain has none) and the wall; ``0`` if none."""
    x, z, r = g.x, g.z, g.radius
    s_max = 0.0
    for k in range(nb.start[x.shape[0]] + nb.n_tail[0]):
        i = nb.i[k]
        j = nb.j[k]
        dx = x[j] + nb.shift[k] - x[i]
        dz = z[j] - z[i]
        s = nb.sum_radii[k]
        d2 = dx * dx + dz * dz
        if d2 < s * s:
            stiff = nb.kn[k] * math.sqrt(s - math.sqrt(d2)) * (inv_m[i] + inv_m[j])
            if stiff > s_max:
                s_max = stiff
    for i in range(nb.n_live[0]):
        if z[i] < r[i]:
            stiff = g.kn_wall[i] * math.sqrt(r[i] - z[i]) * inv_m[i]
            if stiff > s_max:
                s_max = stiff
    return s_max


@numba.njit(cache=True, error_model="numpy")
def static_measures(g, nb, fx_el, fz_el):
    """(kinetic energy per particle, max_i |F_el,i + m_i g| / (m_i g))."""
    n = g.x.shape[0]
    forces(g, nb, 0.0, 0.0, fx_el, fz_el)
    m, vx, vz = g.mass, g.vx, g.vz
    ke = 0.0
    res = 0.0
    for i in range(n):
        ke += 0.5 * m[i] * (vx[i] * vx[i] + vz[i] * vz[i])
        ri = math.sqrt(fx_el[i] * fx_el[i] + fz_el[i] * fz_el[i]) / m[i]
        if ri > res:
            res = ri
    return ke / n, res


IMPACT_EVERY = 10
"""The adaptive MD step is recomputed every ``IMPACT_EVERY`` steps and after every rebuild of the
Verlet list, from the pairs that can meet before the next recomputation even at twice their
relative speed: closer than ``2 IMPACT_EVERY dt_static |v_j - v_i|`` (``dt_static``, the cap,
bounds the steps until then).  In between, relative speeds change by ``g dt`` per step, or by a
collision, which at most doubles the speed of a grain and so shortens the collision time by
``2^{-1/5}``: the ``steps_per_collision`` steps per collision (8) become at least 7."""


@numba.njit(cache=True, error_model="numpy")
def _adaptive_step(g, nb, s, st, inv_m, bound):
    """The MD step: ``1 / steps_per_collision`` of the shortest Hertz collision time of the
    impacts the Verlet list allows (:func:`shortest_collision`), capped at ``st.dt_static``, the
    cap from the stiffest contact present (:func:`_static_step`)."""
    q_max = shortest_collision(g, nb, inv_m, bound, 2.0 * IMPACT_EVERY * st.dt_static)
    if q_max <= 0.0:
        return st.dt_static
    dt = s.collision_step_unit * math.pow(q_max, -0.1)
    return dt if dt < st.dt_static else st.dt_static


@numba.njit(cache=True, error_model="numpy")
def _static_step(g, nb, s, inv_m):
    """The adaptive step's cap: ``1 / steps_per_static_period`` of the small-oscillation period of
    the stiffest contact present under twice its load (``s.static_step_unit``); ``s.dt_md``, the
    cap for the stiffest contact a packing can have, if nothing touches."""
    stiff = stiffest_contact(g, nb, inv_m)
    if stiff <= 0.0:
        return s.dt_md
    return s.static_step_unit / math.sqrt(stiff)




@numba.njit(cache=True, error_model="numpy")
def _fastest_fall(vz):
    v = 0.0
    for i in range(vz.shape[0]):
        if -vz[i] > v:
            v = -vz[i]
    return v


@numba.njit(cache=True, error_model="numpy")
def _blew_up(g, z_ceiling):
    """:attr:`Status.NAN`, :attr:`Status.LEFT_BOX`, or -1 if the state is sound."""
    x, z, vz, r = g.x, g.z, g.vz, g.radius
    for i in range(x.shape[0]):
        if not (z[i] == z[i]) or not (x[i] == x[i]) or not (vz[i] == vz[i]):
            return _NAN
        if z[i] < -r[i] or z[i] > z_ceiling:
            return _LEFT_BOX
    return -1


@numba.njit(cache=True, error_model="numpy")
def _release(i, g, feed, s, st):
    """The feed lets grain ``i`` go: from now on it moves freely, with its gas velocity added."""
    feed.carried[i] = False
    st.carried -= 1
    g.vx[i] = feed.vx[i]
    g.vz[i] = feed.vz[i] - s.feed_speed


@numba.njit(cache=True, error_model="numpy")
def _rigid_above(st, s):
    """The height above which pairs of carried grains are left out of the Verlet list:
    ``feed_rigid_margin`` above the release level (none while nothing is carried).  Until the next
    rebuild a grain moves at most ``fast_skin / 2``, so a grain that was above that height at the
    build is released either when struck or once the level has risen to within ``fast_skin / 2``
    of it: :func:`_was_rigid` tells, and the list is rebuilt before the released grain's next
    force."""
    return st.release_level + s.feed_rigid_margin if st.carried > 0 else np.inf


@numba.njit(cache=True, error_model="numpy")
def _was_rigid(z, carried_above, s):
    """Whether a grain now at height ``z`` may have been above ``carried_above`` at the last build."""
    return z + 0.5 * s.fast_skin > carried_above


@numba.njit(cache=True, error_model="numpy")
def _bottom_up(feed):
    """Whether the carried grains are indexed bottom-up (``z_start`` non-decreasing over them),
    as :func:`granstat.engine.initial_gas` indexes a fed gas: the feed then releases them in
    the order of their indices (except a struck one), and the stepping loop's test for
    releases can stop at the first carried grain above the release level."""
    z_prev = -np.inf
    for i in range(feed.carried.shape[0]):
        if feed.carried[i]:
            if feed.z_start[i] < z_prev:
                return False
            z_prev = feed.z_start[i]
    return True


@numba.njit(inline="always")
def _raised_level(level, top, touched, v2, rest2):
    """The level the top ``top`` of a free grain raises the release level to: its own if the grain
    is at rest on the deposit (touched, squared speed ``v2`` below ``rest2``) and above ``level``
    (without a branch)."""
    return top if touched & (v2 < rest2) & (top > level) else level


_SIGN_BITS = np.int64(0x7FFFFFFFFFFFFFFF)


@numba.njit(inline="always")
def _as_ordered(b):
    """The bits ``b`` of a double as a signed integer that orders as the doubles' values do (those
    of a negative one with all but the sign flipped); the map is its own inverse."""
    return b ^ ((b >> 63) & _SIGN_BITS)


@numba.njit(inline="always")
def _max_as_ordered(rows, bits, n):
    """``max(rows[0], ..., rows[n])`` of doubles, none of them NaN, computed on their bits
    ``bits`` (``rows.view(np.int64)``, :func:`_as_ordered`), so the same number; it is stored in
    ``rows[n]``.  An integer maximum vectorises; a maximum of doubles does not without fast-math,
    which would loosen every other expression of its loop as well.  Of ``-0.0`` and ``+0.0`` it
    returns ``+0.0``; the release level's rows never hold both (each is ``rows[n]`` or above it,
    :func:`_raised_level`)."""
    best = _as_ordered(bits[n])
    for i in range(n):
        best = max(best, _as_ordered(bits[i]))
    bits[n] = _as_ordered(best)
    return rows[n]


@numba.njit(cache=True, error_model="numpy")
def _next_carried(carried, i):
    """The lowest index ``>= i`` of a carried grain (N if none)."""
    n = carried.shape[0]
    while i < n and not carried[i]:
        i += 1
    return i


@numba.njit(cache=True, error_model="numpy")
def _place_carried(z, feed, drop, lo, hi):
    """Carried grains ``lo <= i < hi`` to ``z_start - drop`` (:class:`Feed`)."""
    for i in range(lo, hi):
        if feed.carried[i]:
            z[i] = feed.z_start[i] - drop


@numba.njit(cache=True, error_model="numpy")
def _frozen_from(g, nb, carried, carried_above, release_level, s):
    """Freeze the block of carried grains at the top of the index range that are too far above
    everything else to be touched or released before the next rebuild; sets ``nb.n_live`` and
    returns the smallest reach among the frozen grains (``inf`` if none).

    A frozen grain is above ``max(carried_above, release_level, z_open + r_max + fast_skin / 2 +
    max(r_max, feed_height)) + fast_skin / 2``, ``z_open`` being the top centre of the grains that
    are not rigidly carried (:func:`_top_of_open`): so it is skipped by the build (no partner), and
    until the next rebuild -- which comes once the feed has moved a frozen grain further than its
    reach -- it stays above the top of every free grain plus ``feed_height``, the highest the
    release level can reach."""
    z, r = g.z, g.radius
    n = z.shape[0]
    r_max = 0.0
    for i in range(n):
        if r[i] > r_max:
            r_max = r[i]
    far = 0.5 * s.fast_skin  # no particle's reach is longer
    freeze_above = max(carried_above, release_level,
                       _top_of_open(z, carried, carried_above) + r_max + far + max(r_max, s.feed_height)) + far
    n_live = n
    while n_live > 0 and carried[n_live - 1] and z[n_live - 1] > freeze_above:
        n_live -= 1
    nb.n_live[0] = n_live
    reach = np.inf
    for i in range(n_live, n):
        if nb.reach[i] < reach:
            reach = nb.reach[i]
    return reach


@numba.njit(cache=True, error_model="numpy")
def _moved_beyond(x, z, x0, z0, reach2, n):
    """Whether one of the first ``n`` particles is further than its reach (squared: ``reach2``)
    from ``(x0, z0)``."""
    beyond = False
    for i in range(n):
        ddx = x[i] - x0[i]
        ddz = z[i] - z0[i]
        if ddx * ddx + ddz * ddz > reach2[i]:
            beyond = True
    return beyond


@numba.njit(cache=True, error_model="numpy")
def _square(a, out):
    for i in range(a.shape[0]):
        out[i] = a[i] * a[i]


@numba.njit(cache=True, error_model="numpy", nogil=True)
def run(g, nb, s, state, feed):
    """Advance the packing until static, the step cap, or a blow-up; returns a :class:`Status`.

    ``g`` (:class:`Grains`), ``feed`` (:class:`Feed`) and ``state`` (:data:`KERNEL_STATE`) are
    advanced in place.  The kernel releases the GIL, so that it can run in a worker thread while
    the calling thread handles signals, and returns :attr:`Status.STOPPED` within
    :data:`STOP_EVERY` steps once that thread sets ``state["stop"]``
    (:func:`granstat.engine.run_kernel`); reading the flag changes no bit.

    The feed's release level is the top ``z + r`` of the grains at rest on the deposit
    (released, touched, slower than a tenth of :data:`FALL_SPEED`: a grain that bounces off the
    deposit and is struck in the air does not count), plus ``feed_height``; it only rises (a level
    below the deposit's top does no harm: a carried grain that is struck is released), and starts
    at ``feed_height`` above the floor.  A Verlet-list overflow returns after the drift of a step with ``mid_step = 1`` and every other
    piece of state saved; called again with larger buffers ``nb``, the kernel rebuilds the list
    and finishes that step, so an overflow changes nothing (tested).

    Carried grains sit at ``z_start - feed_drop`` (:class:`Feed`).  After each rebuild the block of
    carried grains at the top of the index range that nothing can reach before the next rebuild
    is frozen (:func:`_frozen_from`): every loop stops at ``nb.n_live``, and their heights are
    brought up to date at the next rebuild and on return.  As that height is a function of
    ``feed_drop`` alone, when a grain is updated changes no bit.
    """
    st = state[0]
    x, z, vx, vz, r, m, kn_wall = g
    n = x.shape[0]
    fx = np.zeros(n)
    fz = np.zeros(n)
    fxe = np.zeros(n)
    fze = np.zeros(n)
    x_ref = np.empty(n)
    z_ref = np.empty(n)
    inv_m = 1.0 / m
    bound = collision_weights(g)  # the adaptive step's test of a pair (shortest_collision)
    reach2 = np.empty(n)
    near = contact_buffers(nb)  # the force loop's list (contact_list)
    x_near = np.empty(n)
    z_near = np.empty(n)
    near2 = np.empty(n)
    carried = feed.carried
    n_carried = 0
    for i in range(n):
        if carried[i]:
            n_carried += 1
    st.carried = n_carried
    st.release_level = max(st.release_level, s.feed_height)
    rest2 = (0.1 * FALL_SPEED) ** 2  # at rest on the deposit: touched and slower than this
    level_rows = np.empty(n + 1)  # each free grain's candidate release level (the bookkeeping)
    level_bits = level_rows.view(np.int64)
    carried_above = _rigid_above(st, s)
    z_start = feed.z_start
    bottom_up = _bottom_up(feed)
    first_carried = _next_carried(carried, 0)
    _place_carried(z, feed, st.feed_drop, 0, n)
    in_frame = nb.in_frame
    k_listed, cells = _build_neighbors(g, nb, s.width, s.skin, s.fast_skin, st.dt, s.e_star, x_ref, z_ref, carried,
                                       carried_above, s.free_fall_frame and st.phase == _PHASE_MD)
    if k_listed < 0:
        return _NB_OVERFLOW
    rl = relisting_buffers(n, nb.j.shape[0])
    over = np.empty(RELIST_MAX, dtype=np.int64)  # the particles beyond their reach in a step
    _square(nb.reach, reach2)
    st.rebuilds += 1
    frozen_reach = _frozen_from(g, nb, carried, carried_above, st.release_level, s)
    # the free-fall frame (build_neighbors): its vertical velocity, its margin, and how far it has
    # fallen since the build (and, frame_dz_near, until the last compaction)
    frame_vz = nb.frame[0]
    frame_margin = nb.frame[1]
    frame_dz = 0.0
    if frame_margin < np.inf:
        st.frame_builds += 1
    on_contacts = contact_list(g, nb, near, st.dt, x_near, z_near, near2, frame_vz)
    st.compactions += 1
    frame_dz_near = 0.0
    near_margin = near.frame[1]
    n_live = nb.n_live[0]
    drop_at_build = st.feed_drop
    mid_step = st.mid_step == 1
    st.mid_step = 0
    fresh_list = True
    relisted = False  # re-listed since the step was last set: it may shorten, not lengthen
    released_rigid = False  # a grain left the feed whose pairs with carried grains are not listed
    if not mid_step:
        md = st.phase == _PHASE_MD
        forces(g, near if on_contacts else nb, s.damping_time if md else 0.0, s.floor_damping_time if md else 0.0, fx, fz)
    for i in range(n):
        if carried[i]:  # the feed carries its grains without force
            fx[i] = 0.0
            fz[i] = 0.0
    dt = st.dt
    alpha = st.alpha
    status = _STEP_CAP
    while st.steps < s.max_steps:
        if mid_step:  # resuming after an overflow: the half kick and drift of this step are done
            mid_step = False
        else:
            if st.phase == _PHASE_MD:
                if not s.adaptive_dt:
                    dt = s.dt_md
                elif fresh_list or st.steps % IMPACT_EVERY == 0:
                    dt = _adaptive_step(g, nb, s, st, inv_m, bound)
                    fresh_list = False
                    relisted = False
                elif relisted:
                    # a re-listed grain moves faster than its reach allowed, and its pairs, new or
                    # not, may hold a nearer impact: the step is set again, but only shortened,
                    # so that it lengthens on the IMPACT_EVERY schedule and at full builds only
                    # (lengthened at every re-listing, it moved the fall's <n_c + n_b> by +0.004,
                    # 3.5 sigma of 600 packings; from the new pairs alone, a crystal's fall blew up)
                    dt = min(dt, _adaptive_step(g, nb, s, st, inv_m, bound))
                    relisted = False
            # --- velocity Verlet: half kick, drift ---
            need = released_rigid  # the list must not miss a struck grain's carried partners
            released_rigid = False
            stale = False  # a particle has moved further than its reach in the contact list
            # a carried grain has zero force (set below) and the velocity (0, -feed_speed): the
            # kick leaves it and the drift is the feed's
            if st.carried > 0:
                st.feed_drop += dt * s.feed_speed
            drop = st.feed_drop
            # the frame moves as a free grain: half kick, drift (and the second half kick below)
            frame_vz -= 0.5 * dt * _GRAVITY
            frame_dz += dt * frame_vz
            dz_near = frame_dz - frame_dz_near
            beyond = False  # a particle has moved further than its reach in the Verlet list
            # the loop without a frame reads nothing more than it needs: written out twice (a
            # test of the frame inside the loop costs the fed packings ~3 %, and a numba helper
            # taking the arrays costs more than the loop, reference counting), and the contact
            # list's reaches tested apart, only while the force loop runs on it (otherwise every
            # near2 is inf: the same answer)
            if frame_margin == np.inf:
                for i in range(n_live):
                    vx[i] += 0.5 * dt * fx[i] * inv_m[i]
                    vz[i] += 0.5 * dt * fz[i] * inv_m[i]
                    x[i] += dt * vx[i]
                    zi = z[i] + dt * vz[i]
                    z[i] = z_start[i] - drop if carried[i] else zi
                    ddx = x[i] - x_ref[i]
                    ddz = z[i] - z_ref[i]
                    if ddx * ddx + ddz * ddz > reach2[i]:
                        beyond = True
                if on_contacts:
                    stale = _moved_beyond(x, z, x_near, z_near, near2, n_live)
            else:
                for i in range(n_live):
                    vx[i] += 0.5 * dt * fx[i] * inv_m[i]
                    vz[i] += 0.5 * dt * fz[i] * inv_m[i]
                    x[i] += dt * vx[i]
                    zi = z[i] + dt * vz[i]
                    z[i] = z_start[i] - drop if carried[i] else zi
                    # displacements from the grain's frame (- 0.0 in the lab's: the same bits)
                    dx_frame = x[i] - x_ref[i]
                    dz_frame = z[i] - z_ref[i] - in_frame[i] * frame_dz
                    if dx_frame * dx_frame + dz_frame * dz_frame > reach2[i]:
                        beyond = True
                    dx_frame = x[i] - x_near[i]
                    dz_frame = z[i] - z_near[i] - in_frame[i] * dz_near
                    if dx_frame * dx_frame + dz_frame * dz_frame > near2[i]:
                        stale = True
            if abs(frame_dz) > frame_margin:
                need = True  # every pair of the two frames
            n_over = 0
            if beyond and not need and s.relist:  # which ones (a loop apart: the drift's vectorises)
                for i in range(n_live):
                    ddx = x[i] - x_ref[i]
                    ddz = z[i] - z_ref[i] - in_frame[i] * frame_dz
                    if ddx * ddx + ddz * ddz > reach2[i]:
                        if n_over < RELIST_MAX:
                            over[n_over] = i
                        n_over += 1
            elif beyond:
                need = True
            if abs(dz_near) > near_margin:
                stale = True
            if drop - drop_at_build > frozen_reach:
                need = True  # the frozen grains have moved as far as their reach
            if st.carried > 0:
                # the carried grains below the release level, lowest index first; in a feed
                # indexed bottom-up they are the first carried ones (:func:`_next_carried`)
                i = first_carried if bottom_up else 0
                while i < n_live:
                    if carried[i]:
                        if z[i] < st.release_level:
                            _release(i, g, feed, s, st)
                            if _was_rigid(z[i], carried_above, s):
                                need = True
                        elif bottom_up:
                            break  # every carried grain above i is higher
                    i += 1
                first_carried = _next_carried(carried, first_carried)
            if n_over > 0 and not need:
                # a few particles beyond their reach: re-list them alone, if allowed and it fits
                tail_before = nb.n_tail[0]
                if (s.relist and n_over <= RELIST_MAX
                        and relist(g, nb, cells, rl, over, n_over, x_ref, z_ref, dt, s.skin, s.width, s.e_star,
                                   frame_vz, frame_dz)):
                    for a in range(n_over):
                        reach2[over[a]] = nb.reach[over[a]] * nb.reach[over[a]]
                    st.relists += 1
                    relisted = True
                    if on_contacts:
                        if rl.counts[3] == 0:
                            _extend_contacts(nb, near, tail_before)
                        else:
                            # a grain that left the frame may meet one of it that the contact
                            # list left out as moving with it
                            stale = True
                else:
                    need = True
            elif n_over > 0:
                need = True
            if need:
                _place_carried(z, feed, st.feed_drop, n_live, n)
                n_live = n
                bad = _blew_up(g, s.z_ceiling)
                if bad >= 0:
                    status = bad
                    break
                carried_above = _rigid_above(st, s)
                k_listed, cells = _build_neighbors(g, nb, s.width, s.skin, s.fast_skin, dt, s.e_star, x_ref, z_ref,
                                                   carried, carried_above, s.free_fall_frame and st.phase == _PHASE_MD)
                if k_listed < 0:
                    st.mid_step = 1
                    status = _NB_OVERFLOW
                    break
                rl.counts[2] = 0  # the re-listing's scratch is made afresh at its first use
                _square(nb.reach, reach2)
                st.rebuilds += 1
                frame_vz = nb.frame[0]
                frame_margin = nb.frame[1]
                frame_dz = 0.0
                if frame_margin < np.inf:
                    st.frame_builds += 1
                fresh_list = True
                frozen_reach = _frozen_from(g, nb, carried, carried_above, st.release_level, s)
                n_live = nb.n_live[0]
                drop_at_build = st.feed_drop
                # a list not worth compacting at the last build is tested again every few builds
                stale = on_contacts or st.rebuilds % CONTACT_RETEST == 0
            if stale:
                on_contacts = contact_list(g, nb, near, dt, x_near, z_near, near2, frame_vz)
                st.compactions += 1
                frame_dz_near = frame_dz
                near_margin = near.frame[1]
            if on_contacts:
                st.contact_steps += 1
        # FIRE minimises the conservative energy: no viscous term in that phase
        md = st.phase == _PHASE_MD
        forces(g, near if on_contacts else nb, s.damping_time if md else 0.0, s.floor_damping_time if md else 0.0, fx, fz)
        n_kick = n
        if st.carried > 0:
            # the feed's bookkeeping before the kick, on the velocities before it: a carried grain
            # without force keeps its velocity (its force is set to zero, which the kick adds as
            # +0.0: the same bits), a struck one is released; the highest grain at rest on the
            # deposit raises the release level (a maximum: the same in any order)
            level = st.release_level - s.feed_height
            # the free grains (none below first_carried is carried): each grain's candidate level
            # into a row, then the row's maximum (_max_as_ordered, a loop that vectorises)
            n_free = min(first_carried, n_live)
            for i in range(n_free):
                touched = (fx[i] != 0.0) | (fz[i] != -m[i] * _GRAVITY)
                level_rows[i] = _raised_level(level, z[i] + r[i], touched, vx[i] * vx[i] + vz[i] * vz[i], rest2)
            level_rows[n_free] = level
            level = _max_as_ordered(level_rows, level_bits, n_free)
            for i in range(first_carried, n_live):
                touched = (fx[i] != 0.0) | (fz[i] != -m[i] * _GRAVITY)
                if carried[i]:
                    if not touched:
                        fx[i] = 0.0
                        fz[i] = 0.0
                    else:
                        _release(i, g, feed, s, st)  # struck by a grain bouncing off the deposit
                        if _was_rigid(z[i], carried_above, s):
                            released_rigid = True
                else:
                    level = _raised_level(level, z[i] + r[i], touched, vx[i] * vx[i] + vz[i] * vz[i], rest2)
            st.release_level = level + s.feed_height
            n_kick = n_live
        for i in range(n_kick):
            vx[i] += 0.5 * dt * fx[i] * inv_m[i]
            vz[i] += 0.5 * dt * fz[i] * inv_m[i]
        frame_vz -= 0.5 * dt * _GRAVITY
        st.steps += 1
        # --- FIRE velocity mixing ---
        if st.phase == _PHASE_FIRE:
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
                st.n_positive += 1
                if st.n_positive > s.fire_n_min:
                    dt = min(dt * s.fire_f_inc, s.fire_dt_max)
                    alpha *= s.fire_f_alpha
            else:
                # uphill: step back half a step, stop, shrink dt but not below dt_min (FIRE 2.0)
                st.n_positive = 0
                for i in range(n):
                    x[i] -= 0.5 * dt * vx[i]
                    z[i] -= 0.5 * dt * vz[i]
                    vx[i] = 0.0
                    vz[i] = 0.0
                dt = max(dt * s.fire_f_dec, s.fire_dt_min)
                alpha = s.fire_alpha0
        # --- checks ---
        if st.steps % s.check_every == 0:
            bad = _blew_up(g, s.z_ceiling)
            if bad >= 0:
                status = bad
                break
            if st.fall_end == 0 and st.carried == 0 and _fastest_fall(vz) < FALL_SPEED:
                st.fall_end = st.steps
            ke, res = static_measures(g, nb, fxe, fze)
            st.kinetic_energy = ke
            st.force_residual = res
            if s.adaptive_dt and st.phase == _PHASE_MD:
                st.dt_static = _static_step(g, nb, s, inv_m)
            if st.phase == _PHASE_MD and s.fire:
                if ke < s.settle_ke:
                    st.hold += 1
                else:
                    st.hold = 0
                if st.hold >= s.hold_checks:
                    st.phase = _PHASE_FIRE
                    st.hold = 0
                    st.n_positive = 0
                    st.fire_start = st.steps
                    alpha = s.fire_alpha0
                    dt = s.dt_md
            else:
                if ke < s.ke_tol and res < s.force_tol:
                    st.hold += 1
                else:
                    st.hold = 0
                if st.hold >= s.hold_checks:
                    status = _STATIC
                    break
        if st.steps % STOP_EVERY == 0 and st.stop != 0:
            status = _STOPPED
            break
    _place_carried(z, feed, st.feed_drop, n_live, n)
    st.dt = dt
    st.alpha = alpha
    return status


@numba.njit(cache=True, error_model="numpy")
def contacts(x, z, r, e_star, width):
    """All overlapping pairs (i < j) with the elastic force on i by j, from the
    positions alone (no Verlet list); pairs are found by a sweep in z."""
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
            dx = minimum_image(x[j] - x[i], width)
            dz = z[j] - z[i]
            s = r[i] + r[j]
            d2 = dx * dx + dz * dz
            if d2 < s * s:
                d = math.sqrt(d2)
                delta = s - d
                fn = hertz_prefactor(e_star, reduced_radius(r[i], r[j])) * delta * math.sqrt(delta)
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
