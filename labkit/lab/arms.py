"""Which arm a lab's design plant belongs to: the step tests it matches, and the arm the design is made for.

:func:`match_plant` sets the design's A and B against the fit of each step test the lab names
(:attr:`labkit.lab.Lab.plant_match`), by the course's tolerances
(:data:`labkit.course.MATCH_TOLERANCE_A`, :data:`labkit.course.MATCH_TOLERANCE_B`);
:func:`find_design_arm` tells the design's arm from the lab (:attr:`labkit.lab.Lab.design_arm`).
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

from labkit.course import MATCH_TOLERANCE_A, MATCH_TOLERANCE_B, step_test_arm_mm
from labkit.fit import FIT_METHODS, fit_step
from labkit.io import read_step_test
from labkit.keys import key_text
from labkit.units import relative_difference

if TYPE_CHECKING:  # the facade imports this module: its class is named here for annotations only
    from labkit.lab.core import Lab

__all__ = ["DesignArm", "PlantMatch", "StepTestMatch", "find_design_arm", "match_plant"]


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
        Both within :data:`labkit.course.MATCH_TOLERANCE_A` and :data:`labkit.course.MATCH_TOLERANCE_B`.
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
    squares) whose B is nearer, B is within 10 % of the fit's (:data:`labkit.course.MATCH_TOLERANCE_B`)
    and A within 5 % (:data:`labkit.course.MATCH_TOLERANCE_A`, which says why these bands); of
    several, the one with the nearest B.

    Attributes
    ----------
    step_tests : tuple of StepTestMatch
        Each step test the lab names, once (in the order design, Part A, Part B).
    matched : StepTestMatch or None
        The one the given A and B match (None: none).
    """

    step_tests: tuple[StepTestMatch, ...]
    matched: StepTestMatch | None


@dataclass(frozen=True)
class DesignArm:
    """The arm the design is made for, and how the lab tells it.

    Attributes
    ----------
    arm_mm : float or None
        The arm, mm (None: a lab of values alone).
    source : str
        How the lab tells it: ``"arm_mm"`` (the lab file's ``[design] arm_mm``), ``"step_file"``
        (the step test the plant is fitted to), ``"match"`` (the step test the given A and B
        match), ``"part_a"`` (Part A's arm: nothing else in the lab tells) or ``"none"``
        (nothing: a lab of values alone).
    step_file : Path or None
        The step test that tells (``"step_file"`` and ``"match"``), else None.
    """

    arm_mm: float | None
    source: str
    step_file: Path | None


def _named_step_tests(lab: Lab) -> list[tuple[Path, tuple[str, ...], float | None]]:
    """(path, keys, arm) of each step test the lab names, once per file: design, Part A, Part B."""
    found: dict[Path, list] = {}
    d = lab.config.design
    if d.step_file is not None:
        arm = d.arm_mm if d.arm_mm is not None else step_test_arm_mm(d.step_file.name)
        found[d.step_file] = [[key_text("design", "step_file")], arm]
    for part in (lab.config.part_a, lab.config.part_b):
        if part is None or part.step_file is None:
            continue
        entry = found.setdefault(part.step_file, [[], part.arm_mm])
        entry[0].append(key_text(part.section, "step_file"))
        if entry[1] is None:
            entry[1] = part.arm_mm
    return [(path, tuple(keys), arm) for path, (keys, arm) in found.items()]


def _step_file_arm(lab: Lab, path: Path) -> float | None:
    """The arm of the design's step test: its ROTnnn name, else the arm of a Part that names the same file."""
    named = step_test_arm_mm(path.name)
    if named is not None:
        return named
    for part in (lab.config.part_a, lab.config.part_b):
        if part is not None and part.step_file == path:
            return part.arm_mm
    return None


def match_plant(lab: Lab) -> PlantMatch:
    """The lab's A and B set against the fit of each step test it names (:attr:`labkit.lab.Lab.plant_match`).

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    PlantMatch
    """
    found = []
    for path, keys, arm in _named_step_tests(lab):
        step = read_step_test(path)
        readings = [fit_step(step, method=m) for m in FIT_METHODS]
        best = min(readings, key=lambda f: abs(relative_difference(lab.B, f.B_s)))
        dA, dB = relative_difference(lab.A, best.A_counts_per_s_per_V), relative_difference(lab.B, best.B_s)
        found.append(StepTestMatch(path=path, keys=keys, arm_mm=arm, method=best.method,
                                   A_counts_per_s_per_V=best.A_counts_per_s_per_V, B_s=best.B_s,
                                   A_rel_diff=dA, B_rel_diff=dB,
                                   matches=abs(dA) <= MATCH_TOLERANCE_A and abs(dB) <= MATCH_TOLERANCE_B))
    matched = min((m for m in found if m.matches), key=lambda m: abs(m.B_rel_diff), default=None)
    return PlantMatch(step_tests=tuple(found), matched=matched)


def find_design_arm(lab: Lab) -> DesignArm:
    """The arm the design is made for, and how the lab tells it (:attr:`labkit.lab.Lab.design_arm`, which gives the order).

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    DesignArm
    """
    d = lab.config.design
    if d.arm_mm is not None:
        return DesignArm(arm_mm=d.arm_mm, source="arm_mm", step_file=None)
    if not lab.plant_given and d.step_file is not None:
        arm = _step_file_arm(lab, d.step_file)
        if arm is not None:
            return DesignArm(arm_mm=arm, source="step_file", step_file=d.step_file)
    matched = lab.plant_match.matched if lab.plant_given else None
    if matched is not None and matched.arm_mm is not None:
        return DesignArm(arm_mm=matched.arm_mm, source="match", step_file=matched.path)
    if lab.config.part_a is not None:
        return DesignArm(arm_mm=lab.config.part_a.arm_mm, source="part_a", step_file=None)
    return DesignArm(arm_mm=None, source="none", step_file=None)
