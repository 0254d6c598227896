"""rule pack: one batch of realizations -> one granstat.packings file."""

from _common import rule_log

with rule_log(snakemake) as log:
    import os

    from granstat.engine import PackingParams
    from granstat.ensemble import pack_realizations, packing_maker
    from granstat.io import write_packings

    params = PackingParams(**snakemake.params.params)
    ensemble = snakemake.wildcards.ensemble
    job = os.environ.get("SLURM_JOB_ID", "local")
    print(f"job {job}: {ensemble} batch {snakemake.wildcards.batch}, realizations "
          f"{snakemake.params.indices[0]}..{snakemake.params.indices[-1]}", file=log, flush=True)
    engine = snakemake.params.engine
    packings = list(pack_realizations(params, ensemble, snakemake.params.indices, snakemake.params.base_seed,
                                      lambda line: print(line, file=log, flush=True), packing_maker(**engine),
                                      skip_failed=snakemake.params.skip_failed))
    write_packings(snakemake.output[0], packings,
                   {"ensemble": ensemble, "base_seed": snakemake.params.base_seed, **params.to_dict(),
                    **({} if engine["engine"] == "granstat" else engine)})
