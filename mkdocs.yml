# The documentation site: `mkdocs build --strict` (the `docs` extra; .ci/run builds it) writes site/.
site_name: warp-acoustics
site_description: Linear acoustics with Smoothed Particle Hydrodynamics on NVIDIA Warp kernels
docs_dir: docs
site_dir: site
# docs/data/ holds the data behind the pages (JSON, CSV, notes on GPU runs): linked from the pages, not in the nav
not_in_nav: |
  /data/**
theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
nav:
  - Home: index.md
  - Start:
      - The paper's scenes: scenes.md
      - Gallery: gallery.md
      - How do I…: howto.md
      - Scene files and the command line: command_line.md
      - Use from Python: python.md
  - Measurements:
      - In short: overview.md
      - Accuracy: accuracy.md
      - Stability: stability.md
      - Boundaries: boundaries.md
      - Impedance walls: impedance_walls.md
      - Room acoustics: room_acoustics.md
      - Interference: counter_propagating.md
      - Two media: interface.md
      - 2D and 3D: multidimensional.md
      - Source zones in 2D and 3D: source_zones_nd.md
      - Shaped rooms: shaped_domains.md
      - Moving sources: moving_sources.md
      - Moving walls: moving_walls.md
      - Fourth order: high_order.md
      - Performance: performance.md
      - Several processes: distributed.md
      - Memory per rank: rank_memory.md
  - Design:
      - One solver: one_solver.md
      - What composes: composition.md
      - Layout: layout.md
  - API reference:
      - api/index.md
      - Solver: api/solver.md
      - Model: api/model.md
      - Physics: api/physics.md
      - Structures: api/structures.md
      - Input and output: api/io.md
      - Analysis: api/analysis.md
      - Scenes: api/scenes.md
      - Parallel: api/parallel.md
markdown_extensions:
  - admonition
  - attr_list
  - md_in_html
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            # the docstrings' Sphinx roles (:func:`x`) shown as code, not with the role's name in front
            extensions:
              - mkdocs_ext/sphinx_roles.py:SphinxRoles
            # the docstrings give Args/Returns/Raises as Google-style sections; types are in the signatures,
            # not repeated in the docstrings, and related arguments share a line ("x, points: ...")
            docstring_style: google
            docstring_options:
              warn_missing_types: false
              warn_unknown_params: false
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            merge_init_into_class: true
            show_signature_annotations: true
            filters: ["!^_"]
# links and references are checked: a broken one is a warning, and --strict fails on it
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
