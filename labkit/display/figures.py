"""A matplotlib figure rendered once to PNG, for a chapter's figure cell."""

from __future__ import annotations

import io
from dataclasses import dataclass
from typing import Any

__all__ = [
    "Figure",
    "figure",
]


@dataclass(frozen=True, eq=False)
class Figure:
    """A matplotlib figure rendered once to PNG (the figure itself is closed).

    A chapter's figure cell ends with ``display.figure(fig)``; the cell's metadata
    (``mystnb: figure: {caption, name}``) gives it its number and caption in the book.

    Attributes
    ----------
    png : bytes
        The image.
    """

    png: bytes

    def _repr_png_(self) -> bytes:
        return self.png

    def __repr__(self) -> str:
        return f"<Figure: {len(self.png)} bytes of PNG>"


def figure(fig: Any, dpi: float | None = None) -> Figure:
    """Render a matplotlib figure to PNG at its own size and close it.

    Parameters
    ----------
    fig : matplotlib.figure.Figure
    dpi : float, optional
        Resolution; default the figure's.

    Returns
    -------
    Figure
        Shown as the image (once: the closed figure is not shown again by the inline backend).
    """
    import matplotlib.pyplot as plt

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi or fig.dpi, metadata={"Software": None})
    plt.close(fig)
    return Figure(buf.getvalue())

