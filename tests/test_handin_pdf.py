"""The hand-in PDF (``make pdf``), read back as a reader of the paper gets it.

Two hand-ins are printed, each once:

- the report of the book that ``make test`` has just built (the configured lab), with the
  workbook's pages after it as the appendix: its text (``pdftotext``) holds K as typed into the
  rig, each Part's verdict, numbered captions and tables, page numbers that the title page's
  contents agree with, and nothing of the screen (no sidebar, search, buttons, code, solutions,
  raw LaTeX or labels); its fonts are all embedded (``pdffonts``); the report is at most 20 A4
  pages (``pdfinfo``);
- a student's report, built alone into a temporary folder for a lab whose runs are not recorded
  yet, with a ``[student]`` table and two of its sections written: the build lists the sections
  still to write, the PDF (on Letter paper) has the student's name and the written words, and
  says which runs are to come.

Skips with a reason when the book is not built, or Chromium or poppler-utils are missing, unless
``CI`` or ``LABKIT_BOOK_CHECK`` is set: then those are failures.
"""

from __future__ import annotations

import html
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

from browser import CHROMIUM, ROOT, need

pytestmark = pytest.mark.book

HTML = ROOT / "_build" / "html"
REPORT_NB = ROOT / "book" / "12_report.ipynb"
#: What the screen has and paper must not: the theme's navigation and buttons, unrendered MyST or
#: LaTeX, a failed cell.
SCREEN_ONLY = ("Show code cell", "Hide code cell", "Skip to main content", "Search", "{eval}", "{numref}", "\\frac",
               "\\begin", "Traceback", "Click to show", "from labkit import")


def poppler(tool: str, *args: str) -> str:
    need(shutil.which(tool) is not None, f"{tool} not found; install poppler-utils (apt-get install poppler-utils)")
    return subprocess.run([tool, *args], capture_output=True, text=True, check=True).stdout


def pdf_text(pdf: Path, first: int | None = None, last: int | None = None, layout: bool = False) -> str:
    """The PDF's text, pages ``first`` to ``last`` (1-based), with plain minus signs and quotes; whitespace runs
    made one space unless ``layout``."""
    pages = [*(["-f", str(first)] if first else []), *(["-l", str(last)] if last else [])]
    text = poppler("pdftotext", *pages, *(["-layout"] if layout else []), str(pdf), "-")
    text = text.translate(str.maketrans({"\u2212": "-", "\u2018": "'", "\u2019": "'", "\u201c": '"', "\u201d": '"'}))
    return text if layout else " ".join(text.split())


def labels() -> set[str]:
    """Every label the book's notebooks define: figures, tables, equations, exercises, targets."""
    found: set[str] = set()
    for path in sorted((ROOT / "book").glob("*.ipynb")):
        for cell in json.loads(path.read_text(encoding="utf-8"))["cells"]:
            source = "".join(cell["source"])
            name = cell.get("metadata", {}).get("mystnb", {}).get("figure", {}).get("name")
            found |= {name} if name else set()
            found |= set(re.findall(r"^:(?:name|label):\s*(\S+)", source, re.M))
            found |= set(re.findall(r"\$\$\s*\(([\w-]+)\)", source))
    return found


def report_figures() -> int:
    """The figures of the report notebook: figure directives (captioned cell outputs among them)."""
    cells = json.loads(REPORT_NB.read_text(encoding="utf-8"))["cells"]
    return sum(len(re.findall(r"^(?:`{3,}|:{3,})\{figure\}", "".join(c["source"]), re.M))
               for c in cells if c["cell_type"] == "markdown")


def chromium_present() -> None:
    need(Path(CHROMIUM).is_file() or shutil.which(CHROMIUM) is not None, f"Chromium not found at {CHROMIUM}")


# ================================================================== the book make test built

@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """The configured lab's hand-in, with the appendix (one print)."""
    from labkit.handin import make_handin

    need((HTML / "book" / "12_report.html").is_file(), "the book is not built; run `make book` first")
    chromium_present()
    return make_handin(HTML, tmp_path_factory.mktemp("handin") / "report.pdf", appendix=True)


@pytest.mark.xdist_group("handin")
def test_the_report_holds_the_rigs_numbers_the_verdicts_and_numbered_captions(shipped):
    from labkit import display
    from labkit.lab import Lab

    lab = Lab.load()
    text = pdf_text(shipped.path, 1, shipped.report_pages)
    typed = display.values(lab)
    def plain(name: str) -> str:  # as pdf_text writes it: the minus sign plain
        return getattr(typed, name).bare.replace("\u2212", "-")

    for name in ("a1", "a2", "c0", "c1"):
        assert plain(name) in text, f"{name} = {plain(name)} is not in the report"
    row = " ".join(plain(name) for name in ("a1", "a2", "c0", "c1", "K"))
    assert row in text, f"the numbers typed into the rig ({row}) are not in the report's table"
    for part in (lab.part_a, lab.part_b):
        verdict = f"The run was {'' if part.made_with_design else 'not '}made with this design."
        assert f"Part {part.name}" in text and verdict in text, f"Part {part.name}: {verdict!r} is not in the report"
    captions = [int(n) for n in re.findall(r"\bFig\. (\d+) (?=[A-Z])", text)]
    assert captions == list(range(1, report_figures() + 1)), f"figure captions numbered {captions}"
    assert re.search(r"\bTable 1 The numbers typed into the rig", text)


@pytest.mark.xdist_group("handin")
def test_nothing_of_the_screen_is_printed(shipped):
    text = pdf_text(shipped.path)
    for bad in SCREEN_ONLY:
        assert bad not in text, f"{bad!r} is in the PDF"
    raw = sorted(label for label in labels() if re.search(rf"(?<![\w-]){re.escape(label)}(?![\w-])", text))
    assert not raw, f"raw labels in the PDF: {raw}"


@pytest.mark.xdist_group("handin")
def test_no_exercise_solution_is_printed(shipped):
    source = (HTML / "book" / "09_your_lab.html").read_text(encoding="utf-8")
    solutions = re.findall(r'<div class="solution[^"]*"[^>]*>.*?<section id="solution-content">(.*?)</section>',
                           source, re.S)
    assert solutions, "chapter 9 has no solutions: the check would prove nothing"
    text = pdf_text(shipped.path)
    for solution in solutions:
        words = " ".join(html.unescape(re.sub(r"<[^>]+>|\\\(.*?\\\)", " ", solution)).split())
        sentence = next(s for s in re.split(r"(?<=[.:]) ", words) if len(s) > 40 and "$" not in s)
        assert sentence[:60] not in text, f"a solution is printed: {sentence[:60]!r}"


@pytest.mark.xdist_group("handin")
def test_the_pdf_is_printed_offline(shipped):
    assert shipped.blocked == (), f"the book asked for files outside itself: {shipped.blocked[:3]}"


@pytest.mark.xdist_group("handin")
def test_every_font_is_embedded(shipped):
    rows = poppler("pdffonts", str(shipped.path)).splitlines()[2:]
    assert rows, "pdffonts lists no fonts"
    # the columns: name type encoding emb sub uni object ID; the name may be "[none]" (Type 3)
    not_embedded = [row for row in rows if row.split()[-5] != "yes"]
    assert not not_embedded, f"fonts not embedded: {not_embedded}"


@pytest.mark.xdist_group("handin")
def test_the_report_fits_20_a4_pages_and_the_chapters_follow_as_the_appendix(shipped):
    info = poppler("pdfinfo", str(shipped.path))
    assert re.search(r"Page size:\s+[\d.]+ x [\d.]+ pts \(A4\)", info), info
    assert int(re.search(r"Pages:\s+(\d+)", info).group(1)) == shipped.pages
    assert shipped.report_pages <= 20, f"the report is {shipped.report_pages} A4 pages"
    assert shipped.pages > shipped.report_pages, "no appendix"
    appendix = pdf_text(shipped.path, shipped.report_pages + 1)
    from test_notebooks_clean import chapter_numbers

    for stem, number in chapter_numbers().items():
        cells = json.loads((ROOT / "book" / f"{stem}.ipynb").read_text(encoding="utf-8"))["cells"]
        title = re.search(r"^# (.+)$", "".join(cells[0]["source"]), re.M).group(1)
        assert f"{number}. {title}" in appendix, f"chapter {number} ({title}) is not in the appendix"


@pytest.mark.xdist_group("handin")
def test_the_pages_are_numbered_and_the_contents_give_the_page_each_section_starts_on(shipped):
    contents = re.findall(r"^\s*(\d+(?:\.\d+)?\. .+?)\s{2,}(\d+)\s*$", pdf_text(shipped.path, 1, 1, layout=True), re.M)
    assert len(contents) >= 9, contents
    for heading, page in contents:
        index = int(page) + 1  # the title page is not numbered; the page after it is 1
        lines = [line.strip() for line in pdf_text(shipped.path, index, index, layout=True).splitlines() if line.strip()]
        assert heading in (" ".join(lines)), f"{heading!r} is not on the page numbered {page}"
        assert lines[-1] == page or lines[-1].endswith(f" {page}"), f"page {index} is numbered {lines[-1]!r}"


# ================================================================== a student's report, alone

#: A lab on the shipped step tests, whose runs are not recorded yet, with a [student] table (no group).
STUDENT_LAB = """\
[design]
step_file = "{data}/ROT445.M"
sample_time = 0.008
tau = 0.041
gear_ratio = 38.4

[part_a]
run_file = "A_MINE.M"
arm_mm = 445

[part_b]
run_file = "B_MINE.M"
step_file = "{data}/ROT335.M"
arm_mm = 335

[student]
name = "Ada Lovelace"
student_number = "z1234567"
bench = "7"
date = 2026-05-14
"""

#: Two sections the student has written (the box replaced by their text).
WRITTEN = {
    "the introduction": "An arm that must stop where it is told needs to know where it is: my own introduction.",
    "the conclusion": "The speed loop met its time constant, and my own conclusion follows from the runs.",
}


def written_report(target: Path) -> None:
    """The report notebook with the boxes of WRITTEN replaced by the student's words."""
    nb = json.loads(REPORT_NB.read_text(encoding="utf-8"))
    done = set()
    for cell in nb["cells"]:
        source = "".join(cell["source"])
        for title, words in WRITTEN.items():
            if f"To write: {title}\n" in source:
                cell["source"] = [words]
                done.add(title)
    assert done == set(WRITTEN), f"no box for {set(WRITTEN) - done}"
    target.write_text(json.dumps(nb), encoding="utf-8")


@pytest.fixture(scope="module")
def student(tmp_path_factory):
    """(build output, the CLI's run, the PDF) of the student's report built alone, printed on Letter."""
    chromium_present()
    tmp = tmp_path_factory.mktemp("student-report")
    lab = tmp / "lab.toml"
    lab.write_text(STUDENT_LAB.format(data=(ROOT / "data").as_posix()), encoding="utf-8")
    project = tmp / "project"
    shutil.copytree(ROOT / "book" / "_ext", project / "book" / "_ext", ignore=shutil.ignore_patterns("__pycache__"))
    written_report(project / "book" / "12_report.ipynb")
    config = yaml.safe_load((ROOT / "_config.yml").read_text(encoding="utf-8"))
    # built alone, the report's links to the chapters have no page to go to
    config["sphinx"]["config"]["suppress_warnings"] = ["ref.doc"]
    (project / "_config.yml").write_text(yaml.safe_dump(config), encoding="utf-8")
    (project / "_toc.yml").write_text("format: jb-book\nroot: book/12_report\n", encoding="utf-8")
    env = dict(os.environ, LABKIT_CONFIG=str(lab))
    build = subprocess.run([sys.executable, str(project / "book" / "_ext" / "build.py"), "--jobs", "1", str(project),
                            "--builder", "html", "-n", "-W", "--keep-going"],
                           cwd=project, env=env, capture_output=True, text=True, timeout=600)
    assert build.returncode == 0, build.stdout[-3000:] + build.stderr[-2000:]
    pdf = tmp / "out" / "report.pdf"
    run = subprocess.run([sys.executable, "-m", "labkit.handin", "--html", str(project / "_build" / "html"),
                          "--out", str(pdf), "--paper", "letter"],
                         cwd=tmp, env=env, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    return build.stdout, run, pdf, project / "_build" / "html"


@pytest.mark.xdist_group("handin-student")
def test_the_build_lists_the_sections_still_to_write(student):
    build_log, run, _, _ = student
    assert "\nreport book/12_report: 3 section(s) still to write: 2 Aim; 6 Part A; 7 Part B (" in build_log
    assert "handin: still to write: 2. Aim; 6. Part A; 7. Part B" in run.stdout


@pytest.mark.xdist_group("handin-student")
def test_make_pdf_says_where_it_wrote_the_pdf_and_which_runs_are_to_come(student):
    _, run, pdf, _ = student
    assert f"handin: wrote {pdf} (" in run.stdout and pdf.is_file()
    assert "handin: runs still to come: Part A (A_MINE.M); Part B (B_MINE.M)" in run.stdout
    assert re.search(r"Page size:\s+612 x 792 pts \(letter\)", poppler("pdfinfo", str(pdf)))


@pytest.mark.xdist_group("handin-student")
def test_the_students_pdf_has_their_name_their_words_and_the_runs_to_come(student):
    _, _, pdf, _ = student
    title = pdf_text(pdf, 1, 1)
    for line in ("Name: Ada Lovelace", "Student number: z1234567", "Bench: 7", "Date: 2026-05-14"):
        assert line in title, f"{line!r} is not on the title page"
    assert "Group" not in title, "a [student] key the lab file leaves out is on the title page"
    text = pdf_text(pdf)
    for title_words, words in WRITTEN.items():
        assert words in text, f"{title_words}: the student's words are not printed as written"
        assert f"To write: {title_words}" not in text
    assert "To write: the aim" in text and "To write: Part A" in text
    for part, run in (("part_a", "A_MINE.M"), ("part_b", "B_MINE.M")):
        assert f"The run, {run} (the lab file's [{part}] run_file), is still to come" in text
    assert "The run was made with this design" not in text and "The run was not made" not in text
    assert "Ada Lovelace, z1234567" in pdf_text(pdf, 2, 2), "the pages' footer does not name the student"


@pytest.mark.xdist_group("handin-student")
def test_a_book_built_from_another_lab_is_refused(student, monkeypatch, capsys, tmp_path):
    from labkit.handin import main

    *_, html_dir = student
    monkeypatch.delenv("LABKIT_CONFIG", raising=False)  # the shipped lab, not the student's
    assert main(["--html", str(html_dir), "--out", str(tmp_path / "x.pdf")]) == 2
    err = capsys.readouterr().err.strip()
    assert "the book was built from the lab file" in err and "\n" not in err
    assert not (tmp_path / "x.pdf").exists()
