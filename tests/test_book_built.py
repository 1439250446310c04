"""The built book, as a reader sees it: opened in headless Chromium, and read for its formats.

For every page of ``_build/html``: the offline MathJax typesets every formula (one
``<mjx-container>`` per math element), every image loads, and no raw LaTeX is left. Over every
page's text (code cells' source left out): no negative zero and no long run of leading zeros
(small magnitudes are written as powers of ten). The pages show the configured lab's own design
(``data/lab.toml`` or ``$LABKIT_CONFIG``, the one the build used), the chapters are numbered in
reading order although they are read in parallel, and each has a download button.

Skips with a reason when the book has not been built or Chromium is missing, unless ``CI`` or
``LABKIT_BOOK_CHECK`` is set: then both are failures.
"""

from __future__ import annotations

import html
import re
from pathlib import Path

import pytest

from browser import PART_CHAPTER_WORDS, ROOT, chromium, need, open_pages, page_words, toc_pages

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("pages")]

HTML = ROOT / "_build" / "html"
PAGES = toc_pages()


@pytest.fixture(scope="module")
def built() -> Path:
    need((HTML / "index.html").is_file(), f"the book is not built ({HTML}/index.html missing); run `make book` first")
    return HTML


@pytest.fixture(scope="module")
def reports(built) -> dict[str, dict]:
    """Every page opened once in Chromium."""
    with chromium() as browser:
        return dict(zip(PAGES, open_pages(browser, [built / f"{page}.html" for page in PAGES])))


def page_source(built: Path, page: str) -> str:
    return (built / f"{page}.html").read_text(encoding="utf-8")


def _main(source: str) -> str:
    return source[source.index("<main"):source.index("</main>")]


def prose(source: str) -> str:
    """The text of a page's main content without its code cells' source, math kept as LaTeX."""
    main = re.sub(r"<(pre|code)[^>]*>.*?</\1>", " ", _main(source), flags=re.S)
    return html.unescape(re.sub(r"<[^>]+>", " ", main)).replace("\u2212", "-")


@pytest.mark.parametrize("page", PAGES)
def test_page_typesets_its_math_and_loads_its_images(built, reports, page):
    source = page_source(built, page)
    report = reports[page]
    n_math = len(re.findall(r'class="math notranslate nohighlight"', source))
    if n_math:
        assert report["mathjax"], f"{page}: MathJax did not load (offline copy missing?)"
        assert report["mjx"] >= n_math, f"{page}: {report['mjx']} typeset of {n_math} math elements"
    assert "\\frac" not in report["text"] and "\\begin" not in report["text"], f"{page}: raw LaTeX left on the page"
    srcs = re.findall(r'<img[^>]*\ssrc="([^"]+)"', _main(source))
    for src in srcs:
        if not src.startswith("data:"):
            assert (built / page).parent.joinpath(src.split("?")[0]).resolve().is_file(), f"{page}: image {src} missing"
    assert report["images"] == len(srcs)
    assert report["broken"] == [], f"{page}: images that did not load: {report['broken']}"


#: A negative zero ("-0", "-0.00", "- 0.000"), not followed by a further non-zero digit.
NEGATIVE_ZERO = re.compile(r"(?<![\w.])-\s?0(?:\.0+)?(?![\d.]*[1-9])(?![\d.])")
#: Four or more zeros after the decimal point before the first significant digit.
LEADING_ZEROS = re.compile(r"(?<![\w.])0\.0000\d")


#: A unit written twice ("111.40 1/s 1/s": a number that carries its unit, followed by the unit again).
UNIT_TWICE = re.compile(r"(?<![\w/])(1/s|s⁻¹|ms|counts/s/V|counts|mm|V|rad/s|PWM units)\s+(?:1/s|s⁻¹|ms|counts/s/V|mm|V|rad/s)(?![\w/])")


@pytest.mark.parametrize(("text", "bad"), [("K = 111.40 1/s 1/s)", True), ("110.68 1/s s⁻¹", True),
                                            ("41 ms and", False), ("8.9150 rad/s/V", False), ("2 ms ms", True)])
def test_the_unit_check_finds_a_unit_written_twice(text, bad):
    assert bool(UNIT_TWICE.search(text)) is bad


@pytest.mark.parametrize("page", PAGES)
def test_no_unit_written_twice(built, page):
    text = prose(page_source(built, page))
    found = [text[max(0, m.start() - 30):m.end() + 5] for m in UNIT_TWICE.finditer(text)]
    assert not found, f"{page}: a unit written twice: {found[:3]}"


@pytest.mark.parametrize(("text", "bad"), [
    ("c1 = -0.00 %", True), ("a share of -0.0", True), ("- 0.000 counts", True), ("at -0.0001", False),
    ("0.00003728 K", True), ("3.727 × 10⁻⁵", False), ("-0.34429", False), ("z - 0.82273", False),
])
def test_the_format_checks_find_what_they_should(text, bad):
    assert bool(NEGATIVE_ZERO.search(text) or LEADING_ZEROS.search(text)) is bad


@pytest.mark.parametrize("page", PAGES)
def test_no_negative_zero_and_no_long_run_of_zeros(built, page):
    text = prose(page_source(built, page))
    for pattern in (NEGATIVE_ZERO, LEADING_ZEROS):
        found = [text[max(0, m.start() - 30):m.end() + 10] for m in pattern.finditer(text)]
        assert not found, f"{page}: {pattern.pattern} in {found[:3]}"


def test_the_pages_show_the_configured_labs_design(built, reports):
    """The numbers to type into the rig, as the lab pipeline gives them for the lab the build used."""
    from labkit import display
    from labkit.lab import Lab

    v = display.values(Lab.load())
    text = " ".join(reports[p]["text"] for p in PAGES).replace("\u2212", "-")
    for name in ("c0", "c1", "a1", "a2", "K", "zb", "zp"):
        shown = getattr(v, name).bare.replace("\u2212", "-")  # the text above has its minus signs as hyphens
        assert shown in text, f"{name} = {getattr(v, name).bare} is on no page"
    locus = next(p for p in PAGES if p.endswith("04_root_locus"))
    assert v.K.bare in reports[locus]["text"], "the root-locus page does not show the design's K"


def test_chapters_are_numbered_in_reading_order(built):
    """Sphinx reads the chapters in parallel; the navigation still numbers them 1, 2, ... in _toc.yml's order
    (the chapters of its numbered parts: the student's report is numbered on its own)."""
    from test_notebooks_clean import chapter_numbers

    chapters = chapter_numbers()
    nav = page_source(built, PAGES[0])
    titles = dict.fromkeys(re.findall(r'<a class="reference internal" href="([^"#]+)\.html">\s*(\d+)\.\s', nav))
    order = [href.rsplit("/", 1)[-1] for href, _ in titles]
    numbers = [int(n) for _, n in titles]
    assert order == list(chapters), order
    assert numbers == list(chapters.values()) == list(range(1, len(chapters) + 1)), numbers


def test_every_chapter_has_a_download_button(built):
    for page in PAGES:
        assert f'_sources/{page}.ipynb"' in page_source(built, page), f"{page}: no notebook download link"
        assert (built / "_sources" / f"{page}.ipynb").is_file()


def _folded(el) -> bool:
    """Whether an element is a folded code cell's source or its "Show code cell source" toggle."""
    return any(p.name == "details" or "cell_input" in (p.get("class") or []) for p in el.parents)


def tables_without_a_sentence(source: str) -> list[str]:
    """The tables of a page's main content that are not followed by a paragraph about them.

    The first block after a table (a paragraph, another table, a heading, a figure or a code
    listing, in document order) must be a paragraph of at least a few words: the sentence that
    reads the table. A folded code cell between them (its toggle) is not read, so it is skipped.
    Returns the start of each offending table's text.
    """
    from bs4 import BeautifulSoup

    main = BeautifulSoup(_main(source) + "</main>", "html.parser")
    bad = []
    for table in main.find_all("table"):
        after = next((el for el in table.find_all_next(["p", "table", "h1", "h2", "h3", "h4", "figure", "pre"])
                      if table not in el.parents and not _folded(el)), None)
        words = len(after.get_text(" ", strip=True).split()) if after is not None else 0
        if after is None or after.name != "p" or words < 5:
            bad.append(" ".join(table.get_text(" ", strip=True).split())[:60])
    return bad


@pytest.mark.parametrize(("html_text", "n_bad"), [
    ("<main><table><tr><td>1</td></tr></table><p>The table shows one number, read here.</p></main>", 0),
    ("<main><table><tr><td>1</td></tr></table><h2>Next</h2><p>A paragraph of the next section.</p></main>", 1),
    ("<main><div><table><tr><td>1</td></tr></table></div></main>", 1),
    ("<main><table><tr><td>1</td></tr></table><details><summary><p>Show code cell source</p></summary>"
     "<pre>x = 1</pre></details><p>The table shows one number, read here.</p></main>", 0),
    ("<main><table><tr><td>1</td></tr></table><p>Too short.</p></main>", 1),
    ("<main><table><tr><td>1</td></tr></table><table><tr><td>2</td></tr></table><p>Both tables are read in this sentence.</p></main>", 1),
])
def test_the_table_check_finds_a_table_left_unread(html_text, n_bad):
    assert len(tables_without_a_sentence(html_text)) == n_bad


@pytest.mark.parametrize("page", PAGES)
def test_every_table_is_followed_by_a_sentence_about_it(built, page):
    """Issue 15: each table on a page is read in the text directly below it."""
    assert tables_without_a_sentence(page_source(built, page)) == [], f"{page}: tables not read in the text"


def test_the_word_count_leaves_out_code_cells_but_not_their_figures_captions():
    page = ("<article><h1>Part A</h1><p>One two, three.</p><div class='cell'><div class='cell_input'><pre>x = 1</pre>"
            "</div><div class='cell_output'><table><tr><td>4</td></tr></table><figure><figcaption>Fig. 6.1 A caption"
            "</figcaption></figure></div></div><p>The $x$ <span class='math'>\\(x^2\\)</span> is 2.</p></article>")
    assert page_words(page) == 2 + 3 + 4 + 5   # heading, sentence, caption (with its number), a sentence whose formula is one word


@pytest.mark.parametrize("page", ["book/06_part_a", "book/07_part_b"])
def test_the_part_chapters_read_in_at_most_1600_words(built, page):
    assert page_words(page_source(built, page)) <= PART_CHAPTER_WORDS
