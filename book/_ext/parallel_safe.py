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
and the two cores stay busy until the end. The chapters that took longest in the last build
(``SECONDS``, which ``book/_ext/build.py`` sets) start first, so that no long chapter starts last
and runs alone; without timings (a first build), the book's last chapters, which simulate most.

``book/_ext/build.py`` also names the chapters whose files changed since the last build
(``REREAD``): Sphinx reads those again whatever their files' times say.

While the pages are written, each ``{numref}`` makes Sphinx unpickle the whole doctree of the page
it points to, to find the figure's node (a page of this book refers to its figures and tables tens
of times). Those lookups only read the node: here they share one unpickled copy of each page's
doctree, kept apart from the doctrees Sphinx writes, and dropped when the build ends.
"""

from __future__ import annotations

#: Extensions known to be safe for a parallel read, though they do not say so.
SAFE = ("sphinx-mathjax-offline", "sphinx_jupyterbook_latex", "sphinx_multitoc_numbering")
#: Seconds each chapter (docname) took to execute in the last build, set by book/_ext/build.py.
SECONDS: dict[str, float] = {}
#: Chapters (docnames) to read again, set by book/_ext/build.py: their files changed since the last build.
REREAD: set[str] = set()


def _declare_safe(app, config) -> None:
    for name in SAFE:
        extension = app.extensions.get(name)
        if extension is not None:
            extension.parallel_read_safe = True
            extension.parallel_write_safe = True


def one_per_chunk(arguments, nproc, maxbatch=10):
    """Sphinx's ``make_chunks`` with one document per chunk (the processes share them as they go).

    The longest chapters of the last build first. Sphinx 7 starts the first ``nproc`` chunks as
    they are added and then the waiting ones last-added first, so the rest are listed in reverse.
    """
    order = {name: i for i, name in enumerate(arguments)}  # without timings: the book's last chapters first
    names = sorted(arguments, key=lambda name: (-SECONDS.get(name, 0.0), -order[name]))
    return [[name] for name in names[:nproc] + names[nproc:][::-1]]


class _SharedDoctrees:
    """The build environment, with each page's doctree unpickled once (for lookups that only read it)."""

    def __init__(self, env) -> None:
        self._env = env
        self._doctrees: dict = {}

    def get_doctree(self, docname: str):
        if docname not in self._doctrees:
            self._doctrees[docname] = self._env.get_doctree(docname)
        return self._doctrees[docname]

    def __getattr__(self, name: str):
        return getattr(self._env, name)


_shared: dict[int, _SharedDoctrees] = {}


def _resolve_numref(original):
    def resolve(self, env, fromdocname, builder, typ, target, node, contnode):
        shared = _shared.get(id(env))
        return original(self, shared if shared is not None else env, fromdocname, builder, typ, target, node, contnode)

    return resolve


def _share_doctrees(app, builder) -> None:  # write-started
    _shared[id(app.env)] = _SharedDoctrees(app.env)


def _drop_doctrees(app, exception) -> None:  # build-finished
    _shared.clear()


def _reread(app, env, added, changed, removed):
    """The chapters whose files changed, read again even when their files' times are old (env-get-outdated)."""
    return sorted(d for d in REREAD if d in env.found_docs and d not in added and d not in changed)


def setup(app):
    """Sphinx entry point."""
    import sphinx.builders
    from sphinx.domains.std import StandardDomain

    sphinx.builders.make_chunks = one_per_chunk
    if not hasattr(StandardDomain._resolve_numref_xref, "shared"):
        StandardDomain._resolve_numref_xref = _resolve_numref(StandardDomain._resolve_numref_xref)
        StandardDomain._resolve_numref_xref.shared = True
    app.connect("config-inited", _declare_safe)
    app.connect("env-get-outdated", _reread)
    app.connect("write-started", _share_doctrees)
    app.connect("build-finished", _drop_doctrees)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
