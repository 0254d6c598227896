"""Do two preparation protocols give the same packings statistically?

Generates N packings of the paper system with each protocol variant and prints
the contact statistics with their standard errors: the bulk coordination
<n_c + n_b>, the fractions rho_{n_c} in the bulk and in the bottom layer (with
the workflow's n_c rules for that ensemble), bulk <f^2>, and against the first
variant (the reference) the chi-square of the main distributions and the z of
<n_c + n_b> (granstat.reproduction.compare_measurements).

A variant is ``protocol[:key=value,key=value]`` with ``granstat.params.PackingParams``
keys, e.g. ``md``, ``fire``, ``fire:settle_ke=1e-2,gas_spacing=1.25``.

Usage: python bench/compare_protocols.py [--ensemble amorphous|crystalline] [--n N] [--first I] VARIANT...
(default: the amorphous ensemble, 24 packings from realization 0, ``md fire``).
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import yaml

from granstat import summary
from granstat.analysis import AnalysisConfig
from granstat.measurement import EnsembleMeasurement
from granstat.engine import PackingError, PackingParams
from granstat.params import parse_override
from granstat.ensemble import pack_realizations
from granstat.reproduction import compare_measurements

CONFIG = Path(__file__).resolve().parents[1] / "config" / "config.yaml"


def load_ensembles(path: Path = CONFIG) -> dict[str, tuple[dict, AnalysisConfig]]:
    """Geometry and analysis of every generated ensemble of the workflow config (the one source
    of truth): {name: (PackingParams keywords without the protocol, AnalysisConfig)}."""
    cfg = yaml.safe_load(path.read_text())
    a = cfg["analysis"]
    out = {}
    for name, ens in cfg["ensembles"].items():
        if "files" in ens:
            continue
        geometry = {k: ens[k] for k in ("n", "r_min", "r_max", "width", "deformation")}
        analysis = AnalysisConfig.from_dict({"bulk": a["bulk"], "extra_weight_slices": a["extra_weight_slices"],
                                             "intralayer_angle": a["intralayer_angle"], "nslices": a["nslices"],
                                             "nc_rule_bulk": ens["nc_rule_bulk"],
                                             "nc_rule_bottom": ens["nc_rule_bottom"]})
        out[name] = ({**geometry, **cfg.get("engine", {})}, analysis)
    return out


ENSEMBLES = load_ensembles()


def parse_variant(text: str) -> tuple[str, dict]:
    """``protocol[:key=value,...]`` as (its text, PackingParams keywords); a bad one exits with a
    one-line error."""
    protocol, _, rest = text.partition(":")
    try:
        overrides = dict(parse_override(item) for item in filter(None, rest.split(",")))
    except ValueError as exc:
        raise SystemExit(f"compare_protocols: bad variant {text!r}: {exc}") from None
    return text, {"protocol": protocol, **overrides}


def measure(params: PackingParams, config: AnalysisConfig, n: int, first: int = 0) -> tuple[EnsembleMeasurement, list]:
    m = EnsembleMeasurement(config)
    info = []
    for index in range(first, first + n):
        t0 = time.perf_counter()
        try:
            _, pk = next(pack_realizations(params, "protocol-comparison", [index]))
        except PackingError as exc:
            print(f"  FAILED: {exc}", flush=True)
            continue
        m.accumulate([(index, pk)])
        info.append((pk.attrs["steps"], time.perf_counter() - t0))
    return m, info


def report(name: str, m: EnsembleMeasurement, info: list, ref: EnsembleMeasurement | None) -> None:
    coord, coord_e = m.weights.coordination_bulk.mean()
    bulk, bulk_e = summary.rho_nc(m, "bulk")
    bottom, bottom_e = summary.rho_nc(m, "bottom")
    c, f_dens, _ = summary.pdf(m.forces.f_bulk)
    f2 = np.sum(f_dens * c**2 * m.forces.f_bulk.widths)
    fmt = lambda v, e, k: " ".join(f"{a:.3f}({1000 * b:.0f})" for a, b in zip(v[:k], e[:k]))  # noqa: E731
    print(f"{name} ({len(info)} packings): median {np.median([s for s, _ in info]):.0f} steps, "
          f"{np.median([t for _, t in info]):.2f} s")
    print(f"    <nc+nb> {coord[0]:.4f} +- {coord_e[0]:.4f} | bulk rho0..4 {fmt(bulk, bulk_e, 5)} | "
          f"bottom rho0..3 {fmt(bottom, bottom_e, 4)} | bulk <f^2> {f2:.3f}   [errors in units of 1e-3]")
    if ref is not None:
        rows = compare_measurements(ref, m).itertuples()
        print("    vs reference: " + "; ".join(
            f"{r.quantity} chi2/dof = {r.value * r.dof:.1f}/{r.dof}" if r.statistic == "chi2/dof"
            else f"{r.quantity} z = {r.value:+.1f}" for r in rows), flush=True)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--ensemble", choices=sorted(ENSEMBLES), default="amorphous")
    ap.add_argument("--n", type=int, default=24)
    ap.add_argument("--first", type=int, default=0, help="the first realization's index (seeds: another set)")
    ap.add_argument("variants", nargs="*", default=["md", "fire"])
    args = ap.parse_args()
    if args.n < 1 or args.first < 0:
        ap.error("--n must be >= 1 and --first >= 0")
    geometry, config = ENSEMBLES[args.ensemble]
    variants = []  # every variant checked before the first packing
    for name, kw in map(parse_variant, args.variants):
        try:
            variants.append((name, PackingParams(**{**geometry, **kw})))  # the variant's keys win
        except ValueError as exc:
            raise SystemExit(f"compare_protocols: bad variant {name!r}: {exc}") from None
    t0 = time.perf_counter()
    ref = None
    for name, params in variants:
        m, info = measure(params, config, args.n, args.first)
        report(f"{args.ensemble} {name}", m, info, ref)
        ref = ref or m
    print(f"total {time.perf_counter() - t0:.0f} s for {args.n} packings per variant")


if __name__ == "__main__":
    main()
