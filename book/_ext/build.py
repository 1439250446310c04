"""Build the book with Jupyter Book 1, reading (and so executing) the chapters in parallel.

The chapters execute "inline": each notebook runs in its own kernel while Sphinx reads it,
so that the ``{eval}`` roles of its Markdown cells can show the kernel's values. Sphinx can
read several documents at once (one process per job), but ``jupyter-book build`` has no option
for it. This script runs that same command with Sphinx's ``parallel`` set to the number of
jobs; ``_config.yml`` and ``_toc.yml`` stay the only configuration.

Usage (from the project folder)::

    python book/_ext/build.py [--jobs N] [jupyter-book build arguments]

``--jobs`` defaults to the number of CPUs. The arguments after it are passed to
``jupyter-book build`` as they are (``. --builder html -n -W --keep-going`` in the Makefile).
"""

from __future__ import annotations

import functools
import os
import sys


def _skip_avoidable_waits() -> None:
    """Two waits of the build that buy nothing for this book (about 5 s of a 20 s build here).

    - jsonschema, which Jupyter Book imports to check ``_config.yml`` and ``_toc.yml``, compiles
      38 grammars at import (2.6 s, before any chapter runs) when the optional package
      ``rfc3987_syntax`` is installed (JupyterLab's dependencies bring it); it only serves the
      "iri" string format, which Jupyter Book's schemas do not use. It is hidden from the build.
    - Each chapter's kernel is shut down gracefully by default: nbclient asks it to stop and
      polls until it has (about 0.4 s a chapter, inside the parallel readers). The chapters keep
      nothing in their kernels, so the kernel is stopped at once.
    """
    sys.modules.setdefault("rfc3987_syntax", None)  # `import rfc3987_syntax` now raises ImportError
    from nbclient import NotebookClient

    NotebookClient.shutdown_kernel.default_value = "immediate"


def main(argv: list[str]) -> int:
    """Run ``jupyter-book build`` with ``jobs`` parallel readers; return its exit status."""
    jobs = os.cpu_count() or 1
    if argv[:1] == ["--jobs"]:
        try:
            jobs = max(1, int(argv[1]))
        except (IndexError, ValueError):
            print("build.py: --jobs expects a whole number", file=sys.stderr)
            return 2
        argv = argv[2:]
    _skip_avoidable_waits()
    import jupyter_book.sphinx

    jupyter_book.sphinx.build_sphinx = functools.partial(jupyter_book.sphinx.build_sphinx, jobs=jobs)
    from jupyter_book.cli.main import main as jupyter_book_main

    try:
        jupyter_book_main(["build", *argv], standalone_mode=False)
    except SystemExit as exc:  # jupyter-book exits with 1 on a failed build
        return int(exc.code or 0)
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
