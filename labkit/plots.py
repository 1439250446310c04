"""The workbook's one plotting style: figure sizes, fonts and the colours that
stand for experiment, linear simulation and virtual rig in every chapter.

Nothing here knows about notebooks; :mod:`labkit.glue` hands figures to the book.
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

#: Figure sizes in inches: a full-width figure and a shorter one.
FIGSIZE = (7.0, 3.6)
FIGSIZE_TALL = (7.0, 5.2)
FIGSIZE_SQUARE = (4.8, 4.8)
DPI = 100

_RC = {
    "figure.figsize": FIGSIZE,
    "figure.dpi": DPI,
    "savefig.dpi": DPI,
    "font.size": 10.0,
    "axes.titlesize": 10.0,
    "axes.labelsize": 10.0,
    "legend.fontsize": 9.0,
    "xtick.labelsize": 9.0,
    "ytick.labelsize": 9.0,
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


def finish(ax, xlabel: str | None = None, ylabel: str | None = None, legend: bool = True, loc: str = "best") -> None:
    """Label the axes (with units) and add the legend.

    Parameters
    ----------
    ax : matplotlib Axes
    xlabel, ylabel : str, optional
        Axis labels; give the unit in them, e.g. ``"time (s)"``.
    legend : bool
        Add a legend when the axes hold labelled artists.
    loc : str
        Legend location.
    """
    if xlabel is not None:
        ax.set_xlabel(xlabel)
    if ylabel is not None:
        ax.set_ylabel(ylabel)
    if legend and ax.get_legend_handles_labels()[0]:
        ax.legend(loc=loc)
