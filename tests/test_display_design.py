"""labkit.display for chapters 0-5: one format and one minus sign per number, equations from the
design's own numbers, tables that carry the facts of labkit.fit, labkit.design and labkit.locus.

What is tested here is what the formatters stand for (a number written back gives the value, a
table's cells are the facts they show), not the chapters' wording, which lives in the notebooks.
"""

from __future__ import annotations

import math
import re
from decimal import Decimal

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit import display
from labkit.display.equations import tf_latex
from labkit.display.numbers import change, FORMATS, twice
from labkit.config import DEFAULT_LAB
from labkit.design import design_chain
from labkit.display.numbers import MINUS
from labkit.fit import fit_curve, fit_difference, lsq_differences
from labkit.lab import Lab, plant_choices
from labkit.saturation import drive_demand
from labkit.sim import simulate_linear

DATA = DEFAULT_LAB.parent
SUPERSCRIPTS = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹" + MINUS, "-0123456789-")


def _float(text: str) -> float:
    """A number as the book writes it, read back (the minus sign, × 10 and superscripts)."""
    return float(text.translate(SUPERSCRIPTS).replace(" × 10", "e").split(" ")[0])


@pytest.fixture(scope="module")
def report():
    """The report's design, whose printed numbers are the references here."""
    return design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)


@pytest.fixture(scope="module")
def shipped(shipped_lab):
    return shipped_lab


def _sections(run_a: str = "A_VIRTUAL.M", step_b: str = "ROT335.M", **design) -> dict:
    """A lab's sections: ``design`` with the report's T, tau and N; the shipped runs."""
    return {"design": {**design, "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
            "part_a": {"run_file": DATA / run_a, "arm_mm": 445},
            "part_b": {"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / step_b, "arm_mm": 335}}


# ---------------------------------------------------------------- numbers
@pytest.mark.parametrize(
    ("x", "kind", "text"),
    [
        (0.82273, "zp", "0.82273"),          # poles and rig coefficients: 5 decimals, as the report
        (0.08781, "a2", "0.08781"),
        (-0.34429, "c1", "−0.34429"),        # the minus sign, not a hyphen
        (111.3989, "K", "111.40 1/s"),            # as typed into the rig: 2 decimals
        (95.87654, "K", "95.88 1/s"),
        (2.1537e-5, "K", "2.154 × 10⁻⁵ 1/s"),    # too small to type (the design warns)
        (3.72747e-5, "k", "3.727 × 10⁻⁵ s"),    # small magnitudes as powers of ten
        (0.008, "T", "8 ms"),                 # the lab's inputs, trimmed, in ms
        (0.0005, "T", "0.5 ms"),
        (0.041, "tau", "41 ms"),
        (38.4, "gear", "38.4"),
        (11666.67, "A", "11667 counts/s/V"),
        (277.3, "counts", "277 counts"),      # never rounds digits before the point away
        (4.04, "counts", "4.0 counts"),
        (-1e-13, "tiny", "−1 × 10⁻¹³"),
        (4862.4, "gain", "4862.4 1/s"),
        (201580.0, "gain", "2.016 × 10⁵ 1/s"),   # not "201580": no more digits than the format has figures
        (3846446.0, "gain", "3.846 × 10⁶ 1/s"),
        (1e300, "A", "1.000 × 10³⁰⁰ counts/s/V"),  # an absurd input, not a line of 301 digits
    ],
)
def test_each_kind_has_its_format(x, kind, text):
    assert str(display.number(x, kind)) == text


@pytest.mark.parametrize("kind", sorted(FORMATS))
@pytest.mark.parametrize("x", [-0.34429, -1.5e-7, -2.0e8, -12.0])
def test_one_minus_sign_in_text_and_a_hyphen_in_latex(kind, x):
    n = display.number(x, kind)
    assert "-" not in n.bare and "-" not in str(n), n.bare
    assert n.bare.startswith(MINUS) or n.bare.translate(SUPERSCRIPTS).replace("-", "").strip("0. ") == "" or \
        float(n.bare) == 0.0
    assert MINUS not in n.latex
    assert float(n.bare) == pytest.approx(_float(n.bare))  # a Text written number reads back


@pytest.mark.parametrize("x", [-0.0, -1e-9, -0.0004])
@pytest.mark.parametrize("kind", ["percent", "change", "counts", "pwm", "volts"])
def test_no_negative_zero(x, kind):
    text = display.number(x, kind).bare
    if "×" not in text and _float(text) == 0.0:
        assert not text.startswith((MINUS, "-")), text


@settings(deadline=None, max_examples=200)
@given(st.floats(min_value=1e-12, max_value=1e12, allow_nan=False), st.sampled_from([1, 2, 3, 4, 5, 6]),
       st.booleans())
def test_significant_figures_round_to_the_value(x, sig, negative):
    x = -x if negative else x
    n = display.number(x, sig=sig, small_sig=sig)
    assert _float(n.bare) == pytest.approx(x, rel=0.51 * 10.0 ** (1 - sig) * 1.0001)
    assert n.bare.startswith(MINUS) == negative


@settings(deadline=None, max_examples=200)
@given(st.floats(min_value=1e-6, max_value=1e6), st.floats(min_value=-0.2, max_value=0.2),
       st.sampled_from(["A", "B", "c0", "K", "z1", "a2"]))
def test_a_change_is_zero_exactly_when_both_values_are_written_alike(old, rel, kind):
    new = old * (1.0 + rel)
    c = change(new, old, "rel_change", of=kind)
    alike = display.number(new, kind).bare == display.number(old, kind).bare
    if alike:
        assert c.value == 0.0 and c.bare == "0"
    else:
        assert c.value == pytest.approx(100.0 * (new / old - 1.0))
    assert change(old, old, "rel_change").bare == "0"  # two identical inputs: 0, not −1.6 × 10⁻⁵


def test_same_says_equal_or_names_both_values():
    assert display.same("c0", 0.372512, 0.372512 * (1 + 1e-12), "lab.inner.c0", "c0") == "c0 = 0.37251 = lab.inner.c0"
    assert display.same("c0", 0.3696, 0.372512, "lab.inner.c0", "c0") == "c0 = 0.36960 ≠ lab.inner.c0 = 0.37251"
    assert display.same("c1", -0.35263, -0.35263, "lab.inner.c1", "c1") == "c1 = −0.35263 = lab.inner.c1"
    assert "≠" in display.same("zb", 0.9, 0.9 + 1e-7, "z", "zb")  # the tolerance is relative, 1e-9 by default
    assert "≠" not in display.same("zb", 0.9, 0.9 + 1e-7, "z", "zb", rel=1e-6)


def test_latex_and_text_agree(report):
    v = display.values(report)
    for name in ("zp", "c0", "c1", "K", "k", "z1"):
        n = getattr(v, name)
        assert n.latex.replace(" \\times 10^{", "e").rstrip("}") == n.bare.replace(" × 10", "e").translate(SUPERSCRIPTS)


def test_values_are_the_reports_to_the_printed_digits(report):
    v = display.values(report)
    assert (v.zp.bare, v.z1.bare, v.a.bare, v.b0.bare, v.a2.bare) == ("0.82273", "0.98153", "0.94559", "0.08946", "0.08781")
    assert (v.a1.bare, v.c1.bare, v.K.bare, v.zb.bare) == ("0.91219", "−0.34428", "111.40", "0.90929")


def test_values_of_one_step_hold_that_steps_numbers_only(report):
    plant, inner, outer = report.plant, report.inner, report.outer
    vp, vi, vo = display.values(plant), display.values(inner), display.values(outer)
    assert vp.z1.bare == "0.98153" and vp.c0 is None and vp.K is None
    assert vi.c0.bare == display.values(report).c0.bare and vi.K is None and vi.tau.bare == "41"
    assert vo.K.bare == "111.40" and vo.two_K.bare == "222.80" and vo.gear.bare == "38.4"
    assert display.equations(plant).Gc is None and display.equations(inner).G is None
    assert display.equations(outer).K.latex == display.equations(report).K.latex


# ---------------------------------------------------------------- K and 2K
@settings(deadline=None, max_examples=300)
@given(st.floats(min_value=1e-9, max_value=1e6, allow_nan=False))
def test_two_K_is_twice_the_K_shown_digit_for_digit(x):
    K = display.number(x, "K")
    two = twice(K)
    plain = lambda n: n.bare.translate(SUPERSCRIPTS).replace(" × 10", "e")  # noqa: E731
    assert Decimal(plain(two)) == 2 * Decimal(plain(K))
    # and it is 2K to the digits shown: off by at most twice half a unit of K's last digit
    last = Decimal(plain(K)).as_tuple().exponent
    assert abs(Decimal(two.value) - 2 * Decimal(x)) <= Decimal(10) ** last * Decimal("1.0001")
    assert two.format.unit == "1/s"


def test_two_K_never_disagrees_with_K():
    # K = 111.4449 is shown as 111.44; 2K rounded on its own would be 222.89, twice the K shown is 222.88
    K = display.number(111.4449, "K")
    assert (K.bare, twice(K).bare) == ("111.44", "222.88")
    v = display.values(design_chain(A=11700.0, B=0.082, T=0.008, tau=0.041, gear_ratio=38.4))
    assert Decimal(v.two_K.bare) == 2 * Decimal(v.K.bare)


def test_k_and_K_have_their_units(report):
    v = display.values(report)
    assert str(v.k) == "3.727 × 10⁻⁵ s" and v.K.format.unit == "1/s"


# ---------------------------------------------------------------- equations
def test_equations_carry_the_designs_numbers(report):
    v, eq = display.values(report), display.equations(report)
    assert v.zp.latex in eq.zp.latex and v.zp.latex in eq.F.latex
    assert v.b0.latex in eq.b0.latex and v.z1.latex in eq.Gv_z.latex
    for name in ("a1", "a2", "c0"):
        assert getattr(v, name).latex in eq.law.latex
    assert v.c1.magnitude.latex in eq.law.latex and "- " + v.c1.magnitude.latex in eq.law.latex
    assert v.K.latex in eq.K.latex and v.zb.latex in eq.zb.latex


def test_transfer_function_zpk_reads_back(report):
    tex = tf_latex(report.inner.Gc, form="zpk")
    assert "(z - 1)" in tex and "(z - 0.94559)" in tex and "(z + 0.08781)" in tex and "z\\," in tex


def test_a_double_pole_split_by_rounding_is_written_as_a_square(report):
    import control

    closed = control.feedback(report.outer.K_break * report.outer.G, 1)
    assert abs(np.roots(closed.den_array[0, 0]).imag).max() > 0  # np.roots splits it
    tex = display.transfer_function(closed, "Y/R", form="zpk", gain="k").latex
    assert "(z - 0.90929)^{2}" in tex


def test_left_sides_are_named_not_written():
    import control

    with pytest.raises(ValueError, match="lhs="):
        display.transfer_function(control.tf([1.0], [1.0, 0.5], 0.1), lhs="\\frac{a}{b}")


# ---------------------------------------------------------------- tables
def test_table_cells_and_width():
    t = display.table(["a", "b"], [[display.number(-0.5, "change"), None]])
    assert t.rows == (("−0.50", "–"),)
    assert t._repr_markdown_().splitlines()[1] == "|---|---|"
    with pytest.raises(ValueError, match="cells"):
        display.table(["a"], [[1, 2]])


@pytest.mark.parametrize(("cell", "shown"), [
    ("-0.5", "−0.5"), ("(-3 %)", "(−3 %)"), ("-.5", "−.5"), ("ROT-445.M", "ROT-445.M"), ("a-1", "a-1"),
    ("`x = -1`", "`x = -1`"), ("$m(k-1)$", "$m(k-1)$"), ("1e-5", "1e-5"), ("--2", "--2"), ("0 → -3", "0 → −3"),
])
def test_string_cells_get_the_minus_sign_outside_code_and_math(cell, shown):
    assert display.table(["a"], [[cell]]).rows[0][0] == shown


def test_text_shows_without_quotes():
    assert repr(display.Text("The run was made with this design.")) == "The run was made with this design."


# ---------------------------------------------------------------- the loops (chapters 3-5)
@pytest.mark.parametrize(("z", "text"), [(complex(0.90722, 0.08858), "0.90722 ± 0.08858j"),
                                         (complex(0.82110, -0.57079), "0.82110 ± 0.57079j"),
                                         (complex(-1.0, 1e-12), "−1.00000"), (complex(0.0, -0.0), "0.00000")])
def test_complex_points(z, text):
    assert display.complex_text(z) == text


def test_locus_values_and_equations_are_the_locus_facts(shipped):
    loc = shipped.locus
    lv, leq = display.locus_values(loc, shipped.tau_s), display.locus_equations(loc, shipped.tau_s)
    assert _float(lv.zr.bare) == pytest.approx(loc.z_reentry, abs=1e-5)
    assert _float(lv.K_limit.bare) == pytest.approx(min(loc.K_pair_limit, loc.K_real_limit), rel=1e-4)
    assert leq.K_limit.latex.endswith(f"= {lv.K_limit.latex}") and lv.R.latex in leq.R.latex
    assert f"\\min\\left({lv.K_pair.latex},\\; {lv.K_real.latex}\\right)" in leq.K_limit.latex
    assert "3846446" not in leq.K_limit.latex and "201580" not in lv.K_reentry.bare  # powers of ten, not 7 digits
    assert _float(lv.margin.bare) == pytest.approx(loc.K_limit / loc.K_break, rel=0.05)
    assert _float(lv.slower.bare) == pytest.approx(shipped.outer.closed_loop_tau_s / shipped.tau_s, rel=0.05)


def test_the_rig_inputs_table_types_K_not_2K(shipped):
    t = display.rig_inputs_table(shipped)
    rows = {r[0]: r for r in t.rows}
    assert list(rows) == ["$a_1$", "$a_2$", "$c_0$", "$c_1$", "$K$"]
    typed = shipped.rig_inputs
    for name, decimals in (("a1", 5), ("a2", 5), ("c0", 5), ("c1", 5), ("K", 2)):
        cell = rows[f"${name[0]}_{name[1]}$" if len(name) == 2 else "$K$"][3]
        assert _float(cell) == round(getattr(typed, name), decimals) and len(cell.split(".")[1]) == decimals
    assert rows["$K$"][3] == "111.40" and rows["$K$"][2] == "1/s"
    assert not any("222.8" in cell for r in t.rows for cell in r)


def test_the_rig_error_equation_carries_2K(shipped):
    tex = display.rig_error(shipped).latex
    assert "222.80" in tex and "8192" in tex


def _demand(steps):
    d = design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    ctl = d.controller()
    sim = simulate_linear(d.inner, ctl.two_K, 38.4, np.repeat(np.asarray(steps, dtype=float), 200))
    return drive_demand(sim, ctl)


def test_the_demand_table_is_the_demand_facts():
    d = _demand([3072, 1024, 1100])
    rows = display.demand_table(d).rows
    assert [r[0] for r in rows] == ["0 → 3072", "3072 → 1024", "1024 → 1100"]
    for row, step in zip(rows, d.steps):
        assert _float(row[1]) == round(step.peak_pwm)
        assert _float(row[2]) == pytest.approx(step.peak_pwm / 126, rel=0.05)
        assert _float(row[3]) == pytest.approx(1e3 * step.beyond_s)
    assert rows[2][3] == "0" and len(d.steps_beyond) == 2  # 1024 → 1100 stays within the limit
    assert rows[0][1] == "1019"  # c0·2K·(2π/8192)·(128/24) = 0.332 PWM units per count, times 3072


# ---------------------------------------------------------------- the plant (chapters 1-2)
def test_fit_table_rows_are_the_fits_and_their_distance_from_least_squares(shipped):
    fits, step = shipped.fits, shipped.step
    curves = {m: fit_curve(step, f) for m, f in fits.items()}
    rows = display.fit_table(fits, "graphical", curves=curves, differences=lsq_differences(fits)).rows
    assert [r[0] for r in rows] == ["graphical reading (used)", "least squares"]
    g, q = fits["graphical"], fits["lsq"]
    d = fit_difference(g.A_counts_per_s_per_V, g.B_s, q)
    assert rows[0][2] == rows[0][4] == "–" and rows[1][2] == display.number(q.A_stderr, "A_stderr").bare
    assert _float(rows[0][6]) == pytest.approx(d.A_in_stderr, rel=0.05)
    assert _float(rows[0][7]) == pytest.approx(d.B_in_stderr, rel=0.05)
    assert rows[1][6] == rows[1][7] == "0"  # the fit against itself
    assert _float(rows[0][8]) == pytest.approx(100 * curves["graphical"].share_before(0.05), rel=0.05)
    assert _float(rows[1][5]) == pytest.approx(q.residual_rms_counts_per_s, rel=1e-3)


def test_fit_table_of_a_given_plant_without_a_step_test(lab_toml):
    lab = Lab.load(lab_toml(**_sections(A=11667, B=0.143, step_b="ROT335.M")))
    rows = display.fit_table({}, "given", given=(lab.A, lab.B)).rows
    assert rows == (("A and B given (used)", "11667", "–", "0.1430", "–", "–", "–", "–", "–"),)


def test_plant_choice_table_has_a_column_per_plant_and_zero_where_written_alike(shipped, lab_toml):
    designs = plant_choices(shipped)
    t = display.plant_choice_table(designs)
    assert t.header == ("quantity", "graphical reading (used)", "least squares", "change, least squares (%)")
    rows = {r[0]: r for r in t.rows}
    assert rows["$K$ (1/s)"][1] == display.values(shipped).K.bare
    assert rows["$K$ (1/s)"][3] == "0"  # K written alike with both plants: no change, not a power of ten
    c0 = designs["lsq"].inner.c0 / designs["graphical"].inner.c0 - 1
    assert _float(rows["$c_0$ (V per rad/s)"][3]) == pytest.approx(100 * c0, rel=0.05)
    # A and B given equal to the graphical reading as written: their B row is 0, not a tiny power of ten
    g = shipped.fits["graphical"]
    given = Lab.load(lab_toml(**_sections(A=round(g.A_counts_per_s_per_V), B=round(g.B_s, 4),
                                          step_file=DATA / "ROT445.M")))
    rows = {r[0]: r for r in display.plant_choice_table(plant_choices(given)).rows}
    assert rows["$B$ (s)"][4] == "0" and rows["$A$ (counts/s/V)"][4] == "0"


def test_zoh_terms_are_the_plants_numbers(shipped):
    p = shipped.plant
    tex = display.zoh_terms(p).latex
    x = p.T_s / p.B_s
    n1 = x - 1 + math.exp(-x)  # fine at this x: the cancellation costs 3 of 16 digits
    n0 = 1 - math.exp(-x) - x * math.exp(-x)
    assert display.number(x, "x").latex in tex and display.values(shipped).z1.latex in tex
    assert display.number(n1, "pq").latex in tex and display.number(n0, "pq").latex in tex
    assert "n_1" in tex and "n_0" in tex and "p =" not in tex and "q =" not in tex
    assert display.values(shipped).z1.value == pytest.approx(n0 / n1, rel=1e-9)


def test_plant_name_says_fit_and_file_or_given():
    lab = Lab.load()
    assert display.plant_name(lab) == "the graphical reading of ROT445.M"
    assert display.plant_name(lab.part_b) == "the graphical reading of ROT335.M"
    assert display.plant_name(lab.with_values(A=11667.0, B=0.143)) == "A and B as given"


def test_plant_match_table_rows_are_the_match_facts(lab_toml):
    lab = Lab.load(lab_toml(**_sections(A=11638, B=0.1047)))  # the 335 mm arm's graphical reading of the shipped files
    rows = display.plant_match_table(lab).rows
    assert [r[0] for r in rows] == [m.path.name for m in lab.plant_match.step_tests]
    assert [r[-1] for r in rows] == ["yes" if m.matches else "no" for m in lab.plant_match.step_tests]
    assert all(re.fullmatch(r"[+−]?\d+\.\d", r[6]) for r in rows)
