"""labkit.explore and its views: the grid of choices, each frame against the lab pipeline, the explorer's output.

The frames are checked against what they claim to be: ``lab.with_values(tau=..., T=..., fit=...)``'s
design (with the step test fitted again), the closed forms of the chapters (F(z)'s step response,
the drive's jump at a set-point step), and the numbers chapters 4 and 5 show for the lab's own
choice. The static explorer is read back from its HTML; the live one is driven through its widgets.
"""

from __future__ import annotations

import base64
import gzip
import json
import math
import re
import warnings
import xml.etree.ElementTree as ET
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit import display, explore
from labkit.display.explorer import explorer_readouts, slider_labels
from labkit.errors import LabkitError, LabkitWarning
from labkit.explore import Choice
from labkit.lab import Lab
from labkit.tools.explorer import explorer
from labkit.units import PWM_PER_VOLT, RAD_PER_COUNT


@pytest.fixture(scope="module")
def lab(configured_lab) -> Lab:
    return configured_lab


@pytest.fixture(scope="module")
def ex(lab) -> explore.Exploration:
    return explore.exploration(lab)


@pytest.fixture(scope="module")
def small(lab) -> explore.Exploration:
    """An explorer over a few choices around the lab's own (τ 30, 41, 50 ms; T 4, 8, 10 ms; both fits)."""
    return explore.exploration(lab, tau_s=(0.030, 0.050), T_s=(0.004, 0.010))


@pytest.fixture(scope="module")
def small_frames(small) -> tuple:
    return small.frames()


# ------------------------------------------------------------------ the grid


def test_the_default_grid_covers_the_useful_range_with_the_labs_own_values(lab, ex):
    g = ex.grid
    assert (g.tau_s[0], g.tau_s[-1]) == (0.020, 0.080) and (g.T_s[0], g.T_s[-1]) == (0.002, 0.016)
    assert lab.tau_s in g.tau_s and lab.T_s in g.T_s
    assert g.lab == Choice(tau_s=lab.tau_s, T_s=lab.T_s, fit=lab.config.design.fit)
    assert g.fits == ("graphical", "lsq")
    assert len(g) == len(g.tau_s) * len(g.T_s) * 2


@settings(max_examples=40, deadline=None)
@given(tau=st.floats(0.005, 0.3), T=st.floats(0.0005, 0.04))
def test_any_labs_own_values_are_on_its_grid_once(tau, T):
    lab = Lab.from_values(A=11667.0, B=0.143, T=T, tau=tau, gear_ratio=38.4)
    g = explore.grid(lab)
    assert g.tau_s.count(lab.tau_s) == 1 and g.T_s.count(lab.T_s) == 1
    assert list(g.tau_s) == sorted(set(g.tau_s)) and list(g.T_s) == sorted(set(g.T_s))
    assert set(explore.TAU_GRID_S) <= set(g.tau_s) or any(math.isclose(t, tau, rel_tol=1e-9) for t in g.tau_s)
    assert g.fits == (None,) and g.lab.fit is None
    assert g.choices().__next__() == Choice(tau_s=g.tau_s[0], T_s=g.T_s[0], fit=None)
    assert g.index(g.lab) == g.tau_s.index(tau) + len(g.tau_s) * g.T_s.index(T)


def test_the_index_numbers_the_choices_in_order(small):
    g = small.grid
    assert [g.index(c) for c in g.choices()] == list(range(len(g)))
    with pytest.raises(LabkitError, match="not on the explorer's grid"):
        g.index(Choice(tau_s=0.033, T_s=0.008, fit="graphical"))


# ------------------------------------------------------------------ each frame through the pipeline


def _choices(ex) -> list[Choice]:
    return list(ex.grid.choices())


@pytest.fixture(scope="module")
def grid_choices(ex) -> list[Choice]:
    return _choices(ex)


@settings(max_examples=20, deadline=None)
@given(data=st.data())
def test_a_frame_is_the_design_of_lab_with_values(lab, ex, grid_choices, data):
    choice = data.draw(st.sampled_from(grid_choices))
    frame = ex.frame(choice)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)
        ref = lab.with_values(tau=choice.tau_s, T=choice.T_s, fit=choice.fit)  # the step test fitted again
        d = ref.design
    got = frame.design
    for name in ("zp", "b0", "a1", "a2", "c0", "c1"):
        assert getattr(got.inner, name) == pytest.approx(getattr(d.inner, name), rel=1e-12), name
    for name in ("k_outer", "z_break", "K_break", "closed_loop_tau_s"):
        assert getattr(got.outer, name) == pytest.approx(getattr(d.outer, name), rel=1e-12), name
    assert frame.locus.K_break == pytest.approx(ref.locus.K_break, rel=1e-12)
    assert frame.locus.K_limit == pytest.approx(ref.locus.K_limit, rel=1e-12)
    assert frame.step.T_s == choice.T_s and frame.step.two_K == pytest.approx(ref.controller.two_K, rel=1e-12)


def test_the_labs_own_frame_has_the_numbers_of_chapters_4_and_5(lab, ex):
    frame = ex.frame(ex.grid.lab)
    assert frame.K_per_s == lab.outer.K_break and frame.design.inner.c0 == lab.inner.c0
    # the shipped set points start with their largest step, from rest: chapter 5's largest demand
    assert lab.demand.largest.t_step_s == 0.0
    assert frame.peak_pwm == pytest.approx(lab.demand.largest.peak_pwm, rel=1e-9)
    run = lab.part_a.run.data["setpoint_counts"].to_numpy(dtype=float)
    assert ex.step_counts == np.max(np.abs(np.diff(np.concatenate([[0.0], run]))))


def test_the_drive_jumps_by_c0_2K_at_the_step_and_the_arm_arrives(ex, small, small_frames):
    for frame in small_frames:
        i, K = frame.design.inner, frame.K_per_s
        jump = i.c0 * 2.0 * K * RAD_PER_COUNT * small.step_counts * PWM_PER_VOLT  # chapter 5, eq-jump
        assert frame.demand.demand_pwm[0] == pytest.approx(jump, rel=1e-9)
        assert frame.demand.steps[0].setpoint_to_counts == small.step_counts
    # the window is long enough for the slowest choice of the default grid to arrive
    slow = ex.frame(Choice(tau_s=max(ex.grid.tau_s), T_s=max(ex.grid.T_s), fit=ex.grid.lab.fit))
    assert slow.step.output_counts[-1] == pytest.approx(ex.step_counts, rel=0.03)
    assert slow.step.time_s[-1] == pytest.approx(ex.position_window_s, abs=slow.choice.T_s)


def test_the_speed_step_is_F_z_in_closed_form(small_frames):
    for frame in small_frames[::3]:
        zp, z1 = frame.design.inner.zp, frame.design.inner.plant.z1
        k = np.arange(frame.speed.time_s.size)
        expected = np.where(k == 0, 0.0, 1.0 - (zp + z1) / (1.0 + z1) * zp ** np.maximum(k - 1, 0))
        assert np.allclose(frame.speed.speed_ratio, expected, atol=1e-12)


def test_an_implausible_choice_is_recorded_not_raised(ex):
    frame = ex.frame(Choice(tau_s=0.020, T_s=0.025, fit="graphical"))  # T longer than τ
    assert frame.warnings and "not shorter than the desired time constant" in frame.warnings[0]
    assert explorer_readouts(frame)["warning"] == "; ".join(frame.warnings)
    assert explorer_readouts(ex.frame(ex.grid.lab))["warning"] == ""


def test_a_fit_the_lab_does_not_have_is_refused():
    given_lab = Lab.from_values(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    e = explore.exploration(given_lab, tau_s=(0.03,), T_s=(0.004,))
    assert e.grid.fits == (None,)
    with pytest.raises(LabkitError, match="fit='lsq'"):
        e.frame(Choice(tau_s=0.041, T_s=0.008, fit="lsq"))
    assert set(slider_labels(e.grid)) == {"tau", "T"}   # no fit slider


# ------------------------------------------------------------------ what the explorer shows


def test_the_labels_and_readouts_are_written_as_the_book_writes_them(lab, ex):
    v = display.values(lab)
    labels = slider_labels(ex.grid)
    g = ex.grid
    assert labels["tau"][g.tau_s.index(lab.tau_s)] == "τ = 41 ms"
    assert labels["T"][g.T_s.index(lab.T_s)] == "T = 8 ms"
    assert labels["fit"] == ("fit: graphical reading", "fit: least squares")
    r = explorer_readouts(ex.frame(g.lab))
    assert r["K"] == "K = 111.40 1/s" == f"K = {v.K}"
    assert r["c0"] == f"c0 = {v.c0} V per rad/s"
    assert r["zp"].endswith(f"zp = {v.zp}") and r["zb"].endswith(f"zb = {v.zb}")
    assert r["cl_tau"].endswith(str(v.cl_tau))
    assert r["peak"] == f"peak drive = {display.number(lab.demand.largest.peak_pwm, 'pwm')}"


def _payload(html: str) -> dict:
    """The frames of a static explorer: JSON, gzipped, in base64."""
    m = re.search(r'<script type="application/gzip" class="labkit-explorer-data">([A-Za-z0-9+/=]*)</script>', html)
    assert m, "no frames in the static explorer"
    return json.loads(gzip.decompress(base64.b64decode(m.group(1))))


def test_the_static_explorer_holds_every_frame_and_starts_at_the_labs_own(small, small_frames):
    from labkit import plots

    out = explorer(small, plots.explorer_figure(small), small_frames, live=False)
    html = out.html
    assert html.startswith('<div class="labkit-explorer">')
    data = _payload(html)
    g = small.grid
    assert data["sizes"] == [len(g.tau_s), len(g.T_s), len(g.fits)]
    assert len(data["frames"]) == len(g) == len(small_frames)
    for (layer, texts), frame in zip(data["frames"], small_frames):
        assert texts == list(explorer_readouts(frame).values())
    assert data["first"] == g.index(g.lab)
    own = explorer_readouts(small_frames[g.index(g.lab)])
    for key in ("K", "c0", "zp", "zb", "peak"):  # the page before any script runs, and its printed copy
        assert html.count(f'<li data-readout="{key}">{own[key]}</li>') == 2
    values = dict(re.findall(r'data-name="(\w+)" min="0" max="\d+" step="1" value="(\d+)"', html))
    assert values == {"tau": str(g.tau_s.index(g.lab.tau_s)), "T": str(g.T_s.index(g.lab.T_s)), "fit": "0"}
    # nothing to fetch: the only URL is the SVG namespace (a name, not a request)
    assert set(re.findall(r"https?://[^\s\"'<>]+", html)) == {"http://www.w3.org/2000/svg"}
    assert out.widget is None and "text/html" in out._repr_mimebundle_()
    again = explorer(small, plots.explorer_figure(small), small_frames, live=False)
    assert again.html == html, "the same frames give another page"


def test_each_frame_draws_a_figure_of_its_own(small, small_frames):
    from labkit import plots

    fig = plots.explorer_figure(small)
    svgs = [fig.svg(f) for f in small_frames[:4]]
    for s in svgs:
        root = ET.fromstring(s)  # well-formed SVG
        assert root.get("viewBox") == f"0 0 {int(fig.width_px * 10)} {int(round(fig.height_px * 10))}"
        assert not re.search(r"(?<![\d.])-0(?![\d.])", s), "a negative zero in the figure"
    layers = {fig.layer(f) for f in small_frames}
    assert len(layers) == len(small_frames)


def test_the_output_carries_the_live_view_and_the_page(lab, small, small_frames):
    from labkit import plots

    pytest.importorskip("ipywidgets")
    out = explorer(small, plots.explorer_figure(small), small_frames)
    bundle = out._repr_mimebundle_()
    assert {"text/plain", "text/html", "application/vnd.jupyter.widget-view+json"} <= set(bundle)
    assert bundle["text/plain"].endswith("K = 111.40 1/s")
    assert out.widget._dom_classes == ("labkit-explorer",)
    rows, view = out.widget.children
    sliders = {row.children[1]: row.children[0] for row in rows.children}
    tau_slider, tau_text = next((s, t) for s, t in sliders.items() if t.value.startswith("τ"))
    g = small.grid
    tau_slider.value = g.tau_s.index(0.050)  # as a move in JupyterLab does
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)
        K = lab.with_values(tau=0.050).outer.K_break
    assert tau_text.value == "τ = 50 ms"
    assert f'<li data-readout="K">K = {display.number(K, "K")}</li>' in view.value
