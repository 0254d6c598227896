"""File formats and safe writing.

``granstat.packings`` (format_version 1): one HDF5 file holds several static
packings.

File attributes
    ``format = "granstat.packings"``, ``format_version = 1``,
    ``granstat_version``, ``parameters`` (the generating
    :class:`~granstat.engine.PackingParams` as JSON).
Group ``/realizations/<5-digit index>/``
    attributes ``seed, width, r_min, r_max, deformation, protocol, dt, steps,
    kinetic_energy_per_particle, max_force_residual`` (and ``fire_steps``);
    nothing run-dependent (no times, hosts or job ids) is stored, so the same
    parameters and seeds give the same bytes; datasets

    * ``position`` float64 (N, 2): x in [0, width), z (height above the wall)
    * ``radius``, ``mass`` float64 (N,)
    * ``contact_pairs`` int32 (M, 2), i < j
    * ``contact_force`` float64 (M, 2): elastic force ON ``contact_pairs[:, 0]``
      BY ``contact_pairs[:, 1]`` (the second particle feels its negative)
    * ``wall_particles`` int32 (K,), ``wall_force`` float64 (K,): upward force
      of the wall on them.

Every output of granstat is written to a temporary name in the target
directory and renamed when complete (:func:`atomic_output`), so an
interrupted run never leaves a file that looks finished.
"""

from __future__ import annotations

import contextlib
import json
import os
import tempfile
from collections.abc import Iterable, Iterator
from pathlib import Path

import h5py
import numpy as np

from .engine import Packing

FORMAT = "granstat.packings"
FORMAT_VERSION = 1
REALIZATION_ATTRS = ("seed", "width", "r_min", "r_max", "deformation", "protocol", "dt", "steps",
                     "kinetic_energy_per_particle", "max_force_residual")
DATASETS = ("position", "radius", "mass", "contact_pairs", "contact_force", "wall_particles", "wall_force")


class FormatError(ValueError):
    """A file is not a valid granstat file; the message names the file."""


def version() -> str:
    from . import __version__

    return __version__


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` on success,
    delete it on failure.  Never leaves a partial file under the final name."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    os.close(fd)
    tmp = Path(tmp)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_packings(path: str | os.PathLike, packings: Iterable[tuple[int, Packing]],
                   parameters: dict | None = None) -> None:
    """Write ``(index, packing)`` pairs to a ``granstat.packings`` file, atomically."""
    with atomic_output(path) as tmp:
        with h5py.File(tmp, "w", track_order=True) as f:
            f.attrs["format"] = FORMAT
            f.attrs["format_version"] = FORMAT_VERSION
            f.attrs["granstat_version"] = version()
            f.attrs["parameters"] = json.dumps(parameters or {}, sort_keys=True)
            root = f.create_group("realizations", track_order=True)
            for index, pk in packings:
                g = root.create_group(f"{int(index):05d}")
                for key, value in pk.attrs.items():
                    g.attrs[key] = value
                g.create_dataset("position", data=np.asarray(pk.position, dtype=np.float64))
                g.create_dataset("radius", data=np.asarray(pk.radius, dtype=np.float64))
                g.create_dataset("mass", data=np.asarray(pk.mass, dtype=np.float64))
                g.create_dataset("contact_pairs", data=np.asarray(pk.contact_pairs, dtype=np.int32).reshape(-1, 2))
                g.create_dataset("contact_force", data=np.asarray(pk.contact_force, dtype=np.float64).reshape(-1, 2))
                g.create_dataset("wall_particles", data=np.asarray(pk.wall_particles, dtype=np.int32))
                g.create_dataset("wall_force", data=np.asarray(pk.wall_force, dtype=np.float64))


def open_checked(path: str | os.PathLike, fmt: str, version: int = 1) -> h5py.File:
    """Open a granstat HDF5 file for reading, checking its ``format`` and
    ``format_version`` attributes; :class:`FormatError` names the file otherwise."""
    path = Path(path)
    if not path.is_file():
        raise FormatError(f"{path}: no such {fmt} file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise FormatError(f"{path}: not a readable HDF5 file (truncated or foreign?): {exc}") from None
    found, found_version = f.attrs.get("format"), f.attrs.get("format_version")
    if found != fmt or found_version is None or int(found_version) != version:
        f.close()
        if found != fmt:
            raise FormatError(f"{path}: not a {fmt} file (format attribute {found!r})")
        raise FormatError(f"{path}: unsupported format_version {found_version!r} (this granstat reads {version})")
    return f


def _open(path: Path) -> h5py.File:
    f = open_checked(path, FORMAT, FORMAT_VERSION)
    if "realizations" not in f:
        f.close()
        raise FormatError(f"{path}: missing group /realizations")
    return f


def file_parameters(path: str | os.PathLike) -> dict:
    """The generating parameters stored in a packing file."""
    with _open(Path(path)) as f:
        return json.loads(f.attrs["parameters"])


def read_packings(path: str | os.PathLike) -> Iterator[tuple[int, Packing]]:
    """Yield ``(index, packing)`` from a ``granstat.packings`` file, validating
    the format; raises :class:`FormatError` naming the file on any defect."""
    path = Path(path)
    with _open(path) as f:
        for name, g in f["realizations"].items():
            where = f"{path}: realization {name}"
            try:
                missing = [k for k in DATASETS if k not in g] + [a for a in REALIZATION_ATTRS if a not in g.attrs]
                if missing:
                    raise FormatError(f"{where}: missing {', '.join(missing)}")
                data = {k: g[k][()] for k in DATASETS}
                attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in g.attrs.items()}
            except (OSError, KeyError, RuntimeError) as exc:
                raise FormatError(f"{where}: unreadable ({exc})") from None
            n = data["radius"].shape[0]
            if data["position"].shape != (n, 2) or data["mass"].shape != (n,):
                raise FormatError(f"{where}: position/mass shapes do not match radius ({n} particles)")
            cp = data["contact_pairs"]
            if cp.ndim != 2 or cp.shape[1] != 2 or data["contact_force"].shape != cp.shape:
                raise FormatError(f"{where}: contact_pairs/contact_force must both be (M, 2)")
            if cp.size and (cp.min() < 0 or cp.max() >= n or np.any(cp[:, 0] >= cp[:, 1])):
                raise FormatError(f"{where}: contact_pairs must satisfy 0 <= i < j < N")
            if data["wall_force"].shape != data["wall_particles"].shape:
                raise FormatError(f"{where}: wall_particles/wall_force lengths differ")
            yield int(name), Packing(attrs=attrs, **data)


def read_inventory(path: str | os.PathLike) -> list[dict]:
    """Attributes of every realization in a packing file (for ``granstat inspect``)."""
    path = Path(path)
    with _open(path) as f:
        out = []
        for name, g in f["realizations"].items():
            row = {"index": int(name), "n": int(g["radius"].shape[0]), "contacts": int(g["contact_pairs"].shape[0])}
            row.update({k: (v.item() if hasattr(v, "item") else v) for k, v in g.attrs.items()})
            out.append(row)
        return out


# ----------------------------------------------------------------------------
# q-model results (``granstat.qmodel`` format_version 1)
# ----------------------------------------------------------------------------

_QMODEL_ARRAYS = ("w_edges", "qw_edges", "w_hist", "qw_hist", "w2", "qw2", "total", "rho_counts")


def write_qmodel(path: str | os.PathLike, result) -> None:
    """Write a :class:`~granstat.qmodel.QModelResult` to HDF5 (``.h5``) or, for
    ``.csv``, its per-layer table (depth, <w^2> and error, <(qw)^2>, rho_k)."""
    path = Path(path)
    if path.suffix == ".csv":
        import pandas as pd

        w2, err = result.w2_mean()
        table = {"depth": result.depth, "w2": w2, "w2_err": err, "qw2": result.qw2.mean(axis=0),
                 "mean_W": result.total.mean(axis=0) / result.sites}
        counts = result.rho_counts
        norm = np.maximum(counts.sum(axis=1, keepdims=True), 1)
        for k in range(counts.shape[1]):
            table[f"rho_{k}"] = counts[:, k] / norm[:, 0]
        with atomic_output(path) as tmp:
            pd.DataFrame(table).to_csv(tmp, index=False)
        return
    with atomic_output(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = "granstat.qmodel"
            f.attrs["format_version"] = 1
            f.attrs["granstat_version"] = version()
            f.attrs["model"] = json.dumps({"lattice": result.lattice, "injection": bool(result.injection),
                                           "p": result.p, "p_bottom": result.p_bottom, "sites": result.sites})
            for k in _QMODEL_ARRAYS:
                f.create_dataset(k, data=getattr(result, k))


def read_qmodel(path: str | os.PathLike):
    """Read a q-model HDF5 file written by :func:`write_qmodel`."""
    from .qmodel import QModelResult

    with open_checked(path, "granstat.qmodel") as f:
        m = json.loads(f.attrs["model"])
        arrays = {k: f[k][()] for k in _QMODEL_ARRAYS}
    return QModelResult(m["lattice"], m["injection"], m["p"], m["p_bottom"], m["sites"], **arrays)
