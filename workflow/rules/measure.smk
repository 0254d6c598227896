# Analysis (Secs. II-V): per-batch mergeable measurements, then one aggregate per ensemble.


rule measure:
    input:
        lambda w: packing_file(w.ensemble, w.batch),
    output:
        "results/measure/{ensemble}/batch{batch}.h5",
    params:
        analysis=lambda w: analysis_config(w.ensemble),
        library=ANALYSIS_CODE,
    log:
        "results/logs/measure/{ensemble}/batch{batch}.log",
    benchmark:
        "results/benchmarks/measure/{ensemble}/batch{batch}.tsv",
    priority: ANALYSIS_PRIORITY
    resources:
        runtime=10,
        mem_mb=1000,
    conda:
        CONDA_ENV
    script:
        "../scripts/measure.py"


rule aggregate:
    input:
        lambda w: batch_measurements(w.ensemble),
    output:
        "results/measure/{ensemble}.h5",
    log:
        "results/logs/aggregate/{ensemble}.log",
    benchmark:
        "results/benchmarks/aggregate/{ensemble}.tsv",
    priority: ANALYSIS_PRIORITY
    resources:
        runtime=10,
        mem_mb=2000,
    conda:
        CONDA_ENV
    script:
        "../scripts/aggregate.py"
