"""labkit.plots: the chapters' figures are readable at page width, complete and inside their canvas."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.lines import Line2D  # noqa: E402
from matplotlib.patches import Rectangle  # noqa: E402
from matplotlib.text import Text  # noqa: E402

from labkit import Lab, plots  # noqa: E402
from labkit.design import outer_loop, ragazzini  # noqa: E402
from labkit.locus import root_locus  # noqa: E402
from labkit.plant import velocity_plant  # noqa: E402
import itertools
from labkit import display, plots  # noqa: E402
from labkit.config import DEFAULT_LAB  # noqa: E402
from labkit.lab import Lab  # noqa: E402


def _texts(fig) -> list[Text]:
    """Every text a figure draws: labels, legends, annotations, and the tick labels inside the axes' limits."""
    ticks, drawn = set(), []
    for ax in fig.axes:
        for axis, (lo, hi) in ((ax.xaxis, sorted(ax.get_xlim())), (ax.yaxis, sorted(ax.get_ylim()))):
            for tick in axis.get_major_ticks():
                ticks.add(id(tick.label1))
                if lo - 1e-9 * (hi - lo) <= tick.get_loc() <= hi + 1e-9 * (hi - lo):
                    drawn.append(tick.label1)
    drawn += [t for t in fig.findobj(Text) if id(t) not in ticks]
    return [t for t in drawn if t.get_visible() and t.get_text().strip()]


def _outside(fig) -> list[str]:
    """Texts that reach beyond the figure's canvas (clipped when saved)."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    box = fig.bbox
    out = []
    for t in _texts(fig):
        bb = t.get_window_extent(r)
        if bb.x0 < box.x0 - 0.5 or bb.y0 < box.y0 - 0.5 or bb.x1 > box.x1 + 0.5 or bb.y1 > box.y1 + 0.5:
            out.append(t.get_text())
    return out


# --- chapters 4-5: the root locus, the block diagram, the linear simulation and its drive

def _loop(A, B, T, tau, gear=38.4):
    return root_locus(outer_loop(ragazzini(velocity_plant(A, B, T), tau), gear))


LOCI = {
    "report": (11667.0, 0.143, 0.008, 0.041),
    "fast": (11686.0, 0.1039, 0.005, 0.030),
    "slow": (11713.0, 0.0818, 0.010, 0.120),
    "coarse": (11667.0, 0.143, 0.05, 0.05),
    "minus one first": (11667.0, 0.143, 1.0, 0.5),  # a real pole leaves the unit circle first, at -1
}


@pytest.fixture(scope="module", params=sorted(LOCI))
def locus_figure(request):
    loc = _loop(*LOCI[request.param])
    fig = plots.root_locus(loc)
    fig.canvas.draw()
    yield loc, fig
    plt.close(fig)


def test_locus_legend_names_one_zero_and_sits_off_the_data(locus_figure):
    loc, fig = locus_figure
    legend = fig.legends[0]
    labels = [t.get_text() for t in legend.get_texts()]
    assert "open-loop zero" in labels and not any("zeros" in x for x in labels)
    r = fig.canvas.get_renderer()
    box = legend.get_window_extent(r)
    for ax in fig.axes:
        assert not box.overlaps(ax.get_window_extent(r)), "the legend covers an axes"


def test_locus_lettering_stays_on_the_canvas(locus_figure):
    _, fig = locus_figure
    assert _outside(fig) == []
    assert min(t.get_fontsize() for t in _texts(fig)) >= plots.FONT_PT


def test_locus_panels_scale_both_axes_alike(locus_figure):
    _, fig = locus_figure
    for ax in fig.axes:
        bb = ax.get_window_extent()
        (x0, x1), (y0, y1) = ax.get_xlim(), ax.get_ylim()
        assert (x1 - x0) / bb.width == pytest.approx((y1 - y0) / bb.height, rel=1e-6)


def test_locus_is_drawn_whole_and_exactly(locus_figure):
    loc, fig = locus_figure
    whole, near = fig.axes
    lines = [ln for ln in whole.get_lines() if ln.get_color() == plots.COLORS["linear"]]
    z = [np.asarray(ln.get_xdata(), float) + 1j * np.asarray(ln.get_ydata(), float) for ln in lines]
    circles = [p for p in z if p.size > 100]
    assert len(circles) == 1 and np.allclose(np.abs(circles[0] - loc.zero), loc.radius, rtol=1e-12)
    segments = sorted((p.real.min(), p.real.max()) for p in z if p.size == 2 and np.all(p.imag == 0))
    assert segments[0] == (pytest.approx(whole.get_xlim()[0]), pytest.approx(loc.zero))  # from the edge to the zero
    assert segments[1] == (pytest.approx(loc.poles[1]), pytest.approx(1.0))
    x0, x1 = whole.get_xlim()
    y0, y1 = whole.get_ylim()
    for p in (loc.z_reentry, loc.zero, loc.z_break, 1.0, loc.z_limit, loc.zero + 1j * loc.radius):
        assert x0 < complex(p).real < x1 and y0 < complex(p).imag < y1
    nx0, nx1 = near.get_xlim()
    assert nx0 < loc.poles[1] < loc.z_break < 1.0 < nx1


@pytest.fixture(scope="module")
def diagram():
    fig = plots.block_diagram()
    fig.canvas.draw()
    yield fig
    plt.close(fig)


def test_diagram_is_page_wide_and_lettered_at_body_size(diagram):
    assert tuple(diagram.get_size_inches()) == pytest.approx((6.7, plots.DIAGRAM_SIZE[1]))
    assert diagram.dpi == plots.DPI
    sizes = [t.get_fontsize() for t in _texts(diagram)]
    assert len(sizes) >= 20 and min(sizes) >= plots.FONT_PT
    assert _outside(diagram) == []


def test_every_diagram_label_fits_its_box(diagram):
    r = diagram.canvas.get_renderer()
    boxes = [p.get_window_extent(r) for p in diagram.findobj(Rectangle) if p.get_gid() == "block"]
    labels = [t for t in _texts(diagram) if t.get_gid() == "block-label"]
    assert len(boxes) == len(labels) == 8
    for t in labels:
        bb = t.get_window_extent(r)
        home = [b for b in boxes if b.contains(*bb.get_points().mean(axis=0))]
        assert len(home) == 1, t.get_text()
        b = home[0]
        assert b.x0 + 3 <= bb.x0 and bb.x1 <= b.x1 - 3 and b.y0 + 2 <= bb.y0 and bb.y1 <= b.y1 - 2, t.get_text()


def test_no_two_diagram_labels_overlap(diagram):
    r = diagram.canvas.get_renderer()
    boxes = [(t.get_text(), t.get_window_extent(r)) for t in _texts(diagram)]
    for i, (a, ba) in enumerate(boxes):
        for b, bb in boxes[i + 1:]:
            assert not ba.overlaps(bb), (a, b)


@pytest.fixture(scope="module")
def lab():
    return Lab.load()


def test_linear_and_demand_figures(lab):
    fig = plots.linear_simulation(lab.linear)
    assert _outside(fig) == []
    assert {t.get_text() for t in fig.axes[0].get_legend().get_texts()} == {"set point", "linear simulation"}
    plt.close(fig)
    fig = plots.drive_demand(lab.demand)
    assert _outside(fig) == []
    top, zoom = fig.axes
    limits = {ln.get_ydata()[0] for ln in top.get_lines() if isinstance(ln, Line2D) and len(set(ln.get_ydata())) == 1}
    assert limits == {126, -126}
    big = lab.demand.largest
    assert zoom.get_xlim()[0] <= big.t_step_s <= zoom.get_xlim()[1]
    assert zoom.get_ylim()[1] >= big.peak_pwm
    plt.close(fig)

@pytest.fixture(scope="module")
def shipped():
    return Lab.load(DEFAULT_LAB)


# --- chapters 0-2: the rig, the step test and its fits, the discrete plant
from labkit.plant import velocity_plant, velocity_step  # noqa: E402


def _text_boxes(fig):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return [(t, t.get_window_extent(r)) for ax in fig.axes for t in ax.texts if t.get_text().strip()]


def test_rig_schematic_lettering_is_12_pt_and_nothing_collides(shipped):
    v, s = display.values(shipped), display.scales()
    fig = plots.rig_schematic(v.gear, v.T, s.counts_per_rev, s.pwm_full, s.volts_full)
    try:
        boxes = _text_boxes(fig)
        assert len(boxes) >= 12
        assert all(t.get_fontsize() >= plots.FONT_PT for t, _ in boxes)
        page = fig.bbox
        for t, b in boxes:  # on the figure
            assert page.x0 <= b.x0 and b.x1 <= page.x1 and page.y0 <= b.y0 and b.y1 <= page.y1, t.get_text()
        for (t1, b1), (t2, b2) in itertools.combinations(boxes, 2):
            assert not b1.overlaps(b2), (t1.get_text(), t2.get_text())
        r = fig.canvas.get_renderer()
        patches = {p.get_gid(): p.get_window_extent(r) for p in fig.axes[0].patches if p.get_gid()}
        labelled = [(t, b) for t, b in boxes if t.get_gid() in patches]
        assert len(labelled) == len(patches) == 6  # computer, amplifier, motor, two encoders, gearbox
        for t, b in labelled:  # each box's label inside its box
            box = patches[t.get_gid()]
            assert box.x0 < b.x0 and b.x1 < box.x1 and box.y0 < b.y0 and b.y1 < box.y1, t.get_text()
        shown = " ".join(t.get_text() for t, _ in boxes)
        assert shown.count("8192 counts/rev") == 2 and "38.4 : 1" in shown and "T = 8 ms" in shown
    finally:
        plt.close(fig)


def test_step_test_fits_has_a_residual_panel_per_model(shipped, tmp_path):
    fig = plots.step_test_fits(shipped.step, shipped.fits)
    try:
        top, *res = fig.axes
        assert len(res) == 2
        labels = top.get_legend_handles_labels()[1]
        assert labels == ["logged speed", "graphical reading", "least squares, as logged"]
        styles = {ln.get_label(): (ln.get_color(), ln.get_linestyle()) for ln in top.get_lines()}
        assert len(set(styles.values())) == 3  # each model its own colour and line style
        for ax in res:
            low, high = ax.get_ylim()
            assert low == -high and high > 0
        lsq = next(ln for ln in top.get_lines() if ln.get_label().startswith("least squares"))
        from labkit.fit import first_order_logged_speed

        f = shipped.fits["lsq"]
        t, y = lsq.get_data()
        T = shipped.step.sample_time_s
        np.testing.assert_allclose(y, first_order_logged_speed(t - f.t0_s, f.A_counts_per_s_per_V, f.B_s, T),
                                   rtol=1e-9)
    finally:
        plt.close(fig)
    given = plots.step_test_fits(shipped.step, shipped.fits, given=(11667.0, 0.143))
    assert len(given.axes) == 4
    plt.close(given)
    alone = plots.step_test_fits(None, {}, given=(11667.0, 0.143))
    assert len(alone.axes) == 1
    plt.close(alone)


def test_pole_zero_maps_show_every_marker_apart(shipped):
    fig = plots.pole_zero_maps(shipped.plant)
    try:
        main, near1, near_m1 = fig.axes
        p = shipped.plant
        for ax, points in ((near1, [1.0, p.a]), (near_m1, [-p.z1, -1.0])):
            x0, x1 = ax.get_xlim()
            assert all(x0 < x < x1 for x in points)
            fig.canvas.draw()
            px = ax.transData.transform([(x, 0.0) for x in points])[:, 0]
            assert abs(px[1] - px[0]) > 20  # pixels: more than a marker apart
        assert fig.legends and not main.get_legend()  # the legend is the figure's, above the axes
        legend_box = fig.legends[0].get_window_extent()
        for ax in fig.axes:
            assert not legend_box.overlaps(ax.get_window_extent())
    finally:
        plt.close(fig)


def test_velocity_plant_step_draws_both_panels():
    fig = plots.velocity_plant_step(velocity_step(velocity_plant(11667.0, 0.143, 0.008)))
    try:
        assert len(fig.axes) == 2 and fig.legends
        assert all(t.get_fontsize() >= plots.FONT_PT for ax in fig.axes for t in ax.get_xticklabels())
    finally:
        plt.close(fig)


def _legend_above(fig, ax) -> bool:
    """The legend's box lies above the axes' box (so it cannot cover a curve)."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return ax.get_legend().get_window_extent(r).y0 >= ax.get_window_extent(r).y1 - 1.0


# --- chapter 7: Part B


@pytest.fixture(scope="module")
def part_b():
    return Lab.load().part_b


@pytest.mark.parametrize("n", [1, 2, 4, 6])
def test_family_styles_are_all_different(n):
    styles = plots.family_styles(n)
    assert len(styles) == n
    for key in ("color", "marker", "linestyle"):
        values = [str(s[key]) for s in styles]
        assert len(set(values)) == n, f"{key} repeats: {values}"


def test_family_styles_refuse_too_many():
    with pytest.raises(ValueError, match="1 to 6 curves, got 7"):
        plots.family_styles(7)


def test_robustness_sweep_plots_every_run(part_b):
    s = part_b.robustness
    fig = plots.robustness_sweep(s, part_b.arm_mm)
    top, bottom = fig.axes
    curves = [ln for ln in top.get_lines() if ln.get_marker() not in (None, "None", "")]
    assert len(curves) == len(s.play_factors)
    assert sum(len(ln.get_xdata()) for ln in curves) == s.n_runs  # every run of the sweep is a point
    np.testing.assert_allclose(sorted(np.concatenate([ln.get_ydata() for ln in curves])),
                               sorted(s.overshoot_counts[0].ravel()))
    assert len({str(ln.get_color()) for ln in curves}) == len(curves)
    assert _legend_above(fig, top)
    plt.close(fig)


def test_arm_overlay_shows_the_run_and_the_three_models(part_b):
    fig = plots.arm_overlay(part_b)
    top, zoom = fig.axes
    labels = [ln.get_label() for ln in top.get_lines()]
    assert labels == ["set point", "run (B_VIRTUAL.M)", "linear, Part B's plant", "linear, design plant", "virtual rig"]
    np.testing.assert_array_equal(top.get_lines()[1].get_ydata(), part_b.run.data["output_counts"].to_numpy())
    np.testing.assert_array_equal(top.get_lines()[3].get_ydata(), part_b.linear_design_plant.output_counts)
    first = part_b.steps.experiment[0]
    assert zoom.get_lines()[1].get_xdata()[-1] <= first.t_step_s + 1.5 * first.settling_time_s + 1e-9
    assert _legend_above(fig, top)
    plt.close(fig)


def test_robustness_sweep_marks_runs_that_never_settle(part_b):
    """A run without a settling time is a cross on the lower panel, not a silent gap."""
    from dataclasses import replace

    from labkit.metrics import StepMetrics

    s = part_b.robustness
    steps = [list(row) for row in s.steps[0]]
    m = steps[2][1][0]
    steps[2][1] = (StepMetrics(m.rise_time_s, None, m.overshoot_pct, m.steady_state_error_counts, m.t_step_s,
                               m.setpoint_from_counts, m.setpoint_to_counts), *steps[2][1][1:])
    broken = replace(s, steps=(tuple(tuple(r) for r in steps),))
    fig = plots.robustness_sweep(broken, part_b.arm_mm)
    bottom = fig.axes[1]
    crosses = [ln for ln in bottom.get_lines() if ln.get_marker() == "x" and len(ln.get_xdata())]
    assert len(crosses) == 1 and len(crosses[0].get_xdata()) == 1
    assert crosses[0].get_color() == plots.family_styles(len(s.play_factors))[2]["color"]
    assert "does not settle" in [t.get_text() for t in bottom.get_legend().get_texts()]
    plt.close(fig)
    fig = plots.robustness_sweep(s, part_b.arm_mm)  # every run settles: no cross, no such legend entry
    assert fig.axes[1].get_legend() is None
    plt.close(fig)
