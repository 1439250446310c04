"""The workbook's one plotting style: sizes, fonts, colours, legends.

One place for figure sizes, fonts and the colours that stand for experiment, linear
simulation and virtual rig in every chapter. Figures are sized so that, shown at the
book's page width (about 670 px), their lettering is no smaller than the body text
(16 px): 12 pt at 100 dpi. Legends go outside the axes, never on the data.
"""

from __future__ import annotations

from collections.abc import Iterable

import matplotlib.pyplot as plt
import numpy as np


__all__ = [
    "COLORS",
    "LINESTYLES",
    "FIGSIZE",
    "FIGSIZE_TALL",
    "FIGSIZE_SQUARE",
    "DPI",
    "FONT_PT",
    "use_style",
    "figure",
    "style_of",
    "plot_signal",
    "unit_circle",
    "pole_zero",
    "finish",
    "family_styles",
]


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
    "axes.unicode_minus": True,  # tick labels write the minus sign "−", as the text does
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

