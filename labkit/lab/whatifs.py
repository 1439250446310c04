"""What-ifs of a lab: its design with each plant it has, the same design on a Part's arm, and rival designs.

Each takes a :class:`labkit.lab.Lab` (or a Part) and gives designs (:class:`labkit.design.Design`)
or a lab of values alone; none changes the lab.
"""

from __future__ import annotations

from collections.abc import Mapping
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.fit import FIT_METHODS, StepFit, fit_step
from labkit.io import read_step_test
from labkit.printed import INPUTS

if TYPE_CHECKING:  # the facade's classes, named here for annotations only
    from labkit.lab.core import Lab
    from labkit.lab.part import Part

__all__ = ["design_on", "plant_choices", "report_rival", "rival_designs"]


def _design_with(lab: Lab, A: float, B: float, fit: StepFit | None = None):
    """The lab's design (its T, τ and gear ratio) on the plant A (counts/s per volt), B (s)."""
    return design_chain(A=A, B=B, T=lab.T_s, tau=lab.tau_s, gear_ratio=lab.gear_ratio, fit=fit)


def _design_on_fit(lab: Lab, fit: StepFit):
    return _design_with(lab, fit.A_counts_per_s_per_V, fit.B_s, fit)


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
        The first entry is :attr:`labkit.lab.Lab.design` itself.
    """
    first = "given" if lab.plant_given else lab.config.design.fit
    designs = {first: lab.design}
    for method, f in lab.fits.items():
        if method not in designs:
            designs[method] = _design_on_fit(lab, f)
    return MappingProxyType(designs)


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
    return type(lab).from_values(A=fit.A_counts_per_s_per_V, B=fit.B_s, sample_time=lab.T_s, tau=lab.tau_s,
                                 gear_ratio=lab.gear_ratio, arm_mm=part.arm_mm)


def rival_designs(lab: Lab) -> Mapping[str, Any]:
    """Other plausible designs of this lab, to set the verdict's tolerance against (chapter 6).

    The other readings of the step test the design plant comes from: the design's own step
    test (:func:`plant_choices`), or, for A and B given, the step test they match
    (:attr:`labkit.lab.Lab.plant_match`); with neither, the report's plant (A = 11667
    counts/s/V, B = 0.143 s: :data:`labkit.printed.INPUTS`) at this lab's sample time, τ and
    gear ratio, unless that is this design.

    Parameters
    ----------
    lab : Lab
        The lab whose design the rivals stand beside.

    Returns
    -------
    mapping of str to labkit.design.Design
        ``"graphical"``, ``"lsq"`` or ``"report"``: each with the lab's T, τ and gear ratio.
    """
    choices = dict(plant_choices(lab))
    first = next(iter(choices))
    rivals = {m: d for m, d in choices.items() if m != first}
    matched = lab.plant_match.matched if lab.plant_given else None
    if not rivals and matched is not None:
        step = read_step_test(matched.path)
        for m in FIT_METHODS:
            rivals[m] = _design_on_fit(lab, fit_step(step, method=m))
    report = report_rival(lab)
    if not rivals and report is not None:
        rivals["report"] = report
    return MappingProxyType(rivals)


def report_rival(lab: Lab):
    """The report's plant (:data:`labkit.printed.INPUTS`) at this lab's sample time, τ and gear ratio; None when
    that is this lab's plant (the rival would be the design itself).

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    labkit.design.Design or None
    """
    if (lab.A, lab.B) == (INPUTS["A"], INPUTS["B"]):
        return None
    return _design_with(lab, INPUTS["A"], INPUTS["B"])
