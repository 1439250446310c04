"""Tables and blocks of Markdown: shown the same way in both renderers.

A table writes one minus sign, as the text does: a :class:`~labkit.display.numbers.Number` cell
is written with "−" (U+2212), and in a cell given as a string a hyphen that starts a number
(``-0.5``, ``(-3 %)``) becomes "−" too; code in backticks is left as it is.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

import re

from labkit.display.numbers import MINUS, Number, format_text

__all__ = [
    "minus_signs",
    "Table",
    "table",
    "Block",
    "listing",
    "Note",
]


#: A hyphen-minus that starts a number: not after a letter, digit, point or another hyphen.
_HYPHEN_NUMBER = re.compile(r"(?<![\w.\-])-(?=\.?\d)")


def minus_signs(text: str) -> str:
    """``text`` with each hyphen-minus that starts a number written as "−", outside `code`.

    Parameters
    ----------
    text : str

    Returns
    -------
    str
    """
    parts = re.split(r"(`+[^`]*`+)", text)
    return "".join(p if p.startswith("`") else _HYPHEN_NUMBER.sub(MINUS, p) for p in parts)


def _cell(x: Any) -> str:
    if x is None:
        return "–"
    if isinstance(x, Number):
        return x.bare
    if isinstance(x, str):
        return minus_signs(x).replace("|", "\\|")
    if isinstance(x, (int, np.integer)) and not isinstance(x, bool):
        return str(int(x))
    return format_text(x)


@dataclass(frozen=True)
class Table:
    """A table, shown as Markdown (a GitHub-style table) in both renderers.

    Attributes
    ----------
    header : tuple of str
        Column titles (with units: ``"rise time (ms)"``).
    rows : tuple of tuple of str
        The cells, already written (see :func:`table`).
    """

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]

    def _repr_markdown_(self) -> str:
        lines = ["| " + " | ".join(self.header) + " |", "|" + "|".join(["---"] * len(self.header)) + "|"]
        lines += ["| " + " | ".join(r) + " |" for r in self.rows]
        return "\n".join(lines)

    def __repr__(self) -> str:
        return self._repr_markdown_()


def table(header: Sequence[str], rows: Iterable[Sequence[Any]]) -> Table:
    """A :class:`Table`; cells are strings, :class:`Number` (written without unit), numbers or None (–).

    Parameters
    ----------
    header : sequence of str
    rows : iterable of sequences
        One sequence per row, as long as the header.

    Returns
    -------
    Table
    """
    head = tuple(str(h) for h in header)
    body = []
    for row in rows:
        cells = tuple(_cell(x) for x in row)
        if len(cells) != len(head):
            raise ValueError(f"a row has {len(cells)} cells, the header {len(head)}")
        body.append(cells)
    return Table(head, tuple(body))


@dataclass(frozen=True)
class Block:
    """A block of Markdown (a code listing, a short list), shown as Markdown in both renderers.

    Attributes
    ----------
    markdown : str
    """

    markdown: str

    def _repr_markdown_(self) -> str:
        return self.markdown

    def __repr__(self) -> str:
        return self.markdown


def listing(text: str, language: str = "") -> Block:
    """A file's text or commands as a fenced code block.

    Parameters
    ----------
    text : str
    language : str
        The fence's language (``"toml"``, ``"console"``), for highlighting.

    Returns
    -------
    Block
    """
    import re

    body = text.rstrip("\n")
    fence = "`" * max(3, 1 + max((len(run) for run in re.findall(r"`+", body)), default=0))
    return Block(f"{fence}{language}\n{body}\n{fence}")


@dataclass(frozen=True)
class Note:
    """A titled admonition, shown as MyST Markdown in both renderers (the output of a code cell).

    Attributes
    ----------
    title : str
    body : str
        MyST Markdown; math between ``$`` signs.
    """

    title: str
    body: str

    def _repr_markdown_(self) -> str:
        return f"```{{admonition}} {self.title}\n{self.body}\n```"

    def __repr__(self) -> str:
        return self._repr_markdown_()

