"""The figure rules: load the inputs, call granstat.plots.<figure>, save every format."""

from _common import rule_log

with rule_log(snakemake) as log:
    from granstat import plots
    from granstat.measurement import EnsembleMeasurement
    from granstat.io import read_packings, read_qmodel

    inp = snakemake.input
    name = snakemake.params.figure

    def measurement(key):
        return EnsembleMeasurement.load(inp[key])

    def packing():
        want = snakemake.params.example_realization
        for index, pk in read_packings(inp["packing"]):
            if index == want:
                return pk
        raise ValueError(f"{inp['packing']}: realization {want} (figures.example_realization) not found")

    if name == "fig01":
        fig = plots.fig01(packing())
    elif name == "fig02":
        fig = plots.fig02(measurement("amorphous"), packing())
    elif name == "fig03":
        fig = plots.fig03(measurement("amorphous"), snakemake.params.scatter_size)
    elif name == "fig07":
        fig = plots.fig07(measurement("crystalline"), measurement("amorphous"), packing())
    elif name == "fig10":
        fig = plots.fig10(read_qmodel(inp["fig10"]))
    elif name == "fig12":
        from granstat.reproduction import FIG12_RUNS

        fig = plots.fig12(*(read_qmodel(inp[k]) for k in FIG12_RUNS))
    else:
        fig = getattr(plots, name)(measurement("amorphous"))
    plots.save(fig, snakemake.output)
    print(f"{name}: wrote {', '.join(snakemake.output)}", file=log)
