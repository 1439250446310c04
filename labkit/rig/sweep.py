"""A run's controller on other arms, other amounts of gear play or other switches (one batch).

Each member of the sweep is modelled as every comparison of the model with a run is
(:mod:`labkit.rig.replay`): the run's set points and sample time, the shipped parameters,
the encoder slip at the phase estimated from the run itself. Only the arm length, the
gear play (a multiple of the calibrated play) and the switches change from member to
member.
"""

from __future__ import annotations

import itertools
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any, Sequence

import numpy as np
import pandas as pd

from labkit.errors import LabkitError
from labkit.metrics import StepMetrics, largest_overshoot, overshoot_counts, segment_metrics
from labkit.rig.params import ARM_RANGE_MM, FULL, RigParams, Switches, check_arm
from labkit.rig.replay import _replay_inputs, estimate_slip_phase
from labkit.rig.simulate import simulate_runs_batch

if TYPE_CHECKING:  # pragma: no cover
    from labkit.io import LabFile

__all__ = ["ROBUSTNESS_ARMS_MM", "ROBUSTNESS_PLAY", "Member", "Sweep", "robustness_arms", "sweep"]

#: The arm lengths of the robustness sweep: five, evenly over the calibrated range, mm.
ROBUSTNESS_ARMS_MM = tuple(float(a) for a in np.linspace(ARM_RANGE_MM[0], ARM_RANGE_MM[1], 5))
#: The gear play of the robustness sweep, in multiples of the calibrated play.
ROBUSTNESS_PLAY = (0.0, 1.0, 2.0, 3.0)


def robustness_arms(arm_mm: float) -> tuple[float, ...]:
    """The robustness sweep's arms with ``arm_mm`` added when it is not one of them, in order, mm.

    Parameters
    ----------
    arm_mm : float
        The arm of the run the sweep starts from, mm.

    Returns
    -------
    tuple of float
    """
    return tuple(sorted(set(ROBUSTNESS_ARMS_MM) | {float(arm_mm)}))


@dataclass(frozen=True)
class Member:
    """One run of a sweep: its arm, its gear play and its step measures.

    Attributes
    ----------
    arm_mm : float
        Arm length, mm.
    play : float
        Gear play, in multiples of the calibrated play.
    steps : tuple of StepMetrics
        Its set-point steps measured (:func:`labkit.metrics.segment_metrics`).
    """

    arm_mm: float
    play: float
    steps: tuple[StepMetrics, ...]

    @property
    def settles(self) -> bool:
        """Every step enters the ±2 % band for good before the next one."""
        return all(m.settling_time_s is not None for m in self.steps)

    @property
    def settling_s(self) -> float | None:
        """Its longest settling time over the steps, s (None when a step never settles)."""
        return max(m.settling_time_s for m in self.steps) if self.settles and self.steps else None


@dataclass(frozen=True)
class Sweep:
    """The virtual rig over a grid of switches × gear play × arm length, under one run's set points.

    Arrays indexed ``[switches, play, arm]`` follow the order of :attr:`switches`,
    :attr:`play_factors` and :attr:`arms_mm`.

    Attributes
    ----------
    arms_mm : tuple of float
        Arm lengths, mm.
    play_factors : tuple of float
        Gear play, in multiples of the calibrated play.
    switches : tuple of Switches
        The model's non-idealities of each member.
    play_output_rad : float
        The calibrated play, rad at the output shaft.
    slip_phase_counts : float
        Encoder-slip phase of every member, motor counts (estimated from the run).
    T_s : float
        Control period, s (the run's).
    time_s, setpoint_counts : numpy.ndarray
        Sample times (s) and the run's set points (output counts), shape (samples,).
    output_counts : numpy.ndarray
        Output position of each member, output counts, shape (samples, switches, play, arms); read-only.
    steps : tuple
        ``steps[i][j][k]``: the step measures (:func:`labkit.metrics.segment_metrics`) of member (i, j, k).
    """

    arms_mm: tuple[float, ...]
    play_factors: tuple[float, ...]
    switches: tuple[Switches, ...]
    play_output_rad: float
    slip_phase_counts: float
    T_s: float
    time_s: np.ndarray
    setpoint_counts: np.ndarray
    output_counts: np.ndarray
    steps: tuple[tuple[tuple[tuple[StepMetrics, ...], ...], ...], ...]

    @property
    def n_runs(self) -> int:
        """Members of the sweep (simulated runs)."""
        return len(self.switches) * len(self.play_factors) * len(self.arms_mm)

    def _index(self, arm_mm: float, play: float, switches: Switches) -> tuple[int, int, int]:
        try:
            return self.switches.index(switches), self.play_factors.index(float(play)), self.arms_mm.index(float(arm_mm))
        except ValueError:
            raise LabkitError(
                f"sweep: no member with arm {arm_mm!r} mm, play {play!r} × calibrated and these switches"
            ) from None

    def output(self, arm_mm: float, play: float = 1.0, switches: Switches = FULL) -> np.ndarray:
        """One member's output position, output counts (samples,)."""
        return self.output_counts[(slice(None), *self._index(arm_mm, play, switches))]

    def measures(self, arm_mm: float, play: float = 1.0, switches: Switches = FULL) -> tuple[StepMetrics, ...]:
        """One member's step measures."""
        i, j, k = self._index(arm_mm, play, switches)
        return self.steps[i][j][k]

    def _grid(self, one) -> np.ndarray:
        return np.array([[[one(m) for m in row] for row in block] for block in self.steps], dtype=float)

    @property
    def overshoot_counts(self) -> np.ndarray:
        """Largest overshoot over each member's steps, output counts, [switches, play, arm]."""
        return self._grid(lambda ms: max(overshoot_counts(m) for m in ms))

    @property
    def settling_s(self) -> np.ndarray:
        """Longest settling time over each member's steps, s; NaN where a step never settles."""
        return self._grid(lambda ms: np.nan if any(m.settling_time_s is None for m in ms)
                          else max(m.settling_time_s for m in ms))

    def members(self, switches: Switches = FULL) -> tuple[Member, ...]:
        """The runs with these switches, arm by arm within each amount of play."""
        i = self.switches.index(switches)
        return tuple(Member(a, k, self.steps[i][j][n]) for j, k in enumerate(self.play_factors)
                     for n, a in enumerate(self.arms_mm))

    def unsettled(self, switches: Switches = FULL) -> tuple[Member, ...]:
        """The runs that do not settle at some step."""
        return tuple(m for m in self.members(switches) if not m.settles)

    def slowest(self, switches: Switches = FULL) -> Member | None:
        """Of the runs that settle at every step, the one with the longest settling time (None: none settles)."""
        return max((m for m in self.members(switches) if m.settles and m.steps), key=lambda m: m.settling_s,
                   default=None)

    def largest_overshoot(self, switches: Switches = FULL) -> tuple[Member, StepMetrics] | None:
        """The run and step that overshoot most, in counts; None when none overshoots by the encoder's half count."""
        found = [(m, largest_overshoot(m.steps)) for m in self.members(switches)]
        found = [(m, s) for m, s in found if s is not None]
        return max(found, key=lambda f: overshoot_counts(f[1]), default=None)

    @property
    def final_error_counts(self) -> np.ndarray:
        """Largest |set point − output| at the end of each member's steps, output counts."""
        return self._grid(lambda ms: max(abs(m.steady_state_error_counts) for m in ms))


def sweep(
    run: "LabFile | pd.DataFrame",
    run_arm_mm: float,
    controller: Any,
    arms_mm: Sequence[float],
    *,
    play_factors: Sequence[float] = (1.0,),
    switches: Sequence[Switches] = (FULL,),
    params: RigParams | None = None,
    slip_phase_counts: float | None = None,
    dt_s: float = 0.001,
    warn: bool = True,
) -> Sweep:
    """Run a controller on the virtual rig over arms × gear play × switches, with one run's set points.

    Parameters
    ----------
    run : LabFile or DataFrame
        The logged run whose set points, sample time and encoder slip every member shares.
    run_arm_mm : float
        The run's own arm length, mm (where the slip phase is estimated).
    controller : RigController or (a1, a2, c0, c1, two_K)
    arms_mm : sequence of float
        Arm lengths, mm.
    play_factors : sequence of float
        Gear play in multiples of the calibrated play (0: none), each ≥ 0.
    switches : sequence of Switches
    params : RigParams, optional
        Default: the shipped parameters.
    slip_phase_counts : float, optional
        Encoder-slip phase, motor counts (default: estimated from the run, as
        :func:`labkit.rig.replay` does).
    dt_s : float
        Physics step, s.
    warn : bool
        Warn (:class:`RigWarning`) for arms outside the calibrated lengths.

    Returns
    -------
    Sweep
    """
    lg, ctl, p = _replay_inputs(run, controller, params)
    run_arm = check_arm(run_arm_mm, warn)
    arms = tuple(check_arm(a, warn) for a in arms_mm)
    try:
        plays = tuple(float(k) for k in play_factors)
    except (TypeError, ValueError):
        raise LabkitError(f"sweep: play factors must be numbers, got {play_factors!r}") from None
    sws = tuple(switches)
    if not (arms and plays and sws):
        raise LabkitError("sweep: expected at least one arm, one amount of play and one set of switches")
    if any(not np.isfinite(k) or k < 0 for k in plays):
        raise LabkitError(f"sweep: play factors must be finite and at least 0, got {plays}")
    if not all(isinstance(s, Switches) for s in sws):
        raise LabkitError("sweep: switches must be labkit.rig.Switches")
    if slip_phase_counts is None:
        phase = estimate_slip_phase(p, run_arm, run, ctl, dt_s=dt_s)  # simulates without warning
    else:
        phase = float(slip_phase_counts)
    members = list(itertools.product(sws, plays, arms))
    b = simulate_runs_batch(
        [replace(p, backlash_motor_rad=k * p.backlash_motor_rad) for _, k, _ in members],
        [a for _, _, a in members], lg.sp, ctl, T_s=lg.T, switches=[s for s, _, _ in members], dt_s=dt_s,
        slip_phase_counts=phase, warn=False,
    )
    out = np.array(b.output_counts.reshape(lg.sp.size, len(sws), len(plays), len(arms)), dtype=float)
    out.setflags(write=False)
    t = np.array(b.time_s, dtype=float)
    steps = tuple(
        tuple(tuple(segment_metrics(t, lg.sp, out[:, i, j, k]) for k in range(len(arms))) for j in range(len(plays)))
        for i in range(len(sws))
    )
    sp = lg.sp.copy()
    for a in (t, sp):
        a.setflags(write=False)
    return Sweep(arms, plays, sws, p.backlash_motor_rad / p.gear_ratio, phase, lg.T, t, sp, out, steps)
