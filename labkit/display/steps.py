"""Set-point steps: the step-measures table, and the pieces that pair and compare steps."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from labkit.display.numbers import Number, Text, number
from labkit.display.tables import Table, table

__all__ = [
    "OVERSHOOT_NOISE_COUNTS",
    "step_overshoot",
    "STEP_TABLE_HEADER",
    "step_table",
    "step_label",
    "time_cell",
    "paired_steps",
    "rises_faster",
    "how_many",
    "ties",
    "overshoot",
]


#: An overshoot smaller than this, output counts, is none: the encoder cannot show it (a linear
#: model's rounding, 10⁻¹¹ %, would otherwise be printed).
OVERSHOOT_NOISE_COUNTS = 0.5


def step_overshoot(m: Any) -> Number:
    """A step's overshoot in %, as the book shows it: 0 when it is below :data:`OVERSHOOT_NOISE_COUNTS`.

    Parameters
    ----------
    m : labkit.metrics.StepMetrics

    Returns
    -------
    Number
    """
    from labkit.metrics import overshoot_counts

    return number(0.0 if overshoot_counts(m) < OVERSHOOT_NOISE_COUNTS else m.overshoot_pct, "percent")


#: Columns of :func:`step_table`.
STEP_TABLE_HEADER = ("step (counts)", "signal", "rise time (ms)", "settling time (ms)", "overshoot (%)",
                     "final error (counts)")


def step_table(signals: Mapping[str, Sequence[Any]], steps: int | None = None) -> Table:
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

    Returns
    -------
    Table
        Times in ms to 3 significant figures (– where the window does not reach the
        measure), overshoot in % to 2 significant figures (:func:`step_overshoot`), final error in
        whole counts.
    """
    by_time: dict[float, dict[str, Any]] = {}
    for name, measures in signals.items():
        for m in measures:
            by_time.setdefault(round(m.t_step_s, 9), {})[name] = m
    times = sorted(by_time)[:steps] if steps is not None else sorted(by_time)
    rows = []
    for when in times:
        found = by_time[when]
        first = next(iter(found.values()))
        step = step_label(first)
        for name in signals:
            m = found.get(name)
            if m is None:
                rows.append((step, name, "–", "–", "–", "–"))
                continue
            rows.append((step, name, time_cell(m.rise_time_s), time_cell(m.settling_time_s),
                         step_overshoot(m).bare,
                         f"{int(round(m.steady_state_error_counts)) + 0:d}"))
    return table(STEP_TABLE_HEADER, rows)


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
    return f"{m.setpoint_from_counts:.0f} → {m.setpoint_to_counts:.0f}"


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


def paired_steps(a: Sequence[Any], b: Sequence[Any]) -> list[tuple[Any, Any, int, int]]:
    """The steps of two signals that are the same step (same time and set points).

    Parameters
    ----------
    a, b : sequences of labkit.metrics.StepMetrics

    Returns
    -------
    list of (StepMetrics, StepMetrics, int, int)
        The step of ``a``, the same step of ``b``, and their indices, in the order of ``b``.
    """
    key = {(round(m.t_step_s, 9), m.setpoint_from_counts, m.setpoint_to_counts): i for i, m in enumerate(a)}
    out = []
    for j, m in enumerate(b):
        i = key.get((round(m.t_step_s, 9), m.setpoint_from_counts, m.setpoint_to_counts))
        if i is not None:
            out.append((a[i], m, i, j))
    return out


def rises_faster(a: Any, b: Any) -> bool | None:
    """Whether step ``b`` rises faster than step ``a``, at the digits the book shows.

    Parameters
    ----------
    a, b : labkit.metrics.StepMetrics

    Returns
    -------
    bool or None
        None for a tie to the digits shown, or when either has no rise time.
    """
    if a.rise_time_s is None or b.rise_time_s is None:
        return None
    ta, tb = (float(number(m.rise_time_s, "time_ms").bare) for m in (a, b))
    return None if ta == tb else tb < ta


def how_many(k: int, n: int) -> str:
    """``every step``, ``no step`` or ``k of the n steps``.

    Parameters
    ----------
    k, n : int
        How many steps, of how many.

    Returns
    -------
    str
    """
    return "every step" if k == n else ("no step" if k == 0 else f"{k} of the {n} steps")


def ties(pairs: Sequence[Any]) -> str:
    """`` (and as fast, to the digits shown, on 1)`` for paired steps whose rise times show the same, else ``""``.

    Parameters
    ----------
    pairs : sequence of tuples
        Pairs of steps, as :func:`paired_steps` gives them.

    Returns
    -------
    str
    """
    n = sum(1 for a, b, *_ in pairs
            if a.rise_time_s is not None and b.rise_time_s is not None and rises_faster(a, b) is None)
    return f" (and as fast, to the digits shown, on {n})" if n else ""


def overshoot(measures: Sequence[Any]) -> Text:
    """The largest overshoot of a signal's steps, as a phrase: ``overshoots by up to 0.22 % (6.8 counts)``.

    Parameters
    ----------
    measures : sequence of labkit.metrics.StepMetrics

    Returns
    -------
    Text
        "does not overshoot by as much as half a count" when no step overshoots by that much.
    """
    from labkit.metrics import overshoot_counts

    counts = [overshoot_counts(m) for m in measures]
    i = int(np.argmax(counts))
    if counts[i] < OVERSHOOT_NOISE_COUNTS:
        return Text("does not overshoot by as much as half a count")
    return Text(f"overshoots by up to {number(measures[i].overshoot_pct, 'percent')} "
                f"({number(counts[i], 'counts')}, step {step_label(measures[i])})")

