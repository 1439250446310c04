"""labkit.plots: the chapters' figures are readable at page width, complete and inside their canvas."""

from __future__ import annotations

import numpy as np
import pytest

from labkit import Lab
from labkit.design import outer_loop, ragazzini
from labkit.locus import root_locus
from labkit.plant import velocity_plant


def _texts(fig) -> list[Text]:
    """Every text a figure draws: labels, legends, annotations, and the tick labels inside the axes' limits."""
    from matplotlib.text import Text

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
    import matplotlib.pyplot as plt
    from labkit import plots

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
    from labkit import plots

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
    from labkit import plots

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
    import matplotlib.pyplot as plt
    from labkit import plots

    fig = plots.block_diagram()
    fig.canvas.draw()
    yield fig
    plt.close(fig)


def test_diagram_is_page_wide_and_lettered_at_body_size(diagram):
    from labkit import plots

    assert tuple(diagram.get_size_inches()) == pytest.approx((6.7, plots.DIAGRAM_SIZE[1]))
    assert diagram.dpi == plots.DPI
    sizes = [t.get_fontsize() for t in _texts(diagram)]
    assert len(sizes) >= 20 and min(sizes) >= plots.FONT_PT
    assert _outside(diagram) == []


def _outline(artist) -> np.ndarray:
    """The points of a drawn outline, pixels (a patch's path or a line's vertices)."""
    from matplotlib.lines import Line2D

    if isinstance(artist, Line2D):
        return artist.get_transform().transform(artist.get_xydata())
    return artist.get_transform().transform(artist.get_path().vertices)


def _is_rectangle(points: np.ndarray) -> bool:
    """A closed path of horizontal and vertical steps along one rectangle's edges, through its four corners."""
    x0, y0 = points.min(axis=0)
    x1, y1 = points.max(axis=0)
    if not (x1 - x0 > 1 and y1 - y0 > 1 and np.allclose(points[0], points[-1])):
        return False
    steps = np.diff(points, axis=0)
    if not np.all(np.isclose(steps[:, 0], 0) | np.isclose(steps[:, 1], 0)):
        return False
    on_edge = np.isclose(points[:, 0], x0) | np.isclose(points[:, 0], x1) | np.isclose(points[:, 1], y0) \
        | np.isclose(points[:, 1], y1)
    corners = all(np.any(np.all(np.isclose(points, c), axis=1)) for c in ((x0, y0), (x0, y1), (x1, y0), (x1, y1)))
    return bool(on_edge.all() and corners)


def test_every_diagram_label_fits_its_box(diagram):
    r = diagram.canvas.get_renderer()
    outlines = diagram.findobj(lambda a: a.get_gid() == "block")  # patches or lines, whatever draws them
    assert all(_is_rectangle(_outline(a)) for a in outlines)  # each box one rectangular outline
    boxes = [a.get_window_extent(r) for a in outlines]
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
def lab(configured_lab):
    return configured_lab


def test_linear_and_demand_figures(lab):
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D
    from labkit import plots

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
