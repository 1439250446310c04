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
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from types import MappingProxyType
from typing import Any

from labkit.config import DesignConfig, LabConfig, PartConfig, load_lab
from labkit.design import InnerDesign, OuterLoop, design_chain
from labkit.errors import LabkitError, positive
from labkit.fit import FIT_METHODS, StepFit, fit_step
from labkit.io import LabFile, read_run, read_step_test
from labkit.law import RigController
from labkit.plant import VelocityPlant, velocity_plant

__all__ = ["Lab", "Part", "RigInputs"]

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
        The position gain (rad/s of motor speed per rad of output error, before the rig's factor 2).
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

    def step_measures(self, output_counts=None):
        """Rise time, settling time, overshoot and final error of each set-point step of the run.

        Parameters
        ----------
        output_counts : array-like, optional
            An output position per sample of the run, output counts (a simulation's);
            default the run's logged output.

        Returns
        -------
        tuple of labkit.metrics.StepMetrics
            One per set-point change, keyed by its time (:func:`labkit.metrics.segment_metrics`).
        """
        from labkit.metrics import segment_metrics

        d = self.run.data
        y = d["output_counts"] if output_counts is None else output_counts
        return segment_metrics(d["time_s"], d["setpoint_counts"], y)
