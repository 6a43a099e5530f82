# The documentation site: `pip install -e ".[docs]"`, then `mkdocs serve` (local preview) or
# `mkdocs build --strict` (what tests/test_docs.py runs: a broken link, a missing page or a
# failed API import fails it). Source in docs/; the CLI reference and the tasks' manual are
# generated at build time by the hooks below, from the argparse parser and the tasks'
# docstrings; results.py renders the pages' measured numbers from the committed result
# files (docs/results/, rigs/, the fits' states and screens, gzipped or not).
site_name: onewheel-mj
site_description: A MuJoCo model of a pneumatic active-suspension quarter-car rig
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  hooks/

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - search.highlight
    - content.code.copy

hooks:
  - docs/hooks/cli_reference.py
  - docs/hooks/tasks_manual.py
  - docs/hooks/results.py

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: ["."]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            members_order: source
            heading_level: 2

validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    unrecognized_links: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - "Tutorial: your first controller study": tutorial.md
  - The rig model:
      - In brief: rig.md
      - The model document: model.md
  - Command line:
      - Running: cli.md
      - CLI reference: cli-reference.md
  - Extending: extending.md
  - Reproducing the paper: reproducing.md
  - Ride comfort and road holding: comfort.md
  - Fit, tune and Monte Carlo:
      - fitting.md
      - The December 2026 fit: fit-2026-12.md
      - "The December 2026 fit, round two: 1,000 candidates": fit-2026-12-round2.md
      - "The December 2026 fit, round three: fixed sigmas, 5 ms": fit-2026-12-round3.md
      - "The December 2026 fit, round five: the cells no model reaches": fit-2026-12-round5.md
  - Contact and Coulomb effects: contact.md
  - dm-control tasks and Gymnasium: tasks.md
  - Tasks manual: tasks-manual.md
  - Rerun: rerun.md
  - Verification: verification.md
  - Performance: performance.md
  - Reliability and known limits: reliability.md
  - API reference: api.md
  - Changelog: changelog.md
