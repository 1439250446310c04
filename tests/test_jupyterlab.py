"""Every chapter as a student sees it in JupyterLab after Run All, checked against its built page.

The project's own JupyterLab (with jupyterlab-myst) runs each chapter in headless Chromium, for
the shipped lab here and for another student's lab in tests/test_student_book.py (with the book
built for that lab). The rendered notebook must show no raw role or directive text, no error
output and no failed ``{eval}``; it must show every design number its page shows; and it must
have at least 90 % as many typeset formulas and as many images as the page.

Chapter by chapter, it must also show the page's figures as the page does: every figure of the
page with the same number ("Figure 2.1" for the page's "Fig. 2.1"), the same caption and its
image right above it; every ``{numref}`` of the page as the same number, none with a warning sign
or as its raw label; and the code the page hides collapsed, the code it shows open (the same cells).
The chapters of ``NOT_YET_CONVERTED`` (tests/test_notebooks_clean.py) are expected to fail that.

Skips with a reason when the book is not built or Chromium is missing, unless ``CI`` or
``LABKIT_BOOK_CHECK`` is set (then those are failures).
"""

from __future__ import annotations

import html
import json
import re
from pathlib import Path

import pytest

from browser import ROOT, chromium, jupyterlab, need, run_all, toc_pages
from test_notebooks_clean import NOT_YET_CONVERTED, NOT_YET_CONVERTED_REASON

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("jupyterlab")]

CHAPTERS = [page.rsplit("/", 1)[-1] for page in toc_pages()]
NOTEBOOKS = [ROOT / "book" / f"{name}.ipynb" for name in CHAPTERS]


def _cases(name: str) -> bool:
    """Whether a chapter shows some of its Markdown cells only in some labs (a ``display.only`` marker)."""
    cells = json.loads((ROOT / "book" / f"{name}.ipynb").read_text(encoding="utf-8"))["cells"]
    return any("display.only(" in "".join(c["source"]) for c in cells if c["cell_type"] == "code")


#: The chapters whose shown cells depend on the lab's case (runs recorded or not, made with the design or
#: not, the plant's source...): another student's lab runs these in JupyterLab (tests/test_student_book.py).
#: The shipped lab runs every chapter; in the others only the numbers change, and the pages' checks read
#: them for both labs.
CASE_CHAPTERS = [name for name in CHAPTERS if _cases(name)]
BUILT = ROOT / "_build" / "html"

#: What a renderer leaves when it does not know a role or directive, or reads a role's target as its text
#: (jupyterlab-myst shows ``{doc}`chapter 5<newline><05_block_diagram>``` as "chapter 5 <05_block_diagram>").
RAW = re.compile(r"\{(?:eval|numref|doc|eq|ref|math|figure|glue[:a-z]*|exercise|solution|admonition)\}"
                 r"|```\{|:::\{|Unknown (?:Directive|Role)|<IPython\.core\.display|<\d\d_\w+>")

#: The design numbers every page must show as its notebook shows them.
DESIGN_NUMBERS = ("A", "B", "zp", "b0", "c0", "c1", "a1", "a2", "K", "zb", "k")


def _normal(text: str) -> str:
    """Text with the minus signs, thin spaces and line breaks of typeset math made plain."""
    text = text.replace("\u2212", "-").replace("\u2009", " ").replace("\u00a0", " ")
    return re.sub(r"\s+", " ", text)


#: Typographic quotes (Sphinx's smart quotes) as plain ones.
_QUOTES = str.maketrans("\u2018\u2019\u201c\u201d", "\'\'\"\"")


def _plain(text: str) -> str:
    """Text with its quotes, spaces and minus signs made plain (no space before a stop or a comma: an inline
    value's element ends right before it on the page)."""
    return re.sub(r"\s+([.,;:])", r"\1", _normal(text.translate(_QUOTES))).strip()


def _words(fragment: str) -> str:
    """The words of an HTML fragment of a page, its formulas left out (as :func:`_plain`)."""
    fragment = re.sub(r'<span class="math notranslate nohighlight">.*?</span>', " ", fragment, flags=re.S)
    return _plain(html.unescape(re.sub(r"<[^>]+>", " ", fragment)))


#: A figure on a built page: its id, number and caption.
_PAGE_FIGURE = re.compile(r'<figure[^>]*\sid="([^"]+)"[^>]*>.*?<span class="caption-number">[^<]*?([\d.]+)\s*</span>'
                          r'<span class="caption-text">(.*?)</span><a class="headerlink"', re.S)
#: A {numref} on a built page: its target and number.
_PAGE_NUMREF = re.compile(r'<a class="reference internal" href="#([^"]+)"><span class="std std-numref">[^<]*?([\d.]+)</span></a>')


def _visible_code(main: str) -> list[str]:
    """The first line of each code cell whose source the page shows (not hidden, not removed)."""
    shown = []
    for cell in re.split(r'(?=<div class="cell[ "])', main)[1:]:
        source = re.search(r'<div class="cell_input docutils container">.*?<pre>(.*?)</pre>', cell, flags=re.S)
        if source is None or re.match(r'<div class="cell[^"]*">\s*<details', cell):
            continue
        lines = html.unescape(re.sub(r"<[^>]+>", "", source.group(1))).splitlines()
        shown.append(next((line.strip() for line in lines if line.strip()), ""))
    return shown


def _page(name: str, built: Path) -> dict:
    """The built page's main content: its text (math as its LaTeX source), formulas, images,
    figures (id → number, caption), ``{numref}`` references (target, number) and visible code."""
    source = (built / "book" / f"{name}.html").read_text(encoding="utf-8")
    main = source[source.index("<main"):source.index("</main>")]
    text = html.unescape(re.sub(r"<[^>]+>", " ", main))
    return {
        "text": _normal(text),
        "formulas": len(re.findall(r'class="math notranslate nohighlight"', main)),
        "images": len(re.findall(r"<img\s", main)),
        "figures": {fid: (number, _words(caption)) for fid, number, caption in _PAGE_FIGURE.findall(main)},
        "references": _PAGE_NUMREF.findall(main),
        "code": _visible_code(main),
    }


def _numbers(config: Path | None) -> dict[str, str]:
    """The design numbers of a lab as the book writes them (without sign: math spaces the minus)."""
    from labkit import display
    from labkit.config import DEFAULT_LAB
    from labkit.lab import Lab

    v = display.values(Lab.load(config or DEFAULT_LAB))
    out = {}
    for name in DESIGN_NUMBERS:
        text = getattr(v, name).magnitude.bare
        out[name] = text.split(" × ")[0]  # a power of ten is typeset apart from its mantissa
    return out


def _check(name: str, shown: dict, page: dict, numbers: dict[str, str]) -> list[str]:
    """What differs between a chapter in JupyterLab and its page (empty when nothing does)."""
    problems = []
    text = _normal(shown["text"])
    if shown["errors"]:
        problems.append(f"error output: {shown['errors'][:2]}")
    raw = sorted(set(RAW.findall(text)))
    if raw:
        problems.append(f"raw role or directive text: {raw}")
    if shown["formulas"] < 0.9 * page["formulas"]:
        problems.append(f"{shown['formulas']} typeset formulas, the page has {page['formulas']}")
    if shown["images"] != page["images"]:
        problems.append(f"{shown['images']} images, the page has {page['images']}")
    for key, number in numbers.items():
        if re.search(rf"(?<![\d.]){re.escape(number)}(?!\d)", page["text"]) and number not in text:
            problems.append(f"{key} = {number} is on the page but not in the notebook")
    return [f"{name}: {p}" for p in problems]


def _number(label: str) -> str:
    """The number of a figure's label or reference ("Figure 2.1:" → "2.1"; "" if none)."""
    found = re.findall(r"\d+(?:\.\d+)*", label)
    return found[-1] if found else ""


def figure_problems(name: str, shown: dict, page: dict) -> list[str]:
    """How the figures, references and hidden code of a chapter in JupyterLab differ from its page."""
    problems = []
    figures = {f["id"]: f for f in shown["figures"]}
    if list(figures) != list(page["figures"]):
        problems.append(f"numbered figures {list(figures)}, the page has {list(page['figures'])}")
    for fid, (number, caption) in page["figures"].items():
        figure = figures.get(fid)
        if figure is None:
            continue
        if _number(figure["label"]) != number:
            problems.append(f"figure {fid} is numbered {figure['label']!r}, on the page Fig. {number}")
        if _plain(figure["caption"]) != caption:
            problems.append(f"figure {fid}'s caption reads {_plain(figure['caption'])[:80]!r}, on the page {caption[:80]!r}")
        if not figure["image"]:
            problems.append(f"figure {fid} has no image in the code cell above it")
    if shown["unresolved"]:
        problems.append(f"references shown with a warning sign: {shown['unresolved'][:5]}")
    targets = {target for target, _ in page["references"]}
    references = [(target, _number(text)) for target, text in shown["references"] if target in targets]
    if references != page["references"]:
        problems.append(f"references {references}, the page has {page['references']}")
    raw = sorted({t for t in targets | set(page["figures"]) if re.search(rf"(?<![\w-]){re.escape(t)}(?![\w-])", shown["text"])})
    if raw:
        problems.append(f"labels shown raw: {raw}")
    visible = [c["first"] for c in shown["code"] if not c["collapsed"]]
    if [_normal(c) for c in visible] != [_normal(c) for c in page["code"]]:
        problems.append(f"code shown open {visible[:4]}, the page shows {page['code'][:4]} "
                        f"({len(visible)} against {len(page['code'])} cells)")
    return [f"{name}: {p}" for p in problems]


def chapter_problems(name: str, shown: dict, page: dict, numbers: dict[str, str]) -> list[str]:
    """How a chapter in JupyterLab differs from its page (:func:`_check`), its figures, references and hidden
    code too (:func:`figure_problems`) but for a chapter not yet converted."""
    converted = name not in NOT_YET_CONVERTED
    return _check(name, shown, page, numbers) + (figure_problems(name, shown, page) if converted else [])


def run_chapters(built: Path, config: Path | None, workdir: Path, chapters: list[str] = CHAPTERS) -> dict[str, tuple[dict, dict]]:
    """Run ``chapters`` in JupyterLab with lab ``config`` (None: the shipped lab); name → (shown, page)."""
    env = {"LABKIT_CONFIG": str(config) if config else ""}
    notebooks = [ROOT / "book" / f"{name}.ipynb" for name in chapters]
    pages = {name: _page(name, built) for name in chapters}
    numbers = _numbers(config)

    def ready(notebook: str, shown: dict) -> bool:  # what check_chapters asks of it, there
        name = notebook.removesuffix(".ipynb")
        return not chapter_problems(name, shown, pages[name], numbers)

    with chromium() as browser, jupyterlab(notebooks, workdir, env=env) as url:
        shown = run_all(browser, url, [f"{name}.ipynb" for name in chapters], ready=ready)
    return {name: (shown[f"{name}.ipynb"], pages[name]) for name in chapters}


def check_chapters(built: Path, config: Path | None, workdir: Path, chapters: list[str] = CHAPTERS,
                   runs: dict[str, tuple[dict, dict]] | None = None) -> tuple[list[str], set[str]]:
    """Run ``chapters`` in JupyterLab with lab ``config`` (None: the shipped lab) and compare with ``built``.

    The figures, references and hidden code are compared too, but for the chapters not yet
    converted (``NOT_YET_CONVERTED``; their own test says so). ``runs``: the chapters already run
    (:func:`run_chapters`).

    Returns
    -------
    (problems, seen)
        One line per difference, and the design numbers the pages show.
    """
    numbers = _numbers(config)
    runs = runs or run_chapters(built, config, workdir, chapters)
    problems = []
    seen = set()
    for name in chapters:
        shown, page = runs[name]
        problems += chapter_problems(name, shown, page, numbers)
        seen |= {k for k, n in numbers.items() if n in page["text"]}
    return problems, seen


@pytest.fixture(scope="module")
def shipped(tmp_path_factory) -> dict[str, tuple[dict, dict]]:
    """Every chapter of the shipped lab run once in JupyterLab: name → (what it shows, its page)."""
    need((BUILT / "index.html").is_file(), f"the book is not built ({BUILT}); run `make book` first")
    return run_chapters(BUILT, None, tmp_path_factory.mktemp("jupyterlab"))


def test_the_shipped_lab_in_jupyterlab_shows_what_the_book_shows(shipped, tmp_path):
    problems, seen = check_chapters(BUILT, None, tmp_path, runs=shipped)
    assert not problems, "\n".join(problems)
    assert seen == set(DESIGN_NUMBERS), f"design numbers no page shows: {sorted(set(DESIGN_NUMBERS) - seen)}"


@pytest.mark.parametrize("chapter", [
    pytest.param(name, marks=[pytest.mark.xfail(strict=True, raises=AssertionError, reason=NOT_YET_CONVERTED_REASON)]
                 if name in NOT_YET_CONVERTED else [])
    for name in CHAPTERS])
def test_figures_references_and_hidden_code_in_jupyterlab_as_on_the_page(shipped, chapter):
    """Each figure numbered and captioned as on the page, each reference readable, the hidden code collapsed."""
    shown, page = shipped[chapter]
    problems = figure_problems(chapter, shown, page)
    assert not problems, "\n".join(problems)
