"""A rival design in view: what the verdict makes of a run made with another design than the lab's.

Chapters 6 and 7 teach what a run *not* made with this design looks like. On a lab whose runs were
made with its design (the shipped one) or are not recorded yet, they show it on a rival: the
virtual rig runs the Part's run with a design a student of this lab could plausibly have made
instead, and the run is judged, identified and inverted as a recorded run is
(:func:`labkit.verdict.judge_run`, :func:`labkit.ran_design.ran_design`).

The rivals are those of :func:`labkit.lab.rival_designs` (the other reading of the step test, the
readings of the step test given A and B match) and the report's plant (A = 11667 counts/s/V,
B = 0.143 s) designed with the lab's T, τ and gear ratio, unless that is the lab's own plant.
:func:`teaching_rival` takes the one whose controller gain c0 is farthest from the design's: the
one the verdict is likeliest to tell apart.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

__all__ = ["RivalRun", "rival_run", "rivals", "teaching_rival"]

#: The seed of the encoders' sub-count phases of a rival's run (a fixed one: the page is the same on every build).
RIVAL_SEED = 20261223


@dataclass(frozen=True)
class RivalRun:
    """A Part's run made on the virtual rig with a rival design, judged against the lab's design.

    Attributes
    ----------
    name : str
        The rival's key: ``"graphical"``, ``"lsq"`` (a reading of the step test) or ``"report"``.
    design : labkit.design.Design
        The rival design (its plant: ``design.plant.A_counts_per_s_per_V``, ``design.plant.B_s``).
    verdict : labkit.verdict.Verdict
        The lab's verdict on the rival's run (:func:`labkit.verdict.judge_run`).
    ran_design : labkit.ran_design.RanDesign or labkit.ran_design.NotADesign
        The design the run's identified law is.
    differences : tuple of labkit.ran_design.DesignDifference
        That design against the lab's (:func:`labkit.ran_design.design_differences`); empty when
        the law is no design.
    """

    name: str
    design: Any
    verdict: Any
    ran_design: Any
    differences: tuple

    @property
    def differs(self) -> tuple[str, ...]:
        """The numbers of the ran design that differ from the lab's (``("B",)``)."""
        return tuple(d.key for d in self.differences if d.differs)


def rivals(lab: Any) -> Mapping[str, Any]:
    """The rival designs of a lab: :func:`labkit.lab.rival_designs`, and the report's plant unless it is the lab's.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    mapping of str to labkit.design.Design
    """
    from labkit.lab.whatifs import report_rival, rival_designs

    found = dict(rival_designs(lab))
    report = report_rival(lab)
    if "report" not in found and report is not None:
        found["report"] = report
    return MappingProxyType(found)


def rival_run(part: Any, name: str, design: Any) -> RivalRun:
    """The Part's run made on the virtual rig with ``design``, and what the verdict makes of it.

    The Part's arm, the lab's set-point profile and the design's sample time, every non-ideality
    on, the rival's five numbers as they are typed (:func:`labkit.rig.simulate_run`).

    Parameters
    ----------
    part : labkit.lab.Part
    name : str
        The rival's key (:func:`rivals`).
    design : labkit.design.Design

    Returns
    -------
    RivalRun
    """
    from labkit.lab.prediction import physics_step_s
    from labkit.ran_design import design_differences, ran_design
    from labkit.rig import load_params, simulate_run
    from labkit.verdict import judge_run

    lab = part.lab
    run = simulate_run(load_params(), part.arm_mm, lab.setpoints.counts, design.controller(), T_s=lab.T_s,
                       dt_s=physics_step_s(lab.T_s), seed=RIVAL_SEED, warn=False).frame()
    verdict = judge_run(run, lab.controller, sample_time_s=lab.T_s)
    ran = ran_design(verdict.identification)
    differences = design_differences(ran, lab.design_numbers) if hasattr(ran, "B_s") else ()
    return RivalRun(name=name, design=design, verdict=verdict, ran_design=ran, differences=tuple(differences))


def teaching_rival(part: Any) -> RivalRun | None:
    """The rival whose c0 is farthest from the lab's design, run on the Part's arm (None: the lab has no rival).

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    RivalRun or None
    """
    found = rivals(part.lab)
    if not found:
        return None
    c0 = part.lab.controller.c0
    name = max(found, key=lambda n: abs(found[n].controller().c0 / c0 - 1.0))
    return rival_run(part, name, found[name])
