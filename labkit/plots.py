"""The workbook's one plotting style, and its figures.

One place for figure sizes, fonts and the colours that stand for experiment, linear
simulation and virtual rig in every chapter. Figures are sized so that, shown at the
book's page width (about 670 px), their lettering is no smaller than the body text
(16 px): 12 pt at 100 dpi. Legends go outside the axes, never on the data.

The functions below the style build the chapters' figures from labkit's results and
return a matplotlib Figure; :func:`labkit.display.figure` shows it in a notebook.
"""

from __future__ import annotations

from collections.abc import Iterable

import matplotlib.pyplot as plt
import numpy as np
from matplotlib import transforms

#: Colour of each kind of signal, the same in every figure of the book.
COLORS = {
    "experiment": "#d62728",  # measured on the rig (or the shipped virtual-rig files)
    "linear": "#1f77b4",  # linear (Simulink-equivalent) simulation
    "rig": "#2ca02c",  # the virtual rig, nonlinear model
    "fit": "#1f77b4",  # a fitted curve
    "setpoint": "#7f7f7f",  # set points, references
    "design": "#9467bd",  # design points (desired pole, breakaway point)
    "other": "#ff7f0e",  # a second variant in the same figure
}

#: Line style of each kind (so a grey-scale print still tells them apart).
LINESTYLES = {
    "experiment": "-",
    "linear": "--",
    "rig": "-.",
    "fit": "--",
    "setpoint": ":",
    "design": "-",
    "other": "-",
}

#: Figure sizes in inches (at :data:`DPI`, 6.7 in is the page width of the book, 670 px).
FIGSIZE = (6.7, 4.0)
FIGSIZE_TALL = (6.7, 6.0)
FIGSIZE_SQUARE = (6.7, 6.0)
DPI = 100
#: The smallest lettering, points: 12 pt at 100 dpi is 16.7 px, the body text's 16 px.
FONT_PT = 12.0

_RC = {
    "figure.figsize": FIGSIZE,
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "font.size": FONT_PT,
    "axes.titlesize": FONT_PT,
    "axes.labelsize": FONT_PT,
    "legend.fontsize": FONT_PT,
    "xtick.labelsize": FONT_PT,
    "ytick.labelsize": FONT_PT,
    "axes.grid": True,
    "grid.alpha": 0.3,
    "lines.linewidth": 1.4,
    "axes.spines.top": False,
    "axes.spines.right": False,
    "legend.frameon": False,
    "figure.constrained_layout.use": True,
    "svg.hashsalt": "labkit",
    "image.cmap": "viridis",
}


def use_style() -> None:
    """Apply the workbook's matplotlib settings (fonts, sizes, grid).

    Call once at the top of a chapter; :func:`figure` calls it too.
    """
    plt.rcParams.update(_RC)


def figure(nrows: int = 1, ncols: int = 1, *, tall: bool = False, square: bool = False, **kwargs):
    """A new figure in the workbook's style.

    Parameters
    ----------
    nrows, ncols : int
        Subplot grid.
    tall, square : bool
        Use the taller or the square figure size instead of the standard one.
    **kwargs
        Passed on to :func:`matplotlib.pyplot.subplots` (``sharex=True`` ...).

    Returns
    -------
    (Figure, Axes or array of Axes)
    """
    use_style()
    size = FIGSIZE_SQUARE if square else (FIGSIZE_TALL if tall else FIGSIZE)
    kwargs.setdefault("figsize", size)
    return plt.subplots(nrows, ncols, **kwargs)


def style_of(kind: str) -> dict[str, str]:
    """Colour and line style of a kind of signal (``"experiment"``, ``"linear"``, ``"rig"`` ...).

    Parameters
    ----------
    kind : str
        A key of :data:`COLORS`.

    Returns
    -------
    dict
        ``{"color": ..., "linestyle": ...}``, ready to pass to ``ax.plot(**...)``.
    """
    if kind not in COLORS:
        raise KeyError(f"unknown kind of signal {kind!r}; expected one of {', '.join(COLORS)}")
    return {"color": COLORS[kind], "linestyle": LINESTYLES[kind]}


def plot_signal(ax, t_s, y, kind: str, label: str, **kwargs):
    """Plot one signal in the colour and line style of its kind.

    Parameters
    ----------
    ax : matplotlib Axes
    t_s, y : array-like
        Time in seconds and the signal.
    kind : str
        ``"experiment"``, ``"linear"``, ``"rig"``, ``"fit"``, ``"setpoint"``, ``"design"`` or ``"other"``.
    label : str
        Legend entry.
    **kwargs
        Further line properties (they override the kind's style).

    Returns
    -------
    list of Line2D
    """
    opts = style_of(kind)
    opts.update(kwargs)
    return ax.plot(np.asarray(t_s), np.asarray(y), label=label, **opts)


def unit_circle(ax, **kwargs) -> None:
    """Draw the unit circle and the axes of the z-plane, with equal scaling.

    Parameters
    ----------
    ax : matplotlib Axes
    **kwargs
        Line properties of the circle.
    """
    theta = np.linspace(0.0, 2.0 * np.pi, 361)
    opts = {"color": COLORS["setpoint"], "linewidth": 0.8, "linestyle": ":"}
    opts.update(kwargs)
    ax.plot(np.cos(theta), np.sin(theta), **opts)
    ax.axhline(0.0, color="black", linewidth=0.5)
    ax.axvline(0.0, color="black", linewidth=0.5)
    ax.set_aspect("equal", adjustable="box")
    ax.set_xlabel("real part")
    ax.set_ylabel("imaginary part")


def pole_zero(ax, zeros: Iterable[complex], poles: Iterable[complex], kind: str = "linear", label: str = "") -> None:
    """Mark zeros (circles) and poles (crosses) on a z-plane axes.

    Parameters
    ----------
    ax : matplotlib Axes
    zeros, poles : iterable of complex
    kind : str
        Colour kind (see :data:`COLORS`).
    label : str
        Prefix of the legend entries.
    """
    color = COLORS[kind]
    z = np.asarray(list(zeros), dtype=complex)
    p = np.asarray(list(poles), dtype=complex)
    prefix = f"{label} " if label else ""
    if z.size:
        ax.plot(z.real, z.imag, "o", mfc="none", mec=color, ms=8, mew=1.5, linestyle="none", label=f"{prefix}zeros")
    if p.size:
        ax.plot(p.real, p.imag, "x", color=color, ms=8, mew=1.5, linestyle="none", label=f"{prefix}poles")


def finish(ax, xlabel: str | None = None, ylabel: str | None = None, legend: bool = True, ncol: int = 2) -> None:
    """Label the axes (with units) and put the legend above them, off the data.

    Parameters
    ----------
    ax : matplotlib Axes
    xlabel, ylabel : str, optional
        Axis labels; give the unit in them, e.g. ``"time (s)"``.
    legend : bool
        Add a legend when the axes hold labelled artists.
    ncol : int
        Columns of the legend.
    """
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if legend and ax.get_legend_handles_labels()[0]:
        # outside the axes (constrained layout makes room for it), so it never hides a curve
        ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.0), ncol=ncol, borderaxespad=0.3)


# ----------------------------------------------------------------------------- the chapters' figures


def speed_loop_step(inner, lag_samples: float, seconds: float | None = None):
    """Chapter 3: the designed speed loop's step response and the drive it asks for.

    Top: the samples of F(z)'s step response, the first-order response with time constant
    τ, and the same delayed by ``lag_samples`` (on which the samples lie). Bottom: the
    controller output for a unit step of speed request.

    Parameters
    ----------
    inner : labkit.design.InnerDesign
    lag_samples : float
        The lag of F(z)'s samples behind the first-order response (:func:`labkit.design.step_lag_samples`).
    seconds : float, optional
        Length shown, s (default six time constants).

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control

    T, tau = inner.plant.T_s, inner.tau_s
    n = int(round((seconds or 6.0 * tau) / T)) + 1
    t = np.arange(n) * T
    w = np.asarray(control.forced_response(inner.F, T=t, U=np.ones(n)).outputs, dtype=float).reshape(-1)
    m = np.asarray(control.forced_response(control.feedback(inner.Gc, inner.plant.Gv_z), T=t, U=np.ones(n)).outputs,
                   dtype=float).reshape(-1)
    fine = np.linspace(0.0, t[-1], 400)
    fig, (ax, axm) = figure(2, 1, tall=True, sharex=True, gridspec_kw={"height_ratios": [3, 2]})
    plot_signal(ax, fine, -np.expm1(-fine / tau), "setpoint", "first order, τ")
    delayed = np.where(fine >= lag_samples * T, -np.expm1(-(fine - lag_samples * T) / tau), 0.0)
    plot_signal(ax, fine, delayed, "fit", "the same, delayed")
    ax.plot(t, w, "o", ms=4, color=COLORS["linear"], label="F(z), at the samples")
    finish(ax, ylabel="speed / request", ncol=3)
    axm.step(t, m, where="post", color=COLORS["other"])
    finish(axm, xlabel="time (s)", ylabel="m (V per rad/s)", legend=False)
    return fig


# --- chapters 4-5: the root locus, the block diagram, the linear simulation and its drive


def _direction(ax, z_from: complex, z_to: complex, color: str) -> None:
    """An arrowhead on the locus, pointing from ``z_from`` to ``z_to`` (the way K grows)."""
    ax.annotate("", xy=(z_to.real, z_to.imag), xytext=(z_from.real, z_from.imag),
                arrowprops={"arrowstyle": "-|>", "color": color, "lw": 0, "mutation_scale": 16})


def _equal_window(ax, left: float, right: float, half_height: float) -> None:
    """Set limits that hold the window and scale both axes alike in the axes' own box (no resizing)."""
    fig = ax.get_figure()
    box = ax.get_position(original=True)
    w_in, h_in = box.width * fig.get_figwidth(), box.height * fig.get_figheight()
    scale = max((right - left) / w_in, 2.0 * half_height / h_in)  # data units per inch
    centre = (left + right) / 2.0
    ax.set_xlim(centre - scale * w_in / 2.0, centre + scale * w_in / 2.0)
    ax.set_ylim(-scale * h_in / 2.0, scale * h_in / 2.0)
    ax.set_aspect("equal", adjustable="box")


def _locus_panel(ax, locus, window: tuple[float, float, float], arrows: list[tuple[complex, complex]]) -> None:
    """One view of the root locus: the unit circle, the locus and its marked points, in the given window."""
    color = COLORS["linear"]
    unit_circle(ax)
    _equal_window(ax, *window)
    (a, b), (_, zero) = locus.real_axis
    ax.plot([a, b], [0.0, 0.0], color=color, linewidth=2.2, solid_capstyle="butt", label="root locus")
    ax.plot([ax.get_xlim()[0], zero], [0.0, 0.0], color=color, linewidth=2.2, solid_capstyle="butt")
    c = locus.circle()
    ax.plot(c.real, c.imag, color=color, linewidth=2.2)
    for z_from, z_to in arrows:
        _direction(ax, z_from, z_to, color)
    marks = COLORS["design"]
    ax.plot(list(locus.poles), [0.0, 0.0], "x", color="black", ms=9, mew=2, linestyle="none", label="open-loop poles")
    ax.plot([locus.zero], [0.0], "o", mfc="white", mec="black", ms=9, mew=2, linestyle="none", label="open-loop zero")
    ax.plot([locus.z_break], [0.0], "D", color=marks, ms=8, linestyle="none", label="breakaway point (the design)")
    ax.plot([locus.z_reentry], [0.0], "s", mfc="white", mec=marks, ms=8, mew=2, linestyle="none",
            label="re-entry point")
    zl = locus.z_limit
    ax.plot([zl.real, zl.real], [zl.imag, -zl.imag], "^", color=COLORS["experiment"], ms=8, linestyle="none",
            label="stability limit")
    ax.autoscale(False)


#: The root-locus figure's size and its margins, inches (a fixed layout, so both panels scale x and y alike).
LOCUS_SIZE = (6.7, 4.6)
_LOCUS_MARGINS = {"left": 0.8, "right": 0.3, "bottom": 0.6, "top": 1.05, "gap": 0.85}


def root_locus(locus):
    """Chapter 4: the whole root locus of the position loop (left) and its part near z = 1 (right).

    Drawn from the closed forms of :class:`labkit.locus.RootLocus`, not from a sweep over K:
    the real-axis parts [zp, 1] and (−∞, −z1], the circle about the zero through the
    breakaway and re-entry points, with arrowheads the way K grows, the unit circle, and
    the points where the locus leaves it (the stability limit). Both axes of each panel
    have the same scale, so the circles are round.

    Parameters
    ----------
    locus : labkit.locus.RootLocus

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.ticker import MaxNLocator

    (W, H), m = LOCUS_SIZE, _LOCUS_MARGINS
    fig, (ax, az) = figure(1, 2, figsize=LOCUS_SIZE, layout="none", gridspec_kw={"width_ratios": [1.35, 1.0]})
    fig.subplots_adjust(left=m["left"] / W, right=1.0 - m["right"] / W, bottom=m["bottom"] / H,
                        top=1.0 - m["top"] / H, wspace=m["gap"] / ((W - m["left"] - m["right"] - m["gap"]) / 2.0))
    r, zero, zb, zp, zr = locus.radius, locus.zero, locus.z_break, locus.poles[1], locus.z_reentry
    whole = [tuple(zero + r * np.exp(1j * np.pi * sign * np.array([0.30, 0.36]))) for sign in (1.0, -1.0)]
    whole += [(complex(zr - 0.10 * r, 0.0), complex(zr - 0.14 * r, 0.0)),
              (complex((zr + zero) / 2 - 0.02 * r, 0.0), complex((zr + zero) / 2, 0.0))]
    _locus_panel(ax, locus, (min(zr, -1.0) - 0.2 * r, 1.0 + 0.12 * r, 1.1 * r), whole)
    w = 1.0 - zp
    near = [(complex((zp + zb) / 2 - 0.04 * w, 0.0), complex((zp + zb) / 2, 0.0)),
            (complex((1.0 + zb) / 2 + 0.04 * w, 0.0), complex((1.0 + zb) / 2, 0.0))]
    for sign in (1.0, -1.0):
        theta = sign * 0.35 * w / r
        near.append((zero + r * np.exp(1j * theta), zero + r * np.exp(1j * theta * 1.15)))
    _locus_panel(az, locus, (zp - 0.3 * w, 1.0 + 0.3 * w, 0.75 * w), near)
    az.set_ylabel(None)
    for a in (ax, az):
        a.xaxis.set_major_locator(MaxNLocator(4))
        a.yaxis.set_major_locator(MaxNLocator(5))
    handles, labels = ax.get_legend_handles_labels()
    fig.legend(handles, labels, loc="upper center", bbox_to_anchor=(0.5, 1.0), ncol=2)
    return fig


#: The block diagram's size, inches: the page width, two rows.
DIAGRAM_SIZE = (6.7, 2.45)


class _Diagram:
    """A block diagram drawn in inches on one axes (so that lettering and boxes have known sizes)."""

    def __init__(self, size: tuple[float, float]):
        use_style()
        self.fig = plt.figure(figsize=size, layout="none")
        self.ax = self.fig.add_axes((0.0, 0.0, 1.0, 1.0))
        self.ax.set_xlim(0.0, size[0])
        self.ax.set_ylim(0.0, size[1])
        self.ax.set_aspect("equal")
        self.ax.axis("off")

    def text(self, x: float, y: float, s: str, **kwargs) -> None:
        self.ax.text(x, y, s, ha=kwargs.pop("ha", "center"), va=kwargs.pop("va", "center"), fontsize=FONT_PT,
                     **kwargs)

    def box(self, x: float, y: float, w: float, h: float, label: str, dashed: bool = False) -> tuple[float, float]:
        """A box centred at (x, y) with its label; returns its left and right edges."""
        from matplotlib.patches import Rectangle

        self.ax.add_patch(Rectangle((x - w / 2, y - h / 2), w, h, fill=False, lw=1.4, ec="black",
                                    ls="--" if dashed else "-", gid="block"))
        self.text(x, y, label, gid="block-label")
        return x - w / 2, x + w / 2

    def summer(self, x: float, y: float, r: float = 0.14) -> None:
        """A summing junction at (x, y): the feedback enters from below and is subtracted."""
        from matplotlib.patches import Circle

        self.ax.add_patch(Circle((x, y), r, fill=False, lw=1.4, ec="black"))
        self.text(x + 0.17, y - 0.25, "−")

    def wire(self, points: list[tuple[float, float]], arrow: bool = True) -> None:
        """A connection through ``points``, with an arrowhead at the last one."""
        xs, ys = zip(*points)
        self.ax.plot(xs[:-1] if arrow else xs, ys[:-1] if arrow else ys, color="black", lw=1.4)
        if arrow:
            self.ax.annotate("", xy=points[-1], xytext=points[-2],
                             arrowprops={"arrowstyle": "-|>", "color": "black", "lw": 1.4, "shrinkA": 0,
                                         "shrinkB": 0, "mutation_scale": 14})

    def dot(self, x: float, y: float) -> None:
        self.ax.plot([x], [y], "o", color="black", ms=5)


def block_diagram():
    """Chapter 5: the position loop as the rig runs it, on two rows, lettered at the body text's size.

    Top row, left to right: the set point in counts turned into radians, the position error ε,
    the gain 2K giving the speed request, the speed error e, the controller Gc(z) and the
    rig's rounding and clipping (dashed: the linear model leaves it out). Bottom row, right to
    left: the velocity plant Gv(z), the sum of speeds times T giving the motor angle, the
    gear 1/N giving the output angle y, and y in counts. Both feedbacks are subtracted.

    Returns
    -------
    matplotlib.figure.Figure
        6.7 in wide: at the book's page width every label is 12 pt, the body text's size.
    """
    d = _Diagram(DIAGRAM_SIZE)
    top, bottom, h = 1.75, 0.55, 0.6
    # top row
    d.text(0.42, top + 0.42, "set point")
    d.text(0.42, top + 0.18, "(counts)")
    in_l, in_r = d.box(1.1, top, 0.6, h, r"$\dfrac{2\pi}{8192}$")
    d.wire([(0.05, top), (in_l, top)])
    s1 = 1.82
    d.wire([(in_r, top), (s1 - 0.14, top)])
    d.text((in_r + s1 - 0.14) / 2, top + 0.2, "$r$")
    d.summer(s1, top)
    k_l, k_r = d.box(2.85, top, 0.55, h, "$2K$")
    d.wire([(s1 + 0.14, top), (k_l, top)])
    d.text((s1 + 0.14 + k_l) / 2, top + 0.2, r"$\varepsilon$")
    s2 = 3.85
    d.wire([(k_r, top), (s2 - 0.14, top)])
    d.text((k_r + s2 - 0.14) / 2, top + 0.22, r"$\omega_{\mathrm{ref}}$")
    d.summer(s2, top)
    c_l, c_r = d.box(4.75, top, 0.8, h, "$G_c(z)$")
    d.wire([(s2 + 0.14, top), (c_l, top)])
    d.text((s2 + 0.14 + c_l) / 2, top + 0.2, "$e$")
    q_l, q_r = d.box(5.95, top, 1.05, 0.72, "round,\nclip ±126", dashed=True)
    d.wire([(c_r, top), (q_l, top)])
    d.text((c_r + q_l) / 2, top + 0.2, "$m$")
    # down to the bottom row, which runs right to left
    turn = 6.6
    g_l, g_r = d.box(5.95, bottom, 0.85, h, "$G_v(z)$")
    d.wire([(q_r, top), (turn, top), (turn, bottom), (g_r, bottom)])
    d.dot(s2, bottom)
    d.wire([(g_l, bottom), (s2, bottom)], arrow=False)
    d.text((g_l + s2) / 2, bottom + 0.2, r"$\omega$")
    d.wire([(s2, bottom), (s2, top - 0.14)])
    i_l, i_r = d.box(3.25, bottom, 0.7, h, r"$\dfrac{Tz}{z-1}$")
    d.wire([(s2, bottom), (i_r, bottom)])
    n_l, n_r = d.box(2.35, bottom, 0.5, h, r"$\dfrac{1}{N}$")
    d.wire([(i_l, bottom), (n_r, bottom)])
    d.text((i_l + n_r) / 2, bottom + 0.2, r"$\theta$")
    d.dot(s1, bottom)
    d.wire([(n_l, bottom), (s1, bottom)], arrow=False)
    d.text((n_l + s1) / 2, bottom + 0.2, "$y$")
    d.wire([(s1, bottom), (s1, top - 0.14)])
    o_l, o_r = d.box(1.1, bottom, 0.6, h, r"$\dfrac{8192}{2\pi}$")
    d.wire([(s1, bottom), (o_r, bottom)])
    d.wire([(o_l, bottom), (0.05, bottom)])
    d.text(0.42, bottom + 0.42, "output")
    d.text(0.42, bottom + 0.18, "(counts)")
    return d.fig


def linear_simulation(sim):
    """Chapter 5: the set points and the output position of the design's linear simulation.

    Parameters
    ----------
    sim : labkit.sim.LinearSim

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, ax = figure()
    ax.step(sim.time_s, sim.setpoint_counts, where="post", label="set point", **style_of("setpoint"))
    plot_signal(ax, sim.time_s, sim.output_counts, "linear", "linear simulation")
    finish(ax, xlabel="time (s)", ylabel="output position (counts)")
    return fig


def drive_demand(demand):
    """Chapter 5: the drive the linear simulation asks for against the rig's ±126 limit.

    Top: the whole run. Bottom: the set-point step with the largest demand, from its start
    until the demand has fallen to a tenth of the limit (at least 30 samples).

    Parameters
    ----------
    demand : labkit.saturation.Demand

    Returns
    -------
    matplotlib.figure.Figure
    """
    t, d, lim = demand.time_s, demand.demand_pwm, demand.limit_pwm
    T = float(t[1] - t[0])
    big = demand.largest
    i0 = int(round(big.t_step_s / T))
    later = [s.t_step_s for s in demand.steps if s.t_step_s > big.t_step_s]
    i_end = int(round(later[0] / T)) if later else t.size
    loud = np.flatnonzero(np.abs(d[i0:i_end]) > 0.1 * lim)
    n = max(30, int(1.5 * (loud[-1] + 1))) if loud.size else 30
    i1 = min(i_end, i0 + n)
    i_start = max(0, i0 - 5)
    fig, (ax, az) = figure(2, 1, tall=True)
    for a, sl in ((ax, slice(None)), (az, slice(i_start, i1))):
        a.step(t[sl], d[sl], where="post", color=COLORS["linear"], label="linear simulation: m·128/24")
        for level in (lim, -lim):
            a.axhline(level, color=COLORS["experiment"], linestyle=":", linewidth=1.4,
                      label=f"the rig's limit, ±{lim}" if level > 0 else None)
    finish(ax, ylabel="drive (PWM units)")
    finish(az, xlabel="time (s)", ylabel="drive (PWM units)", legend=False)
    return fig


# --- chapters 0-2: the rig, the step test and its fits, the discrete plant

#: How each plant of chapter 1 is drawn: (legend name, kind of signal, line style).
_PLANT_STYLES = {
    "graphical": ("graphical reading", "fit", "--"),
    "lsq": ("least squares, as logged", "other", "-."),
    "given": ("given A and B, as logged", "design", ":"),
}


def step_test_fits(step, fits, given=None):
    """Chapter 1: a step test's logged speed with each first-order model, and a residual panel per model.

    Each model is drawn as its reading compares it with the log: the graphical reading's
    speed at the row times, the least-squares fit's and the given plant's mean speed over
    each sample (:func:`labkit.fit.model_curve`).

    Parameters
    ----------
    step : labkit.io.LabFile or None
        The step test (None: only the given plant's step response is drawn).
    fits : mapping of str to labkit.fit.StepFit
        The fits of ``step`` by method (may be empty).
    given : (float, float), optional
        A (counts/s/V) and B (s) when the lab gives them directly.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit.fit import first_order_speed, fit_curve, model_curve

    if step is None:
        A, B = given
        fig, ax = figure()
        t = np.linspace(0.0, 5.0 * B, 400)
        kind = _PLANT_STYLES["given"][1]
        plot_signal(ax, t, first_order_speed(t, A, B), kind, "given A and B, the step tests' drive", linewidth=2.0)
        finish(ax, xlabel="time since the step (s)", ylabel="motor speed (counts/s)")
        return fig
    curves = {m: fit_curve(step, f) for m, f in fits.items()}
    if given is not None:
        curves = {"given": model_curve(step, *given, logged=True), **curves}
    n = len(curves)
    fig, axes = figure(1 + n, 1, sharex=True, figsize=(FIGSIZE[0], 4.2 + 1.5 * n),
                       gridspec_kw={"height_ratios": [3.0] + [1.2] * n})
    ax = axes[0]
    data = step.data
    plot_signal(ax, data["time_s"], data["motor_speed_counts_per_s"], "experiment", "logged speed", linewidth=1.0)
    widths = [3.0, 2.2, 1.5][3 - n:]  # the first model broadest, so that the later ones do not hide it
    for key, c in curves.items():
        name, kind, ls = _PLANT_STYLES[key]
        plot_signal(ax, c.t_s, c.model_counts_per_s, kind, name, linestyle=ls, linewidth=widths.pop(0))
    finish(ax, ylabel="speed (counts/s)", ncol=2)
    # the residual axes show the settled part; the start-up transient (in the top panel) runs off them
    spread = max(float(np.percentile(np.abs(c.residual_counts_per_s), 80)) for c in curves.values())
    whole = max(float(np.max(np.abs(c.residual_counts_per_s))) for c in curves.values())
    limit = min(4.0 * spread, 1.05 * whole) if spread > 0.0 else 1.0
    for axr, (key, c) in zip(axes[1:], curves.items()):
        name, kind, ls = _PLANT_STYLES[key]
        plot_signal(axr, c.t_s, c.residual_counts_per_s, kind, name, linestyle="-", linewidth=1.0)
        axr.axhline(0.0, color="black", linewidth=0.5)
        axr.set_ylim(-limit, limit)
        axr.set_title(f"logged − {name.split(',')[0]}", loc="left", fontsize=FONT_PT)
        axr.set_ylabel("counts/s")
    axes[-1].set_xlabel("time (s)")
    return fig


def _box(ax, x, y, w, h, lines, color, gid):
    """A labelled box of the rig schematic; the label is centred and tagged with the box's gid."""
    import matplotlib.patches as mpatches

    ax.add_patch(mpatches.FancyBboxPatch((x, y), w, h, boxstyle="round,pad=0.04", fc=color, ec="black", lw=1.0,
                                         gid=gid))
    ax.text(x + w / 2, y + h / 2, "\n".join(lines), ha="center", va="center", gid=gid, linespacing=1.3)


def _wire(ax, points, color="black"):
    """A signal path through ``points`` with an arrow head at the last one."""
    xs, ys = zip(*points)
    ax.plot(xs[:-1], ys[:-1], color=color, lw=1.4, solid_capstyle="butt")
    ax.annotate("", xy=points[-1], xytext=points[-2], arrowprops={"arrowstyle": "-|>", "lw": 1.4, "color": color,
                                                                  "shrinkA": 0, "shrinkB": 0})


def rig_schematic(gear, sample_time, counts_per_rev, pwm_full, volts_full):
    """Chapter 0: the rig's parts and the signals between them.

    The numbers come in already written (:func:`labkit.display.values` and
    :func:`labkit.display.scales`), so the figure shows them as the text does.

    Parameters
    ----------
    gear : str or labkit.display.Number
        Gear ratio.
    sample_time : str or labkit.display.Number
        The lab's sample time T.
    counts_per_rev : str or labkit.display.Number
        Encoder resolution (both shafts).
    pwm_full, volts_full : str or labkit.display.Number
        Full scale of the amplifier in PWM units and in volts.

    Returns
    -------
    matplotlib.figure.Figure
        Lettering at the book's 12 pt; every label inside its box or clear of the others.
    """
    import matplotlib.patches as mpatches

    fig, ax = figure(figsize=(FIGSIZE[0], 5.6))
    ax.set_xlim(0.0, 10.0)
    ax.set_ylim(0.0, 8.0)
    ax.axis("off")
    # the mechanical column: bench, motor encoder, motor, gearbox, output shaft and its encoder, arm
    shaft = 7.6
    ax.add_patch(mpatches.Rectangle((6.0, 0.15), 3.2, 0.18, fc="#555555", ec="black"))
    ax.text(5.85, 0.24, "bench", ha="right", va="center")
    _box(ax, 6.3, 0.5, 2.6, 1.0, ["motor encoder", f"{counts_per_rev}"], "#f4e3b2", "box-menc")
    _box(ax, 6.3, 1.75, 2.6, 1.25, ["DC motor"], "#c9d9ee", "box-motor")
    _box(ax, 6.3, 3.25, 2.6, 1.0, ["gearbox", f"{gear} : 1"], "#d9d9d9", "box-gear")
    ax.plot([shaft, shaft], [4.3, 7.05], color="#666666", lw=5, solid_capstyle="butt", zorder=0)
    _box(ax, 6.3, 4.75, 2.6, 1.0, ["output encoder", f"{counts_per_rev}"], "#f4e3b2", "box-oenc")
    ax.plot([shaft, 9.7], [7.05, 7.05], color="#888888", lw=7, solid_capstyle="butt")
    ax.add_patch(mpatches.Circle((9.7, 7.05), 0.16, fc="#555555", ec="black"))
    ax.text(8.65, 7.35, "arm", ha="center", va="bottom")
    # the electrical side: the computer and the amplifier
    _box(ax, 0.5, 5.0, 3.2, 1.9, ["control computer", "runs the law", f"every T = {sample_time}"], "#e2efd9",
         "box-pc")
    _box(ax, 0.5, 1.55, 3.2, 1.2, ["PWM amplifier", f"±{pwm_full}", f"= ±{volts_full}"], "#f8d7d7", "box-amp")
    _wire(ax, [(2.1, 4.96), (2.1, 2.81)])
    ax.text(2.3, 3.9, "drive command\n(PWM units)", va="center", linespacing=1.3)
    _wire(ax, [(3.76, 2.15), (6.24, 2.15)])
    ax.text(5.0, 2.3, "motor voltage", ha="center", va="bottom")
    _wire(ax, [(6.24, 1.0), (0.2, 1.0), (0.2, 5.95), (0.44, 5.95)], COLORS["linear"])
    ax.text(3.3, 0.85, "motor counts: speed", ha="center", va="top", color=COLORS["linear"])
    _wire(ax, [(6.24, 5.25), (3.76, 5.25)], COLORS["experiment"])
    ax.text(5.0, 5.4, "output counts:\nposition", ha="center", va="bottom", color=COLORS["experiment"],
            linespacing=1.3)
    return fig


def _pz_markers(ax, zeros, poles, kind, label, big):
    """Zeros (circles) and poles (crosses) of one transfer function; ``big`` ones surround the small ones."""
    color = COLORS[kind]
    z, p = np.asarray(zeros, dtype=complex), np.asarray(poles, dtype=complex)
    size = 15 if big else 8
    ax.plot(z.real, z.imag, "o", mfc="none", mec=color, ms=size, mew=1.6, linestyle="none", label=f"{label} zero")
    ax.plot(p.real, p.imag, "x" if big else "+", color=color, ms=size, mew=1.8 if big else 2.2, linestyle="none",
            label=f"{label} poles")


def pole_zero_maps(plant):
    """Chapter 2: poles and zeros of Gp(z) and Gv(z), the whole unit circle and zooms near z = 1 and z = −1.

    Gp(z)'s markers are drawn large and Gv(z)'s small, so that where the two share a pole
    or a zero both stay visible; the zooms separate the poles at 1 and a and show the
    hold's zero beside the unit circle.

    Parameters
    ----------
    plant : labkit.plant.VelocityPlant

    Returns
    -------
    matplotlib.figure.Figure
    """
    from matplotlib.ticker import MaxNLocator

    gp = ([-plant.z1], [1.0, plant.a])
    gv = ([-plant.z1], [0.0, plant.a])
    fig = plt.figure(figsize=(FIGSIZE[0], 5.0), layout="constrained")
    use_style()
    grid = fig.add_gridspec(2, 2, width_ratios=[1.7, 1.0])
    main = fig.add_subplot(grid[:, 0])
    w1 = max(0.7 * (1.0 - plant.a), 0.02)
    c1 = 0.5 * (1.0 + plant.a)
    w2 = max(1.6 * (1.0 - plant.z1), 0.01)
    c2 = -0.5 * (1.0 + plant.z1)
    zooms = [(fig.add_subplot(grid[0, 1]), c1, w1, "near z = 1"),
             (fig.add_subplot(grid[1, 1]), c2, w2, "near z = −1")]
    for ax in [main] + [z[0] for z in zooms]:
        theta = np.linspace(0.0, 2.0 * np.pi, 4001)
        ax.plot(np.cos(theta), np.sin(theta), color=COLORS["setpoint"], lw=1.0, ls=":", label="unit circle"
                if ax is main else None)
        ax.axhline(0.0, color="black", lw=0.5)
        ax.axvline(0.0, color="black", lw=0.5)
        _pz_markers(ax, *gp, "other", "Gp(z)", big=True)
        _pz_markers(ax, *gv, "linear", "Gv(z)", big=False)
        ax.set_aspect("equal", adjustable="box")
    main.set_xlim(-1.25, 1.25)
    main.set_ylim(-1.25, 1.25)
    main.set_xlabel("real part")
    main.set_ylabel("imaginary part")
    for ax, c, w, title in zooms:
        ax.set_xlim(c - w, c + w)
        ax.set_ylim(-w, w)
        ax.set_title(title, fontsize=FONT_PT)
        ax.xaxis.set_major_locator(MaxNLocator(2))
        ax.yaxis.set_major_locator(MaxNLocator(3))
    shown = dict(zip(*reversed(main.get_legend_handles_labels())))
    order = ["Gp(z) poles", "Gv(z) poles", "Gp(z) zero", "Gv(z) zero", "unit circle"]  # a row per function
    fig.legend([shown[k] for k in order], order, loc="outside upper center", ncol=3)
    fig.get_layout_engine().set(hspace=0.06)
    return fig


def velocity_plant_step(step, first: int = 8):
    """Chapter 2: Gv(z)'s response to a held 1 V step at the samples, over the continuous model's speed.

    Left, the whole response; right, the first samples, with the continuous model's mean
    speed over each sample (what the rig's count difference measures) on which Gv(z)'s
    samples lie.

    Parameters
    ----------
    step : labkit.plant.VelocityStep
    first : int
        Samples shown in the right panel.

    Returns
    -------
    matplotlib.figure.Figure
    """
    fig, (ax, axz) = figure(1, 2, figsize=(FIGSIZE[0], 4.4), gridspec_kw={"width_ratios": [1.4, 1.0]})
    n = min(first, step.t_s.size - 1)
    near = step.t_fine_s <= step.t_s[n] * 1.0001
    for a, fine, k in ((ax, slice(None), slice(None)), (axz, near, slice(0, n + 1))):
        plot_signal(a, step.t_fine_s[fine], step.continuous_rad_per_s[fine], "fit", "continuous model, speed at t")
        if a is axz:
            a.plot(step.t_s[k], step.mean_rad_per_s[k], "s", ms=10, mfc="none", mec=COLORS["other"], mew=1.4,
                   linestyle="none", label="its mean over the sample ending at t")
        a.plot(step.t_s[k], step.gv_rad_per_s[k], "o", ms=4, color=COLORS["linear"], linestyle="none",
               label="Gv(z) at the samples")
    ax.set_ylabel("motor speed (rad/s per V)")
    ax.set_xlabel("time (s)")
    axz.set_xlabel("time (s), first samples")
    handles = dict(zip(*reversed(axz.get_legend_handles_labels())))
    fig.legend(list(handles.values()), list(handles), loc="outside upper center", ncol=2)
    return fig


# --- chapter 7: Part B, the same controller on another arm

#: Markers and dashes of an ordered family of curves (:func:`family_styles`), in order.
_FAMILY_MARKERS = ("o", "s", "^", "D", "v", "P")
_FAMILY_DASHES = ("-", "--", "-.", ":", (0, (5, 1, 1, 1)), (0, (1, 1)))


def family_styles(n: int) -> list[dict]:
    """Styles for ``n`` curves of one ordered family (e.g. more and more gear play).

    Each has its own colour (from dark to light along one colour map, so the order shows),
    marker and dash, so that the curves can be told apart in colour and in grey.

    Parameters
    ----------
    n : int
        Curves, 1 to 6.

    Returns
    -------
    list of dict
        ``ax.plot`` keyword arguments (color, marker, linestyle).
    """
    if not 1 <= n <= len(_FAMILY_MARKERS):
        raise ValueError(f"family_styles: 1 to {len(_FAMILY_MARKERS)} curves, got {n}")
    cmap = plt.get_cmap("viridis")
    shades = np.linspace(0.0, 0.8, n) if n > 1 else [0.0]
    return [{"color": cmap(float(s)), "marker": m, "linestyle": d, "ms": 6}
            for s, m, d in zip(shades, _FAMILY_MARKERS, _FAMILY_DASHES)]


def arm_overlay(part):
    """Chapter 7: a Part's run beside the linear models on its arm's plant and on the design plant, and the virtual rig.

    Top: the whole run. Bottom: its first set-point step, up to one and a half times the
    run's settling time there (or the whole step if it never settles).

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    matplotlib.figure.Figure
    """
    d = part.run.data
    t, sp = d["time_s"].to_numpy(), d["setpoint_counts"].to_numpy()
    curves = [
        (sp, "setpoint", "set point", {}),
        (d["output_counts"].to_numpy(), "experiment", f"run ({part.config.run_file.name})", {}),
        (part.linear.output_counts, "linear", f"linear, Part {part.name}'s plant", {}),
        (part.linear_design_plant.output_counts, "other", "linear, design plant", {"linewidth": 1.0}),
        (part.virtual, "rig", "virtual rig", {}),
    ]
    fig, (ax, az) = figure(2, 1, tall=True)
    first = part.steps.experiment[0]
    end = part.steps.experiment[1].t_step_s if len(part.steps.experiment) > 1 else t[-1]
    if first.settling_time_s is not None:
        end = min(end, first.t_step_s + 1.5 * first.settling_time_s)
    zoom = (t >= first.t_step_s) & (t <= end)
    for y, kind, label, extra in curves:
        plot_signal(ax, t, y, kind, label, **extra)
        plot_signal(az, t[zoom], np.asarray(y)[zoom], kind, label, **extra)
    finish(ax, xlabel="time (s)", ylabel="output position (counts)", ncol=2)
    finish(az, xlabel="time (s)", ylabel="output position (counts)", legend=False)
    return fig


def robustness_sweep(sweep, arm_mm: float):
    """Chapter 7: the robustness sweep's largest overshoot and longest settling time against arm length.

    One curve per amount of gear play (:func:`family_styles`); a vertical line marks the
    run's own arm. A run that does not settle at some step has no settling time: it is
    marked by a cross in its curve's colour along the top of the lower panel.

    Parameters
    ----------
    sweep : labkit.rig.Sweep
    arm_mm : float
        The run's arm, mm.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit.rig import FULL

    i = sweep.switches.index(FULL)
    fig, (ax, az) = figure(2, 1, tall=True, sharex=True)
    arms = np.asarray(sweep.arms_mm)
    n = len(sweep.play_factors)
    # overshoots are whole counts, often equal: spread the markers sideways so that each stays visible
    spread = 0.012 * (arms[-1] - arms[0] if arms.size > 1 else 100.0) * (np.arange(n) - (n - 1) / 2.0)
    top = transforms.blended_transform_factory(az.transData, az.transAxes)
    for j, (k, style) in enumerate(zip(sweep.play_factors, family_styles(n))):
        label = f"{k:g} × calibrated play"
        ax.plot(arms + spread[j], sweep.overshoot_counts[i, j], label=label, **style)
        settle = 1e3 * sweep.settling_s[i, j]
        az.plot(arms, settle, **style)
        never = np.isnan(settle)
        if never.any():
            az.plot(arms[never] + spread[j], np.full(never.sum(), 0.96), transform=top, marker="x", ms=9, mew=2,
                    linestyle="none", color=style["color"])
    if np.isnan(sweep.settling_s[i]).any():
        az.plot([], [], marker="x", ms=9, mew=2, linestyle="none", color="black", label="does not settle")
        lo, hi = az.get_ylim()
        az.set_ylim(lo, hi + 0.15 * (hi - lo))  # a strip above the data for the crosses
    for a in (ax, az):
        a.axvline(arm_mm, **style_of("setpoint"), label="the run's arm" if a is ax else None)
    ax.set_ylim(bottom=-0.1)
    finish(ax, ylabel="largest overshoot (counts)", ncol=3)
    finish(az, xlabel="arm length (mm)", ylabel="longest settling (ms)")
    return fig


# --- chapters 8-9: the report's root locus at its K, and the cancellations of Ragazzini's controller


def audit_locus(outer, K_printed: float):
    """Chapter 8: the position loop's root locus near its breakaway point, with three gains marked.

    The closed-loop poles at the report's K (from its mouse click), at the closed-form
    breakaway gain and at twice that gain (2K typed where K was meant). The right panel
    magnifies the breakaway point, where the first two lie a hair apart.

    Parameters
    ----------
    outer : labkit.design.OuterLoop
    K_printed : float
        The report's K, 1/s.

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit.design import closed_loop_poles

    zp, zb, Kb = outer.inner.zp, outer.z_break, outer.K_break
    gains = np.concatenate([np.linspace(0.0, Kb, 400), np.linspace(Kb, 4.0 * Kb, 400)[1:]])
    branches = np.array([closed_loop_poles(outer, K) for K in gains])
    marks = [(closed_loop_poles(outer, K_printed), "linear", "o", "poles at the report's K"),
             ((complex(zb), complex(zb)), "design", "D", "breakaway point"),
             (closed_loop_poles(outer, 2.0 * Kb), "other", "s", "poles at twice the breakaway gain")]
    fig, (ax, zoom) = figure(1, 2)
    for axes in (ax, zoom):
        for b in range(branches.shape[1]):
            axes.plot(branches[:, b].real, branches[:, b].imag, color=COLORS["setpoint"], linewidth=1.2,
                      label="root locus" if (axes is ax and b == 0) else None)
        axes.plot([zp, 1.0], [0.0, 0.0], "x", color="black", ms=9, mew=1.5,
                  label="open-loop poles" if axes is ax else None)
        for poles, kind, marker, label in marks:
            p = np.asarray(poles)
            axes.plot(p.real, p.imag, marker, color=COLORS[kind], mfc="none", ms=8, mew=1.5, linestyle="none",
                      label=label if axes is ax else None)
        axes.set_aspect("equal", adjustable="box")
    width = 1.0 - zp
    ax.set_xlim(zp - 0.1 * width, 1.0 + 0.1 * width)
    ax.set_ylim(-0.6 * width, 0.6 * width)
    half = 4.0 * abs(closed_loop_poles(outer, K_printed)[0] - zb) + 1e-4
    zoom.set_xlim(zb - half, zb + half)
    zoom.set_ylim(-half, half)
    zoom.ticklabel_format(useOffset=False)
    zoom.locator_params(nbins=3)
    ax.set_xlabel("real part")
    ax.set_ylabel("imaginary part")
    zoom.set_xlabel("real part, near the breakaway")
    fig.legend(loc="outside upper center", ncol=2)
    return fig


def cancellations(plant, inner):
    """Chapter 9: the poles and zeros of the velocity plant Gv(z) and of its controller Gc(z).

    Gc's zeros sit on Gv's poles at z = 0 and z = a (drawn as rings round the crosses);
    Gv's zero at −z1 is left alone; Gc's poles are the integrator at 1 and −a2. The right
    panel magnifies the neighbourhood of z = 1, where a and the integrator lie close.

    Parameters
    ----------
    plant : labkit.plant.VelocityPlant
    inner : labkit.design.InnerDesign

    Returns
    -------
    matplotlib.figure.Figure
    """
    import control

    fig, (ax, zoom) = figure(1, 2)
    gv, gc = COLORS["linear"], COLORS["other"]
    pz = [(control.zeros(plant.Gv_z), "o", gv, 8, "zero of $G_v(z)$"),
          (control.poles(plant.Gv_z), "x", gv, 9, "poles of $G_v(z)$"),
          (control.zeros(inner.Gc), "o", gc, 15, "zeros of $G_c(z)$"),
          (control.poles(inner.Gc), "+", gc, 12, "poles of $G_c(z)$")]
    names = [(-plant.z1, "$-z_1$", 14), (-inner.a2, "$-a_2$", 14), (0.0, "$0$", -24), (plant.a, "$a$", 14),
             (1.0, "$1$", 14)]
    span = 1.0 - plant.a
    window = (plant.a - 0.6 * span, 1.0 + 0.6 * span)
    for axes in (ax, zoom):
        theta = np.linspace(0.0, 2.0 * np.pi, 2001)
        axes.plot(np.cos(theta), np.sin(theta), color=COLORS["setpoint"], linewidth=0.8, linestyle=":")
        axes.axhline(0.0, color="black", linewidth=0.5)
        for points, marker, color, size, label in pz:
            p = np.asarray(points, dtype=complex)
            axes.plot(p.real, p.imag, marker, color=color, mfc="none", ms=size, mew=1.6, linestyle="none",
                      label=label if axes is ax else None)
        for x, text, above in names:
            if axes is ax and x > plant.a - 0.1:
                continue  # a and 1 are named in the magnified panel
            if axes is zoom and not window[0] <= x <= window[1]:
                continue
            axes.annotate(text, (x, 0.0), xytext=(0, above), textcoords="offset points", ha="center")
        axes.set_aspect("equal", adjustable="box")
    ax.axvline(0.0, color="black", linewidth=0.5)
    ax.set_xlim(-1.2, 1.2)
    ax.set_ylim(-1.2, 1.2)
    zoom.set_xlim(*window)
    half = (window[1] - window[0]) / 2.0
    zoom.set_ylim(-half, half)
    ax.indicate_inset((window[0], -half, window[1] - window[0], 2.0 * half), zoom, edgecolor="black")
    ax.set_xlabel("real part")
    ax.set_ylabel("imaginary part")
    zoom.set_xlabel("real part, near z = 1")
    fig.legend(loc="outside upper center", ncol=2)
    return fig


# ----------------------------------------------------------------------------- chapter 6: Part A


def _run_signals(part):
    d = part.run.data
    return (d["time_s"].to_numpy(dtype=float), d["setpoint_counts"].to_numpy(dtype=float),
            d["output_counts"].to_numpy(dtype=float))


def verdict_evidence(part):
    """Chapters 6 and 7: what the verdict fits, for the design's law on a Part's run.

    On each unsaturated sample, the residual r(k) (logged PWM minus what the design's law
    gives from the log's own past outputs) against the design's increment u(k) (top) and
    against its position-error part w(k) (bottom), each with the other fitted correction
    taken out. A law stronger or weaker by a fraction x leaves r = x·u: the fitted line,
    and the band of slopes the test accepts (:data:`labkit.verdict.TOLERANCE`).

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit import display
    from labkit.verdict import TOLERANCE, evidence

    ev = evidence(part.run, part.lab.controller)
    u, w, r, kept = ev.increment_pwm, ev.position_pwm, ev.residual_pwm, ev.kept
    x, y = ev.gain_error, ev.two_K_error
    fitted = np.isfinite(x) and np.isfinite(y)
    fig, axes = figure(2, 1, tall=True)
    panels = ((u, r - y * w if fitted else r, x, "gain of the law", "increment u(k) (PWM units)"),
              (w, r - x * u if fitted else r, y, "2K", "its position part w(k) (PWM units)"))
    tol = display.number(100.0 * TOLERANCE, "percent")
    for ax, (z, rest, slope, what, xlabel) in zip(axes, panels):
        ax.plot(z[kept], rest[kept], ".", ms=3, color=COLORS["linear"], label="samples")
        if np.any(~kept):
            ax.plot(z[~kept], rest[~kept], "x", ms=4, color=COLORS["setpoint"], label="left out")
        if fitted:
            line = np.array([z.min(), z.max()])
            ax.fill_between(line, -TOLERANCE * line, TOLERANCE * line, color=COLORS["setpoint"], alpha=0.25,
                            linewidth=0, label=f"slopes the test accepts (±{tol})")
            change = display.number(100.0 * slope, "change")
            ax.plot(line, slope * line, **style_of("design"), label=f"fitted: {what} {change}")
        finish(ax, xlabel=xlabel, ylabel="residual (PWM)", ncol=2)
    return fig


def part_overlay(part):
    """Chapters 6 and 7: the run, the linear simulation and the virtual rig, whole and around the first step.

    Top: the whole run. Bottom: from the first set-point change to the next one (the
    whole run if there is one change), where the rise of each signal can be told apart.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    matplotlib.figure.Figure
    """
    t, sp, y = _run_signals(part)
    steps = part.step_measures()
    t0 = steps[0].t_step_s if steps else t[0]
    t1 = steps[1].t_step_s if len(steps) > 1 else t[-1]
    fig, (ax, axz) = figure(2, 1, tall=True, gridspec_kw={"height_ratios": [1, 1]})
    for a, sel in ((ax, slice(None)), (axz, (t >= t0) & (t < t1))):
        plot_signal(a, t[sel], sp[sel], "setpoint", "set point")
        plot_signal(a, t[sel], y[sel], "experiment", f"run ({part.config.run_file.name})")
        plot_signal(a, t[sel], part.linear.output_counts[sel], "linear", "linear simulation")
        plot_signal(a, t[sel], part.virtual[sel], "rig", "virtual rig")
    finish(ax, ylabel="output (counts)", ncol=2)
    finish(axz, xlabel="time (s)", ylabel="output (counts)", legend=False)
    return fig


def gap_share_bars(gs):
    """Chapters 6 and 7: the share of the linear model's gap that each non-ideality closes alone.

    Bars in the order of :func:`labkit.display.gap_order`, each labelled with its share;
    bars that move the model further from the run (negative shares) are grey. A dotted
    line marks the whole gap (100 %). When the full model is no closer to the run than the
    linear one, the shares mean nothing and the axes say so instead of drawing them.

    Parameters
    ----------
    gs : labkit.rig.GapShares

    Returns
    -------
    matplotlib.figure.Figure
    """
    from labkit import display

    order = display.gap_order(gs)
    fig, ax = figure()
    y = np.arange(len(order))
    ax.set_yticks(y, [display.SWITCH_LABELS.get(n, n) for n in order])
    ax.invert_yaxis()
    ax.grid(axis="y", visible=False)
    if not display.gap_usable(gs):
        ax.text(0.5, 0.5, "no gap to share: the full model is\nno closer to the run than the linear one",
                transform=ax.transAxes, ha="center", va="center")
        finish(ax, xlabel="share of the gap closed alone (%)", legend=False)
        return fig
    shares = np.array([100.0 * gs.share[n] for n in order])
    ax.barh(y, shares, color=[COLORS["rig"] if s > 0 else COLORS["setpoint"] for s in shares])
    ax.axvline(0.0, color="black", linewidth=0.6)
    ax.axvline(100.0, **style_of("setpoint"), linewidth=1.0)
    lo, hi = min(0.0, shares.min()), max(100.0, shares.max())
    pad = 0.18 * (hi - lo)
    ax.set_xlim(lo - (pad if lo < 0 else 0.0), hi + pad)
    for yi, n, s in zip(y, order, shares):
        text = display.Number(gs.share[n], display.SHARE).bare
        ax.text(s + (0.01 if s >= 0 else -0.01) * (hi - lo), yi, text, va="center", ha="left" if s >= 0 else "right")
    finish(ax, xlabel="share of the gap closed alone (%)", legend=False)
    return fig
