# Software of every rule, for `snakemake --use-conda` (the default runs in the active .venv).
# The package itself is installed from this repository by pip.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
