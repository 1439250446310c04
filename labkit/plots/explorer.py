"""Chapter 10: the explorer's figure, drawn as SVG in the book's style (no matplotlib per frame).

Four panels: the root locus near z = 1 with the breakaway point, the speed loop's step, the
position loop's response to one set-point step, and the drive that step asks for against the
rig's ±126 limit. Their axes are the same for every frame of an exploration (except the drive's
height, which follows the frame's peak), so that moving a slider moves the curves, not the axes.

The figure is split in two: a :attr:`ExplorerFigure.background` shared by every frame (axes,
ticks, labels, the unit circle, the set point) and one :meth:`ExplorerFigure.layer` per frame
(everything that depends on τ, T and the fit). :meth:`ExplorerFigure.svg` puts them together; the
live explorer shows that, and the static page keeps the background once and swaps the layers.
Sizes, fonts and colours are those of :mod:`labkit.plots.style`; coordinates are whole tenths of
a pixel at the book's page width.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from html import escape

import numpy as np

from labkit.plots.style import COLORS, DPI, FIGSIZE, FONT_PT, LINESTYLES
from labkit.units import PWM_LIMIT

__all__ = ["EXPLORER_LAYER_CLASS", "ExplorerFigure", "explorer_figure"]

#: The class of the SVG group that holds a frame's layer (the static page swaps its content).
EXPLORER_LAYER_CLASS = "labkit-explorer-layer"

_S = 10  # SVG units per pixel
_W_PX = FIGSIZE[0] * DPI  # the book's page width, 670 px
_FONT = FONT_PT * DPI / 72.0  # px: the body text's size, as in the matplotlib figures
_LINE = 1.4  # px, the style's line width
_DASH = {"-": None, "--": "6 3", "-.": "6 2 1.5 2", ":": "1.5 2.5"}
# the four panels: left edge, top edge (px); all are _PANEL_W by _PANEL_H
_PANEL_W, _PANEL_H = 245.0, 190.0
_LEFT = (70.0, 405.0)
_TOP = (38.0, 318.0)
_LEGEND_TOP = _TOP[1] + _PANEL_H + 68.0
_H_PX = _LEGEND_TOP + 2 * 1.5 * _FONT


def _u(px: float) -> int:
    """Pixels as whole SVG units."""
    return int(round(px * _S))


def _dash(kind: str) -> str:
    pattern = _DASH.get(LINESTYLES[kind])
    return "" if pattern is None else ' stroke-dasharray="' + " ".join(str(_u(float(x))) for x in pattern.split()) + '"'


def _stroke(kind: str, width: float = _LINE, dashed: bool = True) -> str:
    return f'fill="none" stroke="{COLORS[kind]}" stroke-width="{_u(width)}"' + (_dash(kind) if dashed else "")


def _numbers(values: list[int]) -> str:
    """Whole numbers for a path, spaces only where a sign does not already separate them."""
    out = []
    for v in values:
        out.append(str(v) if (v < 0 or not out) else " " + str(v))
    return "".join(out)


def _tick_text(v: float, step: float) -> str:
    decimals = 0
    while decimals < 6 and abs(step * 10**decimals - round(step * 10**decimals)) > 1e-6:
        decimals += 1
    text = f"{v:.{decimals}f}"
    if float(text) == 0.0:
        text = text.lstrip("-")
    return text.replace("-", "−")


def _nice_step(span: float, n: int) -> float:
    raw = span / n
    mag = 10.0 ** math.floor(math.log10(raw))
    return next(s * mag for s in (1.0, 2.0, 2.5, 5.0, 10.0) if s * mag >= raw * (1 - 1e-9))


@dataclass(frozen=True)
class _Panel:
    """A panel's box (px) and its data limits; maps data to whole SVG units."""

    left: float
    top: float
    xlim: tuple[float, float]
    ylim: tuple[float, float]

    def x(self, v):
        """Data x (a number or an array) as whole SVG units."""
        x0, x1 = self.xlim
        return np.rint((self.left + (np.asarray(v, dtype=float) - x0) / (x1 - x0) * _PANEL_W) * _S).astype(int)

    def y(self, v):
        """Data y (a number or an array) as whole SVG units."""
        y0, y1 = self.ylim
        return np.rint((self.top + (y1 - np.asarray(v, dtype=float)) / (y1 - y0) * _PANEL_H) * _S).astype(int)

    def line(self, xs, ys, attrs: str, min_px: float = 1.5) -> str:
        """A polyline through the points, thinned to the first point in every ``min_px`` pixels along x."""
        px, py = self.x(xs), self.y(ys)
        if px.size > 2 and min_px > 0:
            cell = (px - px[0]) // int(min_px * _S)
            keep = np.flatnonzero(np.diff(cell, prepend=cell[0] - 1) != 0)
            keep = np.union1d(keep, [px.size - 1])
            px, py = px[keep], py[keep]
        rel = np.column_stack([np.diff(px), np.diff(py)]).reshape(-1)
        return f'<path d="M{_numbers([int(px[0]), int(py[0])])}l{_numbers(rel.tolist())}" {attrs}/>'

    def stairs(self, xs, ys, attrs: str) -> str:
        """A signal held from one sample to the next (a polyline where the samples are under 2 px apart)."""
        px, py = self.x(xs), self.y(ys)
        if px.size > 1 and px[1] - px[0] < 2 * _S:
            return self.line(xs, ys, attrs)
        steps = "".join(f"h{dx}v{dy}" for dx, dy in zip(np.diff(px).tolist(), np.diff(py).tolist()))
        return f'<path d="M{_numbers([int(px[0]), int(py[0])])}{steps}" {attrs}/>'

    def hline(self, v: float, attrs: str) -> str:
        return f'<path d="M{self.x(self.xlim[0])} {self.y(v)}H{self.x(self.xlim[1])}" {attrs}/>'

    def frame_box(self) -> str:
        l, t = _u(self.left), _u(self.top)
        return (f'<path d="M{l} {t}v{_u(_PANEL_H)}h{_u(_PANEL_W)}" fill="none" stroke="black" '
                f'stroke-width="{_u(0.8)}"/>')


def _text(x: int, y: int, s: str, anchor: str = "middle", size: float = _FONT, extra: str = "") -> str:
    return f'<text x="{x}" y="{y}" font-size="{_u(size)}" text-anchor="{anchor}"{extra}>{escape(s)}</text>'


def _xticks(p: _Panel, ticks, step: float) -> str:
    out = []
    bottom = _u(p.top + _PANEL_H)
    for v in ticks:
        x = p.x(v)
        out.append(f'<path d="M{x} {bottom}v{_u(4)}" stroke="black" stroke-width="{_u(0.8)}"/>')
        out.append(_text(x, bottom + _u(4 + _FONT), _tick_text(v, step)))
    return "".join(out)


def _yticks(p: _Panel, ticks, step: float, grid: bool = True) -> str:
    out = []
    left = _u(p.left)
    for v in ticks:
        y = p.y(v)
        if grid:
            out.append(f'<path d="M{left} {y}h{_u(_PANEL_W)}" stroke="#b0b0b0" stroke-width="{_u(0.8)}" '
                       f'stroke-opacity="0.5"/>')
        out.append(f'<path d="M{left} {y}h{_u(-4)}" stroke="black" stroke-width="{_u(0.8)}"/>')
        out.append(_text(left - _u(7), y + _u(_FONT * 0.35), _tick_text(v, step), anchor="end"))
    return "".join(out)


def _ticks(lo: float, hi: float, n: int = 4) -> tuple[np.ndarray, float]:
    step = _nice_step(hi - lo, n)
    first = math.ceil(lo / step - 1e-9) * step
    return np.arange(first, hi + 1e-9 * (hi - lo), step), step


def _xgrid(p: _Panel, ticks) -> str:
    top = _u(p.top)
    return "".join(f'<path d="M{p.x(v)} {top}v{_u(_PANEL_H)}" stroke="#b0b0b0" stroke-width="{_u(0.8)}" '
                   f'stroke-opacity="0.5"/>' for v in ticks)


def _labels(p: _Panel, title: str, xlabel: str, ylabel: str) -> str:
    cx = _u(p.left + _PANEL_W / 2)
    cy = _u(p.top + _PANEL_H / 2)
    ylab_x = _u(p.left - 56)
    return (_text(cx, _u(p.top - 10), title)
            + _text(cx, _u(p.top + _PANEL_H + 8 + 2 * _FONT), xlabel)
            + _text(ylab_x, cy, ylabel, extra=f' transform="rotate(-90 {ylab_x} {cy})"'))


def _marker(p: _Panel, z: float, shape: str, color: str) -> str:
    x, y, r = p.x(z), p.y(0.0), _u(5)
    if shape == "x":
        return (f'<path d="M{x - r} {y - r}l{2 * r} {2 * r}m0 {-2 * r}l{-2 * r} {2 * r}" stroke="{color}" '
                f'stroke-width="{_u(2)}"/>')
    return f'<path d="M{x} {y - r}l{r} {r}l{-r} {r}l{-r} {-r}z" fill="{color}"/>'


def _legend() -> str:
    """Two rows below the panels: what each mark and line stands for."""
    line = f'stroke-width="{_u(_LINE)}" fill="none"'
    rows = [
        [(f'<path d="M0 0h{_u(24)}" stroke="{COLORS["linear"]}" stroke-width="{_u(2.2)}"/>', "root locus"),
         (f'<path d="M{_u(7)} {_u(-5)}l{_u(10)} {_u(10)}m0 {_u(-10)}l{_u(-10)} {_u(10)}" stroke="black" '
          f'stroke-width="{_u(2)}"/>', "open-loop poles"),
         (f'<path d="M{_u(12)} {_u(-5)}l{_u(5)} {_u(5)}l{_u(-5)} {_u(5)}l{_u(-5)} {_u(-5)}z" '
          f'fill="{COLORS["design"]}"/>', "breakaway point (K)")],
        [(f'<path d="M0 0h{_u(24)}" stroke="{COLORS["linear"]}" {line}{_dash("linear")}/>', "linear model"),
         (f'<path d="M0 0h{_u(24)}" stroke="{COLORS["setpoint"]}" {line}{_dash("setpoint")}/>',
          "first order (τ), set point"),
         (f'<path d="M0 0h{_u(24)}" stroke="{COLORS["experiment"]}" {line}{_dash("setpoint")}/>', "limit")],
    ]
    out = []
    for r, row in enumerate(rows):
        y = _u(_LEGEND_TOP + r * 1.5 * _FONT)
        x = _u(_LEFT[0] - 40)
        for mark, label in row:
            out.append(f'<g transform="translate({x} {y - _u(_FONT * 0.35)})">{mark}</g>')
            out.append(_text(x + _u(30), y, label, anchor="start"))
            x += _u(30 + 0.56 * _FONT * len(label) + 24)
    return "".join(out)


@dataclass(frozen=True)
class ExplorerFigure:
    """The explorer's figure for one exploration: a shared background and a layer per frame.

    Attributes
    ----------
    width_px, height_px : float
        Its size at the book's page width, px.
    background : str
        The SVG elements every frame shares.
    """

    width_px: float
    height_px: float
    background: str
    _locus: _Panel
    _speed: _Panel
    _position: _Panel
    _drive: _Panel

    def layer(self, frame) -> str:
        """The SVG elements of one frame (:class:`labkit.explore.Frame`): what its choice changes."""
        out = []
        loc, p = frame.locus, self._locus
        zp = loc.poles[1]
        # the circle about the zero, as far as it stays in the panel (it leaves through the top and bottom)
        half = p.ylim[1]
        reach = math.asin(min(1.0, half / loc.radius))
        theta = np.linspace(-reach, reach, 41)
        arc = loc.zero + loc.radius * np.exp(1j * theta)
        locus = _stroke("linear", 2.2, dashed=False)
        out.append(p.line(arc.real, arc.imag, locus, min_px=0.0))
        out.append(p.line([zp, 1.0], [0.0, 0.0], locus))
        out += [_marker(p, 1.0, "x", "black"), _marker(p, zp, "x", "black"),
                _marker(p, loc.z_break, "D", COLORS["design"])]
        s = self._speed
        t = np.linspace(0.0, s.xlim[1], 61)
        tau = frame.choice.tau_s
        out.append(s.line(t, -np.expm1(-t / tau), _stroke("setpoint")))
        out.append(s.line(frame.speed.time_s, frame.speed.speed_ratio, _stroke("linear"), min_px=1.0))
        q = self._position
        out.append(q.line(frame.step.time_s, frame.step.output_counts, _stroke("linear")))
        d = self._drive
        demand = frame.demand.demand_pwm
        top = 1.1 * max(float(np.max(demand)), frame.demand.limit_pwm)
        bottom = min(1.1 * float(np.min(demand)), -1.1 * frame.demand.limit_pwm)
        d = _Panel(d.left, d.top, d.xlim, (bottom, top))
        ticks, step = _ticks(bottom, top, 4)
        out.append(_yticks(d, ticks, step))
        for level in (frame.demand.limit_pwm, -frame.demand.limit_pwm):
            out.append(d.hline(level, f'stroke="{COLORS["experiment"]}" stroke-width="{_u(_LINE)}"'
                                      f' stroke-dasharray="{_u(1.5)} {_u(2.5)}"'))
        out.append(d.stairs(frame.demand.time_s, demand, _stroke("linear", dashed=False)))
        return "".join(out)

    def svg(self, frame) -> str:
        """The whole figure for one frame, as an ``<svg>`` element."""
        return (f'<svg xmlns="http://www.w3.org/2000/svg" viewBox="0 0 {_u(self.width_px)} {_u(self.height_px)}" '
                f'width="{self.width_px:g}" height="{self.height_px:g}" role="img" '
                f'font-family="DejaVu Sans, Bitstream Vera Sans, sans-serif" class="labkit-explorer-svg">'
                "<title>The root locus near z = 1, the speed loop's step, the position loop's step and its drive"
                f'</title>{self.background}<g class="{EXPLORER_LAYER_CLASS}">{self.layer(frame)}</g></svg>')


def explorer_figure(exploration) -> ExplorerFigure:
    """The figure of an exploration (:class:`labkit.explore.Exploration`): its fixed axes and background.

    The root locus's window holds every desired pole of the grid (zp = e^(−T/τ) is smallest for
    the largest T and the smallest τ) and z = 1, with both axes at the same scale; the time axes
    are the exploration's windows; the position axis holds the set-point step.

    Returns
    -------
    ExplorerFigure
    """
    g = exploration.grid
    zp_min = math.exp(-max(g.T_s) / min(g.tau_s))
    left = max(-1.0, zp_min - 0.08 * (1.0 - zp_min) - 0.02)
    right = 1.0 + 0.08 * (1.0 - left)
    half = (right - left) * _PANEL_H / _PANEL_W / 2
    locus = _Panel(_LEFT[0], _TOP[0], (left, right), (-half, half))
    speed = _Panel(_LEFT[1], _TOP[0], (0.0, exploration.speed_window_s), (0.0, 1.15))
    r = exploration.step_counts
    position = _Panel(_LEFT[0], _TOP[1], (0.0, exploration.position_window_s), (0.0, 1.15 * r))
    drive = _Panel(_LEFT[1], _TOP[1], (0.0, exploration.position_window_s), (-1.0, 1.0))
    out = ['<rect width="100%" height="100%" fill="white"/>']
    # the root locus: the unit circle's arc, the real axis, equal scales
    ticks, step = _ticks(left, right, 3)
    out.append(_xgrid(locus, ticks) + _xticks(locus, ticks, step))
    yt, ystep = _ticks(-half, half, 3)
    out.append(_yticks(locus, yt, ystep))
    reach = min(math.acos(max(-1.0, min(1.0, left))), math.asin(min(1.0, half)))  # the unit circle in the panel
    theta = np.linspace(-reach, reach, 61)
    out.append(locus.line(np.cos(theta), np.sin(theta), _stroke("setpoint", 0.8), min_px=0.0)
               + locus.hline(0.0, f'stroke="black" stroke-width="{_u(0.5)}"'))
    out.append(_labels(locus, "root locus near z = 1", "real part", "imaginary part"))
    # the speed loop's step
    ticks, step = _ticks(0.0, exploration.speed_window_s, 4)
    out.append(_xgrid(speed, ticks) + _xticks(speed, ticks, step))
    yt, ystep = _ticks(0.0, 1.0, 2)
    out.append(_yticks(speed, yt, ystep))
    out.append(_labels(speed, "speed loop: F(z), unit step", "time (s)", "speed / request"))
    # the position loop's step and its drive (the drive's height is the frame's)
    ticks, step = _ticks(0.0, exploration.position_window_s, 4)
    for p in (position, drive):
        out.append(_xgrid(p, ticks) + _xticks(p, ticks, step))
    yt, ystep = _ticks(0.0, r, 3)
    out.append(_yticks(position, yt, ystep))
    out.append(position.line([0.0, exploration.position_window_s], [r, r], _stroke("setpoint")))
    out.append(_labels(position, f"position loop: step of {r:.0f} counts", "time (s)", "output (counts)"))
    out.append(_labels(drive, f"its drive, and the limit ±{PWM_LIMIT}", "time (s)", "drive (PWM units)"))
    for p in (locus, speed, position, drive):
        out.append(p.frame_box())
    out.append(_legend())
    return ExplorerFigure(width_px=_W_PX, height_px=_H_PX, background="".join(out), _locus=locus, _speed=speed,
                          _position=position, _drive=drive)
