"""Before the session: what the design predicts for a Part's run, on the virtual rig and the linear model.

:func:`predict` gives :attr:`labkit.lab.Part.prediction`: the design's controller on the Part's
arm, for the lab's set-point profile at the design's sample time. The measures a Part and its
prediction share (:func:`peak_volts`, :func:`clipped_fraction`, :func:`rms_counts`) and the
virtual rig's physics step (:func:`physics_step_s`) are written here once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

import numpy as np

from labkit.plant import VelocityPlant
from labkit.units import PWM_LIMIT

if TYPE_CHECKING:  # the Part imports this module: its class is named here for annotations only
    from labkit.lab.part import Part
    from labkit.sim import LinearSim

__all__ = ["PredictedSteps", "Prediction", "physics_step_s", "predict"]


@dataclass(frozen=True)
class PredictedSteps:
    """The step measures of a prediction (:class:`labkit.metrics.StepMetrics`, one per set-point step).

    Attributes
    ----------
    linear : tuple of StepMetrics
        The linear simulation on the Part's plant.
    virtual : tuple of StepMetrics
        The virtual rig on the Part's arm.
    """

    linear: tuple
    virtual: tuple


@dataclass(frozen=True, eq=False)
class Prediction:
    """What the design predicts for a Part's run, before it is recorded (and beside it after).

    The design's controller (:attr:`Lab.controller`, its coefficients and 2K as typed, the
    rig's own rounding switched on in the virtual rig) on the Part's arm, for the lab's
    set-point profile (:attr:`Lab.setpoints`) at the design's sample time.

    Attributes
    ----------
    arm_mm : float
        The Part's arm, mm.
    T_s : float
        The design's sample time, s.
    setpoints_counts : numpy.ndarray
        The lab's set-point profile, output counts per sample.
    controller : labkit.law.RigController
        The design's controller as the rig runs it (2K included).
    plant : labkit.plant.VelocityPlant
        The Part's plant at ``T_s`` (:meth:`Part.plant_at`): its step test's fit, else the design plant.
    linear : labkit.sim.LinearSim
        The linear simulation of ``controller`` on ``plant``.
    virtual : labkit.rig.RunSim
        The virtual rig (every non-ideality on, the shipped parameters, encoders read to
        the nearest count) on the Part's arm: a run in the course's columns.
    steps : PredictedSteps
        The step measures of both.
    limit_s : tuple of float
        Time the virtual rig's drive sits at the ±126 limit in each set-point step, s.
    """

    arm_mm: float
    T_s: float
    setpoints_counts: Any
    controller: Any
    plant: VelocityPlant
    linear: Any
    virtual: Any
    steps: PredictedSteps
    limit_s: tuple

    @cached_property
    def run_frame(self):
        """The virtual rig's predicted run in the course's columns (a DataFrame, :data:`labkit.io.RUN_COLUMNS`)."""
        return self.virtual.frame()

    @cached_property
    def evidence(self):
        """The verdict's test on the predicted run (:func:`labkit.verdict.evidence`): what it sees in a run made with the design."""
        from labkit.verdict import evidence  # here: not on the CLI design path (start-up)
        return evidence(self.run_frame, self.controller)

    @cached_property
    def identification(self):
        """The law identified from the predicted run (:class:`labkit.identify.Identification`): what a run made with the design gives."""
        from labkit.identify import identify_run  # here: not on the CLI design path (start-up)
        return identify_run(self.run_frame)

    @cached_property
    def verdict(self):
        """The verdict on the predicted run against the design (:class:`labkit.verdict.Verdict`): the test on a run made with it."""
        from labkit.verdict import judge_law  # here: not on the CLI design path (start-up)
        return judge_law(self.identification, self.controller, sample_time_s=self.T_s, run_T_s=self.T_s)

    @cached_property
    def gap_shares(self):
        """Each non-ideality of the virtual rig alone, against the predicted run (:class:`labkit.rig.GapShares`).

        The full model is the prediction itself, so its distance is zero and each share says
        how much of the prediction's distance from the linear model that non-ideality makes.
        """
        from labkit.rig import gap_shares, load_params  # here: the virtual rig compiles with numba

        return gap_shares(self.run_frame, self.arm_mm, self.controller, warn=False, dt_s=physics_step_s(self.T_s),
                          slip_phase_counts=load_params().encoder_slip_phase_counts)

    @property
    def linear_peak_volts(self) -> float:
        """The largest drive the linear simulation asks for, V (it has no clip)."""
        return peak_volts(self.linear)

    @property
    def saturated_fraction(self) -> float:
        """Fraction of the predicted run's samples whose drive sits at the rig's ±126 PWM clip."""
        return clipped_fraction(self.virtual.pwm)

    @property
    def simulation_rms_counts(self) -> float:
        """RMS of the linear simulation minus the virtual rig's output position, output counts."""
        return rms_counts(self.linear.output_counts, self.virtual.output_counts)


def physics_step_s(T_s: float) -> float:
    """The virtual rig's physics step for a sample time: 1 ms, or the nearest shorter one that divides it, s."""
    return T_s / max(1, math.ceil(T_s / 0.001 - 1e-9))


def peak_volts(linear: LinearSim) -> float:
    """The largest drive a linear simulation asks for, V (it has no clip)."""
    return float(np.max(np.abs(linear.m_volts)))


def clipped_fraction(pwm) -> float:
    """Fraction of the samples of a drive (PWM units) that sit at the rig's ±126 clip."""
    return float(np.mean(np.abs(np.asarray(pwm, dtype=float)) >= PWM_LIMIT))


def rms_counts(simulated, logged) -> float:
    """RMS of a simulated output position minus a logged (or predicted) one, output counts."""
    return float(np.sqrt(np.mean((simulated - np.asarray(logged, dtype=float)) ** 2)))


def predict(part: Part) -> Prediction:
    """What the design predicts for a Part's run (:attr:`labkit.lab.Part.prediction`).

    Parameters
    ----------
    part : Part

    Returns
    -------
    Prediction
    """
    from labkit.metrics import limit_time_s, segment_metrics  # here: not on the CLI design path (start-up)
    from labkit.sim import simulate_linear  # here: not on the CLI design path (start-up)
    from labkit.rig import load_params, simulate_run  # here: the virtual rig compiles with numba

    lab = part.lab
    T, sp, c = lab.T_s, lab.setpoints.counts, lab.controller
    plant = part.plant_at(T)
    linear = simulate_linear(c, c.two_K, lab.gear_ratio, sp, T_s=T, plant=plant)
    virtual = simulate_run(load_params(), part.arm_mm, sp, c, T_s=T, dt_s=physics_step_s(T), warn=False)
    t = linear.time_s
    steps = PredictedSteps(linear=segment_metrics(t, sp, linear.output_counts),
                           virtual=segment_metrics(t, sp, virtual.output_counts))
    return Prediction(arm_mm=part.arm_mm, T_s=T, setpoints_counts=sp, controller=c, plant=plant, linear=linear,
                      virtual=virtual, steps=steps, limit_s=limit_time_s(t, sp, virtual.pwm))
