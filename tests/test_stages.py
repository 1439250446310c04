"""A page for its stage: ``labkit.display.only``'s markers and book/_ext/stages.py.

The markers are tested as objects (what they show in either case); the extension by building a
small book of one notebook with the project's Sphinx extensions, and the same notebook in the
project's JupyterLab after Run All: both must show exactly the cells whose markers say so.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

from labkit import display
from labkit.display.stages import HIDDEN_CLASS
from labkit.errors import LabkitError

ROOT = Path(__file__).resolve().parents[1]


def test_a_marker_shows_its_cell_when_its_flag_says_so():
    only = display.only(recorded=True, made=False)
    assert only.recorded and not only.not_recorded
    assert not only.made and only.not_made
    assert only.recorded._repr_mimebundle_() == {"text/plain": ""}
    hidden = only.made._repr_mimebundle_()
    assert hidden["text/plain"] == "" and HIDDEN_CLASS in hidden["text/html"]
    assert f".jp-MarkdownCell.jp-mod-rendered:has(.{HIDDEN_CLASS})" in hidden["text/html"]


def test_a_flag_is_read_as_a_truth_value():
    import numpy as np

    only = display.only(some=np.bool_(True), none=0)
    assert only.some.show is True and only.none.show is False


def test_a_mistyped_flag_fails_instead_of_hiding_its_cell():
    only = display.only(recorded=True)
    with pytest.raises(AttributeError, match="no flag 'recorderd'"):
        only.recorderd  # noqa: B018
    with pytest.raises(AttributeError, match="no flag 'recorderd'"):
        only.not_recorderd  # noqa: B018


def test_a_flag_named_like_a_negation_is_refused():
    with pytest.raises(LabkitError, match="not_recorded"):
        display.only(not_recorded=True)


# --- the book and JupyterLab, on one small notebook

#: (source, shown) of the notebook's cells after its first code cell; None for a code cell.
CELLS = [
    ("{eval}`only.recorded` HIDDEN-ONE: a sentence for a recorded run, x = {eval}`x`.", False),
    ("{eval}`only.not_recorded` SHOWN-ONE: a sentence before the session, x = {eval}`x`.", True),
    ("{eval}`only.not_recorded`\n\n## A section for this case\n\nSHOWN-TWO under its heading.", True),
    ("{eval}`only.recorded`\n\n## A section for the other case\n\nHIDDEN-TWO under its heading.", False),
    ("{eval}`only.made` SHOWN-THREE.\n\nSHOWN-FOUR, its second paragraph.", True),
    ("{eval}`only.not_made` HIDDEN-THREE.", False),
    ("{eval}`x` SHOWN-FIVE: a cell that opens with another value.", True),
]


def _word(source: str) -> str:
    """The cell's own word (HIDDEN-ONE, SHOWN-TWO ...)."""
    return next(w.strip(":.,") for w in source.split() if w.strip(":.,").isupper() and "-" in w)


def _notebook(path: Path, cells=CELLS) -> Path:
    import nbformat

    nb = nbformat.v4.new_notebook()
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nb.cells = [nbformat.v4.new_markdown_cell("# Stages\n\nALWAYS: the opening paragraph."),
                nbformat.v4.new_code_cell("from labkit import display\n\nonly = display.only(recorded=False, made=True)\n"
                                          "x = display.Text('forty')")]
    nb.cells += [nbformat.v4.new_markdown_cell(source) for source, _ in cells]
    nbformat.write(nb, path)
    return path


def _build(folder: Path) -> subprocess.CompletedProcess:
    config = {"title": "stages", "only_build_toc_files": True,
              "execute": {"execute_notebooks": "inline", "stderr_output": "warn"},
              "sphinx": {"local_extensions": {"stages": str(ROOT / "book" / "_ext")},
                         "config": {"nb_eval_name_regex": r"^[A-Za-z_][A-Za-z0-9_]*(\.[A-Za-z_][A-Za-z0-9_]*)*$"}}}
    (folder / "_config.yml").write_text(json.dumps(config), encoding="utf-8")  # JSON is YAML
    (folder / "_toc.yml").write_text("format: jb-book\nroot: index\n", encoding="utf-8")
    return subprocess.run([str(Path(sys.executable).parent / "jupyter-book"), "build", str(folder), "-n", "-W",
                           "--keep-going"], capture_output=True, text=True, cwd=folder, timeout=300)


def _page_text(folder: Path) -> str:
    from bs4 import BeautifulSoup

    page = BeautifulSoup((folder / "_build" / "html" / "index.html").read_text(encoding="utf-8"), "html.parser")
    return page.select_one("article").get_text(" ")


@pytest.mark.book
def test_the_page_leaves_out_the_cells_of_the_other_case(tmp_path):
    _notebook(tmp_path / "index.ipynb")
    result = _build(tmp_path)
    assert result.returncode == 0, result.stdout[-2000:] + result.stderr[-2000:]
    text = _page_text(tmp_path)
    for source, shown in CELLS:
        assert (_word(source) in text) is shown, _word(source)
    assert "ALWAYS" in text and "SHOWN-FOUR" in text and "forty" in text
    assert "A section for this case" in text and "A section for the other case" not in text
    from bs4 import BeautifulSoup

    page = BeautifulSoup((tmp_path / "_build" / "html" / "index.html").read_text(encoding="utf-8"), "html.parser")
    assert not [p for p in page.select("article p") if not p.get_text().strip()], "an empty paragraph is left"


@pytest.mark.book
def test_a_hidden_marker_that_does_not_open_its_cell_fails_the_build(tmp_path):
    _notebook(tmp_path / "index.ipynb", [("A sentence, then {eval}`only.not_made` the marker.", False)])
    result = _build(tmp_path)
    assert result.returncode != 0
    assert "must open its Markdown cell" in result.stdout + result.stderr


@pytest.mark.book
def test_jupyterlab_after_run_all_hides_the_cells_the_page_leaves_out(tmp_path):
    from browser import chromium, jupyterlab, run_all

    notebook = _notebook(tmp_path / "stages.ipynb")
    with chromium() as browser, jupyterlab([notebook], tmp_path / "lab") as url:
        shown = run_all(browser, url, [notebook.name])[notebook.name]
    assert not shown["errors"], shown["errors"]
    text = shown["text"]
    assert "ALWAYS" in text and "forty" in text
    for source, shown in CELLS:
        assert (_word(source) in text) is shown, _word(source)
