"""How far the linear model's drive goes beyond the rig's ±126 limit, step by step.

The linear simulation (:func:`labkit.sim.simulate_linear`) lets the drive m take any value.
The rig's law rounds it to whole PWM units and clips it at ±126 (:data:`labkit.units.PWM_LIMIT`),
so wherever the linear drive rounds to more than 126 units the rig cannot do what the linear
model does.

The size of the jump at a step has a closed form. At the sample of a set-point step of Δr
counts the motor has not moved yet, so the speed error jumps by 2K·Δr·2π/8192 rad/s, and the
controller's direct term c0 passes that straight to the drive: m jumps by
c0·2K·Δr·2π/8192 volts. From rest that is the drive, and any step larger than
126·(24/128)/(c0·2K·2π/8192) counts asks for more than the limit at once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from labkit.errors import LabkitError
from labkit.law import RigController, round_half_away
from labkit.sim import LinearSim
from labkit.units import PWM_LIMIT, PWM_PER_VOLT, RAD_PER_COUNT

__all__ = ["Demand", "StepDemand", "drive_demand"]


@dataclass(frozen=True)
class StepDemand:
    """What the linear drive asks for during one set-point step (until the next one).

    Attributes
    ----------
    t_step_s : float
        Time of the set-point change, s.
    setpoint_from_counts, setpoint_to_counts : float
        Set point before and after, output counts.
    peak_pwm : float
        Largest magnitude of the demand during the step, PWM units (not rounded).
    t_peak_s : float
        When it comes, s.
    beyond_s : float
        Time during the step that the demand rounds to more than the limit, s
        (samples beyond it times T; they need not be consecutive).
    """

    t_step_s: float
    setpoint_from_counts: float
    setpoint_to_counts: float
    peak_pwm: float
    t_peak_s: float
    beyond_s: float


@dataclass(frozen=True)
class Demand:
    """The linear simulation's drive against the rig's limit.

    Attributes
    ----------
    time_s : numpy.ndarray
        k·T, s.
    demand_pwm : numpy.ndarray
        The linear drive m·128/24 per sample, PWM units (not rounded, not clipped).
    limit_pwm : int
        The rig's clip, PWM units (126).
    steps : tuple of StepDemand
        One per set-point step, in time order (the set point before the first sample is 0).
    pwm_per_count : float
        The jump of the drive at a step, per count of step: c0·2K·(2π/8192)·128/24,
        PWM units per output count.
    largest_step_within_counts : float
        The largest step, output counts, whose jump stays within the limit:
        limit/pwm_per_count (to within rounding to whole PWM units).
    """

    time_s: np.ndarray
    demand_pwm: np.ndarray
    limit_pwm: int
    steps: tuple[StepDemand, ...]
    pwm_per_count: float
    largest_step_within_counts: float

    @property
    def beyond(self) -> np.ndarray:
        """Per sample: True where the demand rounds to more than the limit."""
        return _beyond(self.demand_pwm, self.limit_pwm)

    @property
    def largest(self) -> StepDemand:
        """The step with the largest demand (the first of equals)."""
        return max(self.steps, key=lambda s: s.peak_pwm)

    @property
    def steps_beyond(self) -> tuple[StepDemand, ...]:
        """The steps during which the demand goes beyond the limit."""
        return tuple(s for s in self.steps if s.beyond_s > 0.0)


def _beyond(demand_pwm: np.ndarray, limit_pwm: int) -> np.ndarray:
    """True where a drive in PWM units rounds (half away from zero, as the rig does) to beyond the limit."""
    return np.abs(round_half_away(demand_pwm)) > limit_pwm


def drive_demand(sim: LinearSim, controller: RigController) -> Demand:
    """Measure a linear simulation's drive against the rig's ±126 limit.

    Parameters
    ----------
    sim : labkit.sim.LinearSim
        The linear simulation (its ``m_volts`` and set points).
    controller : labkit.law.RigController
        The controller it ran (its c0 and 2K give the jump per count of step).

    Returns
    -------
    Demand

    Raises
    ------
    LabkitError
        A simulation whose set point never changes from 0 (there is no step to measure).
    """
    d = np.asarray(sim.m_volts, dtype=float) * PWM_PER_VOLT
    d.setflags(write=False)
    t, r, T = sim.time_s, np.asarray(sim.setpoint_counts, dtype=float), sim.T_s
    before = np.concatenate([[0.0], r[:-1]])
    starts = np.flatnonzero(r != before)
    if starts.size == 0:
        raise LabkitError("drive_demand: the set point never leaves 0 counts; there is no step to measure")
    beyond = _beyond(d, PWM_LIMIT)
    steps = []
    for j, i in enumerate(starts):
        end = int(starts[j + 1]) if j + 1 < starts.size else d.size
        peak = int(i) + int(np.argmax(np.abs(d[i:end])))
        steps.append(StepDemand(t_step_s=float(t[i]), setpoint_from_counts=float(before[i]),
                                setpoint_to_counts=float(r[i]), peak_pwm=float(abs(d[peak])), t_peak_s=float(t[peak]),
                                beyond_s=float(np.count_nonzero(beyond[i:end])) * T))
    per_count = abs(controller.c0) * controller.two_K * RAD_PER_COUNT * PWM_PER_VOLT
    return Demand(time_s=t, demand_pwm=d, limit_pwm=PWM_LIMIT, steps=tuple(steps), pwm_per_count=per_count,
                  largest_step_within_counts=PWM_LIMIT / per_count)
