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
