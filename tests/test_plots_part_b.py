"""labkit.plots: the chapters' figures draw what they claim, legends off the data, readable styles."""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402

from labkit import Lab, plots  # noqa: E402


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
