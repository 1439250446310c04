"""labkit.display for chapters 6 and 7: the tables show the facts they are given, in the book's formats.

The facts themselves are tested where they are computed (tests/test_compare.py, test_verdict.py,
test_identify.py, test_sim.py, test_part_facts.py); here, that each table carries them cell for
cell: the steps paired by time, a step comparison's groups, a pole's role, a share's sign.
"""

from __future__ import annotations

import numpy as np
import pytest

from labkit import Lab, display
from labkit.compare import compare_steps
from labkit.metrics import StepMetrics
from labkit.rig import Switches
from labkit.sim import LoopPoles

NAMES = Switches.names()
WORDS = {"slower": "slower", "faster": "faster", "tied": "tied"}


def step(t, r0, r1, rise, settle=None, overshoot=0.0, error=-0.2):
    return StepMetrics(rise_time_s=rise, settling_time_s=settle, overshoot_pct=overshoot,
                       steady_state_error_counts=error, t_step_s=t, setpoint_from_counts=r0, setpoint_to_counts=r1)


@pytest.fixture(scope="module")
def shipped(configured_lab):
    return configured_lab


def test_step_table_pairs_steps_by_time_not_by_place():
    signals = {"experiment": [step(0.0, 0, 3072, 0.3), step(3.2, 3072, 1024, 0.2)],
               "model": [step(3.2, 3072, 1024, 0.25)]}  # the model misses the first step
    rows = display.step_table(signals).rows
    assert rows[0][:3] == ("0 → 3072", "experiment", "300")
    assert rows[1][:3] == ("0 → 3072", "model", "–")
    assert rows[3][:3] == ("3072 → 1024", "model", "250")
    assert all(r[5] == "0" for r in rows if r[5] != "–")  # -0.2 rounds to 0, never "-0"
    assert display.step_table(signals, header=tuple("abcdef")).header == tuple("abcdef")


def test_step_table_writes_an_overshoot_under_half_a_count_as_zero():
    """A linear model at the breakaway gain overshoots by rounding alone (1.9 × 10⁻¹¹ %): that is no overshoot."""
    rows = display.step_table({"linear": [step(0.0, 0.0, 3072.0, 0.28, 0.49, 1.89e-11, 0.0)],
                               "run": [step(0.0, 0.0, 3072.0, 0.52, 0.87, 0.049, 1.0)]}).rows
    assert rows[0][4] == "0" and rows[1][4] == "0.049"  # 0.049 % of 3072 counts is 1.5 counts


@pytest.mark.parametrize(("values", "text"), [([0.354, 0.518, 0.43], "354–518 ms"), ([0.311, 0.3112], "311 ms"),
                                              ([], "–")])
def test_a_span_is_written_once_when_both_ends_show_the_same(values, text):
    assert display.span(values) == text


def test_the_run_check_table_gives_units_and_dashes_until_the_run_is_recorded(shipped, lab_toml, shipped_sections):
    t = display.run_check_table(shipped.part_a, ("", "lab", "file", "agree"))
    assert t.rows == (("sample time", "8 ms", "8 ms", "yes"), ("set points", "INPUT.TXT", "same", "yes"),
                      ("arm", "445 mm", "445 mm", "yes"))
    lab = lab_toml(**shipped_sections(part_a={"run_file": "A_MINE.M"}))  # a run not recorded yet
    t = display.run_check_table(Lab.load(lab).part_a)
    assert [r[2:] for r in t.rows] == [("–", "–")] * 3 and t.rows[0][1] == "8 ms"


def test_the_law_table_writes_each_number_with_its_own_decimals(shipped):
    diffs = shipped.part_a.law_difference
    t = display.law_table(diffs, ("", "design", "run", "difference", "off"))
    assert [r[0] for r in t.rows] == ["$a_2$", "$c_0$", "$c_1$", "$2K$"]
    c0 = next(d for d in diffs if d.name == "c0")
    assert t.rows[1][1] == display.number(c0.design, "c0").bare
    # the standard error with c0's five decimals, not in powers of ten
    assert t.rows[1][2] == f"{display.number(c0.identified, 'c0').bare} ± {c0.stderr:.5f}"
    assert [r[4] for r in t.rows] == ["yes" if d.off else "no" for d in diffs]


def test_the_pole_table_gives_each_pole_once_with_its_role():
    lp = LoopPoles(poles=(complex(0.95, 0.02), complex(0.95, -0.02), 0.9095, 0.9095, 0.0021),
                   zeros=(0.9094, 0.0), T_s=0.008)
    t = display.pole_table({"loop": lp}, tuple("abcdef"), {"dominant": "D", "dipole": "d", "fast": "f", "other": "o"})
    rows = {r[1]: r for r in t.rows}
    assert set(rows) == {"0.95000 ± 0.02000j", "0.90950 (twice)", "0.00210"}
    assert rows["0.95000 ± 0.02000j"][3] != "–" and rows["0.90950 (twice)"][3] == "–"  # damping only for a pair
    assert rows["0.00210"][5] == "f" and rows["0.00210"][4] == "–"   # a fast pole: no dipole zero shown
    assert [r[5] for r in t.rows].count("D") == 1


def test_the_arm_table_shows_each_steps_group_in_rise_and_settling():
    a = [step(0.0, 0, 3072, 0.530, 0.911), step(3.2, 3072, 1024, 0.469, 0.832)]
    b = [step(0.0, 0, 3072, 0.518, 0.863), step(3.2, 3072, 1024, 0.474, 0.840)]
    c = compare_steps(a, b, resolution_s=0.008)
    t = display.arm_table(c, tuple("abcdef"), WORDS, limits=((0.208, 0.064), (0.160, 0.032)))
    assert t.rows[0] == ("0 → 3072", "208", "160", "530 / 911", "518 / 863", "faster, faster")
    assert t.rows[1][-1] == "tied, slower"  # 5 ms later: under one sample; 8 ms later: one sample, slower
    t = display.clip_table([c, c], tuple("abcdefg"), WORDS)
    assert t.rows[1] == ("3072 → 1024", "469 / 832", "474 / 840", "tied, slower", "469 / 832", "474 / 840",
                         "tied, slower")


def _gaps(linear, full, alone):
    from labkit.rig import GapShares

    alone = dict(zip(NAMES, alone))
    gap = linear - full
    share = {n: (linear - a) / gap if gap != 0 else float("nan") for n, a in alone.items()}
    return GapShares(names=NAMES, linear_rms_counts=linear, full_rms_counts=full, alone_rms_counts=alone,
                     share=share, without_rms_counts={n: full + i for i, n in enumerate(NAMES)},
                     full_output_counts=np.zeros(3), slip_phase_counts=0.0)


def test_gap_table_signs_and_order():
    gs = _gaps(276.0, 4.6, [20.0, 279.4, 276.8, 273.3, 275.9, 275.9, 275.8, 279.9])
    labels = {n: n.upper() for n in NAMES}
    t = display.gap_table(gs, labels, tuple("abcd"), ("all off", "all on"))
    assert t.rows[0][0] == "all off" and t.rows[-1][:3] == ("all on", "4.6", "+100.0")
    assert [r[0] for r in t.rows[1:-1]] == [labels[n] for n in gs.order]
    shares = [float(r[2]) for r in t.rows[1:-1]]
    assert shares == sorted(shares, reverse=True) and min(shares) < 0
    assert not any(r[2] in ("-0.0", "+0.0") for r in t.rows)
    none = _gaps(10.0, 12.0, [11.0] * 8)
    assert all(r[2] == "–" for r in display.gap_table(none, labels, tuple("abcd"), ("x", "y")).rows)


def test_arm_plant_shows_the_arms_own_numbers(shipped):
    part = shipped.part_b
    tex = display.arm_plant(part).latex
    p = part.plant
    assert tex.startswith("G_{v,B}(z) = ")
    for x, kind in ((p.gv, "g"), (p.z1, "z1"), (p.a, "a")):
        assert display.number(x, kind).latex in tex
    assert display.number(part.design_plant.a, "a").latex in display.arm_plant(part, design=True).latex


def test_whole_counts_in_a_table_take_the_minus_sign_of_the_equations():
    rows = display.step_table({"run": [step(0.0, 0.0, -1024.0, 0.3, error=-1.4)]}).rows
    assert rows[0][0] == "0 → \u22121024" and rows[0][5] == "\u22121"
    assert display.step_table({"run": [step(0.0, 0.0, 5.0, 0.3, error=-0.4)]}).rows[0][5] == "0"


