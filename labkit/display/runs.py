"""A Part's run as the chapters show it (6-7): its plant and controller, the tables of its checks and comparisons.

Only formats: the facts are computed in the domain modules (:mod:`labkit.verdict`,
:mod:`labkit.identify`, :mod:`labkit.compare`, :mod:`labkit.sim`) and the sentences are the
chapters' own. Each table takes its column titles from the chapter.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import replace
from types import MappingProxyType
from typing import Any

import math

from labkit.display.equations import Equation, tf_latex
from labkit.display.numbers import FORMATS, POLE, Format, Text, and_list, format_text, number, twice, with_error
from labkit.display.steps import step_label, time_cell
from labkit.display.tables import Table, table
from labkit.keys import DESIGN_KEYS, LabKey

__all__ = [
    "arm_plant",
    "arm_table",
    "clip_table",
    "controller_equation",
    "design_table",
    "design_values",
    "law_table",
    "with_error",
    "pole_table",
    "pole_text",
    "run_check_table",
]


def arm_plant(part: Any, design: bool = False) -> Equation:
    """A Part's velocity plant at the run's sample time: its arm's (``G_{v,B}``) or the design's (``G_v``).

    Parameters
    ----------
    part : labkit.lab.Part
    design : bool
        The design plant instead of the arm's own.

    Returns
    -------
    Equation
    """
    plant = part.design_plant if design else part.plant
    lhs = "G_v(z)" if design else f"G_{{v,{part.name}}}(z)"
    return Equation(tf_latex(plant.Gv_z, lhs=lhs, form="zpk", gain=FORMATS["g"]))


def controller_equation(controller: Any, T_s: float) -> Equation:
    """The controller a Part's simulations run, factored: ``G_c(z) = c0 z (z − zc)/((z − 1)(z + a2))``.

    Parameters
    ----------
    controller : labkit.law.RigController
    T_s : float
        Its sample time, s.

    Returns
    -------
    Equation
    """
    import control

    c = controller
    tf = control.tf([c.c0, c.c1, 0.0], [1.0, -c.a1, -c.a2], T_s)
    return Equation(tf_latex(tf, lhs="G_c(z)", form="zpk", gain=FORMATS["c0"]))


def run_check_table(part: Any, header: Sequence[str] = ("", "lab", "run file", "agree")) -> Table:
    """A Part's run file set against what the lab says of it (:attr:`labkit.lab.Part.run_check`).

    Parameters
    ----------
    part : labkit.lab.Part
    header : sequence of str
        Four column titles.

    Returns
    -------
    Table
        Rows: sample time, set points, arm; the lab's, the run file's (– until it is recorded,
        and for an arm the file cannot tell), and whether they agree (yes, no, –).
    """
    c, lab = part.run_check, part.lab
    want = (str(number(lab.T_s, "T")), lab.setpoints.path.name, str(number(part.arm_mm, "arm")))
    if not c.recorded:
        got, agree = (None,) * 3, (None,) * 3
    else:
        if c.setpoints_ok:
            sp = "same"
        elif c.setpoint_difference_s is not None:
            sp = f"differ at {number(c.setpoint_difference_s, 'duration')}"
        else:
            sp = f"{c.n_samples} samples"
        got = (str(number(c.sample_time_s, "T")), sp,
               None if c.made_on_arm_mm is None else str(number(c.made_on_arm_mm, "arm")))
        agree = tuple({True: "yes", False: "no", None: None}[ok] for ok in (c.sample_time_ok, c.setpoints_ok, c.arm_ok))
    rows = [(what, w, g, a) for what, w, g, a in zip(("sample time", "set points", "arm"), want, got, agree)]
    return table(header, rows)


def law_table(differences: Sequence[Any], header: Sequence[str]) -> Table:
    """The law identified from a run against the design's, number by number (:func:`labkit.identify.law_difference`).

    Parameters
    ----------
    differences : sequence of labkit.identify.CoefficientDifference
    header : sequence of str
        Five column titles: the number, the design's, the run's (± its standard error), the
        difference (± its standard error), and whether it is off.

    Returns
    -------
    Table
        One row per number (a2, c0, c1, 2K), written with the design's formats.
    """
    kinds = {"a2": ("a2", "a_2"), "c0": ("c0", "c_0"), "c1": ("c1", "c_1"), "two_K": ("K", "2K")}
    rows = []
    for d in differences:
        kind, name = kinds[d.name]
        # the book's 2K is twice the K it writes (display.twice), as the rig forms it from the typed K
        design = twice(number(d.design / 2.0, kind)) if d.name == "two_K" else number(d.design, kind)
        rows.append((f"${name}$", design, f"{number(d.identified, kind).bare} ± {_se(d.stderr, kind)}",
                     f"{number(100 * d.rel_diff, 'change').bare} ± {number(100 * d.rel_stderr, 'percent').bare}",
                     "yes" if d.off else "no"))
    return table(header, rows)


#: The numbers of a design (:data:`labkit.ran_design.DESIGN_NUMBERS`): the lab file's keys (:mod:`labkit.keys`:
#: symbol, format and label) and the position gain K, which is no key of the lab file.
_DESIGN_NUMBERS = MappingProxyType({**{k.key: k for k in DESIGN_KEYS if k.symbol},
                                    "K": LabKey("K", "K", "number", "1/s", format="K", label="$K$ (1/s)", symbol="K")})


def design_table(differences: Sequence[Any], header: Sequence[str]) -> Table:
    """The design a run's law is (:func:`labkit.ran_design.design_differences`) against the lab file's.

    Parameters
    ----------
    differences : sequence of labkit.ran_design.DesignDifference
    header : sequence of str
        Five column titles: the number, the lab file's, the run's (± its standard error), the
        difference (± its standard error), and whether it differs.

    Returns
    -------
    Table
        One row per number (A, B, τ, T, K), its unit in its first cell.
    """
    rows = []
    for d in differences:
        kind = _DESIGN_NUMBERS[d.key].format
        exact = not d.stderr > 0.0
        change = number(100 * d.rel_diff, "change")
        rows.append((_DESIGN_NUMBERS[d.key].label, number(d.lab, kind), with_error(d.ran, d.stderr, kind, unit=False),
                     change.bare if exact else f"{change.bare} ± {number(100 * d.rel_stderr, 'percent').bare}",
                     "yes" if d.differs else "no"))
    return table(header, rows)


def design_values(differences: Sequence[Any], side: str = "ran", errors: bool = False) -> Text:
    """The numbers of a design that differ from the lab file's, as a sentence names them: ``B = 0.1097 s``.

    Parameters
    ----------
    differences : sequence of labkit.ran_design.DesignDifference
        Those that differ are named (all of them when none does).
    side : {"ran", "lab"}
        The run's design (to its standard error), or the lab file's (the book's format).
    errors : bool
        Write the run's numbers with their standard errors (``B = 0.1108 ± 0.0004 s``).

    Returns
    -------
    Text
        ``B = 0.1097 s and τ = 46.5 ms``; the lab file's side without the symbols when it
        names one number (``0.1039 s``: "not the lab file's 0.1039 s"); empty for no differences.
    """
    named = [d for d in differences if d.differs] or list(differences)
    if not named:
        return Text("")
    parts = []
    for d in named:
        symbol, kind = _DESIGN_NUMBERS[d.key].symbol, _DESIGN_NUMBERS[d.key].format
        value = with_error(d.ran, d.stderr, kind, error=errors) if side == "ran" else number(d.lab, kind)
        parts.append(str(value) if side == "lab" and len(named) == 1 else f"{symbol} = {value}")
    return Text(and_list(parts))


def _se(x: float, kind: str) -> str:
    """A standard error with the decimals of its quantity's format (two significant figures for the rest)."""
    f = FORMATS[kind]
    return format_text(x, replace(f, small=0.0) if f.decimals is not None else Format(sig=2), unit=False)


def pole_text(mode: Any, f: Format = POLE) -> str:
    """A pole as the pole table writes it: ``0.95116 ± 0.01792j``, ``0.90929 (twice)``, ``−0.00213``.

    Parameters
    ----------
    mode : labkit.sim.Mode

    Returns
    -------
    str
    """
    p = mode.pole
    if p.imag > 0:
        return f"{format_text(p.real, f)} ± {format_text(p.imag, f)}j"
    text = "0" if abs(p) <= 1e-9 else format_text(p.real, f)
    return f"{text} (twice)" if mode.multiplicity == 2 else text


def pole_table(loops: Mapping[str, Any], header: Sequence[str], roles: Mapping[str, str]) -> Table:
    """The poles of linear position loops, one row per pole (a pair once), with the role each plays.

    Parameters
    ----------
    loops : mapping of str to labkit.sim.LoopPoles
        The loops by the name their rows take (``"design plant"``, ``"Part B's arm"``).
    header : sequence of str
        Six column titles: loop, pole, time constant (ms), damping ratio, the zero of its
        dipole, role.
    roles : mapping of str to str
        The word for each role of :class:`labkit.sim.Mode` (``"dominant"``, ``"dipole"``,
        ``"fast"``, ``"other"``).

    Returns
    -------
    Table
        The damping ratio only for complex pairs, the zero only for dipoles (– else).
    """
    rows = []
    for name, lp in loops.items():
        for m in lp.modes:
            zeta = number(m.damping_ratio, "ratio") if m.pair else None
            zero = format_text(m.zero.real, POLE) if m.role == "dipole" else None
            rows.append((name, pole_text(m), number(m.time_constant_s, "cl_tau"), zeta, zero, roles[m.role]))
    return table(header, rows)


def _vs(comparison: Any, i: int, words: Mapping[str, str]) -> str:
    """How ``b`` does against ``a`` on paired step i, for rise and settling (``faster, tied``)."""
    out = []
    for mc in (comparison.rise, comparison.settling):
        group = next((g for g in ("slower", "faster", "tied") if i in getattr(mc, g)), None)
        out.append(words[group] if group else "–")
    return ", ".join(out)


def arm_table(comparison: Any, header: Sequence[str], words: Mapping[str, str],
              limits: tuple[Sequence[float], Sequence[float]] | None = None) -> Table:
    """Step by step, two signals' rise and settling times and how the second does against the first.

    Parameters
    ----------
    comparison : labkit.compare.StepComparison
        Signal ``b`` against ``a``.
    header : sequence of str
        The column titles: step, (time at the drive limit of a, of b,) rise and settling of a,
        of b, and how b does.
    words : mapping of str to str
        The word for each group (``"slower"``, ``"faster"``, ``"tied"``).
    limits : (sequence of float, sequence of float), optional
        Time each signal's drive sits at its limit, s, by step (indexed as the signals' own
        step lists: :attr:`labkit.lab.Part.limit_s`), in the order of ``comparison.pairs``.

    Returns
    -------
    Table
        Times in ms ("rise / settling").
    """
    rows = []
    for i, (ma, mb) in enumerate(comparison.pairs):
        cells: list[Any] = [step_label(ma)]
        if limits is not None:
            cells += [time_cell(limits[0][i]), time_cell(limits[1][i])]
        cells += [_times(ma), _times(mb), _vs(comparison, i, words)]
        rows.append(cells)
    return table(header, rows)


def _times(m: Any) -> str:
    return " / ".join("–" if x is None else time_cell(x).bare for x in (m.rise_time_s, m.settling_time_s))


def clip_table(comparisons: Sequence[Any], header: Sequence[str], words: Mapping[str, str]) -> Table:
    """The virtual rig on two arms with and without its clip: rise / settling times and how the second arm does.

    Parameters
    ----------
    comparisons : sequence of labkit.compare.StepComparison
        One per set of switches (with the clip, without it): the second arm against the first.
    header : sequence of str
        Column titles: step, then for each comparison the first arm, the second arm, how it does.
    words : mapping of str to str
        The word for each group (``"slower"``, ``"faster"``, ``"tied"``).

    Returns
    -------
    Table
    """
    rows = []
    for i, (ma, _) in enumerate(comparisons[0].pairs):
        cells: list[Any] = [step_label(ma)]
        for c in comparisons:
            a, b = c.pairs[i]
            cells += [_times(a), _times(b), _vs(c, i, words)]
        rows.append(cells)
    return table(header, rows)

