"""The JupyterLab check's comparison of figures, references and hidden code with a page finds what it should.

tests/test_jupyterlab.py reads a built page's HTML (figures, ``{numref}`` references, the code cells
it shows) and compares them with what JupyterLab shows after Run All. Here both sides are small
hand-made samples, in the shapes the book's HTML and tests/browser.py's report have, so that every
difference the check is there to find is shown to be found (and no difference when there is none).
"""

from __future__ import annotations

import copy

import pytest

import test_jupyterlab as check

#: A page's main content as Jupyter Book writes it: a hidden code cell (a figure's), a removed one
#: (an equation), a shown one, a figure and a reference to it.
PAGE = """<main id="main-content">
<p>As <a class="reference internal" href="#fig-pz"><span class="std std-numref">Fig. 2.1</span></a> shows.</p>
<div class="cell tag_hide-input docutils container">
<details class="admonition hide above-input">
<summary aria-label="Toggle hidden content">
<p class="collapsed admonition-title">Show code cell source</p>
</summary>
<div class="cell_input docutils container">
<div class="highlight-ipython3 notranslate"><div class="highlight"><pre><span></span><span class="n">display</span><span class="o">.</span><span class="n">figure</span>()
</pre></div>
</div>
</div>
</details>
<div class="cell_output docutils container">
<figure class="align-default" id="fig-pz">
<img alt="a.png" src="../_images/a.png" />
<figcaption>
<p><span class="caption-number">Fig. 2.1 </span><span class="caption-text">Poles of <span class="math notranslate nohighlight">\\(G_p(z)\\)</span> and the plant&#8217;s
zero.</span><a class="headerlink" href="#fig-pz" title="Link to this image">#</a></p>
</figcaption>
</figure>
</div>
</div>
<div class="cell tag_remove-input docutils container">
<div class="cell_output docutils container">
<div class="output text_latex math notranslate nohighlight">\\[x\\]</div>
</div>
</div>
<div class="cell docutils container">
<div class="cell_input docutils container">
<div class="highlight-ipython3 notranslate"><div class="highlight"><pre><span></span>
<span class="c1"># a comment first</span>
<span class="n">x</span> <span class="o">=</span> <span class="mi">1</span> <span class="o">&lt;</span> <span class="mi">2</span>
</pre></div>
</div>
</div>
</div>
</main>"""

#: What tests/browser.py reports for that chapter when JupyterLab shows it as the page does.
SHOWN = {
    "text": "As Figure 2.1 shows. Figure 2.1: Poles of  and the plant's zero.",
    "figures": [{"id": "fig-pz", "label": "Figure\u00a02.1:", "caption": "Poles of \n and the plant's zero.", "image": True}],
    "references": [["fig-pz", "Figure\u00a02.1"], ["eq-x", "(2.1)"]],
    "unresolved": [],
    "code": [{"collapsed": True, "first": "display.figure()"}, {"collapsed": True, "first": "x"},
             {"collapsed": False, "first": "# a comment first"}],
}


@pytest.fixture()
def page(tmp_path) -> dict:
    (tmp_path / "book").mkdir()
    (tmp_path / "book" / "02_x.html").write_text(f"<html><body>{PAGE}</body></html>", encoding="utf-8")
    return check._page("02_x", tmp_path)


def test_the_page_is_read_for_its_figures_references_and_shown_code(page):
    assert page["figures"] == {"fig-pz": ("2.1", "Poles of and the plant's zero.")}
    assert page["references"] == [("fig-pz", "2.1")]
    assert page["code"] == ["# a comment first"]


def test_no_difference_when_jupyterlab_shows_what_the_page_shows(page):
    assert check.figure_problems("02_x", SHOWN, page) == []


def changed(**changes) -> dict:
    shown = copy.deepcopy(SHOWN)
    for key, value in changes.items():
        if key.startswith("figure_"):
            shown["figures"][0][key[len("figure_"):]] = value
        else:
            shown[key] = value
    return shown


@pytest.mark.parametrize(("shown", "found"), [
    (changed(figures=[]), "numbered figures []"),                                     # today's main: no caption
    (changed(figure_label="Figure\u00a02.2:"), "is numbered 'Figure\\xa02.2:'"),
    (changed(figure_caption="Poles of and the plant's pole."), "caption reads"),
    (changed(figure_image=False), "no image in the code cell above"),
    (changed(unresolved=["fig-pz"]), "warning sign"),                                 # today's main
    (changed(references=[["fig-pz", "Figure\u00a02.3"]]), "references [('fig-pz', '2.3')]"),
    (changed(text=SHOWN["text"] + " fig-pz"), "labels shown raw: ['fig-pz']"),
    (changed(code=[{"collapsed": False, "first": "display.figure()"}] + SHOWN["code"][1:]), "code shown open"),  # today's main
    (changed(code=[dict(c, collapsed=True) for c in SHOWN["code"]]), "code shown open []"),
])
def test_each_difference_is_found(page, shown, found):
    problems = check.figure_problems("02_x", shown, page)
    assert any(found in p for p in problems), problems


@pytest.mark.parametrize(("label", "number"), [("Figure\u00a02.1:", "2.1"), ("Fig. 10.12", "10.12"), ("Figure 1", "1"), ("", "")])
def test_a_labels_number(label, number):
    assert check._number(label) == number

