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


def test_verdict_is_worded_as_the_book_says_it(shipped_b, given_b):
    no, yes = display.verdict(shipped_b.verdict), display.verdict(given_b.verdict)
    assert no.startswith("The run was not made with this design. ") and "more than the 1.5 %" in no
    assert yes.startswith("The run was made with this design. ") and "within the 1.5 %" in yes
    assert all(r in no for r in shipped_b.verdict.reasons)
    assert "estimated from the run" in display.controller_used(shipped_b)
    assert display.controller_used(given_b) == "The simulations of this chapter therefore run this design's controller."


def test_a_shipped_run_is_called_the_models_output(shipped_b, tmp_path):
    assert "the virtual rig made it" in display.run_source(shipped_b)
    assert "compares the model with itself" in display.replay_gap(shipped_b)
    assert display.number(shipped_b.gap_shares.full_rms_counts, "counts").bare in display.replay_gap(shipped_b)
    edited = tmp_path / "B_EDITED.M"
    data = bytearray((_DATA / "B_VIRTUAL.M").read_bytes())
    data[-10] = ord("9") if data[-10] != ord("9") else ord("8")
    edited.write_bytes(bytes(data))
    part = Part(shipped_b.lab, "B", replace(shipped_b.config, run_file=edited))
    assert display.run_source(part) == "B_EDITED.M is not one of the workbook's virtual-rig files: it is taken to be a measurement on the rig."
    assert "compares the model with itself" not in display.replay_gap(part)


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


def test_the_report_plant_note_only_on_the_reports_arm(shipped_b, short_b):
    note = display.report_plant_note(shipped_b)
    assert note is not None and note.title == "The report's Part B plant"
    # the zero a ZOH plant with the printed pole 0.9253 has (about 0.974; rig-facts), computed, not typed
    assert "0.97445" in note.body and "0.9630" in note.body and "0.1030 s" in note.body
    assert note._repr_markdown_().startswith("```{admonition} The report's Part B plant\n")
    assert display.report_plant_note(short_b) is None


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


def test_arm_range(shipped_b):
    assert display.arm_range(shipped_b) == "Part B's arm, 335 mm, is within the 225–445 mm the virtual rig was calibrated on."


@settings(deadline=None, max_examples=60)
@given(st.lists(st.floats(0.0, 3.0), min_size=4, max_size=4))
def test_the_sweeps_conclusion_names_the_overshoot_it_reported(over):
    """Regression: the conclusion used to read the overshoot of another member (calibrated play, last arm)."""
    grid = tuple(tuple((StepMetrics(0.3, 0.8, o, 0.0, 0.0, 0.0, 100.0),) for o in over[2 * j:2 * j + 2])
                 for j in range(2))
    s = rig.Sweep((225.0, 445.0), (0.0, 1.0), (rig.FULL,), 0.02, 0.0, 0.008, np.zeros(3), np.zeros(3),
                  np.zeros((3, 1, 2, 2)), (grid,))
    text = display.sweep_text(s)
    worst = max(over)  # % of a 100-count step: counts
    if worst >= 0.5:
        assert f"overshooting by {display.number(worst, 'counts')} at most." in text
        assert "without overshooting" not in text
    else:
        assert text.endswith("without overshooting by as much as half a count.")


def test_a_shipped_run_on_another_arm_than_the_lab_says(tmp_path_factory):
    b = _lab(tmp_path_factory, f'step_file = "{_DATA}/ROT445.M"', f'step_file = "{_DATA}/ROT225.M"\narm_mm = 225', "other").part_b
    assert "the report's controller on the 335 mm arm" in display.run_source(b)
    assert "This lab says the run was made on the 225 mm arm" in display.run_source(b)
    gap = display.replay_gap(b)
    assert "compares the model with itself" not in gap and "which the same model made on the 335 mm arm" in gap


def test_the_linear_model_cannot_tell_arms_with_one_plant(tmp_path_factory):
    b = _lab(tmp_path_factory, f'step_file = "{_DATA}/ROT335.M"', f'step_file = "{_DATA}/ROT335.M"\narm_mm = 335', "same").part_b
    text = display.arm_text(b)
    assert text.startswith("In the linear model Part B's plant is the design plant, so the model cannot tell the arms apart")
    assert "That is the design's own fit" in display.arm_plant_text(b)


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
    assert "there Part B's arm is faster" in text  # its plant is close to the one the run's controller was made for
    assert "it is the clip that puts Part B's arm behind on the other steps" in text


def test_equal_rise_times_as_shown_are_a_tie_not_a_win():
    def m(rise):
        return StepMetrics(rise, 0.5, 0.0, 0.0, 0.0, 0.0, 512.0)

    a, b = m(0.36024), m(0.35991)  # both show as 360 ms
    assert display._faster(a, b) is None and display._faster(m(0.3605), m(0.3594)) is True
    assert display._ties([(a, b, 0, 0), (m(0.5), m(0.4), 1, 1)]) == " (and as fast, to the digits shown, on 1)"


def test_step_table_writes_an_invisible_overshoot_as_zero():
    """A linear model at the breakaway gain overshoots by rounding alone (1.9 × 10⁻¹¹ %): that is no overshoot."""
    rows = display.step_table({"linear": [StepMetrics(0.28, 0.49, 1.89e-11, 0.0, 0.0, 0.0, 3072.0)],
                               "run": [StepMetrics(0.52, 0.87, 0.049, 1.0, 0.0, 0.0, 3072.0)]}).rows
    assert rows[0][4] == "0" and rows[1][4] == "0.049"
