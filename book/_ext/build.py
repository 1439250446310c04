"""Build the book with Jupyter Book 1: chapters read (and executed) in parallel, the last good book
kept, and only what a student can act on shown.

Usage (from the project folder)::

    python book/_ext/build.py [--jobs N] [jupyter-book build arguments]

``--jobs`` defaults to the number of CPUs. The arguments after it are passed to
``jupyter-book build`` as they are (``. --builder html -n -W --keep-going`` in the Makefile);
``_config.yml`` and ``_toc.yml`` stay the only configuration.

- **In parallel.** The chapters execute "inline": each notebook runs in its own kernel while Sphinx
  reads it, so that the ``{eval}`` roles of its Markdown cells can show the kernel's values. Sphinx
  can read several documents at once (one process per job), but ``jupyter-book build`` has no
  option for it: its Sphinx is given ``parallel`` = the number of jobs.
- **The last good book stays.** Jupyter Book writes into ``<output>/_build`` (``<output>`` is
  ``--path-output``, else the book's folder). The build goes to ``<output>/_build/next`` first, and
  its ``html`` (or other builder's folder) replaces ``<output>/_build/html`` only when the whole
  build succeeded. A failed build leaves ``_build/html`` as it was and keeps its error reports and
  logs in ``_build/reports`` (removed by the next good build).
- **Quiet.** Sphinx's progress, Jupyter Book's banners and everything the build's processes write
  (the chapters' kernels too: each says on its stderr that it "is running over TCP without
  encryption", true of any kernel on this machine and nothing a student can act on) go to
  ``_build/next/build.log``, kept in ``_build/reports`` when the build fails. The output is a line
  saying what is built, the build's warnings (each one fails the build: ``-W``), and where the book
  is; or, when a chapter failed, which chapter and its error's own message, one line each, at the
  end. (The kernels could use the IPC transport instead of TCP, but each runs in its chapter's
  folder, where jupyter_client's relative socket paths no longer point at the build's.)
"""

from __future__ import annotations

import contextlib
import functools
import io
import os
import re
import shutil
import sys
import time
from collections.abc import Iterator
from pathlib import Path

#: Folders of ``_build`` that are the build's working files, not its output.
WORK = {".doctrees", "jupyter_execute", ".jupyter_cache"}
#: Warnings shown at most (the rest are counted; all are in ``_build/reports/warnings.log``).
SHOWN = 20

_ANSI = re.compile(r"\x1b\[[0-9;?]*[A-Za-z]")
#: A Sphinx warning record: ``[location: ]WARNING: message``.
_RECORD = re.compile(r"^(?:(?P<location>[^\n]*?): )?(?:WARNING|ERROR|CRITICAL): ")
#: A line that one of the book's extensions writes for the student (``note: message``), such as the
#: report's sections still to write (book/_ext/handin.py): shown before the line saying where the book is.
_NOTE = "note: "
#: The last line of a Python traceback: ``LabkitError: message`` (an exception's name, a colon).
_EXCEPTION = re.compile(r"^[A-Za-z_][\w.]*(?:: |$)")
#: myst-nb's two warnings for a chapter whose cell raised; its own line replaces them.
_EXEC_FAILED = re.compile(r"Executing notebook failed|Notebook exception traceback saved in")


def _skip_avoidable_waits() -> None:
    """Two waits of the build that buy nothing for this book (about 5 s of a 20 s build here).

    - jsonschema, which Jupyter Book imports to check ``_config.yml`` and ``_toc.yml``, compiles
      38 grammars at import (2.6 s, before any chapter runs) when the optional package
      ``rfc3987_syntax`` is installed (JupyterLab's dependencies bring it); it only serves the
      "iri" string format, which Jupyter Book's schemas do not use. It is hidden from the build.
    - Each chapter's kernel is shut down gracefully by default: nbclient asks it to stop and
      polls until it has (about 0.4 s a chapter, inside the parallel readers). The chapters keep
      nothing in their kernels, so the kernel is stopped at once.
    """
    sys.modules.setdefault("rfc3987_syntax", None)  # `import rfc3987_syntax` now raises ImportError
    from nbclient import NotebookClient

    NotebookClient.shutdown_kernel.default_value = "immediate"


def error_line(report: str) -> str:
    """A chapter's error in one line, from its report (myst-nb's ``reports/<chapter>.err.log``).

    Parameters
    ----------
    report : str
        The report: the build's traceback of nbclient's CellExecutionError, whose message ends
        with the kernel's traceback of the cell (with ANSI colours), or a cell's timeout.

    Returns
    -------
    str
        The error's own message as the kernel ended it (``LabkitError: ...``), colours removed,
        a message of several lines joined into one; for a timeout, nbclient's sentence.
    """
    lines = [line.strip() for line in _ANSI.sub("", report).splitlines()]
    lines = [line for line in lines if line]
    for line in lines:
        if "A cell timed out while it was being executed" in line:
            return line[line.index("A cell timed out"):]
    if not lines:
        return "(the report is empty)"
    last = next((i for i in range(len(lines) - 1, -1, -1) if _EXCEPTION.match(lines[i])), len(lines) - 1)
    return " ".join(lines[last:])


def chapter_failures(reports: Path, source: Path = Path(".")) -> list[str]:
    """One line per chapter whose cell raised: ``book/06_part_a.ipynb: LabkitError: ...``.

    Parameters
    ----------
    reports : Path
        A build's ``reports`` folder (``<chapter docname>.err.log`` files).
    source : Path
        The book's folder, where the chapters are (to name a chapter by its file).

    Returns
    -------
    list of str
        In the order of the chapters' names (the order of the book).
    """
    out = []
    for log in sorted(reports.rglob("*.err.log")):
        docname = log.relative_to(reports).as_posix()[: -len(".err.log")]
        chapter = next((f"{docname}{ext}" for ext in (".ipynb", ".md") if (source / f"{docname}{ext}").is_file()),
                       docname)
        out.append(f"{chapter}: {error_line(log.read_text(encoding='utf-8', errors='replace'))}")
    return out


class _Log(io.TextIOBase):
    """A text stream into a log file that can keep what is written to it.

    Sphinx's warning handler writes each record in one ``write`` (``location: WARNING: message``):
    with ``keep``, those are kept in :attr:`records`, and anything else (a Python warning, a
    traceback) in :attr:`other`. A line for the student (``note: ...``, on either stream) is kept
    in :attr:`notes`, a list the streams of one log share.
    """

    def __init__(self, file, keep: bool, notes: list[str] | None = None) -> None:
        self.file = file
        self.keep = keep
        self.records: list[str] = []
        self.other: list[str] = []
        self.notes: list[str] = [] if notes is None else notes

    def write(self, text: str) -> int:
        self.file.write(text)
        self.file.flush()
        plain = _ANSI.sub("", text).rstrip("\n")
        if plain.startswith(_NOTE):
            self.notes.append(plain[len(_NOTE):])
        elif self.keep and plain:
            (self.records if _RECORD.match(plain) else self.other).append(plain)
        return len(text)

    def isatty(self) -> bool:
        return False

    @property
    def encoding(self) -> str:
        return "utf-8"


@contextlib.contextmanager
def _into(log_path: Path) -> Iterator[_Log]:
    """Send the process's stdout and stderr into ``log_path``, their file descriptors too (the
    kernels', Sphinx's readers'); yield the stderr stream, which keeps what was written to it."""
    sys.stdout.flush()
    sys.stderr.flush()
    saved = os.dup(1), os.dup(2)
    with open(log_path, "w", encoding="utf-8", errors="replace") as file:
        log = _Log(file, keep=True)
        old = sys.stdout, sys.stderr
        os.dup2(file.fileno(), 1)
        os.dup2(file.fileno(), 2)
        sys.stdout, sys.stderr = _Log(file, keep=False, notes=log.notes), log
        try:
            yield log
        finally:
            sys.stdout, sys.stderr = old
            os.dup2(saved[0], 1)
            os.dup2(saved[1], 2)
            for fd in saved:
                os.close(fd)


def _jupyter_book(argv: list[str], jobs: int) -> int:
    """Run ``jupyter-book build ARGV`` with ``jobs`` parallel readers; its exit status."""
    import jupyter_book.sphinx
    from sphinx.util.console import nocolor

    nocolor()  # the output is a log file
    jupyter_book.sphinx.build_sphinx = functools.partial(jupyter_book.sphinx.build_sphinx, jobs=jobs)
    from jupyter_book.cli.main import main as jupyter_book_main

    try:
        jupyter_book_main(["build", *argv], standalone_mode=False)
    except SystemExit as exc:  # jupyter-book exits with 1 on a failed build
        return int(exc.code or 0)
    except Exception as exc:  # noqa: BLE001 - Jupyter Book's own failure
        if exc.__cause__ is None:  # else it printed the cause already, and this is its "look above" box
            print(f"{type(exc).__name__}: {exc}", file=sys.stderr)
        return 1
    return 0


def _options(argv: list[str]) -> tuple[Path, Path, list[str]]:
    """(the book's folder, the output folder, ARGV with ``--path-output`` taken out)."""
    from jupyter_book.cli.main import build

    ctx = build.make_context("build", list(argv))
    source = Path(ctx.params["path_source"])
    output = Path(ctx.params["path_output"]) if ctx.params.get("path_output") else (
        source if source.is_dir() else source.parent)
    rest, skip = [], False
    for arg in argv:
        if skip:
            skip = False
        elif arg == "--path-output":
            skip = True
        elif not arg.startswith("--path-output="):
            rest.append(arg)
    return source, output, rest


def _replace(new: Path, old: Path) -> None:
    """Put the folder ``new`` in the place of ``old`` (renames: a reader sees one or the other)."""
    aside = old.with_name(f".{old.name}.old")
    shutil.rmtree(aside, ignore_errors=True)
    if old.exists():
        old.rename(aside)
    new.rename(old)
    shutil.rmtree(aside, ignore_errors=True)


def _recover(out: Path) -> None:
    """A book set aside by a replacement that was cut short goes back to its place."""
    for aside in out.glob(".*.old"):
        name = aside.name[1:-len(".old")]
        if not (out / name).exists():
            aside.rename(out / name)


def _show(records: list[str], cwd: str) -> list[str]:
    """The warnings as a student reads them: paths relative to the working folder."""
    return [r.replace(cwd, "") for r in records]


def _rel(path: Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:  # another drive (Windows)
        return str(path)


def build(argv: list[str], jobs: int, say=print) -> int:
    """Build into ``_build/next``, then replace the output with it if the build succeeded.

    Parameters
    ----------
    argv : list of str
        ``jupyter-book build`` arguments.
    jobs : int
        Chapters read at a time.
    say : callable
        Prints a line for the student.

    Returns
    -------
    int
        Jupyter Book's exit status (0: the book was replaced).
    """
    from labkit.preflight import toc_chapters

    source, output, rest = _options(argv)
    out = output / "_build"
    stage = out / "next"
    reports = out / "reports"
    out.mkdir(parents=True, exist_ok=True)
    _recover(out)
    if stage.exists():  # a build that was cut short
        shutil.rmtree(stage)
    stage.mkdir()
    lab = os.environ.get("LABKIT_CONFIG") or "the shipped lab (data/lab.toml)"
    n = len(toc_chapters(source)) if (source / "_toc.yml").is_file() else 0
    chapters = f"{n} chapter{'s' if n != 1 else ''}" if n else "its chapters"
    say(f"Building the book from {lab}: {chapters}, {jobs} at a time ...")
    t0 = time.perf_counter()
    try:
        with _into(stage / "build.log") as log:
            status = _jupyter_book([*rest, "--path-output", str(stage)], jobs)
        built = stage / "_build"
        if status == 0:
            made = [p for p in built.iterdir() if p.is_dir() and p.name not in WORK]
            for folder in made:
                _replace(folder, out / folder.name)
            shutil.rmtree(reports, ignore_errors=True)
            index = out / "html" / "index.html"
            where = f"open {_rel(index)}" if index.is_file() else f"it is in {_rel(out)}"
            for note in log.notes:
                say(note)
            say(f"Built in {time.perf_counter() - t0:.0f} s: {where}")
            return 0
        # Failed: _build/html stays as it was; the reports and logs go to _build/reports.
        failed_html = next((p for p in built.iterdir() if (p / "reports").is_dir()), None) if built.is_dir() else None
        shutil.rmtree(reports, ignore_errors=True)
        if failed_html is not None:
            (failed_html / "reports").rename(reports)
        else:
            reports.mkdir()
        (stage / "build.log").rename(reports / "build.log")
        (reports / "warnings.log").write_text("".join(f"{r}\n" for r in log.records), encoding="utf-8")
        failures = chapter_failures(reports, source)
        kept = (f"the last good book is kept in {_rel(out / 'html')}" if (out / "html" / "index.html").is_file()
                else f"there is no book in {_rel(out / 'html')} yet")
        logs = _rel(reports)
        cwd = os.getcwd() + os.sep
        if failures:  # what a failed chapter left undefined fails the rest: its error is the cause
            after = [r for r in log.records if not _EXEC_FAILED.search(r)]
            n = len(failures)
            say(f"The book was not built: {n} chapter{'s' if n > 1 else ''} failed, below"
                f" ({len(after)} warnings follow from {'them' if n > 1 else 'it'}); {kept};"
                f" this build's logs are in {logs}")
            for line in failures:
                say(line)
        elif log.records:
            for line in _show(log.records[:SHOWN], cwd):
                say(line)
            n = len(log.records)
            more = f", the first {SHOWN} above" if n > SHOWN else " above"
            say(f"The book was not built: {n} warning{'s' if n > 1 else ''}{more} (-W makes each one an error);"
                f" {kept}; this build's logs are in {logs}")
        else:  # no warning: Jupyter Book or Sphinx itself failed, and said why on its stderr
            for line in _show(log.other[-SHOWN:], cwd):
                say(line)
            say(f"The book was not built (status {status}); {kept}; this build's logs are in {logs}")
        return status or 1
    finally:
        shutil.rmtree(stage, ignore_errors=True)


def main(argv: list[str]) -> int:
    """Run ``jupyter-book build`` with ``jobs`` parallel readers; return its exit status."""
    jobs = os.cpu_count() or 1
    if argv[:1] == ["--jobs"]:
        try:
            jobs = max(1, int(argv[1]))
        except (IndexError, ValueError):
            print("build.py: --jobs expects a whole number", file=sys.stderr)
            return 2
        argv = argv[2:]
    _skip_avoidable_waits()
    import click

    try:
        return build(argv, jobs, say=functools.partial(print, flush=True))
    except click.ClickException as exc:  # arguments jupyter-book build does not take
        print(f"build.py: {exc.format_message()}", file=sys.stderr)
        return 2
    except OSError as exc:  # the output folder cannot be written or cleaned: the OS names the file
        print(f"build.py: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
