"""A book built once is not built again until something it is built from changed, and then shows the change.

``book/_ext/build.py`` records what each book was built from (``_build/html/_labkit_build.json``: the
lab file, the SHA-256 of it and of every file it names, of the chapters, the configuration, the
book's extensions and labkit, the installed packages, the arguments). A build whose record would be
the same does nothing; a build after a chapter's file changed reads only the chapters that changed
(Sphinx's saved environment, every page written again); anything else builds the whole book.

The tests with a stand-in for ``jupyter-book build`` check the decisions; those marked ``book``
build small books (copies of chapters, in temporary folders) and read their pages: after τ changes
in the lab file (outside the repository, ``LABKIT_CONFIG``), and after the step test it names
changes, the page shows the new K; a chapter read again gives the pages a clean build gives.
"""

from __future__ import annotations

import hashlib
import importlib.util
import json
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from browser import ROOT, notebook

DATA = ROOT / "data"

_spec = importlib.util.spec_from_file_location("book_build", ROOT / "book" / "_ext" / "build.py")
build = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(build)

#: Jupyter Book's command line imports a name click deprecates (a warning Python shows only in tests).
jupyter_book_cli = pytest.mark.filterwarnings("ignore:'BaseCommand' is deprecated:DeprecationWarning")


def lab_copy(folder: Path) -> Path:
    """The shipped lab file and its data files, copied into ``folder``: a student's lab folder. Returns the lab file."""
    folder.mkdir(parents=True, exist_ok=True)
    for name in ("lab.toml", "ROT445.M", "ROT335.M", "A_VIRTUAL.M", "B_VIRTUAL.M"):
        shutil.copy2(DATA / name, folder / name)
    return folder / "lab.toml"


def edit_tau(lab: Path) -> None:
    """τ changed in the lab file as a student changes it: the shipped file's text edited, its comments kept
    (text on purpose: the edit of the file is what the test makes, not a lab of other values)."""
    text = lab.read_text(encoding="utf-8")
    assert "tau = 0.041" in text, "tau = 0.041 is not in the lab file: the test would change nothing"
    lab.write_text(text.replace("tau = 0.041", "tau = 0.030"), encoding="utf-8")


# ----------------------------------------------------------------------------- the decisions


class FakeJupyterBook:
    """Stands in for ``jupyter-book build``: writes a page and Sphinx's working folders, records its calls."""

    def __init__(self) -> None:
        self.calls: list[dict] = []

    def __call__(self, argv, jobs, write_all=False):
        import parallel_safe  # noqa: PLC0415 - the module build.py set (book/_ext is on sys.path by now)

        stage = Path(argv[argv.index("--path-output") + 1]) / "_build"
        self.calls.append({"write_all": write_all, "reread": set(parallel_safe.REREAD),
                           "kept": (stage / ".doctrees").is_dir()})
        for folder in ("html", ".doctrees", "jupyter_execute"):
            (stage / folder).mkdir(parents=True, exist_ok=True)
        (stage / "html" / "index.html").write_text(f"build {len(self.calls)}", encoding="utf-8")
        return 0


@pytest.fixture
def book(tmp_path, monkeypatch):
    """A book folder (configuration, two chapters) and a lab outside it; the working folder is the book's."""
    folder = tmp_path / "book"
    (folder / "book").mkdir(parents=True)
    (folder / "_config.yml").write_text("title: t\n", encoding="utf-8")
    (folder / "_toc.yml").write_text("format: jb-book\nroot: book/a\nchapters:\n- file: book/b\n", encoding="utf-8")
    notebook(folder / "book" / "a.ipynb", "x = 1")
    notebook(folder / "book" / "b.ipynb", "y = 2")
    lab = lab_copy(tmp_path / "lab")
    monkeypatch.setenv("LABKIT_CONFIG", str(lab))
    monkeypatch.chdir(folder)
    fake = FakeJupyterBook()
    monkeypatch.setattr(build, "_jupyter_book", fake)
    return folder, lab, fake


def run(said: list[str] | None = None) -> int:
    return build.build([".", "--builder", "html", "-n", "-W", "--keep-going"], 2,
                       say=(said if said is not None else []).append, warm=False)


@jupyter_book_cli
def test_the_record_names_the_lab_file_and_the_hash_of_every_file_it_names(book):
    folder, lab, fake = book
    assert run() == 0
    record = json.loads((folder / "_build" / "html" / "_labkit_build.json").read_text(encoding="utf-8"))
    assert record["lab_file"] == str(lab.resolve())
    files = [lab, *(lab.parent / n for n in ("ROT445.M", "A_VIRTUAL.M", "B_VIRTUAL.M", "ROT335.M"))]
    for path in files:
        assert record["inputs"][str(path.resolve())] == hashlib.sha256(path.read_bytes()).hexdigest(), path
    # no set-point profile named: the shipped one is read, and recorded
    assert any(p.endswith("INPUT.TXT") for p in record["inputs"]), record["inputs"]
    assert record["sources"]["book/a.ipynb"] == hashlib.sha256((folder / "book/a.ipynb").read_bytes()).hexdigest()
    assert any(p.endswith("labkit/lab/core.py") for p in record["sources"]), "labkit's files are not recorded"
    # the working files kept with the book carry the same record
    assert json.loads((folder / "_build" / ".doctrees" / "_labkit_build.json").read_text(encoding="utf-8")) == record


@jupyter_book_cli
def test_nothing_changed_nothing_built(book):
    folder, lab, fake = book
    assert run() == 0
    said: list[str] = []
    assert run(said) == 0
    assert len(fake.calls) == 1, "the book was built again"
    assert len(said) == 1 and "up to date" in said[0] and said[0].endswith("open _build/html/index.html"), said
    assert (folder / "_build" / "html" / "index.html").read_text(encoding="utf-8") == "build 1"


@jupyter_book_cli
@pytest.mark.parametrize("what", ["the lab file", "a step test it names", "a run it names", "the lab file's path"])
def test_a_change_of_the_lab_builds_every_chapter(book, what, monkeypatch, tmp_path):
    folder, lab, fake = book
    assert run() == 0
    if what == "the lab file":
        edit_tau(lab)
    elif what == "a step test it names":
        shutil.copy2(DATA / "ROT335.M", lab.parent / "ROT445.M")
    elif what == "a run it names":
        (lab.parent / "A_VIRTUAL.M").write_bytes((lab.parent / "A_VIRTUAL.M").read_bytes() + b"\n")
    else:
        other = lab_copy(tmp_path / "other")
        monkeypatch.setenv("LABKIT_CONFIG", str(other))
    said: list[str] = []
    assert run(said) == 0
    assert len(fake.calls) == 2, f"{what} changed, and the book was not built again"
    assert fake.calls[1]["reread"] == set() and not fake.calls[1]["write_all"], "not a build of every chapter"
    assert "13 chapters" not in said[0] and "2 chapters" in said[0], said[0]


@jupyter_book_cli
def test_a_run_recorded_after_the_build_builds_again(book):
    folder, lab, fake = book
    (lab.parent / "B_VIRTUAL.M").unlink()  # not recorded yet
    assert run() == 0
    record = json.loads((folder / "_build" / "html" / "_labkit_build.json").read_text(encoding="utf-8"))
    assert str((lab.parent / "B_VIRTUAL.M").resolve()) not in record["inputs"], "a file that is not there is recorded"
    assert str((lab.parent / "A_VIRTUAL.M").resolve()) in record["inputs"]
    shutil.copy2(DATA / "B_VIRTUAL.M", lab.parent / "B_VIRTUAL.M")
    said: list[str] = []
    assert run(said) == 0 and len(fake.calls) == 2 and "B_VIRTUAL.M changed" in said[0], said


@jupyter_book_cli
def test_a_changed_chapter_is_read_again_alone_with_every_page_written(book):
    folder, lab, fake = book
    assert run() == 0
    chapter = folder / "book" / "b.ipynb"
    chapter.write_text(chapter.read_text(encoding="utf-8").replace("y = 2", "y = 3"), encoding="utf-8")
    said: list[str] = []
    assert run(said) == 0
    assert fake.calls[1] == {"write_all": True, "reread": {"book/b"}, "kept": True}, fake.calls[1]
    assert "the 1 chapter that changed, of 2" in said[0] and "book/b.ipynb changed" in said[0], said


@jupyter_book_cli
@pytest.mark.parametrize("what", ["_config.yml", "a file beside the chapters", "labkit", "the kept working files"])
def test_anything_else_builds_the_whole_book(book, what, monkeypatch):
    folder, lab, fake = book
    assert run() == 0
    chapter = folder / "book" / "b.ipynb"
    chapter.write_text(chapter.read_text(encoding="utf-8").replace("y = 2", "y = 3"), encoding="utf-8")
    if what == "_config.yml":
        (folder / "_config.yml").write_text("title: another\n", encoding="utf-8")
    elif what == "a file beside the chapters":
        (folder / "book" / "figure.svg").write_text("<svg/>", encoding="utf-8")
    elif what == "labkit":
        sources = build.book_sources
        monkeypatch.setattr(build, "book_sources", lambda source: {**sources(source), "/x/labkit/lab.py": "0" * 64})
    else:
        shutil.rmtree(folder / "_build" / "jupyter_execute")
    assert run() == 0
    assert fake.calls[1]["reread"] == set() and not fake.calls[1]["kept"], fake.calls[1]


# ----------------------------------------------------------------------------- real builds


def small_book(folder: Path, *chapters: str, edit=None) -> Path:
    """A book of the given chapters (copies, the first one its root), with the project's configuration and extensions."""
    (folder / "book").mkdir(parents=True)
    shutil.copy2(ROOT / "_config.yml", folder / "_config.yml")
    shutil.copytree(ROOT / "book" / "_ext", folder / "book" / "_ext", ignore=shutil.ignore_patterns("__pycache__"))
    for name in chapters:
        shutil.copy2(ROOT / "book" / f"{name}.ipynb", folder / "book" / f"{name}.ipynb")
    rest = "".join(f"- file: book/{c}\n" for c in chapters[1:])
    (folder / "_toc.yml").write_text(f"format: jb-book\nroot: book/{chapters[0]}\n"
                                     + (f"chapters:\n{rest}" if rest else ""), encoding="utf-8")
    return folder


def build_book(folder: Path, *extra: str, **env: str) -> subprocess.CompletedProcess:
    """``book/_ext/build.py`` of the book in ``folder`` (warnings allowed: its chapters name others it does not have)."""
    import os

    environ = {k: v for k, v in os.environ.items() if k != "LABKIT_CONFIG"} | env
    return subprocess.run([sys.executable, str(folder / "book" / "_ext" / "build.py"), "--jobs", "2", ".",
                           "--builder", "html", *extra], cwd=folder, env=environ, stdout=subprocess.PIPE,
                          stderr=subprocess.STDOUT, text=True, timeout=900)


def page_text(html: Path, whole: bool = False) -> str:
    """The text of a built page's content (``whole``: of the whole page, navigation too), spaces collapsed."""
    from bs4 import BeautifulSoup

    soup = BeautifulSoup(html.read_text(encoding="utf-8"), "html.parser")
    part = soup if whole else (soup.find("main") or soup)
    return " ".join(part.get_text(" ").split())


def chapter_4(folder: Path) -> str:
    return page_text(folder / "_build" / "html" / "book" / "04_root_locus.html")


def expected_K(lab: Path) -> str:
    """K as the book writes it, for the lab in ``lab`` as it is now."""
    from labkit import Lab, display

    return str(display.values(Lab.load(lab)).K)


def shows_only(folder: Path, new: str, old: str) -> None:
    """Chapter 4's page shows K = ``new`` (in its text, its equation, its output) and nowhere the ``old`` K."""
    assert new != old, "the test changes nothing"
    text = chapter_4(folder)
    assert new in text, f"the page does not show the new K ({new})"
    assert old not in text, f"the page still shows the K of before the change ({old})"


@pytest.mark.book
def test_after_tau_or_a_named_file_changes_the_page_shows_the_new_K(tmp_path):
    folder = small_book(tmp_path / "book", "04_root_locus")
    lab = lab_copy(tmp_path / "lab")
    first = build_book(folder, LABKIT_CONFIG=str(lab))
    assert first.returncode == 0, first.stdout[-3000:]
    assert expected_K(lab) in chapter_4(folder)
    again = build_book(folder, LABKIT_CONFIG=str(lab))
    assert again.returncode == 0 and "up to date" in again.stdout, again.stdout[-3000:]
    # τ changes in the lab file
    before = expected_K(lab)
    edit_tau(lab)
    run = build_book(folder, LABKIT_CONFIG=str(lab))
    assert run.returncode == 0, run.stdout[-3000:]
    shows_only(folder, expected_K(lab), before)
    # the step test the lab names changes (its bytes; the same file name)
    before = expected_K(lab)
    shutil.copy2(DATA / "ROT335.M", lab.parent / "ROT445.M")
    run = build_book(folder, LABKIT_CONFIG=str(lab))
    assert run.returncode == 0, run.stdout[-3000:]
    shows_only(folder, expected_K(lab), before)


def pages(html: Path) -> dict[str, str]:
    return {p.relative_to(html).as_posix(): page_text(p, whole=True) for p in sorted((html / "book").glob("*.html"))}


@pytest.mark.book
def test_a_chapter_read_again_gives_the_pages_a_clean_build_gives(tmp_path):
    folder = small_book(tmp_path / "book", "02_discretisation", "03_ragazzini")
    assert (first := build_book(folder)).returncode == 0, first.stdout[-3000:]
    chapter = folder / "book" / "03_ragazzini.ipynb"
    nb = json.loads(chapter.read_text(encoding="utf-8"))
    heading = next(c for c in nb["cells"] if c["cell_type"] == "markdown" and "\n## " in "".join(c["source"]))
    heading["source"] = "".join(heading["source"]).replace("\n## ", "\n## A changed heading, and ", 1)
    code = next(c for c in nb["cells"] if c["cell_type"] == "code")
    code["source"] = "".join(code["source"]) + "\nchanged = 'the cell changed'"
    chapter.write_text(json.dumps(nb, indent=1), encoding="utf-8")
    again = build_book(folder)
    assert again.returncode == 0, again.stdout[-3000:]
    assert "the 1 chapter that changed, of 2" in again.stdout, again.stdout
    assert "A changed heading" in page_text(folder / "_build" / "html" / "book" / "03_ragazzini.html")
    clean = tmp_path / "clean"
    shutil.copytree(folder, clean, ignore=shutil.ignore_patterns("_build"))
    assert (fresh := build_book(clean)).returncode == 0, fresh.stdout[-3000:]
    assert pages(folder / "_build" / "html") == pages(clean / "_build" / "html")
