title: "tuken: adaptive torque control of a diesel engine, re-run"
author: The tuken developers
copyright: "2026"
only_build_toc_files: true
# ".*" is needed: only_build_toc_files globs with "**", which skips hidden folders that Sphinx
# still reads (.pytest_cache/README.md would break -W). The root _static/ holds CSS only
# (JB1 adds every .js and .css found there to every page).
exclude_patterns: [_build, _vendor, ".*", "**/.ipynb_checkpoints", "*.egg-info", tests, tuken, benchmarks, book/findings, README.md, runs]

execute:
  execute_notebooks: cache
  timeout: 600
  allow_errors: false

bibtex_bibfiles:
  - references.bib

# Where the source lives: set url (and branch) and every page shows a link to it in its header
# (tools/myst_eval_cache.py turns the repository button on when url is set; Jupyter Book itself
# refuses a button without a url).
repository:
  url: ""
  branch: main
  path_to_book: ""

html:
  use_repository_button: false
  use_issues_button: false
  use_edit_page_button: false

sphinx:
  extra_extensions:
    - sphinx-mathjax-offline
  # MyST {eval} inline expressions rendered from the shared execution cache (the numbers read the
  # same as in JupyterLab with jupyterlab-myst), and the repository button shown only when set
  local_extensions:
    myst_eval_cache: tools
  config:
    nb_ipywidgets_js: {}
    html_show_copyright: false
    myst_mathjax_classes: "tex2jax_process|mathjax_process|math|output_area|text_html"
    nb_kernel_rgx_aliases: {".*": python3}
    bibtex_reference_style: author_year
    suppress_warnings: ["mystnb.unknown_mime_type"]
