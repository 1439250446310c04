"""Two signals' set-point steps compared: which is slower, step by step, to the resolution of a sample.

Chapters 6 and 7 compare rise and settling times: the run against the linear simulation,
one Part's run against the other's, the virtual rig with and without its clip. The
signals are sampled every T, so a difference of times under one sample cannot be told
from none: :func:`compare_steps` counts it as a tie. Its result says, for rise and for
settling, on which steps the second signal is slower than the first, faster, or tied,
and the range of each signal's times in each group, so that a sentence about the
comparison can name its counts and its evidence.

The rule, for a measure (rise or settling time) of the same step in signals ``a`` and
``b``: with d = t_b − t_a and the resolution Δ (one sample, T),

* ``b`` is *slower* on that step when d ≥ Δ;
* ``b`` is *faster* when d ≤ −Δ;
* they are *tied* when |d| < Δ (a difference of exactly one sample is not a tie);
* the step is *missing* from the comparison when either signal has no such time there
  (it never reaches 90 %, or does not settle before the next step).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from labkit.errors import LabkitError, positive
from labkit.metrics import StepMetrics

__all__ = ["GROUPS", "MEASURES", "MeasureComparison", "StepComparison", "compare_steps", "paired_steps"]

#: The measures compared: the attribute of :class:`labkit.metrics.StepMetrics`, by name.
MEASURES = {"rise": "rise_time_s", "settling": "settling_time_s"}
#: The groups a compared step falls in (``b`` against ``a``).
GROUPS = ("slower", "faster", "tied")
#: Differences within this fraction of the resolution count as exactly one resolution (float rounding:
#: 0.474 − 0.466 is 0.00799999...).
_EDGE = 1e-9


def _key(m: StepMetrics) -> tuple[float, float, float]:
    return (round(m.t_step_s, 9), m.setpoint_from_counts, m.setpoint_to_counts)


def paired_steps(a: Sequence[StepMetrics], b: Sequence[StepMetrics]) -> tuple[tuple[StepMetrics, StepMetrics], ...]:
    """The steps of two signals that are the same step: same time and set points, in the order of ``b``.

    Parameters
    ----------
    a, b : sequences of labkit.metrics.StepMetrics
        Step measures (:func:`labkit.metrics.segment_metrics`) of two signals.

    Returns
    -------
    tuple of (StepMetrics, StepMetrics)
        The step of ``a`` and the same step of ``b``.
    """
    found = {_key(m): m for m in a}
    return tuple((found[_key(m)], m) for m in b if _key(m) in found)


@dataclass(frozen=True)
class MeasureComparison:
    """One measure (rise or settling time) of the paired steps of two signals, ``b`` against ``a``.

    Attributes
    ----------
    measure : str
        ``"rise"`` or ``"settling"`` (a key of :data:`MEASURES`).
    resolution_s : float
        The time resolution, s: a difference under it is a tie.
    a_s, b_s : tuple of (float or None)
        Each paired step's time in ``a`` and in ``b``, s (None where the signal has none).
    slower, faster, tied : tuple of int
        Indices of the paired steps where ``b`` is slower than ``a`` (by at least the
        resolution), faster (by at least it), or tied (under it).
    missing : tuple of int
        Indices of the paired steps where either signal has no such time.
    """

    measure: str
    resolution_s: float
    a_s: tuple[float | None, ...]
    b_s: tuple[float | None, ...]
    slower: tuple[int, ...]
    faster: tuple[int, ...]
    tied: tuple[int, ...]
    missing: tuple[int, ...]

    @property
    def n_steps(self) -> int:
        """Paired steps, compared or not."""
        return len(self.a_s)

    @property
    def n_compared(self) -> int:
        """Paired steps where both signals have the measure."""
        return len(self.slower) + len(self.faster) + len(self.tied)

    def count(self, group: str) -> int:
        """Steps in ``group`` (``"slower"``, ``"faster"``, ``"tied"`` or ``"missing"``)."""
        return len(self._group(group))

    @property
    def uniform(self) -> str | None:
        """The group that holds every compared step (``"slower"``, ``"faster"``, ``"tied"``), else None."""
        return next((g for g in GROUPS if self.n_compared and self.count(g) == self.n_compared), None)

    def _group(self, group: str) -> tuple[int, ...]:
        if group not in (*GROUPS, "missing"):
            raise LabkitError(f"group {group!r}: expected one of {', '.join(GROUPS)} or missing")
        return getattr(self, group)

    def times_s(self, group: str, signal: str) -> tuple[float, ...]:
        """The times of one signal (``"a"`` or ``"b"``) on the steps of a group, s."""
        if signal not in ("a", "b"):
            raise LabkitError(f"signal {signal!r}: expected 'a' or 'b'")
        times = self.a_s if signal == "a" else self.b_s
        return tuple(times[i] for i in self._group(group) if times[i] is not None)

    def range_s(self, group: str, signal: str) -> tuple[float, float] | None:
        """(shortest, longest) time of one signal on the steps of a group, s; None for an empty group."""
        times = self.times_s(group, signal)
        return (min(times), max(times)) if times else None

    def differences_s(self, group: str) -> tuple[float, ...]:
        """t_b − t_a on the steps of a group, s."""
        if group not in GROUPS:
            raise LabkitError(f"group {group!r}: expected one of {', '.join(GROUPS)}")
        return tuple(self.b_s[i] - self.a_s[i] for i in self._group(group))


@dataclass(frozen=True)
class StepComparison:
    """The paired set-point steps of two signals, ``b`` against ``a``, for rise and settling times.

    Attributes
    ----------
    pairs : tuple of (StepMetrics, StepMetrics)
        The paired steps (:func:`paired_steps`): the step of ``a``, the same step of ``b``.
    resolution_s : float
        The time resolution, s (one sample, T).
    rise, settling : MeasureComparison
        The 10–90 % rise times and the ±2 % settling times.
    """

    pairs: tuple[tuple[StepMetrics, StepMetrics], ...]
    resolution_s: float
    rise: MeasureComparison
    settling: MeasureComparison

    @property
    def n_steps(self) -> int:
        """Paired steps."""
        return len(self.pairs)

    @property
    def sides(self) -> tuple[str | None, ...]:
        """How ``b`` does against ``a`` on each paired step, rise and settling taken together.

        ``"ahead"``: faster in one, slower in neither; ``"behind"``: slower in one, faster in
        neither; ``"tied"``: tied in both; ``"mixed"``: faster in one and slower in the other;
        None: a step where neither measure is compared.
        """
        out = []
        for i in range(self.n_steps):
            groups = {g for mc in (self.rise, self.settling) for g in GROUPS if i in mc._group(g)}
            out.append(None if not groups else "mixed" if {"faster", "slower"} <= groups else
                       "ahead" if "faster" in groups else "behind" if "slower" in groups else "tied")
        return tuple(out)


def _measure(pairs, measure: str, resolution: float) -> MeasureComparison:
    attr = MEASURES[measure]
    a_s = tuple(getattr(ma, attr) for ma, _ in pairs)
    b_s = tuple(getattr(mb, attr) for _, mb in pairs)
    groups: dict[str, list[int]] = {"slower": [], "faster": [], "tied": [], "missing": []}
    edge = resolution * (1.0 - _EDGE)
    for i, (ta, tb) in enumerate(zip(a_s, b_s)):
        if ta is None or tb is None:
            groups["missing"].append(i)
        elif not (math.isfinite(ta) and math.isfinite(tb)):
            raise LabkitError(f"step {i}: {measure} times must be finite, got {ta!r} and {tb!r}")
        elif tb - ta >= edge:
            groups["slower"].append(i)
        elif ta - tb >= edge:
            groups["faster"].append(i)
        else:
            groups["tied"].append(i)
    return MeasureComparison(measure, resolution, a_s, b_s, *(tuple(groups[g]) for g in (*GROUPS, "missing")))


def compare_steps(a: Sequence[StepMetrics], b: Sequence[StepMetrics], resolution_s: float) -> StepComparison:
    """Compare the rise and settling times of the steps two signals share, ``b`` against ``a``.

    Parameters
    ----------
    a, b : sequences of labkit.metrics.StepMetrics
        Step measures of two signals under the same set points (steps are paired by their
        time and set points, :func:`paired_steps`).
    resolution_s : float
        The time resolution, s: the sample time T of the signals. A difference under it is
        a tie; one of exactly one resolution is not.

    Returns
    -------
    StepComparison

    Raises
    ------
    LabkitError
        A resolution that is not a positive number, or a time that is not finite.
    """
    res = positive("resolution_s", resolution_s)
    pairs = paired_steps(a, b)
    return StepComparison(pairs, res, _measure(pairs, "rise", res), _measure(pairs, "settling", res))

