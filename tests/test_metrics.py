"""Step-response measures (labkit.metrics) on responses with known values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.errors import LabkitError
from labkit.metrics import segment_metrics, step_metrics

DT = 1e-4


def first_order(t, tau):
    return 1.0 - np.exp(-t / tau)


def second_order(t, zeta, wn):
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    return 1.0 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1 - zeta**2)


def test_first_order_closed_forms():
    tau = 0.1
    t = np.arange(0.0, 2.0, DT)
    m = step_metrics(t, 1000.0 * first_order(t, tau), 0.0, 1000.0, 0.0)
    assert m.rise_time_s == pytest.approx(tau * math.log(9.0), abs=2 * DT)
    assert m.settling_time_s == pytest.approx(tau * math.log(50.0), abs=2 * DT)
    assert m.overshoot_pct == 0.0
    assert m.steady_state_error_counts == pytest.approx(1000.0 * math.exp(-t[-1] / tau), abs=1e-9)


def test_second_order_closed_forms():
    from scipy.optimize import brentq

    zeta, wn = 0.3, 10.0
    t = np.arange(0.0, 3.0, DT)
    m = step_metrics(t, second_order(t, zeta, wn), 0.0, 1.0, 0.0)
    assert m.overshoot_pct == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    t10 = brentq(lambda s: second_order(s, zeta, wn) - 0.1, 0.0, 0.15)
    t90 = brentq(lambda s: second_order(s, zeta, wn) - 0.9, 0.0, 0.2)
    assert m.rise_time_s == pytest.approx(t90 - t10, abs=2 * DT)
    # last entry into the 2 % band: the envelope bounds it, the exact crossing is found by root finding
    env = -math.log(0.02 * math.sqrt(1 - zeta**2)) / (zeta * wn)
    dev = lambda s: abs(second_order(s, zeta, wn) - 1.0) - 0.02  # noqa: E731
    grid = np.arange(0.0, env + 0.01, 1e-3)
    last_out = grid[np.flatnonzero(np.array([dev(s) for s in grid]) > 0)[-1]]
    ts = brentq(dev, last_out, last_out + 1e-3)
    assert m.settling_time_s == pytest.approx(ts, abs=2 * DT)
    assert ts <= env


def test_downward_step_mirrors_upward():
    t = np.arange(0.0, 1.0, 1e-3)
    up = step_metrics(t, 1024 + 2048 * first_order(t, 0.05), 1024.0, 3072.0, 0.0)
    down = step_metrics(t, 3072 - 2048 * first_order(t, 0.05), 3072.0, 1024.0, 0.0)
    assert up.rise_time_s == pytest.approx(down.rise_time_s)
    assert up.settling_time_s == pytest.approx(down.settling_time_s)
    assert up.steady_state_error_counts == pytest.approx(-down.steady_state_error_counts)


def test_undefined_measures_are_none():
    t = np.arange(0.0, 0.1, 1e-3)
    m = step_metrics(t, first_order(t, 1.0), 0.0, 1.0, 0.0)  # far too slow for the window
    assert m.rise_time_s is None and m.settling_time_s is None


def test_segment_metrics_of_a_run_like_signal():
    T = 0.008
    t = np.arange(1000) * T
    r = np.repeat([3072.0, 1024.0], 500)
    y = np.where(t < 4.0, 3072 * first_order(t, 0.1), 3072 - 2048 * first_order(t - 4.0, 0.2))
    segs = segment_metrics(t, r, y, initial=0.0)
    assert [(s.setpoint_from_counts, s.setpoint_to_counts) for s in segs] == [(0.0, 3072.0), (3072.0, 1024.0)]
    assert segs[0].t_step_s == 0.0 and segs[1].t_step_s == pytest.approx(4.0)
    assert segs[0].rise_time_s == pytest.approx(0.1 * math.log(9), abs=T)
    assert segs[1].rise_time_s == pytest.approx(0.2 * math.log(9), abs=T)
    assert segs[1].settling_time_s == pytest.approx(0.2 * math.log(50), abs=T)


def test_bad_inputs():
    t = np.arange(10.0)
    with pytest.raises(LabkitError, match="different"):
        step_metrics(t, t, 1.0, 1.0, 0.0)
    with pytest.raises(LabkitError, match="length"):
        step_metrics(t, t[:5], 0.0, 1.0, 0.0)
    with pytest.raises(LabkitError, match="window"):
        step_metrics(t, t, 0.0, 1.0, 20.0)
    with pytest.raises(LabkitError, match="increasing"):
        step_metrics(t[::-1], t, 0.0, 1.0, 0.0)


# ---- which windows are steps ----------------------------------------------------------------------

T_RUN = 0.008


def _steps(segs):
    return [(s.t_step_s, s.setpoint_from_counts, s.setpoint_to_counts) for s in segs]


def test_set_point_non_zero_from_sample_0_is_a_step_from_rest():
    """The course's runs: 3072 counts asked for from sample 0, the arm at rest (here 2 counts off)."""
    t = np.arange(400) * T_RUN
    r = np.full(t.size, 3072.0)
    y = 2.0 + 3070.0 * first_order(t, 0.1)
    segs = segment_metrics(t, r, y)
    assert _steps(segs) == [(0.0, 0.0, 3072.0)]
    # normalised from the set point 0, not from the output's first sample: y reaches a fraction x of
    # 3072 when 1 − e^(−t/τ) = (3072x − 2)/3070
    crossing = [-0.1 * math.log(1.0 - (3072.0 * x - 2.0) / 3070.0) for x in (0.1, 0.9)]
    assert segs[0].rise_time_s == pytest.approx(crossing[1] - crossing[0], abs=T_RUN / 10)


def test_arm_resting_a_few_counts_off_with_set_point_0_is_no_step():
    t = np.arange(300) * T_RUN
    r = np.where(t < 1.0, 0.0, 1024.0)
    y = np.where(t < 1.0, 2.0, 2.0 + 1022.0 * first_order(t - 1.0, 0.05))
    segs = segment_metrics(t, r, y)
    assert _steps(segs) == [(pytest.approx(1.0), 0.0, 1024.0)]
    assert segs[0].rise_time_s is not None


@pytest.mark.parametrize("start", [0.0, 1000.0])
def test_output_equal_to_the_set_point_at_sample_0(start):
    """Nothing to measure at sample 0 when the set point is where it was before the run (initial)."""
    t = np.arange(300) * T_RUN
    r = np.where(t < 1.0, start, start + 512.0)
    y = np.where(t < 1.0, start, start + 512.0 * first_order(t - 1.0, 0.05))
    segs = segment_metrics(t, r, y, initial=start)
    assert _steps(segs) == [(pytest.approx(1.0), start, start + 512.0)]
    # with the default (counters zeroed at rest) a set point of 1000 at sample 0 is a move from 0 that the
    # output has already made: a step whose measures are all reached at once
    first = segment_metrics(t, r, y)[0]
    if start == 0.0:
        assert first.t_step_s == pytest.approx(1.0)
    else:
        assert (first.t_step_s, first.setpoint_from_counts) == (0.0, 0.0)
        assert first.rise_time_s == 0.0 and first.settling_time_s == 0.0


@settings(max_examples=60, deadline=None, derandomize=True)
@given(
    levels=st.lists(st.integers(-3000, 3000), min_size=1, max_size=5),
    y0=st.lists(st.floats(-5000.0, 5000.0), min_size=2, max_size=2),
    noise=st.integers(0, 2**32 - 1),
)
def test_steps_depend_on_the_set_point_alone(levels, y0, noise):
    """Two responses to the same set point (different first samples, different shapes) get the same
    steps at the same times, so tables can pair them by t_step_s."""
    r = np.repeat(np.array(levels, dtype=float), 50)
    t = np.arange(r.size) * T_RUN
    rng = np.random.default_rng(noise)
    a = np.r_[y0[0], r[1:] + rng.normal(0.0, 30.0, r.size - 1)]
    b = np.r_[y0[1], r[:-1]]  # one sample late
    sa, sb = segment_metrics(t, r, a), segment_metrics(t, r, b)
    assert _steps(sa) == _steps(sb)
    changes = [0.0] * (levels[0] != 0) + [50 * k * T_RUN for k in range(1, len(levels)) if levels[k] != levels[k - 1]]
    assert [s[0] for s in _steps(sa)] == pytest.approx(changes)


def test_bad_initial():
    t = np.arange(10.0)
    with pytest.raises(LabkitError, match="initial=nan: expected a finite number"):
        segment_metrics(t, t, t, initial=math.nan)


# --- chapter 7: overshoot in counts, the drive at its limit per step
from labkit.metrics import limit_time_s, overshoot_counts  # noqa: E402


def test_overshoot_counts_is_the_percentage_of_the_step():
    t = np.arange(0.0, 1.0, 0.01)
    y = np.where(t < 0.5, 0.0, 530.0)  # 30 counts beyond a step of 500: 6 % over
    (m,) = segment_metrics(t, np.where(t < 0.5, 0.0, 500.0), y)
    assert overshoot_counts(m) == pytest.approx(30.0)
    (m,) = segment_metrics(t, np.where(t < 0.5, 0.0, -500.0), -y)
    assert overshoot_counts(m) == pytest.approx(30.0)


def test_limit_time_counts_the_samples_at_the_limit_in_each_step():
    T = 0.008
    t = np.arange(12) * T
    sp = np.array([3072.0] * 5 + [1024.0] * 4 + [1024.0] * 3)
    pwm = np.array([126, 126, -126, 80, 0, -126, -127, 125, 0, 126, 0, 0], dtype=float)
    assert limit_time_s(t, sp, pwm) == pytest.approx((3 * T, 3 * T))  # 125 is below the limit, -127 beyond it
    assert len(limit_time_s(t, sp, pwm)) == len(segment_metrics(t, sp, pwm))
    assert limit_time_s(t, sp, pwm, initial=3072.0) == pytest.approx((3 * T,))  # the first step is then no step
    assert limit_time_s(t, sp, pwm, limit=80) == pytest.approx((4 * T, 4 * T))


@settings(deadline=None, max_examples=50)
@given(st.lists(st.integers(-128, 128), min_size=20, max_size=200), st.integers(1, 5))
def test_limit_times_add_up_to_the_whole_run(pwm, levels):
    n = len(pwm)
    sp = np.repeat(np.arange(1, levels + 1) * 100.0, -(-n // levels))[:n]  # steps from 0 at sample 0
    t = np.arange(n) * 0.008
    total = sum(limit_time_s(t, sp, pwm))
    assert total == pytest.approx(0.008 * sum(abs(p) >= 126 for p in pwm))


def test_limit_time_refuses_unequal_lengths():
    with pytest.raises(LabkitError, match=r"time_s, setpoint and pwm differ in length \(3, 3, 2\)"):
        limit_time_s([0.0, 1.0, 2.0], [1.0, 1.0, 1.0], [0.0, 0.0])
