"""The book is as safe as the command line: a lab checked before anything runs, the last good book kept.

- ``make book`` with a mistake in the lab file (an unknown key, a negative τ, a step file that is
  not a step test, a missing step file) exits with status 2 in at most 5 lines, the last naming the
  lab file and the key or file, and leaves ``_build/html`` byte for byte as it was;
- a chapter saved with a ``Lab.load(...)`` that changes the lab stops ``make book``, naming the
  chapter and the value (``labkit.tools.preflight`` finds it in the chapter's code, never running it);
- a chapter that still fails in the build is named at the end of the build's output with its
  error's own message, in one line, and the last good book stays (``book/_ext/build.py``).

The tests that run ``make`` or build are marked ``book``; those on the built book skip with a
reason when it is not built, unless ``CI`` or ``LABKIT_BOOK_CHECK`` is set (``browser.need``).
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import os
import re
import shutil
import subprocess
import sys
import warnings
from pathlib import Path

import pytest

from browser import ROOT, need, notebook
from labkit.tools import preflight
from labkit.errors import LabkitWarning
from labkit.keys import DESIGN_KEYS

DATA = ROOT / "data"
HTML = ROOT / "_build" / "html"

_spec = importlib.util.spec_from_file_location("book_build", ROOT / "book" / "_ext" / "build.py")
build = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(build)


#: (mistake, the change to the shipped lab's [design] keys, what the one line must name besides the lab file).
BAD_LABS = [
    ("unknown key", {"tau": None, "taux": 0.030}, ("taux",)),
    ("negative tau", {"tau": -0.041}, ("tau",)),
    ("not a step test", {"step_file": DATA / "INPUT.TXT"}, ("step_file", "INPUT.TXT")),
    ("missing step file", {"step_file": DATA / "ROT999.M"}, ("step_file", "ROT999.M")),
]


def bad_lab(lab_toml, shipped_sections, design: dict[str, object]) -> Path:
    """The shipped lab (its files named absolutely) with the [design] keys in ``design`` changed, written by lab_toml."""
    declared = {k.key for k in DESIGN_KEYS}
    path = lab_toml(**shipped_sections(design={k: v for k, v in design.items() if k in declared}))
    typed = "".join(f"{k} = {v!r}\n" for k, v in design.items() if k not in declared)
    if typed:  # text on purpose: a key no section declares, as a student types it (lab_text refuses to write it)
        path.write_text(path.read_text(encoding="utf-8").replace("[design]\n", "[design]\n" + typed, 1), encoding="utf-8")
    return path


def tree_hash(folder: Path) -> str:
    """One hash of every file's path and bytes under ``folder``."""
    h = hashlib.sha256()
    for path in sorted(p for p in folder.rglob("*") if p.is_file()):
        h.update(path.relative_to(folder).as_posix().encode() + b"\0" + path.read_bytes() + b"\0")
    return h.hexdigest()


def make(target: str, cwd: Path, **env: str) -> subprocess.CompletedProcess:
    """``make TARGET`` as a student runs it in a shell (not as a sub-make of ``make test``)."""
    need(shutil.which("make") is not None, "make is not installed")
    clean = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL", "LABKIT_CONFIG")}
    stamp = subprocess.run(["make", "--question", ".venv/.installed"], cwd=cwd, env=clean, capture_output=True)
    need(stamp.returncode == 0, "the project environment is not installed or not up to date; run `make book` first")
    return subprocess.run(["make", target], cwd=cwd, env={**clean, **env}, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=900)


# ----------------------------------------------------------------------------- the lab, checked first


@pytest.mark.parametrize(("mistake", "change", "names"), BAD_LABS, ids=[b[0] for b in BAD_LABS])
def test_the_preflight_names_the_lab_file_and_the_key_in_one_line(mistake, change, names, lab_toml, shipped_sections,
                                                                  capsys, monkeypatch):
    lab = bad_lab(lab_toml, shipped_sections, change)
    monkeypatch.setenv("LABKIT_CONFIG", str(lab))
    assert preflight.main(["--book", str(ROOT)]) == 2
    out, err = capsys.readouterr()
    assert out == ""
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("labkit: error: ") and str(lab) in lines[0], lines[0]
    for name in names:
        assert name in lines[0], f"{mistake}: {name!r} is not named in {lines[0]!r}"
    assert preflight.main(["--book", str(ROOT), "--make"]) == 2
    out, err = capsys.readouterr()
    assert err == "" and out.strip() == lines[0].removeprefix("labkit: error: ").rstrip("."), out


def test_a_lab_whose_runs_are_not_recorded_yet_passes_the_preflight(tmp_path, lab_toml, shipped_sections, capsys):
    """A run before its session leaves run_file out: not a word. A run_file that names no file: one warning line each."""
    lab = lab_toml(**shipped_sections(part_a={"run_file": "A_NOT_YET.M"}, part_b={"run_file": tmp_path / "B.M"}))
    assert preflight.main(["--config", str(lab), "--book", str(ROOT)]) == 0
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 2, err
    for line, name in zip(err.splitlines(), ("[part_a] run_file A_NOT_YET.M", "[part_b] run_file B.M")):
        assert line.startswith("labkit: warning: ") and name in line and "no such file" in line, line
    lab_toml(**shipped_sections(part_a={"run_file": None}, part_b={"run_file": None}))
    assert preflight.main(["--config", str(lab), "--book", str(ROOT)]) == 0
    assert capsys.readouterr() == ("", "")


def test_the_labs_warnings_are_printed_one_line_each_and_do_not_stop_the_build(monkeypatch, capsys):
    def check_lab(path=None):
        warnings.warn("the design's arm (445 mm) is not\nPart A's (335 mm)", LabkitWarning, stacklevel=2)
        warnings.warn("the run's sample time is 5 ms, the design's 8 ms", LabkitWarning, stacklevel=2)
        warnings.warn("a library's notice to programmers", DeprecationWarning, stacklevel=2)

    monkeypatch.setattr(preflight, "check_lab", check_lab)
    assert preflight.main(["--book", str(ROOT), "--make"]) == 0
    out, err = capsys.readouterr()
    assert out == ""
    assert err.splitlines() == ["labkit: warning: the design's arm (445 mm) is not Part A's (335 mm)",
                                "labkit: warning: the run's sample time is 5 ms, the design's 8 ms"]


@pytest.mark.book
@pytest.mark.parametrize(("mistake", "change", "names"), BAD_LABS, ids=[b[0] for b in BAD_LABS])
def test_make_book_with_a_bad_lab_stops_in_one_line_and_keeps_the_book(mistake, change, names, lab_toml,
                                                                       shipped_sections):
    need((HTML / "index.html").is_file(), f"the book is not built ({HTML}/index.html missing); run `make book` first")
    lab = bad_lab(lab_toml, shipped_sections, change)
    before = tree_hash(HTML)
    run = make("book", ROOT, LABKIT_CONFIG=str(lab))
    lines = run.stdout.splitlines()
    assert run.returncode == 2, run.stdout[-3000:]
    assert 1 <= len(lines) <= 5, f"{len(lines)} lines:\n{run.stdout[-3000:]}"
    assert str(lab) in lines[-1], lines[-1]
    for name in names:
        assert name in lines[-1], f"{mistake}: {name!r} is not named in the last line {lines[-1]!r}"
    assert tree_hash(HTML) == before, "_build/html changed"


# ----------------------------------------------------------------------------- one lab, one book


def test_a_lab_load_that_changes_the_lab_is_found_in_the_chapters_code(tmp_path):
    nb = notebook(tmp_path / "ch.ipynb",
                  "%matplotlib inline\nfrom labkit import Lab\nlab = Lab.load()\nsame = Lab.load(None)",
                  "other = lab.with_values(tau=0.03)   # a what-if, written as one\ntext = 'Lab.load(tau=1)'",
                  "!ls\nlab = Lab.load(tau=0.03, fit='lsq')",
                  "import labkit\nx = labkit.lab.Lab.load('mine.toml')\ny = Lab.load(**{'T': 0.005})",
                  "this is not Python (the build says so)")
    changes = preflight.chapter_changes(nb, Path("book/ch.ipynb"))
    assert [(c.cell, c.values) for c in changes] == [(4, ("tau", "fit")), (5, ("path",)), (5, ("**{'T': 0.005}",))]
    line = changes[0].message("/x/lab.toml")
    for part in ("book/ch.ipynb", "cell 4", "tau", "/x/lab.toml", "lab.with_values(tau=0.03, fit='lsq')"):
        assert part in line, f"{part!r} is not in {line!r}"
    assert "\n" not in line


def test_the_shipped_chapters_show_the_lab_files_lab():
    chapters = preflight.toc_chapters(ROOT)
    assert len(chapters) >= 10 and all((ROOT / c).is_file() for c in chapters)
    assert preflight.check_chapters(ROOT) == []


def copy_of_the_book(folder: Path) -> Path:
    """The book's sources and Makefile in ``folder``, with the project's environment (a link to it)."""
    for name in ("Makefile", "_config.yml", "_toc.yml", "pyproject.toml"):
        shutil.copy2(ROOT / name, folder / name)  # mtimes kept: the environment stays up to date
    shutil.copytree(ROOT / "book", folder / "book", ignore=shutil.ignore_patterns("__pycache__", "*.ipynb_checkpoints"))
    (folder / ".venv").symlink_to(ROOT / ".venv")
    return folder


def saved_with(chapter: Path, old: str, new: str) -> None:
    nb = json.loads(chapter.read_text(encoding="utf-8"))
    cell = next(c for c in nb["cells"] if c["cell_type"] == "code" and old in "".join(c["source"]))
    cell["source"] = "".join(cell["source"]).replace(old, new, 1)
    chapter.write_text(json.dumps(nb, indent=1), encoding="utf-8")


def test_the_preflight_stops_at_a_chapter_saved_with_a_changed_lab(tmp_path, capsys):
    book = copy_of_the_book(tmp_path)
    saved_with(book / "book" / "03_ragazzini.ipynb", "Lab.load()", "Lab.load(tau=0.03)")
    assert preflight.main(["--book", str(book)]) == 2
    out, err = capsys.readouterr()
    assert out == "" and len(err.splitlines()) == 1, err
    assert "book/03_ragazzini.ipynb" in err and "Lab.load(tau=0.03) changes tau" in err, err


@pytest.mark.book
def test_make_book_stops_at_a_chapter_saved_with_a_changed_lab(tmp_path):
    book = copy_of_the_book(tmp_path)
    saved_with(book / "book" / "03_ragazzini.ipynb", "Lab.load()", "Lab.load(tau=0.03)")
    run = make("book", book)
    lines = run.stdout.splitlines()
    assert run.returncode == 2, run.stdout[-3000:]
    assert 1 <= len(lines) <= 5, run.stdout[-3000:]
    assert "book/03_ragazzini.ipynb" in lines[-1] and "tau" in lines[-1], lines[-1]
    assert not (book / "_build").exists(), "the build started"


# ----------------------------------------------------------------------------- a chapter that still fails

#: A chapter's report as myst-nb writes it: the build's traceback of nbclient's CellExecutionError,
#: whose message holds the cell and the kernel's traceback, with IPython's colours.
REPORT = """\
Traceback (most recent call last):
  File "/x/.venv/lib/python3.11/site-packages/myst_nb/core/execute/inline.py", line 129, in code_cell_outputs
    self._client.execute_cell(
  File "/x/.venv/lib/python3.11/site-packages/nbclient/client.py", line 918, in _check_raise_for_error
    raise CellExecutionError.from_cell_and_msg(cell, exec_reply_content)
nbclient.exceptions.CellExecutionError: An error occurred while executing the following cell:
------------------
x = 1
------------------


\x1b[31m---------------------------------------------------------------------------\x1b[39m
\x1b[31mLabkitError\x1b[39m                               Traceback (most recent call last)
Cell \x1b[32mIn[2]\x1b[39m, line 2
\x1b[32m--> \x1b[39m\x1b[32m139\x1b[39m     \x1b[38;5;28;01mraise\x1b[39;00m LabkitError(
\x1b[31mLabkitError\x1b[39m: /x/lab.toml: [part_a] run_file: no such file (/x/A.M); record the run, or point the key at it
"""


def test_a_chapters_error_is_its_own_message_in_one_line():
    assert build.error_line(REPORT) == ("LabkitError: /x/lab.toml: [part_a] run_file: no such file (/x/A.M);"
                                        " record the run, or point the key at it")
    several = REPORT[:REPORT.rindex("\x1b[31mLabkitError")] + "ValueError: the file has 3 columns\nexpected 5\n"
    assert build.error_line(several) == "ValueError: the file has 3 columns expected 5"
    timeout = "Traceback ...\nnbclient.exceptions.CellTimeoutError: A cell timed out while it was being executed," \
              " after 120 seconds.\nThe message was: Cell execution timed out.\n"
    assert build.error_line(timeout) == "A cell timed out while it was being executed, after 120 seconds."


def fake_jupyter_book(html_files: dict[str, str], warnings_text: str = "", status: int = 0):
    """Stands in for ``jupyter-book build``: writes ``html_files`` into the build's html folder."""
    def run(argv, jobs, write_all=False):
        stage = Path(argv[argv.index("--path-output") + 1])
        for name, text in html_files.items():
            path = stage / "_build" / "html" / name
            path.parent.mkdir(parents=True, exist_ok=True)
            path.write_text(text, encoding="utf-8")
        (stage / "_build" / ".doctrees").mkdir(parents=True)
        print("Running Sphinx v7.4.7\nreading sources... [ 50%] book/06_part_a")  # progress: into the log
        sys.stderr.write(warnings_text)
        return status
    return run


@pytest.fixture
def last_good_book(tmp_path):
    """A book folder (``_toc.yml``, one chapter) whose ``_build/html`` holds a good book."""
    (tmp_path / "_toc.yml").write_text("format: jb-book\nroot: book/06_part_a\n", encoding="utf-8")
    (tmp_path / "book").mkdir()
    notebook(tmp_path / "book" / "06_part_a.ipynb", "x = 1")
    html = tmp_path / "_build" / "html"
    html.mkdir(parents=True)
    (html / "index.html").write_text("the last good book", encoding="utf-8")
    return tmp_path


#: Jupyter Book's command line imports a name click deprecates (a warning Python shows only in tests).
jupyter_book_cli = pytest.mark.filterwarnings("ignore:'BaseCommand' is deprecated:DeprecationWarning")


def run_build(book: Path, monkeypatch, fake) -> tuple[int, list[str]]:
    said = []
    monkeypatch.setattr(build, "_jupyter_book", fake)
    monkeypatch.chdir(book)
    status = build.build([".", "--builder", "html", "-n", "-W", "--keep-going"], 2, say=said.append, warm=False)
    assert not (book / "_build" / "next").exists(), "the staging folder is left behind"
    return status, said


@jupyter_book_cli
def test_a_failed_chapter_is_named_last_with_its_error_and_the_last_good_book_stays(last_good_book, monkeypatch):
    before = tree_hash(last_good_book / "_build" / "html")
    fake = fake_jupyter_book({"index.html": "a broken book", "reports/book/06_part_a.err.log": REPORT},
                             "/b/book/06_part_a.ipynb: WARNING: Executing notebook failed: CellExecutionError"
                             " [mystnb.exec]\n/b/book/06_part_a.ipynb:3: WARNING: NameError: name 'v' is not defined"
                             " [mystnb.eval]\n", status=1)
    status, said = run_build(last_good_book, monkeypatch, fake)
    assert status == 1
    where = 'book/06_part_a.ipynb: cell [2], under the heading "A chapter", line 2:'
    message = "LabkitError: /x/lab.toml: [part_a] run_file: no such file (/x/A.M); record the run, or point the key at it"
    assert said[-3:] == [where, "    --> 139     raise LabkitError(", f"    {message}"], said
    assert "the last good book is kept in _build/html" in said[-4] and "_build/reports" in said[-4], said
    assert "NameError" not in "\n".join(said), "a warning that follows from the failure is shown"
    assert tree_hash(last_good_book / "_build" / "html") == before
    reports = last_good_book / "_build" / "reports"
    report = (reports / "book" / "06_part_a.err.log").read_text(encoding="utf-8")
    assert "\x1b[" not in report, "the chapter's report has ANSI colour codes"
    assert report.startswith(f"{where}\n") and build._ANSI.sub("", REPORT) in report
    assert "NameError: name 'v'" in (reports / "warnings.log").read_text(encoding="utf-8")
    assert "reading sources" in (reports / "build.log").read_text(encoding="utf-8")


@jupyter_book_cli
def test_a_warning_fails_the_build_and_is_shown(last_good_book, monkeypatch):
    before = tree_hash(last_good_book / "_build" / "html")
    warning = f"{last_good_book}/book/06_part_a.ipynb:12: WARNING: undefined label: 'fig-step' [ref.ref]\n"
    status, said = run_build(last_good_book, monkeypatch, fake_jupyter_book({"index.html": "x"}, warning, 1))
    assert status == 1
    assert "book/06_part_a.ipynb:12: WARNING: undefined label: 'fig-step' [ref.ref]" in said
    assert "1 warning above" in said[-1] and "the last good book is kept in _build/html" in said[-1], said
    assert not any("reading sources" in line for line in said), "Sphinx's progress is shown"
    assert tree_hash(last_good_book / "_build" / "html") == before


@jupyter_book_cli
def test_when_jupyter_book_itself_fails_its_own_message_is_shown(last_good_book, monkeypatch):
    before = tree_hash(last_good_book / "_build" / "html")
    crash = "Sphinx parallel build error:\nRuntimeError: Kernel died before replying to kernel_info\n"
    status, said = run_build(last_good_book, monkeypatch, fake_jupyter_book({}, crash, 1))
    assert status == 1
    assert said[-2] == crash.rstrip("\n"), said
    assert "the last good book is kept in _build/html" in said[-1], said
    assert tree_hash(last_good_book / "_build" / "html") == before


@jupyter_book_cli
def test_a_good_build_replaces_the_book_and_says_where_it_is(last_good_book, monkeypatch):
    (last_good_book / "_build" / "reports").mkdir()  # a failed build's, before this one
    status, said = run_build(last_good_book, monkeypatch, fake_jupyter_book({"index.html": "the new book"}))
    assert status == 0
    out = last_good_book / "_build"
    assert (out / "html" / "index.html").read_text(encoding="utf-8") == "the new book"
    assert not (out / "reports").exists()
    assert (out / ".doctrees").is_dir(), "Sphinx's environment is not kept for the next build"
    assert len(said) == 2 and said[-1].endswith("open _build/html/index.html"), said


@pytest.mark.book
def test_a_real_failing_chapter_is_named_at_the_end_of_the_build(tmp_path):
    """A one-chapter book whose cell raises: the build's last lines are the chapter, its cell and its error."""
    (tmp_path / "_config.yml").write_text("title: t\nexecute:\n  execute_notebooks: inline\n", encoding="utf-8")
    (tmp_path / "_toc.yml").write_text("format: jb-book\nroot: ch\n", encoding="utf-8")
    notebook(tmp_path / "ch.ipynb", "from labkit.errors import LabkitError\n"
                                    "raise LabkitError('/x/lab.toml: [design] tau: expected a positive number')")
    (tmp_path / "_build" / "html").mkdir(parents=True)
    (tmp_path / "_build" / "html" / "index.html").write_text("the last good book", encoding="utf-8")
    run = subprocess.run([sys.executable, str(ROOT / "book" / "_ext" / "build.py"), "--jobs", "1", ".",
                          "--builder", "html", "-n", "-W", "--keep-going"],
                         cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=600)
    lines = run.stdout.splitlines()
    assert run.returncode == 1, run.stdout
    assert lines[-2:] == ['ch.ipynb: cell [1], under the heading "A chapter":',
                          "    LabkitError: /x/lab.toml: [design] tau: expected a positive number"], run.stdout
    assert "Kernel is running over TCP" not in run.stdout and "\x1b[" not in run.stdout
    assert (tmp_path / "_build" / "html" / "index.html").read_text(encoding="utf-8") == "the last good book"
    assert (tmp_path / "_build" / "reports" / "ch.err.log").is_file()


def named_paths(text: str, cwd: Path) -> set[str]:
    """The paths a log names: absolute ones, and those under _build (relative to the book's folder)."""
    found = set()
    for token in re.split(r"[\s'\"(),\[\]]+", text):
        token = re.sub(r":\d+$", "", token.rstrip(".:;,"))
        if (token.startswith("/") and len(token) > 1) or token.startswith("_build/"):
            found.add(token)
    return found


@pytest.mark.book
def test_a_chapter_with_a_name_error_is_found_by_its_heading_and_line_and_its_logs_hold(tmp_path):
    """A copy of a chapter with a typo, built as the only chapter of a temporary book with ``make book``."""
    book = tmp_path
    for name in ("Makefile", "_config.yml", "pyproject.toml"):
        shutil.copy2(ROOT / name, book / name)  # mtimes kept: the environment stays up to date
    shutil.copytree(ROOT / "book" / "_ext", book / "book" / "_ext", ignore=shutil.ignore_patterns("__pycache__"))
    (book / ".venv").symlink_to(ROOT / ".venv")
    (book / "_toc.yml").write_text("format: jb-book\nroot: book/04_root_locus\n", encoding="utf-8")
    nb = json.loads((ROOT / "book" / "04_root_locus.ipynb").read_text(encoding="utf-8"))
    index, cell = next((i, c) for i, c in enumerate(nb["cells"]) if c["cell_type"] == "code" and i > 1)
    lines = "".join(cell["source"]).splitlines()
    cell["source"] = "\n".join([*lines[:1], "outr.plot()", *lines[1:]])
    heading = next(line.lstrip("#").strip() for c in reversed(nb["cells"][:index]) if c["cell_type"] == "markdown"
                   for line in reversed("".join(c["source"]).splitlines()) if re.match(r"^#{1,6} ", line))
    (book / "book" / "04_root_locus.ipynb").write_text(json.dumps(nb, indent=1), encoding="utf-8")
    run = make("book", book)
    out = run.stdout.splitlines()
    assert run.returncode != 0, run.stdout[-3000:]
    at = next(i for i, line in enumerate(out) if line.startswith("book/04_root_locus.ipynb: "))
    assert f'under the heading "{heading}", line 2:' in out[at], out[at]
    assert out[at + 1:at + 3] == ["    ----> 2 outr.plot()", "    NameError: name 'outr' is not defined"], out[at:]
    assert "\x1b[" not in run.stdout
    logs = [p for p in (book / "_build" / "reports").rglob("*") if p.is_file()]
    assert {p.name for p in logs} >= {"build.log", "warnings.log", "04_root_locus.err.log"}
    for log in logs:
        text = log.read_text(encoding="utf-8")
        assert "\x1b[" not in text, f"{log.name} has ANSI colour codes"
        missing = [p for p in named_paths(text, book) if not (Path(p) if p.startswith("/") else book / p).exists()]
        assert not missing, f"{log.name} names paths that do not exist after the build: {missing[:5]}"
    report = (book / "_build" / "reports" / "book" / "04_root_locus.err.log").read_text(encoding="utf-8")
    assert report.startswith(out[at] + "\n"), report[:500]
