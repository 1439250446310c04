"""What chapters 6 and 7 read their lab with: the ran design's table and sentence, a value to its standard
error, a comparison's tally and sides, a rival design in view, each non-ideality alone on a step.

Facts, not prose: a number written to the decimal its error allows, the rig's 2K as twice the K it writes,
a comparison's sides from its groups, the report's plant told apart from the shipped lab's design (issue 21:
the shipped runs, made with it, were "not made" with a c0 2.3 % away), and the virtual rig with every
non-ideality off a linear loop, whose rise time is the same on every step.
"""

from __future__ import annotations

import pytest

from labkit import Lab, display
from labkit.compare import compare_steps
from labkit.display.runs import with_error
from labkit.metrics import StepMetrics
from labkit.ran_design import DesignDifference


def Diff(key, lab, ran, stderr, differs):   # a ran design's number against the lab file's, by keyword
    return DesignDifference(key=key, lab=lab, ran=ran, stderr=stderr, differs=differs)


def step(t, r0, r1, rise, settle):
    return StepMetrics(rise_time_s=rise, settling_time_s=settle, overshoot_pct=0.0, steady_state_error_counts=0.0,
                       t_step_s=t, setpoint_from_counts=r0, setpoint_to_counts=r1)


@pytest.mark.parametrize(("x", "se", "kind", "written"), [
    (0.1096997, 0.00044, "B", "0.1097 ± 0.0004 s"),       # to the error's first figure
    (11933.06, 393.2, "A", "11900 ± 400 counts/s/V"),     # tens and hundreds too
    (0.046468, 0.00158, "tau", "46 ± 2 ms"),              # in the quantity's unit (ms for τ)
    (95.5569, 0.18, "K", "95.6 ± 0.2 1/s"),
    (0.008, 0.0, "T", "8 ms"),                            # exact: as the book writes it
])
def test_a_value_is_written_to_its_standard_error(x, se, kind, written):
    assert str(with_error(x, se, kind)) == written


def test_the_ran_design_is_named_by_the_numbers_that_differ():
    diffs = (Diff("A", 11686.0, 11933.1, 393.2, False), Diff("B", 0.1039, 0.1097, 0.00044, True),
             Diff("tau", 0.048, 0.0465, 0.0016, False), Diff("sample_time", 0.008, 0.008, 0.0, False),
             Diff("K", 95.8755, 95.557, 0.18, False))
    assert str(display.design_values(diffs)) == "B = 0.1097 s"
    assert str(display.design_values(diffs, side="lab")) == "0.1039 s"
    assert str(display.design_values(diffs, errors=True)) == "B = 0.1097 ± 0.0004 s"
    assert display.design_values(()) == ""
    rows = display.design_table(diffs, ("", "lab file", "the rig ran", "difference (%)", "differs")).rows
    assert [r[0] for r in rows] == ["$A$ (counts/s/V)", "$B$ (s)", "$\\tau$ (ms)", "$T$ (ms)", "$K$ (1/s)"]
    assert rows[1][2] == "0.1097 ± 0.0004" and rows[1][4] == "yes" and rows[3][3] == "0" and str(rows[4][1]) == "95.88"


def test_the_law_tables_2K_is_twice_the_K_the_book_writes(shipped):
    two_K = display.law_table(shipped.part_a.law_difference, ("", "design", "run", "change", "off")).rows[-1][1]
    assert str(two_K) == display.values(shipped).two_K.bare   # 2 × the K typed, as chapters 4, 5 and 11 write it


@pytest.fixture(scope="module")
def shipped():
    return Lab.load()


def test_a_tally_names_only_the_groups_it_has():
    a = [step(4 * i, 0, 100 * (i + 1), 0.300, 0.500) for i in range(5)]
    b = [step(4 * i, 0, 100 * (i + 1), r, s) for i, (r, s) in enumerate(
        [(0.320, 0.450), (0.305, 0.490), (0.290, 0.520), (0.300, 0.450), (0.300, 0.500)])]
    c = compare_steps(a, b, resolution_s=0.008)
    words = {"slower": "more slowly", "faster": "faster", "tied": "as fast"}
    assert display.tally(c.rise, words) == "more slowly on 1 of the 5 steps, faster on 1 and as fast on 3"
    assert display.tally(c.settling, words) == "more slowly on 1 of the 5 steps, faster on 3 and as fast on 1"
    # rise and settling together: ahead (faster in one, slower in neither), behind, mixed, tied
    assert c.sides == ("mixed", "ahead", "mixed", "ahead", "tied")
    assert display.tally(compare_steps(a, a, resolution_s=0.008).rise, words) == "as fast on all 5 steps"


def test_whole_counts_are_one_count_or_several():
    assert (display.counts_text(1.2), display.counts_text(-1), display.counts_text(3), display.counts_text(0.2)) == (
        "1 count", "−1 count", "3 counts", "0 counts")


def test_the_shipped_labs_rival_in_view_is_told_apart(shipped):
    from labkit.rival import teaching_rival

    r = teaching_rival(shipped.part_a)
    # the rival farthest in c0 is the report's plant, whose design the shipped runs were once made with
    assert r.name == "report" and (r.design.plant.A_counts_per_s_per_V, r.design.plant.B_s) == (11667.0, 0.143)
    assert not r.verdict.made_with_design and {"c0", "c1"} <= set(r.verdict.off)
    c0 = r.verdict.difference("c0")
    assert c0.rel_diff == pytest.approx(r.design.controller().c0 / shipped.controller.c0 - 1.0, abs=3 * c0.rel_stderr)


def test_with_every_non_ideality_off_the_virtual_rig_rises_alike_on_every_step(shipped):
    from labkit.alone import step_alone

    alone = step_alone(shipped.part_a)
    rises = [m.rise_time_s for m in alone.none]
    assert max(rises) - min(rises) < 0.001   # a linear loop: a rise time independent of the step's size and sign
    clipped = [m.rise_time_s for m in alone.alone["saturation"]]
    assert max(clipped) - min(clipped) > 0.05   # the clip alone makes the large steps slower than the small
