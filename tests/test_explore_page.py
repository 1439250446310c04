"""Chapter 10's explorer on the built page, in headless Chromium with every request outside the build refused.

The sliders are moved with the keyboard, as a reader moves them; after each move the readouts must
be those of the lab pipeline (``lab.with_values(...)``, computed here, not read from the page's
frames) for the values the sliders show, and the figure must have changed. Printed, the explorer
shows the lab's own values whatever the sliders say. The explorer (its output and the widget state
the build keeps) weighs at most 3 MB.

Skips with a reason when the book is not built or Chromium is missing, unless ``CI`` or
``LABKIT_BOOK_CHECK`` is set (then those are failures).
"""

from __future__ import annotations

import re
import warnings

import pytest

from browser import ROOT, chromium, goto_typeset, need

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("pages")]

HTML = ROOT / "_build" / "html"
PAGE = HTML / "book" / "10_explore.html"

#: What the explorer shows: the sliders' values, the readouts, the figure's frame layer.
_STATE_JS = """
() => {
  const root = document.querySelector('.labkit-explorer');
  const live = root.querySelector('.labkit-explorer-live');
  const readouts = {};
  live.querySelectorAll('[data-readout]').forEach(e => { readouts[e.dataset.readout] = e.innerText; });
  return {
    values: Array.from(root.querySelectorAll('.labkit-explorer-controls .labkit-explorer-value')).map(e => e.innerText),
    readouts: readouts,
    layer: live.querySelector('.labkit-explorer-layer').innerHTML,
  };
}
"""


@pytest.fixture(scope="module")
def session():
    """The page opened once, with every request that is not one of the build's own files refused."""
    need(PAGE.is_file(), f"the book is not built ({PAGE} missing); run `make book` first")
    inside = HTML.resolve().as_uri() + "/"
    refused: list[str] = []

    def route(r):
        if r.request.url.startswith(inside):
            r.continue_()
        else:
            refused.append(r.request.url)
            r.abort()

    with chromium() as browser:
        page = browser.new_page(viewport={"width": 1200, "height": 1600})
        page.route("**/*", route)
        goto_typeset(page, PAGE)
        page.wait_for_selector(".labkit-explorer[data-ready]")
        yield page, refused


def _lab():
    from labkit.lab import Lab

    return Lab.load()


def _choice(values: list[str]) -> dict:
    """The lab values the sliders' texts name (``τ = 25 ms``, ``T = 3 ms``, ``fit: least squares``)."""
    tau = float(re.fullmatch(r"τ = ([\d.]+) ms", values[0]).group(1)) / 1000
    T = float(re.fullmatch(r"T = ([\d.]+) ms", values[1]).group(1)) / 1000
    changes = {"tau": tau, "T": T}
    if len(values) > 2:
        changes["fit"] = {"fit: graphical reading": "graphical", "fit: least squares": "lsq"}[values[2]]
    return changes


def _expected(changes: dict) -> dict[str, str]:
    """The readouts the pipeline gives for those values, each in the book's format."""
    from labkit import display
    from labkit.errors import LabkitWarning
    from labkit.explore import largest_step_counts
    from labkit.units import PWM_PER_VOLT, RAD_PER_COUNT

    lab = _lab()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)
        other = lab.with_values(**changes)
        d = other.design
    n = display.number
    # the jump at the step (chapter 5): the drive's peak when the step comes from rest
    peak = d.inner.c0 * 2 * d.outer.K_break * RAD_PER_COUNT * largest_step_counts(lab) * PWM_PER_VOLT
    return {"K": f"K = {n(d.outer.K_break, 'K')}", "c0": f"c0 = {n(d.inner.c0, 'c0')} V per rad/s",
            "zp": f"desired pole zp = {n(d.inner.zp, 'zp')}", "zb": f"breakaway point zb = {n(d.outer.z_break, 'zb')}",
            "cl_tau": f"closed-loop time constant = {n(d.outer.closed_loop_tau_s, 'cl_tau')}",
            "peak": f"peak drive = {n(peak, 'pwm')}"}


def test_the_explorer_starts_at_the_labs_own_values(session):
    page, _ = session
    state = page.evaluate(_STATE_JS)
    changes = _choice(state["values"])
    lab = _lab()
    assert (changes["tau"], changes["T"]) == (lab.tau_s, lab.T_s)
    if "fit" in changes:
        assert changes["fit"] == lab.config.design.fit
    for key, text in _expected(changes).items():
        assert state["readouts"][key] == text, key


@pytest.mark.parametrize("moves", [
    [(0, "ArrowLeft", 2)],                                  # a shorter τ
    [(1, "ArrowRight", 3), (0, "ArrowRight", 4)],           # a longer T, then a longer τ
    [(1, "Home", 1), (0, "End", 1)],                        # the shortest T with the longest τ
    [(2, "ArrowRight", 1), (1, "ArrowLeft", 1)],            # the other fit
], ids=["tau", "T-then-tau", "corners", "fit"])
def test_moving_the_sliders_shows_the_pipelines_numbers_and_redraws(session, moves):
    page, refused = session
    page.reload(wait_until="load")
    page.wait_for_selector(".labkit-explorer[data-ready]")
    sliders = page.locator(".labkit-explorer input.labkit-explorer-slider")
    for index, key, times in moves:
        before = page.evaluate(_STATE_JS)
        sliders.nth(index).focus()
        for _ in range(times):
            page.keyboard.press(key)
        after = page.evaluate(_STATE_JS)
        assert after["values"] != before["values"], f"{key} on slider {index} moved nothing"
        assert after["layer"] != before["layer"], "the figure did not change"
        expected = _expected(_choice(after["values"]))
        for name, text in expected.items():
            if name == "peak":  # the simulation's peak against the closed form: within the book's rounding
                shown = float(re.search(r"= (\d+) PWM", after["readouts"][name]).group(1))
                assert shown == pytest.approx(float(re.search(r"= (\d+) PWM", text).group(1)), abs=1)
            else:
                assert after["readouts"][name] == text, (after["values"], name)
    assert refused == [], f"the page asked for {refused[:3]}"


def test_printed_it_shows_the_labs_own_values(session):
    page, _ = session
    page.reload(wait_until="load")
    page.wait_for_selector(".labkit-explorer[data-ready]")
    page.locator(".labkit-explorer input.labkit-explorer-slider").first.focus()
    page.keyboard.press("End")
    moved = page.evaluate(_STATE_JS)["readouts"]["K"]
    page.emulate_media(media="print")
    try:
        shown = page.locator(".labkit-explorer").inner_text()
        lab = _lab()
        own = _expected({"tau": lab.tau_s, "T": lab.T_s})
        assert own["K"] in shown and own["c0"] in shown
        assert moved not in shown, "printed, the explorer shows the moved sliders' K"
        assert page.locator(".labkit-explorer input.labkit-explorer-slider").first.is_hidden()
    finally:
        page.emulate_media(media="screen")


def test_the_explorer_weighs_at_most_3_MB(session):
    page, _ = session
    weights = page.evaluate("""() => {
        const bytes = s => new TextEncoder().encode(s).length;
        const state = document.querySelector('script[type="application/vnd.jupyter.widget-state+json"]');
        return {explorer: bytes(document.querySelector('.labkit-explorer').outerHTML),
                state: state ? bytes(state.outerHTML) : 0};
    }""")
    assert weights["explorer"] + weights["state"] <= 3_000_000, weights
    assert PAGE.stat().st_size - weights["explorer"] - weights["state"] < 200_000, "the rest of the page is large"
