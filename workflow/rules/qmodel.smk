# q-model (Secs. VI-VII), independent of the packings.


rule qmodel:
    output:
        "results/qmodel/{run}.h5",
    params:
        spec=lambda w: qmodel_params(w.run),
        seed=config["qmodel"]["seed"],
    log:
        "results/logs/qmodel/{run}.log",
    benchmark:
        "results/benchmarks/qmodel/{run}.tsv",
    threads: 2
    priority: QMODEL_PRIORITY
    resources:
        runtime=30,
        mem_mb=4000,
    conda:
        CONDA_ENV
    script:
        "../scripts/qmodel.py"
