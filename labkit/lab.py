"""A student's lab, computed once: from lab.toml to the numbers for the rig, and each Part's runs.

The book's chapters, the command line and the tests all ask this one object::

    lab = Lab.load()                          # data/lab.toml, $LABKIT_CONFIG, or the shipped lab
    lab = Lab.load("my/lab.toml", tau=0.030)  # the same lab with a value changed in code
    lab = Lab.from_values(A=11667, B=0.143, sample_time=0.008, tau=0.041, gear_ratio=38.4)

    lab.fit, lab.plant, lab.inner, lab.outer  # the design chain
    lab.rig_inputs                            # what the student types into the rig
    lab.design_arm, lab.plant_match           # which arm the design plant belongs to, and which step test it matches
    lab.checks                                # the lab's inputs checked against each other
    lab.part_a.recorded, lab.part_a.state     # has the Part A run been recorded? made / not made / not recorded / file missing
    lab.part_a.measured_on                    # "run" or "prediction": what its measures are measured on
    lab.part_a.steps, lab.part_a.gap_shares   # its measures: the run's once recorded, the prediction's before
    lab.part_a.prediction                     # what the design predicts for it (before and after the session)
    lab.part_a.verdict                        # was the Part A run made with this design? (None before the run)
    lab.part_a.ran_design                     # the design the rig ran, read back from the run (None before it)
    lab.same_controller                       # did Parts A and B run the same controller?
    lab.part_a.linear, lab.part_a.virtual     # the linear simulation and the virtual rig beside the run

Values changed in code take the lab file's own names (:data:`labkit.config.DESIGN_KEYS`):
``sample_time`` (or ``T``), ``tau``, ``gear_ratio``, ``fit``, ``A``, ``B``, ``step_file``,
``arm_mm`` and ``setpoint_file``.

Each result is computed the first time it is asked for and kept, so a chapter that shows
the design and another that uses it run the chain once each, the same way, and the command
line gives the same answers as the book.
"""

from __future__ import annotations

import dataclasses
import math
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from labkit.config import DESIGN_KEYS, SHIPPED_PROFILE, DesignConfig, LabConfig, PartConfig, change_design, load_lab
from labkit.course import MATCH_TOLERANCE_A, MATCH_TOLERANCE_B, STEP_TEST_NAME
from labkit.design import InnerDesign, OuterLoop, design_chain
from labkit.errors import LabkitError, LabkitWarning
from labkit.fit import FIT_METHODS, StepFit, fit_step
from labkit.io import LabFile, read_run, read_step_test
from labkit.plant import VelocityPlant, velocity_plant

if TYPE_CHECKING:  # the law (and numba, which compiles it) is imported only when a run is used
    from labkit.law import RigController

__all__ = ["MATCH_TOLERANCE_A", "MATCH_TOLERANCE_B", "MEASURED_ON", "PART_STATES", "Check", "DesignArm", "Lab", "NamedFile", "Part", "PlantMatch", "Prediction",
           "PredictedSteps", "RigInputs",
           "RunCheck", "Setpoints", "StepSignals", "StepTestMatch", "lab_files", "plant_choices"]


@dataclass(frozen=True)
class RigInputs:
    """The numbers a student types into the rig software for a design.

    The rig runs m(k) = a1·m(k−1) + a2·m(k−2) + c0·e(k) + c1·e(k−1) and multiplies the
    position error by 2K itself: the student types K, not 2K.

    Attributes
    ----------
    a1, a2 : float
        Coefficients of m(k−1) and m(k−2) (dimensionless).
    c0, c1 : float
        Coefficients of e(k) and e(k−1), volts per rad/s.
    K : float
        The position gain, 1/s: rad/s of motor-speed request per rad of output position error,
        before the rig's factor 2.
    """

    a1: float
    a2: float
    c0: float
    c1: float
    K: float


def _require(where: str, given: Mapping[str, Any], required: tuple[str, ...]) -> Mapping[str, Any]:
    """``given`` itself, once each of the ``required`` lab.toml keys is in it (by its name or an alias)."""
    from labkit.config import design_key

    keys = set()
    for name in given:
        try:
            keys.add(design_key(name).key)
        except LabkitError as exc:
            raise LabkitError(f"{where}: {exc}") from None
    missing = [key for key in required if key not in keys]
    if missing:
        raise LabkitError(f"{where}: missing {missing[0]}")
    return given


#: A bare design section (no plant yet) that :func:`labkit.config.change_design` fills in.
_BARE = DesignConfig(step_file=None, sample_time_s=1.0, tau_s=1.0, gear_ratio=1.0, A_counts_per_s_per_V=1.0, B_s=1.0)


@dataclass(frozen=True, eq=False)
class Lab:
    """A lab: its inputs and everything computed from them, each on first use.

    Attributes
    ----------
    config : LabConfig
        The lab's inputs (lab.toml, with any values changed in code).
    """

    config: LabConfig

    # ------------------------------------------------------------------ making one

    @classmethod
    def load(cls, path: str | os.PathLike | None = None, **changes: Any) -> Lab:
        """The lab of a lab.toml file, with values changed in code.

        Parameters
        ----------
        path : path-like, optional
            The lab file; default ``$LABKIT_CONFIG``, else the shipped lab.
        **changes
            Design values to use instead of the file's, by their lab.toml names
            (:data:`labkit.config.DESIGN_KEYS`): ``sample_time`` (or ``T``) and ``tau``
            (s), ``gear_ratio``, ``fit`` (``"graphical"`` or ``"lsq"``), ``A``
            (counts/s/V) and ``B`` (s) together, ``step_file``, ``arm_mm`` (mm),
            ``setpoint_file``. Relative paths are taken from the working folder.

        Returns
        -------
        Lab

        Raises
        ------
        LabkitError
            A malformed lab file or an impossible value.
        """
        config = load_lab(path)
        if changes:
            config = dataclasses.replace(config, design=change_design(config.design, changes, "Lab.load"))
        return cls(config)

    @classmethod
    def from_values(cls, **values: float) -> Lab:
        """A lab given by its design values alone (no files: the design, no Part A or B).

        Parameters
        ----------
        **values
            By their lab.toml names: ``A`` (counts/s per volt), ``B`` (s), ``sample_time``
            (s; or ``T``), ``tau`` (s) and ``gear_ratio``, all required; ``arm_mm`` (mm)
            optional.

        Returns
        -------
        Lab

        Raises
        ------
        LabkitError
            A missing, unknown or impossible value.
        """
        given = _require("Lab.from_values", values, ("A", "B", "sample_time", "tau", "gear_ratio"))
        design = change_design(_BARE, given, "Lab.from_values")
        return cls(LabConfig(path=None, design=design, part_a=None, part_b=None))

    @classmethod
    def from_step_test(cls, step_file: str | os.PathLike, *, fit: str = "graphical", **values: float) -> Lab:
        """A lab given by a step test to fit and the design values (no lab file: no Part A or B).

        Parameters
        ----------
        step_file : path-like
            The step test the plant is fitted to (relative to the working folder).
        fit : {"graphical", "lsq"}
            How the step test is fitted.
        **values
            ``sample_time`` (s; or ``T``), ``tau`` (s) and ``gear_ratio``, all required;
            ``arm_mm`` (mm) optional.

        Returns
        -------
        Lab

        Raises
        ------
        LabkitError
            A missing step file, an unknown fit or a value that is not a positive number.
        """
        given = _require("Lab.from_step_test", values, ("sample_time", "tau", "gear_ratio"))
        bare = dataclasses.replace(_BARE, A_counts_per_s_per_V=None, B_s=None)
        design = change_design(bare, {**given, "step_file": step_file, "fit": fit}, "Lab.from_step_test")
        return cls(LabConfig(path=None, design=design, part_a=None, part_b=None))

    def with_values(self, **changes: Any) -> Lab:
        """This lab with design values changed (the names of :meth:`load`); its runs stay the same.

        Returns
        -------
        Lab
        """
        return Lab(dataclasses.replace(self.config, design=change_design(self.config.design, changes, "with_values")))

    # ------------------------------------------------------------------ the design chain

    @property
    def T_s(self) -> float:
        """The sample time, s."""
        return self.config.design.sample_time_s

    @property
    def tau_s(self) -> float:
        """The speed loop's desired time constant, s."""
        return self.config.design.tau_s

    @property
    def gear_ratio(self) -> float:
        """Motor turns per output turn."""
        return self.config.design.gear_ratio

    @property
    def plant_given(self) -> bool:
        """True when lab.toml gives A and B directly (nothing is fitted)."""
        return self.config.design.A_counts_per_s_per_V is not None

    @cached_property
    def step(self) -> LabFile | None:
        """The design's step test (None when the lab gives A and B and names none)."""
        f = self.config.design.step_file
        return None if f is None else read_step_test(f)

    @cached_property
    def virtual_step(self) -> bool:
        """True when the design's step test is one of the virtual rig's shipped files."""
        from labkit.rig import is_virtual

        return self.config.design.step_file is not None and is_virtual(self.config.design.step_file)

    @cached_property
    def fits(self) -> Mapping[str, StepFit]:
        """Both fits of the design's step test, by method (empty without a step test); each made when first read."""
        if self.step is None:
            return MappingProxyType({})
        return _Fits(self.step)

    @property
    def fit(self) -> StepFit | None:
        """The fit the design uses (lab.toml's ``fit``); None when A and B are given."""
        return None if self.plant_given else self.fits[self.config.design.fit]

    @property
    def A(self) -> float:
        """The design's plant gain A, counts/s per volt."""
        d = self.config.design
        return d.A_counts_per_s_per_V if self.plant_given else self.fit.A_counts_per_s_per_V

    @property
    def B(self) -> float:
        """The design's plant time constant B, s."""
        d = self.config.design
        return d.B_s if self.plant_given else self.fit.B_s

    @cached_property
    def design(self):
        """The whole chain (:class:`labkit.design.Design`): plant, speed loop, position loop."""
        return design_chain(A=self.A, B=self.B, T=self.T_s, tau=self.tau_s, gear_ratio=self.gear_ratio, fit=self.fit)

    @property
    def plant(self) -> VelocityPlant:
        """The design plant: Gp(s), Gp(z) and Gv(z) at the sample time."""
        return self.design.plant

    @property
    def inner(self) -> InnerDesign:
        """The Ragazzini design of the speed loop."""
        return self.design.inner

    @property
    def outer(self) -> OuterLoop:
        """The position loop and its breakaway gain."""
        return self.design.outer

    @cached_property
    def controller(self) -> RigController:
        """The design's controller as the rig runs it (its 2K included)."""
        return self.design.controller()

    @cached_property
    def rig_inputs(self) -> RigInputs:
        """The numbers to type into the rig."""
        i = self.inner
        return RigInputs(a1=i.a1, a2=i.a2, c0=i.c0, c1=i.c1, K=self.outer.K_break)

    @property
    def design_numbers(self) -> Mapping[str, float]:
        """The design's A, B, τ, T and K by :data:`labkit.ran_design.DESIGN_NUMBERS`, to set a ran design against.

        ``"A"`` counts/s per volt, ``"B"``, ``"tau"`` and ``"sample_time"`` s, ``"K"`` 1/s (the breakaway gain).
        """
        return MappingProxyType({"A": self.A, "B": self.B, "tau": self.tau_s, "sample_time": self.T_s,
                                 "K": self.outer.K_break})

    # ------------------------------------------------------------------ the parts

    @cached_property
    def same_controller(self):
        """Did Parts A and B run the same controller? (:class:`labkit.identify.LawComparison` of their identified laws).

        None unless both runs are recorded and each determines a law.
        """
        from labkit.identify import compare_laws

        a, b = self.part_a.identification, self.part_b.identification
        return None if a is None or b is None else compare_laws(a, b)

    def _part(self, name: str) -> Part:
        config = getattr(self.config, f"part_{name.lower()}")
        if config is None:
            raise LabkitError(f"this lab was given by its values alone: it has no Part {name} (use Lab.load)")
        return Part(self, name, config)

    @cached_property
    def part_a(self) -> Part:
        """Part A: the design on its own arm."""
        return self._part("A")

    @cached_property
    def part_b(self) -> Part:
        """Part B: the same controller on another arm."""
        return self._part("B")

    # --- chapters 4-5: the root locus, the linear simulation of the design and its drive

    @cached_property
    def locus(self):
        """The root locus of the position loop (:class:`labkit.locus.RootLocus`)."""
        from labkit.locus import root_locus

        return root_locus(self.outer)

    @cached_property
    def setpoints(self) -> Setpoints:
        """The lab's set-point profile (``[design] setpoint_file``, else the shipped INPUT.TXT), read once.

        The rig software steps through it one value per sample; the design is simulated
        with it, and each Part's run is checked against it (:attr:`Part.run_check`).
        """
        from labkit.io import read_profile

        given = self.config.design.setpoint_file
        profile = read_profile(given if given is not None else SHIPPED_PROFILE)
        return Setpoints(counts=_read_only(profile.column("setpoint_counts")),
                         path=given if given is not None else SHIPPED_PROFILE, shipped=given is None)

    # --- which arm the design plant belongs to, and the lab's inputs checked against each other

    @cached_property
    def plant_match(self) -> PlantMatch:
        """The design's A and B set against the fit of each step test the lab names (:class:`PlantMatch`).

        What it is for: when the lab gives A and B, which arm's step test they match tells the
        arm the design plant belongs to (:attr:`design_arm`). For a fitted plant the design's
        own step test matches itself, and the others show how far the other arms are.
        """
        found = []
        for path, keys, arm in _named_step_tests(self):
            step = read_step_test(path)
            readings = [fit_step(step, method=m) for m in FIT_METHODS]
            best = min(readings, key=lambda f: abs(self.B / f.B_s - 1.0))
            dA, dB = self.A / best.A_counts_per_s_per_V - 1.0, self.B / best.B_s - 1.0
            found.append(StepTestMatch(path=path, keys=keys, arm_mm=arm, method=best.method,
                                       A_counts_per_s_per_V=best.A_counts_per_s_per_V, B_s=best.B_s,
                                       A_rel_diff=dA, B_rel_diff=dB,
                                       matches=abs(dA) <= MATCH_TOLERANCE_A and abs(dB) <= MATCH_TOLERANCE_B))
        matched = min((m for m in found if m.matches), key=lambda m: abs(m.B_rel_diff), default=None)
        return PlantMatch(step_tests=tuple(found), matched=matched)

    @cached_property
    def reference_step(self) -> LabFile | None:
        """The step test the design plant is set against: the design's own, else the one the given A and B match.

        For a plant fitted to a step test that is :attr:`step`. For A and B given it is
        :attr:`step` when the lab names one in ``[design]``, else the step test of another
        section that they match (:attr:`plant_match`); None when there is none.
        """
        if self.step is not None:
            return self.step
        matched = self.plant_match.matched if self.plant_given else None
        return None if matched is None else read_step_test(matched.path)

    @cached_property
    def design_arm(self) -> DesignArm:
        """The arm the design is made for, and how the lab tells it (:class:`DesignArm`).

        In this order: ``[design] arm_mm``; else, for a plant fitted to a step test, the
        arm of that step test (the course names them by the arm, ``ROT445.M``, and a Part
        that names the same file gives its arm); else, for A and B given, the arm of the
        step test they match (:attr:`plant_match`); else Part A's arm, for the lab designs
        for its Part A run; else none (a lab of values alone).
        """
        d = self.config.design
        if d.arm_mm is not None:
            return DesignArm(d.arm_mm, "arm_mm", None)
        if not self.plant_given and d.step_file is not None:
            arm = _step_file_arm(self, d.step_file)
            if arm is not None:
                return DesignArm(arm, "step_file", d.step_file)
        match = self.plant_match if self.plant_given else None
        if match is not None and match.matched is not None and match.matched.arm_mm is not None:
            return DesignArm(match.matched.arm_mm, "match", match.matched.path)
        if self.config.part_a is not None:
            return DesignArm(self.config.part_a.arm_mm, "part_a", None)
        return DesignArm(None, "none", None)

    @property
    def design_arm_mm(self) -> float | None:
        """The arm the design is made for, mm (None for a lab of values alone): :attr:`design_arm`."""
        return self.design_arm.arm_mm

    @cached_property
    def checks(self) -> tuple[Check, ...]:
        """The lab's inputs checked against each other, each a :class:`Check` (its ``ok`` False: a warning).

        The design's arm against Part A's; the given A and B against the step tests the
        lab names; the design's arm against its step test's name; each Part's step test
        against the Part's arm; each recorded run against its Part (:attr:`Part.run_check`).
        Reading a named file that is not what its key says raises the file's LabkitError.
        """
        return tuple(_checks(self))

    def warn(self) -> None:
        """Issue a :class:`labkit.errors.LabkitWarning` for each failed check of :attr:`checks` (one line each)."""
        for check in self.checks:
            if not check.ok:
                warnings.warn(check.message, LabkitWarning, stacklevel=2)

    @cached_property
    def linear(self):
        """The linear simulation of the design (its controller on its plant, at its T) for :attr:`setpoints`."""
        from labkit.sim import simulate_linear

        return simulate_linear(self.inner, self.controller.two_K, self.gear_ratio, self.setpoints.counts, T_s=self.T_s)

    @cached_property
    def demand(self):
        """The drive :attr:`linear` asks for, against the rig's limit (:class:`labkit.saturation.Demand`)."""
        from labkit.saturation import drive_demand

        return drive_demand(self.linear, self.controller)


#: A Part's state (:attr:`Part.state`): its run made with the design, made with another, not recorded, or named but not there.
PART_STATES = ("made", "not made", "not recorded", "file missing")
#: What a Part's measures are measured on (:attr:`Part.measured_on`).
MEASURED_ON = ("run", "prediction")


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
        return _read_only(self.run.column("setpoint_counts"))

    @cached_property
    def virtual_run(self) -> bool:
        """True when the run is one of the virtual rig's shipped files (a model's output, not a measurement)."""
        from labkit.rig import is_virtual

        return self.recorded and is_virtual(self.config.run_file)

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
        return _run_check(self)

    # --- what only a run can say: None before it is recorded

    @cached_property
    def identification(self):
        """The law estimated from the run alone (:class:`labkit.identify.Identification`).

        None before the run is recorded, and for a run that determines no law (the verdict's
        :attr:`labkit.verdict.Verdict.not_identified` says why).
        """
        from labkit.identify import Identification

        found = self._identified
        return found if isinstance(found, Identification) else None

    @cached_property
    def _identified(self):
        """The identification of the run, or the NotIdentifiable error that says why there is none (None: no run)."""
        from labkit.identify import NotIdentifiable, identify_run

        if not self.recorded:
            return None
        try:
            return identify_run(self.run)
        except NotIdentifiable as exc:
            return exc

    @cached_property
    def verdict(self):
        """Was the run made with this design? (:class:`labkit.verdict.Verdict`, its reasons as codes); None before the run."""
        from labkit.verdict import judge_law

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
        from labkit.ran_design import ran_design

        return ran_design(self.identification) if self.recorded else None

    @property
    def ran_design_differences(self) -> tuple:
        """The ran design against the lab file's, number by number (:func:`labkit.ran_design.design_differences`).

        Empty before the run is recorded and when the run's law is the design of no plant.
        """
        from labkit.ran_design import RanDesign, design_differences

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
        return _predict(self)

    # --- the simulations beside the run (or the prediction)

    @cached_property
    def linear(self):
        """The linear simulation of :attr:`setpoints` with :attr:`controller` on :attr:`plant` (the prediction's until the run is recorded)."""
        if not self.recorded:
            return self.prediction.linear
        from labkit.sim import simulate_linear

        c = self.controller
        return simulate_linear(c, c.two_K, self.lab.gear_ratio, self.setpoints, T_s=self.T_s, plant=self.plant)

    @cached_property
    def linear_design_plant(self):
        """The same linear simulation on the design plant (what the design expected)."""
        if self.plant is self.design_plant:
            return self.linear
        from labkit.sim import simulate_linear

        c = self.controller
        return simulate_linear(c, c.two_K, self.lab.gear_ratio, self.setpoints, T_s=self.T_s, plant=self.design_plant)

    @cached_property
    def gap_shares(self):
        """The virtual rig on this run, each non-ideality switched on alone (:class:`labkit.rig.GapShares`).

        Before the run, on the predicted run (:attr:`Prediction.gap_shares`): there the full
        model is the prediction itself, so its distance is zero.
        """
        if not self.recorded:
            return self.prediction.gap_shares
        from labkit.rig import gap_shares

        return gap_shares(self.run, self.arm_mm, self.controller, warn=False, dt_s=_physics_step(self.T_s))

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
        from labkit.sim import loop_poles

        c = self.controller
        return loop_poles(c, c.two_K, self.lab.gear_ratio, self.plant)

    @cached_property
    def design_plant_poles(self):
        """The same loop on :attr:`design_plant` (what the design expected)."""
        if self.plant is self.design_plant:
            return self.poles
        from labkit.sim import loop_poles

        c = self.controller
        return loop_poles(c, c.two_K, self.lab.gear_ratio, self.design_plant)

    @cached_property
    def steps(self) -> StepSignals:
        """The step measures of the run (the predicted run before it) and of the simulations beside it (:class:`StepSignals`)."""
        from labkit.metrics import segment_metrics

        d = self.run_frame
        t, sp = d["time_s"].to_numpy(), d["setpoint_counts"].to_numpy()
        return StepSignals(*(segment_metrics(t, sp, y) for y in (
            d["output_counts"].to_numpy(), self.linear.output_counts, self.linear_design_plant.output_counts,
            self.virtual)))

    @cached_property
    def limit_s(self) -> tuple[float, ...]:
        """Time the run's drive (the predicted run's before it) sits at the ±126 limit in each set-point step, s (pairs with :attr:`steps`)."""
        from labkit.metrics import limit_time_s

        d = self.run_frame
        return limit_time_s(d["time_s"], d["setpoint_counts"], d["pwm"])

    def _sweep_basis(self):
        """(the run, or the prediction's virtual run, as the set points and T of a sweep; its slip phase)."""
        if self.recorded:
            return self.run, self.gap_shares.slip_phase_counts
        from labkit.rig import load_params

        return self.prediction.run_frame, load_params().encoder_slip_phase_counts

    @cached_property
    def robustness(self):
        """The virtual rig with :attr:`controller` over arm lengths and gear play (:class:`labkit.rig.Sweep`).

        Arms: :data:`labkit.rig.ROBUSTNESS_ARMS_MM` and this run's own; play:
        :data:`labkit.rig.ROBUSTNESS_PLAY`; the run's set points and slip phase (the lab's
        profile and the rig's calibrated slip phase until the run is recorded).
        """
        from labkit.rig import ROBUSTNESS_PLAY, robustness_arms, sweep

        basis, phase = self._sweep_basis()
        return sweep(basis, self.arm_mm, self.controller, robustness_arms(self.arm_mm), play_factors=ROBUSTNESS_PLAY,
                     slip_phase_counts=phase, warn=False, dt_s=_physics_step(self.T_s))

    @cached_property
    def clip_check(self):
        """The virtual rig on the other Part's arm and this one, with and without the ±126 clip.

        A :class:`labkit.rig.Sweep` with switches ``(FULL, FULL without saturation)`` and
        arms ``(other arm, this arm)``: the set points, controller and slip phase of :attr:`robustness`.
        """
        from labkit.rig import FULL, sweep

        no_clip = dataclasses.replace(FULL, saturation=False)
        basis, phase = self._sweep_basis()
        return sweep(basis, self.arm_mm, self.controller, (self.other.arm_mm, self.arm_mm), switches=(FULL, no_clip),
                     slip_phase_counts=phase, warn=False, dt_s=_physics_step(self.T_s))

    # --- chapter 6: Part A (the run beside the design; shared with chapter 7)

    @cached_property
    def saturated_fraction(self) -> float:
        """Fraction of the run's samples (the predicted run's before it) whose drive sits at the rig's ±126 PWM clip."""
        import numpy as np

        from labkit.units import PWM_LIMIT

        return float(np.mean(np.abs(self.run_frame["pwm"].to_numpy(dtype=float)) >= PWM_LIMIT))

    @cached_property
    def linear_peak_volts(self) -> float:
        """The largest drive the linear simulation asks for, V (it has no clip: the rig gives at most ±23.625 V)."""
        import numpy as np

        return float(np.max(np.abs(self.linear.m_volts)))

    @cached_property
    def simulation_rms_counts(self) -> float:
        """RMS of the linear simulation (:attr:`linear`) minus the run's output position (the predicted run's before it), output counts."""
        import numpy as np

        logged = self.run_frame["output_counts"].to_numpy(dtype=float)
        return float(np.sqrt(np.mean((self.linear.output_counts - logged) ** 2)))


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


# --- before the session: what the design predicts for a Part's run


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
        from labkit.verdict import evidence

        return evidence(self.run_frame, self.controller)

    @cached_property
    def identification(self):
        """The law identified from the predicted run (:class:`labkit.identify.Identification`): what a run made with the design gives."""
        from labkit.identify import identify_run

        return identify_run(self.run_frame)

    @cached_property
    def verdict(self):
        """The verdict on the predicted run against the design (:class:`labkit.verdict.Verdict`): the test on a run made with it."""
        from labkit.verdict import judge_law

        return judge_law(self.identification, self.controller, sample_time_s=self.T_s, run_T_s=self.T_s)

    @cached_property
    def gap_shares(self):
        """Each non-ideality of the virtual rig alone, against the predicted run (:class:`labkit.rig.GapShares`).

        The full model is the prediction itself, so its distance is zero and each share says
        how much of the prediction's distance from the linear model that non-ideality makes.
        """
        from labkit.rig import gap_shares, load_params

        return gap_shares(self.run_frame, self.arm_mm, self.controller, warn=False, dt_s=_physics_step(self.T_s),
                          slip_phase_counts=load_params().encoder_slip_phase_counts)

    @property
    def linear_peak_volts(self) -> float:
        """The largest drive the linear simulation asks for, V (it has no clip)."""
        import numpy as np

        return float(np.max(np.abs(self.linear.m_volts)))

    @property
    def saturated_fraction(self) -> float:
        """Fraction of the predicted run's samples whose drive sits at the rig's ±126 PWM clip."""
        import numpy as np

        from labkit.units import PWM_LIMIT

        return float(np.mean(np.abs(self.virtual.pwm) >= PWM_LIMIT))

    @property
    def simulation_rms_counts(self) -> float:
        """RMS of the linear simulation minus the virtual rig's output position, output counts."""
        import numpy as np

        return float(np.sqrt(np.mean((self.linear.output_counts - self.virtual.output_counts) ** 2)))


def _physics_step(T_s: float) -> float:
    """The virtual rig's physics step for a sample time: 1 ms, or the nearest shorter one that divides it, s."""
    return T_s / max(1, math.ceil(T_s / 0.001 - 1e-9))


def _predict(part: Part) -> Prediction:
    from labkit.metrics import limit_time_s, segment_metrics
    from labkit.rig import load_params, simulate_run
    from labkit.sim import simulate_linear

    lab = part.lab
    T, sp, c = lab.T_s, lab.setpoints.counts, lab.controller
    plant = part.plant_at(T)
    linear = simulate_linear(c, c.two_K, lab.gear_ratio, sp, T_s=T, plant=plant)
    virtual = simulate_run(load_params(), part.arm_mm, sp, c, T_s=T, dt_s=_physics_step(T), warn=False)
    t = linear.time_s
    steps = PredictedSteps(segment_metrics(t, sp, linear.output_counts), segment_metrics(t, sp, virtual.output_counts))
    return Prediction(arm_mm=part.arm_mm, T_s=T, setpoints_counts=sp, controller=c, plant=plant, linear=linear,
                      virtual=virtual, steps=steps, limit_s=limit_time_s(t, sp, virtual.pwm))


# --- the lab's inputs checked against each other


@dataclass(frozen=True)
class StepTestMatch:
    """One step test the lab names, fitted and set against the A and B the lab gives.

    Attributes
    ----------
    path : Path
        The step test.
    keys : tuple of str
        The lab file's keys that name it (``"[design] step_file"``, ``"[part_b] step_file"``).
    arm_mm : float or None
        The arm the lab gives it, mm (the Part's ``arm_mm``; for the design's step test its
        ``ROTnnn`` name), None when nothing tells.
    method : str
        The reading (``"graphical"`` or ``"lsq"``) whose B is nearer the given B.
    A_counts_per_s_per_V, B_s : float
        That reading's A (counts/s per volt) and B (s).
    A_rel_diff, B_rel_diff : float
        Given minus fitted, over fitted (dimensionless: 0.05 is 5 %).
    matches : bool
        Both within :data:`MATCH_TOLERANCE_A` and :data:`MATCH_TOLERANCE_B`.
    """

    path: Path
    keys: tuple[str, ...]
    arm_mm: float | None
    method: str
    A_counts_per_s_per_V: float
    B_s: float
    A_rel_diff: float
    B_rel_diff: float
    matches: bool


@dataclass(frozen=True)
class PlantMatch:
    """Which of the lab's step tests a given A and B match.

    The rule: A and B match a step test when, for the reading of it (graphical or least
    squares) whose B is nearer, B is within 10 % of the fit's (:data:`MATCH_TOLERANCE_B`) and A
    within 5 % (:data:`MATCH_TOLERANCE_A`); of several, the one with the nearest B. Why these
    bands: B is what tells arms apart. On the course's step tests (and on the virtual rig's) B
    is about 80, 103 and 143 ms on the 225, 335 and 445 mm arms, so neighbouring arms differ by
    30 to 40 % and a B half way between two of them is 13 to 17 % from each: a 10 % band never
    holds two of the course's arms. Readings of one file differ far less: the graphical and the
    least-squares B of one step test are at most 4 % apart, the least-squares standard error of
    B (Newey-West) is about 2 % of it, and the report's B of 143 ms, read off its plot, is 1 %
    from the measured ROT445.M's readings; so 10 % holds any honest reading of the arm's own
    test. A is set by the motor, not the arm (the course's three arms differ by under 1 %), so
    it cannot tell arms apart; its 5 % band only catches a unit slip or another motor.

    Attributes
    ----------
    step_tests : tuple of StepTestMatch
        Each step test the lab names, once (in the order design, Part A, Part B).
    matched : StepTestMatch or None
        The one the given A and B match (None: none).
    """

    step_tests: tuple[StepTestMatch, ...]
    matched: StepTestMatch | None


#: How :attr:`Lab.design_arm` knows the design's arm (:attr:`DesignArm.source`).
ARM_SOURCES = MappingProxyType({
    "arm_mm": "the lab file's [design] arm_mm",
    "step_file": "the step test the plant is fitted to",
    "match": "the step test the given A and B match",
    "part_a": "Part A's arm (nothing else in the lab tells)",
    "none": "nothing (a lab of values alone)",
})


@dataclass(frozen=True)
class DesignArm:
    """The arm the design is made for, and how the lab tells it.

    Attributes
    ----------
    arm_mm : float or None
        The arm, mm (None: a lab of values alone).
    source : str
        A key of :data:`ARM_SOURCES`: ``"arm_mm"``, ``"step_file"``, ``"match"``,
        ``"part_a"`` or ``"none"``.
    step_file : Path or None
        The step test that tells (``"step_file"`` and ``"match"``), else None.
    """

    arm_mm: float | None
    source: str
    step_file: Path | None


@dataclass(frozen=True)
class RunCheck:
    """A Part's run file set against its Part.

    What can be checked: that the named file is there (else a file of a close name in its
    folder is looked for), its sample time against the design's, and its set points against
    the lab's profile (both are in the file). Its arm only for the files the book knows, which
    are known to have been made on a given arm: the virtual rig's shipped runs
    (:func:`labkit.rig.shipped_run_arm_mm`) and the course's measured runs, told by their
    content (:meth:`labkit.rig.Fidelity.find`). A run file records no arm, and its response
    cannot name one either, since it depends as much on the controller that made it as on the arm.

    Attributes
    ----------
    recorded : bool
        False: the run does not exist yet, and nothing else is known (the rest None, but
        ``named``, ``file_missing`` and ``close_name``).
    named : bool
        The lab file names a run file.
    file_missing : bool
        It names one that is not there.
    close_name : str or None
        For a missing file, the name of a file in the same folder whose name is close
        (:func:`difflib.get_close_matches`), else None.
    sample_time_s : float or None
        The run's sample time, s.
    sample_time_ok : bool or None
        It is the design's.
    setpoints_ok : bool or None
        The run's set points are the lab's profile (:attr:`Lab.setpoints`), sample for sample.
    setpoint_difference_s : float or None
        Time of the first sample where they differ, s (None where they agree, or differ in length).
    n_samples, n_profile : int or None
        The run's samples and the profile's.
    made_on_arm_mm : float or None
        The arm a known file was made on, mm (None for any other file).
    known_as : str or None
        The known file's name: ``"A_VIRTUAL.M"`` (the virtual rig's) or ``"A_MORRIS.M"``
        (the course's measured run), wherever it lies and whatever it is called; None for
        any other file.
    known_kind : str or None
        ``"virtual"`` or ``"measured"`` (None for any other file).
    arm_ok : bool or None
        ``made_on_arm_mm`` is the Part's arm (None: the file cannot tell).
    """

    recorded: bool
    named: bool = False
    file_missing: bool = False
    close_name: str | None = None
    sample_time_s: float | None = None
    sample_time_ok: bool | None = None
    setpoints_ok: bool | None = None
    setpoint_difference_s: float | None = None
    n_samples: int | None = None
    n_profile: int | None = None
    made_on_arm_mm: float | None = None
    known_as: str | None = None
    known_kind: str | None = None
    arm_ok: bool | None = None

    @property
    def ok(self) -> bool:
        """No check failed (an unrecorded run, or one whose arm cannot be told, is not a failure; a missing file is)."""
        return not self.file_missing and False not in (self.sample_time_ok, self.setpoints_ok, self.arm_ok)


@dataclass(frozen=True)
class Check:
    """One check of a lab's inputs against each other.

    Attributes
    ----------
    name : str
        What is checked: ``"design arm"``, ``"plant match"``, ``"design step test"``,
        ``"part_a step test"``, ``"part_b run"`` ...
    ok : bool
        False: the inputs disagree (:meth:`Lab.warn` issues ``message`` as a LabkitWarning).
    message : str
        One line saying what disagrees, naming the files, keys and arms (mm).
    """

    name: str
    ok: bool
    message: str


def _close_name(path: Path) -> str | None:
    """The name of a file beside ``path`` whose name is close to its own (difflib), None when there is none."""
    import difflib

    folder = path.parent
    if not folder.is_dir():
        return None
    names = sorted(p.name for p in folder.iterdir() if p.is_file())
    close = difflib.get_close_matches(path.name, names, n=1, cutoff=0.75)
    if not close:  # the same name in another case (a_morris.m)
        close = [n for n in names if n.lower() == path.name.lower()][:1]
    return close[0] if close else None


def _known_run(path: Path) -> tuple[str | None, str | None, float | None]:
    """(name, "virtual" or "measured", arm mm) of a run file the book knows by its content, else Nones."""
    from labkit.rig import fidelity, shipped_file, shipped_run_arm_mm

    arm = shipped_run_arm_mm(path)
    if arm is not None:
        return shipped_file(path), "virtual", arm
    fid = fidelity()
    found = fid.find(path)
    if found is not None and found.file in fid.runs:
        return found.file, "measured", float(found.arm_mm)
    return None, None, None


def _run_check(part: Part) -> RunCheck:
    import numpy as np

    cfg = part.config
    if not part.recorded:
        missing = cfg.run_named
        return RunCheck(recorded=False, named=missing, file_missing=missing,
                        close_name=_close_name(cfg.run_file) if missing else None)
    run, lab = part.run, part.lab
    T = float(run.sample_time_s)
    sp, profile = run.column("setpoint_counts"), lab.setpoints.counts
    same_length = sp.size == profile.size
    differ = np.flatnonzero(sp != profile) if same_length else np.array([], dtype=int)
    first = float(run.column("time_s")[differ[0]]) if differ.size else None
    known, kind, arm = _known_run(cfg.run_file)
    return RunCheck(recorded=True, named=True, sample_time_s=T, sample_time_ok=math.isclose(T, lab.T_s, rel_tol=1e-6),
                    setpoints_ok=same_length and not differ.size, setpoint_difference_s=first,
                    n_samples=int(sp.size), n_profile=int(profile.size), made_on_arm_mm=arm, known_as=known,
                    known_kind=kind, arm_ok=None if arm is None else math.isclose(arm, part.arm_mm, rel_tol=1e-9))


def _mm(arm: float | None) -> str:
    return "an arm the lab does not give" if arm is None else f"the {arm:g} mm arm"


def _pct(x: float) -> str:
    return f"{100 * x:+.1f} %"


def _checks(lab: Lab):
    """The checks of :attr:`Lab.checks`, in order (a generator)."""
    where = f"{lab.config.path}: " if lab.config.path is not None else ""
    arm = lab.design_arm
    match = lab.plant_match if lab.plant_given else None
    if match is not None:
        if match.matched is not None:
            m = match.matched
            yield Check("plant match", True, f"{where}[design] A and B match {m.path.name} ({_mm(m.arm_mm)}: A "
                                             f"{_pct(m.A_rel_diff)}, B {_pct(m.B_rel_diff)} from its {m.method} fit)")
        elif match.step_tests:
            far = "; ".join(f"{m.path.name} ({_mm(m.arm_mm)}): A {_pct(m.A_rel_diff)}, B {_pct(m.B_rel_diff)}"
                            for m in match.step_tests)
            a_arm = lab.config.part_a.arm_mm if lab.config.part_a is not None else None
            own = [m for m in match.step_tests if a_arm is not None and m.arm_mm == a_arm]
            yield Check("plant match", not own,
                        f"{where}[design] A and B match none of the lab's step tests, within {MATCH_TOLERANCE_A:.0%} in A"
                        f" and {MATCH_TOLERANCE_B:.0%} in B ({far})")
        d_step = lab.config.design.step_file
        if d_step is not None and match.matched is not None and match.matched.path != d_step:
            named = STEP_TEST_NAME.match(d_step.name)
            yield Check("design step test", False,
                        f"{where}[design] step_file {d_step.name} is not the step test that A and B match"
                        f" ({match.matched.path.name}, {_mm(match.matched.arm_mm)})"
                        + (f"; its name says the {named.group(1)} mm arm" if named else ""))
    d = lab.config.design
    if d.arm_mm is not None and d.step_file is not None:
        named = STEP_TEST_NAME.match(d.step_file.name)
        if named and not math.isclose(float(named.group(1)), d.arm_mm):
            yield Check("design step test", False, f"{where}[design] arm_mm = {d.arm_mm:g}, but its step_file"
                                                   f" {d.step_file.name} is named for the {named.group(1)} mm arm")
    for part in (lab.config.part_a, lab.config.part_b):
        if part is None or part.step_file is None:
            continue
        named = STEP_TEST_NAME.match(part.step_file.name)
        if named and not math.isclose(float(named.group(1)), part.arm_mm):
            yield Check(f"{part.section} step test", False,
                        f"{where}[{part.section}] step_file {part.step_file.name} is named for the {named.group(1)} mm"
                        f" arm, but [{part.section}] arm_mm = {part.arm_mm:g}")
    if lab.config.part_a is not None and arm.arm_mm is not None:
        a = lab.part_a
        ok = a.on_design_arm
        how = {"arm_mm": "[design] arm_mm", "step_file": f"its step test {arm.step_file.name if arm.step_file else ''}",
               "match": f"A and B match {arm.step_file.name if arm.step_file else ''}", "part_a": "Part A's arm",
               "none": ""}[arm.source]
        message = (f"{where}the design is made for the {arm.arm_mm:g} mm arm ({how}), but Part A's run is on the"
                   f" {a.arm_mm:g} mm arm ([part_a] arm_mm)")
        if not ok:
            message += (f"; Part A is simulated on its own arm's plant, from {a.config.step_file.name}" if a.own_step
                        else "; the lab names no step test of Part A's arm ([part_a] step_file), so Part A is"
                             " simulated on the design plant, of the other arm")
        yield Check("design arm", ok, message if not ok else f"{where}the design is made for Part A's arm,"
                                                               f" {arm.arm_mm:g} mm ({how})")
    for part in (lab.config.part_a, lab.config.part_b):
        if part is None:
            continue
        p = getattr(lab, part.section)
        rc = p.run_check
        if rc.file_missing:
            hint = f"; did you mean {rc.close_name}?" if rc.close_name else ""
            yield Check(f"{part.section} run", False, f"{where}[{part.section}] run_file {part.run_file.name}: no such"
                                                      f" file in {part.run_file.parent}{hint}")
        if not rc.recorded:
            continue
        run = f"{where}[{part.section}] run_file {part.run_file.name}"
        if not rc.sample_time_ok:
            yield Check(f"{part.section} run", False, f"{run} was logged at a sample time of"
                                                      f" {1000 * rc.sample_time_s:g} ms, the design's is"
                                                      f" {1000 * lab.T_s:g} ms")
        if not rc.setpoints_ok:
            profile = lab.setpoints.path.name
            how = (f"from {rc.setpoint_difference_s:g} s on" if rc.setpoint_difference_s is not None
                   else f"{rc.n_samples} samples against {rc.n_profile}")
            yield Check(f"{part.section} run", False, f"{run} does not follow the lab's set-point profile {profile}"
                                                      f" ({how}; [design] setpoint_file)")
        if rc.arm_ok is False:
            whose = "the virtual rig's" if rc.known_kind == "virtual" else "the course's measured"
            yield Check(f"{part.section} run", False, f"{run} is {whose} run {rc.known_as} on the {rc.made_on_arm_mm:g}"
                                                      f" mm arm, but [{part.section}] arm_mm = {part.arm_mm:g}")


def _named_step_tests(lab: Lab):
    """(path, keys, arm) of each step test the lab names, once per file: design, Part A, Part B."""
    found: dict[Path, list] = {}
    d = lab.config.design
    if d.step_file is not None:
        m = STEP_TEST_NAME.match(d.step_file.name)
        found[d.step_file] = [["[design] step_file"], d.arm_mm if d.arm_mm is not None else
                              (float(m.group(1)) if m else None)]
    for part in (lab.config.part_a, lab.config.part_b):
        if part is None or part.step_file is None:
            continue
        entry = found.setdefault(part.step_file, [[], part.arm_mm])
        entry[0].append(f"[{part.section}] step_file")
        if entry[1] is None:
            entry[1] = part.arm_mm
    return [(path, tuple(keys), arm) for path, (keys, arm) in found.items()]


def _step_file_arm(lab: Lab, path: Path) -> float | None:
    """The arm of the design's step test: its ROTnnn name, else the arm of a Part that names the same file."""
    m = STEP_TEST_NAME.match(path.name)
    if m:
        return float(m.group(1))
    for part in (lab.config.part_a, lab.config.part_b):
        if part is not None and part.step_file == path:
            return part.arm_mm
    return None


# --- chapters 4-5: the set points a design is simulated with


def _read_only(a):
    a.setflags(write=False)
    return a


class _Fits(Mapping):
    """Both fits of a step test by method (:data:`labkit.fit.FIT_METHODS`), each computed when first read.

    The graphical reading, the usual design's, needs no least squares (nor scipy).
    """

    def __init__(self, step: LabFile) -> None:
        self._step, self._fits = step, {}

    def __getitem__(self, method: str) -> StepFit:
        if method not in FIT_METHODS:
            raise KeyError(method)
        if method not in self._fits:
            self._fits[method] = fit_step(self._step, method=method)
        return self._fits[method]

    def __iter__(self):
        return iter(FIT_METHODS)

    def __len__(self) -> int:
        return len(FIT_METHODS)

    def __repr__(self) -> str:
        return f"<the fits of {self._step.path}: {', '.join(FIT_METHODS)}>"


@dataclass(frozen=True, eq=False)
class Setpoints:
    """A set-point sequence, one value per sample: the rig steps through it one value per sample.

    Attributes
    ----------
    counts : numpy.ndarray
        Set point per sample, output counts.
    path : Path
        The profile file it came from.
    shipped : bool
        True when it is the shipped profile (the lab file names no ``setpoint_file``).
    """

    counts: Any
    path: Path
    shipped: bool


# --- chapters 0-2: the lab's files, and the design with each plant


@dataclass(frozen=True)
class NamedFile:
    """One data file a lab names, and what it holds.

    Attributes
    ----------
    role : str
        What the lab uses it for (``"design step test"``, ``"Part A run"`` ...).
    key : str
        Where the lab file names it (``"[part_a] run_file"``).
    path : Path
        The file (absolute).
    exists : bool
        False for a run not recorded yet.
    kind : str or None
        ``"step"``, ``"run"`` or ``"profile"`` (None when the file does not exist).
    rows : int or None
        Number of samples (None when the file does not exist).
    sample_time_s : float or None
        Its sample time, s (None when the file does not exist, and for a profile, which has none).
    virtual : bool
        True when it is one of the virtual rig's shipped files (:func:`labkit.rig.is_virtual`).
    """

    role: str
    key: str
    path: Path
    exists: bool
    kind: str | None
    rows: int | None
    sample_time_s: float | None
    virtual: bool


def _named(role: str, key: str, path: Path, read) -> NamedFile:
    from labkit.rig import is_virtual

    if not path.is_file():
        return NamedFile(role, key, path, False, None, None, None, False)
    f = read()
    T = None if f.sample_time_s is None else float(f.sample_time_s)
    return NamedFile(role, key, path, True, f.kind, len(f.data), T, is_virtual(path))


def lab_files(lab: Lab) -> tuple[NamedFile, ...]:
    """The data files a lab names, in the order of its lab file (each read once, through the lab).

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    tuple of NamedFile
        The design's step test (when there is one), its set-point profile (when the lab
        file names one: else the shipped profile is used), then each Part's run (when the
        lab file names one) and its own step test (when it names one). A lab given by its
        values alone has none.

    Raises
    ------
    LabkitError
        A named file that exists but is not a valid step test or run.
    """
    out = []
    d = lab.config.design
    if d.step_file is not None:
        out.append(_named("design step test", "[design] step_file", d.step_file, lambda: lab.step))
    if d.setpoint_file is not None:
        from labkit.io import read_profile

        out.append(_named("set-point profile", "[design] setpoint_file", d.setpoint_file,
                          lambda: read_profile(d.setpoint_file)))
    for part in (lab.config.part_a, lab.config.part_b):
        if part is None:
            continue
        p = getattr(lab, part.section)
        if part.run_file is not None:  # a lab file may name no run yet
            out.append(_named(f"Part {p.name} run", f"[{part.section}] run_file", part.run_file, lambda p=p: p.run))
        if part.step_file is not None:
            out.append(_named(f"Part {p.name} step test", f"[{part.section}] step_file", part.step_file,
                              lambda p=p: p.step))
    return tuple(out)


@dataclass(frozen=True)
class FileOrigins:
    """Where the data files a lab names come from (:func:`file_origins`), each by its role (``"Part A run"``).

    Attributes
    ----------
    virtual : tuple of str
        Files that are the virtual rig's shipped files (a model's output, not measurements).
    other : tuple of str
        Files that exist and are not (a rig's, or made some other way).
    missing : tuple of str
        Files named but not there yet (runs not recorded).
    """

    virtual: tuple[str, ...]
    other: tuple[str, ...]
    missing: tuple[str, ...]

    @property
    def named(self) -> int:
        """How many files the lab names."""
        return len(self.virtual) + len(self.other) + len(self.missing)


def file_origins(lab: Lab) -> FileOrigins:
    """Which of a lab's files (:func:`lab_files`) are the virtual rig's, which are others and which are missing.

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    FileOrigins
    """
    files = lab_files(lab)
    return FileOrigins(virtual=tuple(f.role for f in files if f.exists and f.virtual),
                       other=tuple(f.role for f in files if f.exists and not f.virtual),
                       missing=tuple(f.role for f in files if not f.exists))


def plant_choices(lab: Lab) -> Mapping[str, Any]:
    """The design made with each plant the lab has, the one it uses first.

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    mapping of str to labkit.design.Design
        ``"given"`` (A and B from the lab file) when the lab gives them, and one entry
        per fit of the design's step test (``"graphical"``, ``"lsq"``) when it has one.
        The first entry is :attr:`Lab.design` itself.
    """
    first = "given" if lab.plant_given else lab.config.design.fit
    designs = {first: lab.design}
    for method, f in lab.fits.items():
        if method not in designs:
            designs[method] = design_chain(A=f.A_counts_per_s_per_V, B=f.B_s, T=lab.T_s, tau=lab.tau_s,
                                           gear_ratio=lab.gear_ratio, fit=f)
    return MappingProxyType(designs)


# --- chapters 8-9: the lab against the report, and the lab file as used

def design_arm_mm(lab: Lab) -> float | None:
    """The arm the design is made for, mm: :attr:`Lab.design_arm_mm` (see :attr:`Lab.design_arm` for the rule).

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    float or None
        None when nothing tells (a lab given by its values alone, with no Part A).
    """
    return lab.design_arm_mm


def changed_in_code(lab: Lab) -> dict[str, Any]:
    """The design values of ``lab`` that differ from its lab file's, by their lab.toml keys.

    ``Lab.load(tau=0.03)`` or ``lab.with_values(...)`` change values in code; this says
    which, so that a page can show the file and what was changed beside it.

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    dict
        lab.toml key (``"tau"``, ``"sample_time"``, ``"A"`` ...) → the value used (s for
        times, a Path for ``step_file``); empty for a lab given by values alone.
    """
    if lab.config.path is None:
        return {}
    on_file = load_lab(lab.config.path).design
    used = lab.config.design
    return {k.key: getattr(used, k.field) for k in DESIGN_KEYS if getattr(used, k.field) != getattr(on_file, k.field)}


def design_on(part: Part) -> Lab:
    """The same design (T, τ, gear ratio) made on this Part's arm instead: on its step test's fit.

    Parameters
    ----------
    part : Part

    Returns
    -------
    Lab
        A lab of values alone (no runs).

    Raises
    ------
    LabkitError
        The Part has no step test to fit.
    """
    fit = part.fit
    if fit is None:
        raise LabkitError(f"Part {part.name} has no step test to design on (the lab gives A and B and names none)")
    lab = part.lab
    return Lab.from_values(A=fit.A_counts_per_s_per_V, B=fit.B_s, sample_time=lab.T_s, tau=lab.tau_s,
                           gear_ratio=lab.gear_ratio, arm_mm=part.arm_mm)


def rival_designs(lab: Lab) -> Mapping[str, Any]:
    """Other plausible designs of this lab, to set the verdict's tolerance against (chapter 6).

    The other readings of the step test the design plant comes from: the design's own step
    test (:func:`plant_choices`), or, for A and B given, the step test they match
    (:attr:`Lab.plant_match`); with neither, the report's plant (A = 11667 counts/s/V,
    B = 0.143 s) at this lab's sample time, τ and gear ratio, unless that is this design.

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    mapping of str to labkit.design.Design
        ``"graphical"``, ``"lsq"`` or ``"report"``: each with the lab's T, τ and gear ratio.
    """
    from labkit.rig import REPORT_DESIGN

    choices = dict(plant_choices(lab))
    first = next(iter(choices))
    rivals = {m: d for m, d in choices.items() if m != first}
    matched = lab.plant_match.matched if lab.plant_given else None
    if not rivals and matched is not None:
        step = read_step_test(matched.path)
        for m in FIT_METHODS:
            f = fit_step(step, method=m)
            rivals[m] = design_chain(A=f.A_counts_per_s_per_V, B=f.B_s, T=lab.T_s, tau=lab.tau_s,
                                     gear_ratio=lab.gear_ratio, fit=f)
    if not rivals and (lab.A, lab.B) != (REPORT_DESIGN["A"], REPORT_DESIGN["B"]):
        rivals["report"] = design_chain(A=REPORT_DESIGN["A"], B=REPORT_DESIGN["B"], T=lab.T_s, tau=lab.tau_s,
                                        gear_ratio=lab.gear_ratio)
    return MappingProxyType(rivals)


__all__ += ["FileOrigins", "changed_in_code", "design_arm_mm", "design_on", "file_origins", "rival_designs"]
