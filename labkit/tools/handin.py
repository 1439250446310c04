"""The hand-in: the student's report page of the built book, printed as one PDF.

::

    python -m labkit.tools.handin [--html _build/html] [--out _build/pdf/report.pdf]
                            [--paper a4|letter] [--appendix] [--draft] [--check]

``make pdf`` runs it after ``make book``. It prints the built report page (``book/12_report``)
with the Chromium that the tests drive (Playwright, through ``executable_path``: no browser
is downloaded), once MathJax has typeset the page, with the book's print stylesheet
(``book/_ext/static/print.css``): no sidebar, buttons, code, toggles or solutions. The report's
first page is its title page (the ``[student]`` table of the lab file and the declaration of
who wrote what); the pages after it are numbered from 1. ``--appendix`` adds the workbook's
pages, in the book's order, each printed the same way and numbered on; the pieces are merged
with pypdf into one file, with the headings as the PDF's outline. The browser is kept offline:
a request for anything but the built book's own files is refused (and reported).

It prints the book that was built: the build records the lab file it read (:func:`build_record`),
and that is the lab printed (``$LABKIT_CONFIG``, when set, must name the same file). It says in one
line which lab it prints, and stops with one line (status 2) when the book is out of date against
that lab file or the files it names (:func:`out_of_date`), or when the lab file's ``[student]``
table lacks the name or student number that a report handed in carries (:func:`missing_student`;
``--draft`` prints a draft without them, marked as such on every page). ``--check`` makes those
checks alone and prints the mistake's line on stdout, without its final full stop, for the
Makefile's ``$(error ...)``. It then prints where it wrote the PDF, its pages, the report's sections
still to write and the runs still to come.

:func:`report_files` lists the files a report is computed from, with their sizes and SHA-256
digests: the report's procedure section shows them, so that a marker can match the files handed in.
"""

from __future__ import annotations

import argparse
import asyncio
import html as html_module
import io
import json
import os
import re
import shutil
import sys
import tempfile
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from labkit.config import DEFAULT_LAB, LabConfig, StudentConfig, config_path, load_lab
from labkit.errors import LabkitError
from labkit.lab.files import DIGEST_PREFIX, ReportFile, file_sha256, project_folder, report_files

__all__ = ["BUILD_RECORD", "BuildRecord", "Handin", "REPORT_PAGE", "STUDENT_KEYS", "ToPrint", "build_record", "main",
           "make_handin", "missing_student", "out_of_date", "to_print"]

#: The report's page in the built book (``handin_report`` in _config.yml).
REPORT_PAGE = "book/12_report"
#: The build's record of what it was built from, in the built book's folder (book/_ext/build.py).
BUILD_RECORD = "_labkit_build.json"
#: The ``[student]`` keys a report handed in must have (a draft may go without).
STUDENT_KEYS = ("name", "student_number")
#: What a draft says at the top of each of its pages.
DRAFT_MARK = "Draft: not for hand-in"
#: How long a page of the book may take to load and print, ms (the whole book loads in seconds when idle).
PAGE_TIMEOUT_MS = 180_000
#: Paper sizes Chromium prints on.
PAPERS = {"a4": "A4", "letter": "Letter"}
#: The page margins (the page number sits in the bottom one).
MARGIN = {"top": "16mm", "bottom": "18mm", "left": "17mm", "right": "17mm"}
#: Chromium's flags wherever labkit or its tests open a page: without the background-networking ones Chromium
#: keeps trying to reach the internet.
CHROMIUM_ARGS = ["--no-sandbox", "--disable-gpu", "--disable-quic", "--disable-background-networking",
                 "--disable-component-update", "--disable-sync", "--no-first-run"]

#: Wait until the page is ready to print: MathJax has typeset it, its fonts and images have loaded.
_READY_JS = """
async () => {
  if (window.MathJax && MathJax.startup && MathJax.startup.promise) { await MathJax.startup.promise; }
  await document.fonts.ready;
  await Promise.all(Array.from(document.images).map(i => i.complete ? null :
      new Promise(done => { i.addEventListener('load', done); i.addEventListener('error', done); })));
  const main = document.querySelector('main') || document.body;
  return {
    math: main.querySelectorAll('.math').length,
    typeset: main.querySelectorAll('.math mjx-container, mjx-container').length,
    broken: Array.from(main.querySelectorAll('img')).filter(i => !(i.naturalWidth > 0)).map(i => i.src),
    unwritten: Array.from(main.querySelectorAll('.admonition.unwritten')).map(box => {
      const words = h => h.innerText.replace(/#\\s*$/, '').trim();
      const section = box.closest('section');
      const heading = section && section.querySelector('h1, h2, h3, h4');
      if (!heading) { return '(no section)'; }
      // a subsection is named with its section: "6.2. Part A: Discussion"
      const outer = heading.tagName === 'H3' ? section.parentElement.closest('section') : null;
      const outerHeading = outer && outer.querySelector('h2');
      if (!outerHeading) { return words(heading); }
      const [, number, title] = words(heading).match(/^([\\d.]+\\s*)?(.*)$/);
      return (number || '') + words(outerHeading).replace(/^[\\d.]+\\s*/, '') + ': ' + title;
    }),
    pages: Array.from(document.querySelectorAll('nav.bd-docs-nav a.reference.internal, a.navbar-brand'))
      .map(a => a.href.split('#')[0]),
  };
}
"""

#: The title page's contents list: one row per heading of the report, with the page it starts on.
_CONTENTS_JS = """
(entries) => {
  const statement = document.querySelector('.tag_title-page + p') || document.querySelector('.tag_title-page');
  if (!statement) { return false; }
  const old = document.querySelector('nav.handin-contents');
  if (old) { old.remove(); }
  const nav = document.createElement('nav');
  nav.className = 'handin-contents';
  const title = document.createElement('p');
  title.className = 'handin-contents-title';
  title.textContent = 'Contents';
  nav.appendChild(title);
  for (const [level, text, page] of entries) {
    const row = document.createElement('div');
    row.className = 'handin-contents-row level-' + level;
    for (const [kind, words] of [['entry', text], ['leader', ''], ['page', String(page)]]) {
      const span = document.createElement('span');
      span.className = kind;
      span.textContent = words;
      row.appendChild(span);
    }
    nav.appendChild(row);
  }
  statement.after(nav);
  return true;
}
"""

#: How the contents list looks (print only).
_CONTENTS_CSS = """
nav.handin-contents { margin: 16mm auto 0; width: 125mm; font-size: 10.5pt; line-height: 1.6; }
nav.handin-contents .handin-contents-title { font-weight: bold; margin-bottom: 2mm; }
nav.handin-contents .handin-contents-row { display: flex; }
nav.handin-contents .level-2 { padding-left: 7mm; }
nav.handin-contents .leader { flex: 1; border-bottom: 1px dotted #888; margin: 0 2mm 0.45em; }
"""


@dataclass(frozen=True)
class Handin:
    """What :func:`make_handin` wrote.

    Attributes
    ----------
    path : Path
        The PDF.
    pages : int
        Its pages, the title page included.
    report_pages : int
        The pages of the report (title page included); the rest is the appendix.
    paper : str
        ``"A4"`` or ``"Letter"``.
    lab_file : Path
        The lab file of the book printed.
    draft : bool
        A draft, marked as such on every page.
    unwritten : tuple of str
        The report's sections that still show what to write ("6. Part A").
    runs_to_come : tuple of str
        The runs the lab file names that are not recorded yet ("Part A (A_MINE.M)").
    blocked : tuple of str
        Requests for anything outside the built book that were refused (none for this book).
    """

    path: Path
    pages: int
    report_pages: int
    paper: str
    lab_file: Path
    draft: bool
    unwritten: tuple[str, ...]
    runs_to_come: tuple[str, ...]
    blocked: tuple[str, ...]


def missing_student(student: StudentConfig) -> tuple[str, ...]:
    """The keys of :data:`STUDENT_KEYS` that a lab file's ``[student]`` table leaves out.

    Parameters
    ----------
    student : labkit.config.StudentConfig

    Returns
    -------
    tuple of str
        Empty when the report can be handed in under the student's name.
    """
    return tuple(key for key in STUDENT_KEYS if not getattr(student, key))


# --------------------------------------------------------------------------- what the book was built from


@dataclass(frozen=True)
class BuildRecord:
    """What a built book records of the lab it was built from.

    Attributes
    ----------
    lab_file : Path
        The lab file the build read (absolute).
    inputs : mapping of Path to str, or None
        The SHA-256 digest of each file the build read, by its absolute path; None when the
        build recorded only its lab file.
    built : float
        When the book was written (the report page's modification time, seconds since the epoch).
    """

    lab_file: Path
    inputs: Mapping[Path, str] | None
    built: float


def build_record(html: str | os.PathLike) -> BuildRecord | None:
    """What the built book at ``html`` records of its lab: its :data:`BUILD_RECORD`, else the report page's tag.

    Parameters
    ----------
    html : path-like
        The built book (``_build/html``).

    Returns
    -------
    BuildRecord or None
        None when the book records neither (a book built before they were written).

    Raises
    ------
    LabkitError
        A record that is not the JSON object the build writes.
    """
    html = Path(html)
    report = html / f"{REPORT_PAGE}.html"
    built = report.stat().st_mtime if report.is_file() else 0.0
    record = html / BUILD_RECORD
    if record.is_file():
        try:
            doc = json.loads(record.read_text(encoding="utf-8"))
            inputs = doc.get("inputs")
            return BuildRecord(lab_file=Path(doc["lab_file"]),
                               inputs=None if inputs is None else MappingProxyType(
                                   {Path(k): str(v) for k, v in dict(inputs).items()}),
                               built=built)
        except (ValueError, KeyError, TypeError, AttributeError) as exc:
            raise LabkitError(f"{record}: not the build's record of its lab ({exc}); run `make book` again") from None
    if not report.is_file():
        return None
    found = re.search(r'<meta name="labkit-lab-file" content="([^"]*)"', report.read_text(encoding="utf-8"))
    return BuildRecord(lab_file=Path(html_module.unescape(found.group(1))), inputs=None, built=built) if found else None


def out_of_date(record: BuildRecord, lab: Any) -> tuple[Path, ...]:
    """The files a book is out of date against: changed, gone or come since it was built.

    Parameters
    ----------
    record : BuildRecord
        The build's record (:func:`build_record`).
    lab : labkit.lab.Lab
        The lab it was built from, as its files are now.

    Returns
    -------
    tuple of Path
        With the build's digests: each recorded file whose bytes differ now or that is gone,
        and each file of :func:`report_files` the build did not read (a run recorded since).
        Without them, each file of :func:`report_files` modified after the book was written.
        Empty when the book is up to date.
    """
    now = report_files(lab)
    if record.inputs is None:
        return tuple(f.path for f in now if f.path.stat().st_mtime > record.built)
    stale = [p for p, digest in record.inputs.items() if not p.is_file() or file_sha256(p) != digest]
    stale += [f.path for f in now if f.path not in record.inputs and f.path not in stale]
    return tuple(stale)


def _css_string(text: str) -> str:
    """``text`` as a CSS string literal."""
    return '"' + "".join(f"\\{ord(c):x} " if c in '"\\\n\r' else c for c in text) + '"'


def _page_style(first_number: int, footer: str, title_page: bool, draft: bool = False) -> str:
    """The print job's own rules: where its page numbers start, the footer's text, the bare title page,
    and a draft's mark at the top of every page."""
    rules = [f"html {{ counter-reset: page {first_number - 1}; }}",
             f"@page {{ @bottom-left {{ content: {_css_string(footer)}; font: 8pt sans-serif; color: #444; }} }}"]
    if draft:
        rules.append(f"@page {{ @top-center {{ content: {_css_string(DRAFT_MARK)}; font: bold 11pt sans-serif; }} }}")
    if title_page:
        rules.append("@page :first { @bottom-center { content: none; } @bottom-left { content: none; } }")
        rules.append(_CONTENTS_CSS)
    return "@media print {\n" + "\n".join(rules) + "\n}"


def _runs_to_come(lab: LabConfig) -> tuple[str, ...]:
    """The runs the lab file names that are not recorded yet, as ``Part A (A_MINE.M)``."""
    parts = (("A", lab.part_a), ("B", lab.part_b))
    return tuple(f"Part {name} ({p.run_file.name})" if p.run_named else f"Part {name}"
                 for name, p in parts if p is not None and not p.run_exists)


def chromium_named() -> str:
    """The Chromium Playwright drives (through its executable path: no browser download), to print and in the
    tests and benchmarks that open pages: ``$LABKIT_CHROMIUM``, else Debian's ``/usr/bin/chromium``."""
    return os.environ.get("LABKIT_CHROMIUM", "/usr/bin/chromium")


def _chromium() -> str:
    """The Chromium to print with (:func:`chromium_named`), found on the ``PATH`` or as a file."""
    exe = chromium_named()
    found = shutil.which(exe) or (exe if Path(exe).is_file() else None)
    if found is None:
        raise LabkitError(f"Chromium not found at {exe}; install it (apt-get install chromium) or set LABKIT_CHROMIUM")
    return found


async def _load(page, url: str) -> dict:
    """Load a page of the book into the tab ``page`` and wait until it is ready to print; what it shows."""
    await page.goto(url, wait_until="load")
    state = await page.evaluate(_READY_JS)
    if state["typeset"] < state["math"]:
        raise LabkitError(f"{url}: MathJax typeset {state['typeset']} of {state['math']} formulas; "
                          "is the book's offline MathJax in the build?")
    if state["broken"]:
        raise LabkitError(f"{url}: images that do not load: {', '.join(state['broken'][:3])}")
    return state


async def _open(context, url: str) -> tuple[object, dict]:
    """A page of the book in a new tab, loaded and ready to print: (the Playwright page, what it shows)."""
    page = await context.new_page()
    try:
        return page, await _load(page, url)
    except BaseException:
        await page.close()
        raise


def _headings(pdf: bytes) -> list[tuple[int, str, int]]:
    """The headings of a printed page, from its PDF outline: (level, title, page index)."""
    from pypdf import PdfReader

    reader = PdfReader(io.BytesIO(pdf))
    found: list[tuple[int, str, int]] = []

    def walk(items, level: int) -> None:
        for item in items:
            if isinstance(item, list):
                walk(item, level + 1)
            else:
                found.append((level, _once(item.title), reader.get_destination_page_number(item)))

    walk(reader.outline, 1)
    return found


def _once(title: str) -> str:
    """A heading's title as the outline should give it: Chromium writes a heading laid out twice (moved to
    the next page) as its number twice and its words twice, ``4.3. 4.3. The loopThe loop``."""
    doubled = re.fullmatch(r"((?:\d+\.)+ )\1(.+)", title)
    if doubled:
        words = doubled.group(2)
        half = len(words) // 2
        if len(words) % 2 == 0 and words[:half] == words[half:]:
            return doubled.group(1) + words[:half]
    return title


def _pages(pdf: bytes) -> int:
    """The pages of a printed PDF."""
    from pypdf import PdfReader

    return len(PdfReader(io.BytesIO(pdf)).pages)


async def _print_report(page, options: dict) -> bytes:
    """The report printed with a contents list on its title page, giving the page each section starts on."""
    pdf = await page.pdf(**options)
    headings = _headings(pdf)
    for _ in range(3):  # the contents sit on the title page, so the pages after it do not move
        sections = [[level - 1, title, index] for level, title, index in headings if level > 1]  # not the title
        if not sections or not await page.evaluate(_CONTENTS_JS, sections):
            break
        pdf = await page.pdf(**options)
        again = _headings(pdf)
        if again == headings:
            break
        headings = again
    return pdf


async def _print_book(report_url: str, appendix: bool, options: dict, footer: str,
                      draft: bool = False) -> tuple[list[tuple[str, bytes]], dict, list[str]]:
    """Print the report and, with ``appendix``, the book's other pages: (the pieces, the report's state,
    the requests refused)."""
    from playwright.async_api import async_playwright

    blocked: list[str] = []

    async def offline(route) -> None:  # the book is served from its files: nothing else is fetched
        if route.request.url.startswith("file:"):
            await route.continue_()
        else:
            blocked.append(route.request.url)
            await route.abort()

    async with async_playwright() as p:
        browser = await p.chromium.launch(executable_path=_chromium(), args=CHROMIUM_ARGS)
        try:
            context = await browser.new_context()
            context.set_default_timeout(PAGE_TIMEOUT_MS)  # a page of the book on a busy machine
            await context.route("**/*", offline)
            page, state = await _open(context, report_url)
            try:
                await page.add_style_tag(content=_page_style(0, footer, title_page=True, draft=draft))
                pieces = [("report", await _print_report(page, options))]
            finally:
                await page.close()
            if appendix:
                pieces += await _print_appendix(context, [u for u in dict.fromkeys(state["pages"]) if u != report_url],
                                                options, footer, _pages(pieces[0][1]), draft)
        finally:
            await browser.close()
    return pieces, state, blocked


async def _print_appendix(context, urls: list[str], options: dict, footer: str, first: int,
                          draft: bool = False) -> list[tuple[str, bytes]]:
    """The book's pages printed one after another, numbered on from ``first``; the next page loads
    (and MathJax typesets it) while one prints. Two tabs take turns: a new tab for each page would
    start a renderer and compile MathJax again each time."""
    tabs = [await context.new_page() for _ in range(min(2, len(urls)))]
    pieces, number = [], first
    loading = None
    try:
        if urls:
            loading = asyncio.create_task(_load(tabs[0], urls[0]))
        for i, url in enumerate(urls):
            await loading
            loading = asyncio.create_task(_load(tabs[(i + 1) % 2], urls[i + 1])) if i + 1 < len(urls) else None
            tab = tabs[i % 2]
            await tab.add_style_tag(content=_page_style(number, footer, title_page=False, draft=draft))
            pdf = await tab.pdf(**options)
            pieces.append((Path(url).stem, pdf))
            number += _pages(pdf)
    finally:
        if loading is not None:
            loading.cancel()
            await asyncio.gather(loading, return_exceptions=True)
        for tab in tabs:
            await tab.close()
    return pieces


@dataclass(frozen=True)
class ToPrint:
    """The built report that :func:`make_handin` prints, checked (:func:`to_print`).

    Attributes
    ----------
    report : Path
        The built report page.
    lab_file : Path
        The lab file the book was built from (absolute).
    lab : labkit.config.LabConfig
        That lab file, read.
    """

    report: Path
    lab_file: Path
    lab: LabConfig


def to_print(html: str | os.PathLike = "_build/html", lab_path: str | os.PathLike | None = None,
             draft: bool = False) -> ToPrint:
    """The built book's report and its lab, once it is checked that they can be printed.

    Parameters
    ----------
    html : path-like
        The built book (``_build/html``).
    lab_path : path-like, optional
        The lab file the book must have been built from; default ``$LABKIT_CONFIG`` when it is
        set, else the lab file the build records (:func:`build_record`).
    draft : bool
        A draft: the ``[student]`` name and number may be missing.

    Returns
    -------
    ToPrint

    Raises
    ------
    LabkitError
        No built report; a book built from another lab file than ``lab_path``; a book out of date
        against its lab file or the files it names (:func:`out_of_date`); a lab file without the
        ``[student]`` keys of :data:`STUDENT_KEYS` (unless ``draft``).
    """
    from labkit.lab import Lab

    html = Path(html).resolve()
    report = html / f"{REPORT_PAGE}.html"
    if not report.is_file():
        raise LabkitError(f"{report}: no built report; run `make book` first")
    record = build_record(html)
    asked = lab_path if lab_path is not None else (os.environ.get("LABKIT_CONFIG") or None)
    lab_file = (Path(asked) if asked is not None else record.lab_file if record else config_path()).resolve()
    if record is not None and record.lab_file.resolve() != lab_file:
        raise LabkitError(f"{html}: the book was built from the lab file {record.lab_file}, not from {lab_file}; "
                          "run `make book` with the same LABKIT_CONFIG as `make pdf`, or leave it out of `make pdf`")
    lab = load_lab(lab_file)
    if record is not None:
        stale = out_of_date(record, Lab.load(lab_file))
        if stale:
            more = f" (and {len(stale) - 1} more)" if len(stale) > 1 else ""
            again = "" if lab_file == DEFAULT_LAB.resolve() else f"LABKIT_CONFIG={lab_file} "
            raise LabkitError(f"{html}: the book is out of date: {stale[0]}{more} changed after it was built; "
                              f"run `{again}make book` again")
    missing = missing_student(lab.student)
    if missing and not draft:
        keys = " and ".join(missing)
        raise LabkitError(f"{lab_file}: [student] has no {keys}; add {'them' if len(missing) > 1 else 'it'} to "
                          "print the report, or print a draft with `make pdf DRAFT=1`")
    return ToPrint(report=report, lab_file=lab_file, lab=lab)


def make_handin(html: str | os.PathLike = "_build/html", out: str | os.PathLike = "_build/pdf/report.pdf",
                paper: str = "a4", appendix: bool = False, lab_path: str | os.PathLike | None = None,
                draft: bool = False) -> Handin:
    """Print the built book's report (and, with ``appendix``, the workbook's pages) as one PDF.

    Parameters
    ----------
    html : path-like
        The built book (``_build/html``).
    out : path-like
        The PDF to write (its folder is made; the file is replaced only once it is whole).
    paper : {"a4", "letter"}
    appendix : bool
        Add the workbook's pages after the report, in the book's order.
    lab_path : path-like, optional
        The lab file the book must have been built from (:func:`to_print`).
    draft : bool
        Print a draft, marked as such at the top of every page; the ``[student]`` name and
        number may be missing.

    Returns
    -------
    Handin

    Raises
    ------
    LabkitError
        What :func:`to_print` refuses, an unknown paper, no Chromium, a page whose formulas or
        images did not load.
    """
    if paper.lower() not in PAPERS:
        raise LabkitError(f"--paper {paper!r}: expected one of {', '.join(PAPERS)}")
    size = PAPERS[paper.lower()]
    html = Path(html).resolve()
    job = to_print(html, lab_path, draft)
    lab = job.lab
    student = lab.student
    footer = ", ".join(x for x in (student.name, student.student_number) if x)
    try:
        import playwright  # noqa: F401
        from pypdf import PdfReader, PdfWriter
    except ImportError as exc:  # pragma: no cover - both are installed with the project
        raise LabkitError(f"make pdf needs {exc.name}: pip install -e '.[book,test]'") from None

    from playwright.async_api import Error as BrowserError

    # tagged: Chromium builds the PDF's outline (the headings) from the tagged structure
    options = {"format": size, "margin": MARGIN, "print_background": True, "outline": True, "tagged": True}
    try:
        pieces, state, blocked = asyncio.run(_print_book(job.report.as_uri(), appendix, options, footer, draft))
    except BrowserError as exc:
        raise LabkitError(f"Chromium could not print the book: {str(exc).splitlines()[0]}") from None

    writer = PdfWriter()
    for _, pdf in pieces:  # each piece's headings (its outline) come along, the page's title on top
        writer.append(PdfReader(io.BytesIO(pdf)))
    report_pages = _pages(pieces[0][1])
    total = len(writer.pages)
    writer.set_page_label(0, 0, style="/r")  # the title page: i; then the numbers printed on the pages
    if total > 1:
        writer.set_page_label(1, total - 1, style="/D", start=1)
    headings = _headings(pieces[0][1])
    title = headings[0][1] if headings else "Lab report"
    writer.add_metadata({"/Title": f"{title} ({DRAFT_MARK})" if draft else title, "/Author": student.name or "",
                         "/Creator": "labkit.tools.handin (Chromium, pypdf)"})
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    with tempfile.NamedTemporaryFile(dir=out.parent, prefix=f".{out.name}.", suffix=".part", delete=False) as tmp:
        try:
            writer.write(tmp)
        except BaseException:
            tmp.close()
            os.unlink(tmp.name)
            raise
    umask = os.umask(0)
    os.umask(umask)
    os.chmod(tmp.name, 0o666 & ~umask)  # as any file the user writes (a temporary file is private)
    os.replace(tmp.name, out)  # the old PDF stays until the new one is whole
    return Handin(path=out.resolve(), pages=total, report_pages=report_pages, paper=size, lab_file=job.lab_file,
                  draft=draft, unwritten=tuple(state["unwritten"]), runs_to_come=_runs_to_come(lab),
                  blocked=tuple(blocked))


def main(argv: list[str] | None = None) -> int:
    """The command line: print the hand-in, say which lab and where it is; one line and status 2 on a mistake."""
    parser = argparse.ArgumentParser(prog="python -m labkit.tools.handin", description=__doc__.split("\n\n")[0])
    parser.add_argument("--html", default="_build/html", help="the built book (default: _build/html)")
    parser.add_argument("--out", default="_build/pdf/report.pdf", help="the PDF to write")
    parser.add_argument("--paper", default="a4", help="a4 (default) or letter")
    parser.add_argument("--appendix", action="store_true", help="add the workbook's pages after the report")
    parser.add_argument("--draft", action="store_true",
                        help="print a draft, marked as such on every page ([student] name and number may be missing)")
    parser.add_argument("--check", action="store_true",
                        help="only check that the book can be printed; print a mistake on stdout, without its "
                             "final full stop (for make's $(error))")
    args = parser.parse_args(argv)
    from labkit.display import path as shown

    try:
        job = to_print(args.html, draft=args.draft)
        if args.check:
            return 0
        print(f"handin: printing the report of the book built from {shown(job.lab_file, project_folder())}"
              f"{' as a draft' if args.draft else ''} ...")
        h = make_handin(args.html, args.out, paper=args.paper, appendix=args.appendix, lab_path=job.lab_file,
                        draft=args.draft)
    except LabkitError as exc:
        message = " ".join(str(exc).split())
        if args.check:
            print(message.rstrip("."))
        else:
            print(f"handin: {message}", file=sys.stderr)
        return 2
    appendix = f", {h.pages - h.report_pages} of them the appendix" if h.pages > h.report_pages else ""
    draft = ", a draft" if h.draft else ""
    print(f"handin: wrote {h.path} ({h.pages} {h.paper} pages{appendix}{draft}; {h.path.stat().st_size / 1e6:.1f} MB)")
    if h.unwritten:
        print(f"handin: still to write: {'; '.join(h.unwritten)}")
    else:
        print("handin: every section of the report is written")
    if h.runs_to_come:
        print(f"handin: runs still to come: {'; '.join(h.runs_to_come)}")
    if h.blocked:
        print(f"handin: warning: refused {len(h.blocked)} request(s) outside the book, e.g. {h.blocked[0]}",
              file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
