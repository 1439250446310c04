"""The loops' numbers, equations and tables: the root locus, what is typed into the rig, the drive (chapters 3-5).

Formatting only: the chapters word what they show, from the facts of :mod:`labkit.design`,
:mod:`labkit.locus` and :mod:`labkit.saturation`.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, replace
from typing import Any

from labkit.display.equations import Equation, values
from labkit.display.numbers import FORMATS, Number, Text, number
from labkit.display.steps import step_label
from labkit.display.tables import Table, table

__all__ = [
    "complex_text",
    "LocusValues",
    "locus_values",
    "LocusEquations",
    "locus_equations",
    "rig_error",
    "rig_inputs_table",
    "demand_table",
]


def complex_text(z: complex, kind: str = "z") -> Text:
    """A point of the z-plane as text: ``0.90720 ± 0.08891j`` for a conjugate pair, ``−2.87305`` when real.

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
    R : Number
        Radius of the circle about the zero.
    zr : Number
        The re-entry point −z1 − R.
    K_reentry : Number
        The gain at the re-entry point, 1/s.
    K_pair, K_real : Number
        The gains at which the complex pair reaches the unit circle and a real pole reaches −1, 1/s.
    K_limit : Number
        The largest stable K of the linear loop, the smaller of the two, 1/s.
    margin : Number
        K_limit over the design's K.
    z_limit : Text
        Where the locus leaves the unit circle.
    slower : Number
        The closed position loop's time constant over the speed loop's τ.
    """

    R: Number
    zr: Number
    K_reentry: Number
    K_pair: Number
    K_real: Number
    K_limit: Number
    margin: Number
    z_limit: Text
    slower: Number


def locus_values(locus: Any, tau_s: float) -> LocusValues:
    """The numbers of a root locus, as the book writes them.

    Parameters
    ----------
    locus : labkit.locus.RootLocus
    tau_s : float
        The speed loop's τ, s (to read the closed loop's time constant against it).

    Returns
    -------
    LocusValues
    """
    return LocusValues(R=number(locus.radius, "z"), zr=number(locus.z_reentry, "z"),
                       K_reentry=number(locus.K_reentry, "gain"), K_pair=number(locus.K_pair_limit, "gain"),
                       K_real=number(locus.K_real_limit, "gain"), K_limit=number(locus.K_limit, "gain"),
                       margin=number(locus.K_limit / locus.K_break, "ratio"), z_limit=complex_text(locus.z_limit),
                       slower=number(locus.closed_loop_tau_s / tau_s, "ratio"))


@dataclass(frozen=True)
class LocusEquations:
    """The root locus's equations with its numbers.

    Attributes
    ----------
    R : Equation
        The circle's radius.
    zr : Equation
        The re-entry point.
    K_limit : Equation
        The stability limit, the smaller of the two bounds on K.
    """

    R: Equation
    zr: Equation
    K_limit: Equation


def locus_equations(locus: Any, tau_s: float) -> LocusEquations:
    """A root locus's equations (radius, re-entry point, stability limit) with its numbers.

    Parameters
    ----------
    locus : labkit.locus.RootLocus
    tau_s : float
        The speed loop's τ, s.

    Returns
    -------
    LocusEquations
    """
    lv = locus_values(locus, tau_s)
    z1, zp = number(-locus.zero, "z1").latex, number(locus.poles[1], "zp").latex
    return LocusEquations(
        R=Equation(f"R = \\sqrt{{(1 + z_1)(z_p + z_1)}} = \\sqrt{{(1 + {z1})({zp} + {z1})}} = {lv.R.latex}"),
        zr=Equation(f"z_r = -z_1 - R = -{z1} - {lv.R.latex} = {lv.zr.latex}"),
        K_limit=Equation(
            "K_{\\max} = \\min\\left(\\frac{1 - z_p}{\\kappa\\,z_1},\\; \\frac{2\\,(1 + z_p)}{\\kappa\\,(1 - z_1)}\\right)"
            f" = \\min\\left({lv.K_pair.latex},\\; {lv.K_real.latex}\\right) = {lv.K_limit.latex}"),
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


def rig_inputs_table(lab: Any, header: Sequence[str] = ("number", "multiplies", "unit", "value")) -> Table:
    """What is typed into the rig (``lab.rig_inputs``): each number, what it multiplies, its unit, its value.

    Parameters
    ----------
    lab : labkit.lab.Lab
    header : sequence of str
        The four column titles.

    Returns
    -------
    Table
        Five rows, a1, a2, c0, c1 (with the 5 decimals they are typed with) and K (2 decimals):
        K, not 2K, since the rig doubles it.
    """
    typed = lab.rig_inputs
    rows = [("$a_1$", "$m(k-1)$", "", number(typed.a1, "a1")), ("$a_2$", "$m(k-2)$", "", number(typed.a2, "a2")),
            ("$c_0$", "$e(k)$", "V per rad/s", number(typed.c0, "c0")),
            ("$c_1$", "$e(k-1)$", "V per rad/s", number(typed.c1, "c1")),
            ("$K$", "$\\varepsilon(k)$, as $2K$", "1/s", number(typed.K, "K"))]
    return table(header, rows)


def demand_table(demand: Any, header: Sequence[str] | None = None) -> Table:
    """Per set-point step: its size, the largest drive the linear model asks for, and the time beyond the limit.

    Parameters
    ----------
    demand : labkit.saturation.Demand
    header : sequence of str, optional
        The four column titles.

    Returns
    -------
    Table
    """
    rows = [(step_label(s), number(s.peak_pwm, "pwm"),
             number(s.peak_pwm / demand.limit_pwm, "ratio"), number(s.beyond_s, "time_beyond"))
            for s in demand.steps]
    header = header or ("step (counts)", "peak (PWM)", "× limit", f"beyond ±{demand.limit_pwm} (ms)")
    return table(header, rows)
