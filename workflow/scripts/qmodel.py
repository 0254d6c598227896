"""rule qmodel: one q-model run -> per-layer results."""

from _common import rule_log

with rule_log(snakemake) as log:
    import numba

    from granstat.io import write_qmodel
    from granstat.qmodel import QModel

    numba.set_num_threads(min(snakemake.threads, numba.config.NUMBA_NUM_THREADS))
    spec = dict(snakemake.params.spec)
    run = {k: spec.pop(k) for k in ("layers", "size", "realizations")}
    model = QModel(**spec)
    res = model.run(run["layers"], run["size"], seed=snakemake.params.seed, realizations=run["realizations"])
    write_qmodel(snakemake.output[0], res)
    print(f"{snakemake.wildcards.run}: {model} {run}", file=log)
