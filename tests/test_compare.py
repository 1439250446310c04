"""labkit.compare: which of two signals is slower on each set-point step, to the resolution of one sample.

The references are hand-made step measures: a difference of exactly one sample is not a tie, one
under it is, and a step either signal has no time for is left out of the counts.
"""

from __future__ import annotations

import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.compare import GROUPS, compare_steps, paired_steps
from labkit.errors import LabkitError
from labkit.metrics import StepMetrics

T = 0.008


def step(t, rise, settle=0.8, r0=0.0, r1=1000.0):
    return StepMetrics(rise_time_s=rise, settling_time_s=settle, overshoot_pct=0.0, steady_state_error_counts=0.0,
                       t_step_s=t, setpoint_from_counts=r0, setpoint_to_counts=r1)


def steps(rises, settles=None):
    settles = settles or [0.8] * len(rises)
    return [step(3.2 * i, r, s, r0=1000.0 * i, r1=1000.0 * (i + 1)) for i, (r, s) in enumerate(zip(rises, settles))]


@pytest.mark.parametrize(("a", "b", "group"), [
    (0.466, 0.474, "slower"),          # exactly one sample later (0.474 − 0.466 is 0.00799999... in floats)
    (0.474, 0.466, "faster"),          # exactly one sample earlier
    (0.469, 0.474, "tied"),            # 5 ms: under one sample (the 474 against 469 ms)
    (0.474, 0.469, "tied"),
    (0.300, 0.300, "tied"),
    (0.300, 0.30801, "slower"),        # over one sample
    (0.300, 0.29199, "faster"),
    (0.300, 0.30799, "tied"),          # just under one sample
])
def test_one_sample_or_more_is_a_difference_and_less_is_a_tie(a, b, group):
    c = compare_steps([step(0.0, a)], [step(0.0, b)], resolution_s=T)
    assert c.rise.count(group) == 1 and c.rise.n_compared == 1
    assert all(c.rise.count(g) == 0 for g in GROUPS if g != group)


def test_counts_ranges_and_the_group_that_holds_every_step():
    lin = steps([0.283] * 5, [0.491] * 5)
    run = steps([0.530, 0.469, 0.2865, 0.333, 0.280], [0.911, 0.832, 0.748, 0.638, None])
    c = compare_steps(lin, run, resolution_s=T)
    assert (c.rise.slower, c.rise.faster, c.rise.tied, c.rise.missing) == ((0, 1, 3), (), (2, 4), ())
    assert c.rise.uniform is None
    # the range of each group is the group's own: the tied steps are not in the slower steps' range
    assert c.rise.range_s("slower", "b") == (0.333, 0.530)
    assert c.rise.range_s("tied", "b") == (0.280, 0.2865)
    assert c.rise.range_s("faster", "b") is None
    assert c.rise.differences_s("slower") == pytest.approx((0.247, 0.186, 0.050))
    # settling: the last step never settles in the run, so it is left out, and the rest are all slower
    assert c.settling.missing == (4,) and c.settling.n_compared == 4 and c.settling.uniform == "slower"
    assert c.n_steps == 5 and c.resolution_s == T


def test_steps_are_paired_by_time_and_set_points_not_by_place():
    a = steps([0.3, 0.4, 0.5])
    b = [a[2], a[0]]                     # the second signal misses the middle step, and lists the others reversed
    pairs = paired_steps(a, b)
    assert pairs == ((a[2], a[2]), (a[0], a[0]))
    other = [step(3.2, 0.4, r0=0.0, r1=5.0)]  # same time, other set points: not the same step
    assert paired_steps(a, other) == ()


def test_a_bad_resolution_or_group_is_refused():
    with pytest.raises(LabkitError, match="resolution_s"):
        compare_steps(steps([0.3]), steps([0.3]), resolution_s=0.0)
    c = compare_steps(steps([0.3]), steps([0.3]), resolution_s=T)
    with pytest.raises(LabkitError, match="group 'quicker'"):
        c.rise.count("quicker")
    with pytest.raises(LabkitError, match="signal 'c'"):
        c.rise.times_s("tied", "c")


times = st.lists(st.one_of(st.none(), st.floats(0.05, 2.0)), min_size=1, max_size=8)


# 100 examples (Hypothesis's default; 200 before): each pairs up to 8 steps, so about 450 pairs of times are
# grouped, ties within the resolution and missing steps among them, at half the CPU.
@settings(max_examples=100, deadline=None)
@given(times, times, st.floats(0.001, 0.05))
def test_each_step_falls_in_one_group_and_swapping_the_signals_swaps_slower_and_faster(ta, tb, res):
    n = min(len(ta), len(tb))
    a, b = steps([0.3] * n, ta[:n]), steps([0.3] * n, tb[:n])
    ab, ba = (compare_steps(x, y, resolution_s=res).settling for x, y in ((a, b), (b, a)))
    assert sorted(ab.slower + ab.faster + ab.tied + ab.missing) == list(range(n))
    assert (ab.slower, ab.faster, ab.tied, ab.missing) == (ba.faster, ba.slower, ba.tied, ba.missing)
    for i in ab.tied:
        assert abs(tb[i] - ta[i]) < res
    for i in ab.slower + ab.faster:
        assert abs(tb[i] - ta[i]) >= res * (1 - 1e-9)
