"""Compile (and cache) every numba kernel once, before parallel jobs use them."""

from _common import rule_log

with rule_log(snakemake) as log:
    from granstat.engine import PackingParams, make_packing
    from granstat.qmodel import QModel

    make_packing(PackingParams(n=20, width=5.0), seed=0)
    for lattice in ("2d", "2d3", "3d"):
        QModel(lattice=lattice, p=0.0 if lattice == "2d" else 0.3).run(3, 8, seed=0)
    print("numba kernels compiled and cached", file=log)
