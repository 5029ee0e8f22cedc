# The documentation site: `make docs` builds it into site/ (MkDocs, the Material theme, the API
# reference from the docstrings by mkdocstrings). It works from disk with no network: no web
# fonts, search through Material's offline plugin, equations rendered to MathML at build time.
site_name: RL Control Lab
site_description: >-
  The chapter "Reinforcement Learning for Planning and Control" (Dean, Basye, Shewchuk) as a
  MuJoCo and dm_control lab: SVI, CMACs, SVIC, ASE/ACE and the model-using controller.
docs_dir: docs
site_dir: site
use_directory_urls: false
strict: true
exclude_docs: |
  tune/
validation:
  nav:
    omitted_files: info
    not_found: warn
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn

theme:
  name: material
  font: false
  features:
    - navigation.sections
    - navigation.indexes
    - content.code.copy
    - search.highlight

plugins:
  - search
  - offline
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false
              warn_unknown_params: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: false
            heading_level: 2

hooks:
  - scripts/mkdocs_hooks.py

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.arithmatex:
      generic: true
  - pymdownx.highlight
  - pymdownx.superfences

nav:
  - Home: index.md
  - Guides:
      - guides/getting-started.md
      - guides/tasks.md
      - guides/planners-and-svi.md
      - guides/cmac.md
      - guides/svic.md
      - guides/ase-ace.md
      - guides/model-control.md
      - guides/training.md
      - guides/presets-and-tuning.md
      - guides/sweeps.md
      - guides/rendering.md
      - guides/experiments.md
      - guides/benchmark.md
      - guides/extending.md
  - Results:
      - results/index.md
      - results/presets.md
      - results/studies.md
      - results/reproduction.md
      - results/baselines.md
      - results/notes.md
  - API reference:
      - api/index.md
      - api/tasks.md
      - api/tabular.md
      - api/true-model.md
      - api/cmac.md
      - api/svic.md
      - api/ase-ace.md
      - api/model-control.md
      - api/baselines.md
      - api/runners.md
      - api/tune.md
      - api/experiments.md
      - api/common.md
  - Release notes: release-notes.md

extra:
  # The offline plugin would load this shim from unpkg.com; the site carries its own copy.
  polyfills:
    - assets/javascripts/iframe-worker.js
