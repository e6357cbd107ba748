# The documentation site: `mkdocs build --strict` (pip install -e '.[docs]'), or
# `mkdocs serve` to read it locally. tests/test_docs.py runs the strict build.
site_name: slipmj
site_description: Slip-suppression grip control in an exact 1-D Coulomb model and in MuJoCo
docs_dir: docs
site_dir: site
strict: true
theme:
  name: mkdocs  # MkDocs' own theme: enough for these pages, no extra package
# gen_reference.py makes reference.md from the schema, shows the gripper's README and the
# changelog as pages, and puts pages the nav does not list under "More".
hooks:
  - docs/gen_reference.py
exclude_docs: |
  *.py
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - fenced_code
# A new page: add it here where it belongs (one line); until then it appears under "More".
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - User guide: guide.md
  - Reading the figures: reading-figures.md
  - Experiment files: experiments.md
  - Experiment-file reference: reference.md
  - Beyond the paper: beyond.md
  - Bring your own gripper: scenes.md
  - Bring a Menagerie gripper: menagerie.md
  - Robust gains: robust.md
  - Robust runs, speed and resume: robust-speed.md
  - Pareto search: search.md
  - The models: models.md
  - The MuJoCo gripper: gripper.md
  - The piecewise-exact solver: piecewise-exact.md
  - How far the models agree: agreement.md
  - The realism ladder: ladder.md
  - The ladder's mechanisms: ladder-physics.md
  - The paper's claims: paper.md
  - When things go wrong: errors.md
  - Speed: speed.md
  - Code layout and tooling: layout.md
  - Core API: core-api.md
  - Changelog: changelog.md
