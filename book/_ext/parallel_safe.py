"""Let Sphinx read the chapters in parallel (``book/_ext/build.py --jobs N``).

Sphinx reads serially as soon as one extension does not declare ``parallel_read_safe``.
Three that Jupyter Book 1 loads leave it unset, though none of them keeps state across the
reading of documents: sphinx-mathjax-offline only adds MathJax's files to the build,
sphinx-jupyterbook-latex acts on the LaTeX builder only, and sphinx-multitoc-numbering
numbers the sections after all documents are read, in the main process. This extension
declares them safe once the configuration is read; ``tests/test_book_built.py`` checks the
numbering of the built pages.

Sphinx also hands each reader process a fixed run of documents (the first half of the chapters
to one, the second half to the other), so the heavy chapters that simulate the rig all land on one
core. Here every chapter is a task of its own: a process that finishes takes the next chapter,
and the two cores stay busy until the end.
"""

from __future__ import annotations

#: Extensions known to be safe for a parallel read, though they do not say so.
SAFE = ("sphinx-mathjax-offline", "sphinx_jupyterbook_latex", "sphinx_multitoc_numbering")


def _declare_safe(app, config) -> None:
    for name in SAFE:
        extension = app.extensions.get(name)
        if extension is not None:
            extension.parallel_read_safe = True
            extension.parallel_write_safe = True


def one_per_chunk(arguments, nproc, maxbatch=10):
    """Sphinx's ``make_chunks`` with one document per chunk (the processes share them as they go)."""
    return [[name] for name in arguments]


def setup(app):
    """Sphinx entry point."""
    import sphinx.builders

    sphinx.builders.make_chunks = one_per_chunk
    app.connect("config-inited", _declare_safe)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
