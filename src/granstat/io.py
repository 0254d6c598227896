"""File formats and safe writing.

``granstat.packings`` (format_version 2; the full description, with units,
sign conventions and an example in plain h5py, is ``docs/packing-format.md``):
one HDF5 file holds several static packings.

File attributes
    ``format = "granstat.packings"``, ``format_version = 2``,
    ``granstat_version`` and ``parameters`` (JSON: how the ensemble was made,
    optional; ``{}`` for imported data).
Group ``/realizations/<5-digit index>/``
    required attribute ``width`` (period of the box in x); every other
    attribute is optional provenance (``engine, seed, protocol, dt, steps,
    deformation, r_min, r_max, kinetic_energy_per_particle,
    max_force_residual, fire_steps, source, ...``).  Nothing run-dependent
    (no times, hosts or job ids) is stored, so the same parameters and seeds
    give the same bytes.  Required datasets:

    * ``position`` float64 (N, 2): x in [0, width), z (height above the wall)
    * ``radius``, ``mass`` float64 (N,)
    * ``contact_pairs`` int32 (M, 2), i < j
    * ``contact_force`` float64 (M, 2): force ON ``contact_pairs[:, 0]``
      BY ``contact_pairs[:, 1]`` (the second particle feels its negative)
    * ``wall_particles`` int32 (K,), ``wall_force`` float64 (K,): upward force
      of the wall on them; optional ``wall_force_x`` float64 (K,): its
      horizontal (friction) force, absent for a frictionless floor.

Version 1 files (written by granstat 0.1, whose provenance attributes were
all required) are read unchanged.

Every output of granstat is written to a temporary name in the target
directory and renamed when complete (:func:`atomic_output`), so an
interrupted run never leaves a file that looks finished.  ``granstat pack``
instead *appends* each finished realization (:class:`PackingAppender`): a
realization is written under a hidden group name and renamed when complete,
so an interrupted file holds only whole realizations and can be resumed.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import tempfile
from collections.abc import Iterable, Iterator, Sequence
from pathlib import Path

import h5py
import numpy as np

from .packing import Packing

FORMAT = "granstat.packings"
FORMAT_VERSION = 2
READABLE_VERSIONS = (1, 2)
V1_REALIZATION_ATTRS = ("seed", "width", "r_min", "r_max", "deformation", "protocol", "dt", "steps",
                        "kinetic_energy_per_particle", "max_force_residual")
DATASETS = ("position", "radius", "mass", "contact_pairs", "contact_force", "wall_particles", "wall_force")
_PARTIAL_PREFIX = ".partial-"


class FormatError(ValueError):
    """A file is not a valid granstat file; the message names the file."""


def version() -> str:
    from . import __version__

    return __version__


def environment() -> dict[str, str]:
    """Versions of what determines the bytes of an output: Python, numpy, numba, h5py, granstat.
    Stored in every HDF5 output (attribute ``environment``), so a different environment is
    visible rather than silent."""
    import platform
    from importlib.metadata import version as installed  # numba's version without loading numba

    return {"python": platform.python_version(), "numpy": np.__version__, "numba": installed("numba"),
            "h5py": h5py.__version__, "granstat": version()}


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _temporary_beside(path: Path) -> Path:
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp" + path.suffix, dir=path.parent)
    os.close(fd)
    os.chmod(tmp, 0o666 & ~_umask())  # mkstemp creates 0600; outputs follow the umask like any tool's
    return Path(tmp)


def stale_temporaries(path: str | os.PathLike) -> list[Path]:
    """Temporary files of :func:`atomic_output` for ``path`` left behind by a
    process that was killed (SIGKILL) while writing it."""
    path = Path(path)
    if not path.parent.is_dir():
        return []
    return sorted(path.parent.glob(f".{path.name}.*.tmp{path.suffix}"))


@contextlib.contextmanager
def atomic_output(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it to ``path`` on success,
    delete it on failure.  Never leaves a partial file under the final name.

    A process killed with SIGKILL cannot delete its temporary; the next
    successful write of the same ``path`` supersedes it and removes the
    :func:`stale_temporaries` that were already there when this write began
    (never one created after, which could belong to a live writer)."""
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    stale = stale_temporaries(path)
    tmp = _temporary_beside(path)
    try:
        yield tmp
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    for old in stale:
        old.unlink(missing_ok=True)


def _write_header(f: h5py.File, parameters: dict | None) -> None:
    f.attrs["format"] = FORMAT
    f.attrs["format_version"] = FORMAT_VERSION
    f.attrs["granstat_version"] = version()
    f.attrs["environment"] = json.dumps(environment(), sort_keys=True)
    f.attrs["parameters"] = json.dumps(parameters or {}, sort_keys=True)


def _write_realization(root: h5py.Group, name: str, pk: Packing) -> None:
    g = root.create_group(name)
    g.attrs["width"] = float(pk.width)
    for key, value in pk.attrs.items():
        if key != "width":
            g.attrs[key] = value
    g.create_dataset("position", data=np.asarray(pk.position, dtype=np.float64))
    g.create_dataset("radius", data=np.asarray(pk.radius, dtype=np.float64))
    g.create_dataset("mass", data=np.asarray(pk.mass, dtype=np.float64))
    g.create_dataset("contact_pairs", data=np.asarray(pk.contact_pairs, dtype=np.int32).reshape(-1, 2))
    g.create_dataset("contact_force", data=np.asarray(pk.contact_force, dtype=np.float64).reshape(-1, 2))
    g.create_dataset("wall_particles", data=np.asarray(pk.wall_particles, dtype=np.int32))
    g.create_dataset("wall_force", data=np.asarray(pk.wall_force, dtype=np.float64))
    if pk.wall_force_x is not None:
        g.create_dataset("wall_force_x", data=np.asarray(pk.wall_force_x, dtype=np.float64))


def write_packings(path: str | os.PathLike, packings: Iterable[tuple[int, Packing]],
                   parameters: dict | None = None) -> None:
    """Write ``(index, packing)`` pairs to a ``granstat.packings`` file, atomically."""
    with atomic_output(path) as tmp:
        with h5py.File(tmp, "w", track_order=True) as f:
            _write_header(f, parameters)
            root = f.create_group("realizations", track_order=True)
            for index, pk in packings:
                _write_realization(root, f"{int(index):05d}", pk)


class PackingAppender:
    """A ``granstat.packings`` file that grows by one realization at a time.

    ``PackingAppender(path, parameters, resume=False)`` creates the file
    (atomically, with no realizations) or, with ``resume=True``, reopens an
    existing one after checking that its ``parameters`` equal ``parameters``;
    :attr:`indices` are the realizations already in it.  :meth:`append`
    writes one realization under a hidden group name, renames it when
    complete and closes the file, so a process killed between two appends
    leaves a valid file with every finished realization, and one killed
    during an append leaves a hidden group that the readers ignore and the
    next resume removes.  Parameters named in ``ignore`` may differ on a
    resume (e.g. a step cap, which decides only whether a packing is made).
    Every appended realization is read back and compared with what was
    written."""

    def __init__(self, path: str | os.PathLike, parameters: dict, resume: bool = False,
                 ignore: Iterable[str] = ()):
        self.path = Path(path)
        self.parameters = json.loads(json.dumps(parameters, sort_keys=True))
        if resume and self.path.exists():
            stored = file_parameters(self.path)
            keys = (set(stored) | set(self.parameters)) - set(ignore)
            diff = sorted(k for k in keys if stored.get(k) != self.parameters.get(k))
            if diff:
                raise FormatError(f"{self.path}: cannot resume, it was made with different parameters "
                                  f"({', '.join(diff)})")
            with h5py.File(self.path, "a") as f:
                root = f["realizations"]
                for name in [n for n in root if n.startswith(_PARTIAL_PREFIX)]:
                    del root[name]
            self.indices = [index for index, _ in read_packings(self.path)]
        else:
            with atomic_output(self.path) as tmp:
                with h5py.File(tmp, "w", track_order=True) as f:
                    _write_header(f, self.parameters)
                    f.create_group("realizations", track_order=True)
            self.indices = []

    def append(self, index: int, packing: Packing) -> None:
        name = f"{int(index):05d}"
        if int(index) in self.indices:
            raise FormatError(f"{self.path}: realization {name} is already in the file")
        with h5py.File(self.path, "a") as f:
            root = f["realizations"]
            _write_realization(root, _PARTIAL_PREFIX + name, packing)
            f.flush()
            root.move(_PARTIAL_PREFIX + name, name)
        with h5py.File(self.path, "r") as f:
            g = f["realizations"][name]
            for key in DATASETS:
                if not np.array_equal(g[key][()], np.asarray(getattr(packing, key)).reshape(g[key].shape)):
                    raise FormatError(f"{self.path}: realization {name}: {key} read back differs from what was written")
        self.indices.append(int(index))


def open_checked(path: str | os.PathLike, fmt: str, version: int | tuple[int, ...] = 1) -> h5py.File:
    """Open a granstat HDF5 file for reading, checking its ``format`` and
    ``format_version`` attributes; :class:`FormatError` names the file otherwise."""
    path = Path(path)
    versions = (version,) if isinstance(version, int) else tuple(version)
    if path.is_dir():
        raise FormatError(f"{path}: is a directory, not a {fmt} file")
    if not path.is_file():
        raise FormatError(f"{path}: no such {fmt} file")
    try:
        f = h5py.File(path, "r")
    except OSError as exc:
        raise FormatError(f"{path}: not a readable HDF5 file (truncated or foreign?): {exc}") from None
    found, found_version = f.attrs.get("format"), f.attrs.get("format_version")
    if found != fmt or found_version is None or int(found_version) not in versions:
        f.close()
        if found != fmt:
            raise FormatError(f"{path}: not a {fmt} file (format attribute {found!r})")
        raise FormatError(f"{path}: unsupported format_version {found_version!r} "
                          f"(this granstat reads {', '.join(map(str, versions))})")
    return f


def _open(path: Path) -> h5py.File:
    f = open_checked(path, FORMAT, READABLE_VERSIONS)
    if "realizations" not in f:
        f.close()
        raise FormatError(f"{path}: missing group /realizations")
    return f


def file_parameters(path: str | os.PathLike) -> dict:
    """The generating parameters stored in a packing file (``{}`` if none)."""
    with _open(Path(path)) as f:
        try:
            return json.loads(f.attrs.get("parameters", "{}"))
        except json.JSONDecodeError:
            raise FormatError(f"{path}: attribute 'parameters' is not JSON") from None


def differing_parameters(paths: Sequence[str | os.PathLike], keys: Sequence[str]) -> dict[str, list[tuple[str, object]]]:
    """The generating parameters among ``keys`` in which the packing files that state them differ
    (e.g. :data:`granstat.params.PHYSICS_KEYS`): key -> ``(file, value)`` of each such file."""
    stated = [(str(path), file_parameters(path)) for path in paths]
    out = {}
    for key in keys:
        values = [(path, params[key]) for path, params in stated if key in params]
        if len({json.dumps(v, sort_keys=True) for _, v in values}) > 1:
            out[key] = values
    return out


def check_packing(pk: Packing, where: str) -> None:
    """Raise :class:`FormatError` (prefixed by ``where``) unless ``pk`` is a
    well-formed record: consistent shapes, finite values, positive radii,
    masses and width, pairs ``0 <= i < j < N`` without repeats, wall
    particles in range without repeats, non-negative wall forces."""
    n = pk.radius.shape[0] if pk.radius.ndim == 1 else -1
    if n < 1:
        raise FormatError(f"{where}: radius must be a non-empty (N,) array")
    if pk.position.shape != (n, 2) or pk.mass.shape != (n,):
        raise FormatError(f"{where}: position/mass shapes do not match radius ({n} particles)")
    cp = pk.contact_pairs
    if cp.ndim != 2 or cp.shape[1] != 2 or pk.contact_force.shape != cp.shape:
        raise FormatError(f"{where}: contact_pairs/contact_force must both be (M, 2)")
    if pk.wall_force.shape != pk.wall_particles.shape or pk.wall_particles.ndim != 1:
        raise FormatError(f"{where}: wall_particles/wall_force lengths differ")
    if not (np.isfinite(pk.width) and pk.width > 0):
        raise FormatError(f"{where}: width must be a positive finite number, got {pk.width!r}")
    for name in ("position", "radius", "mass", "contact_force", "wall_force"):
        if not np.all(np.isfinite(getattr(pk, name))):
            raise FormatError(f"{where}: {name} has non-finite values")
    if np.any(pk.radius <= 0) or np.any(pk.mass <= 0):
        raise FormatError(f"{where}: radius and mass must be > 0")
    if cp.size:
        if cp.min() < 0 or cp.max() >= n or np.any(cp[:, 0] >= cp[:, 1]):
            raise FormatError(f"{where}: contact_pairs must satisfy 0 <= i < j < N")
        if np.unique(cp[:, 0].astype(np.int64) * n + cp[:, 1]).size != cp.shape[0]:
            raise FormatError(f"{where}: contact_pairs has repeated pairs")
    wp = pk.wall_particles
    if wp.size and (wp.min() < 0 or wp.max() >= n or np.unique(wp).size != wp.size):
        raise FormatError(f"{where}: wall_particles must be distinct indices in [0, N)")
    if np.any(pk.wall_force < 0):
        raise FormatError(f"{where}: wall_force must be >= 0 (the wall only pushes)")
    if pk.wall_force_x is not None and (pk.wall_force_x.shape != pk.wall_force.shape
                                        or not np.all(np.isfinite(pk.wall_force_x))):
        raise FormatError(f"{where}: wall_force_x must be finite, one per wall particle")


def read_packings(path: str | os.PathLike) -> Iterator[tuple[int, Packing]]:
    """Yield ``(index, packing)`` from a ``granstat.packings`` file, validating
    the format (:func:`check_packing`); raises :class:`FormatError` naming the
    file on any defect.  Hidden groups (a realization whose append was
    interrupted) are skipped."""
    path = Path(path)
    with _open(path) as f:
        file_version = int(f.attrs["format_version"])
        required = V1_REALIZATION_ATTRS if file_version == 1 else ("width",)
        for name, g in f["realizations"].items():
            if name.startswith("."):
                continue
            where = f"{path}: realization {name}"
            if not name.isdigit():
                raise FormatError(f"{where}: group name is not a realization index")
            missing = [k for k in DATASETS if k not in g] + [a for a in required if a not in g.attrs]
            if missing:
                raise FormatError(f"{where}: missing {', '.join(missing)}")
            try:
                data = {k: g[k][()] for k in DATASETS}
                attrs = {k: (v.item() if hasattr(v, "item") else v) for k, v in g.attrs.items()}
            except (OSError, KeyError, RuntimeError) as exc:
                raise FormatError(f"{where}: unreadable ({exc})") from None
            index = int(name)
            wall_fx = g["wall_force_x"][()] if "wall_force_x" in g else None
            width = attrs.pop("width")
            try:
                width = float(width)
            except (TypeError, ValueError):
                raise FormatError(f"{where}: width is not a number ({width!r})") from None
            pk = Packing(width=width, attrs=attrs, wall_force_x=wall_fx, **data)
            check_packing(pk, where)
            yield index, pk


def read_inventory(path: str | os.PathLike) -> list[dict]:
    """Attributes of every realization in a packing file (for ``granstat inspect``)."""
    path = Path(path)
    with _open(path) as f:
        out = []
        for name, g in f["realizations"].items():
            if name.startswith("."):
                continue
            row = {"index": int(name), "n": int(g["radius"].shape[0]) if "radius" in g else 0,
                   "contacts": int(g["contact_pairs"].shape[0]) if "contact_pairs" in g else 0}
            row.update({k: (v.item() if hasattr(v, "item") else v) for k, v in g.attrs.items()})
            out.append(row)
        return out


def position_digests(path: str | os.PathLike) -> list[tuple[int, str]]:
    """``(index, SHA-256 of its positions)`` of every realization in a packing file: two
    realizations with the same digest are the same packing (``granstat analyse`` refuses to
    count one twice)."""
    with _open(Path(path)) as f:
        return [(int(name), hashlib.sha256(np.ascontiguousarray(g["position"][()]).tobytes()).hexdigest())
                for name, g in f["realizations"].items() if not name.startswith(".") and "position" in g]


def partial_realizations(path: str | os.PathLike) -> list[str]:
    """Names of hidden groups left by an append that was interrupted."""
    with _open(Path(path)) as f:
        return [n for n in f["realizations"] if n.startswith(".")]


# ----------------------------------------------------------------------------
# q-model results (``granstat.qmodel`` format_version 2; version 1, without
# ``histogram_depths``, has a histogram row per depth and is read too)
# ----------------------------------------------------------------------------

_QMODEL_ARRAYS = ("w_edges", "qw_edges", "w_hist", "qw_hist", "w2", "qw2", "total", "rho_counts", "histogram_depths")


def write_qmodel(path: str | os.PathLike, result) -> None:
    """Write a :class:`~granstat.qmodel_result.QModelResult` to HDF5 (``.h5``) or, for
    ``.csv``, its per-layer table (depth, <w^2> and error, <(qw)^2>, rho_k).
    Both carry every parameter of the run, the seed included: HDF5 in the
    ``model`` attribute (JSON), CSV as ``# key = value`` lines at its head."""
    path = Path(path)
    params = result.parameters()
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
            with open(tmp, "w") as fh:
                fh.write(f"# granstat.qmodel per-layer table; environment {json.dumps(environment(), sort_keys=True)}\n")
                for k, v in params.items():
                    fh.write(f"# {k} = {json.dumps(v)}\n")
                pd.DataFrame(table).to_csv(fh, index=False)
        return
    with atomic_output(path) as tmp:
        with h5py.File(tmp, "w") as f:
            f.attrs["format"] = "granstat.qmodel"
            f.attrs["format_version"] = 2
            f.attrs["granstat_version"] = version()
            f.attrs["environment"] = json.dumps(environment(), sort_keys=True)
            f.attrs["model"] = json.dumps(params, sort_keys=True)
            for k in _QMODEL_ARRAYS:
                f.create_dataset(k, data=getattr(result, k))


def read_qmodel(path: str | os.PathLike):
    """Read a q-model HDF5 file written by :func:`write_qmodel`."""
    from .qmodel_result import QModelResult

    with open_checked(path, "granstat.qmodel", (1, 2)) as f:
        m = json.loads(f.attrs["model"])
        arrays = {k: f[k][()] for k in _QMODEL_ARRAYS if k in f}  # version 1: no histogram_depths
    try:
        return QModelResult(m["lattice"], m["injection"], m["p"], m["p_bottom"], m["sites"], **arrays,
                            size=m.get("size"), seed=m.get("seed"))
    except (TypeError, ValueError) as exc:
        raise FormatError(f"{path}: not a readable granstat.qmodel file ({exc})") from None
