"""The hand-in report's own pieces (``book/12_report``): its title page's lines, its table of files."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from labkit.display.numbers import Markdown, number
from labkit.display.tables import Table, table

__all__ = [
    "REPORT_DPI",
    "STUDENT_LABELS",
    "report_files_table",
    "student_lines",
]

#: The resolution of the report's figures, dots per inch: twice the book's, so that a figure printed
#: across the text width of A4 is as sharp as its text.
REPORT_DPI = 200

#: The ``[student]`` keys of the lab file, in the order the title page lists them, with their labels.
STUDENT_LABELS = {"name": "Name", "student_number": "Student number", "group": "Group", "bench": "Bench",
                  "date": "Date"}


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
        One line per value given (what the file leaves out is left out), the name first;
        empty when the lab file gives none.
    """
    given = [(label, getattr(student, key)) for key, label in STUDENT_LABELS.items() if getattr(student, key)]
    return Markdown("\\\n".join(f"**{label}:** {_escape(value)}" for label, value in given))


def report_files_table(files: Sequence[Any], header: Sequence[str]) -> Table:
    """The files a report is computed from (:func:`labkit.handin.report_files`): role, file, size, digest.

    Parameters
    ----------
    files : sequence of labkit.handin.ReportFile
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
