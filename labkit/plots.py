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
