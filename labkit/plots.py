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
