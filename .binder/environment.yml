# Binder / repo2docker environment for fogbook: ../environment.yml without `-e .` (repo2docker installs this
# file before it copies the repository, so a local install fails here; .binder/postBuild installs fogbook).
# Keep the two in step: tests/test_hubs.py checks it.
# filterpy 2.0.0 and the test-only packages below come from PyPI (pip inside conda); the rest from conda-forge.
# It holds the core packages, the `notebooks`, `test` and `course` extras (see pyproject.toml).
name: fogbook
channels:
  - conda-forge
dependencies:
  - python=3.11
  - pip
  - numpy>=2.0
  - scipy>=1.13
  - matplotlib>=3.8.4
  - control>=0.10.1,<0.11
  - anyascii>=0.3
  # the `notebooks` extra
  - ipywidgets>=8.0
  - jupyterlab>=4.0
  - nbclient>=0.9
  - nbformat>=5.9
  - nbconvert>=7.1
  - ipykernel>=6.25
  - jupyter-server-mathjax>=0.2.6
  - mistune>=2.0.3
  - sphinx>=7.2.5
  - numpydoc>=1.6
  # the `test` extra
  - pytest>=8.0
  - pytest-xdist>=3.5
  - statsmodels>=0.14
  - h5py>=3.0
  - jsonschema>=4.0
  - pyyaml>=6.0
  - setuptools>=77
  # the `course` extra (lecturers: fogbook course release through nbgrader, autograding a course)
  - nbgrader>=0.9
  - pip:
      - filterpy==2.0.0
      - nbval>=0.11
      - allantools>=2019.9
      - rosbags>=0.10
      - build>=1.0
