"""Execute every chapter once, in parallel, before Sphinx reads the pages.

myst-nb executes notebooks one after another while Sphinx reads them, so a build
costs the sum of the chapters' kernel starts. This extension runs them first, one
kernel per core, with jupyter-cache's own parallel executor, into the cache that
myst-nb's ``execute_notebooks: cache`` mode then reads (``_build/.jupyter_cache``).

jupyter-cache keys a notebook on its code alone, so a kept cache would not notice a
changed data file or lab.toml. The cache is therefore emptied at the start of every
build: each build executes each chapter exactly once, from the current data. A
chapter that fails is not cached; myst-nb then executes it again while reading and
reports its error, which fails the build as before.

Nothing happens unless ``execute_notebooks`` is ``cache``.
"""

from __future__ import annotations

import logging
import shutil
from pathlib import Path


def _chapters(app) -> list[Path]:
    """The notebooks of the table of contents."""
    site_map = getattr(app.config, "external_site_map", None)
    docnames = list(site_map) if site_map is not None else []
    paths = [Path(app.srcdir, f"{doc}.ipynb") for doc in docnames]
    return [p.resolve() for p in paths if p.is_file()]


def execute_in_parallel(app) -> None:
    """Empty the execution cache and fill it by executing every chapter in parallel."""
    if app.config.nb_execution_mode != "cache":
        return
    from jupyter_cache import get_cache
    from jupyter_cache.executors import load_executor

    path = app.config.nb_execution_cache_path or Path(app.outdir).parent / ".jupyter_cache"
    shutil.rmtree(path, ignore_errors=True)
    cache = get_cache(Path(path).resolve())
    for notebook in _chapters(app):
        cache.add_nb_to_project(str(notebook))
    quiet = logging.getLogger("book.parallel_execute")  # only failures, not every start and stop
    quiet.setLevel(logging.WARNING)
    executor = load_executor("local-parallel", cache=cache, logger=quiet)
    executor.run_and_cache(timeout=app.config.nb_execution_timeout,
                           allow_errors=app.config.nb_execution_allow_errors)


def setup(app):
    """Sphinx entry point."""
    app.connect("builder-inited", execute_in_parallel)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
