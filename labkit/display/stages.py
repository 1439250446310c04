"""A page for its stage: the markers that show a chapter's Markdown cell only in the case it is true of.

A chapter states only what holds for its lab. A Markdown cell written for one case (a run
recorded, a run not made with the design, a lab before its session) opens with an ``{eval}`` of
a marker, made in a code cell above it from the flags the chapter computed::

    only = display.only(recorded=part.recorded, made=part.made)      # a code cell

    {eval}`only.recorded` The run was made with this design ...      # a Markdown cell: shown only
                                                                     # when part.recorded is true
    {eval}`only.not_recorded` Before the session ...                 # shown only when it is false

``only.NAME`` is shown when the flag NAME is true, ``only.not_NAME`` when it is false; a flag
that is not given is an AttributeError (a mistyped name fails the cell, it does not hide it).
The sentences stay in the Markdown: the code only says which case holds.

The marker renders as nothing where its cell is shown. Where it is not:

- in JupyterLab (jupyterlab-myst evaluates ``{eval}`` in the live kernel once the cells above
  have run), it renders an empty element of class :data:`HIDDEN_CLASS` and the style that
  hides the rendered Markdown cell holding it (``.jp-MarkdownCell:has(...)``): after Run All the
  notebook shows the cells the page shows;
- in the built book, ``book/_ext/stages.py`` evaluates the marker that opens a Markdown cell in
  the chapter's own kernel as it reads the cell, and leaves the cell out of the page.

Both read the marker's output: a hidden marker's is HTML with an element of class
:data:`HIDDEN_CLASS`, a shown marker's is an empty text.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from labkit.errors import LabkitError

__all__ = ["HIDDEN_CLASS", "Marker", "Only", "only"]

#: The class of the element a hidden marker renders in JupyterLab.
HIDDEN_CLASS = "labkit-only-hidden"
#: The style a hidden marker brings along: the rendered Markdown cell that holds one is not shown.
_STYLE = f".jp-MarkdownCell.jp-mod-rendered:has(.{HIDDEN_CLASS}){{display:none}}"


@dataclass(frozen=True)
class Marker:
    """Whether the Markdown cell it opens is shown (:func:`only`).

    Attributes
    ----------
    flag : str
        The flag as the Markdown names it (``"recorded"``, ``"not_recorded"``).
    show : bool
        The cell is shown.
    """

    flag: str
    show: bool

    def _repr_mimebundle_(self, include=None, exclude=None) -> dict:
        if self.show:
            return {"text/plain": ""}
        return {"text/plain": "", "text/html": f'<span class="{HIDDEN_CLASS}" data-flag="{self.flag}"></span>'
                                              f"<style>{_STYLE}</style>"}

    def __repr__(self) -> str:
        return ""

    def __bool__(self) -> bool:
        return self.show


@dataclass(frozen=True)
class Only:
    """The flags of a chapter's cases; ``.NAME`` and ``.not_NAME`` are the markers of its Markdown cells.

    Attributes
    ----------
    flags : mapping of str to bool
    """

    flags: Mapping[str, bool]

    def __getattr__(self, name: str) -> Marker:
        flags = object.__getattribute__(self, "flags")
        negated = name.startswith("not_")
        flag = name[4:] if negated else name
        if flag not in flags:
            raise AttributeError(f"no flag {flag!r} (the flags are {', '.join(sorted(flags))})")
        return Marker(flag=name, show=flags[flag] != negated)


def only(**flags: object) -> Only:
    """The markers of a chapter's cases, from its flags.

    Parameters
    ----------
    **flags
        Each case's flag, by the name the Markdown uses (``recorded=part.recorded``); read as
        ``bool``. A name may not start with ``not_`` (that is its negation).

    Returns
    -------
    Only
    """
    bad = [n for n in flags if n.startswith("not_")]
    if bad:
        raise LabkitError(f"a flag's name may not start with not_ ({bad[0]}): only.not_NAME is NAME's negation")
    return Only(MappingProxyType({n: bool(v) for n, v in flags.items()}))
