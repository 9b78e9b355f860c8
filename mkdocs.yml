site_name: fosmc
site_description: >-
  Fractional-order, fixed-time, adaptive sliding-mode control of robot manipulators:
  a reproduction of Ahmed, Azar & Tounsi (Entropy 2022), and its building blocks.
docs_dir: docs
site_dir: site
exclude_docs: |
  /_griffe/

theme:
  name: material
  font: false # no web fonts: the site builds and reads offline
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - toc.follow
    - search.highlight
    - content.code.copy
  palette:
    - scheme: default
      primary: indigo
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      primary: indigo
      toggle:
        icon: material/brightness-4
        name: Light mode

# Every broken link, anchor or page left out of the navigation is a warning,
# and `mkdocs build --strict` (CI) fails on warnings.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - tables
  - footnotes
  - toc:
      permalink: true
  - pymdownx.details
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences
  - pymdownx.snippets:
      base_path: ["."]
      check_paths: true # a missing tutorial script or output fails the build

plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            extensions:
              - docs/_griffe/roles.py:SphinxRoles
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            merge_init_into_class: true
            members_order: source
            heading_level: 2
            filters: ["!^_"]
            show_if_no_docstring: false

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - The paper in fosmc: paper.md
  - Findings:
      - The paper's claims: findings.md
      - On a real PUMA 560: realism.md
      - What to deploy on a real PUMA 560: deploy.md
  - Tutorials:
      - tutorials/index.md
      - Simulate one controller: tutorials/simulate.md
      - Compare controllers: tutorials/compare.md
      - Bring your own URDF robot: tutorials/urdf.md
      - Write your own controller: tutorials/controller.md
      - Monte Carlo, locally and on Dask: tutorials/monte-carlo.md
      - Tuning: tutorials/tuning.md
      - Write a study of your own: tutorials/study.md
      - Tune on your own robot's real drive: tutorials/real-drive.md
  - User guide:
      - Controllers and the closed loop: controllers.md
      - Robot models: robots.md
      - The fractional operators: fractional.md
      - Sweeps, Monte Carlo and tuning: sweeps.md
      - The controller in your own loop: runtime.md
      - Speed and the loop cache: speed.md
      - MuJoCo: mujoco.md
      - On ROS 2: ros2.md
  - Architecture: architecture.md
  - API reference:
      - api/index.md
      - The package: api/fosmc.md
      - fosmc.fractional: api/fractional.md
      - fosmc.robots: api/robots.md
      - fosmc.control: api/control.md
      - fosmc.sim: api/sim.md
      - fosmc.scenarios: api/scenarios.md
      - fosmc.metrics: api/metrics.md
      - Theory and the ideal sliding motion: api/theory.md
      - fosmc.plots: api/plots.md
      - fosmc.experiments: api/experiments.md
      - The study runner: api/runs.md
      - Sweeps, Monte Carlo and tuning: api/sweeps.md
      - The paper's claims: api/paper.md
      - The fair search: api/fair.md
      - fosmc.experiments.reproduce: api/reproduce.md
      - fosmc.experiments.realism: api/realism.md
      - fosmc.experiments.drive: api/drive.md
      - fosmc.cli: api/cli.md
      - fosmc.mujoco: api/mujoco.md
      - fosmc.ros2: api/ros2.md
