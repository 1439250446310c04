"""book/_ext/cell_figures.py: a figure directive without an image captions the output of the code cell above.

The directive is parsed with docutils (no Sphinx build): a figure without an image becomes a figure
node waiting for its image, with its name, caption and legend; one with an image is Sphinx's own.
The transform is run on small doctrees shaped as myst-nb shapes a notebook's page: a code cell's
container with its output's MIME bundle, then the figure.
"""

from __future__ import annotations

import functools
import importlib.util
from pathlib import Path

import pytest
from docutils import nodes
from docutils.core import publish_doctree
from docutils.frontend import get_default_settings
from docutils.parsers.rst import Parser, directives
from docutils.utils import new_document


@functools.cache
def cell_figures():
    """The extension's module, loaded from its file (book/_ext is not a package) when a test first needs it:
    it imports Sphinx."""
    path = Path(__file__).resolve().parents[1] / "book" / "_ext" / "cell_figures.py"
    spec = importlib.util.spec_from_file_location("cell_figures", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture()
def figure_directive(monkeypatch):
    """docutils' ``figure`` replaced by the extension's, for this test only."""
    monkeypatch.setitem(directives._directives, "figure", cell_figures().CellFigure)


def parse(rst: str) -> nodes.document:
    return publish_doctree(rst, settings_overrides={"report_level": 5, "halt_level": 5, "warning_stream": False})


def test_a_figure_without_an_image_waits_for_the_output_above(figure_directive):
    doc = parse(".. figure::\n   :name: fig-x\n\n   The caption, *with* emphasis.\n\n   A legend.\n")
    (figure,) = doc.findall(nodes.figure)
    assert figure.get(cell_figures().PENDING) is True
    assert figure["names"] == ["fig-x"] and figure["ids"] == ["fig-x"]
    assert [type(c) for c in figure.children] == [nodes.caption, nodes.legend]
    assert figure[0].astext() == "The caption, with emphasis." and figure[1].astext() == "A legend."
    assert not list(figure.findall(nodes.image))


def test_a_figure_with_an_image_is_sphinxs_own(figure_directive):
    doc = parse(".. figure:: picture.png\n   :name: fig-y\n\n   Its caption.\n")
    (figure,) = doc.findall(nodes.figure)
    assert cell_figures().PENDING not in figure.attributes
    assert figure["names"] == ["fig-y"]
    assert [type(c) for c in figure.children] == [nodes.image, nodes.caption]


@pytest.mark.parametrize(("rst", "message"), [
    (".. figure::\n   :name: fig-z\n   :width: 50%\n\n   Caption.\n", "need one"),
    (".. figure::\n   :name: fig-z\n", "needs its caption"),
    (".. figure::\n   :name: fig-z\n\n   - a list, not a caption\n", "needs its caption"),
])
def test_a_figure_without_an_image_refuses_image_options_and_needs_a_caption(figure_directive, rst, message):
    doc = parse(rst)
    errors = [m.astext() for m in doc.findall(nodes.system_message)]
    assert not list(doc.findall(nodes.figure))
    assert any(message in e for e in errors), errors


def code_cell(*bundles: list[str], metadata: dict | None = None) -> nodes.container:
    """A code cell as myst-nb renders it: input, then an output holding one MIME bundle per output."""
    cell = nodes.container(nb_element="cell_code", cell_metadata=metadata or {}, classes=["cell"])
    cell += nodes.container(nb_element="cell_code_source", classes=["cell_input"])
    if bundles:
        output = nodes.container(nb_element="cell_code_output", classes=["cell_output"])
        for mimes in bundles:
            bundle = nodes.container(nb_element="mime_bundle")
            for mime in mimes:
                bundle += nodes.container(mime_type=mime)
            output += bundle
        cell += output
    return cell


def pending_figure(name: str = "fig-a") -> nodes.figure:
    figure = nodes.figure(names=[name], ids=[name])
    figure[cell_figures().PENDING] = True
    figure += nodes.caption("", "", nodes.Text("The caption."))
    return figure


def page(*children: nodes.Node) -> nodes.document:
    document = new_document("<page>", get_default_settings(Parser))
    section = nodes.section()
    section.extend(children)
    document += section
    return document


def test_the_output_above_goes_into_the_figure_where_the_output_was():
    cell, figure = code_cell(["image/png", "text/plain"]), pending_figure()
    doc = page(nodes.paragraph(text="Before."), cell, figure, nodes.paragraph(text="After."))
    cell_figures().PlaceCellFigures(doc).apply()
    section = doc[0]
    assert [type(c) for c in section.children] == [nodes.paragraph, nodes.container, nodes.paragraph]
    output = cell[1]
    assert output.children == [figure] and figure.parent is output
    assert [c.get("nb_element") for c in figure.children[:1]] == ["mime_bundle"]
    assert isinstance(figure[1], nodes.caption) and cell_figures().PENDING not in figure.attributes


@pytest.mark.parametrize(("before", "problem"), [
    (nodes.paragraph(text="Text between the cell and the figure."), "must open the Markdown cell"),
    (code_cell(), "exactly one output, its image; it shows 0"),
    (code_cell(["image/png"], ["image/png"]), "exactly one output, its image; it shows 2"),
    (code_cell(["text/plain"]), "not an image"),
    (code_cell(["image/png"], metadata={"mystnb": {"figure": {"name": "fig-b", "caption": "x"}}}), "a figure of its own"),
])
def test_a_figure_that_cannot_take_the_output_above_is_a_build_warning(before, problem, caplog):
    figure = pending_figure()
    doc = page(before, figure)
    with caplog.at_level("WARNING"):
        cell_figures().PlaceCellFigures(doc).apply()
    assert figure.parent is doc[0], "the figure stays where it was"
    assert any(problem in r.getMessage() and "'fig-a'" in r.getMessage() for r in caplog.records), caplog.text


def test_a_figure_first_on_its_page_has_no_cell_above():
    figure = pending_figure()
    assert cell_figures()._problem(cell_figures()._code_cell_before(page(figure)[0][0])) is not None
