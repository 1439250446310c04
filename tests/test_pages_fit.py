"""Chapters 8, 9 and the checklist fit a 1200-px window and a printed A4 page: no code block or table runs off.

A lab file's listing and its command lines hold the student's own paths, of any length, so the
book's code blocks wrap long lines (book/_ext/wrap_code.py); this opens the built pages in Chromium,
on screen at 1200 px and printed at A4's width, with every folded code cell opened, and measures.
"""

from __future__ import annotations

import pytest

from browser import ROOT, chromium, goto_typeset, need

pytestmark = [pytest.mark.book]

PAGES = ("08_audit", "09_your_lab", "11_checklist")

#: Every code block and table of the page's article that is wider than its box, or reaches past the article.
_OVERFLOW = """() => {
  document.querySelectorAll('details').forEach(d => d.open = true);
  const article = document.querySelector('main article') || document.querySelector('main');
  const right = article.getBoundingClientRect().right;
  const out = [];
  for (const el of article.querySelectorAll('pre, table')) {
    if (el.offsetParent === null) continue;
    if (el.scrollWidth > el.clientWidth + 1 || el.getBoundingClientRect().right > right + 1)
      out.push(el.tagName + ': ' + el.innerText.slice(0, 80).replace(/\\n/g, ' / '));
  }
  return out;
}"""

#: A4 is 210 mm wide: at 96 px per inch, 794 px.
VIEWS = {"screen, 1200 px": ("screen", 1200), "printed, A4": ("print", 794)}


@pytest.mark.parametrize("view", VIEWS)
def test_no_code_block_or_table_runs_off_the_page(view):
    html = ROOT / "_build" / "html" / "book"
    need((html / "11_checklist.html").is_file(), "the book is not built; run `make book` first")
    media, width = VIEWS[view]
    found = {}
    with chromium() as browser:
        page = browser.new_page(viewport={"width": width, "height": 1200})  # one tab for all (tests/browser.py: open_pages)
        try:
            page.emulate_media(media=media)
            for name in PAGES:
                goto_typeset(page, html / f"{name}.html")
                wide = page.evaluate(_OVERFLOW)
                if wide:
                    found[name] = wide
        finally:
            page.close()
    assert not found, found
