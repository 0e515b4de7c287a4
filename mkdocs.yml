# The documentation site: `scripts/docs` builds it into site/ (`mkdocs build --strict`, offline);
# tests/docs/test_site.py builds it too and runs every example of the pages.
site_name: clothstrata
site_description: Exact topological states of a cloth from a few distinctive points
repo_name: clothstrata
docs_dir: docs
site_dir: site
strict: true
exclude_docs: |
  figures.py
use_directory_urls: false

theme:
  name: material
  font: false            # no web fonts fetched: the site works offline
  features:
    - navigation.sections
    - navigation.top
    - content.code.copy
    - search.highlight
  palette:
    scheme: default

markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.superfences
  - pymdownx.details
  - pymdownx.highlight:
      use_pygments: true

plugins:
  - search
  - autorefs
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            members_order: source
            show_signature_annotations: true
            separate_signature: false
            filters: ["!^_"]

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

# One line a page: a new page goes under the section it belongs to.
nav:
  - Home: index.md
  - Tutorial: tutorial.md
  - How-to guides:
      - SoftGym keypoints: how-to/softgym.md
      - The distribution of a mesh file: how-to/mesh-file.md
      - A motion plan: how-to/motion-plan.md
      - Labelling a dataset: how-to/label-dataset.md
      - Learning states from depth images: how-to/learn-states.md
  - Topics:
      - Perception: perception.md
      - Motion plans: plans.md
      - Meshes: meshes.md
      - Folding and plans: primitives.md
      - The cloth simulator: simulator.md
      - Datasets: datasets.md
      - Serving and security: serving.md
      - The store: store.md
      - n = 7: n7.md
      - n = 8: n8.md
  - Reference:
      - HTTP API: http-api.md
      - Command line: cli.md
      - Python: reference/python.md
      - Conventions: conventions.md
  - Explanation:
      - The mathematics: mathematics.md
      - Architecture: architecture.md
      - Benchmarks: benchmarks.md
