# granstat: reproduce every figure and table of Snoeijer et al., PRE 70, 011301 (2004).
#   snakemake --cores 2 all                       the paper (config/config.yaml)
#   snakemake --cores 2 fig05                     one figure and only what it needs
#   snakemake --cores 2 all --configfile config/ci.yaml   the small CI configuration
from snakemake.utils import min_version

min_version("9.0")


configfile: "config/config.yaml"


include: "workflow/rules/common.smk"


wildcard_constraints:
    ensemble="|".join(ENSEMBLES),
    batch=r"\d{4}",
    run="|".join(QMODEL_RUNS),


include: "workflow/rules/packing.smk"
include: "workflow/rules/measure.smk"
include: "workflow/rules/qmodel.smk"
include: "workflow/rules/figures.smk"
include: "workflow/rules/tables.smk"


onstart:
    # compile the numba kernels once, before parallel jobs (on a cluster: on the submit host)
    # would race to compile them into the shared cache
    granstat.warm_up()


rule all:
    default_target: True
    input:
        ALL_FIGURES,
        ALL_TABLES,
        DEPTH_FIGURE,
        SENSITIVITY,
        SENSITIVITY_FIGURE,
