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
    - sphinx.ext.autodoc          # book/api.md: the API reference from the docstrings
    - sphinx.ext.napoleon         # ... written in the numpydoc style
  local_extensions:
    snaketutor_book: book/_ext    # offline assets (MathJax, widget scripts), .ipynb downloads
  config:
    # --- offline: the ipywidgets scripts from book/_vendor (served as _static/...), no CDN ---
    nb_ipywidgets_js:
      jupyter-widgets/require.js: {}
      jupyter-widgets/offline.js: {}     # fonts beside embed-amd.js; MathJax 3 for widget labels
      jupyter-widgets/embed-amd.js: {}
    # --- the API reference (book/api.md) ---
    autodoc_member_order: bysource
    autodoc_typehints: none       # the numpydoc Parameters/Returns sections carry the types
    autodoc_default_options: {members: true, undoc-members: true, show-inheritance: true}
    napoleon_google_docstring: false
    napoleon_numpy_docstring: true
    napoleon_use_param: false     # types as written: "array_like, shape (..., N+2)" is prose,
    napoleon_use_rtype: false     # not a list of class names to cross-reference
    napoleon_preprocess_types: false
    napoleon_custom_sections: [[Attributes, params_style]]
    nitpick_ignore_regex:         # other packages' objects (ast.parse...): no network, so no intersphinx
      - ["py:.*", "(numpy|sympy|casadi|matplotlib|ipywidgets|IPython|ast|abc|collections)\\..*"]
    # light by default: the figures and the widgets are drawn on white (and pydata-sphinx-theme
    # logs a console error for an unset mode); readers can still switch to dark
    html_context: {default_mode: light}
    bibtex_reference_style: author_year
    math_number_all: false
    math_eqref_format: "({number})"
    numfig: true
    nb_merge_streams: true
    nb_render_markdown_format: myst   # a cell's Markdown output (the glossary's values table) as MyST
    suppress_warnings: []
    html_show_copyright: true
