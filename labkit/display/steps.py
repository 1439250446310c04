"""Set-point steps as the chapters show them: a step's label, its times, the step-measures table."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

from labkit.display.numbers import Number, Text, number
from labkit.display.tables import Table, table

__all__ = [
    "counts_text",
    "span",
    "step_label",
    "step_table",
    "tally",
    "time_cell",
]


#: Columns of :func:`step_table` (a chapter may pass its own).
_STEP_HEADER = ("step (counts)", "signal", "rise (ms)", "settling (ms)", "overshoot (%)", "error (counts)")


def step_table(signals: Mapping[str, Sequence[Any]], steps: int | None = None,
               header: Sequence[str] = _STEP_HEADER) -> Table:
    """The step-measures table: for each set-point step, one row per signal.

    The same step of different signals is found by its time, not by its place in the list,
    so a signal that misses a step (a window too short to measure) leaves a row of dashes
    rather than shifting the others.

    Parameters
    ----------
    signals : mapping of str to sequences of labkit.metrics.StepMetrics
        Signal name → its step measures (:func:`labkit.metrics.segment_metrics`), in the
        order the rows should take.
    steps : int, optional
        Only the first ``steps`` set-point steps.
    header : sequence of str
        The six column titles: step, signal, rise time, settling time, overshoot, final error.

    Returns
    -------
    Table
        Times in ms to 3 significant figures (– where the window does not reach the
        measure), overshoot in % to 2 significant figures, 0 below the encoder's half count
        (:attr:`labkit.metrics.StepMetrics.seen_overshoot_pct`), final error in whole counts.
    """
    by_time: dict[float, dict[str, Any]] = {}
    for name, measures in signals.items():
        for m in measures:
            by_time.setdefault(round(m.t_step_s, 9), {})[name] = m
    times = sorted(by_time)[:steps] if steps is not None else sorted(by_time)
    rows = []
    for when in times:
        found = by_time[when]
        step = step_label(next(iter(found.values())))
        for name in signals:
            m = found.get(name)
            if m is None:
                rows.append((step, name, None, None, None, None))
                continue
            rows.append((step, name, time_cell(m.rise_time_s), time_cell(m.settling_time_s),
                         number(m.seen_overshoot_pct, "percent"), _whole(m.steady_state_error_counts)))
    return table(header, rows)


def _whole(x: float) -> str:
    """Whole counts with the minus sign of the equations (``−1``), never a negative zero."""
    n = int(round(x))
    return f"\u2212{-n}" if n < 0 else f"{n}"


def step_label(m: Any) -> str:
    """A set-point step as a table cell names it: ``3072 → 1024``.

    Parameters
    ----------
    m : labkit.metrics.StepMetrics or labkit.saturation.StepDemand
        Anything with ``setpoint_from_counts`` and ``setpoint_to_counts``.

    Returns
    -------
    str
    """
    return f"{_whole(m.setpoint_from_counts)} → {_whole(m.setpoint_to_counts)}"


def time_cell(x: float | None) -> Number | None:
    """A step's time (rise, settling, at the limit) as a table cell: ms to 3 significant figures.

    Parameters
    ----------
    x : float or None
        Seconds; None where the window does not reach the measure.

    Returns
    -------
    Number or None
        None is written "–" by :func:`labkit.display.table`.
    """
    return None if x is None else number(x, "time_ms")


def span(values: Sequence[float] | tuple[float, float] | None, kind: str = "time_ms") -> Text:
    """The range of some values as a sentence writes it: ``354–518 ms``, or ``311 ms`` when both ends show the same.

    Parameters
    ----------
    values : sequence of float
        The values (their smallest and largest are written), in the unit the format scales from.
    kind : str
        The format (:data:`labkit.display.FORMATS`).

    Returns
    -------
    Text
        "–" for no values.
    """
    if not values:
        return Text("–")
    lo, hi = number(min(values), kind), number(max(values), kind)
    return Text(str(lo) if lo.bare == hi.bare else f"{lo.bare}–{hi}")


def counts_text(x: float) -> Text:
    """Whole output counts as a sentence writes them: ``1 count``, ``3 counts``, ``0 counts``."""
    n = int(round(x))
    return Text(f"{_whole(n)} count" + ("" if abs(n) == 1 else "s"))


def tally(comparison: Any, words: Mapping[str, str]) -> Text:
    """How one signal's steps do against another's in one measure: ``more slowly on 3 of the 5 steps, ...``.

    Parameters
    ----------
    comparison : labkit.compare.MeasureComparison
    words : mapping of str to str
        The word of each group, in the order to name them (``{"slower": "more slowly",
        "faster": "faster", "tied": "as fast"}``); a group with no step is not named.

    Returns
    -------
    Text
        ``more slowly on all 5 steps``; ``more slowly on 3 of the 5 steps, faster on 1 and as
        fast on 1``; "–" when no step is compared.
    """
    n = comparison.n_compared
    found = [(word, comparison.count(group)) for group, word in words.items() if comparison.count(group)]
    if not found:
        return Text("–")
    first_word, first = found[0]
    head = f"{first_word} on " + (f"all {n} steps" if first == n else f"{first} of the {n} steps")
    rest = [f"{word} on {k}" for word, k in found[1:]]
    return Text(", ".join([head, *rest[:-1]]) + (f" and {rest[-1]}" if rest else ""))
