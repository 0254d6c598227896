"""rule aggregate: merge the per-batch measurements of one ensemble (in batch order)."""

from _common import rule_log

with rule_log(snakemake) as log:
    from functools import reduce

    from granstat.measurement import EnsembleMeasurement

    parts = [EnsembleMeasurement.load(p) for p in snakemake.input]
    total = reduce(EnsembleMeasurement.merge, parts)
    total.save(snakemake.output[0], meta={"ensemble": snakemake.wildcards.ensemble, "batches": len(parts)})
    print(f"aggregated {total.realizations} realizations from {len(parts)} batches", file=log)
