# Used automatically by `snakemake` run from the repository root.
cores: 2
rerun-incomplete: true
printshellcmds: true
show-failed-logs: true
default-resources:
  mem_mb: 1000
  runtime: 30
