# The paper's tables and the paper-vs-reproduction comparison.

TABLES = {
    "table1": ["results/tables/table1_rubber.csv", "results/tables/table1_rubber.tex",
               "results/tables/wall_force_validation.csv", "results/tables/wall_force_validation.md"],
    "table2": ["results/tables/table2_ncnb.csv", "results/tables/table2_ncnb.tex"],
    "comparison": ["results/tables/paper_comparison.csv", "results/tables/paper_comparison.md",
                   "results/tables/qmodel_relaxation.csv"],
    "analysis_tables": ["results/tables/nc_rule_sensitivity.csv", "results/tables/tail_rates.csv"],
    "depth_profiles": ["results/tables/depth_profiles.csv"],
}
DEPTH_FIGURE = figure_outputs("depth_profiles")
ALL_TABLES = [p for outs in TABLES.values() for p in outs]
QMODEL_FILES = {r: f"results/qmodel/{r}.h5" for r in QMODEL_RUNS}


rule table1:
    input:
        amorphous=MEAS["amorphous"],
    output:
        report(TABLES["table1"][0], caption="../report/table1.rst", category="Tables"),
        TABLES["table1"][1],
        TABLES["table1"][2],
        TABLES["table1"][3],
    params:
        table="table1",
        library=ANALYSIS_CODE,
    log:
        "results/logs/tables/table1.log",
    benchmark:
        "results/benchmarks/tables/table1.tsv",
    localrule: True
    priority: ANALYSIS_PRIORITY
    conda:
        CONDA_ENV
    script:
        "../scripts/tables.py"


rule table2:
    input:
        amorphous=MEAS["amorphous"],
    output:
        report(TABLES["table2"][0], caption="../report/table2.rst", category="Tables"),
        TABLES["table2"][1],
    params:
        table="table2",
        library=ANALYSIS_CODE,
    log:
        "results/logs/tables/table2.log",
    benchmark:
        "results/benchmarks/tables/table2.tsv",
    localrule: True
    priority: ANALYSIS_PRIORITY
    conda:
        CONDA_ENV
    script:
        "../scripts/tables.py"


rule comparison:
    input:
        amorphous=MEAS["amorphous"],
        crystalline=MEAS["crystalline"],
        amorphous_batches=batch_measurements(roles()["amorphous"]),
        crystalline_batches=batch_measurements(roles()["crystalline"]),
        paper_values="config/paper_values.yaml",
        **QMODEL_FILES,
    output:
        report(TABLES["comparison"][0], caption="../report/comparison.rst", category="Tables"),
        TABLES["comparison"][1],
        report(TABLES["comparison"][2], caption="../report/qmodel_relaxation.rst", category="Tables"),
    params:
        table="comparison",
        library=ANALYSIS_CODE,
    log:
        "results/logs/tables/comparison.log",
    benchmark:
        "results/benchmarks/tables/comparison.tsv",
    localrule: True
    priority: ANALYSIS_PRIORITY
    conda:
        CONDA_ENV
    script:
        "../scripts/tables.py"


rule analysis_tables:
    input:
        amorphous=MEAS["amorphous"],
        crystalline=MEAS["crystalline"],
    output:
        report(TABLES["analysis_tables"][0], caption="../report/nc_rule_sensitivity.rst", category="Tables"),
        report(TABLES["analysis_tables"][1], caption="../report/tail_rates.rst", category="Tables"),
    params:
        table="analysis_tables",
        library=ANALYSIS_CODE,
    log:
        "results/logs/tables/analysis_tables.log",
    benchmark:
        "results/benchmarks/tables/analysis_tables.tsv",
    localrule: True
    priority: ANALYSIS_PRIORITY
    conda:
        CONDA_ENV
    script:
        "../scripts/tables.py"


rule depth_profiles:
    """rho_{n_c}(h) and <n_c + n_b>(h) of the paper's two ensembles (table and figure)."""
    input:
        **MEAS,
    output:
        report(TABLES["depth_profiles"][0], caption="../report/depth_profiles.rst", category="Tables"),
        DEPTH_FIGURE,
    params:
        table="depth_profiles",
        library=ANALYSIS_CODE,
    log:
        "results/logs/tables/depth_profiles.log",
    benchmark:
        "results/benchmarks/tables/depth_profiles.tsv",
    localrule: True
    priority: ANALYSIS_PRIORITY
    conda:
        CONDA_ENV
    script:
        "../scripts/tables.py"


SENSITIVITY = ["results/tables/sensitivity.csv", "results/tables/sensitivity.md"]
SENSITIVITY_FIGURE = figure_outputs("sensitivity")


rule sensitivity:
    """The open definitions (intralayer rule, slice rescaling, top surface) and the paper numbers they move."""
    input:
        **MEAS,
        paper_values="config/paper_values.yaml",
    output:
        report(SENSITIVITY[0], caption="../report/sensitivity.rst", category="Tables"),
        SENSITIVITY[1],
        SENSITIVITY_FIGURE,
    params:
        table="sensitivity",
        library=ANALYSIS_CODE,
    log:
        "results/logs/tables/sensitivity.log",
    benchmark:
        "results/benchmarks/tables/sensitivity.tsv",
    localrule: True
    priority: ANALYSIS_PRIORITY
    conda:
        CONDA_ENV
    script:
        "../scripts/tables.py"


HARD = ["results/tables/hard_particles.csv", "results/tables/hard_particles.md"]


if "hard_particles" in config:

    rule hard_particles:
        """Sec. II-A: the paper's softness against harder particles (config key `hard_particles`)."""
        input:
            **MEAS,
            amorphous_hard=lambda w: measurement(config["hard_particles"]["amorphous"]),
            crystalline_hard=lambda w: measurement(config["hard_particles"]["crystalline"]),
            paper_values="config/paper_values.yaml",
            **QMODEL_FILES,
        output:
            report(HARD[0], caption="../report/hard_particles.rst", category="Tables"),
            HARD[1],
            figure_outputs("hard_particles"),
        params:
            table="hard_particles",
            library=ANALYSIS_CODE,
        log:
            "results/logs/tables/hard_particles.log",
        benchmark:
            "results/benchmarks/tables/hard_particles.tsv",
        localrule: True
        priority: ANALYSIS_PRIORITY
        conda:
            CONDA_ENV
        script:
            "../scripts/tables.py"


CROSSCHECK = ["results/tables/crosscheck.csv", "results/tables/crosscheck.md"]


if "crosscheck" in config:

    rule crosscheck:
        """The same physics through granstat's engine and LAMMPS (config key `crosscheck`)."""
        input:
            granstat=lambda w: measurement(config["crosscheck"]["granstat"]),
            lammps=lambda w: measurement(config["crosscheck"]["lammps"]),
            granstat_times=lambda w: pack_benchmarks(config["crosscheck"]["granstat"]),
            lammps_times=lambda w: pack_benchmarks(config["crosscheck"]["lammps"]),
            granstat_packings=lambda w: [packing_file(config["crosscheck"]["granstat"], b)
                                         for b in batch_ids(config["crosscheck"]["granstat"])],
            lammps_packings=lambda w: [packing_file(config["crosscheck"]["lammps"], b)
                                       for b in batch_ids(config["crosscheck"]["lammps"])],
        output:
            report(CROSSCHECK[0], caption="../report/crosscheck.rst", category="Tables"),
            CROSSCHECK[1],
        params:
            table="crosscheck",
            library=ANALYSIS_CODE,
        log:
            "results/logs/tables/crosscheck.log",
        benchmark:
            "results/benchmarks/tables/crosscheck.tsv",
        localrule: True
        priority: ANALYSIS_PRIORITY
        conda:
            CONDA_ENV
        script:
            "../scripts/tables.py"
