"""Another student's lab rebuilds the whole book with that student's numbers, in both renderers.

The book is built once (into a temporary folder) with ``LABKIT_CONFIG`` pointing at a lab with
another design arm, sample time, time constant and fit, whose Part B is on yet another arm, and
whose runs were not made with its design. Every page must then show that student's design (as
the lab pipeline computes it), and every chapter whose shown cells depend on the lab's case
(``CASE_CHAPTERS``, those with a ``display.only`` marker) must show in JupyterLab what its page shows.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

from browser import PART_CHAPTER_WORDS, ROOT, chromium, need, open_pages, page_words, toc_pages
from labkit.config import lab_text
from test_jupyterlab import CASE_CHAPTERS, DESIGN_NUMBERS, check_chapters

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("student")]

#: The design on the 335 mm arm with a faster sample and loop, fitted by least squares; Part A on
#: that arm, Part B on the 445 mm arm. The shipped runs were made at 8 ms with the report's
#: controller, so neither is "made with this design".
DATA = ROOT / "data"
STUDENT_LAB = {"design": {"step_file": DATA / "ROT335.M", "sample_time": 0.005, "tau": 0.030, "gear_ratio": 38.4,
                          "fit": "lsq"},
               "part_a": {"run_file": DATA / "B_VIRTUAL.M", "arm_mm": 335},
               "part_b": {"run_file": DATA / "A_VIRTUAL.M", "step_file": DATA / "ROT445.M", "arm_mm": 445}}


@pytest.fixture(scope="module")
def student(tmp_path_factory) -> tuple[Path, Path]:
    """(the student's lab file, the html folder of the book built for it)."""
    need((ROOT / "_build" / "html" / "index.html").is_file() or bool(os.environ.get("LABKIT_BOOK_CHECK")),
         "the book is not built; run `make book` first")
    tmp = tmp_path_factory.mktemp("student")
    lab = tmp / "lab.toml"
    lab.write_text(lab_text(**STUDENT_LAB), encoding="utf-8")  # lab_text: lab_toml is a test's fixture, not a module's
    out = tmp / "book"
    build = subprocess.run(
        [sys.executable, str(ROOT / "book" / "_ext" / "build.py"), "--jobs", "2", str(ROOT), "--path-output", str(out),
         "--builder", "html", "-n", "-W", "--keep-going"],
        cwd=ROOT, env=dict(os.environ, LABKIT_CONFIG=str(lab)), capture_output=True, text=True, timeout=900,
    )
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-2000:]
    return lab, out / "_build" / "html"


def test_the_students_book_shows_the_students_design(student):
    from labkit import display
    from labkit.lab import Lab

    lab_file, html = student
    lab = Lab.load(lab_file)
    shipped = display.values(Lab.load(ROOT / "data" / "lab.toml"))
    v = display.values(lab)
    with chromium() as browser:
        pages = toc_pages()
        texts = {page: report["text"].replace("\u2212", "-")
                 for page, report in zip(pages, open_pages(browser, [html / f"{page}.html" for page in pages]))}
    everything = " ".join(texts.values())
    for name in ("T", "tau", "zp", "c0", "c1", "a1", "a2", "K", "zb"):
        ours, theirs = (getattr(x, name).bare.replace("\u2212", "-") for x in (v, shipped))  # as the text is read
        assert ours != theirs, f"{name} is the same in both labs; the check would prove nothing"
        assert ours in everything, f"{name} = {ours} of the student's lab is on no page"
    for part in (lab.part_a, lab.part_b):
        assert not part.made_with_design
    assert "The run was not made with this design" in everything
    for page in ("book/06_part_a", "book/07_part_b"):
        assert page_words((html / f"{page}.html").read_text(encoding="utf-8")) <= PART_CHAPTER_WORDS, page


def test_the_students_chapters_in_jupyterlab_show_what_their_pages_show(student, tmp_path):
    lab_file, html = student
    problems, seen = check_chapters(html, lab_file, tmp_path, CASE_CHAPTERS)
    assert not problems, "\n".join(problems)
    assert seen == set(DESIGN_NUMBERS), f"design numbers no page shows: {sorted(set(DESIGN_NUMBERS) - seen)}"
