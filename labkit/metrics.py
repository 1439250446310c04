"""Step-response measures: rise time, settling time, overshoot, steady-state error.

For a set-point step from ``s0`` to ``s1`` at ``t_step`` the response is
normalised, x(t) = (y(t) − s0)/(s1 − s0), over the window [t_step, t_end):

* rise time: from the first time x reaches 0.1 to the first time it reaches
  0.9 (10–90 %), each crossing interpolated linearly between samples;
* settling time: from t_step until the response enters the ±2 % band about s1
  for the last time (interpolated), i.e. it stays within 0.02·|s1 − s0| of s1
  up to the end of the window;
* overshoot: the largest excursion beyond s1 in percent of the step, 0 if none;
* steady-state error: s1 minus the last output of the window, in the output's units.

Measures that the window does not reach (the response never gets to 90 %, or is
outside the band at the last sample) are ``None``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.errors import LabkitError, finite, positive
from labkit.units import PWM_LIMIT

__all__ = ["OVERSHOOT_RESOLUTION_COUNTS", "StepMetrics", "first_crossing", "largest_overshoot", "limit_time_s",
           "overshoot_counts", "seen_overshoot_pct", "segment_metrics", "step_metrics"]

#: Settling band, fraction of the step.
SETTLING_BAND = 0.02
#: The smallest overshoot the output encoder can show, output counts: a response that never gets
#: half a count past its set point reads the set point itself (a linear simulation's 10⁻¹¹ % of
#: rounding is no overshoot).
OVERSHOOT_RESOLUTION_COUNTS = 0.5


@dataclass(frozen=True)
class StepMetrics:
    """Measures of one set-point step.

    Attributes
    ----------
    rise_time_s : float or None
        10–90 % rise time, s.
    settling_time_s : float or None
        Time from the step to the last entry into the ±2 % band, s.
    overshoot_pct : float
        Peak excursion beyond the new set point, % of the step (≥ 0).
    steady_state_error_counts : float
        New set point minus the last output of the window, counts (the output's units).
    t_step_s : float
        Time of the set-point change the step belongs to, s. Signals run under
        the same set point share it (:func:`segment_metrics` makes steps from the
        set point only), so a table pairs their rows by this time.
    setpoint_from_counts, setpoint_to_counts : float
        Set point before and after the step, counts.
    """

    rise_time_s: float | None
    settling_time_s: float | None
    overshoot_pct: float
    steady_state_error_counts: float
    t_step_s: float
    setpoint_from_counts: float
    setpoint_to_counts: float

    @property
    def seen_overshoot_pct(self) -> float:
        """The overshoot as the encoder can show it, % of the step (:func:`seen_overshoot_pct`)."""
        return seen_overshoot_pct(self)


def _as_1d(name: str, x: Any) -> np.ndarray:
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise LabkitError(f"{name}: expected numbers") from exc
    if a.ndim != 1:
        raise LabkitError(f"{name}: expected a 1-D sequence, got shape {a.shape}")
    if not np.all(np.isfinite(a)):
        raise LabkitError(f"{name}: holds NaN or Inf")
    return a


def _signals(time_s: Any, setpoint: Any, name: str, signal: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``time_s``, ``setpoint`` and the signal called ``name`` as 1-D arrays of one length, at least 2 samples."""
    t, r, x = _as_1d("time_s", time_s), _as_1d("setpoint", setpoint), _as_1d(name, signal)
    if not (t.size == r.size == x.size):
        raise LabkitError(f"time_s, setpoint and {name} differ in length ({t.size}, {r.size}, {x.size})")
    if t.size < 2:
        raise LabkitError("need at least 2 samples")
    return t, r, x


def first_crossing(t: np.ndarray, x: np.ndarray, level: float) -> float | None:
    """First time ``x`` reaches ``level`` from below, interpolated linearly between samples.

    Parameters
    ----------
    t, x : numpy.ndarray
        Sample times and values.
    level : float

    Returns
    -------
    float or None
        The crossing time; ``t[0]`` if ``x`` starts at or above the level; None if it never gets there.
    """
    idx = np.flatnonzero(x >= level)
    if idx.size == 0:
        return None
    i = int(idx[0])
    if i == 0:
        return float(t[0])
    x0, x1 = x[i - 1], x[i]
    return float(t[i - 1] + (level - x0) / (x1 - x0) * (t[i] - t[i - 1]))


def step_metrics(
    time_s: Any,
    output: Any,
    setpoint_from: float,
    setpoint_to: float,
    t_step_s: float,
    t_end_s: float | None = None,
) -> StepMetrics:
    """Measures of the response to one set-point step.

    Parameters
    ----------
    time_s : array-like
        Sample times, s, increasing.
    output : array-like
        Response, counts (or any unit: the error is in the same unit).
    setpoint_from, setpoint_to : float
        Set point before and after the step (must differ).
    t_step_s : float
        Time of the step, s.
    t_end_s : float, optional
        End of the window (exclusive), s; default: the last sample is included.

    Returns
    -------
    StepMetrics
        Rise time, settling time, overshoot and steady-state error.
    """
    t = _as_1d("time_s", time_s)
    y = _as_1d("output", output)
    if t.size != y.size:
        raise LabkitError(f"time_s and output differ in length ({t.size} and {y.size})")
    if t.size > 1 and not np.all(np.diff(t) > 0):
        raise LabkitError("time_s: must be strictly increasing")
    s0, s1 = float(setpoint_from), float(setpoint_to)
    if not (math.isfinite(s0) and math.isfinite(s1)) or s0 == s1:
        raise LabkitError(f"setpoint_from={setpoint_from!r}, setpoint_to={setpoint_to!r}: expected two different numbers")
    end = math.inf if t_end_s is None else float(t_end_s)
    sel = (t >= float(t_step_s)) & (t < end)
    if np.count_nonzero(sel) < 2:
        raise LabkitError(f"window [{t_step_s!r}, {t_end_s!r}) s holds fewer than 2 samples")
    tw, yw = t[sel], y[sel]
    x = (yw - s0) / (s1 - s0)
    t10 = first_crossing(tw, x, 0.1)
    t90 = first_crossing(tw, x, 0.9)
    rise = None if (t10 is None or t90 is None) else t90 - t10
    outside = np.flatnonzero(np.abs(x - 1.0) > SETTLING_BAND)
    if outside.size == 0:
        settle: float | None = 0.0
    elif outside[-1] == x.size - 1:
        settle = None
    else:
        i = int(outside[-1])
        # x enters the band on the edge nearest x[i], between samples i and i+1
        edge = 1.0 + SETTLING_BAND if x[i] > 1.0 else 1.0 - SETTLING_BAND
        frac = (edge - x[i]) / (x[i + 1] - x[i])
        settle = float(tw[i] + frac * (tw[i + 1] - tw[i]) - float(t_step_s))
    overshoot = max(0.0, float(np.max(x)) - 1.0) * 100.0
    return StepMetrics(
        rise_time_s=rise,
        settling_time_s=settle,
        overshoot_pct=overshoot,
        steady_state_error_counts=float(s1 - yw[-1]),
        t_step_s=float(t_step_s),
        setpoint_from_counts=s0,
        setpoint_to_counts=s1,
    )


def segment_metrics(time_s: Any, setpoint: Any, output: Any, initial: float = 0.0) -> tuple[StepMetrics, ...]:
    """Measures of every set-point step of a run-like signal.

    Only changes of the set point make steps; the output never does. The set
    point before the first sample is ``initial``, 0 counts by default: the rig
    zeroes its counters where the arm rests when a run starts. So a set point
    that already differs from ``initial`` at the first sample is a step from
    ``initial`` at that sample (the course's runs ask for 3072 counts from
    sample 0: their first move is a real step from rest), and a set point equal
    to ``initial`` there is no step, wherever the output's first sample lies (an
    arm resting 2 counts off is not a step, nor is an output already at the set
    point). Each window runs from its set-point change to the next one, or to
    the end. The steps, their times and set points therefore depend on the set
    point alone, and every signal run under the same set point gets the same
    list, step for step: tables can pair signals by ``t_step_s``.

    Parameters
    ----------
    time_s : array-like
        Sample times, s.
    setpoint : array-like
        Set point per sample, counts.
    output : array-like
        Response per sample, counts.
    initial : float, optional
        Set point before the first sample, counts (default 0, the rest position
        where the rig zeroes its counters). Give the set point the signal was
        at before it starts, for a signal cut out of a longer run.

    Returns
    -------
    tuple of StepMetrics
        One per step, in time order.
    """
    t, r, y = _signals(time_s, setpoint, "output", output)
    starts, before = _step_starts(r, initial)
    result = []
    for j, i in enumerate(starts):
        t_end = float(t[starts[j + 1]]) if j + 1 < starts.size else None
        result.append(step_metrics(t, y, float(before[i]), float(r[i]), float(t[i]), t_end))
    return tuple(result)


def _step_starts(r: np.ndarray, initial: float) -> tuple[np.ndarray, np.ndarray]:
    """Samples where the set point changes (a step starts), and the set point before each sample."""
    before = np.concatenate([[float(finite("initial", initial))], r[:-1]])
    return np.flatnonzero(r != before), before


# --- chapter 7: overshoot in counts, and how long the drive sits at its limit in each step


def overshoot_counts(m: StepMetrics) -> float:
    """A step's overshoot in the output's units (counts): its overshoot % of the step's size.

    Parameters
    ----------
    m : StepMetrics
        One step of a run or simulation, as :func:`segment_metrics` measured it.

    Returns
    -------
    float
        Output counts past the set point, ≥ 0; 0 for a step that does not overshoot.
    """
    return m.overshoot_pct / 100.0 * abs(m.setpoint_to_counts - m.setpoint_from_counts)


def seen_overshoot_pct(m: StepMetrics) -> float:
    """A step's overshoot as the encoder can show it, % of the step: 0 below :data:`OVERSHOOT_RESOLUTION_COUNTS`.

    Parameters
    ----------
    m : StepMetrics
        As for :func:`overshoot_counts`.

    Returns
    -------
    float
        ``m.overshoot_pct`` where :func:`overshoot_counts` reaches the resolution, else 0.0: a
        simulation's fraction of a count past the set point reads as no overshoot.
    """
    return 0.0 if overshoot_counts(m) < OVERSHOOT_RESOLUTION_COUNTS else m.overshoot_pct


def largest_overshoot(measures) -> StepMetrics | None:
    """The step of a signal that overshoots most (in counts), or None when none overshoots by the encoder's resolution.

    Parameters
    ----------
    measures : sequence of StepMetrics

    Returns
    -------
    StepMetrics or None
        None also for no steps.
    """
    worst = max(measures, key=overshoot_counts, default=None)
    return None if worst is None or overshoot_counts(worst) < OVERSHOOT_RESOLUTION_COUNTS else worst


def limit_time_s(time_s: Any, setpoint: Any, pwm: Any, limit: float = PWM_LIMIT, initial: float = 0.0) -> tuple[float, ...]:
    """Time the drive sits at its limit in each set-point step, s.

    The steps and their windows are those of :func:`segment_metrics` (same set point,
    same ``initial``), so the result pairs with its measures step for step.

    Parameters
    ----------
    time_s : array-like
        Sample times, s (evenly spaced).
    setpoint : array-like
        Set point per sample, counts.
    pwm : array-like
        Logged drive per sample, PWM units.
    limit : float
        The clip level, PWM units (default the rig software's ±126).
    initial : float, optional
        Set point before the first sample, counts.

    Returns
    -------
    tuple of float
        One per step: samples with ``|pwm| >= limit`` in the step's window, times the sample time.
    """
    t, r, p = _signals(time_s, setpoint, "pwm", pwm)
    dt = float(t[1] - t[0])
    starts = _step_starts(r, initial)[0].tolist() + [t.size]
    at_limit = np.abs(p) >= positive("limit", limit)
    return tuple(float(np.count_nonzero(at_limit[i:j])) * dt for i, j in zip(starts[:-1], starts[1:]))
