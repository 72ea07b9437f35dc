# The documentation site: `make docs` builds it into site/ with `mkdocs build --strict`
# (a test does too), so a broken link or anchor, a missing page or a docstring the
# API pages cannot read fails the build; a page not in the nav is listed under More.
site_name: decpomdp-pso
site_description: >-
  Particle Swarm Optimization of decentralized neural policies for Dec-POMDPs
  (Mazurowski & Zurada, IEEE SIS 2007), and the searchers to compare it with.
docs_dir: docs
site_dir: site
# site/index.html opens from the disk: links name their .html files.
use_directory_urls: false
strict: true
exclude_docs: |
  /hooks/
hooks:
  - docs/hooks/repo_files.py
  - docs/hooks/unlisted_pages.py
  - docs/hooks/math_script.py     # MathJax's script, shipped inside the site
  - docs/hooks/section_links.py   # "design.md §n" as links to the section

theme:
  name: material
  font: false  # no web fonts: the site reads offline
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - toc.follow
    - search.highlight
    - content.code.copy

markdown_extensions:
  - toc:
      permalink: true
  - tables
  - admonition
  - attr_list
  - pymdownx.highlight
  - pymdownx.superfences
  # $...$ and $$...$$ as math, typeset by MathJax from the site itself (offline).
  - pymdownx.arithmatex:
      generic: true

extra_javascript:
  - javascripts/mathjax-config.js
  - javascripts/mathjax/tex-svg.js
extra_css:
  - stylesheets/extra.css

plugins:
  # "." splits words too (not "=" or "_"), so horizon=inf finds problem.horizon=inf.
  - search:
      separator: '[\s\-,:!?\[\]()"`/]+|\.(?!\d)'
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: google
            show_root_heading: true
            show_source: false
            members_order: source
            heading_level: 2
            show_signature_annotations: true
            separate_signature: true
            filters: ["!^_"]

validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn

nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Usage:
      - Usage and configuration: usage.md
      - The Python API: api.md
  - Problems:
      - The paper's Tiger: problems/tiger.md
      - Navigation: problems/navigation.md
      - Finite Dec-POMDPs: problems/dpomdp.md
      - Finite-state controllers: problems/fsc.md
      - Long and infinite horizons: long-horizons.md
      - PettingZoo environments: pettingzoo.md
  - Searchers:
      - The searchers: searchers.md
      - Restarts and defaults: restarts-and-defaults.md
  - Results:
      - The leaderboard: leaderboard.md
      - Figures and the paper report: paper.md
      - The paper report: repo/reports/paper/README.md
      - The leaderboard report: repo/reports/leaderboard/README.md
  - Scale and robustness:
      - Sweeps, SLURM, resume, size limits: scale.md
      - What stops, what is refused, what is kept: robustness.md
  - Performance: performance.md
  - The code:
      - Layout: layout.md
      - The design document: design.md
      - Testing: testing.md
  - API reference:
      - api/index.md
      - The Python API: api/python.md
      - Problems: api/problems.md
      - Policies: api/policies.md
      - Optimizers: api/optimizers.md
      - Planners: api/planners.md
      - The registry: api/registry.md
      - The experiment runner: api/runner.md
      - The D-POMDP model: api/dpomdp.md
      - Reading results: api/results.md
