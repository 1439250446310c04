"""The lab checklist (chapter 11): the numbers to type as they are typed, and the table of files to record."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from labkit.display.files import path
from labkit.display.numbers import Format, Number, number
from labkit.display.tables import Table, table

__all__ = [
    "record_state",
    "record_table",
    "TypedNumbers",
    "typed_numbers",
]


#: The state words of :func:`record_table` (chapter 11 says what each means).
_RECORD_STATES = ("made", "not made", "mismatch", "to record", "not found", "recorded")
#: A run's word for each :attr:`labkit.lab.Part.state` (a recorded run off the lab's terms is a "mismatch").
_RUN_STATES = {"made": "made", "not made": "not made", "not recorded": "to record", "file missing": "not found"}


@dataclass(frozen=True)
class TypedNumbers:
    """The five numbers to type into the rig, each a :class:`Number` with exactly the decimals it is typed with.

    Attributes
    ----------
    a1, a2, c0, c1 : Number
        The coefficients (c0 and c1 in V per rad/s, written without the unit).
    K : Number
        The position gain, 1/s (written with its unit).
    """

    a1: Number
    a2: Number
    c0: Number
    c1: Number
    K: Number


def typed_numbers(checklist: Any) -> TypedNumbers:
    """The five numbers of a checklist (:attr:`labkit.checklist.Checklist.typed`) as they are typed.

    Parameters
    ----------
    checklist : labkit.checklist.Checklist

    Returns
    -------
    TypedNumbers
    """
    return TypedNumbers(**{t.name: Number(t.typed, Format(sig=None, decimals=t.decimals, unit="1/s" if t.name == "K"
                                                          else "")) for t in checklist.typed})


def record_state(item: Any) -> str:
    """The state word of a run (:class:`labkit.checklist.RunItem`) or step test (:class:`~labkit.checklist.StepTestItem`).

    A step test: ``"recorded"`` (there) or ``"to record"``. A run, from its state
    (:attr:`labkit.lab.Part.state`): ``"to record"`` (the lab file names none yet), ``"not found"``
    (it names a file that is not there), ``"mismatch"`` (recorded at another sample time or with
    other set points than the lab's), ``"not made"`` (the verdict: not made with the design) or
    ``"made"``.
    """
    if hasattr(item, "state"):
        if item.recorded and not item.run_ok:
            return "mismatch"
        return _RUN_STATES[item.state]
    return "recorded" if item.exists else "to record"


def record_table(checklist: Any, root: Path | None) -> Table:
    """The files a lab session records: the step tests, then Part A's and Part B's runs.

    Parameters
    ----------
    checklist : labkit.checklist.Checklist
    root : Path or None
        The project folder the files are named from (:attr:`labkit.lab.Lab.project_folder`), as
        for :func:`labkit.display.path`.

    Returns
    -------
    Table
        Columns: file (as the lab names it, or the course's name of a step test the lab
        does not name yet; "–" for a run it names none for yet), key (the lab file's key that names it, or would), arm (mm),
        state (:func:`record_state`).
    """
    rows = []
    for s in checklist.step_tests:
        shown = path(s.path, root) if s.path is not None else s.course_file
        rows.append((shown, f"`{s.key}`", None if s.arm_mm is None else number(s.arm_mm, "arm"), record_state(s)))
    for r in checklist.runs:
        shown = path(r.path, root) if r.path is not None else "–"
        rows.append((shown, f"`{r.key}`", number(r.arm_mm, "arm"), record_state(r)))
    return table(("file", "key", "arm (mm)", "state"), rows)
