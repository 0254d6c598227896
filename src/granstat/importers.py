"""Packings from any source: LAMMPS dumps and CSV tables -> ``granstat.packings``.

Every importer ends in :func:`assemble_packing`, which turns arrays in the
source's own units and conventions into a :class:`~granstat.packing.Packing`
in granstat's (:mod:`granstat.units`, ``docs/packing-format.md``):

* **Units.** Lengths are divided by ``length_unit`` and forces by
  ``force_unit``, both in the source's units.  By default the length unit is
  the mean particle diameter of the data and the force unit the weight
  ``g m(r_mean)`` of a particle of the mean radius, ``m(r)`` being the
  power law ``c r^k`` fitted to the data's masses (``k = 3`` for spheres of
  one density; for granstat's own packings this gives exactly granstat's
  units).  Both are stated in the output (``import_*`` provenance
  attributes), so nothing is silently rescaled.
* **Heights** are measured from the floor (``floor``, default 0), ``x`` is
  wrapped into ``[0, width)``.  A particle whose centre lies below the floor is
  refused (the wrong floor or vertical axis), and so is an id that is not a whole
  number (read as a double, it would be truncated or wrapped by a cast).
* **Pairs with zero force** are neighbours, not contacts: dropped and counted.
* **Sign convention.** The importer works out whether the pair force is the
  force on the first or on the second atom of the pair, from the geometry: a
  repulsive contact force on ``i`` points from ``j`` to ``i``.  It refuses
  data where neither reading makes (almost) every contact repulsive.
* **Wall forces.** Taken from a column where the source has one; otherwise
  derived from the force balance: the particles overlapping the floor carry
  the wall force that closes their vertical balance (it must come out >= 0),
  and, on a frictional floor (``friction_floor=True``), the horizontal one.
* **Contacts and geometry agree.** A pair with a force must touch, and two
  overlapping particles must push, to within ``contact_tolerance`` of the pair's
  ``r_i + r_j`` (:data:`granstat.packing.CONTACT_TOLERANCE`): a wrong box width, length
  unit or radius column is refused, not imported as another packing
  (:func:`granstat.packing.check_contact_geometry`).
* **Static balance.** Every packing is checked (:func:`granstat.packing.net_force_residual`);
  an unbalanced one is refused (``allow_unbalanced=False``) with its worst
  residual named.  With derived wall forces the vertical balance of the wall
  particles holds by construction; the check then tests every other
  particle, and the horizontal balance of all.

Friction: tangential forces are part of the pair force, so ``contact_force``
holds the full vector and the weight ``W`` (Eq. defweight) stays the vertical
force from above, tangential parts included.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from . import units
from .packing import CONTACT_TOLERANCE, STATIC_TOLERANCE, GeometryError, Packing, check_contact_geometry, \
    net_force_residual

SIGN_CONSISTENCY = 0.99
"""Fraction of contacts that must be repulsive under one sign reading."""

DEFAULT_TOLERANCE = STATIC_TOLERANCE
"""Largest accepted static force residual, |net force| / (m g), per particle."""


class ImportError_(ValueError):  # noqa: N801 - not the builtin ImportError
    """Input data that cannot be turned into a valid static packing; the message names the source."""


@dataclass(frozen=True)
class Units:
    """Source units: granstat length and force units expressed in them, and g."""

    length: float
    force: float
    gravity: float

    def describe(self) -> str:
        return (f"length unit (mean diameter) = {self.length:.6g}, force unit (weight of a mean particle) = "
                f"{self.force:.6g}, g = {self.gravity:g}, all in the source's units")


@dataclass
class ImportReport:
    """What an import did, for the user: one line per packing and totals."""

    units: Units | None = None
    packings: int = 0
    contacts: int = 0
    zero_force_pairs: int = 0
    sign: str = ""
    wall_derived: bool = False
    worst_residual: float = 0.0
    unbalanced: list[str] = field(default_factory=list)

    def summary(self) -> str:
        wall = "derived from the force balance" if self.wall_derived else "read from the data"
        return (f"{self.packings} packings, {self.contacts} contacts ({self.zero_force_pairs} zero-force pairs "
                f"dropped as neighbours); pair force = {self.sign}; wall forces {wall}; worst static residual "
                f"{self.worst_residual:.2e} m g; {self.units.describe() if self.units else ''}")


def source_units(radius: np.ndarray, mass: np.ndarray, gravity: float = 1.0, length_unit: float | None = None,
                 force_unit: float | None = None, where: str = "the source") -> Units:
    """The granstat units in the source's units (see the module docstring); ``where`` names the
    source of ``radius`` and ``mass`` in an error."""
    radius, mass = np.asarray(radius, float), np.asarray(mass, float)
    if not (math.isfinite(gravity) and gravity > 0):
        raise ImportError_(f"gravity must be > 0, got {gravity!r}")
    for name, arr in (("radius", radius), ("mass", mass)):
        if not np.all(np.isfinite(arr) & (arr > 0)):
            raise ImportError_(f"{where}: every {name} must be finite and > 0 (the units are made from them)")
    r_mean = float(radius.mean())
    if length_unit is None:
        length_unit = 2.0 * r_mean
    if force_unit is None:
        spread = radius.max() / radius.min()
        if spread > 1.0 + 1e-9:
            k, c = np.polyfit(np.log(radius), np.log(mass), 1)
            m_mean = float(np.exp(c) * r_mean**k)
        else:
            m_mean = float(mass.mean())
        force_unit = gravity * m_mean
    for name, v in (("length unit", length_unit), ("force unit", force_unit)):
        if not (math.isfinite(v) and v > 0):
            raise ImportError_(f"{name} must be > 0, got {v!r}")
    return Units(float(length_unit), float(force_unit), float(gravity))


def _integer_ids(where: str, what: str, values) -> np.ndarray:
    """``values`` (ids, read as numbers) as int64, refusing any that is not a whole number that a
    double holds exactly: a cast would truncate 1.5 to 1 and wrap 1e20 silently."""
    a = np.asarray(values)
    if a.dtype.kind in "iu":
        return a.astype(np.int64)
    a = np.asarray(a, float)
    bad = ~(np.isfinite(a) & (a == np.round(a)) & (np.abs(a) <= 2.0 ** 53))
    if bad.any():
        raise ImportError_(f"{where}: {what} id {float(a[bad][0])!r} is not a whole number (below 2^53)")
    return a.astype(np.int64)


def assemble_packing(where: str, ids: np.ndarray, x: np.ndarray, z: np.ndarray, radius: np.ndarray,
                     mass: np.ndarray, pair_ids: np.ndarray, pair_force: np.ndarray, width: float, u: Units,
                     *, x_origin: float = 0.0, floor: float = 0.0, wall_force: np.ndarray | None = None,
                     tolerance: float = DEFAULT_TOLERANCE, allow_unbalanced: bool = False,
                     provenance: Mapping | None = None, report: ImportReport | None = None,
                     friction_floor: bool = False, contact_tolerance: float = CONTACT_TOLERANCE) -> Packing:
    """One static packing from source arrays (see the module docstring).
    ``pair_force[k]`` is the force between ``pair_ids[k]`` in either sign
    convention; ``where`` names the source in every error."""
    ids = _integer_ids(where, "particle", ids)
    n = ids.size
    if n == 0:
        raise ImportError_(f"{where}: no particles")
    order = np.argsort(ids, kind="stable")
    ids_sorted = ids[order]
    if np.any(np.diff(ids_sorted) == 0):
        dup = ids_sorted[np.flatnonzero(np.diff(ids_sorted) == 0)[0]]
        raise ImportError_(f"{where}: particle id {dup} appears twice")
    if not (math.isfinite(width) and width > 0):
        raise ImportError_(f"{where}: box width must be > 0, got {width!r}")
    for name, arr in (("x", x), ("z", z), ("radius", radius), ("mass", mass)):
        if not np.all(np.isfinite(arr)):
            raise ImportError_(f"{where}: column {name} has non-finite values")
    if np.any(np.asarray(radius) <= 0) or np.any(np.asarray(mass) <= 0):
        raise ImportError_(f"{where}: radii and masses must be > 0")
    L, F = u.length, u.force
    pos = np.column_stack([np.mod((np.asarray(x, float)[order] - x_origin) / L, width / L),
                           (np.asarray(z, float)[order] - floor) / L])
    rad = np.asarray(radius, float)[order] / L
    if np.any(pos[:, 1] < 0.0):
        k = int(np.argmin(pos[:, 1]))
        raise ImportError_(f"{where}: particle {ids_sorted[k]} has its centre {-pos[k, 1] * L:.6g} below the floor "
                           f"at {floor:g} (source units): the wrong floor, or the wrong vertical axis?")
    weight = np.asarray(mass, float)[order] * u.gravity / F  # masses as weights m g, in force units
    w = width / L
    # pairs
    pair_ids = _integer_ids(where, "pair", pair_ids).reshape(-1, 2)
    pf = np.asarray(pair_force, float).reshape(-1, 2) / F
    if not np.all(np.isfinite(pf)):
        raise ImportError_(f"{where}: pair forces have non-finite values")
    idx = np.searchsorted(ids_sorted, pair_ids)
    idx = np.minimum(idx, n - 1)
    found = ids_sorted[idx] == pair_ids
    if not found.all():
        bad = pair_ids[~found][0]
        raise ImportError_(f"{where}: pair id {bad} is not an atom of the same timestep")
    zero = np.all(pf == 0.0, axis=1)
    if report is not None:
        report.zero_force_pairs += int(zero.sum())
    idx, pf = idx[~zero], pf[~zero]
    if np.any(idx[:, 0] == idx[:, 1]):
        raise ImportError_(f"{where}: a pair joins a particle to itself")
    d = pos[idx[:, 0]] - pos[idx[:, 1]]  # from the second to the first particle
    d[:, 0] = units.minimum_image(d[:, 0], w)
    dot = np.sum(d * pf, axis=1)
    frac = float(np.mean(dot > 0)) if dot.size else 1.0
    if frac >= SIGN_CONSISTENCY:
        sign, text = 1.0, "force on the first particle by the second"
    elif frac <= 1.0 - SIGN_CONSISTENCY:
        sign, text = -1.0, "force on the second particle by the first"
    else:
        raise ImportError_(f"{where}: cannot tell the sign convention of the pair forces: {100 * frac:.1f} % "
                           "are repulsive as force-on-first, the rest as force-on-second (attractive forces, or "
                           "the wrong force columns?)")
    if report is not None:
        report.sign = text if not report.sign or report.sign == text else "mixed between packings"
    force_on_first = sign * pf
    swap = idx[:, 0] > idx[:, 1]
    pairs = np.where(swap[:, None], idx[:, ::-1], idx)
    cf = np.where(swap[:, None], -force_on_first, force_on_first)
    order_p = np.lexsort((pairs[:, 1], pairs[:, 0]))
    pairs, cf = pairs[order_p], cf[order_p]
    if pairs.shape[0] > 1:
        same = np.all(pairs[1:] == pairs[:-1], axis=1)
        if same.any():
            a, b = pairs[np.flatnonzero(same)[0]]
            raise ImportError_(f"{where}: the pair ({ids_sorted[a]}, {ids_sorted[b]}) is listed twice")
    # wall
    if wall_force is not None:
        if friction_floor:
            raise ImportError_(f"{where}: a frictional floor needs the wall forces derived (no wall_force column)")
        wf_all = np.asarray(wall_force, float)[order] / F
        if np.any(wf_all < 0) or not np.all(np.isfinite(wf_all)):
            raise ImportError_(f"{where}: wall forces must be finite and >= 0")
        wall = np.flatnonzero(wf_all > 0).astype(np.int32)
        wall_f = wf_all[wall]
    wall_fx = None
    if wall_force is None:
        fc = np.zeros((n, 2))
        np.add.at(fc, pairs[:, 0], cf)
        np.add.at(fc, pairs[:, 1], -cf)
        fz = fc[:, 1]
        wall = np.flatnonzero(pos[:, 1] < rad).astype(np.int32)
        wall_f = weight[wall] - fz[wall]
        if friction_floor:
            wall_fx = -fc[wall, 0]
        if np.any(wall_f < -tolerance * weight[wall]):
            k = wall[np.argmin(wall_f / weight[wall])]
            raise ImportError_(f"{where}: particle {ids_sorted[k]} touches the floor but is pulled up "
                               f"({wall_f.min():.3g} m g): not a static packing on a floor at {floor:g}")
        wall_f = np.maximum(wall_f, 0.0)
        if report is not None:
            report.wall_derived = True
    prov = {"engine": "import", **(dict(provenance) if provenance else {}), "import_length_unit": L,
            "import_force_unit": F, "import_gravity": u.gravity}
    pk = Packing(position=pos, radius=rad, mass=weight / units.GRAVITY, contact_pairs=pairs.astype(np.int32),
                 contact_force=cf, wall_particles=wall, wall_force=wall_f, width=float(w), attrs=prov,
                 wall_force_x=wall_fx)
    try:
        check_contact_geometry(pk, contact_tolerance, labels=ids_sorted)
    except GeometryError as exc:
        raise ImportError_(f"{where}: {exc}: the wrong box width, length unit or radius column? "
                           f"(--contact-tolerance {contact_tolerance:g})") from None
    worst = float(net_force_residual(pk).max())
    if report is not None:
        report.packings += 1
        report.contacts += int(pairs.shape[0])
        report.worst_residual = max(report.worst_residual, worst)
    if worst > tolerance:
        msg = (f"{where}: not static: worst force residual {worst:.3g} m g (particle "
               f"{ids_sorted[int(np.argmax(net_force_residual(pk)))]}) exceeds {tolerance:g}")
        if not allow_unbalanced:
            raise ImportError_(msg + " (--allow-unbalanced imports it anyway)")
        if report is not None:
            report.unbalanced.append(msg)
    return pk


# --- LAMMPS text dumps ------------------------------------------------------------------

@dataclass(frozen=True)
class DumpFrame:
    """One timestep of a LAMMPS text dump (``dump custom`` or ``dump local``)."""

    path: str
    timestep: int
    box: np.ndarray
    """(3, 2) lower and upper bounds of x, y, z."""
    columns: tuple[str, ...]
    data: np.ndarray
    """(rows, columns) float64."""

    def column(self, name: str) -> np.ndarray:
        return self.data[:, self.columns.index(name)]


def read_dump(path: str) -> list[DumpFrame]:
    """Every frame of a LAMMPS text dump; :class:`ImportError_` names the file,
    the line and the problem."""
    try:
        with open(path) as fh:
            lines = fh.read().splitlines()
    except (OSError, UnicodeDecodeError) as exc:
        raise ImportError_(f"{path}: cannot read ({exc.__class__.__name__}: {exc})") from None
    frames: list[DumpFrame] = []
    i, n = 0, len(lines)

    def need(k: int, what: str) -> None:
        if k >= n:
            raise ImportError_(f"{path}: ends inside a frame (expected {what} at line {k + 1})")

    while i < n:
        if not lines[i].strip():
            i += 1
            continue
        if lines[i].strip() != "ITEM: TIMESTEP":
            raise ImportError_(f"{path}: line {i + 1}: expected 'ITEM: TIMESTEP', found {lines[i][:40]!r} "
                               "(not a LAMMPS text dump?)")
        need(i + 1, "the timestep")
        try:
            step = int(lines[i + 1].split()[0])
        except (ValueError, IndexError):
            raise ImportError_(f"{path}: line {i + 2}: timestep is not an integer") from None
        need(i + 3, "the number of rows")
        if not lines[i + 2].startswith("ITEM: NUMBER OF"):
            raise ImportError_(f"{path}: line {i + 3}: expected 'ITEM: NUMBER OF ATOMS' or 'ENTRIES'")
        try:
            rows = int(lines[i + 3].split()[0])
        except (ValueError, IndexError):
            raise ImportError_(f"{path}: line {i + 4}: number of rows is not an integer") from None
        k = i + 4
        need(k, "'ITEM: BOX BOUNDS'")
        if not lines[k].startswith("ITEM: BOX BOUNDS"):
            raise ImportError_(f"{path}: line {k + 1}: expected 'ITEM: BOX BOUNDS'")
        need(k + 3, "the box bounds")
        try:
            box = np.array([[float(v) for v in lines[k + 1 + d].split()[:2]] for d in range(3)])
        except ValueError:
            raise ImportError_(f"{path}: line {k + 2}: box bounds are not numbers") from None
        k += 4
        need(k, "'ITEM: ATOMS' or 'ITEM: ENTRIES'")
        head = lines[k].split()
        if len(head) < 3 or head[0] != "ITEM:" or head[1] not in ("ATOMS", "ENTRIES"):
            raise ImportError_(f"{path}: line {k + 1}: expected 'ITEM: ATOMS ...' or 'ITEM: ENTRIES ...'")
        columns = tuple(head[2:])
        body = lines[k + 1: k + 1 + rows]
        if len(body) < rows:
            raise ImportError_(f"{path}: timestep {step}: {rows} rows announced, {len(body)} present (truncated?)")
        try:
            data = np.array([[float(v) for v in line.split()] for line in body],
                            dtype=np.float64).reshape(rows, len(columns))  # rows = 0: no pair at all
        except ValueError:
            raise ImportError_(f"{path}: timestep {step}: a row is not all numbers or has the wrong length") from None
        if rows and data.shape[1] != len(columns):
            raise ImportError_(f"{path}: timestep {step}: rows have {data.shape[1]} values, header names "
                               f"{len(columns)} columns")
        frames.append(DumpFrame(str(path), step, box, columns, data))
        i = k + 1 + rows
    if not frames:
        raise ImportError_(f"{path}: empty dump (no timestep)")
    return frames


ATOM_QUANTITIES = ("id", "x", "z", "radius", "mass", "wall_force")
PAIR_QUANTITIES = ("id1", "id2", "fx", "fz", "ftx", "ftz")
OPTIONAL_QUANTITIES = ("wall_force", "ftx", "ftz")


def default_lammps_columns(vertical: str = "y") -> dict[str, str]:
    """Column of each granstat quantity in the dumps granstat's own LAMMPS deck
    writes (:mod:`granstat.lammps`): atoms ``id x y radius mass``, pairs
    ``c_ids[1] c_ids[2] c_pf[1..3]`` (compute property/local patom1 patom2;
    compute pair/local fx fy fz p1 p2 p3, the last three the tangential force
    of pair_style granular)."""
    if vertical not in ("y", "z"):
        raise ImportError_(f"--vertical must be y or z, got {vertical!r}")
    z_force = "c_pf[2]" if vertical == "y" else "c_pf[3]"
    z_tang = "c_pf[5]" if vertical == "y" else "c_pf[6]"
    return {"id": "id", "x": "x", "z": vertical, "radius": "radius", "mass": "mass", "wall_force": "",
            "id1": "c_ids[1]", "id2": "c_ids[2]", "fx": "c_pf[1]", "fz": z_force, "ftx": "c_pf[4]", "ftz": z_tang}


def parse_map(items: Sequence[str], vertical: str = "y") -> dict[str, str]:
    """``["id1=c_p[1]", ...]`` -> the column map (defaults for the rest)."""
    cols = default_lammps_columns(vertical)
    for item in items:
        name, sep, col = item.partition("=")
        if not sep or not col:
            raise ImportError_(f"--map {item!r}: expected NAME=COLUMN")
        if name not in cols:
            raise ImportError_(f"--map {item!r}: unknown quantity {name!r} (one of {', '.join(cols)})")
        cols[name] = col
    return cols


def import_lammps(atom_files: Sequence[str], contact_files: Sequence[str], columns: Mapping[str, str],
                  *, vertical: str = "y", floor: float = 0.0, gravity: float = 1.0,
                  length_unit: float | None = None, force_unit: float | None = None,
                  tolerance: float = DEFAULT_TOLERANCE, allow_unbalanced: bool = False,
                  friction_floor: bool = False, contact_tolerance: float = CONTACT_TOLERANCE
                  ) -> tuple[list[tuple[int, Packing]], ImportReport]:
    """Packings from LAMMPS text dumps: ``atom_files`` (``dump custom``) and
    ``contact_files`` (``dump local`` of the pair ids and forces), frame by
    frame: the k-th frame over all atom files goes with the k-th over all
    contact files, and their timesteps must agree.  Each frame becomes one
    realization, numbered from 0.  Everything is read and checked before
    anything is returned."""
    atoms = [fr for p in atom_files for fr in read_dump(p)]
    pairs = [fr for p in contact_files for fr in read_dump(p)]
    if len(atoms) != len(pairs):
        raise ImportError_(f"{len(atoms)} atom frames ({', '.join(map(str, atom_files))}) but {len(pairs)} contact "
                           f"frames ({', '.join(map(str, contact_files))})")
    lateral = 0  # x: the periodic direction
    for a, p in zip(atoms, pairs):
        if a.timestep != p.timestep:
            raise ImportError_(f"{a.path} timestep {a.timestep} is paired with {p.path} timestep {p.timestep}: "
                               "the atom and contact dumps must hold the same timesteps in the same order")
        defaults = default_lammps_columns(vertical)
        for fr, names in ((a, ATOM_QUANTITIES), (p, PAIR_QUANTITIES)):
            for q in names:
                col = columns.get(q, "")
                optional = q in OPTIONAL_QUANTITIES and (not col or (col == defaults[q] and col not in fr.columns))
                if not optional and col not in fr.columns:
                    raise ImportError_(f"{fr.path} timestep {fr.timestep}: no column {col!r} for {q} "
                                       f"(columns: {' '.join(fr.columns)}; name it with --map {q}=COLUMN)")
    all_r = np.concatenate([a.column(columns["radius"]) for a in atoms])
    all_m = np.concatenate([a.column(columns["mass"]) for a in atoms])
    if all_r.size == 0:
        raise ImportError_(f"{atom_files[0]}: no atoms")
    u = source_units(all_r, all_m, gravity, length_unit, force_unit, where=str(atom_files[0]))
    report = ImportReport(units=u)
    out = []
    for index, (a, p) in enumerate(zip(atoms, pairs)):
        where = f"{a.path} timestep {a.timestep}"
        fx, fz = p.column(columns["fx"]), p.column(columns["fz"])
        for q, target in (("ftx", "fx"), ("ftz", "fz")):
            col = columns.get(q, "")
            if col and col in p.columns:
                if target == "fx":
                    fx = fx + p.column(col)
                else:
                    fz = fz + p.column(col)
        wf = a.column(columns["wall_force"]) if columns.get("wall_force") else None
        width = float(a.box[lateral, 1] - a.box[lateral, 0])
        pk = assemble_packing(where, a.column(columns["id"]), a.column(columns["x"]), a.column(columns["z"]),
                              a.column(columns["radius"]), a.column(columns["mass"]),
                              np.column_stack([p.column(columns["id1"]), p.column(columns["id2"])]),
                              np.column_stack([fx, fz]), width, u, x_origin=float(a.box[lateral, 0]), floor=floor,
                              wall_force=wf, tolerance=tolerance, allow_unbalanced=allow_unbalanced,
                              provenance={"source": str(a.path), "timestep": int(a.timestep)}, report=report,
                              friction_floor=friction_floor, contact_tolerance=contact_tolerance)
        out.append((index, pk))
    return out, report


# --- CSV tables -------------------------------------------------------------------------

CSV_FORMAT_HELP = """\
particles CSV: one row per particle, header row with columns
  id, x, z, radius, mass       (z = height, the vertical; any units)
  realization                  (optional: several packings in one file; default 0)
  wall_force                   (optional: upward force of the floor; else derived from the balance)
contacts CSV: one row per contact, header row with columns
  id1, id2, fx, fz             (the force between id1 and id2; the sign convention is worked out)
  realization                  (optional, as above)
Lengths and forces in any consistent units (see --gravity, --length-unit, --force-unit);
the box is periodic in x with period --width."""


def import_csv(particles_path: str, contacts_path: str, width: float, *, floor: float = 0.0, gravity: float = 1.0,
               length_unit: float | None = None, force_unit: float | None = None,
               tolerance: float = DEFAULT_TOLERANCE, allow_unbalanced: bool = False,
               contact_tolerance: float = CONTACT_TOLERANCE) -> tuple[list[tuple[int, Packing]], ImportReport]:
    """Packings from two CSV tables (:data:`CSV_FORMAT_HELP`)."""
    import pandas as pd

    tables = {}
    for what, path, needed in (("particles", particles_path, ("id", "x", "z", "radius", "mass")),
                               ("contacts", contacts_path, ("id1", "id2", "fx", "fz"))):
        try:
            df = pd.read_csv(path, comment="#")
        except FileNotFoundError:
            raise ImportError_(f"{path}: no such file") from None
        except (pd.errors.ParserError, pd.errors.EmptyDataError, UnicodeDecodeError, OSError) as exc:
            raise ImportError_(f"{path}: cannot read as CSV ({str(exc).strip().splitlines()[0] if str(exc).strip() else 'empty'})") from None
        df.columns = [str(c).strip() for c in df.columns]
        missing = [c for c in needed if c not in df.columns]
        if missing:
            raise ImportError_(f"{path}: missing column(s) {', '.join(missing)} ({what} need {', '.join(needed)})")
        if df.empty:  # a header alone (no contacts, say): pandas reads its columns as text
            df = df.astype(np.float64)
        for c in needed + tuple(c for c in ("realization", "wall_force") if c in df.columns):
            if not pd.api.types.is_numeric_dtype(df[c]):
                raise ImportError_(f"{path}: column {c!r} is not numeric")
        if "realization" not in df.columns:
            df["realization"] = 0
        tables[what] = df
    if tables["particles"].empty:
        raise ImportError_(f"{particles_path}: no particles")
    parts, cons = tables["particles"], tables["contacts"]
    u = source_units(parts["radius"].to_numpy(float), parts["mass"].to_numpy(float), gravity, length_unit, force_unit,
                     where=str(particles_path))
    report = ImportReport(units=u)
    out = []
    extra = set(cons["realization"]) - set(parts["realization"])
    if extra:
        raise ImportError_(f"{contacts_path}: realization {sorted(extra)[0]} has contacts but no particles")
    for real, p in parts.groupby("realization", sort=True):
        c = cons[cons["realization"] == real]
        where = f"{particles_path} realization {real}"
        wf = p["wall_force"].to_numpy(float) if "wall_force" in p.columns else None
        pk = assemble_packing(where, p["id"].to_numpy(), p["x"].to_numpy(float), p["z"].to_numpy(float),
                              p["radius"].to_numpy(float), p["mass"].to_numpy(float),
                              c[["id1", "id2"]].to_numpy(), c[["fx", "fz"]].to_numpy(float), float(width), u,
                              floor=floor, wall_force=wf, tolerance=tolerance, allow_unbalanced=allow_unbalanced,
                              provenance={"source": str(particles_path)}, report=report,
                              contact_tolerance=contact_tolerance)
        out.append((int(real), pk))
    return out, report
