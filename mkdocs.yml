# The mrsfd documentation: `mkdocs build --strict` from the repository root.
# Needs: pip install mkdocs mkdocs-material "mkdocstrings[python]"
# The Python reference is read statically from python/ (griffe): no build of the core needed.
site_name: mrsfd
site_description: >-
  A Jeffcott rotor on two magnetorheological squeeze film dampers running through its
  critical speed: the model, its numerics, and the optimization of the coil-current drop.
docs_dir: docs
strict: true

# A link to a missing page or section fails the strict build.
validation:
  links:
    not_found: warn
    anchors: warn
    unrecognized_links: warn

# Build helpers that live beside the pages but are not pages.
exclude_docs: |
  _griffe/

theme:
  name: material
  # No web fonts: the site reads the same offline (only the equations need MathJax).
  font: false
  features:
    - navigation.sections
    - navigation.top
    - navigation.indexes
    - toc.follow
    - content.code.copy
  palette:
    - scheme: default
      toggle:
        icon: material/brightness-7
        name: Dark mode
    - scheme: slate
      toggle:
        icon: material/brightness-4
        name: Light mode

nav:
  - Home: index.md
  - Theory:
      - The rotor: theory/rotor.md
      - The multi-DOF rotor: theory/multi-dof.md
      - The MR squeeze film: theory/film.md
      - Speed and current schedules: theory/schedules.md
      - Time integration: theory/integration.md
      - Objective and optimization: theory/objective.md
      - Phase-independent control: theory/phase-independent.md
      - Nonlinear frequency response: theory/frequency-response.md
  - Tutorial: tutorial.md
  - Sweeps and landscapes: sweeps.md
  - Schedule design: design.md
  - Your own rotor (multi-DOF): rotors.md
  - Reference:
      - Command line: reference/cli.md
      - Python API: reference/python.md
  - Reliability: reliability.md
  - Validation: validation.md

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - attr_list
  - md_in_html
  - footnotes
  - admonition
  - pymdownx.details
  - pymdownx.superfences
  - pymdownx.highlight:
      anchor_linenums: true
  - pymdownx.inlinehilite
  - pymdownx.arithmatex:
      generic: true

extra_css:
  - stylesheets/extra.css

extra_javascript:
  - javascripts/mathjax.js
  # Loaded by the reader's browser only; the build needs no network.
  - https://cdn.jsdelivr.net/npm/mathjax@3/es5/tex-mml-chtml.js

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [python]
          options:
            # Static analysis only: the compiled core (mrsfd._core) is read from its
            # type stub python/mrsfd/_core.pyi, never imported.
            allow_inspection: false
            docstring_style: numpy
            extensions:
              - docs/_griffe/mrsfd_docs.py:MrsfdDocs
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_signature_annotations: true
            separate_signature: true
            signature_crossrefs: true
            merge_init_into_class: true
            members_order: source
            filters: ["!^_"]
            show_if_no_docstring: true
            heading_level: 3
