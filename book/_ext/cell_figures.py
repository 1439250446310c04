"""A chapter's figure: the image a code cell draws, numbered and captioned by the Markdown cell below it.

A figure of a chapter is two cells::

    display.figure(plots.root_locus(locus))          <- a code cell, whose one output is the image

    ```{figure}                                       <- the next cell: Markdown, which starts with
    :name: fig-locus                                     a figure directive without an image
    Root locus of the position loop ...
    ```

jupyterlab-myst numbers the figure directives of a notebook's Markdown cells (with the chapter's
front-matter enumerator: "Figure 4.1") and resolves ``{numref}`` to them, but gives a code cell's
output no number and no caption (its issues 176 and 106); so in JupyterLab the reader sees the
image, the cell's output, with "Figure 4.1: Root locus ..." right under it. The image is the
kernel's own output, redrawn on every run, and no file is written anywhere.

For the built book, this extension lets the ``figure`` directive go without its image argument and
puts the output of the code cell just above it into the figure: the page shows one figure, image
and caption, inside that cell's output, exactly where a figure captioned through myst-nb's cell
metadata (``mystnb: figure``) would be. A figure directive with an image argument is Sphinx's own.

Anything else is a build warning (so ``-W`` fails the build) naming the figure: the directive not
at the top of the Markdown cell right after a code cell, or that cell's output not exactly one image.
"""

from __future__ import annotations

from docutils import nodes
from docutils.parsers.rst import directives
from sphinx.directives.patches import Figure
from sphinx.transforms import SphinxTransform
from sphinx.util import logging

logger = logging.getLogger(__name__)

#: Marks, until :class:`PlaceCellFigures` has placed it, a figure waiting for the image above it.
PENDING = "figure_of_cell_above"


class CellFigure(Figure):
    """Sphinx's ``figure``, whose image argument may be left out: then the figure is the output above."""

    required_arguments = 0
    optional_arguments = 1
    #: Without an image there are no image options: only the figure's own.
    figure_options = {"name": directives.unchanged, "figclass": directives.class_option,
                      "align": Figure.align, "figwidth": Figure.figwidth_value}

    def run(self) -> list[nodes.Node]:
        if self.arguments:
            return super().run()
        unknown = sorted(set(self.options) - set(self.figure_options))
        if unknown:
            raise self.error(f"a figure of the cell above has no image of its own; options {unknown} "
                             f"need one (allowed: {', '.join(self.figure_options)})")
        figure = nodes.figure()
        figure[PENDING] = True
        figure.source, figure.line = self.state_machine.get_source_and_line(self.lineno)
        figure["classes"] += self.options.get("figclass", [])
        if "align" in self.options:
            figure["align"] = self.options["align"]
        if self.options.get("figwidth") not in (None, "image"):
            figure["width"] = self.options["figwidth"]
        self.add_name(figure)
        parsed = nodes.Element()  # anonymous container for parsing, as docutils' figure does
        self.state.nested_parse(self.content, self.content_offset, parsed)
        if not parsed.children or not isinstance(parsed[0], nodes.paragraph):
            raise self.error("a figure of the cell above needs its caption: a paragraph")
        first = parsed[0]
        caption = nodes.caption(first.rawsource, "", *first.children)
        caption.source, caption.line = first.source, first.line
        figure += caption
        if len(parsed) > 1:
            figure += nodes.legend("", *parsed[1:])
        return [figure]


def _code_cell_before(figure: nodes.figure) -> nodes.container | None:
    """The notebook code cell just before ``figure`` in the page, if that is what precedes it."""
    parent = figure.parent
    index = parent.index(figure)
    before = parent[index - 1] if index > 0 else None
    if isinstance(before, nodes.container) and before.get("nb_element") == "cell_code":
        return before
    return None


def _problem(cell: nodes.container | None) -> str | None:
    """Why the output of ``cell`` cannot be the figure's image (None: it can)."""
    if cell is None:
        return ("it must open the Markdown cell that comes right after the code cell drawing the "
                "image, with nothing before it in that cell")
    if (cell.get("cell_metadata") or {}).get("mystnb", {}).get("figure"):
        return "the code cell above is a figure of its own already (cell metadata mystnb.figure)"
    outputs = [c for c in cell.children if isinstance(c, nodes.container) and c.get("nb_element") == "cell_code_output"]
    shown = outputs[0].children if outputs else []
    if len(shown) != 1 or shown[0].get("nb_element") != "mime_bundle":
        return f"the code cell above must show exactly one output, its image; it shows {len(shown)}"
    if not any(str(m.get("mime_type", "")).startswith("image/") for m in shown[0].children):
        return "the output of the code cell above is not an image"
    return None


class PlaceCellFigures(SphinxTransform):
    """Put the output of the code cell above each figure without an image into that figure."""

    default_priority = 200  # after the page is parsed (and executed), before Sphinx numbers figures

    def apply(self, **kwargs) -> None:
        for figure in list(self.document.findall(nodes.figure)):
            if not figure.get(PENDING):
                continue
            del figure[PENDING]
            cell = _code_cell_before(figure)
            why = _problem(cell)
            name = (figure["names"] or ["(unnamed)"])[0]
            if why:
                logger.warning(f"figure {name!r} has no image, so it shows the output of the code cell above it: {why}",
                               location=figure)
                continue
            output = next(c for c in cell.children if isinstance(c, nodes.container)
                          and c.get("nb_element") == "cell_code_output")
            bundle = output[0]
            figure.parent.remove(figure)
            output.replace(bundle, figure)
            figure.insert(0, bundle)


def setup(app):
    """Sphinx entry point."""
    app.add_directive("figure", CellFigure, override=True)
    app.add_transform(PlaceCellFigures)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
