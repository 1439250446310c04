"""The hand-in PDF (``make pdf``), read back as a reader of the paper gets it.

Three hand-ins are printed, each once:

- the report of the book that ``make test`` has just built (the configured lab), printed as a
  draft (the shipped lab file has no ``[student]`` table) with the workbook's pages after it as
  the appendix: its text (``pdftotext``) holds K as typed into the rig, each Part's verdict,
  numbered captions and tables, page numbers that the title page's contents agree with, the
  draft's mark on every page, and nothing of the screen (no sidebar, search, buttons, code,
  solutions, raw LaTeX or labels); its fonts are all embedded (``pdffonts``); the report is at
  most 14 A4 pages (``pdfinfo``);
- a student's report, built alone into a temporary folder for a lab whose runs are not recorded
  yet (a fitted step test), with a ``[student]`` table and two of its sections written: the build
  lists the sections still to write, and the PDF (on Letter paper) has the student's name and the
  written words, and says which runs are to come;
- a held-out style report, built alone for a lab that gives A and B (no step test for its design)
  and whose runs were made with another controller than its lab file's, printed with a plain
  ``python -m labkit.tools.handin`` (no ``LABKIT_CONFIG``: the book's own lab is printed).

Each of the last two, and the shipped one, is read as the lecturer reads it: the original
report's numbering (numbered equations referred to by number, numbered captioned tables, Part
B's own plant, one row per set-point step and signal in each Part's table), every file the report
was computed from with its digest's prefix, a declaration that claims only what the student wrote
and a mark on each section the workbook wrote, no instruction or sentence of another case, and
every figure across at least 80 % of the text width (measured on the printed page, from the
PDF's content streams).

Skips with a reason when the book is not built, or Chromium or poppler-utils are missing, unless
``CI`` or ``LABKIT_BOOK_CHECK`` is set: then those are failures.
"""

from __future__ import annotations

import datetime
import html
import json
import os
import re
import shutil
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

import pytest
import yaml

from browser import CHROMIUM, ROOT, need
from labkit.config import lab_text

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


def image_widths(pdf: Path) -> list[tuple[int, float]]:
    """Each image drawn on the PDF's pages: (page, width in points), from the transformation in force
    where the page's content stream paints it (``Do``)."""
    from pypdf import PdfReader

    found = []
    for number, page in enumerate(PdfReader(pdf).pages, start=1):
        resources = page.get("/Resources")
        xobjects = resources.get_object().get("/XObject", {}) if resources is not None else {}
        xobjects = xobjects.get_object() if hasattr(xobjects, "get_object") else xobjects

        def paint(op, args, cm, tm, number=number, xobjects=xobjects):
            if op == b"Do" and xobjects.get(args[0]) is not None \
                    and xobjects[args[0]].get_object().get("/Subtype") == "/Image":
                found.append((number, (cm[0] ** 2 + cm[1] ** 2) ** 0.5))

        page.extract_text(visitor_operand_before=paint)
    return found


def text_width_pt(pdf: Path) -> float:
    """The text width of the PDF's first page, points: the page less the print job's side margins."""
    from pypdf import PdfReader

    from labkit.tools.handin import MARGIN

    mm = 72.0 / 25.4
    side = sum(float(MARGIN[k].removesuffix("mm")) for k in ("left", "right"))
    return float(PdfReader(pdf).pages[0].mediabox.width) - side * mm


#: Sentences and words that belong to no printed report: instructions, and another stage's words.
NEVER_PRINTED = ("until the run is recorded", "[student]", "add one")


def report_notebook_sections() -> dict[str, bool]:
    """The report notebook's sections whose author is plain from their source: the title of each one
    the workbook writes (the "Written by the workbook" note right under its heading) → True, and of
    each one the student writes (a "To write" box right under it) → False."""
    sources = ["".join(c["source"]) for c in json.loads(REPORT_NB.read_text(encoding="utf-8"))["cells"]
               if c["cell_type"] == "markdown"]
    found = {}
    for i, source in enumerate(sources):
        for heading in re.finditer(r"^#{2,3} (.+)\n*", source, re.M):
            after = source[heading.end():] or (sources[i + 1] if i + 1 < len(sources) else "")
            if after.startswith("```{admonition} Written by the workbook"):
                found[heading.group(1)] = True
            elif after.startswith("```{admonition} To write"):
                found[heading.group(1)] = False
    return found


def step_rows(part) -> tuple[list[str], int]:
    """The set-point steps a Part's table has (as it labels them) and how many signals each has a row for:
    the run (once it is recorded), the linear simulation (Part B: on its own plant and on the design
    plant) and the virtual rig."""
    from labkit.display import step_label

    return [step_label(m) for m in part.steps.experiment], (1 if part.recorded else 0) + (3 if part.name == "B" else 2)


# ================================================================== the book make test built

@pytest.fixture(scope="module")
def shipped(tmp_path_factory):
    """The configured lab's hand-in, with the appendix (one print)."""
    from labkit.tools.handin import make_handin

    need((HTML / "book" / "12_report.html").is_file(), "the book is not built; run `make book` first")
    chromium_present()
    return make_handin(HTML, tmp_path_factory.mktemp("handin") / "report.pdf", appendix=True, draft=True)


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
        verdict = f"The run was {'' if part.made_with_design else 'not '}made with this design"
        assert f"Part {part.name}" in text and verdict in text, f"Part {part.name}: {verdict!r} is not in the report"
    captions = [int(n) for n in re.findall(r"\bFig\. (\d+) (?=[A-Z])", text)]
    assert captions == list(range(1, report_figures() + 1)), f"figure captions numbered {captions}"
    assert re.search(r"\bTable \d The numbers typed into the rig", text)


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
def test_the_report_fits_14_a4_pages_and_the_chapters_follow_as_the_appendix(shipped):
    info = poppler("pdfinfo", str(shipped.path))
    assert re.search(r"Page size:\s+[\d.]+ x [\d.]+ pts \(A4\)", info), info
    assert int(re.search(r"Pages:\s+(\d+)", info).group(1)) == shipped.pages
    assert shipped.report_pages <= 14, f"the report is {shipped.report_pages} A4 pages"
    assert shipped.pages > shipped.report_pages, "no appendix"
    appendix = pdf_text(shipped.path, shipped.report_pages + 1)
    from test_notebooks_clean import chapter_numbers

    for stem, number in chapter_numbers().items():
        cells = json.loads((ROOT / "book" / f"{stem}.ipynb").read_text(encoding="utf-8"))["cells"]
        title = re.search(r"^# (.+)$", "".join(cells[0]["source"]), re.M).group(1)
        assert f"{number}. {title}" in appendix, f"chapter {number} ({title}) is not in the appendix"


@pytest.mark.xdist_group("handin")
def test_a_draft_is_marked_as_such_on_every_page(shipped):
    from labkit.tools.handin import DRAFT_MARK

    assert shipped.draft
    for page in range(1, shipped.pages + 1):
        assert DRAFT_MARK in pdf_text(shipped.path, page, page), f"page {page} of the draft is not marked"


@pytest.mark.xdist_group("handin")
def test_the_pages_are_numbered_and_the_contents_give_the_page_each_section_starts_on(shipped):
    contents = re.findall(r"^\s*(\d+(?:\.\d+)?\. .+?)\s{2,}(\d+)\s*$", pdf_text(shipped.path, 1, 1, layout=True), re.M)
    assert len({heading for heading, _ in contents}) == len(contents), f"headings twice in the contents: {contents}"
    assert len(contents) >= 9, contents
    for heading, page in contents:
        index = int(page) + 1  # the title page is not numbered; the page after it is 1
        lines = [line.strip() for line in pdf_text(shipped.path, index, index, layout=True).splitlines() if line.strip()]
        assert heading in (" ".join(lines)), f"{heading!r} is not on the page numbered {page}"
        assert lines[-1] == page or lines[-1].endswith(f" {page}"), f"page {index} is numbered {lines[-1]!r}"


# ================================================================== a student's report, alone

#: A lab on the shipped step tests, fitted by least squares, whose runs are not recorded yet, with a
#: [student] table (no group).
DATA = ROOT / "data"
STUDENT_LAB = {"design": {"step_file": DATA / "ROT445.M", "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4,
                          "fit": "lsq"},
               "part_a": {"run_file": "A_MINE.M", "arm_mm": 445},
               "part_b": {"run_file": "B_MINE.M", "step_file": DATA / "ROT225.M", "arm_mm": 225},
               "student": {"name": "Ada Lovelace", "student_number": "z1234567", "bench": "7",
                           "date": datetime.date(2026, 5, 14)}}

#: A held-out style lab: A and B given (no step test for the design), another T and tau, and runs made
#: with another controller than this lab file's (the shipped virtual runs, each on its own arm).
HELD_OUT_LAB = {"design": {"A": 11686, "B": 0.1039, "sample_time": 0.008, "tau": 0.048, "gear_ratio": 38.4},
                "part_a": {"run_file": DATA / "B_VIRTUAL.M", "arm_mm": 335},
                "part_b": {"run_file": DATA / "A_VIRTUAL.M", "step_file": DATA / "ROT445.M", "arm_mm": 445},
                "student": {"name": "Katherine Johnson", "student_number": "z2222222"}}

#: Two sections the student has written (the box replaced by their text).
WRITTEN = {
    "the introduction": "An arm that must stop where it is told needs to know where it is: my own introduction.",
    "the conclusion": "The speed loop met its time constant, and my own conclusion follows from the runs.",
}


def written_report(target: Path, written: dict[str, str]) -> None:
    """The report notebook with the boxes of ``written`` replaced by the student's words."""
    nb = json.loads(REPORT_NB.read_text(encoding="utf-8"))
    done = set()
    for cell in nb["cells"]:
        source = "".join(cell["source"])
        for title, words in written.items():
            if f"To write: {title}\n" in source:
                cell["source"] = [words]
                done.add(title)
    assert done == set(written), f"no box for {set(written) - done}"
    target.write_text(json.dumps(nb), encoding="utf-8")


@dataclass(frozen=True)
class Alone:
    """A report built alone for a lab and printed with ``python -m labkit.tools.handin`` without ``LABKIT_CONFIG``."""

    lab: Path
    build_log: str
    run: subprocess.CompletedProcess
    pdf: Path
    html: Path


def build_alone(tmp: Path, sections: dict[str, dict], written: dict[str, str], *args: str) -> Alone:
    """Build the report alone (its lab, of ``sections``, in LABKIT_CONFIG) and print it as `make pdf` does after
    `make book`."""
    chromium_present()
    lab = tmp / "lab" / "lab.toml"
    lab.parent.mkdir()
    lab.write_text(lab_text(**sections), encoding="utf-8")  # lab_text: the fixtures that build are the module's
    project = tmp / "project"
    shutil.copytree(ROOT / "book" / "_ext", project / "book" / "_ext", ignore=shutil.ignore_patterns("__pycache__"))
    written_report(project / "book" / "12_report.ipynb", written)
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
    plain = {k: v for k, v in os.environ.items() if k != "LABKIT_CONFIG"}  # a plain `make pdf`
    run = subprocess.run([sys.executable, "-m", "labkit.tools.handin", "--html", str(project / "_build" / "html"),
                          "--out", str(pdf), *args], cwd=tmp, env=plain, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stdout + run.stderr
    return Alone(lab=lab, build_log=build.stdout, run=run, pdf=pdf, html=project / "_build" / "html")


@pytest.fixture(scope="module")
def student(tmp_path_factory) -> Alone:
    """The student's report (runs to come, two sections written), printed on Letter."""
    return build_alone(tmp_path_factory.mktemp("student-report"), STUDENT_LAB, WRITTEN, "--paper", "letter")


@pytest.fixture(scope="module")
def held_out(tmp_path_factory) -> Alone:
    """The held-out style report (A and B given, runs made with another controller), printed on A4."""
    return build_alone(tmp_path_factory.mktemp("held-out-report"), HELD_OUT_LAB, {})


@pytest.mark.xdist_group("handin-student")
def test_the_build_lists_the_sections_still_to_write(student):
    assert ("\nreport book/12_report: 3 section(s) still to write: 2 Aim; 6.2 Part A: Discussion; "
            "7.2 Part B: Discussion (") in student.build_log
    assert "handin: still to write: 2. Aim; 6.2. Part A: Discussion; 7.2. Part B: Discussion" in student.run.stdout


@pytest.mark.xdist_group("handin-student")
def test_make_pdf_says_which_lab_it_prints_where_it_wrote_the_pdf_and_which_runs_are_to_come(student):
    from labkit.display import path
    from labkit.lab.files import project_folder

    said = student.run.stdout.splitlines()
    shown = path(student.lab, project_folder(student.lab.parent.parent))  # as named from make pdf's folder
    assert said[0] == f"handin: printing the report of the book built from {shown} ...", said
    assert said[1].startswith(f"handin: wrote {student.pdf} (") and student.pdf.is_file()
    assert "handin: runs still to come: Part A (A_MINE.M); Part B (B_MINE.M)" in said
    assert re.search(r"Page size:\s+612 x 792 pts \(letter\)", poppler("pdfinfo", str(student.pdf)))


@pytest.mark.xdist_group("handin-student")
def test_the_students_pdf_has_their_name_their_words_and_the_runs_to_come(student):
    pdf = student.pdf
    title = pdf_text(pdf, 1, 1)
    for line in ("Name: Ada Lovelace", "Student number: z1234567", "Bench: 7", "Date: 2026-05-14"):
        assert line in title, f"{line!r} is not on the title page"
    assert "Group" not in title, "a [student] key the lab file leaves out is on the title page"
    text = pdf_text(pdf)
    for title_words, words in WRITTEN.items():
        assert words in text, f"{title_words}: the student's words are not printed as written"
        assert f"To write: {title_words}" not in text
    assert "To write: the aim" in text and "To write: Part A" in text
    for run in ("A_MINE.M", "B_MINE.M"):
        assert run in text, f"the run {run} to come is not named"
    assert not re.search(r"The run was (?:not )?made with this design", text), "a verdict on a run not recorded"
    assert "Ada Lovelace, z1234567" in pdf_text(pdf, 2, 2), "the pages' footer does not name the student"


@pytest.mark.xdist_group("handin-student")
def test_a_book_built_from_another_lab_than_labkit_config_names_is_refused(student, monkeypatch, capsys, tmp_path):
    from labkit.tools.handin import main

    monkeypatch.setenv("LABKIT_CONFIG", str(ROOT / "data" / "lab.toml"))  # the shipped lab, not the student's
    assert main(["--html", str(student.html), "--out", str(tmp_path / "x.pdf")]) == 2
    err = capsys.readouterr().err.strip()
    assert "the book was built from the lab file" in err and "\n" not in err
    assert not (tmp_path / "x.pdf").exists()


@pytest.mark.xdist_group("handin-held-out")
def test_a_book_out_of_date_against_its_lab_is_refused_with_one_line(held_out, monkeypatch, capsys, tmp_path):
    from labkit.tools.handin import main

    monkeypatch.delenv("LABKIT_CONFIG", raising=False)
    before = held_out.lab.read_text(encoding="utf-8")
    times = held_out.lab.stat()
    try:
        held_out.lab.write_text(before + "# changed after the build\n", encoding="utf-8")
        assert main(["--html", str(held_out.html), "--out", str(tmp_path / "x.pdf")]) == 2
    finally:
        held_out.lab.write_text(before, encoding="utf-8")
        os.utime(held_out.lab, ns=(times.st_atime_ns, times.st_mtime_ns))
    err = capsys.readouterr().err.strip()
    assert f"the book is out of date: {held_out.lab.resolve()} changed after it was built" in err and "\n" not in err
    assert not (tmp_path / "x.pdf").exists()


# ================================================================== the three reports, as the lecturer reads them

#: The three reports, each in the group of the tests that share its fixture (pytest-xdist's --dist loadgroup
#: runs a group on one worker): a report is built and printed once, not once on each worker.
GROUPS = {"shipped": "handin", "student": "handin-student", "held_out": "handin-held-out"}
REPORTS = [pytest.param(name, marks=pytest.mark.xdist_group(group)) for name, group in GROUPS.items()]
STUDENTS_REPORTS = [report for report in REPORTS if report.values[0] != "shipped"]


def printed(request, name: str) -> tuple[Path, Path, int]:
    """(the PDF, its lab file, the report's pages) of one of the three reports."""
    if name == "shipped":
        from labkit.config import config_path

        h = request.getfixturevalue("shipped")
        return h.path, config_path().resolve(), h.report_pages
    alone = request.getfixturevalue(name)
    return alone.pdf, alone.lab, int(re.search(r"Pages:\s+(\d+)", poppler("pdfinfo", str(alone.pdf))).group(1))


@pytest.mark.parametrize("name", REPORTS)
def test_the_equations_are_numbered_in_order_and_referred_to_by_number(request, name):
    pdf, _, pages = printed(request, name)
    layout = pdf_text(pdf, 1, pages, layout=True)
    tags = [int(n) for n in re.findall(r"\S\s{3,}\((\d+)\)\s*$", layout, re.M)]  # a number at the right of a display
    assert len(tags) >= 10 and tags == list(range(1, len(tags) + 1)), f"equations numbered {tags}"
    text = pdf_text(pdf, 1, pages)
    referred = [n for n in tags if text.count(f"({n})") > 1]  # written again besides its own number
    assert len(referred) >= 5, f"equations referred to by number: {referred}"


@pytest.mark.parametrize("name", REPORTS)
def test_the_tables_are_numbered_and_captioned(request, name):
    pdf, _, pages = printed(request, name)
    text = pdf_text(pdf, 1, pages)
    numbers = [int(n) for n in re.findall(r"\bTable (\d+) (?=[A-Z])", text)]
    assert numbers == [1, 2, 3, 4], f"table captions numbered {numbers}"


@pytest.mark.parametrize("name", REPORTS)
def test_part_b_has_its_own_plant_with_its_A_and_B(request, name):
    from labkit import display
    from labkit.lab import Lab

    pdf, lab_file, pages = printed(request, name)
    text = pdf_text(pdf, 1, pages)
    vb = display.values(Lab.load(lab_file).part_b.plant)
    assert re.search(r"Gv,B\s?\(z\) =", text), "Part B's plant G_v,B(z) is not in the report"
    for value in (vb.A, vb.B):
        assert str(value).replace("\u2212", "-") in text, f"Part B's {value} is not in the report"
    assert vb.g.bare.replace("\u2212", "-") in text, "Part B's plant's gain is not in its equation"


@pytest.mark.parametrize("name", REPORTS)
def test_each_parts_table_has_a_row_per_set_point_step_and_signal(request, name):
    from labkit.lab import Lab

    pdf, lab_file, pages = printed(request, name)
    layout = pdf_text(pdf, 1, pages, layout=True)
    lab = Lab.load(lab_file)
    for part, number, end in ((lab.part_a, 3, "6.2. Discussion"), (lab.part_b, 4, "7.2. Discussion")):
        start = layout.index(f"Table {number} Part {part.name}:")
        rows = layout[start:layout.index(end, start)]
        steps, signals = step_rows(part)
        assert len(steps) >= 5, f"Part {part.name}: {len(steps)} set-point steps; the check would prove little"
        for step in steps:
            found = len(re.findall(rf"^\s*{re.escape(step)}\s", rows, re.M))
            assert found == signals, f"Part {part.name}'s table has {found} rows for the step {step}, not {signals}"


@pytest.mark.parametrize("name", REPORTS)
def test_every_file_is_listed_with_its_size_and_digest_prefix(request, name):
    from labkit.lab import report_files
    from labkit.lab import Lab

    pdf, lab_file, pages = printed(request, name)
    lines = pdf_text(pdf, 1, pages, layout=True).splitlines()
    files = report_files(Lab.load(lab_file))
    assert len(files) >= 3
    for f in files:
        assert any(f.path.name in line and f.digest_prefix in line and str(f.size_bytes) in line for line in lines), \
            f"{f.path.name} ({f.size_bytes} bytes, {f.digest_prefix}) is not listed"


@pytest.mark.parametrize("name", REPORTS)
def test_the_declaration_claims_no_generated_text_and_the_workbooks_sections_are_marked(request, name):
    pdf, _, pages = printed(request, name)
    title = pdf_text(pdf, 1, 1)
    assert "my own work" in title, "the title page has no declaration"
    assert not re.search(r"(?:text|contents) of (?:this|the) report (?:is|are) my own", title, re.I)
    layout = [line.strip() for line in pdf_text(pdf, 2, pages, layout=True).splitlines() if line.strip()]
    sections = report_notebook_sections()
    assert any(sections.values()) and not all(sections.values())
    for heading, workbook in sections.items():
        at = [i for i, line in enumerate(layout) if re.fullmatch(rf"\d+(?:\.\d+)?\. {re.escape(heading)}", line)]
        assert at, f"the section {heading!r} is not printed"
        marked = [layout[i + 1].startswith("Written by the workbook") for i in at]
        assert marked == [workbook] * len(at), f"{heading!r}: marked as the workbook's {marked}, should be {workbook}"


@pytest.mark.parametrize("name", REPORTS)
def test_no_page_has_an_instruction_or_a_sentence_of_another_stage(request, name):
    pdf, _, pages = printed(request, name)
    for page in range(1, pages + 1):
        text = pdf_text(pdf, page, page).lower()
        for words in NEVER_PRINTED:
            assert words not in text, f"page {page} says {words!r}"


@pytest.mark.parametrize("name", REPORTS)
def test_every_figure_spans_at_least_80_percent_of_the_text_width(request, name):
    pdf, _, pages = printed(request, name)
    width = text_width_pt(pdf)
    figures = [(page, w) for page, w in image_widths(pdf) if page <= pages]
    assert len(figures) == report_figures(), f"{len(figures)} images printed, the report has {report_figures()} figures"
    narrow = [(page, round(w / width, 3)) for page, w in figures if w < 0.8 * width]
    assert not narrow, f"figures narrower than 80 % of the text width ({width:.0f} pt): {narrow}"


@pytest.mark.parametrize("name", STUDENTS_REPORTS)
def test_every_font_of_the_students_reports_is_embedded(request, name):
    pdf, _, _ = printed(request, name)
    rows = poppler("pdffonts", str(pdf)).splitlines()[2:]
    assert rows and all(row.split()[-5] == "yes" for row in rows), rows
