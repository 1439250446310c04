"""The hand-in's parts that need no browser: the lab file's [student] table, the title page's lines,
the files a report is computed from, the build's record of its lab, the numbered equations, and the
printing command's checks of what it is asked to print (which lab, out of date, whose report)."""

from __future__ import annotations

import datetime
import hashlib
import html
import json
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from labkit import Lab, display
from labkit.config import SHIPPED_PROFILE, StudentConfig, lab_text, load_lab
from labkit.errors import LabkitError
from labkit.lab import report_files
from labkit.tools.handin import (BUILD_RECORD, DRAFT_MARK, REPORT_PAGE, _css_string, _once, _page_style, build_record,
                                 main, make_handin, missing_student, out_of_date, to_print)

ROOT = Path(__file__).resolve().parents[1]

#: The lab's sections but [student] (the step tests are the lab_dir's, the runs need not be there).
LAB = {"design": {"step_file": "ROT445.M", "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
       "part_a": {"run_file": "A_VIRTUAL.M", "arm_mm": 445},
       "part_b": {"run_file": "B_VIRTUAL.M", "step_file": "ROT335.M", "arm_mm": 335}}


@pytest.fixture
def lab_dir(tmp_path: Path) -> Path:
    for name in ("ROT445.M", "ROT335.M"):
        (tmp_path / name).write_text("X = [ 1 ];\n")
    return tmp_path


# ------------------------------------------------------------------ [student] in the lab file

def test_a_lab_file_without_student_table_has_no_student(lab_dir, lab_toml):
    assert load_lab(lab_toml(**LAB)).student == StudentConfig()


def test_the_student_table_is_read_and_what_it_leaves_out_is_none(lab_dir, lab_toml):
    lab = load_lab(lab_toml(**LAB, student={"name": "Ada Lovelace", "student_number": "z1234567",
                                            "date": datetime.date(2026, 5, 14)}))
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
def test_a_bad_student_table_is_refused_with_one_line_naming_the_file_and_key(lab_dir, lab_toml, table, message):
    path = lab_toml(**LAB)
    # a malformed [student] table, written as text (the writer refuses unknown keys and sections)
    if table.startswith("student ="):  # a key at the top level must come before the first table
        path.write_text(table + lab_text(**LAB), encoding="utf-8")
    else:
        path.write_text(lab_text(**LAB) + table, encoding="utf-8")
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


def test_without_a_student_table_the_title_page_shows_nothing_and_no_instruction():
    assert display.student_lines(StudentConfig()) == ""


@pytest.mark.parametrize(("student", "missing"), [
    (StudentConfig(), ("name", "student_number")),
    (StudentConfig(name="Ada Lovelace", group="Thursday"), ("student_number",)),
    (StudentConfig(student_number="z1234567"), ("name",)),
    (StudentConfig(name="Ada Lovelace", student_number="z1234567"), ()),
])
def test_a_report_handed_in_needs_the_name_and_the_student_number(student, missing):
    assert missing_student(student) == missing


def test_equations_are_numbered_in_the_order_given_and_referred_to_by_their_number():
    lab = Lab.load()
    eq = display.equations(lab)
    eqs = display.numbered(model=eq.model, Gv_z=eq.Gv_z, law=eq.law)
    for n, name in enumerate(("model", "Gv_z", "law"), start=1):
        shown = getattr(eqs, name)
        assert shown.number == n and shown.ref == f"({n})"
        assert shown._repr_latex_() == f"$$ {getattr(eq, name).latex} \\tag{{{n}}} $$"
    with pytest.raises(AttributeError, match="no numbered equation 'zp'"):
        eqs.zp


def test_the_model_equation_holds_the_labs_A_and_B_as_the_book_writes_them():
    lab = Lab.load()
    v = display.values(lab)
    latex = display.equations(lab).model.latex
    assert v.A.latex in latex and v.B.value == pytest.approx(float(re.search(r"e\^\{-t/([\d.]+)\}", latex).group(1)),
                                                               rel=5e-4)


def test_a_heading_chromium_doubled_in_the_outline_is_read_once():
    assert _once("4.3. 4.3. The position loopThe position loop") == "4.3. The position loop"
    assert _once("6.2. Discussion") == "6.2. Discussion"
    assert _once("1. 1. AB") == "1. 1. AB"  # words that are not one title twice stay as they are


# ------------------------------------------------------------------ the files a report is computed from

def test_the_shipped_report_lists_each_file_it_is_computed_from_with_its_size_and_digest():
    lab = Lab.load()
    files = report_files(lab)
    roles = [f.role for f in files]
    assert roles[0] == "lab file" and files[0].path == lab.config.path.resolve()
    named = [f for f in __import__("labkit.lab", fromlist=["lab_files"]).lab_files(lab) if f.exists]
    assert roles[1:1 + len(named)] == [f.role for f in named]
    assert roles[-2:] == ["set-point profile", "virtual rig parameters"]
    assert files[-2].path == SHIPPED_PROFILE.resolve()
    for f in files:
        data = f.path.read_bytes()
        assert f.size_bytes == len(data) and f.sha256 == hashlib.sha256(data).hexdigest()
        assert f.digest_prefix == f.sha256[:12]


def test_a_run_not_recorded_is_no_input_and_a_named_profile_replaces_the_shipped_one(lab_dir, lab_toml):
    profile = lab_dir / "MINE.TXT"
    profile.write_bytes(SHIPPED_PROFILE.read_bytes())
    for name in ("ROT445.M", "ROT335.M"):
        shutil.copy(ROOT / "data" / name, lab_dir / name)
    path = lab_toml(design={**LAB["design"], "setpoint_file": "MINE.TXT"}, part_a={**LAB["part_a"], "run_file": "A_MINE.M"},
                    part_b={**LAB["part_b"], "run_file": "B_MINE.M"})
    files = report_files(Lab.load(path))
    assert [f.role for f in files] == ["lab file", "design step test", "set-point profile", "Part B step test",
                                       "virtual rig parameters"]
    assert files[2].path == profile.resolve()


def test_the_table_of_files_gives_each_files_name_size_and_digest_prefix():
    files = report_files(Lab.load())
    shown = display.report_files_table(files, ("role", "file", "size", "digest"))
    assert shown.header == ("role", "file", "size", "digest") and len(shown.rows) == len(files)
    for cells, f in zip(shown.rows, files):
        assert list(cells) == [f.role, f.path.name.replace(".", "\\.").replace("_", "\\_"), str(f.size_bytes),
                         f"`{f.digest_prefix}`"]


# ------------------------------------------------------------------ the build's record of its lab

def built(tmp_path: Path, lab_file: Path | None = None, record: dict | None = None) -> Path:
    """A built book of one page: the report page, with the lab file's tag and/or the build's record."""
    out = tmp_path / "html"
    page = out / f"{REPORT_PAGE}.html"
    page.parent.mkdir(parents=True)
    tag = "" if lab_file is None else f'<meta name="labkit-lab-file" content="{html.escape(str(lab_file))}" />'
    page.write_text(f"<html><head>{tag}</head><body>report</body></html>", encoding="utf-8")
    if record is not None:
        (out / BUILD_RECORD).write_text(json.dumps(record), encoding="utf-8")
    return out


def digests(lab: Lab) -> dict[str, str]:
    return {str(f.path): hashlib.sha256(f.path.read_bytes()).hexdigest() for f in report_files(lab)}


def test_the_build_record_names_the_lab_and_its_inputs_and_else_the_report_pages_tag(tmp_path):
    lab = Lab.load()
    record = build_record(built(tmp_path / "a", record={"lab_file": str(lab.config.path), "inputs": digests(lab)}))
    assert record.lab_file == lab.config.path and set(record.inputs) == {f.path for f in report_files(lab)}
    record = build_record(built(tmp_path / "b", lab_file=Path("/x/my lab & co.toml")))
    assert record.lab_file == Path("/x/my lab & co.toml") and record.inputs is None
    assert build_record(built(tmp_path / "c")) is None


def test_a_broken_build_record_is_refused_with_one_line(tmp_path):
    html_dir = built(tmp_path, record={"inputs": {}})
    with pytest.raises(LabkitError, match=r"_labkit_build.json: not the build's record of its lab .*run `make book`"):
        build_record(html_dir)


def test_a_book_is_out_of_date_when_a_file_it_read_changed_went_or_came(tmp_path):
    data = tmp_path / "lab"
    shutil.copytree(ROOT / "data", data, ignore=shutil.ignore_patterns("__init__.py", "README.md"))
    lab = Lab.load(data / "lab.toml")
    inputs = digests(lab)
    html_dir = built(tmp_path, record={"lab_file": str(lab.config.path), "inputs": inputs})
    assert out_of_date(build_record(html_dir), lab) == ()
    with open(data / "ROT335.M", "a", encoding="utf-8") as f:
        f.write("% a comment\n")
    assert out_of_date(build_record(html_dir), lab) == ((data / "ROT335.M").resolve(),)
    (data / "A_VIRTUAL.M").unlink()  # a run that is gone
    assert (data / "A_VIRTUAL.M").resolve() in out_of_date(build_record(html_dir), Lab.load(data / "lab.toml"))
    # a run recorded after the build, which the build could not read
    del inputs[str((data / "A_VIRTUAL.M").resolve())]
    shutil.copy(ROOT / "data" / "A_VIRTUAL.M", data / "A_VIRTUAL.M")
    inputs[str((data / "ROT335.M").resolve())] = hashlib.sha256((data / "ROT335.M").read_bytes()).hexdigest()
    html_dir = built(tmp_path / "again", record={"lab_file": str(lab.config.path), "inputs": inputs})
    assert out_of_date(build_record(html_dir), Lab.load(data / "lab.toml")) == ((data / "A_VIRTUAL.M").resolve(),)


def test_without_the_builds_digests_a_file_modified_after_the_book_is_out_of_date(tmp_path):
    data = tmp_path / "lab"
    shutil.copytree(ROOT / "data", data, ignore=shutil.ignore_patterns("__init__.py", "README.md"))
    lab = Lab.load(data / "lab.toml")
    html_dir = built(tmp_path, lab_file=lab.config.path)
    page = html_dir / f"{REPORT_PAGE}.html"
    later = max(f.path.stat().st_mtime for f in report_files(lab)) + 10
    os.utime(page, (later, later))
    assert out_of_date(build_record(html_dir), lab) == ()
    os.utime(data / "lab.toml", (later + 5, later + 5))
    assert out_of_date(build_record(html_dir), lab) == ((data / "lab.toml").resolve(),)


# ------------------------------------------------------------------ what `make pdf` prints, and when it stops

@pytest.fixture
def book_of(tmp_path, monkeypatch):
    """A built book (one page) of a copy of the shipped lab with the [student] table given, up to date."""
    def make(student: dict | None = None) -> tuple[Path, Path]:
        student = {"name": "Ada Lovelace", "student_number": "z1234567"} if student is None else student
        data = tmp_path / "lab"
        shutil.copytree(ROOT / "data", data, ignore=shutil.ignore_patterns("__init__.py", "README.md"))
        lab_file = data / "lab.toml"
        table = "\n" + lab_text(student=student) if student else ""
        lab_file.write_text(lab_file.read_text(encoding="utf-8") + table, encoding="utf-8")
        lab = Lab.load(lab_file)
        html_dir = built(tmp_path, record={"lab_file": str(lab_file.resolve()), "inputs": digests(lab)})
        return lab_file.resolve(), html_dir
    monkeypatch.delenv("LABKIT_CONFIG", raising=False)
    return make


def test_make_pdf_prints_the_lab_the_book_was_built_from(book_of):
    lab_file, html_dir = book_of()
    assert to_print(html_dir).lab_file == lab_file  # not the shipped lab: no LABKIT_CONFIG


def test_a_labkit_config_naming_another_lab_is_refused_with_one_line(book_of, monkeypatch):
    lab_file, html_dir = book_of()
    monkeypatch.setenv("LABKIT_CONFIG", str(ROOT / "data" / "lab.toml"))
    with pytest.raises(LabkitError, match=rf"the book was built from the lab file {re.escape(str(lab_file))}, not from") as err:
        to_print(html_dir)
    assert "\n" not in str(err.value)


def test_a_book_out_of_date_is_refused_with_one_line_naming_the_file(book_of):
    lab_file, html_dir = book_of()
    with open(lab_file, "a", encoding="utf-8") as f:
        f.write("# changed\n")
    with pytest.raises(LabkitError, match=rf"the book is out of date: {re.escape(str(lab_file))} changed after it was "
                                          rf"built; run `LABKIT_CONFIG={re.escape(str(lab_file))} make book` again"):
        to_print(html_dir)


@pytest.mark.parametrize(("student", "keys"), [({}, "name and student_number"),
                                               ({"name": "Ada Lovelace"}, "student_number")])
def test_without_the_students_name_or_number_only_a_draft_is_printed(book_of, student, keys):
    lab_file, html_dir = book_of(student)
    with pytest.raises(LabkitError, match=rf"{re.escape(str(lab_file))}: \[student\] has no {keys}; add .* `make pdf DRAFT=1`"):
        to_print(html_dir)
    assert to_print(html_dir, draft=True).lab_file == lab_file


def test_the_check_prints_its_one_line_on_stdout_for_make_and_nothing_when_all_is_well(book_of, capsys):
    _, html_dir = book_of({})
    assert main(["--check", "--html", str(html_dir)]) == 2
    out, err = capsys.readouterr()
    assert out.count("\n") == 1 and "[student] has no name and student_number" in out and not out.strip().endswith(".")
    assert err == ""
    assert main(["--check", "--draft", "--html", str(html_dir)]) == 0
    assert capsys.readouterr() == ("", "")


def test_make_pdf_without_the_student_stops_with_one_line_and_status_2(book_of, tmp_path):
    """The Makefile's pdf target, run where the book is built: one line (make's own $(error) line), status 2."""
    _, html_dir = book_of({})
    work = html_dir.parent  # the build's folder: the Makefile reads _build/html from where it runs
    (work / "_build").mkdir()
    html_dir.rename(work / "_build" / "html")
    # the environment is there: the Makefile's stamp newer than the pyproject.toml it is made from
    (work / "pyproject.toml").write_text("", encoding="utf-8")
    stamp = work / "installed"
    stamp.write_text("", encoding="utf-8")
    os.utime(work / "pyproject.toml", (1, 1))
    env = {k: v for k, v in os.environ.items() if k not in ("LABKIT_CONFIG", "MAKEFLAGS", "MAKELEVEL")}
    done = subprocess.run(["make", "--no-print-directory", "-f", str(ROOT / "Makefile"), "pdf", f"PY={sys.executable}",
                           f"STAMP={stamp}"], cwd=work, env=env, capture_output=True, text=True, timeout=120)
    said = (done.stdout + done.stderr).strip().splitlines()
    assert done.returncode == 2, said
    assert len(said) == 1 and "[student] has no name and student_number" in said[0] and "DRAFT=1" in said[0], said
    assert not (work / "_build" / "pdf").exists()


# ------------------------------------------------------------------ the printing command's checks

def test_css_strings_escape_quotes_backslashes_and_line_breaks():
    assert _css_string('A "B" \\ C\nD') == '"A \\22 B\\22  \\5c  C\\a D"'


def test_the_title_page_has_no_number_and_the_next_page_is_one():
    style = _page_style(0, "Ada", title_page=True)
    assert "counter-reset: page -1" in style and "@page :first" in style
    assert "@page :first" not in _page_style(12, "Ada", title_page=False)
    assert "counter-reset: page 11" in _page_style(12, "Ada", title_page=False)


def test_a_draft_is_marked_at_the_top_of_every_page_the_title_page_too():
    style = _page_style(0, "", title_page=True, draft=True)
    assert f"@top-center {{ content: {_css_string(DRAFT_MARK)}" in style
    assert "@top-center" not in _page_style(0, "", title_page=True)
    first = re.search(r"@page :first \{(.*)\}", style).group(1)
    assert "top-center" not in first  # the title page keeps the mark


def test_printing_an_unbuilt_book_is_refused_with_one_line(tmp_path, capsys):
    assert main(["--html", str(tmp_path), "--out", str(tmp_path / "out.pdf")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("handin: ") and "12_report.html: no built report; run `make book` first" in err
    assert "\n" not in err and not (tmp_path / "out.pdf").exists()


def test_an_unknown_paper_is_refused(tmp_path):
    with pytest.raises(LabkitError, match=r"--paper 'a3': expected one of a4, letter"):
        make_handin(tmp_path, tmp_path / "out.pdf", paper="a3")


def test_student_dates_keep_the_iso_form(lab_dir, lab_toml):
    lab = load_lab(lab_toml(**LAB, student={"date": "14 May 2026"}))
    assert lab.student.date == "14 May 2026"
    assert load_lab(lab_toml(**LAB, student={"date": datetime.date(2026, 5, 14)})).student.date == "2026-05-14"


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
