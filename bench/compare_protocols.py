"""Do the `md` and `fire` protocols give the same packings statistically?

Generates N packings of the paper system (1180 particles, radii 0.4-0.6) with
each protocol (and FIRE with several hand-over thresholds `settle_ke`) and
prints, per protocol, the contact statistics with their standard errors:
coordination <n_c + n_b> (bulk), fractions rho_{n_c} (bulk, 0..4 contacts from
above), bottom rho_{n_c}, bulk <f^2>, and a chi-square comparison of bulk P(f)
against the md histogram.  Usage: python bench/compare_protocols.py [N] [settle_ke ...]
"""

import sys
import time

import numpy as np

from granstat.analysis import EnsembleMeasurement
from granstat.engine import PackingError, PackingParams
from granstat.ensemble import pack_realizations


def measure(params: PackingParams, n: int) -> tuple[EnsembleMeasurement, list]:
    m = EnsembleMeasurement()
    info = []
    for index in range(n):
        t0 = time.perf_counter()
        try:
            _, pk = next(pack_realizations(params, "protocol-comparison", [index]))
        except PackingError as exc:
            print(f"  FAILED: {exc}", flush=True)
            continue
        m.compute([(index, pk)])
        info.append((pk.attrs["steps"], time.perf_counter() - t0))
    return m, info


def summary(name: str, m: EnsembleMeasurement, info: list, ref=None) -> None:
    d = m.data
    coord, coord_e = d["coordination_bulk"].mean()
    wb = d["w_bulk"]
    frac = wb.total() / wb.total().sum()
    bt = d["w_bottom"]
    fb = bt.total() / bt.total().sum()
    # realization scatter of rho: the rule-variant histogram, variant 'none' (index 0), bulk
    _, err = d["rho_bulk_rules"].density()
    f_dens, f_err = d["f_bulk"].density()
    c = d["f_bulk"].centers
    f2 = np.sum(f_dens * c**2 * d["f_bulk"].widths)
    steps = np.median([s for s, _ in info])
    wall = np.median([t for _, t in info])
    print(f"{name:>18} ({len(info)} packings): median {steps:8.0f} steps {wall:6.2f} s | <nc+nb> {coord[0]:.3f}+-{coord_e[0]:.3f} | "
          f"bulk rho0..4 {np.round(frac[:5], 3)} +-{np.round(err[0][:5], 3)} | bottom rho0..3 {np.round(fb[:4], 3)} | "
          f"<f^2> {f2:.3f}", end="")
    if ref is not None:
        rd, re = ref
        sel = (rd > 0) & (c < 4)
        chi2 = np.sum((f_dens[sel] - rd[sel]) ** 2 / (f_err[sel] ** 2 + re[sel] ** 2))
        print(f" | P(f) vs md: chi2/dof = {chi2:.1f}/{sel.sum()}", end="")
    print(flush=True)


def main() -> None:
    n = int(sys.argv[1]) if len(sys.argv) > 1 else 24
    settles = [float(x) for x in sys.argv[2:]] or [1e-2, 1e-4]
    t0 = time.perf_counter()
    m_md, info = measure(PackingParams(protocol="md"), n)
    summary("md", m_md, info)
    ref = m_md.data["f_bulk"].density()
    for s in settles:
        m, info = measure(PackingParams(protocol="fire", settle_ke=s), n)
        summary(f"fire settle={s:g}", m, info, ref)
    print(f"total {time.perf_counter() - t0:.0f} s for {n} packings per protocol")


if __name__ == "__main__":
    main()
