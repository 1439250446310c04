"""Chapters 1-5 do the design in view, and say what holds for the lab they are computed for.

- each chapter performs its own step in a code cell the book shows (not hidden), with the chain's
  public functions, and prints with ``display.same`` that it equals what ``lab`` computed;
- chapter 1 for a lab that gives A and B: it reads the step test they match (it does not say the
  lab names none), its figure has that step test, and its tables compare three plants, not one;
- chapter 3 states the cancellation the right way round (tests/test_design_facts.py holds the
  fact against the closed-loop transfer functions);
- chapters 4 and 5 show the double pole's rise and settling with numbers, and chapter 4 says its
  stability margin is the linear model's.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"
DATA = ROOT / "data"

#: Per chapter: the chain's public calls its shown step makes, and the lab values it checks against.
STEPS = {
    "01_curve_fit": (("fit_step(",), ("lab.A", "lab.B")),
    "02_discretisation": (("velocity_plant(", "control.c2d(", "zoh_check("), ("lab.plant.z1", "lab.plant.a", "lab.plant.gv")),
    "03_ragazzini": (("ragazzini(",), ("lab.inner.",)),
    "04_root_locus": (("outer_loop(", "root_locus(", "gain_at("), ("lab.outer.K_break", "lab.outer.z_break")),
    "05_block_diagram": (("control.feedback(", "simulate_linear("), ("lab.outer.z_break", "lab.linear")),
}


def cells(chapter: str) -> list[dict]:
    return json.loads((BOOK / f"{chapter}.ipynb").read_text(encoding="utf-8"))["cells"]


def source(cell: dict) -> str:
    return "".join(cell["source"])


@pytest.mark.parametrize("chapter", sorted(STEPS))
def test_each_chapter_does_its_step_in_a_cell_the_book_shows(chapter):
    calls, checked = STEPS[chapter]
    shown = [source(c) for c in cells(chapter) if c["cell_type"] == "code" and not c["metadata"].get("tags")]
    assert shown, f"{chapter}: no code cell the book shows"
    step = next((s for s in shown if all(call in s for call in calls)), None)
    assert step is not None, f"{chapter}: no shown cell calls {calls}"
    assert "display.same(" in step and all(name in step for name in checked), f"{chapter}: the step is not checked"
    # the chapter's numbers come from its own step, not from lab's (so that editing the step shows)
    code = [source(c) for c in cells(chapter) if c["cell_type"] == "code"]
    later = "\n".join(code[code.index(step) + 1:])
    if chapter != "05_block_diagram":  # chapter 5 closes the lab's loop itself: its values are lab's
        assert not re.search(r"display\.(values|equations)\(lab\)", later), chapter


def test_chapter_3_says_what_the_cancelled_pole_does():
    text = "\n".join(source(c) for c in cells("03_ragazzini") if c["cell_type"] == "markdown")
    assert "excites it in neither the drive nor the speed" in text
    assert "hidden from the speed" not in text and "still there in the drive" not in text
    assert "G_v\\,(1 - F)" in text and "{eval}`slower`" in text


def test_chapter_4_quantifies_what_it_asserts():
    text = "\n".join(source(c) for c in cells("04_root_locus") if c["cell_type"] == "markdown")
    for name in ("zeta", "overshoot", "rise", "settle", "rise_taus", "settle_taus"):
        assert f"{{eval}}`{name}`" in text, name
    assert "fair guide" not in text and "belongs to the linear model" in text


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
