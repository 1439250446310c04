"""A LabkitError in a notebook shows as its one line, and the cell still fails.

Three readers run the chapters: JupyterLab (a kernel's error output, which it shows as the
output's ``traceback`` lines), nbmake in CI and the book's build (both fail on a cell whose
execution reply is an error). Each is checked on a small notebook whose cell makes a
mistake in the lab's values, ``Lab.load(tau=-1)``.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.book

ROOT = Path(__file__).resolve().parents[1]
MISTAKE = "from labkit import Lab\nlab = Lab.load(tau=-1)"
MESSAGE = "LabkitError: Lab.load: tau=-1: expected a positive number"


def _notebook(path: Path, *sources: str) -> Path:
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(s) for s in sources])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbformat.write(nb, path)
    return path


def _env() -> dict[str, str]:
    # the kernel imports labkit from this tree, and the shipped lab, whatever LABKIT_CONFIG says
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    env.pop("LABKIT_CONFIG", None)
    return env


def test_in_a_kernel_the_error_is_one_line_and_the_cell_fails(tmp_path, monkeypatch):
    import nbclient
    import nbformat

    monkeypatch.delenv("LABKIT_CONFIG", raising=False)
    path = _notebook(tmp_path / "mistake.ipynb", MISTAKE, "print('the next cell runs')")
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(nb, timeout=120, allow_errors=True, resources={"metadata": {"path": str(tmp_path)}}).execute()
    (error,) = nb.cells[0].outputs  # what JupyterLab shows: the error output's traceback lines
    assert error.output_type == "error" and error.ename == "LabkitError"
    assert error.traceback == [MESSAGE]
    # the same cell, run as nbmake and the book run it (errors not allowed), stops the run
    nb = nbformat.read(path, as_version=4)
    with pytest.raises(nbclient.exceptions.CellExecutionError, match="tau=-1: expected a positive number"):
        nbclient.NotebookClient(nb, timeout=120, resources={"metadata": {"path": str(tmp_path)}}).execute()
    assert not nb.cells[1].get("outputs"), "the cell after the failing one must not run"


def test_other_errors_keep_their_traceback(tmp_path, monkeypatch):
    """Only the package's one error class for users' mistakes is shortened: a bug still shows where it is."""
    import nbclient
    import nbformat

    monkeypatch.delenv("LABKIT_CONFIG", raising=False)
    path = _notebook(tmp_path / "bug.ipynb", "import labkit\ndef f():\n    return 1 / 0\nf()")
    nb = nbformat.read(path, as_version=4)
    nbclient.NotebookClient(nb, timeout=120, allow_errors=True, resources={"metadata": {"path": str(tmp_path)}}).execute()
    (error,) = nb.cells[0].outputs
    assert error.ename == "ZeroDivisionError" and len(error.traceback) > 1


def test_nbmake_fails_on_the_cell_and_shows_the_one_line(tmp_path):
    path = _notebook(tmp_path / "mistake.ipynb", MISTAKE)
    run = subprocess.run([sys.executable, "-m", "pytest", "--nbmake", "-p", "no:cacheprovider", "-q", str(path)],
                         cwd=tmp_path, env=_env(), capture_output=True, text=True, timeout=300)
    assert run.returncode == 1, run.stdout[-2000:]
    assert MESSAGE in run.stdout
    assert "Traceback (most recent call last)" not in run.stdout


_MINI_CONFIG = """\
title: mini
execute:
  execute_notebooks: inline
  timeout: 120
  allow_errors: false
"""


def test_a_book_whose_chapter_makes_the_mistake_fails_to_build(tmp_path):
    """Jupyter Book 1 with the project's execution settings (inline, errors not allowed), -W as make book."""
    book = tmp_path / "mini"
    book.mkdir()
    (book / "_config.yml").write_text(_MINI_CONFIG, encoding="utf-8")
    (book / "_toc.yml").write_text("format: jb-book\nroot: intro\n", encoding="utf-8")
    _notebook(book / "intro.ipynb", MISTAKE)
    jb = Path(sys.executable).with_name("jupyter-book")
    run = subprocess.run([str(jb), "build", str(book), "-W", "-n", "--keep-going"], cwd=tmp_path, env=_env(),
                         capture_output=True, text=True, timeout=600)
    assert run.returncode != 0, run.stdout[-2000:]
    assert "CellExecutionError" in run.stdout + run.stderr


def test_in_jupyterlab_the_error_shows_as_one_line(tmp_path, monkeypatch):
    """The project's JupyterLab, Run All on a notebook that makes the mistake: one line, and Run All stops."""
    from browser import chromium, jupyterlab, run_all

    monkeypatch.delenv("LABKIT_CONFIG", raising=False)
    nb = _notebook(tmp_path / "mistake.ipynb", MISTAKE, "print('the next cell runs')")
    # An ordinary kernel, as `make lab` starts it. In a warm one the mistake fails within milliseconds of Run All,
    # and once in five whole-suite runs (none in ten of this test alone, idle or loaded) the next cell ran: ipykernel
    # aborts only the requests it has when a cell fails, and the next cell's may not have reached it yet. (ipykernel 7
    # always runs its shell channel thread, and then does not read stop_on_error_timeout, which would widen that window.)
    with jupyterlab([nb], tmp_path / "lab", warm=False) as url, chromium() as browser:
        report = run_all(browser, url, ["mistake.ipynb"], timeout_s=180)["mistake.ipynb"]
    assert [e.strip() for e in report["errors"]] == [MESSAGE]
    assert "the next cell runs" not in report["text"]
