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
        assert a.attrs["seed"] == b.attrs["seed"]
    with h5py.File(path) as f:
        assert f.attrs["format"] == "granstat.packings" and f.attrs["format_version"] == 1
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
