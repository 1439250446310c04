"""labkit.display: one format per quantity, equations from the design's own numbers, tables, figures."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from labkit import display
from labkit.metrics import StepMetrics


# ---------------------------------------------------------------- tables (the formatters of numbers, equations,
# tables, the plant and the loops are tested in tests/test_display_design.py)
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


# --- chapters 0-2: the lab's files, the rig's scales, the step fit and the discretisation
from pathlib import Path  # noqa: E402

from labkit.config import DEFAULT_LAB  # noqa: E402
from labkit.lab import Lab  # noqa: E402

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
