"""The hand-in's parts that need no browser: the lab file's [student] table, the title page's lines,
and the printing command's checks of what it is asked to print."""

from __future__ import annotations

import datetime
from pathlib import Path

import pytest

from labkit import display
from labkit.config import StudentConfig, load_lab
from labkit.errors import LabkitError
from labkit.handin import _css_string, _page_style, main, make_handin

LAB = """\
[design]
step_file = "ROT445.M"
sample_time = 0.008
tau = 0.041
gear_ratio = 38.4
[part_a]
run_file = "A_VIRTUAL.M"
arm_mm = 445
[part_b]
run_file = "B_VIRTUAL.M"
step_file = "ROT335.M"
arm_mm = 335
"""


@pytest.fixture
def lab_dir(tmp_path: Path) -> Path:
    for name in ("ROT445.M", "ROT335.M"):
        (tmp_path / name).write_text("X = [ 1 ];\n")
    return tmp_path


def write(lab_dir: Path, student: str) -> Path:
    path = lab_dir / "lab.toml"
    path.write_text(LAB + student, encoding="utf-8")
    return path


# ------------------------------------------------------------------ [student] in the lab file

def test_a_lab_file_without_student_table_has_no_student(lab_dir):
    assert load_lab(write(lab_dir, "")).student == StudentConfig()


def test_the_student_table_is_read_and_what_it_leaves_out_is_none(lab_dir):
    lab = load_lab(write(lab_dir, '[student]\nname = "Ada Lovelace"\nstudent_number = "z1234567"\ndate = 2026-05-14\n'))
    assert lab.student == StudentConfig(name="Ada Lovelace", student_number="z1234567", date="2026-05-14")
    assert lab.student.group is None and lab.student.bench is None


@pytest.mark.parametrize(("table", "message"), [
    ('[student]\nnmae = "Ada"\n', r"\[student\] unknown key 'nmae'; expected one of name, student_number, group"),
    ("[student]\nstudent_number = 1234567\n", r"\[student\] student_number: expected a non-empty string, got 1234567"),
    ('[student]\ngroup = ""\n', r"\[student\] group: expected a non-empty string"),
    ('student = "Ada"\n', r"\[student\] must be a table of name, student_number"),
    ('[students]\nname = "Ada"\n', r"unknown section \[students\]; expected \[design\], \[part_a\], \[part_b\] "
                                  r"\(and optionally \[student\]\)"),
])
def test_a_bad_student_table_is_refused_with_one_line_naming_the_file_and_key(lab_dir, table, message):
    path = write(lab_dir, table)
    if table.startswith("student ="):  # a key at the top level must come before the first table
        path.write_text(table + LAB, encoding="utf-8")
    with pytest.raises(LabkitError, match=message) as err:
        load_lab(path)
    assert str(path.resolve()) in str(err.value) and "\n" not in str(err.value)


# ------------------------------------------------------------------ the title page and the equations

def test_the_title_page_lists_what_the_lab_gives_in_order_and_leaves_out_the_rest():
    lines = display.student_lines(StudentConfig(name="Ada Lovelace", bench="7", student_number="z1234567"))
    assert lines.splitlines() == ["**Name:** Ada Lovelace\\", "**Student number:** z1234567\\", "**Bench:** 7"]
    assert "Group" not in lines and "Date" not in lines


def test_a_students_words_are_shown_as_typed_not_as_markup():
    lines = display.student_lines(StudentConfig(name="*Ada* {eval}`x` $y$"))
    assert "*Ada*" not in lines and "{eval}`" not in lines and "$y$" not in lines
    assert lines == "**Name:** \\*Ada\\* \\{eval\\}\\`x\\` \\$y\\$"


def test_without_a_student_table_the_title_page_says_how_to_add_one():
    assert "[student]" in display.student_lines(StudentConfig())


# ------------------------------------------------------------------ the printing command's checks

def test_css_strings_escape_quotes_backslashes_and_line_breaks():
    assert _css_string('A "B" \\ C\nD') == '"A \\22 B\\22  \\5c  C\\a D"'


def test_the_title_page_has_no_number_and_the_next_page_is_one():
    style = _page_style(0, "Ada", title_page=True)
    assert "counter-reset: page -1" in style and "@page :first" in style
    assert "@page :first" not in _page_style(12, "Ada", title_page=False)
    assert "counter-reset: page 11" in _page_style(12, "Ada", title_page=False)


def test_printing_an_unbuilt_book_is_refused_with_one_line(tmp_path, capsys):
    assert main(["--html", str(tmp_path), "--out", str(tmp_path / "out.pdf")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("handin: ") and "12_report.html: no built report; run `make book` first" in err
    assert "\n" not in err and not (tmp_path / "out.pdf").exists()


def test_an_unknown_paper_is_refused(tmp_path):
    with pytest.raises(LabkitError, match=r"--paper 'a3': expected one of a4, letter"):
        make_handin(tmp_path, tmp_path / "out.pdf", paper="a3")


def test_student_dates_keep_the_iso_form(lab_dir):
    lab = load_lab(write(lab_dir, '[student]\ndate = "14 May 2026"\n'))
    assert lab.student.date == "14 May 2026"
    assert datetime.date(2026, 5, 14).isoformat() == load_lab(write(lab_dir, "[student]\ndate = 2026-05-14\n")).student.date


# ------------------------------------------------------------------ the build says what is left to write

@pytest.mark.filterwarnings("ignore:'BaseCommand' is deprecated:DeprecationWarning")  # Jupyter Book's click
def test_a_good_build_shows_the_notes_for_the_student_before_where_the_book_is(tmp_path, monkeypatch):
    """book/_ext/build.py keeps Sphinx's output in its log but shows the lines an extension writes for the
    student ("note: ...", as the report's sections still to write), before its last line."""
    from test_build_guard import run_build

    def fake(argv, jobs):  # Jupyter Book that builds a page and logs a note among its progress
        stage = Path(argv[argv.index("--path-output") + 1])
        (stage / "_build" / "html").mkdir(parents=True)
        (stage / "_build" / "html" / "index.html").write_text("book", encoding="utf-8")
        print("reading sources... [100%] book/12_report")
        print("\x1b[01mnote: report book/12_report: 1 section(s) still to write: 2 Aim\x1b[39;49;00m")
        return 0

    (tmp_path / "_toc.yml").write_text("format: jb-book\nroot: book/12_report\n", encoding="utf-8")
    status, said = run_build(tmp_path, monkeypatch, fake)
    assert status == 0, said
    assert said[-2] == "report book/12_report: 1 section(s) still to write: 2 Aim", said
    assert said[-1].endswith("open _build/html/index.html") and not any("reading sources" in s for s in said)
