"""The lab checklist's tables (chapter 11): the numbers to type, and the files to record."""

from __future__ import annotations

from types import MappingProxyType
from typing import Any

from labkit.display.files import path
from labkit.display.numbers import Format, Number, number
from labkit.display.tables import Table, table

__all__ = [
    "RECORD_STATES",
    "record_state",
    "record_table",
    "typed_table",
]


#: How the typed-numbers table names each number (Markdown math) and its unit.
_TYPED_LABELS = MappingProxyType({"a1": "$a_1$", "a2": "$a_2$", "c0": "$c_0$ (V per rad/s)",
                                  "c1": "$c_1$ (V per rad/s)", "K": "$K$ (1/s)"})

#: The state words of :func:`record_table` (chapter 11 says what each means).
RECORD_STATES = ("done", "not made", "mismatch", "to record", "recorded")


def typed_table(checklist: Any) -> Table:
    """The five numbers to type into the rig, written with exactly the decimals they are typed with.

    Parameters
    ----------
    checklist : labkit.checklist.Checklist

    Returns
    -------
    Table
        Columns: number (with unit), type (the typed value), decimals.
    """
    rows = [(_TYPED_LABELS[t.name], Number(t.typed, Format(sig=None, decimals=t.decimals)), t.decimals)
            for t in checklist.typed]
    return table(("number", "type", "decimals"), rows)


def record_state(item: Any) -> str:
    """The state word of a run (:class:`labkit.checklist.RunItem`) or step test (:class:`~labkit.checklist.StepTestItem`).

    ``"to record"`` (not there yet), ``"recorded"`` (a step test that is there), and for a
    recorded run ``"mismatch"`` (another sample time or other set points than the lab's),
    ``"not made"`` (the verdict: not made with the design) or ``"done"``.
    """
    if hasattr(item, "recorded"):
        if not item.recorded:
            return "to record"
        if not item.run_ok:
            return "mismatch"
        return "done" if item.made_with_design else "not made"
    return "recorded" if item.exists else "to record"


def record_table(checklist: Any) -> Table:
    """The files a lab session records: the step tests, then Part A's and Part B's runs.

    Parameters
    ----------
    checklist : labkit.checklist.Checklist

    Returns
    -------
    Table
        Columns: file (as the lab names it, or the course's name of a step test the lab
        does not name yet), key (the lab file's key that names it, or would), arm (mm),
        state (:func:`record_state`).
    """
    rows = []
    for s in checklist.step_tests:
        shown = path(s.path) if s.path is not None else s.course_file
        rows.append((shown, f"`{s.key}`", None if s.arm_mm is None else number(s.arm_mm, "arm"), record_state(s)))
    for r in checklist.runs:
        rows.append((path(r.path), f"`{r.key}`", number(r.arm_mm, "arm"), record_state(r)))
    return table(("file", "key", "arm (mm)", "state"), rows)
