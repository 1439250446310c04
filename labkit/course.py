"""The course's conventions, each declared once: how it names its files, and when a given plant matches a step test.

File names
    The course names a step test ``ROT<arm>.M``, the arm's length in mm (``ROT445.M``: the 445 mm
    arm), and a student's runs ``A_<name>.M`` and ``B_<name>.M`` (the Part A and Part B runs).
    :data:`STEP_TEST_NAME` and :data:`RUN_NAME` are those patterns; a step test's name tells its
    arm whatever its extension (``ROT335.csv``, converted from ``ROT335.M``, is the 335 mm arm's).

The plant-match tolerances
    A given A and B match a step test when, for the reading of it (graphical or least squares)
    whose B is nearer, B is within :data:`MATCH_TOLERANCE_B` of the fit's and A within
    :data:`MATCH_TOLERANCE_A` (:class:`labkit.lab.PlantMatch`). Why these bands: B is what tells
    arms apart. On the course's step tests (and on the virtual rig's) B is about 80, 103 and 143 ms
    on the 225, 335 and 445 mm arms, so neighbouring arms differ by 30 to 40 % and a B half way
    between two of them is 13 to 17 % from each: a 10 % band never holds two of the course's arms.
    Readings of one file differ far less: the graphical and the least-squares B of one step test
    are at most 4 % apart, the least-squares standard error of B (Newey-West) is about 2 % of it,
    and the report's B of 143 ms, read off its plot, is 1 % from the measured ROT445.M's readings;
    so 10 % holds any honest reading of the arm's own test. A is set by the motor, not the arm (the
    course's three arms differ by under 1 %), so it cannot tell arms apart; its 5 % band only
    catches a unit slip or another motor.

This module imports nothing of labkit's: every layer may use it.
"""

from __future__ import annotations

import math
import re

__all__ = ["MATCH_TOLERANCE_A", "MATCH_TOLERANCE_B", "RUN_NAME", "STEP_TEST_NAME", "step_test_arm_mm",
           "step_test_name"]

#: The course's name of a step test: ``ROT`` and the arm's length in mm (``ROT445.M``; any extension).
STEP_TEST_NAME = re.compile(r"^ROT(\d+)\.", re.IGNORECASE)
#: The course's name of a Part's run: the Part's letter, an underscore and a name (``A_MORRIS.M``).
RUN_NAME = re.compile(r"^([AB])_(\w+)\.M$", re.IGNORECASE)

#: A given A within this fraction of a step test's fit matches it (A is the motor's: it hardly depends on the arm).
MATCH_TOLERANCE_A = 0.05
#: A given B within this fraction of a step test's fit matches it (B grows with the arm's inertia).
MATCH_TOLERANCE_B = 0.10


def step_test_arm_mm(name: str) -> float | None:
    """The arm a step test's file name tells (``ROT445.M``: 445.0 mm), None for a name that tells none.

    Parameters
    ----------
    name : str
        The file's name (not its path).

    Returns
    -------
    float or None
    """
    found = STEP_TEST_NAME.match(name)
    return float(found.group(1)) if found else None


def step_test_name(arm_mm: float | None) -> str | None:
    """The course's name of the step test of an arm (445 mm: ``"ROT445.M"``), None for no arm or a fractional one.

    Parameters
    ----------
    arm_mm : float or None
        The arm, mm.

    Returns
    -------
    str or None
    """
    if arm_mm is None or not math.isfinite(arm_mm) or arm_mm != round(arm_mm):
        return None
    return f"ROT{int(round(arm_mm))}.M"
