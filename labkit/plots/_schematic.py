"""Drawing schemdraw elements on a matplotlib canvas measured in inches (the block diagram, the rig's schematic).

schemdraw places the elements (boxes, summing junctions, arrows, dots) and draws them as
matplotlib artists on an axes whose unit is the inch, so that lettering and boxes have
known sizes on the page. :func:`draw` tags the artists an element makes with a gid, so
that a figure's tests can find each box and its label.
"""

from __future__ import annotations

from collections.abc import Iterable

import matplotlib.pyplot as plt
from matplotlib.text import Text

from labkit.plots.style import FONT_PT, use_style

__all__ = ["canvas", "draw"]



def canvas(size: tuple[float, float]):
    """A figure of ``size`` inches, in the workbook's style, with one axes over all of it in inches.

    Parameters
    ----------
    size : (float, float)
        Width and height, inches.

    Returns
    -------
    (Figure, Axes)
        Axes from (0, 0) to ``size``, equal scales, no frame or ticks.
    """
    use_style()
    fig = plt.figure(figsize=size, layout="none")
    ax = fig.add_axes((0.0, 0.0, 1.0, 1.0))
    ax.axis("off")
    _in_inches(ax)
    return fig, ax



def _in_inches(ax) -> None:
    """Axes limits from (0, 0) to the figure's size in inches, both scales alike."""
    width, height = ax.get_figure().get_size_inches()
    ax.set_xlim(0.0, float(width))
    ax.set_ylim(0.0, float(height))
    ax.set_aspect("equal")



def draw(ax, elements: Iterable, gid: str | None = None, label_gid: str | None = None,
         linespacing: float = 1.2) -> None:
    """Draw schemdraw elements on ``ax``: lettered at the body text's size, lines as wide as the workbook's.

    The elements are placed where their ``at`` and ``anchor`` put them (in the axes'
    inches), so elements drawn by one call may be joined to those of another by anchors.

    Parameters
    ----------
    ax : matplotlib Axes
        From :func:`canvas`.
    elements : iterable of schemdraw.elements.Element
        Not yet added to a drawing.
    gid : str, optional
        Set on every artist the elements draw (outlines, fills, lines), except texts.
    label_gid : str, optional
        Set on the texts they draw (default ``gid``).
    linespacing : float
        Of the texts of more than one line, in font sizes (schemdraw sets 1.0; matplotlib's
        default is 1.2).
    """
    import schemdraw

    before = set(ax.get_children())
    d = schemdraw.Drawing(canvas=ax, show=False)
    d.config(fontsize=FONT_PT, lw=plt.rcParams["lines.linewidth"], margin=0.0)
    for element in elements:
        d.add(element)
    d.draw(show=False)
    for artist in ax.get_children():
        if artist in before:
            continue
        if isinstance(artist, Text):
            if "\n" in artist.get_text():
                artist.set_linespacing(linespacing)
            artist.set_gid(label_gid or gid)
        else:
            artist.set_gid(gid)
    _in_inches(ax)  # schemdraw's artists autoscale the axes
