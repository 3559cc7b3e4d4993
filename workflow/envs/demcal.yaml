# The software every rule uses: the demcal package of this repository and its dependencies
# (pyproject.toml). Used only with `snakemake --sw-deployment-method conda`; the README's
# set-up installs the same into a virtual environment instead.
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - pip:
      - --extra-index-url https://download.pytorch.org/whl/cpu
      - -e ../..
