"""The published report: the audit's tables and numbers, a lab against the report (chapters 7-9)."""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import Any

from labkit.display.numbers import Format, Number, number
from labkit.display.tables import Note, Table, table
from labkit.keys import DESIGN_KEYS
from labkit.units import relative_difference

__all__ = [
    "printed_format",
    "audit_label",
    "audit_table",
    "lab_audit_table",
    "inputs_table",
    "CAUSE_WORDS",
    "routes_table",
    "AuditValues",
    "audit_values",
    "report_plant_note",
]


def printed_format(printed: Any, unit: str = "") -> Format:
    """The format that writes a number with the digits the report printed it with.

    The audit compares digit by digit, so its numbers are written to the printed digits:
    the same decimals, or, for magnitudes below 10⁻³, the same significant figures as a
    power of ten (the report's 0.00003728 is written 3.728 × 10⁻⁵).

    Parameters
    ----------
    printed : labkit.published.Printed
    unit : str
        Unit written after the number in text.

    Returns
    -------
    Format
    """
    if 0.0 < abs(printed.value) < 1e-3:
        return Format(sig=printed.significant, small=1e-3, small_sig=printed.significant, unit=unit)
    return Format(sig=None, decimals=printed.decimals, unit=unit)


#: How the audit names each number in its tables (Markdown, with math), and its unit.
_AUDIT_LABELS: Mapping[str, tuple[str, str]] = MappingProxyType({
    "A": ("$A$", "counts/s/V"), "B": ("$B$", "s"), "Kv": ("$K_v$", "rad/s/V"), "gpz": ("$g\\,T$", "rad/V"),
    "z1": ("$z_1$", ""), "a": ("$a$", ""), "g": ("$g$", "rad/s/V"), "s": ("$-1/\\tau$", "1/s"), "zp": ("$z_p$", ""),
    "b0": ("$b_0$", ""), "c0": ("$c_0$", "V per rad/s"), "c1": ("$c_1$", "V per rad/s"), "a1": ("$a_1$", ""),
    "a2": ("$a_2$", ""), "zp_eq18": ("$z_p$", ""), "k": ("$\\kappa$", "s"), "z1_eq19": ("$z_1$", ""), "K": ("$K$", "1/s"),
    "kK": ("$\\kappa K$", ""),
})


#: The book's format kind of each audited number (for a lab's own values).
_AUDIT_KINDS = MappingProxyType({
    "A": "A", "B": "B", "Kv": "Kv", "gpz": "gpz", "z1": "z1", "a": "a", "g": "g", "zp": "zp", "b0": "b0",
    "c0": "c0", "c1": "c1", "a1": "a1", "a2": "a2", "zp_eq18": "zp", "k": "k", "z1_eq19": "z1", "K": "K",
})


#: The audit tables' word for each cause of a difference (labkit.published.CAUSES says it in full; the chapter explains each).
CAUSE_WORDS: Mapping[str, str] = MappingProxyType({"slip": "slip", "kv": "$K_v$", "rounding": "rounding",
                                                   "click": "click", "typing": "typing"})


def audit_label(key: str) -> str:
    """How the audit's tables name a number: its symbol (Markdown math) and unit, ``$c_0$ (V per rad/s)``.

    Parameters
    ----------
    key : str
        A key of :data:`_AUDIT_LABELS`.

    Returns
    -------
    str
    """
    name, unit = _AUDIT_LABELS[key]
    return f"{name} ({unit})" if unit else name


def _lab_cell(key: str, x: float, printed: Any) -> Number:
    kind = _AUDIT_KINDS.get(key)
    return number(x, kind) if kind else Number(x, printed_format(printed))


def audit_table(audit: Any) -> Table:
    """The report's printed numbers beside the chain run on the report's inputs.

    Both are written to the printed digits, so that "agrees" can be read off digit by digit.

    Parameters
    ----------
    audit : labkit.published.Audit
        With its printed inputs (:attr:`labkit.published.Audit.inputs`).

    Returns
    -------
    Table
        Columns: quantity (with unit), where the report prints it, printed, chain, agrees?
        (yes, input, or "no:" and the cause's word, :data:`CAUSE_WORDS`).
    """
    rows = []
    inputs = [(p, p.value, "input") for p in audit.inputs]
    found = [(f.printed, f.chain, "yes" if f.agrees else f"no: {CAUSE_WORDS[f.cause]}") for f in audit.findings]
    for p, chain, word in inputs + found:
        fmt = printed_format(p)
        rows.append([audit_label(p.key), p.where.replace("section ", "§ "), Number(p.value, fmt), Number(chain, fmt),
                     word])
    return table(["quantity", "where", "printed", "chain", "agrees?"], rows)


def lab_audit_table(audit: Any, comparison: Any) -> Table | None:
    """A lab's own numbers beside the printed ones, when the lab is the report's design.

    Parameters
    ----------
    audit : labkit.published.Audit
    comparison : labkit.published.LabComparison

    Returns
    -------
    Table or None
        Columns: quantity, printed, this lab (in the book's formats), change (%, this lab
        against printed), for the inputs A and B and each printed design number (once: not
        the repeats of eqs. 18 and 19); None (nothing to show) when the lab is not the
        report's design. A lab's number that gives the printed digits has the change 0: the
        difference is under the printed resolution.
    """
    if not comparison.same:
        return None
    rows = []
    repeats = ("zp_eq18", "z1_eq19")  # the same numbers printed again: nothing more to compare
    for p in [*audit.inputs, *(f.printed for f in audit.findings if f.key not in repeats)]:
        ours = comparison.numbers[p.key]
        change = 0.0 if p.agrees(ours) else relative_difference(ours, p.value)
        rows.append([audit_label(p.key), Number(p.value, printed_format(p)), _lab_cell(p.key, ours, p),
                     number(change, "change", scale=100.0)])
    return table(["quantity", "printed", "this lab", "change (%)"], rows)


def inputs_table(comparison: Any) -> Table:
    """The design's four inputs (arm, T, τ, gear ratio), a lab's beside the report's.

    Parameters
    ----------
    comparison : labkit.published.LabComparison

    Returns
    -------
    Table
        Columns: input (with unit), this lab, report, same? (yes/no); a lab whose arm
        cannot be told shows a dash.
    """
    rows = []
    for d in comparison.inputs:
        key = _INPUT_KEYS[d.key]
        label, kind = key.label, key.format
        ours = None if d.lab is None else number(d.lab, kind)
        rows.append([label, ours, number(d.report, kind), "yes" if d.same else "no"])
    return table(["input", "this lab", "report", "same?"], rows)


#: The lab file's key of each input of :func:`inputs_table` (``"T"``, ``"tau"``, ``"gear"``, ``"arm"``: its
#: format kind), for its label and format (labkit.keys).
_INPUT_KEYS = MappingProxyType({k.format: k for k in DESIGN_KEYS if k.label})


def routes_table(audit: Any) -> Table:
    """The differing numbers worked out from the report's own printed numbers, as it must have.

    Parameters
    ----------
    audit : labkit.published.Audit

    Returns
    -------
    Table
        One row per finding with a route (:meth:`labkit.published.Audit.with_route`): printed,
        the route's value written to two more digits than printed (so that its rounding can
        be seen), the route rounded to the printed digits, and the cause's word
        (:data:`CAUSE_WORDS`).
    """
    rows = []
    for f in audit.with_route():
        fmt = printed_format(f.printed)
        more = replace(fmt, small_sig=fmt.small_sig + 2, sig=fmt.sig + 2) if fmt.sig else replace(
            fmt, decimals=fmt.decimals + 2)
        rows.append([audit_label(f.key), Number(f.printed.value, fmt), Number(f.route, more), Number(f.route, fmt),
                     CAUSE_WORDS[f.cause]])
    return table(["quantity", "printed", "worked out", "rounded", "cause"], rows)


@dataclass(frozen=True)
class AuditValues:
    """The audit's numbers for the prose of chapter 8, each a :class:`Number`.

    Attributes
    ----------
    A, A_plot, B, T, tau, gear, arm, arm_b : Number
        The report's inputs as printed (A of eq. 3 and of eq. 2), T and τ in ms.
    n_design, n_agree, n_differ, n_routes : Number
        Printed design numbers, how many the chain reproduces to every digit or not, and how
        many of those that differ a route from the printed numbers gives back.
    largest_difference : Number
        The largest relative difference of a differing number, %.
    coefficient_change : Number
        The largest relative difference of a1, a2, c0, c1 from the chain, %.
    tolerance : Number
        How far a run's controller may be from a design's and still count as made with it
        (:data:`labkit.verdict.TOLERANCE`), %.
    Kv, Kv_chain, Kv_change : Number
        Eq. 4's Kv, A·2π/8192 with eq. 3's A, and how far apart (%, a magnitude).
    A_low, A_high : Number
        The range of A that gives the printed Kv.
    zp, zp_eq18, b0 : Number
        As printed.
    k, k_chain, k_route, k_without_2 : Number
        The printed k, the chain's, 2·b0·T/gear with the printed b0 (unrounded), and b0·T/gear.
    K, K_break, K_change, z_break : Number
        The printed K, the closed-form breakaway gain, how far apart (%), the breakaway point.
    pole_high, pole_low, pole_gap : Number
        The closed-loop poles at the printed K, and their distance.
    two_K, double_re, double_im, overshoot, double_damping : Number
        2K, the closed-loop poles re ± j·im when 2K is typed as K, the overshoot then (%) and
        the poles' damping ratio ζ.
    B_low, B_high, c0_low, c0_high, c0_spread, K_spread : Number
        The B range the printed B stands for, c0 at its ends, and the half-spreads of c0 and K (%).
    drive_volts, A_volts, A_volts_change, c0_volts_change : Number
        The +127 drive in volts, the A it gives, and the changes of A and c0 (%).
    b_a, b_z1, b_B_pole, b_z1_pole, b_pole_zero, b_B_zero : Number
        The Part B pole and zero as printed, the B the pole means and the zero that goes
        with it, the pole that goes with the printed zero and its B.
    """

    A: Number
    A_plot: Number
    B: Number
    T: Number
    tau: Number
    gear: Number
    arm: Number
    arm_b: Number
    n_design: Number
    n_agree: Number
    n_differ: Number
    n_routes: Number
    largest_difference: Number
    coefficient_change: Number
    tolerance: Number
    Kv: Number
    Kv_chain: Number
    Kv_change: Number
    A_low: Number
    A_high: Number
    zp: Number
    zp_eq18: Number
    b0: Number
    k: Number
    k_chain: Number
    k_route: Number
    k_without_2: Number
    K: Number
    K_break: Number
    K_change: Number
    z_break: Number
    pole_high: Number
    pole_low: Number
    pole_gap: Number
    two_K: Number
    double_re: Number
    double_im: Number
    overshoot: Number
    double_damping: Number
    B_low: Number
    B_high: Number
    c0_low: Number
    c0_high: Number
    c0_spread: Number
    K_spread: Number
    drive_volts: Number
    A_volts: Number
    A_volts_change: Number
    c0_volts_change: Number
    b_a: Number
    b_z1: Number
    b_B_pole: Number
    b_z1_pole: Number
    b_pole_zero: Number
    b_B_zero: Number


def audit_values(audit: Any, slips: Any, printed_numbers: Mapping[str, Any], tolerance: float) -> AuditValues:
    """The numbers chapter 8's prose quotes, in the book's formats (printed ones to their digits).

    Parameters
    ----------
    audit : labkit.published.Audit
    slips : labkit.published.Slips
    printed_numbers : mapping of str to labkit.published.Printed
        The report's numbers as printed (:data:`labkit.published.PRINTED`).
    tolerance : float
        How far a run's controller may be from a design's and still count as made with it,
        fraction (:data:`labkit.verdict.TOLERANCE`).

    Returns
    -------
    AuditValues
    """

    def printed(key: str, unit: str = "") -> Number:
        return Number(printed_numbers[key].value, printed_format(printed_numbers[key], unit))

    def pct(x: float) -> Number:
        return number(x, "percent", scale=100.0)

    def change(x: float) -> Number:
        return number(x, "change", scale=100.0)

    count = Format(sig=None, decimals=0)
    s = slips
    kv, k = audit["Kv"], audit["k"]
    high, low = sorted((p.real for p in s.printed_K_poles), reverse=True)
    return AuditValues(
        A=printed("A", "counts/s/V"), A_plot=printed("A_plot", "counts/s/V"), B=printed("B", "s"),
        T=number(printed_numbers["T"].value, "T"), tau=number(printed_numbers["tau"].value, "tau"),
        gear=number(printed_numbers["gear"].value, "gear"), arm=number(printed_numbers["arm"].value, "arm"),
        arm_b=number(printed_numbers["arm_b"].value, "arm"),
        n_design=Number(len(audit.findings), count), n_agree=Number(len(audit.agreeing), count),
        n_differ=Number(len(audit.differing), count), n_routes=Number(len(audit.with_route()), count),
        largest_difference=pct(audit.largest_relative_difference),
        coefficient_change=pct(s.largest_coefficient_change), tolerance=pct(tolerance),
        Kv=printed("Kv", "rad/s/V"), Kv_chain=Number(kv.chain, printed_format(kv.printed, "rad/s/V")),
        Kv_change=pct(abs(kv.relative_difference)),
        A_low=number(s.A_for_printed_Kv[0], "A", sig=7), A_high=number(s.A_for_printed_Kv[1], "A", sig=7),
        zp=printed("zp"), zp_eq18=printed("zp_eq18"), b0=printed("b0"),
        k=printed("k", "s"), k_chain=Number(k.chain, printed_format(k.printed, "s")),
        k_route=number(k.route, "k", small_sig=5, unit="s"), k_without_2=number(s.k_without_2, "k", unit="s"),
        K=printed("K", "1/s"), K_break=number(s.K_break, "K", unit="1/s"), K_change=pct(abs(s.K_change)),
        z_break=number(s.z_break, "zb"),
        pole_high=number(high, "zb"), pole_low=number(low, "zb"), pole_gap=number(s.printed_K_pole_gap, sig=2),
        two_K=number(2.0 * s.K_break, "K"), double_re=number(s.double_K_poles[0].real, "zb"),
        double_im=number(abs(s.double_K_poles[0].imag), "zb"), overshoot=pct(s.double_K_overshoot),
        double_damping=number(s.double_K_damping, "ratio"),
        B_low=number(s.B_range_s[0], "B"), B_high=number(s.B_range_s[1], "B"),
        c0_low=number(s.c0_for_B_range[0], "c0"), c0_high=number(s.c0_for_B_range[1], "c0"),
        c0_spread=pct(s.c0_half_spread), K_spread=pct(s.K_half_spread),
        drive_volts=number(s.drive_volts, "volts", sig=4), A_volts=number(s.A_at_drive_volts, "A"),
        A_volts_change=change(s.A_volts_change), c0_volts_change=change(s.c0_volts_change),
        b_a=printed("b_a"), b_z1=printed("b_z1"), b_B_pole=number(s.b_B_from_pole_s, "time_ms"),
        b_z1_pole=number(s.b_z1_for_pole, "z1"), b_pole_zero=number(s.b_pole_for_z1, "a"),
        b_B_zero=number(s.b_B_from_zero_s, "time_ms"),
    )


def report_plant_note(part: Any, printed_numbers: Mapping[str, Any], consistency: Any) -> Note | None:
    """The note on the report's printed Part B plant, when the Part is on the report's Part B arm (else None).

    The report prints g(z + z1)/(z(z − a)) for the 335 mm arm at T = 8 ms; a zero-order
    hold ties the zero to the pole, and the printed zero is not the one its pole implies.

    Parameters
    ----------
    part : labkit.lab.Part
    printed_numbers : mapping of str to labkit.published.Printed
        The report's numbers as printed (:data:`labkit.published.PRINTED`).
    consistency : labkit.plant.ZohConsistency
        The printed Part B plant against the zero-order hold (:func:`labkit.published.part_b_plant`).

    Returns
    -------
    Note or None
    """
    arm = printed_numbers["arm_b"]
    g, z1, a = (printed_numbers[key].text for key in ("b_g", "b_z1", "b_a"))
    if part.arm_mm != arm.value:
        return None
    c = consistency
    printed = f"G_{{v,B}}(z) = \\dfrac{{{g}\\,(z + {z1})}}{{z\\,(z - {a})}}"
    # inline math: display math in a cell's output would be numbered in JupyterLab but not in the book
    body = (f"For the {number(arm.value, 'arm')} arm at $T$ = {number(c.T_s, 'T')} the report prints "
            f"${printed}$. "
            "A zero-order hold does not give this pair. Its pole and its zero both follow from $T/B$: a pole at "
            f"{a} means $B$ = {number(c.B_s, 'B')}, and a ZOH plant with that $B$ has its zero at "
            f"$-{number(c.z1_zoh, 'z1').latex}$, not at $-{z1}$.")
    if part.own_step:
        body += (f" The fit of this lab's step test of the arm gives $B$ = {number(part.fit.B_s, 'B')}; the plant "
                 "above is computed from it, so its zero and its pole belong together.")
    return Note("The report's Part B plant", body)

