"""The Lab facade: a lab's inputs, its design chain and its Parts, each computed on first use.

:class:`Lab` asks the modules beside it for the rest: :mod:`labkit.lab.part` (a Part's run and
what the design predicts for it), :mod:`labkit.lab.arms` (which arm the design plant belongs
to), :mod:`labkit.lab.checks` (the inputs checked against each other) and
:mod:`labkit.lab.files` (the set points and the lab's files).
"""

from __future__ import annotations

import dataclasses
import os
import warnings
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Any

from labkit.config import SHIPPED_PROFILE, DesignConfig, LabConfig, change_design, design_key, load_lab
from labkit.design import InnerDesign, OuterLoop, design_chain
from labkit.errors import LabkitError, LabkitWarning
from labkit.fit import FIT_METHODS, StepFit, fit_step
from labkit.io import LabFile, read_profile, read_step_test
from labkit.lab.arms import DesignArm, PlantMatch, find_design_arm, match_plant
from labkit.lab.checks import Check, lab_checks
from labkit.lab.files import Setpoints, project_folder, read_only
from labkit.lab.part import Part
from labkit.law import RigController
from labkit.plant import VelocityPlant
from labkit.rig import is_virtual

__all__ = ["Lab", "RigInputs"]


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
            The lab file's lab, with the values changed.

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
            A lab of values alone: no files, no Part A or B.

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
            Its plant fitted to ``step_file``; no Part A or B.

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
        from labkit.identify import compare_laws  # here: not on the CLI design path (start-up)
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
        from labkit.locus import root_locus  # here: not on the CLI design path (start-up)
        return root_locus(self.outer)

    @cached_property
    def setpoints(self) -> Setpoints:
        """The lab's set-point profile (``[design] setpoint_file``, else the shipped INPUT.TXT), read once.

        The rig software steps through it one value per sample; the design is simulated
        with it, and each Part's run is checked against it (:attr:`Part.run_check`).
        """
        given = self.config.design.setpoint_file
        profile = read_profile(given if given is not None else SHIPPED_PROFILE)
        return Setpoints(counts=read_only(profile.column("setpoint_counts")),
                         path=given if given is not None else SHIPPED_PROFILE, shipped=given is None)

    @property
    def project_folder(self) -> Path | None:
        """The folder the book names the lab's files from (:func:`labkit.lab.files.project_folder`), None outside a book.

        Looked for from the working folder each time it is asked for, as the display is given it
        (``display.path(lab.config.path, lab.project_folder)``).
        """
        return project_folder()

    # --- which arm the design plant belongs to, and the lab's inputs checked against each other

    @cached_property
    def plant_match(self) -> PlantMatch:
        """The design's A and B set against the fit of each step test the lab names (:class:`PlantMatch`).

        What it is for: when the lab gives A and B, which arm's step test they match tells the
        arm the design plant belongs to (:attr:`design_arm`). For a fitted plant the design's
        own step test matches itself, and the others show how far the other arms are.
        """
        return match_plant(self)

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
        return find_design_arm(self)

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
        return tuple(lab_checks(self))

    def warn(self) -> None:
        """Issue a :class:`labkit.errors.LabkitWarning` for each failed check of :attr:`checks` (one line each)."""
        for check in self.checks:
            if not check.ok:
                warnings.warn(check.message, LabkitWarning, stacklevel=2)

    @cached_property
    def linear(self):
        """The linear simulation of the design (its controller on its plant, at its T) for :attr:`setpoints`."""
        from labkit.sim import simulate_linear  # here: not on the CLI design path (start-up)
        return simulate_linear(self.inner, self.controller.two_K, self.gear_ratio, self.setpoints.counts, T_s=self.T_s)

    @cached_property
    def demand(self):
        """The drive :attr:`linear` asks for, against the rig's limit (:class:`labkit.saturation.Demand`)."""
        from labkit.saturation import drive_demand  # here: not on the CLI design path (start-up)
        return drive_demand(self.linear, self.controller)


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
