# Software of every rule, for `snakemake --use-conda`: the project itself,
# installed with its pinned lower bounds (pyproject.toml).
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - -e ../..
