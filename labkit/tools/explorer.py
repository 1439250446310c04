"""Chapter 10's explorer as it shows in the chapter: live in JupyterLab and from its frames on the page.

One cell output carries both views (:class:`Explorer`, made by :func:`explorer`):

- ``application/vnd.jupyter.widget-view+json``: ipywidgets sliders whose every change computes the
  frame of the values they show (:meth:`labkit.explore.Exploration.frame`) and redraws the figure;
  JupyterLab shows this one.
- ``text/html``: the same sliders, figure and readouts as plain HTML, showing the lab's own choice,
  with every frame of the grid in it (JSON, gzipped and in base64) and a few lines of JavaScript
  (``explorer.js``, package data beside this module with ``explorer.css``) that unpack them once and
  swap them as the sliders move; the built book shows this one (``_config.yml`` drops the widget view
  for every builder), with no kernel and nothing fetched from elsewhere.

Both are written from the same pieces: the slider labels and readouts of :mod:`labkit.display.explorer`
(each number in its book format) and the figure of :mod:`labkit.plots.explorer`. The container has the
class ``labkit-explorer``, each slider's value shows as text (``τ = 41 ms``) and each readout carries
``data-readout`` with its key (``K``, ``c0``, ...).
"""

from __future__ import annotations

import base64
import gzip
import json
from dataclasses import dataclass, replace
from html import escape
from importlib.resources import files
from typing import Any

from labkit.display.explorer import explorer_readouts, slider_labels
from labkit.display.numbers import Text

__all__ = ["Explorer", "explorer"]

#: The class of the explorer's container, in JupyterLab and on the page.
_EXPLORER_CLASS = "labkit-explorer"


def _asset(name: str) -> str:
    return files("labkit.tools").joinpath(name).read_text(encoding="utf-8")


def _readouts_html(texts: dict[str, Text]) -> str:
    items = "".join(f'<li data-readout="{k}"{" hidden" if k == "warning" and not v else ""}>{escape(v)}</li>'
                    for k, v in texts.items())
    return f'<ul class="labkit-explorer-readouts">{items}</ul>'


def _view_html(svg: str, texts: dict[str, Text]) -> str:
    """The figure and the readouts of one frame (what the live explorer redraws)."""
    return f'<div class="labkit-explorer-figure">{svg}</div>{_readouts_html(texts)}'


#: What each slider sets, for a screen reader.
_NAMES = {"tau": "τ", "T": "T", "fit": "fit"}


def _static_html(exploration: Any, figure: Any, frames: tuple) -> str:
    """The explorer with every frame of the grid in it, for a page without a kernel."""
    grid = exploration.grid
    labels = slider_labels(grid)
    own = grid.lab
    at = {"tau": grid.tau_s.index(own.tau_s), "T": grid.T_s.index(own.T_s), "fit": grid.fits.index(own.fit)}
    first = frames[grid.index(own)]
    texts = explorer_readouts(first)
    controls = "".join(
        f'<label class="labkit-explorer-control"><output class="labkit-explorer-value">{escape(values[at[name]])}'
        f'</output><input type="range" class="labkit-explorer-slider" data-name="{name}" min="0" '
        f'max="{len(values) - 1}" step="1" value="{at[name]}" aria-label="{_NAMES[name]}">'
        f"</label>" for name, values in labels.items())
    data = {"labels": list(labels.values()), "sizes": [len(v) for v in labels.values()],
            "keys": list(texts), "first": grid.index(own),
            "frames": [[figure.layer(f), list(explorer_readouts(f).values())] for f in frames]}
    # gzip (no time stamp: the same frames give the same bytes) and base64: about a sixth of the JSON's weight
    packed = gzip.compress(json.dumps(data, ensure_ascii=False, separators=(",", ":")).encode("utf-8"), mtime=0)
    payload = base64.b64encode(packed).decode("ascii")
    view = _view_html(figure.svg(first), texts)
    return (f'<div class="{_EXPLORER_CLASS}"><style>{_asset("explorer.css")}</style>'
            f'<div class="labkit-explorer-controls">{controls}</div>'
            f'<div class="labkit-explorer-live">{view}</div>'
            f'<div class="labkit-explorer-print">{view}</div>'
            f'<script type="application/gzip" class="labkit-explorer-data">{payload}</script>'
            f'<script>{_asset("explorer.js")}</script></div>')


def _live(exploration: Any, figure: Any, first: Any) -> Any:
    """The ipywidgets explorer: sliders over the grid, each change computed through the pipeline."""
    import ipywidgets as widgets

    grid = exploration.grid
    labels = slider_labels(grid)
    values = {"tau": grid.tau_s, "T": grid.T_s, "fit": grid.fits}
    own = {"tau": grid.lab.tau_s, "T": grid.lab.T_s, "fit": grid.lab.fit}
    sliders, shown, rows = {}, {}, []
    for name, texts in labels.items():
        sliders[name] = widgets.SelectionSlider(options=list(zip(texts, range(len(texts)))),
                                                value=values[name].index(own[name]), readout=False,
                                                continuous_update=True, layout=widgets.Layout(width="60%"))
        shown[name] = widgets.HTML(escape(texts[sliders[name].value]))
        shown[name].add_class("labkit-explorer-value")
        rows.append(widgets.HBox([shown[name], sliders[name]], layout=widgets.Layout(align_items="center")))
        rows[-1].add_class("labkit-explorer-control")
    style = f"<style>{_asset('explorer.css')}</style>"
    view = widgets.HTML(style + _view_html(figure.svg(first), explorer_readouts(first)))
    view.add_class("labkit-explorer-live")

    def redraw(_change: Any = None) -> None:
        at = {name: s.value for name, s in sliders.items()}
        for name, s in sliders.items():
            shown[name].value = escape(labels[name][at[name]])
        choice = replace(grid.lab, tau_s=grid.tau_s[at["tau"]], T_s=grid.T_s[at["T"]], fit=grid.fits[at.get("fit", 0)])
        frame = exploration.frame(choice)
        view.value = style + _view_html(figure.svg(frame), explorer_readouts(frame))

    for s in sliders.values():
        s.observe(redraw, names="value")
    box = widgets.VBox([widgets.VBox(rows), view])
    box.add_class(_EXPLORER_CLASS)
    return box


@dataclass(frozen=True, eq=False)
class Explorer:
    """A chapter's explorer: the live widget (JupyterLab) and the static page (the book) in one output.

    Attributes
    ----------
    html : str
        The static explorer, every frame of the grid in it.
    widget : ipywidgets.Widget or None
        The live explorer (None without ipywidgets).
    summary : str
        One line for a plain-text renderer.
    """

    html: str
    widget: Any
    summary: str

    def _repr_mimebundle_(self, include: Any = None, exclude: Any = None) -> dict[str, Any]:
        bundle: dict[str, Any] = {"text/plain": self.summary, "text/html": self.html}
        if self.widget is not None:
            view = self.widget._repr_mimebundle_()
            if view:
                bundle["application/vnd.jupyter.widget-view+json"] = view["application/vnd.jupyter.widget-view+json"]
        return bundle

    def __repr__(self) -> str:
        return self.summary


def explorer(exploration: Any, figure: Any, frames: tuple, live: bool = True) -> Explorer:
    """A lab's explorer for a chapter (see the module docstring).

    Parameters
    ----------
    exploration : labkit.explore.Exploration
    figure : labkit.plots.ExplorerFigure
        Its figure (:func:`labkit.plots.explorer_figure`).
    frames : tuple of labkit.explore.Frame
        Every frame of its grid, in the grid's order (:meth:`~labkit.explore.Exploration.frames`).
    live : bool
        Add the ipywidgets explorer (when ipywidgets is installed).

    Returns
    -------
    Explorer
    """
    if len(frames) != len(exploration.grid):
        raise ValueError(f"explorer: {len(frames)} frames for a grid of {len(exploration.grid)}")
    first = frames[exploration.grid.index(exploration.grid.lab)]
    widget = None
    if live:
        try:
            widget = _live(exploration, figure, first)
        except ImportError:  # installed without the book's extras: the static explorer alone
            widget = None
    labels = slider_labels(exploration.grid)
    own = exploration.grid.lab
    summary = (f"Explorer of {len(frames)} frames; shown: {labels['tau'][exploration.grid.tau_s.index(own.tau_s)]}, "
               f"{labels['T'][exploration.grid.T_s.index(own.T_s)]}: {explorer_readouts(first)['K']}")
    return Explorer(html=_static_html(exploration, figure, frames), widget=widget, summary=summary)
