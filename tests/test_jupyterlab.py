"""Every chapter as a student sees it in JupyterLab after Run All, checked against its built page.

The project's own JupyterLab (with jupyterlab-myst) runs each chapter in headless Chromium, for
the shipped lab here and for another student's lab in tests/test_student_book.py (with the book
built for that lab). The rendered notebook must show no raw role or directive text, no error
output and no failed ``{eval}``; it must show every design number its page shows; and it must
have at least 90 % as many typeset formulas and as many images as the page.

Skips with a reason when the book is not built or Chromium is missing, unless ``CI`` or
``LABKIT_BOOK_CHECK`` is set (then those are failures).
"""

from __future__ import annotations

import html
import re
from pathlib import Path

import pytest

from browser import ROOT, chromium, jupyterlab, need, run_all, toc_pages

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("jupyterlab")]

CHAPTERS = [page.rsplit("/", 1)[-1] for page in toc_pages()]
NOTEBOOKS = [ROOT / "book" / f"{name}.ipynb" for name in CHAPTERS]
BUILT = ROOT / "_build" / "html"

#: What a renderer leaves when it does not know a role or directive.
RAW = re.compile(r"\{(?:eval|numref|doc|eq|ref|math|figure|glue[:a-z]*|exercise|solution|admonition)\}"
                 r"|```\{|:::\{|Unknown (?:Directive|Role)|<IPython\.core\.display")

#: The design numbers every page must show as its notebook shows them.
DESIGN_NUMBERS = ("A", "B", "zp", "b0", "c0", "c1", "a1", "a2", "K", "zb", "k")


def _normal(text: str) -> str:
    """Text with the minus signs, thin spaces and line breaks of typeset math made plain."""
    text = text.replace("\u2212", "-").replace("\u2009", " ").replace("\u00a0", " ")
    return re.sub(r"\s+", " ", text)


def _page(name: str, built: Path) -> dict:
    """The built page's main content: its text (math as its LaTeX source), formulas and images."""
    source = (built / "book" / f"{name}.html").read_text(encoding="utf-8")
    main = source[source.index("<main"):source.index("</main>")]
    text = html.unescape(re.sub(r"<[^>]+>", " ", main))
    return {
        "text": _normal(text),
        "formulas": len(re.findall(r'class="math notranslate nohighlight"', main)),
        "images": len(re.findall(r"<img\s", main)),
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


def check_chapters(built: Path, config: Path | None, workdir: Path, chapters: list[str] = CHAPTERS) -> tuple[list[str], set[str]]:
    """Run ``chapters`` in JupyterLab with lab ``config`` (None: the shipped lab) and compare with ``built``.

    Returns
    -------
    (problems, seen)
        One line per difference, and the design numbers the pages show.
    """
    env = {"LABKIT_CONFIG": str(config) if config else ""}
    numbers = _numbers(config)
    notebooks = [ROOT / "book" / f"{name}.ipynb" for name in chapters]
    with chromium() as browser, jupyterlab(notebooks, workdir, env=env) as url:
        shown = run_all(browser, url, [f"{name}.ipynb" for name in chapters])
    problems = []
    seen = set()
    for name in chapters:
        page = _page(name, built)
        problems += _check(name, shown[f"{name}.ipynb"], page, numbers)
        seen |= {k for k, n in numbers.items() if n in page["text"]}
    return problems, seen


def _lab_check(built: Path, config: Path | None, workdir: Path) -> None:
    problems, seen = check_chapters(built, config, workdir)
    assert not problems, "\n".join(problems)
    assert seen == set(DESIGN_NUMBERS), f"design numbers no page shows: {sorted(set(DESIGN_NUMBERS) - seen)}"


def test_the_shipped_lab_in_jupyterlab_shows_what_the_book_shows(tmp_path):
    need((BUILT / "index.html").is_file(), f"the book is not built ({BUILT}); run `make book` first")
    _lab_check(BUILT, None, tmp_path)
