"""labkit.display: one format per quantity, equations from the design's own numbers, tables, figures."""

from __future__ import annotations

import math
import re

import control
import numpy as np
import pytest
from hypothesis import example, given, settings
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
from dataclasses import replace  # noqa: E402
from pathlib import Path  # noqa: E402

from labkit import Lab, rig  # noqa: E402
from labkit.lab import Part  # noqa: E402
from labkit.metrics import overshoot_counts  # noqa: E402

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
def given_b(tmp_path_factory):
    """The report's plant given as A and B: B_VIRTUAL.M was made with exactly that design."""
    return _lab(tmp_path_factory, "A = 11667\nB = 0.143", f'step_file = "{_DATA}/ROT335.M"\narm_mm = 335', "given").part_b


@pytest.fixture(scope="module")
def short_b(tmp_path_factory):
    """Part B on the 225 mm arm's step test, least-squares fits."""
    return _lab(tmp_path_factory, f'step_file = "{_DATA}/ROT445.M"\nfit = "lsq"',
                f'step_file = "{_DATA}/ROT225.M"\narm_mm = 225', "short").part_b


def test_the_verdict_note_of_part_b_says_which_controller_the_simulations_run(shipped_b, given_b):
    no, yes = display.verdict_note(shipped_b), display.verdict_note(given_b)
    assert no.startswith("**The run was not made with this design.**\n\n- ") and "more than the 1.5 %" in no
    assert yes.startswith("**The run was made with this design.**\n\n- ") and "within the 1.5 %" in yes
    assert all(f"- {r}" in no for r in shipped_b.verdict.reasons)
    assert f"identified from the run itself ($c_0$ = {display.number(shipped_b.controller.c0, 'c0')}" in no
    assert shipped_b.controller == shipped_b.identification.controller()
    assert f"design's own controller ($c_0$ = {display.number(given_b.lab.controller.c0, 'c0')}" in yes
    # K's format carries its unit: written once (it read "221.36 1/s 1/s")
    assert f"$2K$ = {display.number(given_b.lab.controller.two_K, 'K')})." in yes
    assert f"$2K$ = {display.number(shipped_b.controller.two_K, 'K')})" in no
    assert "1/s 1/s" not in no + yes


def test_a_shipped_part_b_run_is_the_models_output_and_an_edited_copy_a_measurement(shipped_b, tmp_path):
    fid = rig.fidelity()
    origin = display.run_origin(shipped_b, fid)
    assert "the model's output, not a measurement" in origin
    assert "The virtual rig made it on the 335 mm arm with the controller of the report's design" in origin
    assert "This lab says" not in origin  # the lab's arm is the one that made the file
    note = display.replay_note(shipped_b, fid, "B_MORRIS.M")
    assert "compares the model with itself" in note
    assert f"to {display.number(fid.runs['B_MORRIS.M'].replay_rms_counts, 'counts')} RMS" in note
    edited = tmp_path / "B_EDITED.M"
    data = bytearray((_DATA / "B_VIRTUAL.M").read_bytes())
    data[-10] = ord("9") if data[-10] != ord("9") else ord("8")
    edited.write_bytes(bytes(data))
    part = Part(shipped_b.lab, "B", replace(shipped_b.config, run_file=edited))
    assert display.run_origin(part, fid) == ("It is not one of the virtual rig's shipped files, so the chapter treats it "
                                             "as a measurement.")
    note = display.replay_note(part, fid, "B_MORRIS.M")
    assert "compares the model with itself" not in note and note.startswith("Both distances are to a measured run")


def test_arm_plant_shows_the_arms_own_numbers(shipped_b, short_b):
    tex = display.arm_plant(shipped_b).latex
    p = shipped_b.plant
    assert tex.startswith("G_{v,B}(z) = ")
    for x, kind in ((p.gv, "g"), (p.z1, "z1"), (p.a, "a")):
        assert display.number(x, kind).latex in tex
    assert display.arm_plant(shipped_b, design=True).latex.startswith("G_v(z) = ")
    assert display.number(shipped_b.design_plant.a, "a").latex in display.arm_plant(shipped_b, design=True).latex
    assert "least-squares method" in display.arm_plant_text(short_b)
    assert "design's own fit" not in display.arm_plant_text(short_b)


def test_overshoot_is_never_a_zero_percentage():
    def m(pct, size=512.0):
        return StepMetrics(0.1, 0.2, pct, 0.0, 0.0, 0.0, size)

    assert display.overshoot([m(0.0), m(0.05)]) == "does not overshoot by as much as half a count"  # 0.26 counts
    text = display.overshoot([m(0.0), m(0.22, 3072.0), m(0.3)])
    assert text == "overshoots by up to 0.22 % (6.8 counts, step 0 → 3072)"
    assert not re.search(r"\b0\.0 %", text)


def test_arm_text_agrees_with_its_table(shipped_b):
    t = display.arm_table(shipped_b)
    faster = sum(float(row[4]) < float(row[3]) for row in t.rows)
    assert all(float(row[4]) != float(row[3]) for row in t.rows)  # no tie here
    text = display.arm_text(shipped_b)
    assert f"rises faster than Part A's on {faster} of the {len(t.rows)} steps" in text
    limits_b = [float(row[2]) for row in t.rows]
    fast_rows = [float(row[2]) for row in t.rows if float(row[4]) < float(row[3])]
    slow_rows = [float(row[2]) for row in t.rows if float(row[4]) >= float(row[3])]
    assert min(fast_rows) > max(slow_rows) and "Those are the steps on which its drive sits longest" in text
    assert len(limits_b) == 5
    # the virtual rig: ahead with the clip on some steps, on none without it
    assert "on no step without it" in text and "it is the clip that puts Part B's arm ahead on those steps" in text


def test_clip_table_pairs_both_arms_with_and_without_the_clip(shipped_b):
    t = display.clip_table(shipped_b)
    assert t.header == ("step (counts)", "445 mm, with clip (ms)", "335 mm, with clip (ms)",
                        "445 mm, without clip (ms)", "335 mm, without clip (ms)")
    c = shipped_b.clip_check
    no_clip = c.switches[1]
    assert t.rows[0][4] == display.number(c.measures(335, switches=no_clip)[0].rise_time_s, "time_ms").bare


def test_rise_against_linear_says_what_the_step_table_shows(shipped_b):
    text = display.rise_against_linear(shipped_b)
    exp = [m.rise_time_s for m in shipped_b.steps.experiment]
    lin = [m.rise_time_s for m in shipped_b.steps.linear]
    assert all(e > m for e, m in zip(exp, lin))
    assert text.startswith("The run rises more slowly than the linear model on Part B's plant on every step")
    assert display.number(max(exp), "time_ms").bare in text


def test_pole_table_rows(given_b, shipped_b):
    t = display.pole_table(given_b)
    assert t.rows[0][1].endswith("(twice)") and t.rows[0][3:] == ("–", "–")  # the breakaway double pole
    assert "±" in display.pole_table(shipped_b).rows[1][1]


def _sweep(settle, over):
    """A two-member Sweep from given step measures (settling s or None, overshoot %)."""
    arms = tuple((StepMetrics(0.3, s, o, 1.0, 0.0, 0.0, 1000.0),) for s, o in zip(settle, over))
    n = len(settle)
    return rig.Sweep(tuple(float(225 + 100 * k) for k in range(n)), (1.0,), (rig.FULL,), 0.02, 0.0, 0.008,
                     np.zeros(3), np.zeros(3), np.zeros((3, 1, 1, n)), ((arms,),))


def test_sweep_text_follows_the_numbers():
    ok = display.sweep_text(_sweep((0.8, 0.9), (0.0, 0.0)))
    assert ok.startswith("Every one of the 2 runs settles") and "No run overshoots by as much as half a count" in ok
    assert "brings every one of the 225–325 mm arms to rest" in ok
    bad = display.sweep_text(_sweep((0.8, None), (0.0, 1.2)))
    assert bad.startswith("1 of the 2 runs do not settle") and "does not bring every one" in bad
    assert "The largest overshoot is 12 counts, 1.2 % of the step 0 → 1000 (325 mm arm, 1 × the calibrated play)" in bad


def test_sweep_text_of_the_shipped_lab(shipped_b):
    s = shipped_b.robustness
    text = display.sweep_text(s)
    worst = np.max(s.overshoot_counts[0])
    assert f"Every one of the {s.n_runs} runs" in text
    assert f"overshooting by {display.number(worst, 'counts')} at most" in text
    assert worst == max(overshoot_counts(m) for row in s.steps[0] for ms in row for m in ms)


def test_arm_range_says_whether_the_arm_is_one_the_rig_was_calibrated_on(shipped_b):
    import dataclasses

    assert display.arm_range(shipped_b) == "Part B's arm, 335 mm, is within the 225–445 mm the virtual rig was calibrated on."
    a = shipped_b.other
    assert display.arm_range(a) == "Part A's arm, 445 mm, is within the 225–445 mm the virtual rig was calibrated on."
    for arm in (500.0, 200.0):
        outside = dataclasses.replace(a, config=dataclasses.replace(a.config, arm_mm=arm))
        assert display.arm_range(outside) == (
            f"Part A's arm, {arm:.0f} mm, is outside the 225–445 mm the virtual rig was calibrated on: there the model "
            "extrapolates, and its results are less certain.")


@settings(deadline=None, max_examples=60)
@given(st.lists(st.floats(0.0, 3.0), min_size=4, max_size=4))
@example([0.0, 0.0, 0.0, 0.995])  # a worst case on a rounding edge (found by hypothesis)
def test_the_sweeps_conclusion_names_the_overshoot_it_reported(over):
    """Regression: the conclusion used to read the overshoot of another member (calibrated play, last arm)."""
    grid = tuple(tuple((StepMetrics(0.3, 0.8, o, 0.0, 0.0, 0.0, 100.0),) for o in over[2 * j:2 * j + 2])
                 for j in range(2))
    s = rig.Sweep((225.0, 445.0), (0.0, 1.0), (rig.FULL,), 0.02, 0.0, 0.008, np.zeros(3), np.zeros(3),
                  np.zeros((3, 1, 2, 2)), (grid,))
    text = display.sweep_text(s)
    worst = float(s.overshoot_counts.max())  # the sweep's own figure, counts
    assert worst == pytest.approx(max(over), rel=1e-12)  # % of a 100-count step is counts
    if worst >= 0.5:
        assert f"overshooting by {display.number(worst, 'counts')} at most." in text
        assert "without overshooting" not in text
    else:
        assert text.endswith("without overshooting by as much as half a count.")


def test_a_shipped_run_on_another_arm_than_the_lab_says(tmp_path_factory):
    b = _lab(tmp_path_factory, f'step_file = "{_DATA}/ROT445.M"', f'step_file = "{_DATA}/ROT225.M"\narm_mm = 225', "other").part_b
    fid = rig.fidelity()
    origin = display.run_origin(b, fid)
    assert "The virtual rig made it on the 335 mm arm with the controller of the report's design" in origin
    assert "This lab says the run was made on the 225 mm arm: the virtual rig below runs on that arm" in origin
    note = display.replay_note(b, fid, "B_MORRIS.M")
    assert "compares the model with itself" not in note
    assert ("The run is the virtual rig's own output on the 335 mm arm, and the virtual rig here runs on the 225 mm "
            "arm: its distance to the run is what the arm length alone changes in the model") in note


def test_the_linear_model_cannot_tell_arms_with_one_plant(tmp_path_factory):
    b = _lab(tmp_path_factory, f'step_file = "{_DATA}/ROT335.M"', f'step_file = "{_DATA}/ROT335.M"\narm_mm = 335', "same").part_b
    text = display.arm_text(b)
    assert text.startswith("In the linear model Part B's plant is the design plant, so the model cannot tell the arms apart")
    assert "That is the design's own fit" in display.arm_plant_text(b)


def test_arm_text_when_part_a_has_a_step_test_of_its_own(tmp_path_factory):
    """The design fitted to the 225 mm arm, Part A on 445 mm with its own step test: the design plant is not Part A's."""
    path = tmp_path_factory.mktemp("own_a") / "lab.toml"
    path.write_text(f"""[design]
step_file = "{_DATA}/ROT225.M"
sample_time = 0.008
tau = 0.041
gear_ratio = 38.4
[part_a]
run_file = "{_DATA}/A_VIRTUAL.M"
step_file = "{_DATA}/ROT445.M"
arm_mm = 445
[part_b]
run_file = "{_DATA}/B_VIRTUAL.M"
step_file = "{_DATA}/ROT335.M"
arm_mm = 335
""", encoding="utf-8")
    text = display.arm_text(Lab.load(path).part_b)
    assert ("The design plant is the graphical reading of ROT225.M, not a model of Part A's arm, so this compares "
            "Part B's arm with the design's, not with Part A's.") in text
    assert "there Part B's plant gives the " in text
    assert "there Part B's arm is" not in text


def test_arm_text_when_part_b_is_the_longer_arm(tmp_path_factory):
    """The shipped runs the other way round: Part B on the 445 mm arm, Part A on the 335 mm one."""
    path = tmp_path_factory.mktemp("swapped") / "lab.toml"
    path.write_text(f"""[design]
step_file = "{_DATA}/ROT335.M"
sample_time = 0.005
tau = 0.030
gear_ratio = 38.4
fit = "lsq"
[part_a]
run_file = "{_DATA}/B_VIRTUAL.M"
arm_mm = 335
[part_b]
run_file = "{_DATA}/A_VIRTUAL.M"
step_file = "{_DATA}/ROT445.M"
arm_mm = 445
""", encoding="utf-8")
    b = Lab.load(path).part_b
    t = display.arm_table(b)
    text = display.arm_text(b)
    fast = [float(r[2]) for r in t.rows if float(r[4]) < float(r[3])]
    slow = [float(r[2]) for r in t.rows if float(r[4]) >= float(r[3])]
    assert max(fast) < min(slow)  # the heavier arm is ahead only where its drive is least at the limit
    assert f"on {len(fast)} of the 5 steps" in text and "Those are the steps on which its drive sits least" in text
    assert "there Part B's arm is faster than Part A's, whose plant is the design plant." in text  # its plant is close to the one the run's controller was made for
    assert "it is the clip that puts Part B's arm behind on the other steps" in text


def test_equal_rise_times_as_shown_are_a_tie_not_a_win():
    def m(rise):
        return StepMetrics(rise, 0.5, 0.0, 0.0, 0.0, 0.0, 512.0)

    a, b = m(0.36024), m(0.35991)  # both show as 360 ms
    assert display.rises_faster(a, b) is None and display.rises_faster(m(0.3605), m(0.3594)) is True
    assert display.rises_faster(m(None), b) is None
    assert display.ties([(a, b, 0, 0), (m(0.5), m(0.4), 1, 1)]) == " (and as fast, to the digits shown, on 1)"


def test_step_table_writes_an_invisible_overshoot_as_zero():
    """A linear model at the breakaway gain overshoots by rounding alone (1.9 × 10⁻¹¹ %): that is no overshoot."""
    rows = display.step_table({"linear": [StepMetrics(0.28, 0.49, 1.89e-11, 0.0, 0.0, 0.0, 3072.0)],
                               "run": [StepMetrics(0.52, 0.87, 0.049, 1.0, 0.0, 0.0, 3072.0)]}).rows
    assert rows[0][4] == "0" and rows[1][4] == "0.049"


# --- listings, and the plant's name (chapter 8-9's tests are in test_display_report.py)
from labkit import Lab as _Lab  # noqa: E402


def test_listing_fences_are_longer_than_any_run_of_backticks():
    shown = display.listing("a ```` b", "toml")._repr_markdown_()
    assert shown.startswith("`````toml\n") and shown.endswith("\n`````")


def test_plant_name_says_fit_and_file_or_given():
    lab = _Lab.load()
    assert display.plant_name(lab) == "the graphical reading of ROT445.M"
    assert display.plant_name(lab.part_b) == "the graphical reading of ROT335.M"
    assert display.plant_name(lab.with_values(A=11667.0, B=0.143)) == "A and B as given"


# ---------------------------------------------------------------- chapter 6: Part A
from labkit.rig import GapShares, Switches  # noqa: E402

SWITCHES = Switches.names()


def _gaps(linear, full, alone, without=None) -> GapShares:
    """A GapShares with these RMS figures; the shares follow from them as gap_shares computes them."""
    alone = dict(zip(SWITCHES, alone))
    gap = linear - full
    share = {n: (linear - a) / gap if gap != 0 else float("nan") for n, a in alone.items()}
    without = dict(zip(SWITCHES, without or [full + i for i in range(len(SWITCHES))]))
    return GapShares(SWITCHES, linear, full, alone, share, without, np.zeros(3), 0.0)


def _steps(rises, errors=None, overshoots=None, t0=0.0):
    n = len(rises)
    errors = errors or [0.0] * n
    overshoots = overshoots or [0.0] * n
    return [StepMetrics(rise_time_s=r, settling_time_s=None, overshoot_pct=o, steady_state_error_counts=e,
                        t_step_s=t0 + 3.2 * i, setpoint_from_counts=0.0 if i % 2 else 2048.0,
                        setpoint_to_counts=2048.0 if i % 2 else 0.0)
            for i, (r, e, o) in enumerate(zip(rises, errors, overshoots))]


def test_a_simulations_noise_overshoot_is_shown_as_zero():
    # the linear simulation's 1.9e-11 % (a 6e-13-count overshoot) was shown as "1.890 × 10⁻¹¹"
    noise, one_count = _steps([0.3, 0.3], overshoots=[1.89e-11, 100.0 / 2048.0])
    assert display.step_overshoot(noise).bare == "0"
    assert display.step_overshoot(one_count).bare == "0.049"
    rows = display.step_table({"linear simulation": [noise]}).rows
    assert rows[0][4] == "0"


@settings(deadline=None, max_examples=200)
@given(st.lists(st.tuples(st.floats(0.05, 2.0), st.floats(0.05, 2.0) | st.none(), st.integers(-3, 3),
                          st.sampled_from([0.0, 100.0 / 2048.0, 0.5])), min_size=1, max_size=6))
def test_the_step_sentences_say_what_the_table_shows(rows):
    run = _steps([r[0] for r in rows], errors=[float(r[2]) for r in rows], overshoots=[r[3] for r in rows])
    lin = _steps([r[1] for r in rows])
    text = display.compare_steps(run, lin, run)
    ratios = [a / b for a, b, *_ in rows if b is not None]
    worst = max(abs(r[2]) for r in rows)
    if worst == 0:
        assert "exactly on its set point" in text
    else:
        assert f"within {worst} count{'s' if worst > 1 else ''} of its set point" in text
    assert ("never overshoots" in text) == all(r[3] == 0.0 for r in rows)
    assert "0.0 %" not in text and " -0" not in text and "within 0 " not in text
    slower_everywhere = bool(ratios) and all(r > 1.005 for r in ratios)
    assert ("the run rises more slowly than the linear simulation:" in text) == slower_everywhere
    if ratios:
        lo, hi = display.number(min(ratios), "ratio"), display.number(max(ratios), "ratio")
        assert (f"{lo} to {hi} times" in text) or (lo.bare == hi.bare and f"{lo} times" in text)
    rise = text.split(". ")[2] if ratios else ""
    assert ("where both have a rise time" in rise) == (bool(ratios) and len(ratios) < len(rows))
    assert " on 0" not in text
    assert "The virtual rig's rise times equal the run's on every step." in text  # the model given here is the run


def test_gap_table_signs_and_order():
    gs = _gaps(276.0, 4.6, [20.0, 279.4, 276.8, 273.3, 275.9, 275.9, 275.8, 279.9])
    t = display.gap_table(gs)
    assert t.rows[0][0] == "none: the linear model" and t.rows[-1][:3] == ("all: the full model", "4.6", "+100.0")
    labels = [r[0] for r in t.rows[1:-1]]
    assert labels[0] == display.SWITCH_LABELS["saturation"] and labels[-1] == display.SWITCH_LABELS["encoder_slip"]
    shares = [float(r[2]) for r in t.rows[1:-1]]
    assert shares == sorted(shares, reverse=True) and min(shares) < 0
    assert not any(r[2] in ("-0.0", "+0.0") for r in t.rows)
    text = display.gap_summary(gs)
    assert text.startswith("Saturation at ±126 PWM alone closes 94.3 % of the gap.")
    assert "more than 1.4 % of the gap (the largest of them: encoder count loss)" in text


def test_gap_sentences_for_shares_past_the_whole_gap_and_for_no_gap():
    over = _gaps(243.3, 59.2, [41.6, 247.0, 244.6, 240.6, 243.3, 243.4, 243.3, 247.5])
    assert "more than all of them together" in display.gap_summary(over)
    none = _gaps(10.0, 12.0, [11.0] * 8)
    assert all(r[2] == "–" for r in display.gap_table(none).rows)
    assert "no closer to the run than the linear model (12 counts against 10 counts RMS)" in display.gap_summary(none)


@pytest.fixture(scope="module")
def shipped_lab():
    from labkit import Lab

    return Lab.load()


def test_the_verdict_is_worded_exactly_and_names_the_controller_used(shipped_lab):
    from labkit import Lab

    text = display.verdict_note(shipped_lab.part_a)  # the book's fit: c0 2.3 % above the report's, which made the run
    assert text.startswith("**The run was not made with this design.**\n\n- ")
    ident = shipped_lab.part_a.identification
    assert f"identified from the run itself ($c_0$ = {display.number(ident.c0, 'c0')} V per rad/s" in text
    report = Lab.load(A=11667, B=0.143)
    made = display.verdict_note(report.part_a)
    assert made.startswith("**The run was made with this design.**")
    assert f"design's own controller ($c_0$ = {display.number(report.controller.c0, 'c0')}" in made
    assert all(f"- {r}" in made for r in report.part_a.verdict.reasons)


def test_the_shipped_run_is_called_the_models_output_and_a_copy_edited_a_measurement(shipped_lab, tmp_path):
    from labkit import Lab, rig

    fid = rig.fidelity()
    part = shipped_lab.part_a
    assert "the model's output, not a measurement" in display.run_origin(part, fid)
    note = display.replay_note(part, fid, "A_MORRIS.M")
    real = fid.runs["A_MORRIS.M"]
    assert "compares the model with itself" in note
    assert f"to {display.number(real.replay_rms_counts, 'counts')} RMS" in note
    share = display.Number(real.share["saturation"], display.SHARE).magnitude
    assert f"{display.SWITCH_LABELS['saturation']} alone closes {share}" in display.gap_note(part, fid, "A_MORRIS.M")
    data = bytearray(part.config.run_file.read_bytes())
    i = data.rindex(b" 0 ")  # one drive of 0 PWM at rest becomes 0 too, written differently: bytes differ
    data[i:i + 3] = b" -0"
    (tmp_path / "A_EDITED.M").write_bytes(bytes(data))
    lab_toml = shipped_lab.config.path.read_text(encoding="utf-8")
    lab_toml = lab_toml.replace('"A_VIRTUAL.M"', f'"{tmp_path / "A_EDITED.M"}"')
    (tmp_path / "lab.toml").write_text(lab_toml.replace('"ROT', f'"{shipped_lab.config.path.parent}/ROT')
                                       .replace('"B_VIRTUAL', f'"{shipped_lab.config.path.parent}/B_VIRTUAL'))
    edited = Lab.load(tmp_path / "lab.toml").part_a
    assert "treats it as a measurement" in display.run_origin(edited, fid)
    assert "Both distances are to a measured run" in display.replay_note(edited, fid, "A_MORRIS.M")
    assert display.gap_note(edited, fid, "A_MORRIS.M") == ""


def test_the_drive_limit_note_quotes_the_linear_controllers_first_drive(shipped_lab):
    from labkit.units import RAD_PER_COUNT, VOLT_LIMIT

    part = shipped_lab.part_a
    c = part.controller
    first = c.c0 * RAD_PER_COUNT * c.two_K * 3072.0  # m(0) = c0·e(0): the 3072-count step from rest
    assert part.linear_peak_volts == pytest.approx(first, rel=1e-9)
    text = display.drive_limit_note(part)
    assert f"asks for up to {display.number(first, 'volts')}" in text
    assert display.number(VOLT_LIMIT, "volts").bare in text
    assert "that is the saturation share" in text


def test_the_gap_sentences_name_what_the_full_model_would_be_better_without():
    gs = _gaps(243.3, 59.2, [41.6, 247.0, 244.6, 240.6, 243.3, 243.4, 243.3, 247.5],
               without=[249.4, 58.7, 59.0, 46.9, 60.1, 59.5, 60.4, 55.8])
    text = display.gap_summary(gs)
    assert ("those whose absence costs most are saturation at ±126 PWM (249 counts without it), "
            "coefficient rounding (60 counts) and whole counts and PWM (60 counts), against 59 counts") in text
    assert text.endswith("Without friction (47 counts) or encoder count loss (56 counts), "
                         "though, the full model would come closer to this run than it does.")
    # 58.7 and 59.0 show as 59, as the full model does: in neither list
    assert "backlash" not in text.split("No other")[1] and "compliance" not in text.split("No other")[1]
