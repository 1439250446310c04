"""The loops: the rig's law, the root locus, what is typed into the rig, the drive (chapters 3-5)."""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from typing import Any

from labkit.display.equations import Equation, values
from labkit.display.numbers import FORMATS, Number, Text, number
from labkit.display.steps import step_label
from labkit.display.tables import Table, table

__all__ = [
    "law_table",
    "complex_text",
    "LocusValues",
    "locus_values",
    "LocusEquations",
    "locus_equations",
    "rig_error",
    "rig_inputs_table",
    "setpoint_source",
    "demand_table",
    "saturation_text",
]


def law_table(lab: Any) -> Table:
    """The difference equation's four coefficients, what each multiplies, and its value.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Table
    """
    v = values(lab)
    rows = [("a1", "m(k−1)", "", v.a1), ("a2", "m(k−2)", "", v.a2),
            ("c0", "e(k)", "V per rad/s", v.c0), ("c1", "e(k−1)", "V per rad/s", v.c1)]
    return table(("coefficient", "multiplies", "unit", "value"), rows)


def complex_text(z: complex, kind: str = "z") -> Text:
    """A point of the z-plane as text: ``0.90720 ± 0.08891j`` for a conjugate pair, ``-2.87305`` when real.

    Parameters
    ----------
    z : complex
        One of the pair (the sign of its imaginary part is not shown).
    kind : str
        The format of both parts (a key of :data:`FORMATS`).

    Returns
    -------
    Text
    """
    z = complex(z)
    fixed = replace(FORMATS[kind], small=0.0)  # both parts to the same decimals
    re_part, im_part = Number(z.real, fixed), Number(abs(z.imag), fixed)
    if float(im_part.bare) == 0.0:
        return Text(re_part.bare)
    return Text(f"{re_part.bare} ± {im_part.bare}j")


@dataclass(frozen=True)
class LocusValues:
    """The root locus's numbers in the book's formats (see :class:`labkit.locus.RootLocus`).

    Attributes
    ----------
    r : Number
        Radius of the circle about the zero.
    zr : Number
        The re-entry point −z1 − r.
    K_reentry : Number
        The gain at the re-entry point, 1/s.
    K_limit : Number
        The largest stable K, 1/s.
    margin : Number
        K_limit over the design's K: by how much K could grow before the loop is unstable.
    z_limit : Text
        Where the locus leaves the unit circle.
    doubled : Text
        The closed-loop poles if 2K were typed in place of K, said in words.
    slower : Number
        The closed position loop's time constant over the speed loop's τ.
    """

    r: Number
    zr: Number
    K_reentry: Number
    K_limit: Number
    margin: Number
    z_limit: Text
    doubled: Text
    slower: Number


def locus_values(lab: Any) -> LocusValues:
    """The numbers of a lab's root locus, as the book writes them.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    LocusValues
    """
    loc = lab.locus
    p1, p2 = loc.closed_loop_poles(2.0 * loc.K_break)
    if "±" in complex_text(p1):
        doubled = f"a complex pair, {complex_text(p1)}, whose response oscillates"
    else:
        doubled = f"two real poles, {number(p1.real, 'z').bare} and {number(p2.real, 'z').bare}"
    return LocusValues(r=number(loc.radius, "z"), zr=number(loc.z_reentry, "z"), K_reentry=number(loc.K_reentry, "gain"),
                       K_limit=number(loc.K_limit, "gain"), margin=number(loc.K_limit / loc.K_break, "ratio"),
                       z_limit=complex_text(loc.z_limit), doubled=Text(doubled),
                       slower=number(lab.outer.closed_loop_tau_s / lab.tau_s, "ratio"))


@dataclass(frozen=True)
class LocusEquations:
    """The root locus's equations with a lab's numbers.

    Attributes
    ----------
    r : Equation
        The circle's radius.
    zr : Equation
        The re-entry point.
    K_limit : Equation
        The stability limit, the smaller of the two bounds on K.
    """

    r: Equation
    zr: Equation
    K_limit: Equation


def locus_equations(lab: Any) -> LocusEquations:
    """A lab's root-locus equations (radius, re-entry point, stability limit) with its numbers.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    LocusEquations
    """
    loc, v, lv = lab.locus, values(lab), locus_values(lab)
    zp, z1, k = v.zp.latex, v.z1.latex, v.k.latex
    pair = number(-math.expm1(-lab.T_s / lab.tau_s) / (loc.k * -loc.zero), "gain")
    minus_one = number(2.0 * (1.0 + loc.poles[1]) / (loc.k * (1.0 + loc.zero)), "gain")
    return LocusEquations(
        r=Equation(f"r = \\sqrt{{(1 + z_1)(z_p + z_1)}} = \\sqrt{{(1 + {z1})({zp} + {z1})}} = {lv.r.latex}"),
        zr=Equation(f"z_r = -z_1 - r = -{z1} - {lv.r.latex} = {lv.zr.latex}"),
        K_limit=Equation(
            "K_{\\max} = \\min\\left(\\frac{1 - z_p}{k\\,z_1},\\; \\frac{2\\,(1 + z_p)}{k\\,(1 - z_1)}\\right)"
            f" = \\min\\left({pair.latex},\\; {minus_one.latex}\\right) = {lv.K_limit.latex}"),
    )


def rig_error(lab: Any) -> Equation:
    """The rig's speed error e(k) with the lab's 2K: what the program computes from its two counts.

    Parameters
    ----------
    lab : labkit.lab.Lab or labkit.design.Design

    Returns
    -------
    Equation
    """
    from labkit.units import COUNTS_PER_REV

    v = values(lab)
    return Equation(f"e(k) = \\frac{{2\\pi}}{{{COUNTS_PER_REV}}}\\,\\big({v.two_K.latex}\\cdot\\text{{position error}}(k)"
                    " - \\text{motor speed}(k)\\big)")


def rig_inputs_table(lab: Any) -> Table:
    """What is typed into the rig (``lab.rig_inputs``): each number, what it multiplies, its unit.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
    """
    typed = lab.rig_inputs
    rows = [("a1", "m(k−1)", "", number(typed.a1, "a1")), ("a2", "m(k−2)", "", number(typed.a2, "a2")),
            ("c0", "e(k)", "V per rad/s", number(typed.c0, "c0")), ("c1", "e(k−1)", "V per rad/s", number(typed.c1, "c1")),
            ("K", "the position error; the rig doubles it: 2K", "1/s", number(typed.K, "K"))]
    return table(("typed into the rig", "multiplies", "unit", "value"), rows)


def setpoint_source(lab: Any) -> Text:
    """Where the set points of the design's linear simulation come from, in words.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
        The lab's set-point profile (``[design] setpoint_file``), or the shipped one.
    """
    sp = lab.setpoints
    if sp.shipped:
        return Text(f"the set-point profile {sp.path.name} that comes with the workbook")
    return Text(f"this lab's set-point profile {sp.path.name}")


def _step_words(step: Any) -> str:
    return f"{step.setpoint_from_counts:.0f} to {step.setpoint_to_counts:.0f} counts"


def demand_table(demand: Any) -> Table:
    """Per set-point step: its size, the largest drive the linear model asks for, and the time beyond the limit.

    Parameters
    ----------
    demand : labkit.saturation.Demand

    Returns
    -------
    Table
    """
    rows = [(step_label(s), number(s.peak_pwm, "pwm"),
             number(s.peak_pwm / demand.limit_pwm, "ratio"), number(s.beyond_s, "time_beyond"))
            for s in demand.steps]
    return table(("step (counts)", "largest demand (PWM units)", "times the limit",
                  f"beyond ±{demand.limit_pwm} (ms)"), rows)


def saturation_text(demand: Any) -> Text:
    """What the linear drive does against the rig's limit, in one or two sentences chosen by the data.

    Parameters
    ----------
    demand : labkit.saturation.Demand

    Returns
    -------
    Text
    """
    big = demand.largest
    peak = number(big.peak_pwm, "pwm")
    over = demand.steps_beyond
    if not over:
        return Text(f"Its largest demand, {peak}, comes at the step from {_step_words(big)} and stays within the "
                    f"±{demand.limit_pwm} the rig can give: for these set points the rig never has to clip the drive.")
    ratio = number(big.peak_pwm / demand.limit_pwm, "ratio")
    n = len(demand.steps)
    which = ("every one of the" if len(over) == n else f"{len(over)} of the") + f" {n} set-point steps"
    return Text(f"At the step from {_step_words(big)} it asks for {peak}, {ratio} times the {demand.limit_pwm} the "
                f"rig can give, and {number(big.beyond_s, 'time_beyond')} of that move are beyond the limit. "
                f"The demand goes beyond the limit in {which}.")

