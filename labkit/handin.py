"""The hand-in: the student's report page of the built book, printed as one PDF.

::

    python -m labkit.handin [--html _build/html] [--out _build/pdf/report.pdf]
                            [--paper a4|letter] [--appendix]

``make pdf`` runs it after ``make book``. It prints the built report page (``book/12_report``)
with the Chromium that the tests drive (Playwright, through ``executable_path``: no browser
is downloaded), once MathJax has typeset the page, with the book's print stylesheet
(``book/_ext/static/print.css``): no sidebar, buttons, code, toggles or solutions. The report's
first page is its title page (the ``[student]`` table of the lab file and the statement of own
work); the pages after it are numbered from 1. ``--appendix`` adds the workbook's pages, in the
book's order, each printed the same way and numbered on; the pieces are merged with pypdf into
one file, with the headings as the PDF's outline. The browser is kept offline: a request for
anything but the built book's own files is refused (and reported).

The book must have been built from the same lab file as the one this command reads
(``$LABKIT_CONFIG``, else the shipped lab): the report page records the lab file of its build,
and another one is refused with one line (status 2). It prints where it wrote the PDF, its
pages, the report's sections still to write and the runs still to come.
"""

from __future__ import annotations

import argparse
import asyncio
import html as html_module
import io
import os
import re
import shutil
import sys
import tempfile
from dataclasses import dataclass
from pathlib import Path

from labkit.config import LabConfig, config_path, load_lab
from labkit.errors import LabkitError

__all__ = ["Handin", "REPORT_PAGE", "main", "make_handin"]

#: The report's page in the built book (``handin_report`` in _config.yml).
REPORT_PAGE = "book/12_report"
#: Paper sizes Chromium prints on.
PAPERS = {"a4": "A4", "letter": "Letter"}
#: The page margins (the page number sits in the bottom one).
MARGIN = {"top": "16mm", "bottom": "18mm", "left": "17mm", "right": "17mm"}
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
      const section = box.closest('section');
      const heading = section && section.querySelector('h1, h2, h3, h4');
      return heading ? heading.innerText.replace(/#\\s*$/, '').trim() : '(no section)';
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
    unwritten: tuple[str, ...]
    runs_to_come: tuple[str, ...]
    blocked: tuple[str, ...]


def _css_string(text: str) -> str:
    """``text`` as a CSS string literal."""
    return '"' + "".join(f"\\{ord(c):x} " if c in '"\\\n\r' else c for c in text) + '"'


def _page_style(first_number: int, footer: str, title_page: bool) -> str:
    """The print job's own rules: where its page numbers start, the footer's text, the bare title page."""
    rules = [f"html {{ counter-reset: page {first_number - 1}; }}",
             f"@page {{ @bottom-left {{ content: {_css_string(footer)}; font: 8pt sans-serif; color: #666; }} }}"]
    if title_page:
        rules.append("@page :first { @bottom-center { content: none; } @bottom-left { content: none; } }")
        rules.append(_CONTENTS_CSS)
    return "@media print {\n" + "\n".join(rules) + "\n}"


def _built_from(report: Path) -> Path | None:
    """The lab file the report page was built from, as its ``labkit-lab-file`` meta tag records it."""
    found = re.search(r'<meta name="labkit-lab-file" content="([^"]*)"', report.read_text(encoding="utf-8"))
    return Path(html_module.unescape(found.group(1))) if found else None


def _runs_to_come(lab: LabConfig) -> tuple[str, ...]:
    """The runs the lab file names that are not recorded yet, as ``Part A (A_MINE.M)``."""
    parts = (("A", lab.part_a), ("B", lab.part_b))
    return tuple(f"Part {name} ({p.run_file.name})" if p.run_named else f"Part {name}"
                 for name, p in parts if p is not None and not p.run_exists)


def _chromium() -> str:
    """The Chromium to print with: ``$LABKIT_CHROMIUM``, else Debian's ``/usr/bin/chromium``."""
    exe = os.environ.get("LABKIT_CHROMIUM", "/usr/bin/chromium")
    found = shutil.which(exe) or (exe if Path(exe).is_file() else None)
    if found is None:
        raise LabkitError(f"Chromium not found at {exe}; install it (apt-get install chromium) or set LABKIT_CHROMIUM")
    return found


async def _open(context, url: str) -> tuple[object, dict]:
    """A page of the book, loaded and ready to print: (the Playwright page, what it shows)."""
    page = await context.new_page()
    try:
        await page.goto(url, wait_until="load")
        state = await page.evaluate(_READY_JS)
        if state["typeset"] < state["math"]:
            raise LabkitError(f"{url}: MathJax typeset {state['typeset']} of {state['math']} formulas; "
                              "is the book's offline MathJax in the build?")
        if state["broken"]:
            raise LabkitError(f"{url}: images that do not load: {', '.join(state['broken'][:3])}")
    except BaseException:
        await page.close()
        raise
    return page, state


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
                found.append((level, item.title, reader.get_destination_page_number(item)))

    walk(reader.outline, 1)
    return found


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


async def _print_book(report_url: str, appendix: bool, options: dict,
                      footer: str) -> tuple[list[tuple[str, bytes]], dict, list[str]]:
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
            await context.route("**/*", offline)
            page, state = await _open(context, report_url)
            try:
                await page.add_style_tag(content=_page_style(0, footer, title_page=True))
                pieces = [("report", await _print_report(page, options))]
            finally:
                await page.close()
            if appendix:
                pieces += await _print_appendix(context, [u for u in dict.fromkeys(state["pages"]) if u != report_url],
                                                options, footer, _pages(pieces[0][1]))
        finally:
            await browser.close()
    return pieces, state, blocked


async def _print_appendix(context, urls: list[str], options: dict, footer: str, first: int) -> list[tuple[str, bytes]]:
    """The book's pages printed one after another, numbered on from ``first``; the next page loads
    (and MathJax typesets it) while one prints."""
    window = asyncio.Semaphore(2)  # pages open at once: the one printing and the next

    async def opened(url: str):
        await window.acquire()
        try:
            return await _open(context, url)
        except BaseException:
            window.release()
            raise

    tasks = [asyncio.create_task(opened(url)) for url in urls]
    pieces, number = [], first
    try:
        for url, task in zip(urls, tasks):
            page, _ = await task
            try:
                await page.add_style_tag(content=_page_style(number, footer, title_page=False))
                pdf = await page.pdf(**options)
            finally:
                await page.close()
                window.release()
            pieces.append((Path(url).stem, pdf))
            number += _pages(pdf)
    finally:
        for task in tasks:
            task.cancel()
        await asyncio.gather(*tasks, return_exceptions=True)
    return pieces


def make_handin(html: str | os.PathLike = "_build/html", out: str | os.PathLike = "_build/pdf/report.pdf",
                paper: str = "a4", appendix: bool = False, lab_path: str | os.PathLike | None = None) -> Handin:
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
        The lab file the book must have been built from; default ``$LABKIT_CONFIG``, else the
        shipped lab.

    Returns
    -------
    Handin

    Raises
    ------
    LabkitError
        No built report, a book built from another lab, an unknown paper, no Chromium, a page
        whose formulas or images did not load.
    """
    if paper.lower() not in PAPERS:
        raise LabkitError(f"--paper {paper!r}: expected one of {', '.join(PAPERS)}")
    size = PAPERS[paper.lower()]
    html = Path(html).resolve()
    report = html / f"{REPORT_PAGE}.html"
    if not report.is_file():
        raise LabkitError(f"{report}: no built report; run `make book` first")
    lab_file = config_path(lab_path).resolve()
    lab = load_lab(lab_file)
    built_from = _built_from(report)
    if built_from is not None and built_from != lab_file:
        raise LabkitError(f"{html}: the book was built from the lab file {built_from}, not from {lab_file}; "
                          "run `make book` with the same LABKIT_CONFIG as `make pdf`")
    if lab_file.stat().st_mtime > report.stat().st_mtime:
        print(f"handin: warning: {lab_file} changed after the book was built; run `make book` again", file=sys.stderr)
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
        pieces, state, blocked = asyncio.run(_print_book(report.as_uri(), appendix, options, footer))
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
    writer.add_metadata({"/Title": headings[0][1] if headings else "Lab report", "/Author": student.name or "",
                         "/Creator": "labkit.handin (Chromium, pypdf)"})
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
    return Handin(path=out.resolve(), pages=total, report_pages=report_pages, paper=size,
                  unwritten=tuple(state["unwritten"]), runs_to_come=_runs_to_come(lab), blocked=tuple(blocked))


def main(argv: list[str] | None = None) -> int:
    """The command line: print the hand-in, say where it is; one line and status 2 on a mistake."""
    parser = argparse.ArgumentParser(prog="python -m labkit.handin", description=__doc__.split("\n\n")[0])
    parser.add_argument("--html", default="_build/html", help="the built book (default: _build/html)")
    parser.add_argument("--out", default="_build/pdf/report.pdf", help="the PDF to write")
    parser.add_argument("--paper", default="a4", help="a4 (default) or letter")
    parser.add_argument("--appendix", action="store_true", help="add the workbook's pages after the report")
    args = parser.parse_args(argv)
    try:
        h = make_handin(args.html, args.out, paper=args.paper, appendix=args.appendix)
    except LabkitError as exc:
        print(f"handin: {exc}", file=sys.stderr)
        return 2
    appendix = f", {h.pages - h.report_pages} of them the appendix" if h.pages > h.report_pages else ""
    print(f"handin: wrote {h.path} ({h.pages} {h.paper} pages{appendix}; {h.path.stat().st_size / 1e6:.1f} MB)")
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
