# Jupyter Book 1 configuration of the Position Control Workbook.
# Build from clean with `make book` (jupyter-book build . -n -W --keep-going).
title: Position Control Workbook
author: The labkit team
copyright: "2026"
logo: ""

# Only the chapters listed in _toc.yml are built; nothing else in the repository is a page.
only_build_toc_files: true
exclude_patterns:
  - .venv
  - .ci
  - .git
  - .pytest_cache
  - .hypothesis
  - _build
  - data
  - tests
  - benchmarks
  - labkit
  - labkit.egg-info
  - "*.md"
  - "book/_ext"

# Every notebook runs once per build, from its own folder (book/), with the data named
# in data/lab.toml (or $LABKIT_CONFIG). "inline": each chapter runs in its own kernel while
# Sphinx reads it, so that the {eval} roles of its Markdown show that kernel's values, as
# jupyterlab-myst shows them in JupyterLab. book/_ext/build.py reads the chapters in
# parallel, one kernel per core. A failing cell fails the build, and a cell writing to
# stderr (a Python warning, say) is turned into a build warning.
execute:
  execute_notebooks: inline
  timeout: 120
  allow_errors: false
  stderr_output: warn
  run_in_temp: false

parse:
  myst_enable_extensions:
    - colon_fence
    - dollarmath
    - amsmath

html:
  use_multitoc_numbering: true
  home_page_in_navbar: true
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false

launch_buttons:
  notebook_interface: jupyterlab
  binderhub_url: ""
  jupyterhub_url: ""
  colab_url: ""
  thebe: false

sphinx:
  # MathJax 3 is served from the build itself (no network needed to read the book).
  extra_extensions:
    - sphinx-mathjax-offline
    - sphinx_exercise
  local_extensions:
    assets_always: book/_ext
    parallel_safe: book/_ext
    frontmatter: book/_ext
    # a figure directive without an image captions the output of the code cell above it
    cell_figures: book/_ext
    # a table directive whose body is the {eval} of a code cell's table captions that table
    cell_tables: book/_ext
    # the student's report: numbered on its own, its sections still to write listed (make pdf prints it)
    handin: book/_ext
    # long lines of code and listings wrap instead of running off the page
    wrap_code: book/_ext
    # a Markdown cell opening with a marker of labkit.display.only is shown only in its case
    stages: book/_ext
  recursive_update: true
  config:
    html_theme_options:
      use_download_button: true
      use_fullscreen_button: false
    numfig: true
    numfig_secnum_depth: 1
    html_show_copyright: false
    nb_merge_streams: true
    # Markdown that a cell displays (tables, sentences) is MyST, as in JupyterLab with jupyterlab-myst.
    nb_render_markdown_format: myst
    # {eval} takes a name or a dotted attribute (v.K), nothing else.
    nb_eval_name_regex: '^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$'
    # The explorer (chapter 10) is one output with a live ipywidgets view and a static text/html one:
    # the book shows the static one (no kernel), and loads no widget scripts from a CDN.
    nb_mime_priority_overrides: [["*", "application/vnd.jupyter.widget-view+json", null]]
    nb_ipywidgets_js: {}
    suppress_warnings: []
    # The student's report, numbered on its own and printed by `make pdf` (book/_ext/handin.py).
    handin_report: book/12_report
