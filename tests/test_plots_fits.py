"""labkit.plots: the chapters' figures are readable (12 pt, nothing hidden, legends off the data)."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from labkit import display
from labkit.config import DEFAULT_LAB
from labkit.lab import Lab


@pytest.fixture(scope="module")
def shipped(shipped_lab):
    return shipped_lab


# --- chapters 0-2: the rig, the step test and its fits, the discrete plant
from labkit.plant import velocity_plant, velocity_step


def _text_boxes(fig):
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return [(t, t.get_window_extent(r)) for ax in fig.axes for t in ax.texts if t.get_text().strip()]


def test_rig_schematic_lettering_is_12_pt_and_nothing_collides(shipped):
    import matplotlib.pyplot as plt
    from labkit import plots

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
    import matplotlib.pyplot as plt
    from labkit import plots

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
    import matplotlib.pyplot as plt
    from labkit import plots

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
    import matplotlib.pyplot as plt
    from labkit import plots

    fig = plots.velocity_plant_step(velocity_step(velocity_plant(11667.0, 0.143, 0.008)))
    try:
        assert len(fig.axes) == 2 and fig.legends
        assert all(t.get_fontsize() >= plots.FONT_PT for ax in fig.axes for t in ax.get_xticklabels())
    finally:
        plt.close(fig)
