# Ensemble generation (Sec. II-A): one job per batch of realizations.


rule pack:
    output:
        "results/packings/{ensemble}/batch{batch}.h5",
    params:
        params=lambda w: packing_params(w.ensemble),
        engine=lambda w: engine_options(w.ensemble),
        skip_failed=lambda w: config["ensembles"][w.ensemble].get("skip_failed", False),
        indices=lambda w: batch_indices(w.ensemble, w.batch),
        base_seed=config["base_seed"],
    log:
        "results/logs/pack/{ensemble}/batch{batch}.log",
    benchmark:
        "results/benchmarks/pack/{ensemble}/batch{batch}.tsv"
    threads: 1
    priority: lambda w: pack_priority(w.ensemble)
    resources:
        runtime=lambda w: 10 + 2 * config["batch_size"],
        mem_mb=1000,
    conda:
        CONDA_ENV
    script:
        "../scripts/pack.py"
