"""rule measure: one packing file -> one mergeable measurement file."""

from _common import rule_log

with rule_log(snakemake) as log:
    from granstat.analysis import AnalysisConfig
    from granstat.measurement import EnsembleMeasurement
    from granstat.io import file_parameters, read_packings

    path = snakemake.input[0]
    meta = file_parameters(path)
    m = EnsembleMeasurement(AnalysisConfig.from_dict(snakemake.params.analysis)).accumulate(read_packings(path), source=path)
    m.save(snakemake.output[0], meta={"packings": path, "ensemble": meta.get("ensemble")})
    print(f"measured {m.realizations} packings from {path}", file=log)
