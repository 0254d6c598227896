# Run the workflow on a SLURM cluster through snakemake-executor-plugin-slurm:
#   pip install -e .[slurm]
#   snakemake --profile profiles/slurm all
# Cheap figure/table rules run on the submitting host (they are marked `localrule: True`).
executor: slurm
jobs: 100
latency-wait: 60
rerun-incomplete: true
printshellcmds: true
default-resources:
  slurm_partition: "main"
  runtime: 30        # minutes
  mem_mb: 1000
  cpus_per_task: 1
set-resources:
  pack:
    runtime: 120
    mem_mb: 1000
  qmodel:
    runtime: 60
    mem_mb: 4000
    cpus_per_task: 2
  aggregate:
    mem_mb: 2000
set-threads:
  qmodel: 2
