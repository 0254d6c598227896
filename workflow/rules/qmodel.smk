# q-model (Secs. VI-VII), independent of the packings.


def qmodel_params(run):
    """fig10 as configured; figNN_inj / figNN_noinj: the figNN sweep with / without injection."""
    if run == "fig10":
        return dict(config["qmodel"]["fig10"])
    base, variant = run.rsplit("_", 1)
    return {**config["qmodel"][base], "injection": variant == "inj"}


rule qmodel:
    input:
        rules.warm_numba.output,
    output:
        "results/qmodel/{run}.h5",
    params:
        spec=lambda w: qmodel_params(w.run),
        seed=config["qmodel"]["seed"],
    log:
        "results/logs/qmodel/{run}.log",
    threads: 2
    resources:
        runtime=30,
        mem_mb=4000,
    script:
        "../scripts/qmodel.py"
