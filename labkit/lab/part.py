"""One Part of a lab: its run, the verdict on it, and the simulations beside it, alike before and after the run.

:class:`Part` is :attr:`labkit.lab.Lab.part_a` and :attr:`labkit.lab.Lab.part_b`; before its run is
recorded, its measures are its :class:`labkit.lab.prediction.Prediction`'s (:data:`MEASURED_ON`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING, Any

from labkit.config import PartConfig
from labkit.fit import StepFit, fit_step
from labkit.io import LabFile, read_run, read_step_test
from labkit.lab.checks import RunCheck, run_check
from labkit.lab.files import read_only
from labkit.lab.prediction import Prediction, clipped_fraction, peak_volts, physics_step_s, predict, rms_counts
from labkit.law import RigController
from labkit.plant import VelocityPlant, velocity_plant
from labkit.rig import FULL, fidelity, is_virtual

if TYPE_CHECKING:  # the facade imports this module: its class is named here for annotations only
    from labkit.lab.core import Lab
    from labkit.sim import LinearSim

__all__ = ["MEASURED_ON", "PART_STATES", "REPLAY_KINDS", "Part", "StepSignals"]


#: A Part's state (:attr:`Part.state`): its run made with the design, made with another, not recorded, or named but not there.
PART_STATES = ("made", "not made", "not recorded", "file missing")
#: What a Part's measures are measured on (:attr:`Part.measured_on`).
MEASURED_ON = ("run", "prediction")
#: What the virtual rig's replay beside a recorded run is (:attr:`Part.replay_kind`): the model beside its own
#: output (the run is one of its shipped files), a fit (one of the course's measured runs its calibration was
#: fitted to), a prediction of one its calibration held out, or a prediction of a run it never saw.
REPLAY_KINDS = ("virtual", "fitted", "held_out", "unseen")


@dataclass(frozen=True, eq=False)
class Part:
    """One Part of the lab: its run, the verdict on it, and the simulations beside it, alike before and after the run.

    Before the lab session the run may not be recorded yet (:attr:`recorded` False). Every
    measure of the Part is then the prediction's (:attr:`measured_on` ``"prediction"``): the
    virtual rig's predicted run (:attr:`prediction`, the design's controller on the Part's
    arm, for the lab's set-point profile at the design's sample time) stands where the run
    will be, and the same names give its numbers: :attr:`run_frame`, :attr:`steps`,
    :attr:`limit_s`, :attr:`gap_shares`, :attr:`replay_rms_counts`, :attr:`saturated_fraction`,
    :attr:`linear_peak_volts`, :attr:`simulation_rms_counts`, :attr:`linear`, :attr:`virtual`,
    :attr:`robustness`, :attr:`clip_check`. Once the run is recorded they are the run's
    (``"run"``). What only a run can say is None before it: :attr:`identification`,
    :attr:`verdict`, :attr:`ran_design`, :attr:`made_with_design`; :attr:`state` says which of
    :data:`PART_STATES` the Part is in. Only :attr:`run` (the file itself) raises before the run.

    Attributes
    ----------
    lab : Lab
        The lab it belongs to.
    name : str
        ``"A"`` or ``"B"``.
    config : PartConfig
        Its section of lab.toml.
    """

    lab: Lab
    name: str
    config: PartConfig

    @property
    def arm_mm(self) -> float:
        """The arm length of the run, mm."""
        return self.config.arm_mm

    @property
    def recorded(self) -> bool:
        """True when the lab file names the run file and it exists (the run has been recorded)."""
        return self.config.run_exists

    @property
    def file_missing(self) -> bool:
        """True when the lab file names a run file that is not there (a warning: :attr:`Lab.checks`)."""
        return self.config.run_named and not self.config.run_exists

    @property
    def measured_on(self) -> str:
        """``"run"`` once the run is recorded, else ``"prediction"``: what the Part's measures are measured on."""
        return "run" if self.recorded else "prediction"

    @property
    def state(self) -> str:
        """One of :data:`PART_STATES`: ``"made"`` or ``"not made"`` (the verdict on the recorded run),
        ``"not recorded"`` (the lab file names no run file) or ``"file missing"`` (it names one that is not there)."""
        if self.recorded:
            return "made" if self.verdict.made_with_design else "not made"
        return "file missing" if self.file_missing else "not recorded"

    @cached_property
    def run(self) -> LabFile:
        """The logged run (a LabkitError names the file and the lab.toml key when it is missing)."""
        return read_run(self.config.existing_run_file())

    @property
    def run_frame(self):
        """The run in the course's columns (:data:`labkit.io.RUN_COLUMNS`): the logged run, else the predicted one."""
        return self.run.data if self.recorded else self.prediction.run_frame

    @property
    def T_s(self) -> float:
        """The sample time of the Part's simulations, s: the run's own once it is recorded, else the design's."""
        return self.run.sample_time_s if self.recorded else self.lab.T_s

    @property
    def setpoints(self):
        """The set points of the Part's simulations, output counts: the run's own once recorded, else the lab's profile."""
        if not self.recorded:
            return self.lab.setpoints.counts
        return read_only(self.run.column("setpoint_counts"))

    @cached_property
    def virtual_run(self) -> bool:
        """True when the run is one of the virtual rig's shipped files (a model's output, not a measurement)."""
        return self.recorded and is_virtual(self.config.run_file)

    @cached_property
    def replay_kind(self) -> str | None:
        """One of :data:`REPLAY_KINDS`: what the virtual rig's replay beside the run is (None before the run).

        ``"virtual"``: the run is one of the virtual rig's shipped files, so the replay is the model beside
        its own output; ``"fitted"`` or ``"held_out"``: the run is one of the course's measured runs
        (:attr:`RunCheck.known_as`, by its content) that the rig's calibration was fitted to, or held out
        to check it (:func:`labkit.rig.fidelity`); ``"unseen"``: any other run, which the calibration never saw.
        """
        rc = self.run_check
        if not rc.recorded:
            return None
        if rc.known_kind == "virtual":
            return "virtual"
        if rc.known_kind == "measured":
            return "fitted" if fidelity().runs[rc.known_as].fitted else "held_out"
        return "unseen"

    @cached_property
    def step(self) -> LabFile | None:
        """The step test of this Part's arm: its own, else the design's (None if neither)."""
        f = self.config.step_file
        return read_step_test(f) if f is not None else self.lab.step

    @property
    def own_step(self) -> bool:
        """True when the Part names a step test of its own (its arm's, which need not be the design's)."""
        return self.config.step_file is not None

    @property
    def on_design_arm(self) -> bool:
        """True when the Part's arm is the arm the design is made for (:attr:`Lab.design_arm`)."""
        arm = self.lab.design_arm_mm
        return arm is not None and math.isclose(arm, self.arm_mm, rel_tol=1e-9)

    @cached_property
    def fit(self) -> StepFit | None:
        """The fit of this arm's step test, by the design's method (the design's own without a step test of its own)."""
        if not self.own_step:
            return self.lab.fit
        method = self.lab.config.design.fit if not self.lab.plant_given else "graphical"
        return fit_step(self.step, method=method)

    @cached_property
    def run_check(self) -> RunCheck:
        """The run file set against its Part: its sample time, set points and arm (:class:`RunCheck`)."""
        return run_check(self)

    # --- what only a run can say: None before it is recorded

    @cached_property
    def identification(self):
        """The law estimated from the run alone (:class:`labkit.identify.Identification`).

        None before the run is recorded, and for a run that determines no law (the verdict's
        :attr:`labkit.verdict.Verdict.not_identified` says why).
        """
        from labkit.identify import Identification  # here: not on the CLI design path (start-up)
        found = self._identified
        return found if isinstance(found, Identification) else None

    @cached_property
    def _identified(self):
        """The identification of the run, or the NotIdentifiable error that says why there is none (None: no run)."""
        from labkit.identify import NotIdentifiable, identify_run  # here: not on the CLI design path (start-up)
        if not self.recorded:
            return None
        try:
            return identify_run(self.run)
        except NotIdentifiable as exc:
            return exc

    @cached_property
    def verdict(self):
        """Was the run made with this design? (:class:`labkit.verdict.Verdict`, its reasons as codes); None before the run."""
        from labkit.verdict import judge_law  # here: not on the CLI design path (start-up)
        if not self.recorded:
            return None
        return judge_law(self._identified, self.lab.controller, sample_time_s=self.lab.T_s,
                         run_T_s=float(self.run.sample_time_s))

    @property
    def made_with_design(self) -> bool | None:
        """The verdict's answer (None before the run is recorded)."""
        return None if self.verdict is None else self.verdict.made_with_design

    @property
    def law_difference(self) -> tuple:
        """The identified law against the design's, number by number (:attr:`labkit.verdict.Verdict.differences`).

        Empty before the run is recorded and for a run that determines no law.
        """
        return () if self.verdict is None else self.verdict.differences

    @cached_property
    def ran_design(self):
        """The design the rig ran (:class:`labkit.ran_design.RanDesign`), or why the run's law is none
        (:class:`labkit.ran_design.NotADesign`); None before the run is recorded."""
        from labkit.ran_design import ran_design  # here: not on the CLI design path (start-up)
        return ran_design(self.identification) if self.recorded else None

    @property
    def ran_design_differences(self) -> tuple:
        """The ran design against the lab file's, number by number (:func:`labkit.ran_design.design_differences`).

        Empty before the run is recorded and when the run's law is the design of no plant.
        """
        from labkit.ran_design import RanDesign, design_differences  # here: not on the CLI design path (start-up)
        ran = self.ran_design
        return design_differences(ran, self.lab.design_numbers) if isinstance(ran, RanDesign) else ()

    @property
    def ran_design_differs(self) -> tuple[str, ...]:
        """The keys (``"A"``, ``"B"``, ``"tau"``, ``"sample_time"``, ``"K"``) in which the ran design differs from the lab file's."""
        return tuple(d.key for d in self.ran_design_differences if d.differs)

    @cached_property
    def controller(self) -> RigController:
        """The controller the simulations run: the design's, unless a recorded run was not made with it (then the run's own)."""
        if not self.recorded or self.made_with_design or self.identification is None:
            return self.lab.controller
        return self.identification.controller()

    # --- the Part's plant

    def plant_at(self, T_s: float) -> VelocityPlant:
        """This arm's plant at the sample time ``T_s`` (s): its own step test's fit, else the design plant."""
        A, B = (self.fit.A_counts_per_s_per_V, self.fit.B_s) if self.own_step else (self.lab.A, self.lab.B)
        if math.isclose(T_s, self.lab.T_s, rel_tol=1e-9) and (A, B) == (self.lab.A, self.lab.B):
            return self.lab.plant
        return velocity_plant(A, B, T_s)

    @cached_property
    def design_plant(self) -> VelocityPlant:
        """The design plant at the Part's sample time (:attr:`T_s`)."""
        if math.isclose(self.T_s, self.lab.T_s, rel_tol=1e-9):
            return self.lab.plant
        return velocity_plant(self.lab.A, self.lab.B, self.T_s)

    @cached_property
    def plant(self) -> VelocityPlant:
        """This arm's plant at the Part's sample time: its step test's fit, else the design plant (:attr:`plant_is_design`)."""
        return self.plant_at(self.T_s) if self.own_step else self.design_plant

    @property
    def plant_is_design(self) -> bool:
        """True when the Part's simulations run on the design plant (the Part names no step test, or its fit is the design's)."""
        return self.plant is self.design_plant or (self.plant.A_counts_per_s_per_V, self.plant.B_s) == (self.lab.A, self.lab.B)

    @cached_property
    def prediction(self) -> Prediction:
        """What the design predicts for this Part's run (:class:`Prediction`); needs no run."""
        return predict(self)

    # --- the simulations beside the run (or the prediction)

    @cached_property
    def linear(self):
        """The linear simulation of :attr:`setpoints` with :attr:`controller` on :attr:`plant` (the prediction's until the run is recorded)."""
        if not self.recorded:
            return self.prediction.linear
        return self._linear_on(self.plant)

    @cached_property
    def linear_design_plant(self):
        """The same linear simulation on the design plant (what the design expected)."""
        if self.plant is self.design_plant:
            return self.linear
        return self._linear_on(self.design_plant)

    def _linear_on(self, plant: VelocityPlant) -> LinearSim:
        """The linear simulation of :attr:`setpoints` with :attr:`controller` on ``plant``, at :attr:`T_s`."""
        from labkit.sim import simulate_linear  # here: not on the CLI design path (start-up)
        c = self.controller
        return simulate_linear(c, c.two_K, self.lab.gear_ratio, self.setpoints, T_s=self.T_s, plant=plant)

    @cached_property
    def gap_shares(self):
        """The virtual rig on this run, each non-ideality switched on alone (:class:`labkit.rig.GapShares`).

        Before the run, on the predicted run (:attr:`Prediction.gap_shares`): there the full
        model is the prediction itself, so its distance is zero.
        """
        if not self.recorded:
            return self.prediction.gap_shares
        from labkit.rig import gap_shares  # here: the virtual rig compiles with numba

        return gap_shares(self.run, self.arm_mm, self.controller, warn=False, dt_s=physics_step_s(self.T_s))

    @property
    def replay_rms_counts(self) -> float:
        """RMS of the virtual rig's output position minus the run's, output counts (0 for the prediction, its own run)."""
        return float(self.gap_shares.full_rms_counts)

    @property
    def virtual(self):
        """The virtual rig's output position with :attr:`controller`, output counts (the prediction's until the run is recorded)."""
        if not self.recorded:
            return self.prediction.virtual.output_counts
        return self.gap_shares.full_output_counts

    # --- chapter 7: the loop on this arm, the drive at its limit, other arms and play

    @property
    def other(self) -> Part:
        """The lab's other Part (Part A for Part B, and the reverse)."""
        return self.lab.part_a if self.name == "B" else self.lab.part_b

    @cached_property
    def poles(self):
        """The linear position loop of :attr:`controller` on :attr:`plant` (:class:`labkit.sim.LoopPoles`)."""
        from labkit.sim import loop_poles  # here: not on the CLI design path (start-up)
        c = self.controller
        return loop_poles(c, c.two_K, self.lab.gear_ratio, self.plant)

    @cached_property
    def design_plant_poles(self):
        """The same loop on :attr:`design_plant` (what the design expected)."""
        from labkit.sim import loop_poles  # here: not on the CLI design path (start-up)
        if self.plant is self.design_plant:
            return self.poles
        c = self.controller
        return loop_poles(c, c.two_K, self.lab.gear_ratio, self.design_plant)

    @cached_property
    def steps(self) -> StepSignals:
        """The step measures of the run (the predicted run before it) and of the simulations beside it (:class:`StepSignals`)."""
        from labkit.metrics import segment_metrics  # here: not on the CLI design path (start-up)
        d = self.run_frame
        t, sp = d["time_s"].to_numpy(), d["setpoint_counts"].to_numpy()
        return StepSignals(experiment=segment_metrics(t, sp, d["output_counts"].to_numpy()),
                           linear=segment_metrics(t, sp, self.linear.output_counts),
                           linear_design_plant=segment_metrics(t, sp, self.linear_design_plant.output_counts),
                           virtual=segment_metrics(t, sp, self.virtual))

    @cached_property
    def limit_s(self) -> tuple[float, ...]:
        """Time the run's drive (the predicted run's before it) sits at the ±126 limit in each set-point step, s (pairs with :attr:`steps`)."""
        from labkit.metrics import limit_time_s  # here: not on the CLI design path (start-up)
        d = self.run_frame
        return limit_time_s(d["time_s"], d["setpoint_counts"], d["pwm"])

    def _sweep(self, arms_mm: tuple[float, ...], **options: Any):
        """The virtual rig with :attr:`controller` on ``arms_mm``, for the run's set points and T and its slip phase.

        Before the run is recorded, for the prediction's virtual run and the rig's calibrated slip phase.
        ``options`` go to :func:`labkit.rig.sweep` (``play_factors``, ``switches``).
        """
        from labkit.rig import load_params, sweep  # here: the virtual rig compiles with numba

        if self.recorded:
            basis, phase = self.run, self.gap_shares.slip_phase_counts
        else:
            basis, phase = self.prediction.run_frame, load_params().encoder_slip_phase_counts
        return sweep(basis, self.arm_mm, self.controller, arms_mm, slip_phase_counts=phase, warn=False,
                     dt_s=physics_step_s(self.T_s), **options)

    @cached_property
    def robustness(self):
        """The virtual rig with :attr:`controller` over arm lengths and gear play (:class:`labkit.rig.Sweep`).

        Arms: :data:`labkit.rig.ROBUSTNESS_ARMS_MM` and this run's own; play:
        :data:`labkit.rig.ROBUSTNESS_PLAY`; the run's set points and slip phase (the lab's
        profile and the rig's calibrated slip phase until the run is recorded).
        """
        from labkit.rig import ROBUSTNESS_PLAY, robustness_arms  # here: labkit.rig.sweep imports numba

        return self._sweep(robustness_arms(self.arm_mm), play_factors=ROBUSTNESS_PLAY)

    @cached_property
    def clip_check(self):
        """The virtual rig on the other Part's arm and this one, with and without the ±126 clip.

        A :class:`labkit.rig.Sweep` with switches ``(FULL, FULL without saturation)`` and
        arms ``(other arm, this arm)``: the set points, controller and slip phase of :attr:`robustness`.
        """
        no_clip = dataclasses.replace(FULL, saturation=False)
        return self._sweep((self.other.arm_mm, self.arm_mm), switches=(FULL, no_clip))

    # --- chapter 6: Part A (the run beside the design; shared with chapter 7)

    @cached_property
    def saturated_fraction(self) -> float:
        """Fraction of the run's samples (the predicted run's before it) whose drive sits at the rig's ±126 PWM clip."""
        return clipped_fraction(self.run_frame["pwm"].to_numpy(dtype=float))

    @cached_property
    def linear_peak_volts(self) -> float:
        """The largest drive the linear simulation asks for, V (it has no clip: the rig gives at most ±23.625 V)."""
        return peak_volts(self.linear)

    @cached_property
    def simulation_rms_counts(self) -> float:
        """RMS of the linear simulation (:attr:`linear`) minus the run's output position (the predicted run's before it), output counts."""
        return rms_counts(self.linear.output_counts, self.run_frame["output_counts"].to_numpy(dtype=float))


@dataclass(frozen=True)
class StepSignals:
    """A Part's step measures (:class:`labkit.metrics.StepMetrics`, one per set-point step) per signal.

    Attributes
    ----------
    experiment : tuple of StepMetrics
        The logged run.
    linear : tuple of StepMetrics
        The linear simulation on the Part's arm's plant.
    linear_design_plant : tuple of StepMetrics
        The linear simulation on the design plant.
    virtual : tuple of StepMetrics
        The virtual rig.
    """

    experiment: tuple
    linear: tuple
    linear_design_plant: tuple
    virtual: tuple
