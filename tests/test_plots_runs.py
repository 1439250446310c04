"""labkit.plots.runs: chapters 6 and 7's figures draw what they claim, legends off the data, readable styles."""

from __future__ import annotations

import numpy as np
import pytest

import re
from pathlib import Path

from labkit import Lab, display
from labkit.rig import Switches
from labkit.verdict import TOLERANCE, evidence

NAMES = Switches.names()
DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def part_a(configured_lab):
    return configured_lab.part_a


def _legend_above(fig, ax) -> bool:
    """The legend's box lies above the axes' box, so that it cannot cover a curve."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return ax.get_legend().get_window_extent(r).y0 >= ax.get_window_extent(r).y1 - 1.0


def _zoom_ends_at_the_first_step(part, zoom):
    """The middle panel runs from the first set-point step to 1.5 settling times after it, before the next step."""
    t = zoom.get_lines()[0].get_xdata()
    first, second = part.steps.experiment[:2]
    assert t[0] == pytest.approx(first.t_step_s) and t[-1] < second.t_step_s  # the next step is not in the zoom
    assert t[-1] <= first.t_step_s + 1.5 * first.settling_time_s + 1e-9


def _differences_are_against(reference, panel, models):
    """The bottom panel: each simulation minus the reference (the run), over the whole run, on a symlog scale."""
    lines = panel.get_lines()[:len(models)]
    assert [ln.get_label() for ln in lines] == list(models)
    for line, model in zip(lines, models.values()):
        np.testing.assert_allclose(line.get_ydata(), np.asarray(model) - np.asarray(reference))
    assert panel.get_yscale() == "symlog"


def test_the_overlay_of_part_a_keeps_its_legend_off_the_data_and_shows_the_run_apart_from_the_rig(part_a):
    import matplotlib.pyplot as plt
    from labkit import plots

    fig = plots.run_overlay(part_a)
    top, zoom, diff = fig.axes
    assert tuple(fig.get_size_inches()) == plots.OVERLAY_SIZE
    assert _legend_above(fig, top) and zoom.get_legend() is None and diff.get_legend() is None
    labels = [line.get_label() for line in top.get_lines()]
    assert labels == ["set point", f"run ({part_a.config.run_file.name})", "linear simulation", "virtual rig"]
    np.testing.assert_array_equal(top.get_lines()[2].get_ydata(), part_a.linear.output_counts)
    _zoom_ends_at_the_first_step(part_a, zoom)
    _differences_are_against(part_a.run.data["output_counts"].to_numpy(), diff,
                             {"linear simulation": part_a.linear.output_counts, "virtual rig": part_a.virtual})
    assert all(ax.get_xlabel() == "time (s)" for ax in fig.axes)
    plt.close(fig)


def test_the_overlay_of_part_b_shows_the_run_and_the_three_models(part_b):
    import matplotlib.pyplot as plt
    from labkit import plots

    fig = plots.run_overlay(part_b, design_plant=True)
    top, zoom, diff = fig.axes
    labels = [ln.get_label() for ln in top.get_lines()]
    assert labels == ["set point", "run (B_VIRTUAL.M)", "linear, Part B's plant", "linear, design plant", "virtual rig"]
    np.testing.assert_array_equal(top.get_lines()[1].get_ydata(), part_b.run.data["output_counts"].to_numpy())
    np.testing.assert_array_equal(top.get_lines()[3].get_ydata(), part_b.linear_design_plant.output_counts)
    _zoom_ends_at_the_first_step(part_b, zoom)
    _differences_are_against(part_b.run.data["output_counts"].to_numpy(), diff,
                             {"linear, Part B's plant": part_b.linear.output_counts,
                              "linear, design plant": part_b.linear_design_plant.output_counts,
                              "virtual rig": part_b.virtual})
    assert _legend_above(fig, top) and zoom.get_legend() is None
    plt.close(fig)


def test_the_evidence_draws_the_fitted_slopes_and_the_accepted_band(part_a):
    import matplotlib.pyplot as plt
    from labkit import plots

    ev = evidence(part_a.run, part_a.lab.controller)
    fig = plots.verdict_evidence(part_a)
    for ax, slope in zip(fig.axes, (ev.gain_error, ev.two_K_error)):
        assert _legend_above(fig, ax)
        fitted = next(line for line in ax.get_lines() if line.get_label().startswith("fitted"))
        x, y = fitted.get_data()
        assert (y[1] - y[0]) / (x[1] - x[0]) == pytest.approx(slope)
        band = ax.collections[0].get_paths()[0].vertices
        assert np.abs(band[:, 1]).max() == pytest.approx(TOLERANCE * np.abs(x).max())
        legend = [t.get_text() for t in ax.get_legend().get_texts()]
        assert not any(re.search(r"-\d", t) for t in legend), legend  # the equations' minus sign, "−"
        assert ax.get_ylabel() == "residual d(k) (PWM units)"
    assert re.fullmatch(r"fitted: δc = [+\u2212]\d\.\d+ %", fig.axes[0].get_legend().get_texts()[-1].get_text())
    plt.close(fig)


def test_the_evidence_draws_no_slope_where_the_run_has_another_shape(part_a):
    """The fitted δc and δK assume the design's zero and a2: against a design for another τ (a2 is far off) the
    figure shows the samples alone, no number from a model the run does not fit."""
    import matplotlib.pyplot as plt

    from labkit import plots

    other = part_a.lab.with_values(tau=0.030).part_a
    assert not other.verdict.shape_matches
    fig = plots.verdict_evidence(other)
    for ax in fig.axes:
        labels = [line.get_label() for line in ax.get_lines()]
        assert labels and not any(label.startswith("fitted") for label in labels) and not ax.collections
    plt.close(fig)


def test_before_the_session_the_overlay_sets_the_linear_model_against_the_prediction(lab_toml):
    import matplotlib.pyplot as plt
    from labkit import plots

    lab = lab_toml(design={"step_file": DATA / "ROT445.M", "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
                   part_a={"run_file": "A_MINE.M", "arm_mm": 445},
                   part_b={"run_file": "B_MINE.M", "step_file": DATA / "ROT335.M", "arm_mm": 335})
    part = Lab.load(lab).part_a
    fig = plots.run_overlay(part)
    top, _, diff = fig.axes
    assert [ln.get_label() for ln in top.get_lines()] == ["set point", "linear simulation", "virtual rig"]
    _differences_are_against(part.virtual, diff, {"linear simulation": part.linear.output_counts})
    plt.close(fig)


def _gaps(linear, full, alone):
    from labkit.rig import GapShares

    alone = dict(zip(NAMES, alone))
    share = {n: (linear - a) / (linear - full) for n, a in alone.items()}
    return GapShares(names=NAMES, linear_rms_counts=linear, full_rms_counts=full, alone_rms_counts=alone,
                     share=share, without_rms_counts={n: full for n in NAMES}, full_output_counts=np.zeros(2),
                     slip_phase_counts=0.0)


def test_the_gap_bars_show_negative_shares_grey_and_label_every_bar():
    import matplotlib.pyplot as plt
    from matplotlib.colors import to_hex
    from labkit import plots

    gs = _gaps(243.3, 59.2, [41.6, 247.0, 244.6, 240.6, 243.3, 243.4, 243.3, 247.5])  # a share past 100 %
    labels = {n: n.replace("_", " ") for n in NAMES}
    fig = plots.gap_share_bars(gs, labels)
    ax = fig.axes[0]
    bars = ax.patches
    order = gs.order
    assert [t.get_text() for t in ax.get_yticklabels()] == [labels[n] for n in order]
    for bar, n in zip(bars, order):
        assert bar.get_width() == pytest.approx(100 * gs.share[n])
        grey = to_hex(bar.get_facecolor()) == plots.COLORS["setpoint"]
        assert grey == (gs.share[n] <= 0)
    texts = {t.get_text() for t in ax.texts}
    # every bar's share as the table writes it, with the minus sign of the equations
    assert {display.Number(value=gs.share[n], format=display.SHARE).bare.replace("-", "\u2212") for n in order} <= texts
    assert not any(t.startswith("-") for t in texts)
    lo, hi = ax.get_xlim()
    assert lo < 100 * min(gs.share.values()) and hi > 100 * max(gs.share.values()) > 100
    plt.close(fig)


def test_the_gap_bars_say_so_when_there_is_no_gap_to_share():
    import matplotlib.pyplot as plt
    from labkit import plots

    gs = _gaps(10.0, 12.0, [11.0] * len(NAMES))
    fig = plots.gap_share_bars(gs, {})
    ax = fig.axes[0]
    assert not ax.patches and any("no gap to share" in t.get_text() for t in ax.texts)
    plt.close(fig)


@pytest.fixture(scope="module")
def part_b(configured_lab):
    return configured_lab.part_b


@pytest.mark.parametrize("n", [1, 2, 4, 6])
def test_family_styles_are_all_different(n):
    from labkit import plots

    styles = plots.family_styles(n)
    assert len(styles) == n
    for key in ("color", "marker", "linestyle"):
        values = [str(s[key]) for s in styles]
        assert len(set(values)) == n, f"{key} repeats: {values}"


def test_family_styles_refuse_too_many():
    from labkit import plots

    with pytest.raises(ValueError, match="1 to 6 curves, got 7"):
        plots.family_styles(7)


def test_robustness_sweep_plots_every_run(part_b):
    import matplotlib.pyplot as plt
    from labkit import plots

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


def test_robustness_sweep_marks_runs_that_never_settle(part_b):
    """A run without a settling time is a cross on the lower panel, not a silent gap."""
    import matplotlib.pyplot as plt
    from labkit import plots

    from dataclasses import replace

    from labkit.metrics import StepMetrics

    s = part_b.robustness
    steps = [list(row) for row in s.steps[0]]
    m = steps[2][1][0]
    steps[2][1] = (StepMetrics(rise_time_s=m.rise_time_s, settling_time_s=None, overshoot_pct=m.overshoot_pct,
                               steady_state_error_counts=m.steady_state_error_counts, t_step_s=m.t_step_s,
                               setpoint_from_counts=m.setpoint_from_counts,
                               setpoint_to_counts=m.setpoint_to_counts), *steps[2][1][1:])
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
