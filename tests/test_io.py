"""The granstat.packings format: round trip, validation, atomic writes."""

import h5py
import numpy as np
import pytest

from granstat.io import FormatError, atomic_output, read_inventory, read_packings, write_packings


def test_round_trip(tmp_path, small_packings, small_params):
    path = tmp_path / "p.h5"
    write_packings(path, list(enumerate(small_packings)), small_params.to_dict())
    back = list(read_packings(path))
    assert [i for i, _ in back] == list(range(len(small_packings)))
    for (_, a), b in zip(back, small_packings):
        for key in ("position", "radius", "mass", "contact_pairs", "contact_force", "wall_particles", "wall_force"):
            np.testing.assert_array_equal(getattr(a, key), getattr(b, key))
        assert a.attrs["seed"] == b.attrs["seed"] and a.width == b.width
    with h5py.File(path) as f:
        assert f.attrs["format"] == "granstat.packings" and f.attrs["format_version"] == 2
        assert f["realizations/00000/contact_pairs"].dtype == np.int32
    assert read_inventory(path)[0]["n"] == small_params.n


def test_truncated_file_gives_a_clear_error(tmp_path, small_packings):
    path = tmp_path / "p.h5"
    write_packings(path, list(enumerate(small_packings)))
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])
    with pytest.raises(FormatError, match=str(path)):
        list(read_packings(path))


def test_foreign_hdf5_file_is_rejected(tmp_path):
    path = tmp_path / "foreign.h5"
    with h5py.File(path, "w") as f:
        f["x"] = np.arange(3)
    with pytest.raises(FormatError, match="not a granstat.packings file"):
        list(read_packings(path))
    with pytest.raises(FormatError, match="no such granstat.packings file"):
        list(read_packings(tmp_path / "missing.h5"))


def test_inconsistent_realization_is_rejected(tmp_path, small_packing):
    path = tmp_path / "p.h5"
    write_packings(path, [(0, small_packing)])
    with h5py.File(path, "a") as f:
        del f["realizations/00000/contact_force"]
        f["realizations/00000/contact_force"] = np.zeros((3, 2))
    with pytest.raises(FormatError, match="realization 00000"):
        list(read_packings(path))


def test_atomic_output_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.csv"
    target.write_text("old")
    with pytest.raises(RuntimeError):
        with atomic_output(target) as tmp:
            tmp.write_text("partial")
            raise RuntimeError("killed")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["out.csv"]


def test_a_successful_write_removes_what_a_killed_writer_left(tmp_path):
    target = tmp_path / "out.csv"
    killed = tmp_path / ".out.csv.k1ll3d.tmp.csv"  # as a SIGKILLed atomic_output leaves it
    killed.write_text("partial")
    with pytest.raises(RuntimeError):
        with atomic_output(target) as tmp:
            raise RuntimeError("failed")
    assert killed.exists(), "a failed write must not touch another writer's file"
    with atomic_output(target) as tmp:
        late = tmp_path / ".out.csv.l4t3r.tmp.csv"  # begun after this write: perhaps a live writer
        late.write_text("in progress")
        tmp.write_text("whole")
    assert target.read_text() == "whole"
    assert sorted(p.name for p in tmp_path.iterdir()) == [late.name, "out.csv"]


def test_version_1_files_stay_readable(tmp_path, small_packing):
    """A file as granstat 0.1 wrote it: format_version 1, every provenance attribute."""
    path = tmp_path / "v1.h5"
    write_packings(path, [(3, small_packing)])
    with h5py.File(path, "a") as f:
        f.attrs["format_version"] = 1
    (index, pk), = read_packings(path)
    assert index == 3 and pk.width == small_packing.width
    np.testing.assert_array_equal(pk.contact_force, small_packing.contact_force)
    with h5py.File(path, "a") as f:
        del f["realizations/00003"].attrs["seed"]
    with pytest.raises(FormatError, match="missing seed"):  # required in version 1, optional in 2
        list(read_packings(path))


def test_minimal_file_written_with_plain_h5py_is_read(tmp_path):
    """The example of docs/packing-format.md: only what a packing is, no provenance.
    Two grains stacked on the wall, the upper one (m = 1) resting on the lower one."""
    path = tmp_path / "minimal.h5"
    with h5py.File(path, "w") as f:
        f.attrs["format"] = "granstat.packings"
        f.attrs["format_version"] = 2
        g = f.create_group("realizations/00000")
        g.attrs["width"] = 4.0
        g["position"] = np.array([[1.0, 0.5], [1.0, 1.5]])
        g["radius"] = np.array([0.5, 0.5])
        g["mass"] = np.array([1.0, 1.0])
        g["contact_pairs"] = np.array([[0, 1]], dtype=np.int32)
        g["contact_force"] = np.array([[0.0, -1.0]])  # on grain 0 by grain 1: pushed down by 1 mg
        g["wall_particles"] = np.array([0], dtype=np.int32)
        g["wall_force"] = np.array([2.0])
    from granstat.analysis import ContactNetwork
    from granstat.engine import net_force_residual

    (_, pk), = read_packings(path)
    assert pk.attrs == {} and np.all(net_force_residual(pk) < 1e-12)
    net = ContactNetwork().compute(pk)
    np.testing.assert_allclose(net.weights, [2.0, 1.0])
    np.testing.assert_allclose(net.wall_forces, [2.0, 0.0])


@pytest.mark.parametrize("damage, message", [
    (lambda g: g["wall_force"].__setitem__(0, -1.0), "wall_force must be >= 0"),
    (lambda g: g["radius"].__setitem__(0, np.nan), "radius has non-finite"),
    (lambda g: g.attrs.__setitem__("width", -2.0), "width must be a positive"),
    (lambda g: g.attrs.__delitem__("width"), "missing width"),
])
def test_damaged_datasets_are_rejected_by_name(tmp_path, small_packing, damage, message):
    path = tmp_path / "p.h5"
    write_packings(path, [(0, small_packing)])
    with h5py.File(path, "a") as f:
        damage(f["realizations/00000"])
    with pytest.raises(FormatError, match=message):
        list(read_packings(path))


def test_appender_keeps_every_finished_realization_and_resumes(tmp_path, small_packings):
    from granstat.io import PackingAppender

    path = tmp_path / "grow.h5"
    out = PackingAppender(path, {"n": 150})
    out.append(0, small_packings[0])
    out.append(1, small_packings[1])
    assert [i for i, _ in read_packings(path)] == [0, 1]
    again = PackingAppender(path, {"n": 150}, resume=True)
    assert again.indices == [0, 1]
    with pytest.raises(FormatError, match="already in the file"):
        again.append(1, small_packings[1])
    with pytest.raises(FormatError, match="different parameters"):
        PackingAppender(path, {"n": 151}, resume=True)


def test_outputs_follow_the_umask(tmp_path):
    import os

    old = os.umask(0o022)
    try:
        with atomic_output(tmp_path / "a.csv") as tmp:
            tmp.write_text("x")
    finally:
        os.umask(old)
    assert (tmp_path / "a.csv").stat().st_mode & 0o777 == 0o644
