"""Command line: ``granstat pack | inspect | qmodel | wall-forces | compare-runs``."""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np


def parse_range(text: str) -> list[int]:
    """'0-9' -> [0..9]; '1,4,7' -> [1, 4, 7]; '5' -> [5]."""
    out: list[int] = []
    for part in text.split(","):
        part = part.strip()
        if "-" in part[1:]:
            lo, hi = part.split("-", 1) if not part.startswith("-") else (part, part)
            lo_i, hi_i = int(lo), int(hi)
            if hi_i < lo_i:
                raise argparse.ArgumentTypeError(f"empty range {part!r}")
            out.extend(range(lo_i, hi_i + 1))
        elif part:
            out.append(int(part))
    if not out:
        raise argparse.ArgumentTypeError(f"no indices in {text!r}")
    return out


def _cmd_pack(args: argparse.Namespace) -> int:
    from .engine import PackingError, PackingParams
    from .ensemble import pack_realizations, stderr_progress
    from .io import write_packings

    try:
        params = PackingParams(n=args.n, r_min=args.radii[0], r_max=args.radii[1], width=args.width,
                               deformation=args.deformation, protocol=args.protocol)
    except ValueError as exc:
        print(f"granstat pack: {exc}", file=sys.stderr)
        return 2
    try:
        packings = list(pack_realizations(params, args.ensemble, args.indices, args.base_seed, stderr_progress))
    except PackingError as exc:
        print(f"granstat pack: {exc}", file=sys.stderr)
        return 1
    write_packings(args.output, packings, {"ensemble": args.ensemble, "base_seed": args.base_seed,
                                           **params.to_dict()})
    print(f"wrote {len(packings)} packings to {args.output}", file=sys.stderr)
    return 0


def _cmd_inspect(args: argparse.Namespace) -> int:
    from .io import FormatError, file_parameters, read_inventory

    status = 0
    for path in args.files:
        try:
            rows = read_inventory(path)
            params = file_parameters(path)
        except FormatError as exc:
            print(f"granstat inspect: {exc}", file=sys.stderr)
            status = 1
            continue
        print(f"{path}: {len(rows)} realizations; parameters {json.dumps(params, sort_keys=True)}")
        for r in rows:
            print("  " + " ".join(f"{k}={v:.6g}" if isinstance(v, float) else f"{k}={v}" for k, v in r.items()))
    return status


def _cmd_qmodel(args: argparse.Namespace) -> int:
    from .qmodel import QModel
    from .io import write_qmodel

    try:
        model = QModel(lattice=args.lattice, p=args.p, p_bottom=args.p_bottom, injection=args.injection)
    except ValueError as exc:
        print(f"granstat qmodel: {exc}", file=sys.stderr)
        return 2
    res = model.run(args.layers, args.size, args.seed, args.realizations)
    write_qmodel(args.output, res)
    w2, err = res.w2_mean()
    print(f"wrote {args.output}: {res.realizations} x {res.sites} sites x {len(w2)} layers; "
          f"<w^2> at the last layer {w2[-1]:.4f} +- {err[-1]:.4f}", file=sys.stderr)
    return 0


def _cmd_wall_forces(args: argparse.Namespace) -> int:
    import pandas as pd

    from .wallforces import estimate_from_wall_forces

    path = Path(args.file)
    try:
        df = pd.read_csv(path)
    except (OSError, ValueError) as exc:
        print(f"granstat wall-forces: cannot read {path}: {exc}", file=sys.stderr)
        return 2
    col = args.column or next((c for c in df.columns if np.issubdtype(df[c].dtype, np.number)), None)
    if col is None or col not in df.columns:
        print(f"granstat wall-forces: {path}: no numeric column {args.column or ''}".rstrip(), file=sys.stderr)
        return 2
    try:
        est = estimate_from_wall_forces(df[col].to_numpy(), bin_width=args.bin_width, tail_min=args.tail_min)
    except ValueError as exc:
        print(f"granstat wall-forces: {path}: {exc}", file=sys.stderr)
        return 2
    d = est.as_dict()
    print(",".join(d))
    print(",".join(f"{v:.4g}" if isinstance(v, float) else str(v) for v in d.values()))
    return 0


def _cmd_compare_runs(args: argparse.Namespace) -> int:
    import pandas as pd

    from .analysis import EnsembleMeasurement
    from .reproduction import compare_measurements, compare_runs

    a_dir, b_dir = Path(args.a), Path(args.b)
    tables = []
    for d in (a_dir, b_dir):
        path = d / "tables" / "paper_comparison.csv"
        if not path.is_file():
            print(f"granstat compare-runs: {path} not found (run `snakemake comparison` there first)", file=sys.stderr)
            return 2
        tables.append(pd.read_csv(path))
    df = compare_runs(*tables)
    z = df["z"].dropna()
    print(f"{len(df)} quantities: {int(df['identical'].sum())} identical (independent of the change), "
          f"{len(z)} different with an error bar: {int((z.abs() <= 2).sum())} within 2 sigma, "
          f"{int((z.abs() > 2).sum())} beyond (expect ~{0.05 * len(z):.1f} if only the noise differs), "
          f"{int((z.abs() > 3).sum())} beyond 3 sigma")
    for _, r in df.loc[df["z"].abs() > 2].iterrows():
        print(f"  {r['key']}: {r['a']:.4g} +- {r['err_a']:.2g} -> {r['b']:.4g} +- {r['err_b']:.2g} (z = {r['z']:+.1f})")
    for path in sorted((a_dir / "measure").glob("*.h5")):
        other = b_dir / "measure" / path.name
        if not other.is_file():
            continue
        rows = compare_measurements(EnsembleMeasurement.load(path), EnsembleMeasurement.load(other))
        print(f"{path.stem}: " + "; ".join(f"{r.quantity} {r.statistic} = {r.value:.2f}"
                                          + (f" ({r.dof} bins)" if r.statistic == "chi2/dof" else "")
                                          for r in rows.itertuples()))
    if args.output:
        df.to_csv(args.output, index=False)
    return 0


def build_parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(prog="granstat", description=__doc__)
    sub = ap.add_subparsers(dest="command", required=True)

    p = sub.add_parser("pack", help="generate static packings into a granstat.packings HDF5 file")
    p.add_argument("--radii", nargs=2, type=float, default=(0.4, 0.6), metavar=("R_MIN", "R_MAX"))
    p.add_argument("--n", type=int, default=1180)
    p.add_argument("--width", type=float, default=24.0)
    p.add_argument("--deformation", type=float, default=1e-3)
    p.add_argument("--protocol", default="fire")
    p.add_argument("--ensemble", default="amorphous", help="ensemble name (enters the seeds)")
    p.add_argument("--seeds", "--indices", dest="indices", type=parse_range, default=[0],
                   help="realization indices, e.g. 0-9")
    p.add_argument("--base-seed", type=int, default=0)
    p.add_argument("-o", "--output", required=True)
    p.set_defaults(func=_cmd_pack)

    p = sub.add_parser("inspect", help="print the attributes of every realization in packing files")
    p.add_argument("files", nargs="+")
    p.set_defaults(func=_cmd_inspect)

    p = sub.add_parser("qmodel", help="run the q-model and write per-layer results (HDF5 or CSV)")
    p.add_argument("--lattice", default="3d")
    p.add_argument("--p", type=float, default=0.0)
    p.add_argument("--p-bottom", type=float, default=None)
    p.add_argument("--injection", action=argparse.BooleanOptionalAction, default=True)
    p.add_argument("--layers", type=int, default=1000)
    p.add_argument("--size", type=int, default=256)
    p.add_argument("--realizations", type=int, default=1)
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("-o", "--output", required=True)
    p.set_defaults(func=_cmd_qmodel)

    p = sub.add_parser("wall-forces", help="estimate rho_0, rho_1, gamma and the Table I row from wall forces")
    p.add_argument("file", help="CSV with one force per row")
    p.add_argument("--column", default=None)
    p.add_argument("--bin-width", type=float, default=0.05)
    p.add_argument("--tail-min", type=float, default=1.5)
    p.set_defaults(func=_cmd_wall_forces)

    p = sub.add_parser("compare-runs", help="how much two workflow runs (results directories) differ, "
                                            "in standard errors: every reproduced number and the main distributions")
    p.add_argument("a", help="results directory of the reference run")
    p.add_argument("b", help="results directory of the other run")
    p.add_argument("-o", "--output", default=None, help="CSV of the per-quantity comparison")
    p.set_defaults(func=_cmd_compare_runs)
    return ap


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    return int(args.func(args))


if __name__ == "__main__":
    sys.exit(main())
