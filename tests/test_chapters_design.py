"""Chapters 1-5 do the design in view, and say what holds for the lab they are computed for.

- each chapter, executed, shows a code cell (not hidden) that prints with ``display.same`` that the
  values of its own step equal what ``lab`` computed;
- chapter 1 for a lab that gives A and B: it reads the step test they match (it does not say the
  lab names none), its figure has that step test, and its tables compare three plants, not one;
- chapter 4 shows the double pole's rise and settling with numbers ({eval}s). (Chapter 3's
  cancellation is held as a fact against the closed-loop transfer functions in tests/test_design_facts.py.)
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
DATA = ROOT / "data"

#: Per chapter: the lab values its shown step is checked against.
STEPS = {
    "01_curve_fit": ("lab.A", "lab.B"),
    "02_discretisation": ("lab.plant.z1", "lab.plant.a", "lab.plant.gv"),
    "03_ragazzini": ("lab.inner.",),
    "04_root_locus": ("lab.outer.K_break", "lab.outer.z_break"),
    "05_block_diagram": ("lab.outer.z_break", "lab.linear"),
}


def cells(chapter: str) -> list[dict]:
    return json.loads((BOOK / f"{chapter}.ipynb").read_text(encoding="utf-8"))["cells"]


def source(cell: dict) -> str:
    return "".join(cell["source"])


@pytest.mark.book
@pytest.mark.xdist_group("stages")
@pytest.mark.parametrize("chapter", sorted(STEPS))
def test_each_chapter_shows_its_step_equal_to_the_labs(chapter, given_335, monkeypatch):
    """Executed for a lab: a cell the book shows prints each value it computed equal to lab's (display.same)."""
    from test_lab_stages_chapters import execute

    _, outputs = execute(chapter, given_335, monkeypatch)
    checked = STEPS[chapter]
    shown = ["".join(o.get("text", "") for o in c["outputs"] if o.get("output_type") == "stream")
             for c in outputs if not c["metadata"].get("tags")]
    step = next((s for s in shown if all(name in s for name in checked)), None)
    assert step is not None, f"{chapter}: no shown cell prints {checked} equal to lab's"
    assert "\u2260" not in step, step  # ≠: a value of the chapter's own step differs from lab's


def test_chapter_4_quantifies_what_it_asserts():
    text = "\n".join(source(c) for c in cells("04_root_locus") if c["cell_type"] == "markdown")
    for name in ("zeta", "overshoot", "rise", "settle", "rise_taus", "settle_taus"):
        assert f"{{eval}}`{name}`" in text, name


# ---------------------------------------------------------------- executed for a lab that gives A and B
@pytest.mark.book
@pytest.mark.xdist_group("stages")
def test_chapter_1_with_A_and_B_given_reads_the_step_test_they_match(given_335, monkeypatch):
    from test_lab_stages_chapters import execute

    text, outputs = execute("01_curve_fit", given_335, monkeypatch)
    assert "ROT335.M, the step test the given A and B match" in text
    assert "names no step test" not in text and "no step test:" not in text
    tables = [o["data"]["text/markdown"] for c in outputs for o in c["outputs"] if "text/markdown" in o.get("data", {})]
    fits = next(t for t in tables if t.startswith("| plant |"))
    assert [line.split(" | ")[0] for line in fits.splitlines()[2:]] == [
        "| A and B given (used)", "| graphical reading", "| least squares"]
    choice = next(t for t in tables if t.startswith("| quantity |"))
    assert choice.splitlines()[0].count("|") - 1 == 1 + 3 + 2  # the quantity, three plants, two changes
    assert "This lab has 3 plants" in text and "one plant only" not in text
    printed = "".join(o.get("text", "") for c in outputs for o in c["outputs"] if o.get("output_type") == "stream")
    assert re.search(r"^A = \d+ counts/s/V = lab\.A$", printed, re.M), printed
