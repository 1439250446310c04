"""labkit.display: one format per quantity, equations from the design's own numbers, tables, figures."""

from __future__ import annotations

import math
import re

import control
import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit import display
from labkit.design import design_chain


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
        (-1e-13, "tiny", "-1 × 10⁻¹³"),
        (5398694.8, "gain", "5398695 1/s"),      # every digit before the point, below 10⁷
        (9999999.9, "gain", "1.000 × 10⁷ 1/s"),  # rounded up to 10⁷: powers of ten
        (1e300, "A", "1.000 × 10³⁰⁰ counts/s/V"),  # an absurd input, not a line of 301 digits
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


# --- chapters 4-5: K and 2K, the locus's numbers, the rig's inputs, the drive against the limit
from decimal import Decimal  # noqa: E402

from labkit.lab import Lab  # noqa: E402
from labkit.saturation import drive_demand  # noqa: E402
from labkit.sim import simulate_linear  # noqa: E402


def _plain(text: str) -> str:
    return text.translate(str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")).replace(" × 10", "e")


@settings(deadline=None, max_examples=300)
@given(st.floats(min_value=1e-9, max_value=1e6, allow_nan=False))
def test_two_K_is_twice_the_K_shown_digit_for_digit(x):
    K = display.number(x, "K")
    two = display.twice(K)
    assert Decimal(_plain(two.bare)) == 2 * Decimal(_plain(K.bare))
    # and it is 2K to the digits shown: off by at most twice half a unit of K's last digit
    last = Decimal(_plain(K.bare)).as_tuple().exponent
    assert abs(Decimal(two.value) - 2 * Decimal(x)) <= Decimal(10) ** last * Decimal("1.0001")
    assert two.format.unit == "1/s"


def test_two_K_never_disagrees_with_K():
    # K = 111.4449 is shown as 111.44; 2K rounded on its own would be 222.89, twice the K shown is 222.88
    K = display.number(111.4449, "K")
    assert (K.bare, display.twice(K).bare) == ("111.44", "222.88")
    v = display.values(design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4))
    assert (str(v.K), str(v.two_K)) == ("111.40 1/s", "222.80 1/s")
    # K = 111.4374...: K is shown as 111.44; 2K rounded on its own, 222.87, would not be twice that
    v = display.values(design_chain(A=11700.0, B=0.082, T=0.008, tau=0.041, gear_ratio=38.4))
    assert Decimal(v.two_K.bare) == 2 * Decimal(v.K.bare)


def test_k_and_K_have_their_units(report):
    v = display.values(report)
    assert str(v.k) == "3.727 × 10⁻⁵ s" and v.K.format.unit == "1/s"


@pytest.mark.parametrize(("z", "text"), [(complex(0.90722, 0.08858), "0.90722 ± 0.08858j"),
                                         (complex(0.82110, -0.57079), "0.82110 ± 0.57079j"),
                                         (complex(-1.0, 1e-12), "-1.00000"), (complex(0.0, -0.0), "0.00000")])
def test_complex_points(z, text):
    assert display.complex_text(z) == text


@pytest.fixture(scope="module")
def shipped():
    return Lab.load()


def test_locus_values_and_equations(shipped):
    lv, leq = display.locus_values(shipped), display.locus_equations(shipped)
    loc = shipped.locus
    assert float(lv.zr.bare) == pytest.approx(loc.z_reentry, abs=1e-5)
    assert leq.K_limit.latex.endswith(f"= {lv.K_limit.latex}") and lv.r.latex in leq.r.latex
    assert float(lv.margin.bare) == pytest.approx(loc.K_limit / loc.K_break, rel=0.05)
    assert lv.doubled.startswith("a complex pair, ")  # 2K lies beyond the breakaway point
    pole = complex(*map(float, lv.doubled.split(", ")[1].rstrip("j").split(" ± ")))
    assert min(abs(p - pole) for p in loc.closed_loop_poles(2 * loc.K_break)) < 1e-5


def test_the_rig_inputs_table_types_K_not_2K(shipped):
    t = display.rig_inputs_table(shipped)
    rows = {r[0]: r for r in t.rows}
    assert list(rows) == ["a1", "a2", "c0", "c1", "K"]
    assert rows["K"][3] == display.values(shipped).K.bare == "111.40" and rows["K"][2] == "1/s"
    assert rows["c1"][3] == display.values(shipped).c1.bare
    assert not any("222.8" in cell for r in t.rows for cell in r)


def test_the_rig_error_equation_carries_2K(shipped):
    tex = display.rig_error(shipped).latex
    assert "222.80" in tex and "8192" in tex


def _demand(steps):
    d = design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    ctl = d.controller()
    sim = simulate_linear(d.inner, ctl.two_K, 38.4, np.repeat(np.asarray(steps, dtype=float), 200))
    return drive_demand(sim, ctl)


def test_saturation_text_for_steps_beyond_the_limit():
    d = _demand([3072, 1024, 1100])
    text = display.saturation_text(d)
    assert text.startswith("At the step from 0 to 3072 counts it asks for 1019 PWM units, 8.1 times the 126")
    assert "in 2 of the 3 set-point steps" in text  # 1024 → 1100 stays within
    assert display.demand_table(d).rows[2][3] == "0"


def test_saturation_text_when_the_drive_stays_within():
    d = _demand([200, 100])
    text = display.saturation_text(d)
    assert "never has to clip" in text and "from 0 to 200 counts" in text
    assert f"{round(200 * d.pwm_per_count)} PWM units" in text


# --- chapters 0-2: the lab's files, the rig's scales, the step fit and the discretisation
from pathlib import Path  # noqa: E402

from labkit.config import DEFAULT_LAB  # noqa: E402
from labkit.lab import Lab, plant_choices  # noqa: E402
from labkit.plant import velocity_plant, zoh_check  # noqa: E402
from labkit.verdict import TOLERANCE  # noqa: E402

DATA = DEFAULT_LAB.parent


@pytest.fixture(scope="module")
def shipped():
    return Lab.load(DEFAULT_LAB)


def _write_lab(folder: Path, design: str, run_a: str = "A_VIRTUAL.M", step_b: str = "ROT335.M") -> Lab:
    path = folder / "lab.toml"
    path.write_text(f"[design]\n{design}\nsample_time = 0.008\ntau = 0.041\ngear_ratio = 38.4\n"
                    f'[part_a]\nrun_file = "{DATA / run_a}"\narm_mm = 445\n'
                    f'[part_b]\nrun_file = "{DATA / "B_VIRTUAL.M"}"\nstep_file = "{DATA / step_b}"\narm_mm = 335\n',
                    encoding="utf-8")
    return Lab.load(path)


def test_paths_are_shown_from_the_project_folder(tmp_path, monkeypatch):
    project = tmp_path / "project"
    (project / "book").mkdir(parents=True)
    (project / "_toc.yml").write_text("root: x\n", encoding="utf-8")
    monkeypatch.chdir(project / "book")  # a chapter runs in book/
    assert display.path(project / "data" / "lab.toml") == "data/lab.toml"
    assert display.path(tmp_path / "elsewhere.toml") == str((tmp_path / "elsewhere.toml").resolve())
    monkeypatch.chdir(tmp_path)  # no project folder above: absolute
    assert display.path(project / "data" / "lab.toml") == str((project / "data" / "lab.toml").resolve())


def test_the_rigs_scales_come_from_labkit_units():
    s = display.scales()
    assert (str(s.counts_per_rev), str(s.pwm_full), str(s.volts_full), str(s.pwm_limit)) == (
        "8192 counts/rev", "128 PWM units", "24 V", "126 PWM units")
    assert (str(s.step_pwm), str(s.step_volts), str(s.report_volts), str(s.rig_factor)) == (
        "127 PWM units", "23.81 V", "24 V", "2")
    assert str(s.drive_gap) == "0.79 %"  # 24/23.8125 = 1.00787


def test_files_table_and_origin_of_the_shipped_lab(shipped):
    t = display.files_table(shipped)
    assert [r[0] for r in t.rows] == ["design step test", "Part A run", "Part B run", "Part B step test"]
    assert t.rows[0][1:] == ("data/ROT445.M", "step test", "720", "2", "yes")
    assert display.data_origin(shipped).startswith("Every file this lab names is one of the virtual rig's")


def test_origin_names_the_virtual_the_other_and_the_missing_files(tmp_path):
    (tmp_path / "ROT445.M").write_text((DATA / "ROT445.M").read_text(encoding="utf-8").replace("18", "19", 1),
                                       encoding="utf-8")
    lab = _write_lab(tmp_path, f'step_file = "{tmp_path / "ROT445.M"}"', run_a="A_NOT_YET.M")
    text = display.data_origin(lab)
    assert text == ("Of the files this lab names, the Part B run and the Part B step test are the virtual rig's "
                    "shipped files (the model's output, not measurements); the design step test is not. "
                    "The Part A run is not recorded yet.")
    row = next(r for r in display.files_table(lab).rows if r[0] == "Part A run")
    assert row[2:] == ("not recorded yet", "–", "–", "–")


def test_fit_table_marks_the_used_plant(shipped, tmp_path):
    rows = display.fit_table(shipped).rows
    assert [r[0] for r in rows] == ["graphical reading (used)", "least squares"]
    q = shipped.fits["lsq"]
    assert rows[1][2] == display.number(q.A_stderr, "A_stderr").bare and rows[1][4] == f"{1e3 * q.B_stderr:.1f}"
    given = _write_lab(tmp_path, f'A = 11667\nB = 0.143\nstep_file = "{DATA / "ROT445.M"}"')
    assert [r[0] for r in display.fit_table(given).rows] == ["A and B given (used)", "graphical reading",
                                                            "least squares"]


def test_plant_comparison_bands_follow_the_ratios(shipped):
    g, q = shipped.fits["graphical"], shipped.fits["lsq"]
    rA = abs(q.A_counts_per_s_per_V - g.A_counts_per_s_per_V) / q.A_stderr
    rB = abs(q.B_s - g.B_s) / q.B_stderr
    text = display.plant_comparison(shipped)
    band = {0: "agree within one standard error", 1: "differ by one to two standard errors",
            2: "differ by more than two standard errors"}
    for name, r in (("A", rA), ("B", rB)):
        words = band[min(int(r), 2)]
        assert f"{words} in {name}" in text or f"{words} in both A and B" in text
    assert f"{display.number(rA, 'ratio')} and {display.number(rB, 'ratio')} standard errors" in text


def test_plant_comparison_without_a_step_test_says_there_is_nothing_to_fit(tmp_path):
    lab = _write_lab(tmp_path, "A = 11667\nB = 0.143")
    assert "nothing to fit" in display.plant_comparison(lab)
    assert display.misfit(lab, 0.05).startswith("Without a step test the model cannot be set against")
    assert display.plant_choice_summary(lab) == "With one plant only there is no other design to compare."
    assert display.step_test(lab).endswith("no logged curve to read them from.")


def test_plant_choice_summary_sets_c0_against_the_run_tests_tolerance(shipped):
    designs = plant_choices(shipped)
    change = designs["lsq"].inner.c0 / designs["graphical"].inner.c0 - 1.0
    text = display.plant_choice_summary(shipped)
    assert display.number(100 * change, "rel_change").bare in text
    assert ("is within" in text) == (abs(change) <= TOLERANCE)
    faster = Lab.load(DEFAULT_LAB, step_file=DATA / "ROT335.M", T=0.005, tau=0.03, fit="lsq")
    change = plant_choices(faster)["graphical"].inner.c0 / faster.inner.c0 - 1.0
    assert abs(change) > TOLERANCE  # the 335 mm arm's two readings differ in B by 2 %
    assert "is more than" in display.plant_choice_summary(faster)


def test_plant_choice_table_has_a_column_per_plant(shipped):
    t = display.plant_choice_table(shipped)
    assert t.header == ("quantity", "graphical reading (used)", "least squares", "change, least squares (%)")
    K = next(r for r in t.rows if r[0] == "K (1/s)")
    assert K[1] == display.values(shipped).K.bare and "×" in K[3]  # K hardly moves: a power of ten, never 0.0000


def test_zoh_terms_are_the_plants_numbers(shipped):
    p = shipped.plant
    tex = display.zoh_terms(shipped).latex
    x = p.T_s / p.B_s
    assert display.number(x, "x").latex in tex and display.values(shipped).z1.latex in tex
    P = x - 1 + math.exp(-x)  # fine at this x: the cancellation costs 3 of 16 digits
    Q = 1 - math.exp(-x) - x * math.exp(-x)
    assert display.number(P, "pq").latex in tex and display.number(Q, "pq").latex in tex


def test_zoh_agreement_words_the_gap():
    usual = display.zoh_agreement(zoh_check(velocity_plant(11667.0, 0.143, 0.008)))
    assert usual.endswith("rounding error in the last digits of the arithmetic.")
    short = display.zoh_agreement(zoh_check(velocity_plant(11600.0, 0.145, 1e-5)))
    assert "c2d's numerical route loses digits" in short


def test_step_test_sentence_says_when_the_file_is_the_virtual_rigs(shipped, real_data_dir):
    assert "It is one of the virtual rig's shipped files" in display.step_test(shipped)
    real = Lab.load(DEFAULT_LAB, step_file=real_data_dir / "ROT445.M")
    assert display.step_test(real) == "This lab's step test is ROT445.M, 720 rows sampled every 2 ms."


def test_misfit_names_the_early_share(shipped):
    from labkit.fit import fit_curve

    share = fit_curve(shipped.step, shipped.fit).share_before(0.05)
    text = display.misfit(shipped, 0.05)
    assert display.number(100 * share, "percent").bare in text
    assert text.startswith("Most of the misfit") == (share > 0.5)


# ---------------------------------------------------------------- chapter 7: Part B
from pathlib import Path  # noqa: E402

from labkit import Lab  # noqa: E402

_ROOT = Path(__file__).resolve().parents[1]
_DATA = _ROOT / "data"


def _lab(tmp_path_factory, design: str, part_b: str, name: str) -> Lab:
    path = tmp_path_factory.mktemp(name) / "lab.toml"
    path.write_text(f"""[design]
{design}
sample_time = 0.008
tau = 0.041
gear_ratio = 38.4
[part_a]
run_file = "{_DATA}/A_VIRTUAL.M"
arm_mm = 445
[part_b]
run_file = "{_DATA}/B_VIRTUAL.M"
{part_b}
""", encoding="utf-8")
    return Lab.load(path)


@pytest.fixture(scope="module")
def shipped_b():
    return Lab.load().part_b


@pytest.fixture(scope="module")
def short_b(tmp_path_factory):
    """Part B on the 225 mm arm's step test, least-squares fits."""
    return _lab(tmp_path_factory, f'step_file = "{_DATA}/ROT445.M"\nfit = "lsq"',
                f'step_file = "{_DATA}/ROT225.M"\narm_mm = 225', "short").part_b


def test_the_report_plant_note_only_on_the_reports_arm(shipped_b, short_b):
    note = display.report_plant_note(shipped_b)
    assert note is not None and note.title == "The report's Part B plant"
    # the zero a ZOH plant with the printed pole 0.9253 has (about 0.974; rig-facts), computed, not typed
    assert "0.97445" in note.body and "0.9630" in note.body and "0.1030 s" in note.body
    assert note._repr_markdown_().startswith("```{admonition} The report's Part B plant\n")
    assert display.report_plant_note(short_b) is None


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
    k_row = next(r for r in repeat.rows if r[0] == display.audit_label("k"))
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
    assert display.plant_name(lab) == "the graphical reading of ROT445.M"
    assert display.plant_name(lab.part_b) == "the graphical reading of ROT335.M"
    assert display.plant_name(lab.with_values(A=11667.0, B=0.143)) == "A and B as given"
