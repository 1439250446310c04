"""One minus sign and one number format on every built page.

The book writes a negative number with the minus sign "−" (U+2212) in its text and its tables, as
the equations typeset it (``labkit.display.number``, ``labkit.display.table``), never with a
hyphen-minus. This reads the text of every page of ``_build/html`` (its main content; code cells'
source and output listings, inline code and math source left out) and looks for a hyphen-minus that
starts a number.

Pages of chapters that other work packages are still converting are expected to fail
(:data:`NOT_YET_ONE_MINUS_SIGN`, strict: a page that passes must be taken out of the set).

Skips with a reason when the book has not been built, unless ``CI`` or ``LABKIT_BOOK_CHECK`` is set.
"""

from __future__ import annotations

import re
from html.parser import HTMLParser
from pathlib import Path

import pytest

from browser import ROOT, need, toc_pages

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("pages")]

HTML = ROOT / "_build" / "html"

#: Pages whose text still writes a hyphen-minus before a number: their chapters are being converted
#: by another work package. Expected to fail (strictly); empty the set as they are fixed.
NOT_YET_ONE_MINUS_SIGN: set[str] = set()
NOT_YET_REASON = "this chapter still writes hyphen-minus signs (its work package converts it to labkit.display)"

#: A hyphen-minus that starts a number: not after a letter, digit, point, hyphen or minus sign
#: ("ROT-445", "k-1", "1e-5" and "--tau" are no numbers' signs).
HYPHEN_NUMBER = re.compile(r"(?<![\w.\-\u2212])-(?=\.?\d)")

#: Elements whose text is not the book's prose: code, listings, math source, scripts.
_SKIP_TAGS = {"pre", "code", "script", "style", "kbd", "samp"}
_SKIP_CLASSES = {"math", "MathJax", "highlight", "cell_input", "output", "stream", "text_plain", "linenos"}
_VOID = {"area", "base", "br", "col", "embed", "hr", "img", "input", "link", "meta", "source", "track", "wbr"}


class _Prose(HTMLParser):
    """The text of a page's ``<main>``, without the elements of :data:`_SKIP_TAGS` and :data:`_SKIP_CLASSES`."""

    def __init__(self) -> None:
        super().__init__(convert_charrefs=True)
        self.depth_main = 0
        self.stack: list[bool] = []  # per open element: does it (or an ancestor) hide its text?
        self.parts: list[str] = []

    def handle_starttag(self, tag, attrs):
        if tag in _VOID:  # a line break or an image separates words
            self.parts.append(" ")
            return
        classes = set((dict(attrs).get("class") or "").split())
        hidden = (self.stack[-1] if self.stack else False) or tag in _SKIP_TAGS or bool(classes & _SKIP_CLASSES)
        self.stack.append(hidden)
        if tag == "main":
            self.depth_main += 1

    def handle_endtag(self, tag):
        if tag in _VOID or not self.stack:
            return
        self.stack.pop()
        if tag == "main":
            self.depth_main -= 1
        self.parts.append(" ")

    def handle_data(self, data):
        if self.depth_main and not (self.stack and self.stack[-1]):
            self.parts.append(data)


def prose(html: str) -> str:
    """The text a reader reads on a page: its main content without code, output listings or math source."""
    parser = _Prose()
    parser.feed(html)
    return re.sub(r"\s+", " ", "".join(parser.parts))


def hyphen_numbers(text: str) -> list[str]:
    """Each hyphen-minus that starts a number in ``text``, with some context."""
    return [text[max(0, m.start() - 30):m.end() + 12] for m in HYPHEN_NUMBER.finditer(text)]


@pytest.mark.parametrize(("html", "found"), [
    ("<main><p>c1 = -0.35263 V</p></main>", 1),
    ("<main><table><tr><td>(-3 %)</td><td>-.5</td></tr></table></main>", 2),
    ("<main><p>c1 = \u22120.35263, ROT-445.M, m(k-1), 1e-5, --tau 0.03</p></main>", 0),
    ("<main><p>in code <code>x = -1</code> and math <span class=\"math notranslate\">\\(z - 0.9\\)</span></p></main>", 0),
    ("<main><div class=\"cell_output\"><pre>-4</pre></div><div class=\"output text_plain\">-5</div></main>", 0),
    ("<nav>-6</nav><main><p>fine</p></main><footer>-7</footer>", 0),
    ("<main><p>a<br>-8 after a line break</p></main>", 1),
])
def test_the_check_finds_a_hyphen_before_a_number_in_prose_only(html, found):
    hits = hyphen_numbers(prose(html))
    assert len(hits) == found, hits


@pytest.fixture(scope="module")
def built() -> Path:
    need((HTML / "index.html").is_file(), f"the book is not built ({HTML}/index.html missing); run `make book` first")
    return HTML


def _pages() -> list:
    mark = pytest.mark.xfail(strict=True, raises=AssertionError, reason=NOT_YET_REASON)
    return [pytest.param(p, id=p, marks=[mark] if p in NOT_YET_ONE_MINUS_SIGN else []) for p in toc_pages()]


@pytest.mark.parametrize("page", _pages())
def test_every_page_writes_one_minus_sign(built, page):
    text = prose((built / f"{page}.html").read_text(encoding="utf-8"))
    assert text.strip(), f"{page}: no text read"
    found = hyphen_numbers(text)
    assert not found, f"{page}: a hyphen-minus as a number's sign (write it with labkit.display): {found[:4]}"
