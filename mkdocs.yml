site_name: ARE toolkit
site_description: Evolve manufacturable voxel robots with homeokinesis (MEHK), simulate them in MuJoCo and export them for printing.
docs_dir: docs
site_dir: site
strict: true
validation:
  nav:
    omitted_files: warn
    not_found: warn
  links:
    not_found: warn
    absolute_links: warn
    unrecognized_links: warn
    anchors: warn
theme:
  name: readthedocs
  navigation_depth: 3
exclude_docs: |
  scripts/
  hooks.py
hooks:
  - docs/hooks.py
markdown_extensions:
  - toc:
      permalink: true
  - admonition
  - tables
  - fenced_code
plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_submodules: false
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            heading_level: 2
nav:
  - Home: index.md
  - User guide:
      - Overview: guide/index.md
      - Genome: guide/genome.md
      - Repress rules: guide/repress.md
      - Design: guide/design.md
      - Robot model: guide/robot-model.md
      - Exports: guide/exports.md
      - Tasks: guide/tasks.md
      - Controllers: guide/controllers.md
      - Evolution: guide/evolution.md
      - Runs, selection, training: guide/runs.md
      - Reading a run: guide/reading-runs.md
  - Method:
      - Overview: method/index.md
      - Design space: method/design-space.md
      - Components: method/components.md
      - Fabrication: method/fabrication.md
      - Simulation: method/simulation.md
      - Homeokinesis: method/homeokinesis.md
      - Evolution: method/evolution.md
      - Selection, training, analysis: method/downstream.md
  - How-to (examples): guide/howto.md
  - Command line: cli.md
  - Trust and safety: trust.md
  - MEHK against MEFC: campaign.md
  - "The confirmation: protocol": confirmation.md
  - "The confirmation: reading": confirmation/reading.md
  - Homeokinesis experiments: homeokinesis.md
  - Performance: performance.md
  - Architecture: architecture.md
  - API reference:
      - Overview: api/index.md
      - are_design: api/are_design.md
      - are_sim: api/are_sim.md
      - exports: api/exports.md
      - "are_evo: evolution": api/are_evo.md
      - "are_evo: selection, training": api/are_evo_downstream.md
      - "are_evo: reports": api/are_evo_report.md
  - Decisions:
      - Design pipeline: design.md
      - Fabrication: fabrication.md
      - Simulation: simulation.md
      - Arenas and tasks: arenas.md
      - Selection, training, reports: downstream.md
      - Reinforcement learning: rl.md
