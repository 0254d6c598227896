# Every figure of the paper as a named rule: `snakemake --cores 2 figNN`.

# the ensembles that play the paper's roles (config key `paper`, default: the ensembles of those names)
MEAS = {role: measurement(name) for role, name in roles().items()}
EXAMPLE = {role: example_packing(name) for role, name in roles().items()}


FIGURES = {
    "fig01": ("fig01_packing", {"packing": EXAMPLE["amorphous"]}),
    "fig02": ("fig02_pf_bulk_bottom", {"amorphous": MEAS["amorphous"], "packing": EXAMPLE["amorphous"]}),
    "fig03": ("fig03_f_phi_scatter", {"amorphous": MEAS["amorphous"]}),
    "fig04": ("fig04_pfz", {"amorphous": MEAS["amorphous"]}),
    "fig05": ("fig05_pw_decomposition", {"amorphous": MEAS["amorphous"]}),
    "fig06": ("fig06_p1_p2", {"amorphous": MEAS["amorphous"]}),
    "fig07": ("fig07_crystal", {"crystalline": MEAS["crystalline"], "amorphous": MEAS["amorphous"],
                                "packing": EXAMPLE["crystalline"]}),
    "fig08": ("fig08_sorted_angles", {"amorphous": MEAS["amorphous"]}),
    "fig09": ("fig09_pncnb", {"amorphous": MEAS["amorphous"]}),
    "fig10": ("fig10_qmodel_connectivity", {"fig10": "results/qmodel/fig10.h5"}),
    "fig11": ("fig11_second_moments", {"amorphous": MEAS["amorphous"]}),
    "fig12": ("fig12_qmodel_relaxation", {r: f"results/qmodel/{r}.h5" for r in FIG12_RUNS}),
}
ALL_FIGURES = [p for name, _ in FIGURES.values() for p in figure_outputs(name)]


for _rule, (_name, _inputs) in FIGURES.items():

    rule:
        name:
            _rule
        input:
            **_inputs,
        output:
            [report(p, caption=f"../report/{_rule}.rst", category="Figures") for p in figure_outputs(_name)],
        params:
            figure=_rule,
            library=ANALYSIS_CODE,
            scatter_size=config["figures"]["scatter_size"],
            example_realization=config["figures"]["example_realization"],
        log:
            f"results/logs/figures/{_rule}.log",
        benchmark:
            f"results/benchmarks/figures/{_rule}.tsv",
        localrule: True
        priority: ANALYSIS_PRIORITY
        conda:
            CONDA_ENV
        script:
            "../scripts/figure.py"
