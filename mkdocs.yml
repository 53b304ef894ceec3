site_name: ptinto-opt
site_description: A constrained-optimisation gait planner for the PTinto hexapod
docs_dir: docs
exclude_docs: |
  hooks/
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
markdown_extensions:
  - tables
  - admonition
  - toc:
      permalink: true
  - pymdownx.superfences
hooks:
  - docs/hooks/cli_reference.py
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            docstring_options:
              warn_missing_types: false
            show_root_heading: true
            show_root_full_path: true
            show_source: false
            members_order: source
            extensions:
              - docs/hooks/lazy_names.py:LazyNames
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - User guide:
      - Command line: usage.md
      - Terrains: terrains.md
      - Survey terrain: survey.md
      - Navigation: navigation.md
      - Routes: routes.md
      - Movement lists: movement-lists.md
      - Sweeps: sweeps.md
      - Statics: statics.md
      - Pictures (view, animate): views.md
      - 3-D replay (show): show.md
      - Open a plan in Foxglove: foxglove.md
      - Units and conventions: conventions.md
      - Results: results.md
      - Reliability: reliability.md
  - Design:
      - Architecture: architecture.md
      - The optimiser: optimiser.md
      - Passability: passability.md
      - Speed: speed.md
  - Reference:
      - CLI reference: cli.md
      - Python API: api.md
