"""Sphinx extension: the book renders MyST ``{eval}`` inline expressions from the shared execution cache.

myst-nb evaluates ``{eval}`expr``` only in its ``inline`` execution mode, which keeps a kernel per
page and would replace the shared execution cache (``_build/.jupyter_cache``, written once by
``tests/nbcache.py`` and read by the tests and the book build).  This extension keeps the cache:

* a notebook's cached execution is the one ``tests/nbcache.py`` made or checked: the book build
  hands every notebook to :func:`nbcache.execute`, which reuses a current execution (same package,
  same stripped notebook) or runs it again, evaluating each markdown cell's inline expressions
  where the cell stands, as JupyterLab with jupyterlab-myst does on Run All;
* ``{eval}`expr``` then renders the stored ``text/plain`` result, quotes of a string removed (as
  jupyterlab-myst shows it), so a number reads the same in the built page and in JupyterLab.

Enabled in ``_config.yml`` (``sphinx.local_extensions``).  An expression that was not evaluated is
an error of the build.  The extension also shows the header's repository button when
``repository.url`` in ``_config.yml`` is set.
"""
from __future__ import annotations

import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _nbcache():
    tests = str(ROOT / "tests")
    if tests not in sys.path:
        sys.path.insert(0, tests)
    import nbcache

    return nbcache


def _patch():
    import nbformat
    from myst_nb.core.execute.base import EvalNameError  # noqa: F401  (the API this relies on)
    from myst_nb.core.execute.cache import NotebookClientCache

    if getattr(NotebookClientCache, "_tuken_eval", False):
        return
    start_client = NotebookClientCache.start_client

    def start(self):
        # execute (or check) through tests/nbcache.py first, so that the cache holds a current
        # execution with its inline expressions; myst-nb's own lookup then finds it
        self._tuken_results = {}
        if self.path is not None and self.path.suffix == ".ipynb":
            nbcache = _nbcache()
            if self.nb_config.execution_cache_path:     # the book's cache is the executor's
                nbcache.CACHE_DIR = Path(self.nb_config.execution_cache_path).resolve()
            ex = nbcache.execute(self.path)
            if ex.error:
                self.logger.warning(f"Executing notebook failed:\n{ex.error}", subtype="exec")
            else:
                for cell in ex.notebook.cells:
                    for item in cell.get("metadata", {}).get("user_expressions", []):
                        self._tuken_results[item["expression"]] = item["result"]
        return start_client(self)

    def eval_variable(self, name):
        result = getattr(self, "_tuken_results", {}).get(name)
        if result is None:
            raise RuntimeError(f"{{eval}}`{name}` was not evaluated by tests/nbcache.py")
        data = dict(result.get("data", {}))
        return [nbformat.from_dict({"output_type": "execute_result", "execution_count": None,
                                    "data": data, "metadata": {"strip_text_quotes": True}})]

    NotebookClientCache.start_client = start
    NotebookClientCache.eval_variable = eval_variable
    NotebookClientCache._tuken_eval = True


def _repository_button(app, config):
    """Show the header's repository button when ``repository.url`` is set in ``_config.yml``
    (Jupyter Book refuses ``html.use_repository_button`` without a url, so it stays off there)."""
    opts = dict(config.html_theme_options or {})
    if str(opts.get("repository_url", "") or "").strip():
        opts["use_repository_button"] = True
        config.html_theme_options = opts


def setup(app):
    _patch()
    app.connect("config-inited", _repository_button)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
