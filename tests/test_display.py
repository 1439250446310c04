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
    assert display.step_overshoot(noise).bare == "0.0"
    assert display.step_overshoot(one_count).bare == "0.049"
    rows = display.step_table({"linear simulation": [noise]}).rows
    assert rows[0][4] == "0.0"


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


def test_an_arm_outside_the_calibrated_lengths_is_said_on_the_page(shipped_lab):
    import dataclasses

    part = shipped_lab.part_a
    assert display.arm_note(part) == ""
    longer = dataclasses.replace(part, config=dataclasses.replace(part.config, arm_mm=500.0))
    assert display.arm_note(longer).startswith("The arm of this run, 500 mm, lies outside the 225–445 mm")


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
