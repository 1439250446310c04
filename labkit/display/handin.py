"""The hand-in report's own pieces (``book/12_report``): its title page's lines."""

from __future__ import annotations

from typing import Any

from labkit.display.numbers import Markdown

__all__ = [
    "STUDENT_LABELS",
    "student_lines",
]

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
        a line saying how to add them when the lab file has no ``[student]`` values at all.
    """
    given = [(label, getattr(student, key)) for key, label in STUDENT_LABELS.items() if getattr(student, key)]
    if not given:
        return Markdown("*The lab file has no `[student]` table: add one with your name, student number, group or "
                        "bench and the date, and they show here.*")
    return Markdown("\\\n".join(f"**{label}:** {_escape(value)}" for label, value in given))
