"""Is the preparation converged?  The contact statistics of two workflow runs of the same
ensembles (same seeds), e.g. the paper's gas against a more dilute one.

For every ensemble measured in both runs (results/measure/<ensemble>.h5) prints rho_{n_c} in the
bulk, at the bottom and in the deep region (n_c = 0..3), the bulk <n_c + n_b>, and the
difference of each in combined standard errors, z = (b - a) / sqrt(err_a^2 + err_b^2); and the
chi^2/dof of the main distributions (granstat.reproduction.compare_measurements).

Usage: python bench/preparation.py RESULTS_A RESULTS_B
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from granstat import summary
from granstat.measurement import EnsembleMeasurement
from granstat.reproduction import compare_measurements


def readings(m: EnsembleMeasurement) -> dict[str, tuple[float, float]]:
    out = {}
    for region in ("bulk", "bottom"):
        rho, err = summary.rho_nc(m, region)
        out.update({f"{region} rho_{k}": (float(rho[k]), float(err[k])) for k in range(4)})
    rho, err = summary.rho_deep(m)
    out.update({f"deep rho_{k}": (float(rho[k]), float(err[k])) for k in range(4)})
    c = summary.coordination(m)
    out["bulk <n_c + n_b>"] = (c.value, c.err)
    return out


def main() -> None:
    if len(sys.argv) != 3:
        raise SystemExit(__doc__.strip().splitlines()[-1])
    a_dir, b_dir = (Path(p) / "measure" for p in sys.argv[1:])
    for path in sorted(a_dir.glob("*.h5")):
        other = b_dir / path.name
        if not other.is_file():
            continue
        a, b = EnsembleMeasurement.load(path), EnsembleMeasurement.load(other)
        print(f"{path.stem}: {a.realizations} against {b.realizations} packings")
        ra, rb = readings(a), readings(b)
        worst = 0.0
        for key, (va, ea) in ra.items():
            vb, eb = rb[key]
            err = np.hypot(ea, eb)
            z = (vb - va) / err if err > 0 else (0.0 if vb == va else np.inf)
            worst = max(worst, abs(z))
            print(f"    {key:>18}: {va:.4f} +- {ea:.4f} -> {vb:.4f} +- {eb:.4f}   z = {z:+.1f}")
        print(f"    largest |z| = {worst:.1f}")
        print("    " + "; ".join(f"{r.quantity} chi2/dof = {r.value:.2f}" + (f" ({r.dof} bins)" if r.dof > 1 else "")
                                 for r in compare_measurements(a, b).itertuples()))


if __name__ == "__main__":
    main()
