"""A student's lab, computed once: from lab.toml to the numbers for the rig, and each Part's runs.

The book's chapters, the command line and the tests all ask this one object::

    lab = Lab.load()                          # data/lab.toml, $LABKIT_CONFIG, or the shipped lab
    lab = Lab.load("my/lab.toml", tau=0.030)  # the same lab with a value changed in code
    lab = Lab.from_values(A=11667, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)

    lab.fit, lab.plant, lab.inner, lab.outer  # the design chain
    lab.rig_inputs                            # what the student types into the rig
    lab.part_a.verdict                        # was the Part A run made with this design?
    lab.part_a.linear, lab.part_a.virtual     # the linear simulation and the virtual rig

Each result is computed the first time it is asked for and kept, so a chapter that shows
the design and another that uses it run the chain once each, the same way, and the command
line gives the same answers as the book.
"""

from __future__ import annotations

import dataclasses
import math
import os
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from labkit.config import DesignConfig, LabConfig, PartConfig, load_lab
from labkit.design import InnerDesign, OuterLoop, design_chain
from labkit.errors import LabkitError, positive
from labkit.fit import FIT_METHODS, StepFit, fit_step
from labkit.io import LabFile, read_run, read_step_test
from labkit.plant import VelocityPlant, velocity_plant

if TYPE_CHECKING:  # the law (and numba, which compiles it) is imported only when a run is used
    from labkit.law import RigController

__all__ = ["Lab", "NamedFile", "Part", "RigInputs", "Setpoints", "StepSignals", "lab_files", "plant_choices"]

#: The values of the design that :meth:`Lab.load` can change in code, and their lab.toml keys.
_CHANGES = {"T": "sample_time", "tau": "tau", "gear_ratio": "gear_ratio", "fit": "fit", "A": "A", "B": "B",
            "step_file": "step_file"}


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


def _changed(design: DesignConfig, lab_path: Path, changes: Mapping[str, Any]) -> DesignConfig:
    """The design section with values changed in code, checked as lab.toml's values are."""
    unknown = sorted(set(changes) - set(_CHANGES))
    if unknown:
        raise LabkitError(f"Lab.load: unknown value {unknown[0]!r}; expected one of {', '.join(_CHANGES)}")
    new: dict[str, Any] = {}
    for name, value in changes.items():
        if name == "fit":
            if value not in FIT_METHODS:
                raise LabkitError(f"fit={value!r}: expected one of {', '.join(FIT_METHODS)}")
            new["fit"] = value
        elif name == "step_file":
            path = Path(value).expanduser()
            path = path if path.is_absolute() else Path.cwd() / path
            if not path.is_file():
                raise LabkitError(f"step_file={str(value)!r}: no such file ({path})")
            new["step_file"] = path.resolve()
        else:
            field = {"T": "sample_time_s", "tau": "tau_s", "gear_ratio": "gear_ratio", "A": "A_counts_per_s_per_V",
                     "B": "B_s"}[name]
            new[field] = positive(name, value)
    out = dataclasses.replace(design, **new)
    if (out.A_counts_per_s_per_V is None) != (out.B_s is None):
        raise LabkitError("A and B go together: give both (the plant given directly), or neither (fit the step test)")
    if out.A_counts_per_s_per_V is None and out.step_file is None:
        raise LabkitError(f"{lab_path}: the design needs a step_file to fit, or A and B")
    if "fit" in changes and out.A_counts_per_s_per_V is not None:
        raise LabkitError(f"fit={changes['fit']!r} cannot be used with A and B given: nothing is fitted")
    return out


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
            Design values to use instead of the file's: ``T`` and ``tau`` (s),
            ``gear_ratio``, ``fit`` (``"graphical"`` or ``"lsq"``), ``A`` (counts/s/V) and
            ``B`` (s) together, ``step_file``.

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
            config = dataclasses.replace(config, design=_changed(config.design, config.path, changes))
        return cls(config)

    @classmethod
    def from_values(cls, *, A: float, B: float, T: float, tau: float, gear_ratio: float) -> Lab:
        """A lab given by its design values alone (no files: the design, no Part A or B).

        Parameters
        ----------
        A : float
            Plant gain, counts/s per volt.
        B : float
            Plant time constant, s.
        T : float
            Sample time, s.
        tau : float
            Desired speed-loop time constant, s.
        gear_ratio : float
            Motor turns per output turn.

        Returns
        -------
        Lab
        """
        design = DesignConfig(step_file=None, sample_time_s=positive("T", T), tau_s=positive("tau", tau),
                              gear_ratio=positive("gear_ratio", gear_ratio), A_counts_per_s_per_V=positive("A", A),
                              B_s=positive("B", B))
        return cls(LabConfig(path=None, design=design, part_a=None, part_b=None))

    @classmethod
    def from_step_test(cls, step_file: str | os.PathLike, *, T: float, tau: float, gear_ratio: float,
                       fit: str = "graphical") -> Lab:
        """A lab given by a step test to fit and the design values (no lab file: no Part A or B).

        Parameters
        ----------
        step_file : path-like
            The step test the plant is fitted to (relative to the working folder).
        T : float
            Sample time, s.
        tau : float
            Desired speed-loop time constant, s.
        gear_ratio : float
            Motor turns per output turn.
        fit : {"graphical", "lsq"}
            How the step test is fitted.

        Returns
        -------
        Lab

        Raises
        ------
        LabkitError
            A missing step file, an unknown fit or a value that is not a positive number.
        """
        design = DesignConfig(step_file=None, sample_time_s=positive("T", T), tau_s=positive("tau", tau),
                              gear_ratio=positive("gear_ratio", gear_ratio))
        design = _changed(design, None, {"step_file": step_file, "fit": fit})
        return cls(LabConfig(path=None, design=design, part_a=None, part_b=None))

    def with_values(self, **changes: Any) -> Lab:
        """This lab with design values changed (see :meth:`load`); its runs stay the same.

        Returns
        -------
        Lab
        """
        return Lab(dataclasses.replace(self.config, design=_changed(self.config.design, self.config.path, changes)))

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
        """Both fits of the design's step test, by method (empty without a step test)."""
        if self.step is None:
            return MappingProxyType({})
        return MappingProxyType({m: fit_step(self.step, method=m) for m in FIT_METHODS})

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

    # ------------------------------------------------------------------ the parts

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
        """The set points the design is simulated with: the Part A run's, else the shipped profile."""
        from importlib.resources import as_file, files

        from labkit.io import read_profile

        part = self.config.part_a
        if part is not None and part.run_file.is_file():
            return Setpoints(counts=_read_only(self.part_a.run.data["setpoint_counts"].to_numpy(dtype=float)),
                             path=part.run_file, from_run=True)
        with as_file(files("labkit.shipped").joinpath(SHIPPED_PROFILE)) as path:
            profile = read_profile(path)
        return Setpoints(counts=_read_only(profile.data["setpoint_counts"].to_numpy(dtype=float)),
                         path=Path(SHIPPED_PROFILE), from_run=False)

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


@dataclass(frozen=True, eq=False)
class Part:
    """One Part of the lab: its run, the verdict on it, and the simulations beside it.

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

    @cached_property
    def run(self) -> LabFile:
        """The logged run (a LabkitError names the file and the lab.toml key when it is missing)."""
        return read_run(self.config.existing_run_file())

    @property
    def T_s(self) -> float:
        """The run's own sample time, s."""
        return self.run.sample_time_s

    @cached_property
    def virtual_run(self) -> bool:
        """True when the run is one of the virtual rig's shipped files (a model's output, not a measurement)."""
        from labkit.rig import is_virtual

        return is_virtual(self.config.existing_run_file())

    @cached_property
    def step(self) -> LabFile | None:
        """The step test of this Part's arm: its own, else the design's (None if neither)."""
        f = self.config.step_file
        return read_step_test(f) if f is not None else self.lab.step

    @property
    def own_step(self) -> bool:
        """True when the Part names a step test of its own (another arm than the design's)."""
        return self.config.step_file is not None

    @cached_property
    def fit(self) -> StepFit | None:
        """The fit of this arm's step test, by the design's method (the design's own for Part A)."""
        if not self.own_step:
            return self.lab.fit
        method = self.lab.config.design.fit if not self.lab.plant_given else "graphical"
        return fit_step(self.step, method=method)

    @cached_property
    def verdict(self):
        """Was the run made with this design? (:class:`labkit.verdict.Verdict`, with its reasons)."""
        from labkit.verdict import judge_run

        return judge_run(self.run, self.lab.controller, sample_time_s=self.lab.T_s)

    @property
    def made_with_design(self) -> bool:
        """The verdict's answer."""
        return self.verdict.made_with_design

    @cached_property
    def identification(self):
        """The controller estimated from the run alone (:class:`labkit.identify.Identification`)."""
        from labkit.identify import identify_run

        return identify_run(self.run)

    @cached_property
    def controller(self) -> RigController:
        """The controller the comparisons use: the design's if the run was made with it, else the run's own."""
        return self.lab.controller if self.made_with_design else self.identification.controller()

    def _plant_at_run_T(self, A: float, B: float) -> VelocityPlant:
        if math.isclose(self.T_s, self.lab.T_s, rel_tol=1e-9) and (A, B) == (self.lab.A, self.lab.B):
            return self.lab.plant
        return velocity_plant(A, B, self.T_s)

    @cached_property
    def design_plant(self) -> VelocityPlant:
        """The design plant at the run's sample time."""
        return self._plant_at_run_T(self.lab.A, self.lab.B)

    @cached_property
    def plant(self) -> VelocityPlant:
        """This arm's plant at the run's sample time (the design plant when the arm is the design's)."""
        if not self.own_step:
            return self.design_plant
        return self._plant_at_run_T(self.fit.A_counts_per_s_per_V, self.fit.B_s)

    @cached_property
    def linear(self):
        """The linear simulation of the run's set points with :attr:`controller` on :attr:`plant`."""
        from labkit.sim import simulate_linear

        c = self.controller
        return simulate_linear(c, c.two_K, self.lab.gear_ratio, self.run, plant=self.plant)

    @cached_property
    def linear_design_plant(self):
        """The same linear simulation on the design plant (what the design expected)."""
        if self.plant is self.design_plant:
            return self.linear
        from labkit.sim import simulate_linear

        c = self.controller
        return simulate_linear(c, c.two_K, self.lab.gear_ratio, self.run, plant=self.design_plant)

    @cached_property
    def gap_shares(self):
        """The virtual rig on this run, each non-ideality switched on alone (:class:`labkit.rig.GapShares`)."""
        from labkit.rig import gap_shares

        return gap_shares(self.run, self.arm_mm, self.controller, warn=False)

    @property
    def virtual(self):
        """The virtual rig's output position for this run with :attr:`controller`, output counts."""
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
        """The step measures of the run and of the simulations beside it (:class:`StepSignals`)."""
        from labkit.metrics import segment_metrics

        d = self.run.data
        t, sp = d["time_s"].to_numpy(), d["setpoint_counts"].to_numpy()
        return StepSignals(*(segment_metrics(t, sp, y) for y in (
            d["output_counts"].to_numpy(), self.linear.output_counts, self.linear_design_plant.output_counts,
            self.virtual)))

    @cached_property
    def limit_s(self) -> tuple[float, ...]:
        """Time the run's drive sits at the ±126 limit in each set-point step, s (pairs with :attr:`steps`)."""
        from labkit.metrics import limit_time_s

        d = self.run.data
        return limit_time_s(d["time_s"], d["setpoint_counts"], d["pwm"])

    @cached_property
    def robustness(self):
        """The virtual rig with :attr:`controller` over arm lengths and gear play (:class:`labkit.rig.Sweep`).

        Arms: :data:`labkit.rig.ROBUSTNESS_ARMS_MM` and this run's own; play:
        :data:`labkit.rig.ROBUSTNESS_PLAY`; the slip phase of :attr:`gap_shares`.
        """
        from labkit.rig import ROBUSTNESS_PLAY, robustness_arms, sweep

        return sweep(self.run, self.arm_mm, self.controller, robustness_arms(self.arm_mm), play_factors=ROBUSTNESS_PLAY,
                     slip_phase_counts=self.gap_shares.slip_phase_counts, warn=False)

    @cached_property
    def clip_check(self):
        """The virtual rig on the other Part's arm and this one, with and without the ±126 clip.

        A :class:`labkit.rig.Sweep` with switches ``(FULL, FULL without saturation)`` and
        arms ``(other arm, this arm)``: this run's set points, controller and slip phase.
        """
        from labkit.rig import FULL, sweep

        no_clip = dataclasses.replace(FULL, saturation=False)
        return sweep(self.run, self.arm_mm, self.controller, (self.other.arm_mm, self.arm_mm), switches=(FULL, no_clip),
                     slip_phase_counts=self.gap_shares.slip_phase_counts, warn=False)

    # --- chapter 6: Part A (the run beside the design; shared with chapter 7)

    @cached_property
    def saturated_fraction(self) -> float:
        """Fraction of the run's samples whose logged drive sits at the rig's ±126 PWM clip."""
        import numpy as np

        from labkit.units import PWM_LIMIT

        return float(np.mean(np.abs(self.run.data["pwm"].to_numpy(dtype=float)) >= PWM_LIMIT))

    @cached_property
    def linear_peak_volts(self) -> float:
        """The largest drive the linear simulation asks for, V (it has no clip: the rig gives at most ±23.625 V)."""
        import numpy as np

        return float(np.max(np.abs(self.linear.m_volts)))

    @cached_property
    def simulation_rms_counts(self) -> float:
        """RMS of the linear simulation (:attr:`linear`) minus the logged output position, output counts."""
        import numpy as np

        logged = self.run.data["output_counts"].to_numpy(dtype=float)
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


# --- chapters 4-5: the set points a design is simulated with

#: The set-point profile shipped with the workbook (the course's INPUT.TXT levels), in labkit.shipped.
SHIPPED_PROFILE = "INPUT.TXT"


def _read_only(a):
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Setpoints:
    """A set-point sequence, one value per sample: the rig steps through it one value per sample.

    Attributes
    ----------
    counts : numpy.ndarray
        Set point per sample, output counts.
    path : Path
        The file it came from (the shipped profile by its name alone).
    from_run : bool
        True when it is a run's set-point column, False for the shipped profile.
    """

    counts: Any
    path: Path
    from_run: bool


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
        ``"step"`` or ``"run"`` (None when the file does not exist).
    rows : int or None
        Number of samples (None when the file does not exist).
    sample_time_s : float or None
        Its sample time, s (None when the file does not exist).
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
    return NamedFile(role, key, path, True, f.kind, len(f.data), float(f.sample_time_s), is_virtual(path))


def lab_files(lab: Lab) -> tuple[NamedFile, ...]:
    """The data files a lab names, in the order of its lab file (each read once, through the lab).

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    tuple of NamedFile
        The design's step test (when there is one), then each Part's run and its own
        step test (when it names one). A lab given by its values alone has none.

    Raises
    ------
    LabkitError
        A named file that exists but is not a valid step test or run.
    """
    out = []
    d = lab.config.design
    if d.step_file is not None:
        out.append(_named("design step test", "[design] step_file", d.step_file, lambda: lab.step))
    for part in (lab.config.part_a, lab.config.part_b):
        if part is None:
            continue
        p = getattr(lab, part.section)
        out.append(_named(f"Part {p.name} run", f"[{part.section}] run_file", part.run_file, lambda p=p: p.run))
        if part.step_file is not None:
            out.append(_named(f"Part {p.name} step test", f"[{part.section}] step_file", part.step_file,
                              lambda p=p: p.step))
    return tuple(out)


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

#: A step test's file name that tells its arm, as the course names them (ROT445.M: 445 mm).
_ARM_IN_NAME = re.compile(r"^ROT(\d+)\.", re.IGNORECASE)


def design_arm_mm(lab: Lab) -> float | None:
    """The arm the design is made for, mm: from the step test's name, else Part A's arm.

    The course names its step tests by the arm (``ROT445.M``); a lab that gives A and B,
    or names its step test otherwise, designs for the arm of its Part A run.

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    float or None
        None when neither tells (a lab given by its values alone, with no Part A).
    """
    step = lab.config.design.step_file
    m = _ARM_IN_NAME.match(step.name) if step is not None else None
    if m:
        return float(m.group(1))
    return lab.config.part_a.arm_mm if lab.config.part_a is not None else None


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
    keys = {"step_file": "step_file", "sample_time_s": "sample_time", "tau_s": "tau", "gear_ratio": "gear_ratio",
            "fit": "fit", "A_counts_per_s_per_V": "A", "B_s": "B"}
    return {key: getattr(used, field) for field, key in keys.items() if getattr(used, field) != getattr(on_file, field)}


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
    return Lab.from_values(A=fit.A_counts_per_s_per_V, B=fit.B_s, T=lab.T_s, tau=lab.tau_s, gear_ratio=lab.gear_ratio)


__all__ += ["changed_in_code", "design_arm_mm", "design_on"]
