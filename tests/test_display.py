"""labkit.display: one format per quantity, equations from the design's own numbers, tables, figures."""

from __future__ import annotations

import re

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit import display
from labkit.design import design_chain
from labkit.metrics import StepMetrics


@pytest.fixture(scope="module")
def report():
    """The report's design, whose printed numbers are the references here."""
    return design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)


# ---------------------------------------------------------------- numbers
@pytest.mark.parametrize(
    ("x", "kind", "text"),
    [
        (0.82273, "zp", "0.82273"),          # poles and rig coefficients: 5 decimals, as the report
        (0.08781, "a2", "0.08781"),
        (-0.34429, "c1", "-0.34429"),
        (111.3989, "K", "111.40"),            # 5 significant figures
        (95.87654, "K", "95.877"),
        (3.72747e-5, "k", "3.727 × 10⁻⁵"),    # small magnitudes as powers of ten
        (0.008, "T", "8 ms"),                 # the lab's inputs, trimmed, in ms
        (0.0005, "T", "0.5 ms"),
        (0.041, "tau", "41 ms"),
        (38.4, "gear", "38.4"),
        (11666.67, "A", "11667 counts/s/V"),
        (277.3, "counts", "277 counts"),      # never rounds digits before the point away
        (4.04, "counts", "4.0 counts"),
        (-1e-13, "tiny", "-1 × 10⁻¹³"),
    ],
)
def test_each_kind_has_its_format(x, kind, text):
    assert str(display.number(x, kind)) == text


@pytest.mark.parametrize("x", [-0.0, -1e-9, -0.0004])
@pytest.mark.parametrize("kind", ["percent", "change", "counts", "pwm", "volts"])
def test_no_negative_zero(x, kind):
    text = display.number(x, kind).bare
    if float(text.split(" ")[0].replace("×", "")) == 0.0 if "×" not in text else False:
        assert not text.startswith("-"), text
    assert not re.fullmatch(r"-0(\.0+)?", text), text


@settings(deadline=None, max_examples=200)
@given(st.floats(min_value=1e-12, max_value=1e12, allow_nan=False), st.sampled_from([1, 2, 3, 4, 5, 6]))
def test_significant_figures_round_to_the_value(x, sig):
    n = display.number(x, sig=sig, small_sig=sig)
    text = n.bare.replace(" × 10", "e").translate(str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789"))
    back = float(text)
    assert back == pytest.approx(x, rel=0.51 * 10.0 ** (1 - sig) * 1.0001)


def test_latex_and_text_agree(report):
    v = display.values(report)
    for name in ("zp", "c0", "K", "k", "z1"):
        n = getattr(v, name)
        assert n.latex.replace(" \\times 10^{", "e").rstrip("}") == n.bare.replace(" × 10", "e").translate(
            str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789"))


def test_values_are_the_reports_to_the_printed_digits(report):
    v = display.values(report)
    assert (v.zp.bare, v.z1.bare, v.a.bare, v.b0.bare, v.a2.bare) == ("0.82273", "0.98153", "0.94559", "0.08946", "0.08781")
    assert (v.a1.bare, v.c1.bare, v.K.bare, v.zb.bare) == ("0.91219", "-0.34428", "111.40", "0.90929")


# ---------------------------------------------------------------- equations
def _numbers_in(tex: str) -> list[float]:
    return [float(x) for x in re.findall(r"\d+\.\d+", tex)]


def test_equations_carry_the_designs_numbers(report):
    v, eq = display.values(report), display.equations(report)
    assert v.zp.latex in eq.zp.latex and v.zp.latex in eq.F.latex
    assert v.b0.latex in eq.b0.latex and v.z1.latex in eq.Gv_z.latex
    for name in ("a1", "a2", "c0"):
        assert getattr(v, name).latex in eq.law.latex
    assert v.c1.magnitude.latex in eq.law.latex and "- " + v.c1.magnitude.latex in eq.law.latex
    assert v.K.latex in eq.K.latex and v.zb.latex in eq.zb.latex


def test_transfer_function_zpk_reads_back(report):
    tex = display.tf_latex(report.inner.Gc, form="zpk")
    assert "(z - 1)" in tex and "(z - 0.94559)" in tex and "(z + 0.08781)" in tex and "z\\," in tex


def test_left_sides_are_named_not_written():
    with pytest.raises(ValueError, match="lhs="):
        display.transfer_function(control.tf([1.0], [1.0, 0.5], 0.1), lhs="\\frac{a}{b}")


# ---------------------------------------------------------------- tables
def _step(t, r0, r1, rise):
    return StepMetrics(rise_time_s=rise, settling_time_s=None, overshoot_pct=0.0, steady_state_error_counts=-0.2,
                       t_step_s=t, setpoint_from_counts=r0, setpoint_to_counts=r1)


def test_step_table_pairs_steps_by_time_not_by_place():
    signals = {"experiment": [_step(0.0, 0, 3072, 0.3), _step(3.2, 3072, 1024, 0.2)],
               "model": [_step(3.2, 3072, 1024, 0.25)]}  # the model misses the first step
    rows = display.step_table(signals).rows
    assert rows[0][:3] == ("0 → 3072", "experiment", "300")
    assert rows[1][:3] == ("0 → 3072", "model", "–")
    assert rows[3][:3] == ("3072 → 1024", "model", "250")
    assert all(r[5] == "0" for r in rows if r[5] != "–")  # -0.2 rounds to 0, never "-0"


def test_table_cells_and_width():
    t = display.table(["a", "b"], [[display.number(-0.5, "change"), None]])
    assert t.rows == (("-0.50", "–"),)
    assert t._repr_markdown_().splitlines()[1] == "|---|---|"
    with pytest.raises(ValueError, match="cells"):
        display.table(["a"], [[1, 2]])


def test_figure_is_one_png_and_closes_the_figure():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    shown = display.figure(fig)
    assert shown._repr_png_().startswith(b"\x89PNG")
    assert not plt.fignum_exists(fig.number)
    fig2, ax2 = plt.subplots()
    ax2.plot([0, 1], [0, 1])
    assert display.figure(fig2).png == shown.png  # the same figure gives the same bytes


def test_text_shows_without_quotes():
    assert repr(display.Text("The run was made with this design.")) == "The run was made with this design."


# --- chapters 8-9: the reproduction audit, and your own lab
from importlib import resources as _resources  # noqa: E402
from pathlib import Path as _Path  # noqa: E402

from labkit import Lab as _Lab  # noqa: E402
from labkit import report as _report  # noqa: E402
from labkit.errors import LabkitError  # noqa: E402

_SHIPPED = _Path(str(_resources.files("labkit.shipped")))
_NEGATIVE_ZERO = re.compile(r"(?<![\d.])-0(?:\.0+)?(?![\d.])")


def _lab_toml(tmp_path, design: str, part_a_arm: int = 445):
    path = tmp_path / "lab.toml"
    path.write_text(f"[design]\n{design}\n\n[part_a]\nrun_file = \"{_SHIPPED}/A_VIRTUAL.M\"\narm_mm = {part_a_arm}\n\n"
                    f"[part_b]\nrun_file = \"{_SHIPPED}/B_VIRTUAL.M\"\nstep_file = \"{_SHIPPED}/ROT335.M\"\n"
                    "arm_mm = 335\n", encoding="utf-8")
    return path


_STUDENT = f'step_file = "{_SHIPPED}/ROT335.M"\nsample_time = 0.005\ntau = 0.030\ngear_ratio = 38.4\nfit = "lsq"'
_GIVEN = "A = 11667\nB = 0.143\nsample_time = 0.008\ntau = 0.041\ngear_ratio = 38.4"


def test_printed_numbers_are_written_with_their_printed_digits():
    for p in _report.PRINTED.values():
        text = display.Number(p.value, display.printed_format(p)).bare
        if abs(p.value) >= 1e-3:
            assert text == p.text, p.key
        else:  # 0.00003728 is written 3.728 × 10⁻⁵: the same significant figures
            digits = text.split(" × ")[0].replace(".", "")
            assert digits == p.text.replace("0.", "").lstrip("0"), p.key
    assert str(display.Number(3.72747e-5, display.printed_format(_report.PRINTED["k"]))) == "3.727 × 10⁻⁵"


def test_audit_table_and_this_labs_table_only_for_the_reports_design(tmp_path):
    audit = _report.audit()
    table = display.audit_table(audit)
    shipped = display.lab_audit_table(audit, _report.compare_lab(_Lab.load()))
    student = _report.compare_lab(_Lab.load(_lab_toml(tmp_path, _STUDENT, 335)))
    assert display.lab_audit_table(audit, student) is None
    assert len(table.header) == 5 and len(shipped.header) == 4 and len(shipped.rows) == len(table.rows) - 2
    assert [r[4] == "yes" for r in table.rows[2:]] == [f.agrees for f in audit.findings]
    assert [r[4] for r in table.rows].count("yes") == len(audit.agreeing)
    assert all(r[4].startswith("no: ") for r, f in zip(table.rows[2:], audit.findings) if not f.agrees)
    once = [r[2] for r, key in zip(table.rows, ["A", "B", *(f.key for f in audit.findings)])
            if key not in ("zp_eq18", "z1_eq19")]
    assert [r[1] for r in shipped.rows] == once  # the same printed numbers, each once
    for t in (table, shipped):
        cells = " ".join(" ".join(r) for r in t.rows)
        assert not re.search(r"0\.0000\d", cells), "a small number written out in decimals"
        assert not _NEGATIVE_ZERO.search(cells)
    given = _report.compare_lab(_Lab.load(_lab_toml(tmp_path, _GIVEN)))
    repeat = display.lab_audit_table(audit, given)
    k_row = next(r for r in repeat.rows if r[0] == display._label("k"))
    assert k_row[2] == "3.727 × 10⁻⁵"  # the chain's k in the book's format, not 0.0000372747


def test_routes_table_gives_back_the_printed_digits():
    audit = _report.audit()
    t = display.routes_table(audit)
    assert len(t.rows) == sum(f.route is not None for f in audit.differing)
    for row in t.rows:
        assert row[1] == row[3]  # printed == the route written to the printed digits


def test_audit_values_are_magnitudes_where_the_text_says_how_far():
    r = display.audit_values(_report.audit(), _report.slips())
    for name in ("K_change", "Kv_change", "c0_spread", "K_spread", "coefficient_change", "largest_difference"):
        assert not getattr(r, name).bare.startswith(("-", "+")), name
    assert (r.n_agree.value + r.n_differ.value, r.n_design.bare) == (r.n_design.value, "17")
    assert str(r.k) == "3.728 × 10⁻⁵ s" and str(r.K_break) == "111.40 1/s" and str(r.zp_eq18) == "0.822273"
    assert r.A_low.bare < str(int(280000 / 24 * 100) / 100) < r.A_high.bare
    for value in vars(r).values():
        assert not _NEGATIVE_ZERO.search(value.bare)


def test_comparison_text_says_where_this_labs_numbers_come_from(tmp_path):
    shipped = display.comparison_text(_report.compare_lab(_Lab.load()), _Lab.load())
    assert "virtual rig" in shipped and "not a measurement" in shipped and "ROT445.M" in shipped
    given = _Lab.load(_lab_toml(tmp_path, _GIVEN))
    assert "repeat the chain on the report's inputs" in display.comparison_text(_report.compare_lab(given), given)
    other_AB = given.with_values(A=12000.0, B=0.15)
    text = display.comparison_text(_report.compare_lab(other_AB), other_AB)
    assert "A = 12000 counts/s/V" in text and "B = 0.1500 s" in text
    student = _Lab.load(_lab_toml(tmp_path, _STUDENT, 335))
    text = display.comparison_text(_report.compare_lab(student), student)
    assert text.startswith("This lab is not the report's design") and "virtual" not in text
    assert "the 335 mm arm, T = 5 ms and τ = 30 ms" in text and "445 mm, 8 ms and 41 ms" in text


def test_lab_file_shows_the_file_and_what_the_code_changed():
    lab = _Lab.load()
    shown = display.lab_file(lab)._repr_markdown_()
    assert lab.config.path.read_text(encoding="utf-8").rstrip() in shown and "Changed in code" not in shown
    changed = display.lab_file(_Lab.load(tau=0.03, fit="lsq"))._repr_markdown_()
    assert changed.endswith("Changed in code, not in the file: tau = 30 ms; fit = lsq.")
    assert "no lab file" in display.lab_file(_report.report_lab())._repr_markdown_()


@pytest.mark.parametrize("changes", [{}, {"tau": 0.03}, {"A": 11667.0, "B": 0.143}])
def test_the_commands_shown_run_and_carry_the_changes(changes, capsys):
    import shlex

    from labkit.cli import main

    lab = _Lab.load(**changes)
    text = display.commands(lab)._repr_markdown_()
    lines = text.split("\n", 1)[1].rsplit("\n", 1)[0].replace(" \\\n    ", " ").splitlines()
    assert [shlex.split(line)[1] for line in lines] == ["design", "verify-run", "verify-run"]
    assert main(shlex.split(lines[0])[1:]) == 0
    out = capsys.readouterr().out
    assert f"K = {display.values(lab).K.bare}" in out
    assert main(shlex.split(lines[1])[1:]) == 0
    assert "made with this design" in capsys.readouterr().out
    with pytest.raises(LabkitError, match="no lab file"):
        display.commands(_report.report_lab())


def test_listing_fences_are_longer_than_any_run_of_backticks():
    shown = display.listing("a ```` b", "toml")._repr_markdown_()
    assert shown.startswith("`````toml\n") and shown.endswith("\n`````")


def test_plant_name_says_fit_and_file_or_given():
    lab = _Lab.load()
    assert display.plant_name(lab) == "the graphical fit of ROT445.M"
    assert display.plant_name(lab.part_b) == "the graphical fit of ROT335.M"
    assert display.plant_name(lab.with_values(A=11667.0, B=0.143)) == "A and B as given"
