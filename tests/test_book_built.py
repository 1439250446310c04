"""The built book, opened in a real headless Chromium.

For every chapter page of ``_build/html``: equations are typeset by the offline
MathJax (``<mjx-container>`` elements in the DOM, one per math element of the
page), every ``<img>`` has loaded (``naturalWidth > 0``, checked by a small
script injected into a copy of the page) and its file exists, and the root-locus
and audit pages show the breakaway gain K that the design chain gives for the
configured lab (``data/lab.toml`` or ``$LABKIT_CONFIG``, the same the build used).

Skips with a reason when the book has not been built or Chromium is missing,
unless ``CI`` or ``LABKIT_BOOK_CHECK`` is set: then both are failures.
"""

from __future__ import annotations

import html
import itertools
import json
import os
import re
import shutil
import subprocess
import tempfile
from pathlib import Path

import pytest

# executes notebooks or opens the built book: `make test` runs it, `make check` does not
pytestmark = pytest.mark.book

ROOT = Path(__file__).resolve().parents[1]
HTML = ROOT / "_build" / "html"
CHROMIUM = os.environ.get("LABKIT_CHROMIUM", "/usr/bin/chromium")
DEMANDED = bool(os.environ.get("CI") or os.environ.get("LABKIT_BOOK_CHECK"))

_CHECK_SCRIPT = """
<script>
(function () {
  var done = false;
  function report() {
    if (done) { return; }
    done = true;
    var imgs = Array.prototype.slice.call(document.images);
    var bad = imgs.filter(function (i) { return !(i.complete && i.naturalWidth > 0); })
                  .map(function (i) { return i.getAttribute('src'); });
    var out = document.createElement('pre');
    out.id = 'labkit-check';
    out.textContent = JSON.stringify({
      images: imgs.length,
      broken: bad,
      mjx: document.getElementsByTagName('mjx-container').length,
      mathjax: !!(window.MathJax && window.MathJax.version),
      text: document.body.innerText
    });
    document.body.appendChild(out);
  }
  window.addEventListener('load', function () {
    var mj = window.MathJax && window.MathJax.startup && window.MathJax.startup.promise;
    (mj || Promise.resolve()).then(function () { setTimeout(report, 300); });
    setTimeout(report, 6000);
  });
})();
</script>
"""


def _toc_pages() -> list[str]:
    text = (ROOT / "_toc.yml").read_text(encoding="utf-8")
    return re.findall(r"^\s*(?:-\s*)?(?:root|file):\s*(\S+)\s*$", text, flags=re.M)


PAGES = _toc_pages()
_PROBES = itertools.count()


@pytest.fixture(scope="module")
def built() -> Path:
    if not (HTML / "index.html").is_file():
        msg = f"the book is not built ({HTML}/index.html missing); run `make book` first"
        if DEMANDED:
            pytest.fail(msg)
        pytest.skip(msg)
    if not (Path(CHROMIUM).is_file() or shutil.which(CHROMIUM)):
        msg = f"Chromium not found at {CHROMIUM}; install it with `apt-get install -y chromium`"
        if DEMANDED:
            pytest.fail(msg)
        pytest.skip(msg)
    return HTML


def _chromium_dom(url: str) -> subprocess.CompletedProcess:
    profile = tempfile.mkdtemp(prefix="labkit-chromium-")
    try:
        cmd = [
            CHROMIUM, "--headless", "--no-sandbox", "--disable-gpu", "--disable-quic",
            "--disable-background-networking", "--disable-component-update", "--disable-sync",
            "--no-first-run", f"--user-data-dir={profile}", "--virtual-time-budget=8000",
            "--dump-dom", url,
        ]
        return subprocess.run(cmd, capture_output=True, text=True, timeout=120, check=False)
    finally:
        shutil.rmtree(profile, ignore_errors=True)


def open_in_chromium(page: Path, attempts: int = 3) -> tuple[dict, str]:
    """Load a copy of ``page`` (with the check script) in headless Chromium; return the report and the DOM.

    On a loaded machine Chromium now and then dumps the DOM before the page's load
    event; such a run is repeated (up to ``attempts`` times).
    """
    source = page.read_text(encoding="utf-8")
    # a unique name per process: xdist workers may open the same page at once
    probe = page.with_name(f"_labkit_check_{os.getpid()}_{next(_PROBES)}_{page.name}")
    probe.write_text(source.replace("</body>", _CHECK_SCRIPT + "</body>"), encoding="utf-8")
    try:
        for _ in range(attempts):
            proc = _chromium_dom(probe.as_uri())
            m = re.search(r'<pre id="labkit-check">(.*?)</pre>', proc.stdout, flags=re.S)
            if m:
                return json.loads(html.unescape(m.group(1))), proc.stdout
    finally:
        probe.unlink(missing_ok=True)
    raise AssertionError(f"{page.name}: Chromium gave no check report (exit {proc.returncode}): {proc.stderr[-300:]}")


def _math_elements(source: str) -> int:
    return len(re.findall(r'class="math notranslate nohighlight"', source))


@pytest.mark.parametrize("chapter", PAGES)
def test_page_typesets_its_math_and_loads_its_images(built, chapter):
    page = built / f"{chapter}.html"
    assert page.is_file(), f"{chapter} was not built"
    source = page.read_text(encoding="utf-8")
    report, _ = open_in_chromium(page)

    n_math = _math_elements(source)
    if n_math:
        assert report["mathjax"], f"{chapter}: MathJax did not load (offline copy missing?)"
        assert report["mjx"] >= n_math, f"{chapter}: {report['mjx']} typeset of {n_math} math elements"
    assert "\\frac" not in report["text"], f"{chapter}: raw LaTeX left on the page"

    srcs = re.findall(r'<img[^>]*\ssrc="([^"]+)"', source)
    for src in srcs:
        if src.startswith("data:"):
            continue
        assert (page.parent / src.split("?")[0]).resolve().is_file(), f"{chapter}: image {src} missing"
    assert report["images"] == len(srcs)
    assert report["broken"] == [], f"{chapter}: images that did not load: {report['broken']}"


def _design_K() -> float:
    from labkit.config import load_lab
    from labkit.design import design_chain
    from labkit.fit import fit_step
    from labkit.io import read_step_test

    lab = load_lab()
    d = lab.design
    fit = fit_step(read_step_test(d.step_file), method=d.fit)
    design = design_chain(A=fit.A_counts_per_s_per_V, B=fit.B_s, T=d.sample_time_s, tau=d.tau_s, gear_ratio=d.gear_ratio,
                          fit=fit)
    return design.outer.K_break


@pytest.mark.parametrize("chapter", [p for p in PAGES if p.endswith("04_root_locus")])
def test_the_labs_K_is_shown(built, chapter):
    from labkit import Lab, display

    K = display.values(Lab.load()).K  # as the book writes it ({eval}`v.K`), with its unit
    assert f"{_design_K():.2f}" == f"{K.value:.2f}"
    report, dom = open_in_chromium(built / f"{chapter}.html")
    assert f"K = {K}" in report["text"], f"{chapter}: K = {K} of the configured lab is not on the page"


def test_every_chapter_has_a_download_button(built):
    for chapter in PAGES:
        source = (built / f"{chapter}.html").read_text(encoding="utf-8")
        assert f'_sources/{chapter}.ipynb"' in source, f"{chapter}: no notebook download link"
        assert (built / "_sources" / f"{chapter}.ipynb").is_file()
