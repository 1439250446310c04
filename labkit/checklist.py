"""The lab checklist: what a lab needs before, during and after its session, and what is done.

Chapter 11 of the book is regenerated from :func:`checklist` for each lab: the five numbers to
type into the rig with the decimals they are typed with (K, not 2K: the rig software forms 2K
itself), the set-point profile the runs follow, which arm each Part runs on, the files to
record and where the lab file expects them, and each run's state (:attr:`labkit.lab.Part.state`):
made with the design, not made with it, not recorded, or named but not found.

The course names its files ``ROT<arm>.M`` (a step test of the arm of that length in mm) and
``A_<name>.M``, ``B_<name>.M`` (the Part A and Part B runs of a student): :data:`labkit.course.STEP_TEST_NAME`
and :data:`labkit.course.RUN_NAME` are those patterns. Nothing here knows the rig software's screens, only
what it needs and what it writes.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

from labkit.course import RUN_NAME, STEP_TEST_NAME, step_test_name
from labkit.keys import key_text
from labkit.units import RIG_GAIN_FACTOR, TYPED_DECIMALS, typed

if TYPE_CHECKING:  # pragma: no cover
    from labkit.lab import Lab, Part

__all__ = ["Checklist", "ProfileFacts", "RUN_NAME", "RunItem", "STEP_TEST_NAME", "StepTestItem", "TypedNumber",
           "checklist"]


@dataclass(frozen=True)
class TypedNumber:
    """One of the five numbers typed into the rig.

    Attributes
    ----------
    name : str
        ``"a1"``, ``"a2"``, ``"c0"``, ``"c1"`` or ``"K"``.
    value : float
        The design's value (a1, a2 dimensionless; c0, c1 in V per rad/s; K in 1/s).
    """

    name: str
    value: float

    @property
    def decimals(self) -> int:
        """The decimals it is typed with (:data:`labkit.units.TYPED_DECIMALS`)."""
        return TYPED_DECIMALS[self.name]

    @property
    def typed(self) -> float:
        """``value`` as it is typed with them (:func:`labkit.units.typed`)."""
        return typed(self.value, self.name)

    @property
    def rounding_change(self) -> float:
        """|typed/value − 1|, fraction: how far typing moves the number (0 for a zero value typed as zero)."""
        return 0.0 if self.value == 0.0 else abs(self.typed / self.value - 1.0)


@dataclass(frozen=True)
class ProfileFacts:
    """The set-point profile the runs follow (:attr:`labkit.lab.Lab.setpoints`).

    Attributes
    ----------
    path : Path
        The profile file.
    shipped : bool
        True when it is the shipped ``INPUT.TXT`` (the lab file names no ``[design] setpoint_file``).
    n_samples : int
        Its values, one per sample.
    duration_s : float
        How long a run through it lasts at the design's sample time, s.
    levels_counts : tuple of float
        The set points it holds, in the order they come (each change of value starts a new one), output counts.
    """

    path: Path
    shipped: bool
    n_samples: int
    duration_s: float
    levels_counts: tuple[float, ...]


@dataclass(frozen=True)
class RunItem:
    """A Part's run: where the lab file expects it, its arm, and its state.

    Attributes
    ----------
    part : str
        ``"A"`` or ``"B"``.
    key : str
        The lab file's key that names it, or would (``"[part_a] run_file"``).
    path : Path or None
        The file the lab expects (absolute); None when the lab file names none yet.
    state : str
        :attr:`labkit.lab.Part.state`: ``"made"``, ``"not made"``, ``"not recorded"`` or
        ``"file missing"`` (:data:`labkit.lab.PART_STATES`).
    arm_mm : float
        The arm the run is made on, mm.
    course_name : bool
        True when the file is named as the course names runs (``A_<name>.M`` for Part A).
    recorded : bool
        True when the file exists.
    run_ok : bool or None
        The run's sample time and set points are the design's and the lab's profile
        (:attr:`labkit.lab.RunCheck.ok`); None until it is recorded.
    made_with_design : bool or None
        The verdict (:attr:`labkit.lab.Part.made_with_design`); None until it is recorded.
    """

    part: str
    key: str
    path: Path | None
    state: str
    arm_mm: float
    course_name: bool
    recorded: bool
    run_ok: bool | None
    made_with_design: bool | None

    @property
    def done(self) -> bool:
        """Recorded, at the design's sample time and on the lab's profile, and made with the design."""
        return bool(self.state == "made" and self.run_ok)

    @property
    def file_missing(self) -> bool:
        """The lab file names the run, and it is not there (the name may be mistyped: :attr:`labkit.lab.RunCheck.close_name`)."""
        return self.state == "file missing"


@dataclass(frozen=True)
class StepTestItem:
    """A step test the lab uses, or one it could use: a Part's arm without a step test of its own.

    Attributes
    ----------
    use : str
        ``"design"`` (the step test the plant is fitted to), ``"part_a"`` or ``"part_b"``
        (a step test of that Part's arm).
    key : str
        The lab file's key that names it, or would (``"[part_b] step_file"``).
    arm_mm : float or None
        The arm, mm (None when nothing tells).
    course_file : str or None
        The course's name for it (``ROT335.M``), from the arm; None when no arm is known.
    path : Path or None
        The file the lab names (absolute), None when it names none.
    exists : bool
        The named file is there.
    """

    use: str
    key: str
    arm_mm: float | None
    course_file: str | None
    path: Path | None
    exists: bool

    @property
    def named(self) -> bool:
        """The lab file names a step test for this use."""
        return self.path is not None


@dataclass(frozen=True)
class Checklist:
    """What a lab needs before, during and after its session (:func:`checklist`).

    Attributes
    ----------
    typed : tuple of TypedNumber
        a1, a2, c0, c1 and K, in the order they appear in the rig's law.
    two_K_typed : float
        What the rig software multiplies the position error by: 2 × the typed K, 1/s.
    verdict_tolerance : float
        How far a run's law may be from the design's and count as made with it
        (:data:`labkit.verdict.TOLERANCE`), fraction: typing must stay far below it.
    T_s : float
        The design's sample time, s: the rig must run at it.
    profile : ProfileFacts
        The set points the runs follow.
    step_tests : tuple of StepTestItem
        The design's step test (when the plant is fitted, or the lab names one), and one per
        Part whose arm is not the design's: its own step test, or the one to record.
    runs : tuple of RunItem
        Part A's run, then Part B's.
    lab_folder : Path or None
        The lab file's folder: relative paths in it are taken from there.
    """

    typed: tuple[TypedNumber, ...]
    two_K_typed: float
    verdict_tolerance: float
    T_s: float
    profile: ProfileFacts
    step_tests: tuple[StepTestItem, ...]
    runs: tuple[RunItem, ...]
    lab_folder: Path | None

    def __getitem__(self, name: str) -> TypedNumber:
        for t in self.typed:
            if t.name == name:
                return t
        raise KeyError(name)

    @property
    def largest_rounding_change(self) -> float:
        """The largest :attr:`TypedNumber.rounding_change` of the five, fraction."""
        return max(t.rounding_change for t in self.typed)

    @property
    def recorded(self) -> int:
        """How many of the runs are recorded."""
        return sum(r.recorded for r in self.runs)

    @property
    def to_record(self) -> tuple[RunItem, ...]:
        """The runs not recorded yet (named or not: the named ones not found are :attr:`missing` too)."""
        return tuple(r for r in self.runs if not r.recorded)

    @property
    def missing(self) -> tuple[RunItem, ...]:
        """The runs the lab file names that are not there (``"file missing"``)."""
        return tuple(r for r in self.runs if r.file_missing)

    @property
    def done(self) -> tuple[RunItem, ...]:
        """The runs recorded on the lab's terms and made with the design (:attr:`RunItem.done`)."""
        return tuple(r for r in self.runs if r.done)

    @property
    def step_tests_to_record(self) -> tuple[StepTestItem, ...]:
        """Step tests of a Part's arm that the lab does not name yet (Part simulated on the design plant till then)."""
        return tuple(s for s in self.step_tests if s.use != "design" and not s.named)


def _levels(counts: Any) -> tuple[float, ...]:
    import numpy as np

    c = np.asarray(counts, dtype=float)
    if c.size == 0:
        return ()
    starts = np.r_[0, np.flatnonzero(np.diff(c)) + 1]
    return tuple(float(x) for x in c[starts])


def _run_item(part: Part) -> RunItem:
    path = part.config.run_file
    named = RUN_NAME.match(path.name) if path is not None else None
    recorded = part.recorded
    return RunItem(part=part.name, key=key_text(part.config.section, "run_file"), path=path, state=part.state,
                   arm_mm=part.arm_mm, course_name=bool(named and named.group(1).upper() == part.name),
                   recorded=recorded, run_ok=part.run_check.ok if recorded else None,
                   made_with_design=part.made_with_design)


def _step_items(lab: Lab) -> tuple[StepTestItem, ...]:
    items = []
    d = lab.config.design
    if d.step_file is not None:
        arm = lab.design_arm_mm
        items.append(StepTestItem("design", key_text("design", "step_file"), arm, step_test_name(arm), d.step_file,
                                  d.step_file.is_file()))
    for part in (lab.part_a, lab.part_b):
        own = part.config.step_file
        if own is None and part.on_design_arm:
            continue  # the design's own step test is this arm's
        items.append(StepTestItem(part.config.section, key_text(part.config.section, "step_file"), part.arm_mm,
                                  step_test_name(part.arm_mm), own, own is not None and own.is_file()))
    return tuple(items)


def checklist(lab: Lab) -> Checklist:
    """The checklist of a lab loaded from its lab file.

    Parameters
    ----------
    lab : labkit.lab.Lab
        With Part A and Part B (:meth:`labkit.lab.Lab.load`).

    Returns
    -------
    Checklist

    Raises
    ------
    LabkitError
        A lab given by its values alone (it has no Parts), or a recorded run that is not a
        valid run file.
    """
    from labkit.verdict import TOLERANCE

    ri = lab.rig_inputs
    numbers = tuple(TypedNumber(name=n, value=getattr(ri, n)) for n in TYPED_DECIMALS)
    runs = (_run_item(lab.part_a), _run_item(lab.part_b))  # raises for a lab of values alone
    sp = lab.setpoints
    profile = ProfileFacts(path=sp.path, shipped=sp.shipped, n_samples=int(sp.counts.size),
                           duration_s=float(sp.counts.size) * lab.T_s, levels_counts=_levels(sp.counts))
    return Checklist(typed=numbers, two_K_typed=RIG_GAIN_FACTOR * numbers[-1].typed, verdict_tolerance=TOLERANCE,
                     T_s=lab.T_s, profile=profile, step_tests=_step_items(lab), runs=runs,
                     lab_folder=None if lab.config.path is None else lab.config.path.parent)
