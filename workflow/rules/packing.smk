# Ensemble generation (Sec. II-A): one job per batch of realizations.


rule warm_numba:
    """Compile every numba kernel once into the cache before parallel jobs start
    (concurrent first compilations race on the cache files).  Reruns when the library
    changes; its consumers take the flag as ancient() so that alone reruns nothing."""
    input:
        LIBRARY_SOURCES,
    output:
        touch("results/.numba_warm"),
    log:
        "results/logs/warm_numba.log",
    conda:
        CONDA_ENV
    script:
        "../scripts/warm_numba.py"


rule pack:
    input:
        ancient(rules.warm_numba.output[0]),
    output:
        "results/packings/{ensemble}/batch{batch}.h5",
    params:
        params=lambda w: packing_params(w.ensemble),
        indices=lambda w: batch_indices(w.ensemble, w.batch),
        base_seed=config["base_seed"],
    log:
        "results/logs/pack/{ensemble}/batch{batch}.log",
    threads: 1
    resources:
        runtime=lambda w: 10 + 2 * config["batch_size"],
        mem_mb=1000,
    conda:
        CONDA_ENV
    script:
        "../scripts/pack.py"
