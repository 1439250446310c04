"""The hand-in report's own pieces (``book/12_report``): its title page's lines, its table of files."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from labkit.display.numbers import FORMATS, Markdown, and_list, format_text, number
from labkit.display.runs import with_error
from labkit.display.tables import Table, table
from labkit.keys import STUDENT_KEYS

__all__ = [
    "REPORT_DPI",
    "coefficient_names",
    "design_numbers",
    "report_files_table",
    "student_lines",
]

#: The resolution of the report's figures, dots per inch: twice the book's, so that a figure printed
#: across the text width of A4 is as sharp as its text.
REPORT_DPI = 200

def _escape(text: str) -> str:
    """A value typed by a student, as literal Markdown text (no emphasis, no roles, no math)."""
    return "".join("\\" + c if c in "\\`*_{}[]<>()#+-.!|$~:" else c for c in text)


def student_lines(student: Any) -> Markdown:
    """The title page's lines: each ``[student]`` value the lab file gives, with its label.

    Parameters
    ----------
    student : labkit.config.StudentConfig

    Returns
    -------
    Markdown
        One line per value given, labelled and in the order of :data:`labkit.keys.STUDENT_KEYS`
        (what the file leaves out is left out), the name first;
        empty when the lab file gives none.
    """
    given = [(k.label, getattr(student, k.field)) for k in STUDENT_KEYS if getattr(student, k.field)]
    return Markdown("\\\n".join(f"**{label}:** {_escape(value)}" for label, value in given))


def report_files_table(files: Sequence[Any], header: Sequence[str]) -> Table:
    """The files a report is computed from (:func:`labkit.lab.report_files`): role, file, size, digest.

    Parameters
    ----------
    files : sequence of labkit.lab.ReportFile
    header : sequence of str
        The four column titles: role, file, size in bytes, the digest's first hex digits.

    Returns
    -------
    Table
        One row per file: its role, its name, its size in bytes (whole, with thin-space
        thousands) and the first hex digits of its SHA-256 digest, as code.
    """
    rows = [(f.role, _escape(f.path.name), number(f.size_bytes, sig=None, decimals=0), f"`{f.digest_prefix}`")
            for f in files]
    return table(header, rows)


#: The symbols of the law's numbers (:data:`labkit.identify.COEFFICIENTS`) and of a design's
#: (:data:`labkit.ran_design.DESIGN_NUMBERS`), as the equations write them, with the format of each.
_SYMBOLS = {"a2": ("a_2", "a2"), "c0": ("c_0", "c0"), "c1": ("c_1", "c1"), "two_K": ("2K", "K"),
            "A": ("A", "A"), "B": ("B", "B"), "tau": ("\\tau", "tau"), "sample_time": ("T", "T"), "K": ("K", "K")}


def coefficient_names(names: Sequence[str]) -> Markdown:
    """Numbers of a law or a design named as the equations name them: ``$c_0$ and $c_1$``.

    Parameters
    ----------
    names : sequence of str
        Keys of the law (``"a2"``, ``"c0"``, ``"c1"``, ``"two_K"``) or of a design (``"A"``,
        ``"B"``, ``"tau"``, ``"sample_time"``, ``"K"``); at least one.

    Returns
    -------
    Markdown
    """
    return Markdown(and_list([f"${_SYMBOLS[n][0]}$" for n in names]))


def design_numbers(differences: Sequence[Any], ran: bool) -> Markdown:
    """Numbers of the design the rig ran (:attr:`labkit.lab.Part.ran_design_differences`), or of the lab file's.

    Parameters
    ----------
    differences : sequence of labkit.ran_design.DesignDifference
        The numbers to name, in their order; at least one.
    ran : bool
        The ran design's values with their standard errors, as chapters 6 and 7 write them
        (:func:`labkit.display.runs.with_error`: ``$B$ = 0.145 ± 0.002 s``), else
        the lab file's design's (``$B$ = 0.1039 s``).

    Returns
    -------
    Markdown
        The numbers joined as a sentence lists them, each in the book's format for its kind.
    """
    def one(d: Any) -> str:
        symbol, kind = _SYMBOLS[d.key]
        value = with_error(d.ran, d.stderr, kind) if ran else format_text(d.lab, FORMATS[kind])
        return f"${symbol}$ = {value}"

    return Markdown(and_list([one(d) for d in differences]))
