"""Build the book with Jupyter Book 1: only when something it is built from changed, its chapters read
(and executed) in parallel in warm kernels, the last good book kept, and only what a student can act on shown.

Usage (from the project folder)::

    python book/_ext/build.py [--jobs N] [--cold-kernels] [jupyter-book build arguments]

``--jobs`` defaults to twice the number of CPUs: a chapter's reader and its kernel wait on each
other (a cell's request and its outputs), so two chapters a core keep the cores busy (measured on
two cores, a clean build of the 13 chapters: 10.9 s two at a time, 9.2 to 9.9 s four at a time).
The arguments after it are passed to
``jupyter-book build`` as they are (``. --builder html -n -W --keep-going`` in the Makefile);
``_config.yml`` and ``_toc.yml`` stay the only configuration.

- **Nothing changed, nothing built.** Every good build records what it was built from in
  ``_build/html/_labkit_build.json`` (below). A build whose record would be the same says the book
  is up to date and stops. When only chapters' files changed, Sphinx reads those chapters again
  (executing them) from the environment the last build kept (``_build/.doctrees``, with the
  outputs in ``_build/jupyter_execute``), and writes every page again, since a page shows other
  pages' numbers and titles. Any other change (the lab file or a file it names, ``_config.yml``,
  ``_toc.yml``, a file beside the chapters, the book's extensions, labkit, the installed packages,
  the arguments) builds every chapter from clean. Content hashes decide, not file times.
- **The record**, ``_build/html/_labkit_build.json`` (JSON, keys sorted; written only by a build that
  succeeded, in the same folder swap as the pages, so that it always describes the book beside it)::

      {"lab_file": "/abs/path/lab.toml",              # the lab the book shows ($LABKIT_CONFIG, else the shipped one)
       "inputs": {"/abs/path/lab.toml": "<sha256>",   # the lab file and every file its lab reads, by absolute
                  "/abs/path/ROT445.M": "<sha256>",   # path: the files it names (step tests, runs, set-point
                  ...},                               # profile; one not there, a run not recorded yet, is left
                                                      # out) and the shipped set-point profile when it names none
       "sources": {"book/03_ragazzini.ipynb": "<sha256>", "_config.yml": "...", "/abs/labkit/lab.py": "...", ...},
       "environment": {"python": ..., "executable": ..., "packages": "<sha256 of the installed distributions>"},
       "arguments": [".", "--builder", "html", "-n", "-W", "--keep-going"]}

  The book is out of date against its lab when ``lab_file`` is not the lab asked for, a file of
  ``inputs`` now hashes otherwise or is gone, or a file the lab names is there and not in ``inputs``
  (a run recorded since). ``make pdf`` reads it for that (``labkit.tools.handin``).
- **In parallel, in warm kernels.** The chapters execute "inline": each notebook runs in its own
  kernel while Sphinx reads it, so that the ``{eval}`` roles of its Markdown cells can show the
  kernel's values. Sphinx can read several documents at once (one process per job), but
  ``jupyter-book build`` has no option for it: its Sphinx is given ``parallel`` = the number of
  jobs. Each kernel is forked from a parent that imported numpy, scipy, python-control,
  matplotlib, pandas and labkit once (``book/_ext/warm_kernels.py``, which says why that is safe);
  ``--cold-kernels`` starts each one afresh instead, as jupyter_client does.
- **The last good book stays.** Jupyter Book writes into ``<output>/_build`` (``<output>`` is
  ``--path-output``, else the book's folder). The build goes to ``<output>/_build/next`` first, and
  its ``html`` (or other builder's folder) replaces ``<output>/_build/html`` only when the whole
  build succeeded. A failed build leaves ``_build/html`` as it was and keeps its error reports and
  logs in ``_build/reports`` (removed by the next good build).
- **Quiet.** Sphinx's progress, Jupyter Book's banners and everything the build's processes write
  (the chapters' kernels too: each says on its stderr that it "is running over TCP without
  encryption", true of any kernel on this machine and nothing a student can act on) go to
  ``_build/next/build.log``, kept in ``_build/reports`` when the build fails. The output is a line
  saying what is built and why, the build's warnings (each one fails the build: ``-W``), and where
  the book is; or, when a chapter failed, for each such chapter at the end: the chapter and its
  cell as JupyterLab shows it (``cell [4]``, the heading above it, the line in it), then the
  error's last lines, plain text. The logs kept are plain text too, and name only files that are
  there after the build. (The kernels could use the IPC transport instead of TCP, but each runs in
  its chapter's folder, where jupyter_client's relative socket paths no longer point at the build's.)
"""

from __future__ import annotations

import contextlib
import functools
import hashlib
import io
import json
import os
import re
import shutil
import sys
import time
from collections.abc import Iterator
from pathlib import Path

#: Folders of ``_build`` that are the build's working files, not its output.
WORK = {".doctrees", "jupyter_execute", ".jupyter_cache"}
#: The working files kept with the book, for the next build to re-read only the chapters that changed:
#: Sphinx's environment and doctrees, and the chapters' outputs (images) they point to.
KEPT = (".doctrees", "jupyter_execute")
#: The seconds each chapter took to execute, in the last build (kept with Sphinx's environment).
SECONDS = "_labkit_seconds.json"
#: myst-nb's line for a chapter that executed: ``book/06_part_a.ipynb: Executed notebook in 3.47 seconds``.
_EXECUTED = re.compile(r"^(?P<path>\S+?)\.(?:ipynb|md): Executed notebook in (?P<s>[0-9.]+) seconds")
#: The build's record, in the built book's folder (``_build/html/_labkit_build.json``; see the docstring).
RECORD = "_labkit_build.json"
#: Folders and file suffixes that are caches, not sources.
_NOT_SOURCES = {"__pycache__", "_build"}
_CACHE_SUFFIXES = {".pyc", ".nbi", ".nbc"}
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


def sha256(path: Path) -> str | None:
    """The file's SHA-256 (hex), or None when there is no such file."""
    try:
        with open(path, "rb") as f:
            return hashlib.file_digest(f, "sha256").hexdigest()
    except (FileNotFoundError, NotADirectoryError, IsADirectoryError):
        return None


def lab_inputs(lab_file: Path) -> dict[str, str]:
    """The lab file and every file its lab reads, by absolute path: each one's SHA-256.

    The files are :func:`labkit.lab.input_files`, the list the hand-in's table of files is made
    from (one that is not there, a run not recorded yet, is left out), so that ``make pdf`` finds
    each of them recorded. A lab file that cannot be read gives itself alone (the build then says why).
    """
    from labkit.config import load_lab
    from labkit.errors import LabkitError
    from labkit.lab.files import input_files

    lab_file = lab_file.resolve()
    paths = [lab_file]
    try:
        paths += [path.resolve() for _, path in input_files(load_lab(lab_file))]
    except LabkitError:
        pass
    digests = {str(path): sha256(path) for path in dict.fromkeys(paths)}
    return {path: digest for path, digest in digests.items() if digest is not None}


def _files(folder: Path) -> Iterator[Path]:
    """The files under ``folder`` that a build reads (no caches, checkpoints or hidden files)."""
    for path in sorted(folder.rglob("*")):
        parts = path.relative_to(folder).parts
        if path.is_file() and not any(p.startswith(".") or p in _NOT_SOURCES for p in parts) \
                and path.suffix not in _CACHE_SUFFIXES:
            yield path


def book_sources(source: Path) -> dict[str, str]:
    """What the book is made of besides its lab: each file's SHA-256, by path (relative to ``source`` within it).

    ``_config.yml`` and ``_toc.yml``; every file in the folders of the chapters ``_toc.yml`` lists
    and under this folder (the book's extensions, this script); the labkit package the chapters
    import, its shipped data included (where it is installed: the repository's ``labkit/`` and
    ``data/`` for an editable install).
    """
    from importlib.util import find_spec

    from labkit.tools.preflight import toc_chapters

    source = source.resolve()
    files: list[Path] = [source / "_config.yml", source / "_toc.yml"]
    if (source / "_toc.yml").is_file():
        for folder in dict.fromkeys((source / c).parent for c in toc_chapters(source)):
            files += [p for p in sorted(folder.iterdir()) if p.is_file() and not p.name.startswith(".")]
    files += _files(Path(__file__).resolve().parent)
    for package in ("labkit", "labkit.shipped"):
        spec = find_spec(package)
        for location in (spec.submodule_search_locations or []) if spec else []:
            files += _files(Path(location))

    def name(path: Path) -> str:
        return path.relative_to(source).as_posix() if path.is_relative_to(source) else str(path)

    digests = {name(p): sha256(p) for p in dict.fromkeys(files)}
    return {path: digest for path, digest in digests.items() if digest is not None}


def environment() -> dict[str, str]:
    """The Python and the packages installed for it (the distributions' names and versions, hashed)."""
    import site

    folders = {*site.getsitepackages(), site.getusersitepackages(), *(p for p in sys.path if p.endswith("-packages"))}
    dists = sorted(name for folder in folders if os.path.isdir(folder) for name in os.listdir(folder)
                   if name.endswith((".dist-info", ".egg-info")))
    return {"python": sys.version, "executable": sys.executable,
            "packages": hashlib.sha256("\n".join(dists).encode()).hexdigest()}


def build_record(source: Path, lab_file: Path, argv: list[str]) -> dict:
    """What a build is made from, as :data:`RECORD` holds it (see the module's docstring)."""
    return {"lab_file": str(lab_file.resolve()), "inputs": lab_inputs(lab_file), "sources": book_sources(source),
            "environment": environment(), "arguments": list(argv)}


def read_record(html: Path) -> dict | None:
    """The record of the book in ``html`` (None when there is none, or it cannot be read)."""
    try:
        record = json.loads((html / RECORD).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return record if isinstance(record, dict) else None


def changes(old: dict | None, new: dict) -> list[str]:
    """What differs between the record of a built book and that of a build to make, a few words each.

    Returns
    -------
    list of str
        Empty when the book would be built from the same files, lab, packages and arguments.
    """
    if old is None:
        return ["no book built yet"]
    if old.get("lab_file") != new["lab_file"]:
        return [f"another lab file, {_rel(Path(new['lab_file']))}"]
    out = []
    for key in ("inputs", "sources"):
        a, b = old.get(key) or {}, new[key]
        out += [f"{_rel(Path(p)) if key == 'inputs' else p} changed" for p in sorted(a.keys() | b.keys())
                if a.get(p) != b.get(p)]
    if old.get("environment") != new["environment"]:
        out.append("the Python packages changed")
    if old.get("arguments") != new["arguments"]:
        out.append("other build arguments")
    return out


def rereads(out: Path, old: dict | None, new: dict, source: Path) -> set[str] | None:
    """The chapters a build has to read again (docnames), when only chapters changed; None: every chapter.

    Only chapters changed when the records differ in nothing but the files of chapters ``_toc.yml``
    lists (the same lab, its files, configuration, extensions, labkit, packages, arguments), and the
    working files kept with the book (:data:`KEPT`) are those of the very build that made it.
    """
    if old is None:
        return None
    from labkit.tools.preflight import toc_chapters

    chapters = {c.as_posix(): c.with_suffix("").as_posix() for c in toc_chapters(source)}
    a, b = old.get("sources") or {}, new["sources"]
    differ = {p for p in a.keys() | b.keys() if a.get(p) != b.get(p)}
    same_else = all(old.get(k) == new[k] for k in new if k != "sources")
    kept = all((out / k).is_dir() for k in KEPT) and read_record(out / KEPT[0]) == old
    if not (same_else and kept and differ and differ <= (a.keys() & b.keys()) and differ <= chapters.keys()):
        return None
    return {chapters[p] for p in differ}


def _seconds(log_text: str, cwd: Path) -> dict[str, float]:
    """Each chapter's execution time in a build's log, by docname."""
    out = {}
    for line in log_text.splitlines():
        match = _EXECUTED.match(line.strip())
        if match:
            path = Path(match["path"])
            with contextlib.suppress(ValueError):
                out[(path.relative_to(cwd) if path.is_absolute() else path).as_posix()] = float(match["s"])
    return out


def _skip_avoidable_waits() -> None:
    """Three waits of the build that buy nothing for this book (2.6 s before the first chapter, then 0.6 s a chapter).

    - jsonschema, which Jupyter Book imports to check ``_config.yml`` and ``_toc.yml``, compiles
      38 grammars at import (2.6 s, before any chapter runs) when the optional package
      ``rfc3987_syntax`` is installed (JupyterLab's dependencies bring it); it only serves the
      "iri" string format, which Jupyter Book's schemas do not use. It is hidden from the build.
    - Each chapter's kernel is shut down gracefully by default: nbclient asks it to stop and
      polls until it has (about 0.4 s a chapter, inside the parallel readers). The chapters keep
      nothing in their kernels, so the kernel is stopped at once.
    - Once a new kernel has answered, jupyter_client's ``wait_for_ready`` empties the kernel's
      IOPub channel until nothing has come for 0.2 s: 0.2 s of every chapter spent waiting.
      nbclient reads only the IOPub messages that answer its own requests (their parent's id), so
      the messages that came before are left unread instead (:func:`_wait_for_ready`).
    """
    sys.modules.setdefault("rfc3987_syntax", None)  # `import rfc3987_syntax` now raises ImportError
    from jupyter_client.asynchronous.client import AsyncKernelClient
    from nbclient import NotebookClient

    NotebookClient.shutdown_kernel.default_value = "immediate"
    AsyncKernelClient.wait_for_ready = _wait_for_ready


async def _wait_for_ready(self, timeout: float | None = None) -> None:
    """jupyter_client 8's ``KernelClient.wait_for_ready`` without its last 0.2 s wait.

    As there: ask for the kernel's info until it answers on the shell channel and an IOPub message
    has come (IOPub is connected); a kernel that died, or no answer within ``timeout`` seconds,
    raises RuntimeError. What else IOPub holds is left there, not waited for.
    """
    from queue import Empty

    deadline = time.monotonic() + (float("inf") if timeout is None else timeout)
    while True:
        self.kernel_info()
        try:
            msg = await self.shell_channel.get_msg(timeout=1)
        except Empty:
            pass
        else:
            if msg["msg_type"] == "kernel_info_reply":
                try:
                    await self.iopub_channel.get_msg(timeout=0.2)
                except Empty:
                    pass
                else:
                    self._handle_kernel_info_reply(msg)
                    return
        if not await self._async_is_alive():
            raise RuntimeError("Kernel died before replying to kernel_info")
        if time.monotonic() > deadline:
            raise RuntimeError(f"Kernel didn't respond in {timeout:.0f} seconds")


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


#: nbclient's message of a failed cell: the cell's source between two lines of dashes, then the kernel's traceback.
_FAILED_CELL = re.compile(r"An error occurred while executing the following cell:\n-{18}\n(?P<source>.*?)\n-{18}\n"
                          r"(?P<traceback>.*)", re.S)
#: A frame of IPython's traceback: the cell's (``Cell In[4], line 2``) or a module's (``File /x/y.py:12, in f()``).
_FRAME = re.compile(r"^(?:Cell In\[(?P<count>\d+)\], line (?P<line>\d+)(?:, in .+)?|File .+:\d+, in .+)$")
#: The line IPython points at in a frame (``----> 2 outr.plot()``).
_ARROW = re.compile(r"^-*> +\d+")
#: Lines of the error shown at most, after the line that names the cell.
ERROR_LINES = 8


def _heading(markdown: str) -> str | None:
    """The last heading of a Markdown cell (outside fenced code), as its text."""
    found, fence = None, None
    for line in markdown.splitlines():
        stripped = line.strip()
        if stripped.startswith(("```", "~~~")):
            marker = stripped[:3]
            fence = None if fence == marker else (fence or marker)
        elif fence is None and re.match(r"^#{1,6}\s+\S", stripped):
            found = stripped.lstrip("#").strip()
    return found


def failed_cell(report: str, notebook: Path | None) -> tuple[str, list[str]]:
    """Where a chapter failed, as JupyterLab shows the cell, and the error's last lines.

    Parameters
    ----------
    report : str
        The chapter's report (myst-nb's ``<chapter>.err.log``): the build's traceback of nbclient's
        CellExecutionError, whose message holds the cell's source and the kernel's traceback.
    notebook : Path or None
        The chapter's notebook, to find the cell in (by its source).

    Returns
    -------
    where : str
        ``cell [4], under the heading "The root locus", line 2`` (what can be found of it:
        the cell's number is its execution count after Run All; the line is the kernel's).
    lines : list of str
        The error's last lines, plain text: the line of the cell the kernel points at, the last
        frame's, and the error's own message (``NameError: name 'outr' is not defined``).
    """
    plain = _ANSI.sub("", report)
    match = _FAILED_CELL.search(plain)
    if match is None:
        return "", [error_line(report)]
    source, tb = match["source"], [line.rstrip() for line in match["traceback"].splitlines()]
    tb = [line for line in tb if line.strip() and not set(line.strip()) <= {"-"}]
    frames = [i for i, line in enumerate(tb) if _FRAME.match(line.strip())]
    cell = _FRAME.match(tb[frames[0]].strip()) if frames and tb[frames[0]].strip().startswith("Cell In[") else None
    last = next((i for i in range(len(tb) - 1, -1, -1) if _EXCEPTION.match(tb[i])), None)
    lines: list[str] = []
    for k, i in enumerate(frames):
        if k in (0, len(frames) - 1):  # the cell's frame and the innermost one
            stop = frames[k + 1] if k + 1 < len(frames) else (last if last is not None else len(tb))
            body = tb[i + 1:stop]
            arrows = [line for line in body if _ARROW.match(line.strip())]
            lines += ([] if k == 0 and cell is not None else [tb[i].strip()]) + (arrows or body[-2:])
    lines += tb[last:] if last is not None else [error_line(report)]
    lines = lines[-ERROR_LINES:]
    parts = []
    count = cell["count"] if cell is not None else None
    heading = None
    if notebook is not None and notebook.is_file():
        try:
            cells = json.loads(notebook.read_text(encoding="utf-8")).get("cells", [])
        except ValueError:
            cells = []
        text = ["".join(c.get("source", "")) for c in cells]
        code = [i for i, c in enumerate(cells) if c.get("cell_type") == "code"]
        found = next((i for i in code if text[i].rstrip() == source.rstrip()), None)
        if found is not None:
            count = count or str(code.index(found) + 1)
            heading = next((h for i in range(found - 1, -1, -1) if cells[i].get("cell_type") == "markdown"
                            for h in [_heading(text[i])] if h), None)
    if count:
        parts.append(f"cell [{count}]")
    if heading:
        parts.append(f'under the heading "{heading}"')
    if cell is not None:
        parts.append(f"line {cell['line']}")
    return ", ".join(parts), lines


def chapter_failures(reports: Path, source: Path = Path(".")) -> list[list[str]]:
    """For each chapter whose cell raised: a line naming the chapter and the cell, then the error's last lines.

    ``book/04_root_locus.ipynb: cell [4], under the heading "The root locus", line 2:`` followed by
    ``----> 2 outr.plot()`` and ``NameError: name 'outr' is not defined``, indented (:func:`failed_cell`).

    Parameters
    ----------
    reports : Path
        A build's ``reports`` folder (``<chapter docname>.err.log`` files).
    source : Path
        The book's folder, where the chapters are (to name a chapter by its file).

    Returns
    -------
    list of list of str
        In the order of the chapters' names (the order of the book).
    """
    out = []
    for log in sorted(reports.rglob("*.err.log")):
        docname = log.relative_to(reports).as_posix()[: -len(".err.log")]
        chapter = next((f"{docname}{ext}" for ext in (".ipynb", ".md") if (source / f"{docname}{ext}").is_file()),
                       docname)
        where, lines = failed_cell(log.read_text(encoding="utf-8", errors="replace"), source / chapter)
        out.append([f"{chapter}: {where}:" if where else f"{chapter}:", *(f"    {line}" for line in lines)])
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


def _jupyter_book(argv: list[str], jobs: int, write_all: bool = False) -> int:
    """Run ``jupyter-book build ARGV`` with ``jobs`` parallel readers; its exit status.

    ``write_all``: Sphinx writes every page, not only those of the chapters it read again (a page
    can show another's numbers and titles: its references are resolved as it is written).
    """
    import jupyter_book.sphinx
    from sphinx.util.console import nocolor

    nocolor()  # the output is a log file
    build_sphinx = getattr(jupyter_book.sphinx.build_sphinx, "func", jupyter_book.sphinx.build_sphinx)
    jupyter_book.sphinx.build_sphinx = functools.partial(build_sphinx, jobs=jobs, force_all=write_all)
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


def _read_seconds(folder: Path) -> dict[str, float]:
    try:
        seconds = json.loads((folder / SECONDS).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return {}
    return {str(k): float(v) for k, v in seconds.items()} if isinstance(seconds, dict) else {}


def _builder(argv: list[str]) -> str:
    """The builder ``jupyter-book build ARGV`` runs (``html`` by default)."""
    from jupyter_book.cli.main import build

    return str(build.make_context("build", list(argv)).params.get("builder") or "html")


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


def _file_logs(reports: Path, moved: dict[Path, Path], stage: Path, failures: list[list[str]]) -> None:
    """A failed build's logs as they are kept: plain text, and every path they name one that exists.

    The files the build left in ``stage`` and were kept (``moved``: the chapters' reports, the
    build's log) are named where they are now; a line that names another file of ``stage`` (a
    progress line, a banner), removed with it, is left out. Each chapter's report starts with
    the lines :func:`chapter_failures` printed for it.
    """
    def forms(path: Path) -> list[str]:
        return list(dict.fromkeys([str(path.resolve()), str(path), _rel(path)]))

    renames = [(a, str(b)) for old, new in moved.items() for a, b in zip(forms(old), [new] * 3)]
    renames.sort(key=lambda pair: -len(pair[0]))  # the longer path first: a folder inside the stage before it
    gone = forms(stage)
    heads = {lines[0].split(":", 1)[0]: lines for lines in failures}
    for log in sorted(p for p in reports.rglob("*.log") if p.is_file()):
        text = _ANSI.sub("", log.read_text(encoding="utf-8", errors="replace"))
        for old, new in renames:
            text = text.replace(old, new)
        kept = [line for line in text.splitlines() if not any(g in line for g in gone)]
        if log.name.endswith(".err.log"):
            docname = log.relative_to(reports).as_posix()[: -len(".err.log")]
            head = next((lines for name, lines in heads.items() if name.rsplit(".", 1)[0] == docname), None)
            kept = [*head, "", *kept] if head else kept
        log.write_text("".join(f"{line}\n" for line in kept), encoding="utf-8")


def _show(records: list[str], cwd: str) -> list[str]:
    """The warnings as a student reads them: paths relative to the working folder."""
    return [r.replace(cwd, "") for r in records]


def _rel(path: Path) -> str:
    try:
        return os.path.relpath(path)
    except ValueError:  # another drive (Windows)
        return str(path)


def _local(name: str):
    """A module of this folder (the book's extensions), as Sphinx imports it (by its name, from here)."""
    import importlib

    here = str(Path(__file__).resolve().parent)
    if here not in sys.path:
        sys.path.insert(0, here)
    return importlib.import_module(name)


def _kernels(warm: bool) -> contextlib.AbstractContextManager:
    """The chapters' kernels: forked from a parent that imported the stack (book/_ext/warm_kernels.py), or cold."""
    if not warm or not hasattr(os, "fork"):
        return contextlib.nullcontext()
    return _local("warm_kernels").WarmKernels()


def build(argv: list[str], jobs: int, say=print, warm: bool = True) -> int:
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
    from labkit.config import config_path
    from labkit.tools.preflight import toc_chapters

    source, output, rest = _options(argv)
    out = output / "_build"
    stage = out / "next"
    reports = out / "reports"
    out.mkdir(parents=True, exist_ok=True)
    _recover(out)
    if stage.exists():  # a build that was cut short
        shutil.rmtree(stage)
    lab_file = config_path().resolve()
    lab = os.environ.get("LABKIT_CONFIG") or "the shipped lab (data/lab.toml)"
    if os.environ.get("LABKIT_CONFIG"):  # the kernels run in the chapters' folder: the lab file by its whole path
        os.environ["LABKIT_CONFIG"] = str(lab_file)
    record = build_record(source, lab_file, rest)
    index = out / "html" / "index.html"
    changed = changes(read_record(out / "html"), record) if index.is_file() else ["no book built yet"]
    if not changed and _builder(argv) == "html":
        shutil.rmtree(reports, ignore_errors=True)  # a failed build's, of other files than these
        say(f"The book is up to date: nothing it is built from changed since it was built from {lab};"
            f" open {_rel(index)}")
        return 0
    stage.mkdir()
    reread = rereads(out, read_record(out / "html"), record, source) if index.is_file() else None
    n = len(toc_chapters(source)) if (source / "_toc.yml").is_file() else 0
    chapters = f"{n} chapter{'s' if n != 1 else ''}" if n else "its chapters"
    if reread is not None:
        chapters = f"the {len(reread)} chapter{'s' if len(reread) != 1 else ''} that changed, of {n}"
    why = "; ".join(changed[:3]) + (f"; {len(changed) - 3} more" if len(changed) > 3 else "")
    say(f"Building the book from {lab}: {chapters}, {jobs} at a time ({why}) ...")
    t0 = time.perf_counter()
    built = stage / "_build"
    try:
        parallel_safe = _local("parallel_safe")
        seconds = _read_seconds(out / KEPT[0])
        parallel_safe.REREAD = set(reread or ())
        parallel_safe.SECONDS = seconds
        with _into(stage / "build.log") as log, _kernels(warm):  # the kernels' parent imports meanwhile
            if reread is not None:  # the last good build's environment, doctrees and pages, to change in a copy
                for name in (*KEPT, "html"):
                    shutil.copytree(out / name, built / name, symlinks=True)
            _skip_avoidable_waits()
            status = _jupyter_book([*rest, "--path-output", str(stage)], jobs,
                                   **({"write_all": True} if reread is not None else {}))
        if status == 0:
            seconds.update(_seconds((stage / "build.log").read_text(encoding="utf-8", errors="replace"), source.resolve()))
            if (built / KEPT[0]).is_dir():
                (built / KEPT[0] / SECONDS).write_text(json.dumps(seconds, indent=1, sort_keys=True) + "\n",
                                                      encoding="utf-8")
            made = [p for p in built.iterdir() if p.is_dir() and p.name not in WORK]
            kept = [built / k for k in KEPT if (built / k).is_dir()]
            for folder in [*kept, *made]:  # the book last: its record says the working files are its own
                (folder / RECORD).write_text(json.dumps(record, indent=1, sort_keys=True) + "\n", encoding="utf-8")
                _replace(folder, out / folder.name)
            shutil.rmtree(reports, ignore_errors=True)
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
        _file_logs(reports, {failed_html / "reports" if failed_html else stage / "reports": reports,
                             stage / "build.log": reports / "build.log"}, stage, failures)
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
            for lines in failures:
                for line in lines:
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
    jobs = 2 * (os.cpu_count() or 1)
    warm = True
    while argv[:1] in (["--jobs"], ["--cold-kernels"]):
        if argv[0] == "--cold-kernels":
            warm, argv = False, argv[1:]
            continue
        try:
            jobs = max(1, int(argv[1]))
        except (IndexError, ValueError):
            print("build.py: --jobs expects a whole number", file=sys.stderr)
            return 2
        argv = argv[2:]
    import click

    try:
        return build(argv, jobs, say=functools.partial(print, flush=True), warm=warm)
    except click.ClickException as exc:  # arguments jupyter-book build does not take
        print(f"build.py: {exc.format_message()}", file=sys.stderr)
        return 2
    except OSError as exc:  # the output folder cannot be written or cleaned: the OS names the file
        print(f"build.py: {exc}", file=sys.stderr)
        return 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
