# The manual: `pip install -e ".[docs]"`, then `mkdocs serve` (or `mkdocs build --strict`, as CI)
site_name: holorender
site_description: Path-traced images made solely of spheres, on Mitsuba 3
docs_dir: docs
exclude_docs: |
  *.py
strict: true

theme:
  name: material
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - toc.follow
    - content.code.copy
    - search.highlight

extra_css:
  - stylesheets/extra.css

hooks:
  - docs/hooks.py            # the README as the home page; images from outside docs/

markdown_extensions:
  - tables
  - admonition
  - attr_list
  - md_in_html
  - toc:
      permalink: true
      # GitHub's anchors (each space a dash), so a page's links read the same on a code host
      slugify: !!python/object/apply:pymdownx.slugs.slugify {kwds: {case: lower}}
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.superfences

plugins:
  - search
  - autorefs
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            extensions:
              - griffe_sphinx                            # the #: comments of constants
              - docs/rest_docstrings.py:RestDocstrings   # reST roles, tables, :: as Markdown
            docstring_style: google      # the Attributes: sections; the rest is plain text
            show_source: false
            show_root_heading: true
            show_root_full_path: false
            show_symbol_type_heading: true
            show_symbol_type_toc: true
            members_order: source
            separate_signature: true
            show_signature_annotations: true
            signature_crossrefs: true
            merge_init_into_class: true
            filters: ["!^_"]
            heading_level: 2

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Commands:
      - render and preview: render.md
      - view: view.md
      - spherize and convert: spherize.md
      - turntable and video: turntable.md
      - animate: animate.md
      - golden: golden.md
      - Errors: errors.md
  - Sources:
      - File formats: formats.md
      - Point clouds: point-clouds.md
      - Molecules, crystals and simulations: atoms.md
  - The picture:
      - Cameras: cameras.md
      - Materials and lights: materials.md
      - Settings: settings.md
      - Overlays: overlays.md
      - Output: output.md
      - Backends: backends.md
  - Python API:
      - The Python API: python-api.md
      - Reference:
          - reference/index.md
          - import holorender as hr: reference/holorender.md
          - holorender.formats: reference/formats.md
          - holorender.sources.atoms: reference/atoms.md
          - holorender.renderer.film: reference/film.md
          - holorender.app.golden: reference/golden.md
          - holorender.view.viewer: reference/viewer.md
  - Clusters: clusters.md
  - Benchmarks:
      - Benchmarks: benchmarks.md
      - The thesis' chapter 5: thesis-chapter-5.md
  - Development: development.md
