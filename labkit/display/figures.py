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

    A chapter's figure cell ends with ``display.figure(fig)``, so that the image is the cell's
    one output. The Markdown cell right below it opens with a figure directive without an image,
    which gives it its name, number and caption in both renderers::

        ```{figure}
        :name: fig-locus
        Root locus of the position loop ...
        ```

    jupyterlab-myst numbers that directive (as it numbers no cell output) and shows it under the
    image; the book's extension ``book/_ext/cell_figures.py`` puts the image into it.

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

