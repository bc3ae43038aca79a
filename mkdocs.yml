# The docs site: `make docs` (mkdocs build --strict: every warning is an error), tested by tests/test_docs.py
site_name: flatness-ftc
site_description: Flatness-based fault-tolerant control with algebraic derivative estimation
docs_dir: docs
site_dir: site
# pages as api.html, not api/index.html: site/index.html opened from disk follows its links to files
use_directory_urls: false
theme:
  name: readthedocs
  navigation_depth: 3
strict: true
extra_css: [extra.css]
validation:
  links:
    not_found: warn
    anchors: warn
    absolute_links: warn
    unrecognized_links: warn
markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_source: false
            show_root_heading: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
nav:
  - Home: index.md
  - Lecturer's guide: lecturer.md
  - Library tutorial: tutorial.md
  - Paper ↔ code: paper.md
  - Theory and choices: theory.md
  - Campaigns and Dask: campaigns.md
  - Estimator shoot-out: estimators.md
  - Notebooks: notebooks.md
  - Extending: extending.md
  - Performance: performance.md
  - Performance journal: journal.md
  - Design notes (Panel/Bokeh): design.md
  - API reference: api.md
