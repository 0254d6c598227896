"""LAMMPS as a second, independent engine for the packings of Sec. II-A.

:func:`make_packing_lammps` writes an input deck for the same physics as
:func:`granstat.engine.make_packing`, runs ``lmp`` (Debian package
``lammps``) until the same static criterion holds, and imports the final
state through :func:`granstat.importers.import_lammps`:

* the same initial gas from the same seed (:func:`granstat.engine.initial_gas`);
* ``pair_style granular`` with the Hertz law ``F = k_N sqrt(R_eff) delta^{3/2}``,
  ``k_N = (4/3) E*`` (so that LAMMPS' and granstat's ``E*`` agree), and
  viscoelastic damping, whose coefficient ``eta_n0 a m_eff`` is matched to
  granstat's ``k_n A a`` at the mean pair mass ``m_eff = 1/2``;
* the floor is ``fix wall/gran`` with the same law at ``y = 0``, and its tangential
  damping (``floor_damping``) the same viscous force as granstat's, ``-k_n delta^{1/2}
  (floor_damping A) v_x`` on each grain touching it, added by ``fix addforce`` from an
  atom-style variable of the grain's height, radius and half-step velocity; LAMMPS runs
  in 2D (``enforce2d``), so LAMMPS' ``y`` is granstat's height ``z``; masses
  are set through the density (LAMMPS' read_data takes it per sphere volume,
  also in 2D) so that ``m = (2 r)^3`` as in granstat;
* damped MD (the paper's protocol, ``md``) with the time step of
  :attr:`granstat.params.PackingParams.dt`, checked every ``check_every``
  steps: kinetic energy per particle below ``ke_tol`` and ``max_i |F_i| /
  (m_i g)`` below ``force_tol``, at ``hold_checks`` consecutive checks;
* optional friction (``friction = mu``): a history-dependent tangential force
  (``tangential linear_history``, stiffness 2/7 of the normal one, Coulomb
  limit ``mu F_n``) and rolling resistance (``rolling sds``, coefficient
  ``rolling_friction``).  Without rolling resistance a frictional disc pile
  never comes to rest within any practical number of steps (its rotations are
  undamped), so frictional packings get rolling resistance by default, and
  the static criterion adds the rotational kinetic energy to the
  translational.

The wall force is the Hertz force of each particle's overlap with the floor,
computed from the final positions with the same law, so the imported
packing's static balance is an independent check of LAMMPS' state; on a
frictional floor its horizontal (friction) part, which LAMMPS does not
output, is the one that closes the horizontal balance of the wall particles.
"""

from __future__ import annotations

import os
import shutil
import subprocess
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import units
from .packing import Packing, PackingError, net_force_residual
from .params import PackingParams

INSTALL_HINT = "LAMMPS is not installed: `apt-get install lammps` (Debian/Ubuntu) provides `lmp`"


def find_lmp() -> str:
    """Path of the LAMMPS executable; :class:`PackingError` with the install hint otherwise."""
    exe = os.environ.get("GRANSTAT_LMP") or shutil.which("lmp") or shutil.which("lmp_serial")
    if not exe:
        raise PackingError(INSTALL_HINT)
    return exe


@dataclass(frozen=True)
class Friction:
    """Tangential friction for the LAMMPS engine (beyond the paper, which is frictionless)."""

    mu: float = 0.5
    """Coulomb coefficient of the tangential force."""
    rolling: float = 0.1
    """Rolling-resistance coefficient (``rolling sds``); 0 turns it off."""

    def __post_init__(self) -> None:
        if not self.mu >= 0 or not self.rolling >= 0:
            raise ValueError(f"friction coefficients must be >= 0, got mu={self.mu}, rolling={self.rolling}")


def _f(x) -> str:
    """A number as LAMMPS reads it, exactly (shortest round-trip repr)."""
    return repr(float(x))


def _law(params: PackingParams, friction: Friction | None) -> str:
    kn = float(units.hertz_prefactor(params.e_star, 1.0))  # LAMMPS' k_N: F = k_N sqrt(R_eff) delta^3/2
    eta = kn * params.damping_time / 0.5
    if friction is None or friction.mu == 0:
        tangential = "tangential linear_nohistory 0.0 0.0"
    else:
        kt = 2.0 / 7.0 * kn
        tangential = f"tangential linear_history {kt:.12g} 0.5 {friction.mu:.12g}"
        if friction.rolling > 0:
            tangential += f" rolling sds {kt:.12g} 0.5 {friction.rolling:.12g}"
    return f"hertz {kn:.12g} {eta:.12g} damping viscoelastic {tangential}"


def write_data(path: Path, position: np.ndarray, velocity: np.ndarray, radius: np.ndarray,
               params: PackingParams, title: str) -> None:
    """A LAMMPS data file (``atom_style sphere``) of the given state; LAMMPS' ``y`` is the height."""
    pos, vel, radius = (np.asarray(a, dtype=float).tolist() for a in (position, velocity, radius))
    mass = [float(units.mass_of_radius(r)) for r in radius]
    top = 2.0 * params.gas_height + 50.0
    lines = [title, "", f"{len(radius)} atoms", "1 atom types", "",
             f"0 {float(params.width)!r} xlo xhi", f"-1 {float(top)!r} ylo yhi", "-0.5 0.5 zlo zhi", "", "Atoms # sphere", ""]
    for i in range(len(radius)):  # read_data takes the density per volume of the sphere, in 2D too
        lines.append(f"{i + 1} 1 {2 * radius[i]!r} {mass[i] / (4.0 / 3.0 * np.pi * radius[i] ** 3)!r} "
                     f"{pos[i][0]!r} {pos[i][1]!r} 0")
    lines += ["", "Velocities", ""]
    lines += [f"{i + 1} {vel[i][0]!r} {vel[i][1]!r} 0 0 0 0" for i in range(len(radius))]
    Path(path).write_text("\n".join(lines) + "\n")


def _floor_damping(params: PackingParams) -> str:
    """The floor's tangential damping, ``-k_n delta^{1/2} (floor_damping A) v_x`` with the wall
    contact's ``k_n = (4/3) E* sqrt(r)`` and ``delta = r - y`` (zero off the floor): LAMMPS' wall
    styles have no tangential force without a Coulomb limit, and one at the contact point would
    spin the disc instead of stopping it.  Empty without ``floor_damping``."""
    if params.floor_damping == 0:
        return ""
    coefficient = float(units.hertz_prefactor(params.e_star, 1.0)) * params.floor_damping * params.damping_time
    return ("compute floor_radius all property/atom radius\n"
            f'variable floor_damping atom "-{_f(coefficient)}*sqrt(c_floor_radius*(c_floor_radius-y)*'
            '(c_floor_radius>y))*vx"\n'
            "fix floor_damping all addforce v_floor_damping 0.0 0.0\n")


def deck_header(params: PackingParams, friction: Friction | None = None, data: str = "gas.data") -> str:
    """The deck up to the time step: units, the data file, the force law, gravity, the floor,
    2D integration and the neighbour list (the physics of :mod:`granstat.engine`)."""
    law = _law(params, friction)
    floor_damping = _floor_damping(params)
    return f"""\
# granstat LAMMPS deck: the packings of Snoeijer et al., PRE 70, 011301 (2004), Sec. II-A
units lj
dimension 2
atom_style sphere
boundary p f p
comm_modify vel yes
read_data {data}
pair_style granular
pair_coeff * * {law}
fix grav all gravity 1.0 vector 0 -1 0
fix nve all nve/sphere disc
fix floor all wall/gran granular {law} yplane 0.0 NULL
{floor_damping}fix 2d all enforce2d
neighbor {_f(params.skin)} bin
neigh_modify delay 0 every 1 check yes
timestep {_f(params.dt)}
"""


def write_deck(params: PackingParams, seed: int, workdir: Path, friction: Friction | None = None) -> Path:
    """The data file (the initial gas) and the input deck in ``workdir``; returns the deck."""
    from .engine import initial_gas  # the engine's numba kernels load only when a deck is written

    pos, vel, radius = initial_gas(params, np.random.default_rng(seed))
    write_data(workdir / "gas.data", pos, vel, radius, params, f"granstat initial gas, seed {seed}")
    ke = "(c_ke+c_rot)" if friction is not None and friction.mu > 0 else "c_ke"
    criterion = f"$({ke}/atoms) < {_f(params.ke_tol)} && $(c_fmax) < {_f(params.force_tol)}"
    hold = "\n".join(f"run {params.check_every}\nif \"!({criterion})\" then \"jump SELF loop\""
                     for _ in range(params.hold_checks - 1))
    deck = deck_header(params, friction) + f"""\
compute ke all ke
compute rot all erotate/sphere
variable fres atom sqrt(fx*fx+fy*fy)/mass
compute fmax all reduce max v_fres
thermo_style custom step c_ke c_rot c_fmax
thermo_modify norm no
thermo {params.check_every}
label loop
run {params.check_every}
if "$(step) >= {params.max_steps}" then "jump SELF capped"
if "!({criterion})" then "jump SELF loop"
{hold}
print "GRANSTAT STATIC $(step) $({ke}/atoms) $(c_fmax)"
jump SELF write
label capped
print "GRANSTAT CAPPED $(step) $({ke}/atoms) $(c_fmax)"
label write
compute ids all property/local patom1 patom2
compute pf all pair/local fx fy fz p1 p2 p3
dump atoms all custom 1 atoms.dump id x y radius mass
dump_modify atoms format float %.17g sort id
dump pairs all local 1 pairs.dump c_ids[1] c_ids[2] c_pf[1] c_pf[2] c_pf[3] c_pf[4] c_pf[5] c_pf[6]
dump_modify pairs format float %.17g
run 0
"""
    path = workdir / "in.granstat"
    path.write_text(deck)
    return path


def unsupported(params: PackingParams) -> str | None:
    """Why the deck cannot run ``params`` (a setting granstat's engine has and the deck has not),
    or ``None``.  The deck lets the whole gas fall (``deposition: fall``) onto a floor with the
    same floor law, at the fixed step ``params.dt``."""
    if params.deposition != "fall":
        return f"the LAMMPS engine lets the gas fall (deposition 'fall'), got deposition {params.deposition!r}"
    return None


def make_packing_lammps(params: PackingParams, seed: int, *, label: str = "", friction: Friction | None = None,
                        lmp: str | None = None, keep: Path | None = None) -> Packing:
    """One static packing made by LAMMPS from granstat's initial gas (see the
    module docstring).  Raises :class:`PackingError` if LAMMPS is missing,
    fails, or does not reach the static criterion within ``max_steps``, and
    ``ValueError`` for parameters the deck cannot run (:func:`unsupported`)."""
    from .importers import ImportError_, default_lammps_columns, import_lammps

    why = unsupported(params)
    if why:
        raise ValueError(why)

    exe = lmp or find_lmp()
    where = f"LAMMPS packing {label + ' ' if label else ''}(seed {seed})"
    with tempfile.TemporaryDirectory(prefix="granstat-lammps-") as tmp:
        work = Path(keep) if keep else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        deck = write_deck(params, seed, work, friction)
        res = subprocess.run([exe, "-in", deck.name, "-log", "log.lammps", "-screen", "none"], cwd=work,
                             capture_output=True, text=True, env=dict(os.environ, OMP_NUM_THREADS="1"))
        log = (work / "log.lammps").read_text() if (work / "log.lammps").exists() else res.stdout
        if res.returncode != 0:
            err = [ln for ln in log.splitlines() if ln.startswith("ERROR")] or [res.stderr.strip() or "no log"]
            raise PackingError(f"{where}: lmp failed: {err[0]}")
        status = [ln.split() for ln in log.splitlines() if ln.startswith("GRANSTAT ")]
        if not status or status[-1][1] != "STATIC":
            step, ke, fres = (status[-1][2:5] if status else ("?", "?", "?"))
            raise PackingError(f"{where} did not reach the static criterion within max_steps after {step} steps: "
                               f"kinetic energy per particle {ke} (tol {params.ke_tol:g}), max force residual "
                               f"{fres} m g (tol {params.force_tol:g})")
        steps, ke, fres = int(status[-1][2]), float(status[-1][3]), float(status[-1][4])
        cols = default_lammps_columns("y")
        try:
            frictional = friction is not None and friction.mu > 0
            (_, imported), = import_lammps([str(work / "atoms.dump")], [str(work / "pairs.dump")], cols,
                                           vertical="y", length_unit=1.0, force_unit=1.0, gravity=1.0,
                                           tolerance=max(10 * params.force_tol, 1e-3), friction_floor=frictional)[0]
        except ImportError_ as exc:
            raise PackingError(f"{where}: the final state does not import: {exc}") from None
    z, r = imported.position[:, 1], imported.radius
    wall = imported.wall_particles
    wall_force = units.hertz_force(r[wall] - z[wall], r[wall], params.e_star)
    attrs = dict(engine="lammps", seed=int(seed), r_min=params.r_min, r_max=params.r_max,
                 deformation=params.deformation, protocol="md", dt=params.dt, steps=steps,
                 kinetic_energy_per_particle=ke, max_force_residual=fres,
                 friction=float(friction.mu) if friction else 0.0,
                 rolling_friction=float(friction.rolling) if friction else 0.0)
    pk = Packing(position=imported.position, radius=r, mass=imported.mass, contact_pairs=imported.contact_pairs,
                 contact_force=imported.contact_force, wall_particles=wall, wall_force=wall_force,
                 width=imported.width, attrs=attrs, wall_force_x=imported.wall_force_x)
    worst = float(net_force_residual(pk).max())
    if worst > max(10 * params.force_tol, 1e-3):
        raise PackingError(f"{where}: with the Hertz wall forces the final state is not static "
                           f"(worst residual {worst:.3g} m g)")
    return pk
