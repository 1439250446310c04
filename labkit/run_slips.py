"""The slips a recorded run shows: what was typed or done otherwise than the lab file says.

A run that was not made with its lab's design (:attr:`labkit.lab.Part.state` ``"not made"``)
often was made with the design and one slip. The slips known here, each detected from the
run's file and its identified law (:attr:`labkit.lab.Part.identification`) set against the
design's, by the verdict's own rule for a number that is off (:func:`labkit.verdict.judge_law`):
a slip explains a run when none of the law's numbers is off from the design with the slip,
while some are off from the design itself:

``two_K_for_K``
    2K typed where K belongs: the run's law is the design's with 2K doubled (the rig doubles
    the K it is given), and the design itself does not fit it.
``few_digits``
    The coefficients typed with fewer decimals than :data:`labkit.units.TYPED_COEFFICIENT_DECIMALS`:
    the run's law is the design's a1, a2, c0, c1 rounded to ``decimals`` (1 to 4; the most
    that fits), with its K as typed, and the design itself does not fit it.
``sample_time``
    The run was logged at another sample time than the design's (:attr:`labkit.lab.RunCheck.sample_time_ok`).
``other_arm``
    The run is a file the book knows was made on another arm than its Part's
    (:attr:`labkit.lab.RunCheck.arm_ok`: the virtual rig's shipped runs, the course's measured ones).
``setpoints``
    The run does not follow the lab's set-point profile (:attr:`labkit.lab.RunCheck.setpoints_ok`).
``known_run``
    The run is a file the book knows by its content (:attr:`labkit.lab.RunCheck.known_as`): the
    virtual rig's shipped run or the course's measured one, not a run of this lab's own.

A Part before its run has none.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import TYPE_CHECKING

from labkit.units import RIG_GAIN_FACTOR, TYPED_COEFFICIENT_DECIMALS, typed, typed_with

if TYPE_CHECKING:  # pragma: no cover
    from labkit.lab import Part

__all__ = ["SLIP_CODES", "Slip", "run_slips"]

#: The slips :func:`run_slips` knows, in the order it reports them.
SLIP_CODES = ("sample_time", "other_arm", "setpoints", "known_run", "two_K_for_K", "few_digits")


@dataclass(frozen=True)
class Slip:
    """One slip of a run.

    Attributes
    ----------
    code : str
        One of :data:`SLIP_CODES`.
    value : float, int, str or None
        The number that shows it: the run's sample time, s (``sample_time``); the arm the
        known file was made on, mm (``other_arm``); the decimals typed (``few_digits``); the
        known file's name (``known_run``); None for the others.
    """

    code: str
    value: float | int | str | None = None


def _fits(part: Part, controller) -> bool:
    """No number of the run's law is off from ``controller``'s, by the verdict's rule (:func:`labkit.verdict.judge_law`).

    The verdict's other condition, that the run tells every number well enough, is not asked
    again: the run already told that the design's numbers are off.
    """
    from labkit.verdict import judge_law

    verdict = judge_law(part.identification, controller, sample_time_s=part.lab.T_s,
                        run_T_s=float(part.run.sample_time_s))
    return verdict.same_T and verdict.identification is not None and not verdict.off


def run_slips(part: Part) -> tuple[Slip, ...]:
    """The slips a Part's recorded run shows (see the module docstring), in the order of :data:`SLIP_CODES`.

    Parameters
    ----------
    part : labkit.lab.Part

    Returns
    -------
    tuple of Slip
        Empty before the run is recorded, and for a run made with the design.
    """
    if not part.recorded:
        return ()
    rc = part.run_check
    found = []
    if rc.sample_time_ok is False:
        found.append(Slip("sample_time", rc.sample_time_s))
    if rc.arm_ok is False:
        found.append(Slip("other_arm", rc.made_on_arm_mm))
    if rc.setpoints_ok is False:
        found.append(Slip("setpoints"))
    known = getattr(rc, "known_as", None)
    if known is not None:
        found.append(Slip("known_run", known))
    if part.identification is None or rc.sample_time_ok is False or not part.verdict.off:
        return tuple(found)  # no law, another T, or nothing off from the design for a slip to explain
    design = part.lab.controller
    K_typed = typed(design.K, "K")
    if _fits(part, dataclasses.replace(design, two_K=2.0 * design.two_K)):
        found.append(Slip("two_K_for_K"))
    for decimals in range(TYPED_COEFFICIENT_DECIMALS - 1, 0, -1):
        rounded = {name: typed_with(getattr(design, name), decimals) for name in ("a1", "a2", "c0", "c1")}
        if rounded["c0"] == 0.0 and rounded["c1"] == 0.0:
            break
        if _fits(part, dataclasses.replace(design, **rounded, two_K=RIG_GAIN_FACTOR * K_typed)):
            found.append(Slip("few_digits", decimals))
            break
    return tuple(found)
