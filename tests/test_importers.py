"""Packings from other sources: LAMMPS dumps (written here, or by LAMMPS itself) and CSV tables."""

import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from granstat.engine import net_force_residual
from granstat.units import minimum_image
from granstat.importers import ImportError_, default_lammps_columns, import_csv, import_lammps, parse_map

LMP = shutil.which("lmp") or shutil.which("lmp_serial")
needs_lammps = pytest.mark.skipif(LMP is None, reason="LAMMPS not installed (apt-get install lammps; .ci/run does)")


def write_lammps_dumps(packings, atoms_path, pairs_path, *, atom_cols=("id", "x", "y", "radius", "mass"),
                       pair_cols=("c_ids[1]", "c_ids[2]", "c_pf[1]", "c_pf[2]", "c_pf[3]"), sign=1.0,
                       scale_length=1.0, scale_force=1.0, shuffle=None, timesteps=None, zero_pairs=0):
    """granstat packings as LAMMPS text dumps, as a deck with `dump custom` of the atoms and
    `dump local` of property/local + pair/local would write them (ids from 1, vertical y)."""
    a_lines, p_lines = [], []
    for k, pk in enumerate(packings):
        step = timesteps[k] if timesteps else 1000 * k
        n = pk.n
        order = np.arange(n) if shuffle is None else shuffle.permutation(n)
        box = [f"0 {float(pk.width * scale_length)!r}", f"-1 {float(100 * scale_length)!r}", "-0.5 0.5"]
        a_lines += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ATOMS", str(n), "ITEM: BOX BOUNDS pp ff pp", *box,
                    "ITEM: ATOMS " + " ".join(atom_cols)]
        for i in order:
            vals = {"id": i + 1, "x": pk.position[i, 0] * scale_length, "y": pk.position[i, 1] * scale_length,
                    "radius": pk.radius[i] * scale_length, "mass": pk.mass[i] * scale_force}
            a_lines.append(" ".join(repr(float(vals[c])) if c != "id" else str(vals[c])
                                    for c in ("id", "x", "y", "radius", "mass")))
        m = pk.contact_pairs.shape[0]
        rows = []
        for (i, j), f in zip(pk.contact_pairs, pk.contact_force):
            rows.append(f"{i + 1} {j + 1} {float(sign * f[0] * scale_force)!r} {float(sign * f[1] * scale_force)!r} 0")
        for z in range(zero_pairs):  # neighbours within the cutoff that do not push
            rows.append(f"{pk.contact_pairs[z, 0] + 1} {n} 0 0 0")
        p_lines += ["ITEM: TIMESTEP", str(step), "ITEM: NUMBER OF ENTRIES", str(m + zero_pairs),
                    "ITEM: BOX BOUNDS pp ff pp", *box, "ITEM: ENTRIES " + " ".join(pair_cols), *rows]
    atoms_path.write_text("\n".join(a_lines) + "\n")
    pairs_path.write_text("\n".join(p_lines) + "\n")


def assert_same_packing(a, b, atol=1e-12):
    np.testing.assert_allclose(a.position, b.position, atol=atol, rtol=0)
    np.testing.assert_allclose(a.radius, b.radius, atol=atol, rtol=0)
    np.testing.assert_allclose(a.mass, b.mass, rtol=1e-12)
    oa = np.lexsort((a.contact_pairs[:, 1], a.contact_pairs[:, 0]))  # the same contacts, in any order
    ob = np.lexsort((b.contact_pairs[:, 1], b.contact_pairs[:, 0]))
    np.testing.assert_array_equal(a.contact_pairs[oa], b.contact_pairs[ob])
    np.testing.assert_allclose(a.contact_force[oa], b.contact_force[ob], rtol=1e-12, atol=1e-12)
    np.testing.assert_array_equal(a.wall_particles, b.wall_particles)
    assert a.width == pytest.approx(b.width, rel=1e-14)


@pytest.mark.parametrize("sign", [1.0, -1.0], ids=["force-on-first", "force-on-second"])
def test_lammps_round_trip_recovers_the_arrays(tmp_path, small_packings, sign):
    write_lammps_dumps(small_packings[:2], tmp_path / "a.dump", tmp_path / "p.dump", sign=sign, zero_pairs=3,
                       shuffle=np.random.default_rng(0))
    out, report = import_lammps([tmp_path / "a.dump"], [tmp_path / "p.dump"], default_lammps_columns("y"),
                                length_unit=1.0, force_unit=1.0)
    assert [i for i, _ in out] == [0, 1]
    for (_, got), want in zip(out, small_packings):
        assert_same_packing(got, want)
        # the derived wall forces close the balance as the stored ones do
        np.testing.assert_allclose(got.wall_force, want.wall_force, atol=2e-4 * want.mass.max())
        assert net_force_residual(got).max() < 1e-3
    assert report.zero_force_pairs == 6 and report.wall_derived
    assert report.sign.startswith("force on the first" if sign > 0 else "force on the second")


def test_a_lammps_timestep_without_pairs_is_a_packing_without_contacts(tmp_path, small_packings, small_params):
    """`dump local` writes 'ITEM: NUMBER OF ENTRIES 0' and no row when no pair is within the
    cutoff (grains resting on the floor alone): that timestep imports with no contact (before, the
    empty body failed to reshape: 'a row is not all numbers'), beside one with contacts."""
    from granstat.engine import make_packing

    lone = make_packing(type(small_params)(n=3, width=5.0), seed=0)
    assert lone.contact_pairs.shape[0] == 0
    write_lammps_dumps([lone, small_packings[0]], tmp_path / "a.dump", tmp_path / "p.dump")
    assert "ITEM: NUMBER OF ENTRIES\n0\n" in (tmp_path / "p.dump").read_text()
    out, report = import_lammps([tmp_path / "a.dump"], [tmp_path / "p.dump"], default_lammps_columns("y"),
                                length_unit=1.0, force_unit=1.0)
    for (_, got), want in zip(out, (lone, small_packings[0])):
        assert_same_packing(got, want)
        assert net_force_residual(got).max() < 1e-3


def test_lammps_import_converts_units_and_states_them(tmp_path, small_packings):
    """Dumps in other units (lengths x 3.7, forces x 250): the default units bring back granstat's."""
    write_lammps_dumps(small_packings[:1], tmp_path / "a.dump", tmp_path / "p.dump", scale_length=3.7,
                       scale_force=250.0)
    (_, pk), = import_lammps([tmp_path / "a.dump"], [tmp_path / "p.dump"], default_lammps_columns("y"))[0]
    ref = small_packings[0]
    d = 2 * ref.radius.mean()  # the default length unit: the sample's mean diameter
    np.testing.assert_allclose(pk.radius, ref.radius / d, rtol=1e-12)
    m_mean = (2 * ref.radius.mean()) ** 3  # m = (2r)^3 at the mean radius
    o = np.lexsort((ref.contact_pairs[:, 1], ref.contact_pairs[:, 0]))  # the importer sorts the pairs
    np.testing.assert_allclose(pk.contact_force, ref.contact_force[o] / m_mean, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(pk.mass, ref.mass / m_mean, rtol=1e-12)
    assert pk.attrs["import_length_unit"] == pytest.approx(3.7 * d)
    assert pk.attrs["import_force_unit"] == pytest.approx(250.0 * m_mean)


def test_lammps_import_of_someone_elses_columns_with_map(tmp_path, small_packings):
    """Another deck: vertical z, atoms 'id type xu zu r m', pairs 'c_p[1] c_p[2] c_f[1] c_f[2] c_f[3]'
    (fx, fy, fz with z vertical); renamed columns are found through --map, in the CLI."""
    pk = small_packings[0]
    lines = ["ITEM: TIMESTEP", "500", "ITEM: NUMBER OF ATOMS", str(pk.n), "ITEM: BOX BOUNDS pp pp ff",
             f"0 {pk.width!r}", "-0.5 0.5", "-1 100", "ITEM: ATOMS id type xu zu r m"]
    lines += [f"{i + 1} 1 {float(pk.position[i, 0])!r} {float(pk.position[i, 1])!r} {float(pk.radius[i])!r} "
              f"{float(pk.mass[i])!r}" for i in range(pk.n)]
    (tmp_path / "atoms.txt").write_text("\n".join(lines) + "\n")
    rows = [f"{i + 1} {j + 1} {float(f[0])!r} 0 {float(f[1])!r}" for (i, j), f in zip(pk.contact_pairs, pk.contact_force)]
    plines = ["ITEM: TIMESTEP", "500", "ITEM: NUMBER OF ENTRIES", str(len(rows)), "ITEM: BOX BOUNDS pp pp ff",
              f"0 {pk.width!r}", "-0.5 0.5", "-1 100", "ITEM: ENTRIES c_p[1] c_p[2] c_f[1] c_f[2] c_f[3]", *rows]
    (tmp_path / "pairs.txt").write_text("\n".join(plines) + "\n")
    out = tmp_path / "imported.h5"
    res = subprocess.run([sys.executable, "-m", "granstat.cli", "import", "lammps", "--atoms", tmp_path / "atoms.txt",
                          "--contacts", tmp_path / "pairs.txt", "--vertical", "z", "--map", "x=xu", "--map", "z=zu",
                          "--map", "radius=r", "--map", "mass=m", "--map", "id1=c_p[1]", "--map", "id2=c_p[2]",
                          "--map", "fx=c_f[1]", "--map", "fz=c_f[3]", "--length-unit", "1", "--force-unit", "1",
                          "-o", out], capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    from granstat.io import read_packings

    (_, got), = read_packings(out)
    assert_same_packing(got, pk)
    assert "force on the first particle by the second" in res.stderr


def _bad(tmp_path, small_packings, kind):
    a, p = tmp_path / "a.dump", tmp_path / "p.dump"
    write_lammps_dumps(small_packings[:2], a, p)
    if kind == "missing column":
        a.write_text(a.read_text().replace("ITEM: ATOMS id x y radius mass", "ITEM: ATOMS id x y diameter mass"))
        return [a], [p], "no column 'radius' for radius"
    if kind == "pair id not an atom":
        text = p.read_text().splitlines()
        k = next(i for i, line in enumerate(text) if line.startswith("ITEM: ENTRIES")) + 1
        text[k] = "99999 " + text[k].split(" ", 1)[1]
        p.write_text("\n".join(text) + "\n")
        return [a], [p], "pair id 99999 is not an atom"
    if kind == "unbalanced":
        text = p.read_text().splitlines()
        k = next(i for i, line in enumerate(text) if line.startswith("ITEM: ENTRIES")) + 1
        i, j, fx, fz, f3 = text[k].split()
        text[k] = f"{i} {j} {3 * float(fx)!r} {3 * float(fz)!r} {f3}"
        p.write_text("\n".join(text) + "\n")
        return [a], [p], "not static"
    if kind == "empty dump":
        p.write_text("")
        return [a], [p], "empty dump"
    if kind == "timesteps differ":
        write_lammps_dumps(small_packings[:2], a, p, timesteps=[0, 1000])
        a2 = tmp_path / "a2.dump"
        write_lammps_dumps(small_packings[:2], a2, tmp_path / "unused.dump", timesteps=[0, 2000])
        return [a2], [p], "timestep 2000 is paired with"
    if kind in ("pair id not a whole number", "particle id too large for a double"):
        path, head, col, value = ((p, "ITEM: ENTRIES", 0, "1.5") if kind.startswith("pair")
                                  else (a, "ITEM: ATOMS", 0, "1e20"))
        text = path.read_text().splitlines()
        k = next(i for i, line in enumerate(text) if line.startswith(head)) + 1
        fields = text[k].split()
        fields[col] = value  # a cast to an integer would read 1 and garbage
        text[k] = " ".join(fields)
        path.write_text("\n".join(text) + "\n")
        return [a], [p], f"id {float(value)!r} is not a whole number"
    if kind == "centre below the floor":
        text = a.read_text().splitlines()
        k = next(i for i, line in enumerate(text) if line.startswith("ITEM: ATOMS")) + 1
        fields = text[k].split()
        fields[2] = "-5.0"  # y, the vertical axis
        text[k] = " ".join(fields)
        a.write_text("\n".join(text) + "\n")
        return [a], [p], "has its centre 5 below the floor"
    raise AssertionError(kind)


BAD = ["missing column", "pair id not an atom", "unbalanced", "empty dump", "timesteps differ",
       "pair id not a whole number", "particle id too large for a double", "centre below the floor"]


@pytest.mark.parametrize("kind", BAD)
def test_bad_lammps_input_gives_one_line_naming_the_file_and_no_output(tmp_path, small_packings, kind):
    atoms, pairs, message = _bad(tmp_path, small_packings, kind)
    with pytest.raises(ImportError_, match=re.escape(message)):
        import_lammps(atoms, pairs, default_lammps_columns("y"))
    out = tmp_path / "out" / "x.h5"
    out.parent.mkdir()
    res = subprocess.run([sys.executable, "-m", "granstat.cli", "import", "lammps", "--atoms", *atoms,
                          "--contacts", *pairs, "-o", out], capture_output=True, text=True)
    lines = res.stderr.strip().splitlines()
    assert res.returncode == 1 and len(lines) == 1 and "Traceback" not in res.stderr, res.stderr
    assert message in lines[0] and (str(atoms[0]) in lines[0] or str(pairs[0]) in lines[0])
    assert not list(out.parent.iterdir())


def test_unbalanced_packing_is_imported_only_when_allowed(tmp_path, small_packings):
    atoms, pairs, _ = _bad(tmp_path, small_packings, "unbalanced")
    out, report = import_lammps(atoms, pairs, default_lammps_columns("y"), allow_unbalanced=True)
    assert len(out) == 2 and report.unbalanced and report.worst_residual > 1e-3


def test_map_rejects_unknown_names():
    with pytest.raises(ImportError_, match="unknown quantity 'weight'"):
        parse_map(["weight=m"])
    with pytest.raises(ImportError_, match="NAME=COLUMN"):
        parse_map(["id1"])


def test_csv_import_with_several_realizations(tmp_path, small_packings):
    import pandas as pd

    parts, cons = [], []
    for k, pk in enumerate(small_packings[:2]):
        parts.append(pd.DataFrame({"realization": k, "id": np.arange(pk.n) + 10, "x": pk.position[:, 0],
                                   "z": pk.position[:, 1], "radius": pk.radius, "mass": pk.mass}))
        cons.append(pd.DataFrame({"realization": k, "id1": pk.contact_pairs[:, 1] + 10,  # reversed order and sign
                                  "id2": pk.contact_pairs[:, 0] + 10, "fx": -pk.contact_force[:, 0],
                                  "fz": -pk.contact_force[:, 1]}))
    pd.concat(parts).to_csv(tmp_path / "p.csv", index=False)
    pd.concat(cons).to_csv(tmp_path / "c.csv", index=False)
    out, report = import_csv(tmp_path / "p.csv", tmp_path / "c.csv", small_packings[0].width, length_unit=1.0,
                             force_unit=1.0)
    for (_, got), want in zip(out, small_packings):
        assert_same_packing(got, want)
    (tmp_path / "bad.csv").write_text("id,x,z,radius\n1,0,0.5,0.5\n")
    with pytest.raises(ImportError_, match="missing column"):
        import_csv(tmp_path / "bad.csv", tmp_path / "c.csv", 8.0)


def test_csv_import_of_a_packing_without_contacts_and_of_bad_radii(tmp_path, small_params):
    """Grains resting on the floor alone: a contacts file with its header and no row imports them,
    each carried by its wall force (before, pandas read the empty columns as text: 'not
    numeric').  A radius or mass that is not > 0 is named before the units are made from them."""
    from granstat.engine import make_packing

    lone = make_packing(type(small_params)(n=3, width=5.0), seed=0)
    assert lone.contact_pairs.shape[0] == 0 and lone.wall_particles.size == 3
    wall = np.zeros(lone.n)
    wall[lone.wall_particles] = lone.wall_force
    rows = "".join(f"{i},{x!r},{z!r},{r!r},{m!r},{w!r}\n" for i, ((x, z), r, m, w)
                   in enumerate(zip(lone.position.tolist(), lone.radius.tolist(), lone.mass.tolist(), wall.tolist())))
    (tmp_path / "p.csv").write_text("id,x,z,radius,mass,wall_force\n" + rows)
    (tmp_path / "c.csv").write_text("id1,id2,fx,fz\n")
    out, report = import_csv(tmp_path / "p.csv", tmp_path / "c.csv", lone.width, length_unit=1.0, force_unit=1.0)
    (_, got), = out
    assert_same_packing(got, lone)
    bad = rows.replace(f",{float(lone.radius[1])!r},", ",-0.5,", 1)
    assert bad != rows
    (tmp_path / "bad.csv").write_text("id,x,z,radius,mass,wall_force\n" + bad)
    with pytest.raises(ImportError_, match="bad.csv: every radius must be finite and > 0"):
        import_csv(tmp_path / "bad.csv", tmp_path / "c.csv", lone.width)


def test_contacts_must_agree_with_the_geometry_to_the_tolerance(tmp_path, small_packings):
    """A pair with a force must touch, and overlapping particles must push, to within
    ``contact_tolerance`` of ``r_i + r_j``.  The radii shrunk by a factor open every contact by up
    to that factor less its overlap (the wall forces given, so that the wall particles stay
    those of the packing): 1.5 % imports, 3 % does not unless the tolerance allows it; the box
    period given as half the true one stacks particles into each other, with no force."""
    import pandas as pd

    pk = small_packings[0]
    wall = np.zeros(pk.n)
    wall[pk.wall_particles] = pk.wall_force
    contacts = pd.DataFrame({"id1": pk.contact_pairs[:, 0], "id2": pk.contact_pairs[:, 1],
                             "fx": pk.contact_force[:, 0], "fz": pk.contact_force[:, 1]})
    contacts.to_csv(tmp_path / "c.csv", index=False)
    d = pk.position[pk.contact_pairs[:, 1]] - pk.position[pk.contact_pairs[:, 0]]
    overlap = 1.0 - np.hypot(minimum_image(d[:, 0], pk.width), d[:, 1]) / pk.radius[pk.contact_pairs].sum(axis=1)
    assert 0 < overlap.min() < 1e-3  # the loosest contact barely touches: shrinking opens it by the factor

    def particles(shrink):
        path = tmp_path / f"p{shrink}.csv"
        pd.DataFrame({"id": np.arange(pk.n), "x": pk.position[:, 0], "z": pk.position[:, 1],
                      "radius": pk.radius / shrink, "mass": pk.mass, "wall_force": wall}).to_csv(path, index=False)
        return path

    import_csv(particles(1.015), tmp_path / "c.csv", pk.width)
    with pytest.raises(ImportError_, match=r"have a contact force but are .* apart, 2\.[89]\d* % beyond"):
        import_csv(particles(1.03), tmp_path / "c.csv", pk.width)
    import_csv(particles(1.03), tmp_path / "c.csv", pk.width, contact_tolerance=0.05)
    with pytest.raises(ImportError_, match="overlap by .* with no force between them: the wrong box width"):
        import_csv(particles(1.0), tmp_path / "c.csv", pk.width / 2)


@needs_lammps
def test_a_real_lammps_packing_is_static_and_like_granstats(tmp_path):
    """LAMMPS from granstat's initial gas: the imported packing passes the static check
    and has the contact statistics of granstat's own md packing of the same system."""
    from granstat.analysis import ContactNetwork
    from granstat.engine import PackingParams, make_packing
    from granstat.lammps import make_packing_lammps

    params = PackingParams(n=150, width=8.0, protocol="md", max_steps=2_000_000, gas="lattice", gas_spacing=1.25)
    ours = make_packing(params, 1)  # a seed whose damped MD reaches the static criterion in both engines
    theirs = make_packing_lammps(params, 1)
    assert theirs.attrs["engine"] == "lammps" and theirs.attrs["kinetic_energy_per_particle"] < params.ke_tol
    assert net_force_residual(theirs).max() < 10 * params.force_tol
    # independent engines, chaotic dynamics: not the same packing, the same physics
    z_ours = ContactNetwork().compute(ours).n_above().mean() + ContactNetwork().compute(ours).n_below().mean()
    z_lmp = ContactNetwork().compute(theirs).n_above().mean() + ContactNetwork().compute(theirs).n_below().mean()
    assert abs(z_ours - z_lmp) < 0.25
    assert abs(len(theirs.wall_particles) - len(ours.wall_particles)) <= 2


def _lammps_velocity_x(tmp_path, position, velocity, radius, params, steps: int) -> float:
    """v_x of the first grain after ``steps`` steps of the LAMMPS deck's physics from this state."""
    from granstat.lammps import deck_header, write_data

    write_data(tmp_path / "state.data", position, velocity, radius, params, "test state")
    (tmp_path / "in.test").write_text(deck_header(params, data="state.data") +
                                      f"compute vx all reduce sum vx\nthermo_style custom step c_vx\nthermo {steps}\n"
                                      f'run {steps}\nprint "VX $(c_vx:%.17g)"\n')
    res = subprocess.run([LMP, "-in", "in.test", "-log", "none"], cwd=tmp_path, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout[-2000:]
    return float(next(ln.split()[1] for ln in res.stdout.splitlines() if ln.startswith("VX ")))


@needs_lammps
@pytest.mark.parametrize("floor_damping", [0.0, 1.0])
def test_lammps_floor_damping_is_granstats(tmp_path, floor_damping):
    """A grain resting on the floor and sliding along it at v_x = 0.3: LAMMPS' deck and granstat's
    kernel give the same v_x over the same steps, with the floor's tangential damping (v_x decays
    at ~15 per time unit) and without it (v_x stays: the frictionless floor's zero mode)."""
    from granstat.engine import PackingParams, simulate

    params = PackingParams(n=1, width=6.0, r_min=0.5, r_max=0.5, protocol="md", floor_damping=floor_damping)
    pos, vel, r = np.array([[3.0, 0.5 - params.deformation]]), np.array([[0.3, 0.0]]), np.array([0.5])
    steps = int(0.1 / params.dt)
    _, ours = simulate(pos, vel, r, params, steps)
    theirs = _lammps_velocity_x(tmp_path, pos, vel, r, params, steps)
    assert theirs == pytest.approx(ours[0, 0], rel=1e-9)
    assert ours[0, 0] == pytest.approx(0.3 if floor_damping == 0 else 0.3 * np.exp(-15 * 0.1), rel=0.3)


@needs_lammps
def test_a_frictional_lammps_packing_balances_its_forces(tmp_path):
    """mu = 0.5 with rolling resistance: static, every particle's forces (tangential parts and
    the floor's friction included) balance; fewer contacts than frictionless (isostaticity)."""
    from granstat.engine import PackingParams
    from granstat.lammps import Friction, make_packing_lammps

    params = PackingParams(n=150, width=8.0, protocol="md", max_steps=3_000_000)
    pk = make_packing_lammps(params, 7, friction=Friction(0.5, 0.1))
    assert pk.wall_force_x is not None and np.abs(pk.wall_force_x).max() > 0
    assert net_force_residual(pk).max() < 10 * params.force_tol
    d = pk.position[pk.contact_pairs[:, 1]] - pk.position[pk.contact_pairs[:, 0]]
    d[:, 0] -= pk.width * np.round(d[:, 0] / pk.width)
    normal = d / np.hypot(d[:, 0], d[:, 1])[:, None]
    fn = -np.sum(pk.contact_force * normal, axis=1)
    ft = np.abs(pk.contact_force[:, 0] * normal[:, 1] - pk.contact_force[:, 1] * normal[:, 0])
    assert np.all(fn > 0) and np.all(ft <= 0.5 * fn * (1 + 1e-6)) and ft.max() > 0  # Coulomb's cone
    # contacts per particle: ~2.1 for frictionless piles (z ~ 4, isostatic), fewer with friction (z -> 3)
    assert pk.contact_pairs.shape[0] / pk.n < 1.9


@needs_lammps
def test_pack_with_the_lammps_engine_from_the_command_line(tmp_path):
    from granstat.io import read_packings

    out = tmp_path / "l.h5"
    # LAMMPS runs damped MD until static, with the floor's tangential damping: without it a grain
    # sliding on the frictionless floor can keep a seed from rest for millions of steps (README,
    # Protocols); one seed: a list of seeds is the CLI's, tested with the granstat engine
    res = subprocess.run([sys.executable, "-m", "granstat.cli", "pack", "--engine", "lammps", "--n", "60",
                          "--width", "6", "--seeds", "2", "--floor-damping", "1", "-o", out],
                         capture_output=True, text=True)
    assert res.returncode == 0, res.stderr
    got = list(read_packings(out))
    assert [i for i, _ in got] == [2] and all(pk.attrs["engine"] == "lammps" for _, pk in got)
