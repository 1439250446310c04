"""Chapter 6's figures (labkit.plots, section "chapter 6"): what they draw, legends off the data, page width.

Kept apart from tests/test_plots.py, which chapter 7's work adds at the same time.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
import pytest  # noqa: E402
from matplotlib.colors import to_hex  # noqa: E402

from labkit import Lab, display, plots  # noqa: E402
from labkit.rig import GapShares, Switches  # noqa: E402
from labkit.verdict import TOLERANCE, evidence  # noqa: E402

NAMES = Switches.names()


@pytest.fixture(scope="module")
def part_a():
    return Lab.load().part_a


def _above(fig, ax) -> bool:
    """The legend's box lies above the axes' box, so that it cannot cover a curve."""
    fig.canvas.draw()
    r = fig.canvas.get_renderer()
    return ax.get_legend().get_window_extent(r).y0 >= ax.get_window_extent(r).y1 - 1.0


def test_the_overlay_keeps_its_legend_off_the_data_and_zooms_on_the_first_step(part_a):
    fig = plots.part_overlay(part_a)
    top, zoom = fig.axes
    assert tuple(fig.get_size_inches()) == plots.FIGSIZE_TALL
    assert _above(fig, top) and zoom.get_legend() is None
    labels = [line.get_label() for line in top.get_lines()]
    assert labels == ["set point", f"run ({part_a.config.run_file.name})", "linear simulation", "virtual rig"]
    t = zoom.get_lines()[0].get_xdata()
    first, second = part_a.step_measures()[:2]
    assert t[0] == pytest.approx(first.t_step_s) and t[-1] < second.t_step_s  # the next step is not in the zoom
    plt.close(fig)


def test_the_evidence_draws_the_fitted_slopes_and_the_accepted_band(part_a):
    ev = evidence(part_a.run, part_a.lab.controller)
    fig = plots.verdict_evidence(part_a)
    for ax, slope in zip(fig.axes, (ev.gain_error, ev.two_K_error)):
        assert _above(fig, ax)
        fitted = next(line for line in ax.get_lines() if line.get_label().startswith("fitted"))
        x, y = fitted.get_data()
        assert (y[1] - y[0]) / (x[1] - x[0]) == pytest.approx(slope)
        band = ax.collections[0].get_paths()[0].vertices
        assert np.abs(band[:, 1]).max() == pytest.approx(TOLERANCE * np.abs(x).max())
    plt.close(fig)


def _gaps(linear, full, alone):
    alone = dict(zip(NAMES, alone))
    share = {n: (linear - a) / (linear - full) for n, a in alone.items()}
    return GapShares(NAMES, linear, full, alone, share, {n: full for n in NAMES}, np.zeros(2), 0.0)


def test_the_gap_bars_show_negative_shares_grey_and_label_every_bar():
    gs = _gaps(243.3, 59.2, [41.6, 247.0, 244.6, 240.6, 243.3, 243.4, 243.3, 247.5])  # a share past 100 %
    fig = plots.gap_share_bars(gs)
    ax = fig.axes[0]
    bars = ax.patches
    order = display.gap_order(gs)
    assert [t.get_text() for t in ax.get_yticklabels()] == [display.SWITCH_LABELS[n] for n in order]
    for bar, n in zip(bars, order):
        assert bar.get_width() == pytest.approx(100 * gs.share[n])
        grey = to_hex(bar.get_facecolor()) == plots.COLORS["setpoint"]
        assert grey == (gs.share[n] <= 0)
    texts = {t.get_text() for t in ax.texts}
    assert {display.Number(gs.share[n], display.SHARE).bare for n in order} <= texts
    lo, hi = ax.get_xlim()
    assert lo < 100 * min(gs.share.values()) and hi > 100 * max(gs.share.values()) > 100
    plt.close(fig)


def test_the_gap_bars_say_so_when_there_is_no_gap_to_share():
    gs = _gaps(10.0, 12.0, [11.0] * len(NAMES))
    fig = plots.gap_share_bars(gs)
    ax = fig.axes[0]
    assert not ax.patches and any("no gap to share" in t.get_text() for t in ax.texts)
    plt.close(fig)
