"""A page for its stage: a chapter's Markdown cell shown only in the case it is written for.

A chapter states only what holds for its lab: no "until the run is recorded" once it is, no
verdict before it is. So a Markdown cell written for one case opens with an ``{eval}`` of a
marker (:mod:`labkit.display.stages`), made in a code cell above from the flags the chapter
computed::

    only = display.only(recorded=part.recorded)       <- a code cell (hidden, say)

    {eval}`only.not_recorded` Before the session ...   <- a Markdown cell, shown only when
                                                          part.recorded is false

``only.NAME`` shows its cell when the flag is true, ``only.not_NAME`` when it is false. The
marker must be the first thing in the cell (on a line of its own before a heading, or opening the
first paragraph). The sentences stay in the Markdown; the code says only which case holds.

**In the built book** (this extension): as myst-nb reads a chapter in inline mode, it runs each
code cell in the chapter's kernel just before the cell is placed on the page. When it comes to a
Markdown cell that opens with an ``{eval}``, this extension first evaluates that expression in the
same kernel, at that point (so it is the value the code above computed, as the ``{eval}`` roles
of the cell would show it). A marker that says "not shown" leaves the whole cell out of the page;
one that says "shown" lets it through, and the empty paragraph a marker on a line of its own
would leave is taken out. Any other ``{eval}`` opening a cell is rendered as usual.

**In JupyterLab** (jupyterlab-myst evaluates ``{eval}`` in the live kernel once the cells above it
have run), a hidden marker renders an empty element and the style that hides the rendered Markdown
cell holding it: after Run All the notebook shows the cells the page shows. A student who edits
the notebook reaches a hidden cell with the arrow keys (Enter shows its source).

One object, made once: jupyterlab-myst evaluates a notebook's ``{eval}`` roles again when it
renders it anew, against the kernel as the last cell left it, so ``only`` (like every value a
Markdown cell shows) is made once in a chapter and not rebound further down.

A build warning (so ``-W`` fails the build), naming the chapter:

- a hidden marker that does not open its cell (the page would show the cell, JupyterLab hide it);
  the marker is taken out of the page;
- a cell that opens with an ``{eval}`` in a chapter that does not execute inline (no kernel to
  ask whether it is shown).

Cross-references into a left-out cell (a figure, an equation) fail as Sphinx's own warnings: a
cell for one case holds sentences, not a figure or an equation the other case refers to.
"""

from __future__ import annotations

import re

from docutils import nodes
from sphinx.util import logging

logger = logging.getLogger(__name__)

#: An ``{eval}`` that opens a Markdown cell: its expression.
_OPENING = re.compile(r"\A\s*\{eval\}`([^`]+)`")
#: The class of the element a hidden marker renders (``labkit.display.stages.HIDDEN_CLASS``; not
#: imported, so that the extension needs nothing of the package).
HIDDEN_CLASS = "labkit-only-hidden"


def _hidden(outputs) -> bool:
    """The kernel's outputs of an expression are those of a hidden marker."""
    return any(HIDDEN_CLASS in str(output.get("data", {}).get("text/html", "")) for output in outputs or [])


def _evaluate(renderer, index: int, expression: str):
    """The kernel's outputs of ``expression`` after the code cells up to cell ``index`` ran."""
    client = renderer.nb_client
    client.code_cell_outputs(index)  # runs every cell before this one that has not run yet
    return client.eval_variable(expression)


def _warn(renderer, token, message: str) -> None:
    source = renderer.document["source"]
    logger.warning(f"{message} (cell {token.meta['index'] + 1})", location=(source, token.map[0] if token.map else None))


def _wrap(render_markdown):
    """myst-nb's renderer of a Markdown cell, which first asks the cell's opening marker."""

    def render_nb_cell_markdown(self, token) -> None:
        index = token.meta["index"]
        source = self.nb_client.notebook.cells[index]["source"]
        opening = _OPENING.match(source)
        if opening is not None:
            try:
                outputs = _evaluate(self, index, opening.group(1))
            except NotImplementedError:
                _warn(self, token, "a cell that opens with {eval} needs the chapter executed inline "
                                   "(execute_notebooks: inline) to know whether it is shown")
                outputs = None
            except Exception:  # noqa: BLE001 - a bad expression: the role itself warns when rendered
                outputs = None
            if _hidden(outputs):
                return
        parent = self.current_node
        before = len(parent.children)
        render_markdown(self, token)
        if opening is not None and len(parent.children) > before:
            first = parent.children[before]
            if isinstance(first, nodes.paragraph) and not first.astext().strip() and \
                    not any(isinstance(n, (nodes.image, nodes.raw, nodes.math)) for n in first.findall()):
                parent.remove(first)

    render_nb_cell_markdown.__doc__ = render_markdown.__doc__
    render_nb_cell_markdown._labkit_stages = True
    return render_nb_cell_markdown


def _misplaced(app, doctree) -> None:
    """A hidden marker the page shows is one that does not open its cell: a warning, and it goes."""
    for raw in list(doctree.findall(nodes.raw)):
        if HIDDEN_CLASS in raw.astext():
            logger.warning("a marker of labkit.display.only must open its Markdown cell (here the page shows "
                           "the cell, and JupyterLab hides it)", location=raw)
            raw.parent.remove(raw)


def setup(app):
    """Sphinx entry point: myst-nb's Markdown cells go through the markers' test first."""
    from myst_nb.core.render import MditRenderMixin

    current = MditRenderMixin.render_nb_cell_markdown
    if not getattr(current, "_labkit_stages", False):
        MditRenderMixin.render_nb_cell_markdown = _wrap(current)
    app.connect("doctree-read", _misplaced)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
