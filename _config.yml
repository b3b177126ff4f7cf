# Jupyter Book 1 configuration (Sphinx-based). Built by `python3 tasks.py book`.
title: "snaketutor: shape-fitting MPC for snake robots, executed"
author: The snaketutor developers
copyright: "2026, the snaketutor developers"
logo: ""
only_build_toc_files: true
exclude_patterns: [_build, .venv, "**.ipynb_checkpoints", README.md, "artifacts", "notebooks"]

execute:
  execute_notebooks: force     # every build runs every chapter; no stale cache
  raise_on_error: true         # a failing cell fails the build
  timeout: 600                 # [s] per cell
  stderr_output: warn          # a warning printed by a cell becomes a (fatal under -W) build warning
  allow_errors: false

parse:
  myst_enable_extensions:
    - amsmath
    - colon_fence
    - dollarmath
    - deflist
    - html_image
    - substitution

bibtex_bibfiles:
  - book/_static/references.bib

html:
  use_issues_button: false
  use_repository_button: false
  home_page_in_navbar: true

sphinx:
  extra_extensions:
    - sphinx_proof
    - sphinx_exercise
  config:
    bibtex_reference_style: author_year
    math_number_all: false
    math_eqref_format: "({number})"
    numfig: true
    nb_merge_streams: true
    suppress_warnings: []
    html_show_copyright: true
