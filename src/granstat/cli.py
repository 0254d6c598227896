"""Command line: ``granstat pack | import | inspect | analyse | qmodel | wall-forces | compare-runs``.

A thin layer over the library.  Every command follows one error path:

* every argument is checked before any work starts (ranges, finite numbers,
  choices, output paths: the directory must exist and be writable, and an
  existing file is replaced only with ``--force``);
* a failure prints one line, ``granstat <command>: <what> : <problem>``, on
  stderr and exits with 2 for bad usage, 1 for a failure during the work and
  130 when interrupted (Ctrl-C or SIGTERM), saying what was kept; never a
  traceback, unless ``--debug`` is given;
* when the reader of the standard output goes away (``granstat compare-runs A B | head``), the
  command stops without a word and exits with 141, as a Unix tool stopped by SIGPIPE does.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import signal
import sys
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

from . import __version__

EXIT_FAILURE, EXIT_USAGE, EXIT_INTERRUPTED, EXIT_BROKEN_PIPE = 1, 2, 130, 141


class CommandError(Exception):
    """A failure during the work: exit code 1, one line."""

    exit_code = EXIT_FAILURE


class UsageError(CommandError):
    """A bad argument, found before any work started: exit code 2."""

    exit_code = EXIT_USAGE


class Interrupted(KeyboardInterrupt):
    """Ctrl-C or SIGTERM, with what the interrupted command kept."""

    def __init__(self, kept: str = "nothing was written"):
        super().__init__(kept)
        self.kept = kept


class _Parser(argparse.ArgumentParser):
    """argparse with a one-line error (no usage block) raised as :class:`UsageError`."""

    def error(self, message: str) -> None:  # noqa: D401 - argparse's hook
        raise UsageError(f"{self.prog}: {message} (see {self.prog} --help)")


class _Formatter(argparse.ArgumentDefaultsHelpFormatter, argparse.RawDescriptionHelpFormatter):
    """Shows defaults and keeps the layout of descriptions."""


# --- argument types: each names the problem; argparse adds the option --------------------

def _number(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"not a number: {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text!r}")
    return value


def positive_float(text: str) -> float:
    value = _number(text)
    if not value > 0:
        raise argparse.ArgumentTypeError(f"must be > 0, got {text!r}")
    return value


def _nonnegative(text: str) -> float:
    value = _number(text)
    if not value >= 0:
        raise argparse.ArgumentTypeError(f"must be >= 0, got {text!r}")
    return value


def _at_least_one(text: str) -> float:
    value = _number(text)
    if not value >= 1:
        raise argparse.ArgumentTypeError(f"must be >= 1, got {text!r}")
    return value


def probability(text: str) -> float:
    value = _number(text)
    if not 0.0 <= value <= 1.0:
        raise argparse.ArgumentTypeError(f"must be in [0, 1], got {text!r}")
    return value


def int_at_least(minimum: int) -> Callable[[str], int]:
    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"not an integer: {text!r}") from None
        if value < minimum:
            raise argparse.ArgumentTypeError(f"must be >= {minimum}, got {value}")
        return value

    parse.__name__ = f"integer >= {minimum}"
    return parse


def parse_range(text: str) -> list[int]:
    """Realization indices: '0-9' -> [0..9]; '1,4,7' -> [1, 4, 7]; '5' -> [5].
    Indices are >= 0 and must not repeat."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if not part:
            continue
        lo, sep, hi = part.partition("-")
        try:
            lo_i = int(lo)
            hi_i = int(hi) if sep else lo_i
        except ValueError:
            raise argparse.ArgumentTypeError(f"{part!r} is not an index or a range A-B of indices >= 0") from None
        if hi_i < lo_i:
            raise argparse.ArgumentTypeError(f"empty range {part!r}")
        out.extend(range(lo_i, hi_i + 1))
    if not out:
        raise argparse.ArgumentTypeError(f"no indices in {text!r}")
    seen: set[int] = set()
    repeated = sorted({i for i in out if i in seen or seen.add(i)})
    if repeated:
        raise argparse.ArgumentTypeError(f"repeated indices {repeated[:5]} in {text!r}")
    return out


def check_output(path: str | os.PathLike, what: str, *, force: bool, suffixes: Sequence[str] = (),
                 may_exist: bool = False) -> Path:
    """Check, before any work, that ``path`` can be written: its directory
    exists and is writable, it is not a directory, it has one of ``suffixes``,
    and it does not exist unless ``force`` (or ``may_exist``, for a resume)."""
    path = Path(path)
    if path.is_dir():
        raise UsageError(f"{what} {path}: is a directory")
    if suffixes and path.suffix.lower() not in suffixes:
        raise UsageError(f"{what} {path}: must end in {' or '.join(suffixes)}")
    parent = path.parent
    if not parent.is_dir():
        raise UsageError(f"{what} {path}: directory {parent} does not exist")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise UsageError(f"{what} {path}: directory {parent} is not writable")
    try:  # the permission bits do not tell root (or a read-only mount, or /proc) what a create will do
        fd, probe = tempfile.mkstemp(dir=parent, prefix=f".{path.name}.", suffix=".probe")
        os.close(fd)
        os.unlink(probe)
    except OSError as exc:
        raise UsageError(f"{what} {path}: cannot create a file in directory {parent} ({exc.strerror})") from None
    if path.exists() and not (force or may_exist):
        raise UsageError(f"{what} {path}: exists (pass --force to replace it)")
    return path


class Progress:
    """``[k/N] text, elapsed, ETA`` lines on stderr."""

    def __init__(self, total: int, stream=None):
        self.total = max(int(total), 1)
        self.t0 = time.perf_counter()
        self.stream = stream if stream is not None else sys.stderr

    def __call__(self, done: int, text: str = "") -> None:
        elapsed = time.perf_counter() - self.t0
        eta = elapsed / done * (self.total - done) if done else float("nan")
        line = f"[{done}/{self.total}] {text}{', ' if text else ''}elapsed {_clock(elapsed)}"
        if done < self.total:
            line += f", ETA {_clock(eta)}"
        print(line, file=self.stream, flush=True)


def _clock(seconds: float) -> str:
    if not math.isfinite(seconds):
        return "?"
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}:{m:02d}:{s:02d}" if h else f"{m}:{s:02d}"


# --- commands ------------------------------------------------------------------------

def _cmd_pack(args: argparse.Namespace) -> int:
    from .params import PackingParams  # the arguments are checked before numba and the engine load

    try:
        params = PackingParams(n=args.n, r_min=args.radii[0], r_max=args.radii[1], width=args.width,
                               deformation=args.deformation, protocol=args.protocol, max_steps=args.max_steps,
                               gas=args.gas, gas_spacing=args.gas_spacing, floor_damping=args.floor_damping,
                               deposition=args.deposition, feed_speed=args.feed_speed, feed_height=args.feed_height)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    if args.force and args.resume:
        raise UsageError("--force and --resume exclude each other")
    out = check_output(args.output, "output", force=args.force, suffixes=(".h5", ".hdf5"), may_exist=args.resume)
    file_params = {"ensemble": args.ensemble, "base_seed": args.base_seed, **params.to_dict()}
    if args.friction > 0 and args.engine != "lammps":
        raise UsageError("--friction needs --engine lammps (granstat's engine is frictionless, as the paper)")
    from .engine import PackingError
    from .ensemble import packing_maker, packing_summary, realization_seed
    from .io import PackingAppender

    if args.engine == "lammps":
        from .lammps import unsupported

        why = unsupported(params)
        if why:
            raise UsageError(f"--engine lammps: {why}")
    try:
        make_packing = packing_maker(args.engine, args.friction, args.rolling_friction)
    except (PackingError, ValueError) as exc:
        raise UsageError(str(exc)) from None
    if args.engine == "lammps":
        file_params.update(engine="lammps", protocol="md", friction=args.friction,
                           rolling_friction=args.rolling_friction if args.friction > 0 else 0.0)
    writer = PackingAppender(out, file_params, resume=args.resume, ignore=("max_steps",))
    todo = [i for i in args.indices if i not in set(writer.indices)]
    if args.resume:
        print(f"{out}: {len(writer.indices)} realizations already there, {len(todo)} to make", file=sys.stderr)
    progress, done, failed = Progress(len(todo)), 0, []
    try:
        for k, index in enumerate(todo, 1):
            label = f"{args.ensemble}/{index:05d}"
            t0 = time.perf_counter()
            try:
                pk = make_packing(params, realization_seed(args.ensemble, index, args.base_seed), label=label)
            except PackingError as exc:
                if not args.skip_failed:
                    kept = f"{done} new realizations kept in {out}" if done or writer.indices else "nothing kept"
                    raise CommandError(f"{exc}; {kept} (--skip-failed goes on)") from None
                failed.append(index)
                progress(k, f"{label} FAILED: {exc}")
                continue
            writer.append(index, pk)
            done += 1
            progress(k, f"{label}: {packing_summary(pk)}, {time.perf_counter() - t0:.1f} s")
    except KeyboardInterrupt:
        raise Interrupted(f"{len(writer.indices)} complete realizations kept in {out}; "
                          f"the same command with --resume makes the rest") from None
    msg = f"wrote {done} packings to {out} ({len(writer.indices)} in the file)"
    if failed:
        msg += f"; {len(failed)} failed the static criterion and were skipped: indices {parse_range_text(failed)}"
    print(msg, file=sys.stderr)
    return 0


def parse_range_text(indices: Sequence[int]) -> str:
    """[0, 1, 2, 5] -> '0-2,5' (the inverse of :func:`parse_range`)."""
    out, run = [], []
    for i in sorted(indices):
        if run and i == run[-1] + 1:
            run.append(i)
            continue
        if run:
            out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
        run = [i]
    if run:
        out.append(f"{run[0]}-{run[-1]}" if len(run) > 1 else str(run[0]))
    return ",".join(out)


def _cmd_inspect(args: argparse.Namespace) -> int:
    import numpy as np

    from .packing import CONTACT_TOLERANCE, STATIC_TOLERANCE, GeometryError, check_contact_geometry, \
        net_force_residual
    from .io import FormatError, file_parameters, partial_realizations, read_inventory, read_packings, \
        stale_temporaries

    status = 0
    for path in args.files:
        for tmp in stale_temporaries(path):
            print(f"{path}: stale temporary file {tmp} (left by a killed writer; safe to delete)")
        try:
            rows = read_inventory(path)
            params = file_parameters(path)
            partial = partial_realizations(path)
            residuals, mismatched = {}, []
            for index, pk in read_packings(path):
                residuals[index] = float(net_force_residual(pk).max())
                try:
                    check_contact_geometry(pk, CONTACT_TOLERANCE)
                except GeometryError:
                    mismatched.append(index)
        except FormatError as exc:
            print(f"granstat inspect: {exc}", file=sys.stderr)
            status = EXIT_FAILURE
            continue
        worst = max(residuals.values(), default=float("nan"))
        balance = f"worst force residual {worst:.2e} m g" if rows else "no force balance to check"
        print(f"{path}: {len(rows)} valid realizations, {balance}; parameters {json.dumps(params, sort_keys=True)}")
        if partial:
            print(f"{path}: {len(partial)} interrupted append(s) {partial} (ignored; removed by pack --resume)")
        for r in rows:
            r["force_residual"] = residuals[r["index"]]
            print("  " + " ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()))
        if rows and not np.isfinite(worst):
            status = EXIT_FAILURE
        unbalanced = [index for index, res in residuals.items() if res > STATIC_TOLERANCE]
        if unbalanced:
            print(f"granstat inspect: {path}: {len(unbalanced)} realization(s) not static (force residual above "
                  f"{STATIC_TOLERANCE:g} m g: {parse_range_text(sorted(unbalanced))}); the analysis refuses them",
                  file=sys.stderr)
            status = EXIT_FAILURE
        if mismatched:
            print(f"granstat inspect: {path}: {len(mismatched)} realization(s) whose contacts contradict their geometry "
                  f"(by more than {CONTACT_TOLERANCE:g} of r_i + r_j: {parse_range_text(mismatched)}); the analysis "
                  "refuses them", file=sys.stderr)
            status = EXIT_FAILURE
    return status


def _cmd_qmodel(args: argparse.Namespace) -> int:
    from .io import write_qmodel
    from .qmodel import QModel

    try:
        model = QModel(lattice=args.lattice, p=args.p, p_bottom=args.p_bottom, injection=args.injection,
                       histogram_every=args.histogram_every)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    need, memory = model.memory_bytes(args.layers, args.size, args.realizations), _physical_memory()
    if memory is not None and need > memory:
        raise UsageError(f"--size {args.size}, --layers {args.layers}, --realizations {args.realizations}: the run "
                         f"would hold {need / 2**30:.3g} GiB, more than this machine's {memory / 2**30:.3g} GiB")
    out = check_output(args.output, "output", force=args.force, suffixes=(".h5", ".hdf5", ".csv"))
    progress = Progress(args.realizations)
    res = model.run(args.layers, args.size, args.seed, args.realizations,
                    progress=lambda done, total: progress(done, "realizations"))
    write_qmodel(out, res)
    w2, err = res.w2_mean()
    error = f"+- {err[-1]:.4f}" if res.realizations > 1 else "(one realization: no error bar)"
    print(f"wrote {out}: {res.realizations} x {res.sites} sites x {len(w2)} layers; "
          f"<w^2> at the last layer {w2[-1]:.4f} {error}", file=sys.stderr)
    return 0


def _cmd_wall_forces(args: argparse.Namespace) -> int:
    from .wallforces import estimate_from_wall_forces, read_force_column

    if args.json:
        check_output(args.json, "--json", force=args.force, suffixes=(".json",))
    try:
        sample = read_force_column(args.file, column=args.column, sep=args.sep, decimal=args.decimal)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    try:
        est = estimate_from_wall_forces(sample.forces, bin_width=args.bin_width, tail_min=args.tail_min,
                                        p1_zero=args.p1_zero, bootstrap=args.bootstrap)
    except ValueError as exc:
        raise CommandError(f"{args.file}: {sample.describe()}: {exc}") from None
    print(f"{args.file}: {sample.describe()}", file=sys.stderr)
    print(est.report())
    if args.json:
        _write_json(args.json, {"file": str(args.file), "column": sample.column, **est.as_dict()})
    return EXIT_FAILURE if est.unphysical else 0


def _json_ready(value):
    """``value`` with its numbers as JSON has them: JSON has no NaN or infinity (a strict reader,
    such as jq or a browser, refuses a file that holds one), so a number the data do not
    determine is written as ``null``."""
    import numpy as np

    if isinstance(value, dict):
        return {str(k): _json_ready(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_json_ready(v) for v in value]
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)):
        return int(value)
    if isinstance(value, (float, np.floating)):
        return float(value) if math.isfinite(value) else None
    if value is None or isinstance(value, str):
        return value
    return str(value)


def _write_json(path: str, doc: dict) -> None:
    from .io import atomic_output

    with atomic_output(path) as tmp:
        tmp.write_text(json.dumps(_json_ready(doc), indent=1, sort_keys=True, allow_nan=False) + "\n")


def _cmd_compare_runs(args: argparse.Namespace) -> int:
    import pandas as pd

    from .measurement import EnsembleMeasurement
    from .reproduction import compare_measurements, compare_runs, shared_seeds

    if args.output:
        check_output(args.output, "--output", force=args.force, suffixes=(".csv",))
    tables = []
    for d in (Path(args.a), Path(args.b)):
        if not d.is_dir():
            raise UsageError(f"{d}: not a results directory")
        if not (d / "tables").is_dir():
            raise UsageError(f"{d}: not a results directory (no tables/ in it; pass the directory that holds "
                             "tables/ and measure/)")
        path = d / "tables" / "paper_comparison.csv"
        if not path.is_file():
            raise UsageError(f"{path}: not found (run `snakemake comparison` there first)")
        try:
            table = pd.read_csv(path)
        except (ValueError, OSError) as exc:
            raise CommandError(f"{path}: not a comparison table ({str(exc).splitlines()[0]})") from None
        missing = [c for c in ("key", "quantity", "reproduced", "std_error") if c not in table.columns]
        if missing:
            raise CommandError(f"{path}: not a comparison table (missing columns {', '.join(missing)})")
        for c in ("reproduced", "std_error"):
            if not pd.api.types.is_numeric_dtype(table[c]):
                raise CommandError(f"{path}: column {c!r} is not numeric")
        tables.append(table)
    df = compare_runs(*tables)
    z = df["z"].dropna()
    print(f"{len(df)} quantities: {int(df['identical'].sum())} identical (independent of the change), "
          f"{len(z)} different with an error bar: {int((z.abs() <= 2).sum())} within 2 sigma, "
          f"{int((z.abs() > 2).sum())} beyond (expect ~{0.05 * len(z):.1f} if only the noise differs), "
          f"{int((z.abs() > 3).sum())} beyond 3 sigma")
    shared, total = shared_seeds(args.a, args.b)
    if shared:
        print(f"  (that expectation is for independent runs: these share the seeds of {shared} of {total} packings; "
              "as far as their packings agree, their noise is correlated and z understates a difference)")
    for _, r in df.loc[df["z"].abs() > 2].iterrows():
        print(f"  {r['key']}: {r['a']:.4g} +- {r['err_a']:.2g} -> {r['b']:.4g} +- {r['err_b']:.2g} (z = {r['z']:+.1f})")
    for path in sorted((Path(args.a) / "measure").glob("*.h5")):
        other = Path(args.b) / "measure" / path.name
        if not other.is_file():
            continue
        # partial: runs of two versions, one of which measured more, compare on what both have
        ma, mb = EnsembleMeasurement.load(path, partial=True), EnsembleMeasurement.load(other, partial=True)
        absent = sorted(set(ma.absent) | set(mb.absent))
        if absent:
            print(f"{path.stem}: not in both runs' measurements (not compared): {', '.join(absent)}")
        rows = compare_measurements(ma, mb)
        print(f"{path.stem}: " + "; ".join(f"{r.quantity} {r.statistic} = {r.value:.2f}"
                                          + (f" ({r.dof} bins)" if r.statistic == "chi2/dof" else "")
                                          for r in rows.itertuples()))
    if args.output:
        from .io import atomic_output

        with atomic_output(args.output) as tmp:
            df.to_csv(tmp, index=False)
    return 0


def _cmd_analyse(args: argparse.Namespace) -> int:
    import numpy as np

    from .analysis import AnalysisConfig
    from .measurement import EnsembleMeasurement
    from .io import atomic_output, differing_parameters, position_digests, read_inventory, read_packings
    from .packing import GeometryError, NotStaticError, check_measurable
    from .params import PHYSICS_KEYS
    from .summary import paper_numbers

    try:
        config = AnalysisConfig(bulk=tuple(args.bulk), nc_rule_bulk=args.nc_rule_bulk,
                                nc_rule_bottom=args.nc_rule_bottom, intralayer_angle=args.intralayer_angle,
                                static_tolerance=args.tolerance, contact_tolerance=args.contact_tolerance)
    except ValueError as exc:
        raise UsageError(str(exc)) from None
    seen: dict[Path, str] = {}
    for path in args.files:
        if not Path(path).is_file():
            raise UsageError(f"{path}: no such file")
        key = Path(path).resolve()
        if key in seen:  # its realizations would count twice, and the errors shrink
            raise UsageError(f"{path}: given twice" + (f" (as {seen[key]})" if str(seen[key]) != str(path) else ""))
        seen[key] = path
    for flag, path, suffix in (("--json", args.json, ".json"), ("--csv", args.csv, ".csv")):
        if path:
            check_output(path, flag, force=args.force, suffixes=(suffix,))
    count = sum(len(read_inventory(path)) for path in args.files)  # also checks every file's format
    if count < 2:
        raise CommandError(f"{count} realization(s) in {', '.join(map(str, args.files))}: errors need at least 2")
    first_seen: dict[str, str] = {}
    for path in args.files:  # a packing counted twice (copied into a second file) would shrink every error
        for index, digest in position_digests(path):
            where = f"{path} (realization {index})"
            if digest in first_seen:
                raise UsageError(f"{where}: the same packing as {first_seen[digest]}; it would be counted twice")
            first_seen[digest] = where
    for path in args.files:  # every packing measurable, before any is measured
        for index, pk in read_packings(path):
            try:
                check_measurable(pk, config.static_tolerance, config.contact_tolerance)
            except (NotStaticError, GeometryError) as exc:
                raise CommandError(f"{path} (realization {index}): {exc}") from None
    m = EnsembleMeasurement(config)
    progress = Progress(len(args.files))
    for k, path in enumerate(args.files, 1):
        m.accumulate(read_packings(path))
        progress(k, f"{path}: {m.realizations} realizations so far")
    numbers = paper_numbers(m)
    print(f"{m.realizations} packings from {len(args.files)} file(s); bulk {config.bulk[0]:g} <= h < "
          f"{config.bulk[1]:g}; n_c rules: bulk {config.nc_rule_bulk}, bottom {config.nc_rule_bottom}")
    differing = differing_parameters(args.files, PHYSICS_KEYS)
    if differing:
        print("note: the files were made with different " + "; ".join(
            f"{key} ({', '.join(f'{value!r} in {path}' for path, value in values)})" for key, values in differing.items())
              + ": their packings are measured as one ensemble")
    if np.all(np.isnan(numbers["rho_bulk"][0])):
        print(f"note: no particle lies in the bulk {config.bulk[0]:g} <= h < {config.bulk[1]:g} (the top surface is "
              f"at h = {float(numbers['top_surface'][0]):.3g}): the bulk's numbers are not determined (nan); "
              f"choose the bulk with --bulk LO HI")
    for name, (value, error) in numbers.items():
        if value.ndim == 0:
            print(f"{name:18s} {value:.4f} +- {error:.4f}")
        elif value.ndim == 1:
            print(f"{name:18s} " + "  ".join(f"{v:.4f}+-{e:.4f}" for v, e in zip(value, error)))
        else:
            print(f"{name:18s} [n_c][n_b], percent")
            for i, (row, erow) in enumerate(zip(value, error)):
                print(f"  n_c={i}  " + "  ".join(f"{v:6.2f}+-{e:4.2f}" for v, e in zip(row, erow)))
    if args.json:
        doc = {"files": [str(p) for p in args.files], "realizations": m.realizations, "config": config.to_dict(),
               "differing_parameters": {key: dict(values) for key, values in differing.items()},
               **{k: {"value": np.asarray(v).tolist(), "error": np.asarray(e).tolist()} for k, (v, e) in numbers.items()}}
        _write_json(args.json, doc)
    if args.csv:
        lines = ["quantity,index,value,std_error"]
        for k, (v, e) in numbers.items():
            for idx in np.ndindex(v.shape):
                lines.append(f"{k},{'/'.join(map(str, idx))},{float(v[idx])!r},{float(e[idx])!r}")
        with atomic_output(args.csv) as tmp:
            tmp.write_text("\n".join(lines) + "\n")
    return 0


def _cmd_import(args: argparse.Namespace) -> int:
    from .importers import ImportError_, import_csv, import_lammps, parse_map
    from .io import write_packings

    out = check_output(args.output, "output", force=args.force, suffixes=(".h5", ".hdf5"))
    common = dict(floor=args.floor, gravity=args.gravity, length_unit=args.length_unit, force_unit=args.force_unit,
                  tolerance=args.tolerance, allow_unbalanced=args.allow_unbalanced,
                  contact_tolerance=args.contact_tolerance)
    try:
        if args.source == "lammps":
            columns = parse_map(args.map or [], args.vertical)
            packings, report = import_lammps(args.atoms, args.contacts, columns, vertical=args.vertical, **common)
            source = {"source": "lammps", "atoms": [str(p) for p in args.atoms],
                      "contacts": [str(p) for p in args.contacts], "columns": columns}
        else:
            packings, report = import_csv(args.particles, args.contacts, args.width, **common)
            source = {"source": "csv", "particles": str(args.particles), "contacts": str(args.contacts)}
    except ImportError_ as exc:
        raise CommandError(str(exc)) from None
    write_packings(out, packings, {**source, "length_unit": report.units.length, "force_unit": report.units.force,
                                   "gravity": report.units.gravity})
    for line in report.unbalanced:
        print(f"warning: {line}", file=sys.stderr)
    print(f"wrote {out}: {report.summary()}", file=sys.stderr)
    return 0


# --- parser --------------------------------------------------------------------------

_FORCE = {"action": "store_true", "help": "replace an existing output file"}


def _pack_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granstat pack``."""
    from .params import DEPOSITIONS, GASES, PROTOCOLS, PackingParams

    defaults = PackingParams()
    p.description = ("Generate static packings (Sec. II-A of the paper) into a granstat.packings file.\n"
                    "Units: lengths in mean diameters d, forces in the mean particle's weight m g.\n"
                    "Each finished realization is appended to the output at once: an interrupted run\n"
                    "keeps them, and --resume makes only the missing ones.")
    p.add_argument("--radii", nargs=2, type=positive_float, default=(defaults.r_min, defaults.r_max),
                   metavar=("R_MIN", "R_MAX"), help="radii uniform in [R_MIN, R_MAX] (d)")
    p.add_argument("--n", type=int_at_least(1), default=defaults.n, help="particles per packing")
    p.add_argument("--width", type=positive_float, default=defaults.width, help="period of the box in x (d)")
    p.add_argument("--deformation", type=positive_float, default=defaults.deformation,
                   help="overlap / d of a mean particle resting on the wall under its own weight")
    p.add_argument("--protocol", choices=PROTOCOLS, default=defaults.protocol,
                   help="md: damped MD until static (the paper's); fire: MD until settled, then FIRE")
    p.add_argument("--gas", choices=GASES, default=defaults.gas,
                   help="initial gas: uniform non-overlapping positions, or a jittered square lattice")
    p.add_argument("--gas-spacing", type=_at_least_one, default=defaults.gas_spacing,
                   help="mean spacing of the initial gas in units of 2 r_max (3.0 with --deposition feed: close "
                        "to the dilute limit; README, Preparation)")
    p.add_argument("--deposition", choices=DEPOSITIONS, default=defaults.deposition,
                   help="fall: the gas falls from rest all at once (what LAMMPS runs too; its bottom layer has no "
                        "dilute limit); feed: it is carried down at --feed-speed and each grain released "
                        "--feed-height above the deposit (the paper config's preparation)")
    p.add_argument("--feed-speed", type=positive_float, default=defaults.feed_speed,
                   help="feed deposition: speed at which the gas is carried down (d / sqrt(d/g))")
    p.add_argument("--feed-height", type=_nonnegative, default=defaults.feed_height,
                   help="feed deposition: release height above the top of the deposit (d)")
    p.add_argument("--floor-damping", type=_nonnegative, default=defaults.floor_damping,
                   help="tangential damping of the floor contact in units of its normal damping (zero at rest; "
                        "1 lets every md packing come to rest)")
    p.add_argument("--engine", choices=("granstat", "lammps"), default="granstat",
                   help="granstat's numba engine, or LAMMPS (lmp, Debian package lammps; damped MD, --protocol ignored)")
    p.add_argument("--friction", type=_nonnegative, default=0.0,
                   help="LAMMPS only: Coulomb friction coefficient mu of a history-dependent tangential force")
    p.add_argument("--rolling-friction", type=_nonnegative, default=0.1,
                   help="LAMMPS only, with --friction: rolling-resistance coefficient (without it discs never rest)")
    p.add_argument("--ensemble", default="amorphous", help="ensemble name (enters the seeds)")
    p.add_argument("--seeds", "--indices", dest="indices", type=parse_range, default=[0],
                   help="realization indices >= 0, e.g. 0-9 or 0,3,5-7")
    p.add_argument("--base-seed", type=int_at_least(0), default=0)
    p.add_argument("--max-steps", type=int_at_least(1), default=defaults.max_steps,
                   help="step cap; a packing not static by then fails")
    p.add_argument("--skip-failed", action="store_true",
                   help="report packings that miss the static criterion and go on (default: stop at the first)")
    p.add_argument("--resume", action="store_true", help="keep the realizations already in OUTPUT, make the rest")
    p.add_argument("--force", **_FORCE)
    p.add_argument("-o", "--output", required=True, metavar="OUTPUT", help="granstat.packings file (.h5)")
    p.set_defaults(func=_cmd_pack)


def _inspect_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granstat inspect``."""
    p.description = ("Validate granstat.packings files (format, datasets, force balance) and print every\n"
                    "realization's attributes; names stale temporary files left by killed writers.")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.set_defaults(func=_cmd_inspect)


def _qmodel_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granstat qmodel``."""
    from .qmodel import LATTICES, MIN_LAYERS, MIN_SIZE

    p.description = ("Run the q-model of Secs. VI-VII and write per-layer results; the file carries\n"
                    "every parameter, the seed included.")
    p.add_argument("--lattice", choices=sorted(LATTICES), default="3d",
                   help="2d: two supporting sites; 2d3: Fig. 10a's three; 3d: fcc stacking")
    p.add_argument("--p", type=probability, default=0.0, help="probability that a site cuts one of its bonds")
    p.add_argument("--p-bottom", type=probability, default=None, help="p for the transmission into the last layer")
    p.add_argument("--injection", action=argparse.BooleanOptionalAction, default=True,
                   help="add mg = 1 per site and layer")
    p.add_argument("--layers", type=int_at_least(MIN_LAYERS), default=1000)
    p.add_argument("--size", type=int_at_least(MIN_SIZE), default=256,
                   help="linear size of a layer (size sites in 2D, size^2 in 3D)")
    p.add_argument("--realizations", type=int_at_least(1), default=1)
    p.add_argument("--histogram-every", type=int_at_least(1), default=1,
                   help="histogram P(w) and P(qw) at every this many depths and at the last layer "
                        "(the moments at every depth; 10 takes ~0.73 of the time of 1)")
    p.add_argument("--seed", type=int_at_least(0), default=0)
    p.add_argument("--force", **_FORCE)
    p.add_argument("-o", "--output", required=True, help="results file, .h5 or .csv")
    p.set_defaults(func=_cmd_qmodel)


def _wall_forces_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granstat wall-forces``."""
    from .wallforces import BOOTSTRAP, INPUT_FORMAT_HELP

    p.description = ("Estimate, from a sample of particle-wall forces (Sec. IV-B), the fraction rho_0\n"
                    "of particles without contacts from above, rho_1 (from lim P(w), w -> 0), the tail\n"
                    "rate gamma of P(w) and the Table I row; each with its error, or 'not determined'.\n\n"
                    + INPUT_FORMAT_HELP)
    p.add_argument("file", help="CSV (or other delimited text) with one force per row")
    p.add_argument("--column", default=None, help="column name (without a header row: its 0-based index); required if several are numeric")
    p.add_argument("--sep", default=",", help="field separator, e.g. ';' or '\\t'")
    p.add_argument("--decimal", default=".", choices=(".", ","), help="decimal mark")
    p.add_argument("--bin-width", type=positive_float, default=0.05, help="histogram bin width (units of <F>)")
    p.add_argument("--tail-min", type=positive_float, default=1.5, help="fit the exponential tail for w >= this")
    p.add_argument("--p1-zero", type=positive_float, default=0.5,
                   help="assumed P_1(0) (the paper's choice); rho_1 = lim P(w) / P_1(0)")
    p.add_argument("--bootstrap", type=int_at_least(2), default=BOOTSTRAP,
                   help="bootstrap resamples behind each error (with 40 an error scatters by about 25 %% "
                        "from one set of resamples to the next)")
    p.add_argument("--json", default=None, help="also write the estimate as JSON")
    p.add_argument("--force", **_FORCE)
    p.set_defaults(func=_cmd_wall_forces)


def _import_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granstat import``."""
    from .analysis import NC_RULES
    from .importers import CSV_FORMAT_HELP, DEFAULT_TOLERANCE, default_lammps_columns
    from .packing import CONTACT_TOLERANCE

    p.description = ("Convert static packings from other sources into granstat's format and units\n"
                    "(docs/packing-format.md): lengths in mean diameters, forces in the weight of a mean\n"
                    "particle, both stated in the output; zero-force pairs are dropped as neighbours; the\n"
                    "sign convention of the pair forces is worked out; wall forces are derived from the\n"
                    "force balance where the data have none; every packing is checked for static balance.")
    isub = p.add_subparsers(dest="source", required=True, metavar="SOURCE")
    defaults_y = default_lammps_columns("y")
    lp = isub.add_parser("lammps", formatter_class=_Formatter,
                         help="LAMMPS text dumps: dump custom (atoms) + dump local (pairs)",
                         description="LAMMPS text dumps: a dump custom of the atoms and a dump local of\n"
                                     "compute property/local patom1 patom2 and compute pair/local fx fy fz\n"
                                     "[p1 p2 p3]. Columns are found by the ITEM: header; each timestep\n"
                                     "becomes a realization. Default columns (vertical y): "
                                     + ", ".join(f"{k}={v}" for k, v in defaults_y.items() if v))
    lp.add_argument("--atoms", nargs="+", required=True, metavar="DUMP", help="dump custom files of the atoms")
    lp.add_argument("--contacts", nargs="+", required=True, metavar="DUMP", help="dump local files of the pairs")
    lp.add_argument("--map", action="append", metavar="NAME=COLUMN",
                    help="column of a quantity (id, x, z, radius, mass, wall_force; id1, id2, fx, fz, ftx, ftz); "
                         "repeat for several")
    lp.add_argument("--vertical", choices=("y", "z"), default="y", help="the vertical axis of the LAMMPS box")
    cp = isub.add_parser("csv", formatter_class=_Formatter, help="particle and contact CSV tables",
                         description=CSV_FORMAT_HELP)
    cp.add_argument("--particles", required=True, help="particles CSV")
    cp.add_argument("--contacts", required=True, help="contacts CSV")
    cp.add_argument("--width", type=positive_float, required=True, help="period of the box in x (source units)")
    for sp in (lp, cp):
        sp.add_argument("--floor", type=_number, default=0.0, help="height of the floor (source units)")
        sp.add_argument("--gravity", type=positive_float, default=1.0, help="g in the source's units")
        sp.add_argument("--length-unit", type=positive_float, default=None,
                        help="granstat's length unit in source units (default: the mean diameter)")
        sp.add_argument("--force-unit", type=positive_float, default=None,
                        help="granstat's force unit in source units (default: g times the mass of a mean particle)")
        sp.add_argument("--tolerance", type=positive_float, default=DEFAULT_TOLERANCE,
                        help="largest accepted force residual per particle (m g)")
        sp.add_argument("--contact-tolerance", type=positive_float, default=CONTACT_TOLERANCE,
                        help="largest accepted gap of a contact with a force, and overlap of a pair without "
                             "one, as a fraction of the pair's r_i + r_j")
        sp.add_argument("--allow-unbalanced", action="store_true", help="import packings that are not static")
        sp.add_argument("--force", **_FORCE)
        sp.add_argument("-o", "--output", required=True, help="granstat.packings file (.h5)")
        sp.set_defaults(func=_cmd_import)


def _analyse_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granstat analyse``."""
    from .analysis import NC_RULES
    from .packing import CONTACT_TOLERANCE, STATIC_TOLERANCE

    p.description = ("Measure packing files as the workflow does (granstat.analysis.EnsembleMeasurement) and\n"
                    "print the paper's numbers with their errors: bulk and bottom rho_{n_c}, Table II, the bulk\n"
                    "<n_c + n_b>, the top surface, bulk <f^2> and <w^2>, and the peak of the bulk P(f).\n"
                    "The files may come from any source (docs/packing-format.md).")
    p.add_argument("files", nargs="+", metavar="FILE")
    p.add_argument("--bulk", nargs=2, type=_number, default=(10.0, 30.0), metavar=("LO", "HI"),
                   help="bulk region LO <= h < HI (d)")
    p.add_argument("--nc-rule-bulk", choices=NC_RULES, default="none", help="intralayer rule for n_c in the bulk")
    p.add_argument("--nc-rule-bottom", choices=NC_RULES, default="angle", help="intralayer rule at the bottom")
    p.add_argument("--intralayer-angle", type=_number, default=20.0, help="the angle rule's angle (degrees)")
    p.add_argument("--tolerance", type=positive_float, default=STATIC_TOLERANCE,
                   help="largest force residual per particle (m g) of a packing that is measured")
    p.add_argument("--contact-tolerance", type=positive_float, default=CONTACT_TOLERANCE,
                   help="largest gap of a contact with a force, and overlap of a pair without one, as a fraction "
                        "of the pair's r_i + r_j, of a packing that is measured")
    p.add_argument("--json", default=None, help="also write the numbers as JSON")
    p.add_argument("--csv", default=None, help="also write the numbers as CSV (quantity, index, value, error)")
    p.add_argument("--force", **_FORCE)
    p.set_defaults(func=_cmd_analyse)


def _compare_runs_arguments(p: argparse.ArgumentParser) -> None:
    """The arguments of ``granstat compare-runs``."""
    p.add_argument("a", help="results directory of the reference run")
    p.add_argument("b", help="results directory of the other run")
    p.add_argument("-o", "--output", default=None, help="CSV of the per-quantity comparison")
    p.add_argument("--force", **_FORCE)
    p.set_defaults(func=_cmd_compare_runs)


_COMMANDS = (
    ("pack", "generate static packings into a granstat.packings HDF5 file", _pack_arguments),
    ("inspect", "validate packing files and print every realization's attributes", _inspect_arguments),
    ("qmodel", "run the q-model and write per-layer results (HDF5 or CSV)", _qmodel_arguments),
    ("wall-forces", "estimate rho_0, rho_1, gamma and the Table I row from wall forces", _wall_forces_arguments),
    ("import", "convert packings from LAMMPS dumps or CSV tables into a granstat.packings file", _import_arguments),
    ("analyse", "the paper's numbers, with errors, for any granstat.packings files", _analyse_arguments),
    ("compare-runs", "how much two workflow runs (results directories) differ, in standard errors: every "
                     "reproduced number and the main distributions", _compare_runs_arguments),
)
"""Each command: its name, its one-line help and the function that adds its arguments."""


def build_parser(only: str | None = None) -> argparse.ArgumentParser:
    """The command-line parser.  ``only`` names the one command whose arguments are added; the
    others get their name and help, which is all ``granstat --help`` shows and all the dispatch
    needs, so that a command line imports only the modules of its own command's defaults and
    choices (the engine's numba kernels take seconds to load).  ``None`` adds every command's."""
    ap = _Parser(prog="granstat", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--version", action="version", version=f"granstat {__version__}")
    ap.add_argument("--debug", action="store_true", help="show the Python traceback of a failure")
    sub = ap.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name, help, add_arguments in _COMMANDS:
        p = sub.add_parser(name, help=help, description=help, formatter_class=_Formatter)
        if only is None or only == name:
            add_arguments(p)
    return ap


def _physical_memory() -> int | None:
    """This machine's memory in bytes, or ``None`` where the system does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, OSError, ValueError):
        return None


def _reported(exc: Exception) -> bool:
    """Whether a failure is reported in one line: granstat's own errors, bad values (a
    :class:`granstat.io.FormatError` is one), files that cannot be read or written, memory that
    cannot be had, and packings that do not come to rest (:class:`granstat.packing.PackingError`;
    only a command that has imported that module can raise it, so the test does not import it)."""
    if isinstance(exc, (CommandError, ValueError, OSError, MemoryError)):
        return True
    packing = sys.modules.get(f"{__package__}.packing")
    return packing is not None and isinstance(exc, packing.PackingError)


def _one_line(text: str) -> str:
    return "; ".join(line.strip() for line in str(text).splitlines() if line.strip()) or "failed"


def _terminate(signum, frame) -> None:
    raise Interrupted()


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else list(argv)
    debug = "--debug" in argv[: argv.index("--") if "--" in argv else len(argv)]
    # granstat's own options take no value: the first command name on the line is the command
    command = next((a for a in argv if a in {name for name, _, _ in _COMMANDS}), "")

    prog = "granstat"
    previous = signal.signal(signal.SIGTERM, _terminate) if hasattr(signal, "SIGTERM") else None
    try:
        parser = build_parser(only=command)
        args = parser.parse_args(argv)
        prog = f"granstat {args.command}"
        return int(args.func(args))
    except BrokenPipeError:
        if debug:
            raise
        # nothing more can reach the reader; point stdout at /dev/null so that the interpreter's
        # last flush at exit does not fail again
        try:
            os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        except (OSError, ValueError):  # stdout is not a file descriptor (an embedding caller's)
            pass
        return EXIT_BROKEN_PIPE
    except UsageError as exc:
        if debug:
            raise
        message = str(exc)
        print(message if message.startswith("granstat") else f"{prog}: {message}", file=sys.stderr)
        return exc.exit_code
    except Exception as exc:
        if debug or not _reported(exc):
            raise
        code = exc.exit_code if isinstance(exc, CommandError) else EXIT_FAILURE
        text = _one_line(exc)
        print(f"{prog}: {'not enough memory: ' + text if isinstance(exc, MemoryError) else text}", file=sys.stderr)
        return code
    except KeyboardInterrupt as exc:
        if debug:
            raise
        kept = exc.kept if isinstance(exc, Interrupted) else "nothing was written"
        print(f"{prog}: interrupted; {kept}", file=sys.stderr)
        return EXIT_INTERRUPTED
    finally:
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)


if __name__ == "__main__":
    sys.exit(main())
