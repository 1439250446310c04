"""The rig software's law (labkit.law) on synthetic signals: a hand-computed example,
rounding and clipping edge cases, the literal formula, replay and verification."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.errors import LabkitError
from labkit.law import (
    RigController,
    compiled,
    law_sample,
    load_compiled,
    pwm_from_volts,
    replay_law,
    round_half_away,
    velocity_error_rad_s,
    verify_run,
)

# The report's controller (eq. 14) and 2K = 2 x 111.39.
REPORT_LAW = RigController(a1=0.91219, a2=0.08781, c0=0.36410, c1=-0.34429, two_K=2 * 111.39)


def _reference_law(ctrl: RigController, err, spd):
    """The law written out literally from the rig notes, one sample at a time (scalars)."""
    m1 = m2 = e1 = 0.0
    out = []
    for ek_counts, sk in zip(err, spd):
        e = (2 * math.pi / 8192) * (ctrl.two_K * ek_counts - sk)
        m = ctrl.a1 * m1 + ctrl.a2 * m2 + ctrl.c0 * e + ctrl.c1 * e1
        x = m * 128 / 24
        p = math.copysign(math.floor(abs(x) + 0.5), x)
        p = max(-126.0, min(126.0, p))
        out.append(p)
        m2, m1, e1 = m1, max(-126 * 24 / 128, min(126 * 24 / 128, m)), e
    return np.array(out)


def _frame(err, spd, pwm, T=0.008) -> pd.DataFrame:
    import pandas as pd

    n = len(err)
    return pd.DataFrame({"time_s": np.arange(n) * T, "error_counts": np.asarray(err, float),
                         "motor_speed_counts_per_s": np.asarray(spd, float), "pwm": np.asarray(pwm, float)})


def _closed_loop_run(ctrl: RigController, setpoints, n_per_step=250, T=0.008, gear=38.4, seed=0):
    """A synthetic closed-loop run: the law in the loop with a discrete motor model.

    The motor speed follows g(z + z1)/(z(z − a)) in rad/s per volt (the report's plant
    numbers), encoders count whole counts; a small random load torque adds variety.
    """
    import pandas as pd

    rng = np.random.default_rng(seed)
    g, z1, a = 0.24570, 0.98153, 0.94559
    n = n_per_step * len(setpoints)
    sp = np.repeat(np.asarray(setpoints, dtype=float), n_per_step)
    theta = 0.0  # motor angle, rad
    w1 = 0.0
    v1 = v2 = 0.0  # applied volts at k-1, k-2
    m1 = m2 = e1 = 0.0
    prev_counts = 0.0
    rows = []
    c = ctrl
    for k in range(n):
        w = a * w1 + g * (v1 + z1 * v2) + rng.normal(0.0, 0.5)
        theta += T * w
        motor_counts = math.floor(theta * 8192 / (2 * math.pi))
        out_counts = math.floor(motor_counts / gear)
        speed = (motor_counts - prev_counts) / T
        err = sp[k] - out_counts
        pwm, m, e = law_sample(err, speed, m1, m2, e1, c.a1, c.a2, c.c0, c.c1, c.two_K, True, True)
        m2, m1, e1 = m1, m, e
        rows.append((k * T, sp[k], motor_counts, out_counts, err, speed, pwm))
        v2, v1 = v1, pwm * 24 / 128
        w1, prev_counts = w, motor_counts
    cols = ("time_s", "setpoint_counts", "motor_counts", "output_counts", "error_counts",
            "motor_speed_counts_per_s", "pwm")
    return pd.DataFrame(rows, columns=cols)


@pytest.fixture(scope="module")
def synthetic_run() -> pd.DataFrame:
    import pandas as pd

    return _closed_loop_run(REPORT_LAW, [3072, 1024, 2048, 2560, 0, 1536])


# ----------------------------------------------------------------------------- the law, sample by sample


def test_a_few_samples_computed_by_hand():
    """a1 = 0.91219, a2 = 0.08781, c0 = 0.36410, c1 = -0.34429, 2K = 222.78; 2π/8192 = 7.66990e-4.

    k  error  speed    e (rad/s)                       m (V)                                          PWM
    0   10      0     7.66990e-4·2227.8 = 1.70870      0.36410·1.70870 = 0.62214 -> ·128/24 = 3.318    3
    1    8   1000     7.66990e-4·782.24 = 0.59997      0.91219·0.62214 + 0.36410·0.59997
                                                        - 0.34429·1.70870 = 0.19767 -> 1.054           1
    2    5   2500     7.66990e-4·(-1386.1) = -1.06313  0.91219·0.19767 + 0.08781·0.62214
                                                        + 0.36410·(-1.06313) - 0.34429·0.59997
                                                        = -0.35871 -> -1.913                           -2
    3 3000      0     7.66990e-4·668340 = 512.6104     186.70 -> clipped to 23.625 V                  126
    4 3000      0     512.6104                         0.91219·23.625 + 0.08781·(-0.35871)
                                                        + (0.36410 - 0.34429)·512.610 = 31.674 -> 23.625  126
    5  -40    125     7.66990e-4·(-9036.2) = -6.93068  23.625 + 0.36410·(-6.93068) - 0.34429·512.610
                                                        = -155.39 -> -23.625                          -126
    """
    ctl = RigController(a1=0.91219, a2=0.08781, c0=0.36410, c1=-0.34429, two_K=222.78)
    samples = [(10, 0.0), (8, 1000.0), (5, 2500.0), (3000, 0.0), (3000, 0.0), (-40, 125.0)]
    e_hand = [1.70870, 0.59997, -1.06313, 512.6104, 512.6104, -6.93068]
    m_hand = [0.62214, 0.19767, -0.35871, 23.625, 23.625, -23.625]
    pwm_hand = [3, 1, -2, 126, 126, -126]
    m1 = m2 = e1 = 0.0
    for (err, spd), e_ref, m_ref, p_ref in zip(samples, e_hand, m_hand, pwm_hand):
        pwm, m, e = law_sample(float(err), spd, m1, m2, e1, ctl.a1, ctl.a2, ctl.c0, ctl.c1, ctl.two_K, True, True)
        assert e == pytest.approx(e_ref, abs=5e-5)
        assert m == pytest.approx(m_ref, abs=5e-5)
        assert pwm == p_ref
        m2, m1, e1 = m1, m, e
    # the same run through the compiled replay loop, on its own outputs
    err, spd = zip(*samples)
    np.testing.assert_array_equal(replay_law(_frame(err, spd, pwm_hand), ctl, feedback="free"), pwm_hand)


def test_without_saturation_and_quantisation_the_law_is_linear():
    # the virtual rig's switches: no clip (m winds up) and no rounding (PWM = m·128/24)
    pwm, m, _ = law_sample(3000.0, 0.0, 0.0, 0.0, 0.0, *(0.91219, 0.08781, 0.36410, -0.34429, 222.78), False, False)
    assert m == pytest.approx(0.36410 * 512.610, rel=1e-5) and pwm == pytest.approx(m * 128 / 24, rel=1e-15)
    assert pwm > 900


def test_law_matches_the_literal_formula():
    rng = np.random.default_rng(1)
    err = rng.integers(-400, 400, 300).astype(float)
    spd = rng.integers(-80, 80, 300).astype(float) * 125.0
    got = replay_law(_frame(err, spd, np.zeros(300)), REPORT_LAW, feedback="free")
    np.testing.assert_array_equal(got, _reference_law(REPORT_LAW, err, spd))
    # saturated samples occur, so the clipping path is exercised
    assert np.any(np.abs(got) == 126) and np.any(np.abs(got) < 126)


def test_fed_back_output_is_clipped_volts_not_wound_up():
    m1 = m2 = e1 = 0.0
    c = REPORT_LAW
    for _ in range(50):  # a huge error for a long time
        pwm, m, e = law_sample(5000.0, 0.0, m1, m2, e1, c.a1, c.a2, c.c0, c.c1, c.two_K, True, True)
        m2, m1, e1 = m1, m, e
    assert pwm == 126 and m1 == m2 == 126 * 24 / 128
    # one sample of a large negative error swings the drive straight to the other limit
    assert law_sample(-5000.0, 0.0, m1, m2, e1, c.a1, c.a2, c.c0, c.c1, c.two_K, True, True)[0] == -126


# ----------------------------------------------------------------------------- elementary pieces


def test_velocity_error_formula():
    # 2K = 10, 1 count of error and 100 counts/s: (2π/8192)(10 − 100)
    assert velocity_error_rad_s(1.0, 100.0, 10.0) == pytest.approx(2 * math.pi / 8192 * (10 - 100))
    e = velocity_error_rad_s(np.array([0.0, 8192.0]), np.array([8192.0, 0.0]), 1.0)
    np.testing.assert_allclose(e, [-2 * math.pi, 2 * math.pi])
    assert velocity_error_rad_s(np.zeros((2, 3)), 0.0, 5.0).shape == (2, 3)


def test_rounding_takes_halves_away_from_zero():
    # C's and MATLAB's round, not numpy's round-half-to-even ([0, 2, 2, -0, -2, -4])
    np.testing.assert_array_equal(round_half_away([0.5, 1.5, 2.5, -0.5, -2.5, -3.5]), [1, 2, 3, -1, -3, -4])
    np.testing.assert_array_equal(round_half_away([2.4999999, -2.4999999, 0.0]), [2, -2, 0])
    assert round_half_away(2.5) == 3.0 and np.ndim(round_half_away(2.5)) == 0


# 100 examples (Hypothesis's default; 200 before): the halves, where rounding rules differ, are pinned above.
@settings(max_examples=100, deadline=None)
@given(st.floats(min_value=-1e6, max_value=1e6, allow_nan=False))
def test_rounding_is_to_the_nearest_whole_number(x):
    r = float(round_half_away(x))
    assert r == math.floor(r) and abs(r - x) <= 0.5
    assert round_half_away(-x) == -r  # symmetric


def test_pwm_saturates_at_126_units():
    volts = np.array([1.0, 2.5 / (128 / 24), -2.5 / (128 / 24), 0.49 * 24 / 128, 30.0, -30.0, 23.625, -23.625])
    np.testing.assert_array_equal(pwm_from_volts(volts), [5.0, 3.0, -3.0, 0.0, 126.0, -126.0, 126.0, -126.0])
    # ±24 V is ±128 units at the amplifier, but the rig software clips at ±126
    assert pwm_from_volts(24.0) == 126.0 and pwm_from_volts(-24.0) == -126.0
    assert pwm_from_volts(23.625 - 0.5 * 24 / 128 - 1e-9) == 125.0
    assert pwm_from_volts(np.zeros((2, 3))).shape == (2, 3)


# 100 examples (Hypothesis's default; 200 before): the clip at 126 and its edges are pinned above.
@settings(max_examples=100, deadline=None)
@given(st.floats(min_value=-1e4, max_value=1e4, allow_nan=False))
def test_pwm_is_the_rounded_clipped_drive(m):
    p = float(pwm_from_volts(m))
    assert -126 <= p <= 126 and p == math.floor(p)
    if abs(m) * 128 / 24 < 125.5:  # unsaturated: within half a unit of the demand
        assert abs(p - m * 128 / 24) <= 0.5 + 1e-12


# ----------------------------------------------------------------------------- the controller


@pytest.mark.parametrize(
    "kwargs",
    [dict(two_K=0.0), dict(two_K=-5.0), dict(a1=math.nan), dict(c0=math.inf), dict(c0=0.0, c1=0.0), dict(a2="x")],
)
def test_controller_rejects_nonsense(kwargs):
    base = dict(a1=0.9, a2=0.1, c0=0.36, c1=-0.34, two_K=222.78)
    base.update(kwargs)
    with pytest.raises(LabkitError, match="controller"):
        RigController(**base)


def test_controller_K_and_frozen():
    assert REPORT_LAW.K == pytest.approx(111.39)
    with pytest.raises(AttributeError):
        REPORT_LAW.two_K = 1.0  # type: ignore[misc]


# ----------------------------------------------------------------------------- replay and verification


def test_verify_synthetic_run_exactly(synthetic_run):
    v = verify_run(synthetic_run, REPORT_LAW)
    assert v.n_samples == len(synthetic_run)
    assert v.T_s == pytest.approx(0.008)
    # the law that made the run, replayed with its internal state kept: every sample
    assert v.match_exact == 1.0 and v.max_abs_pwm_error == 0.0
    # feeding back the rounded PWM instead is not the same law
    assert verify_run(synthetic_run, REPORT_LAW, feedback="logged").match_exact < 0.99


def test_replays_are_bit_identical(synthetic_run):
    for feedback in ("reconstructed", "logged", "free"):
        a = replay_law(synthetic_run, REPORT_LAW, feedback=feedback)
        b = replay_law(synthetic_run.copy(), REPORT_LAW, feedback=feedback)
        assert a.tobytes() == b.tobytes()


def test_the_law_loaded_ahead_is_the_one_a_replay_of_a_run_calls(synthetic_run):
    """load_compiled (the book's fork server calls it) leaves the compiled law for the arrays a replay
    passes: replaying a run afterwards compiles or loads nothing more."""
    load_compiled()
    loaded = list(compiled().replay_loop.signatures)
    assert loaded
    for feedback in ("reconstructed", "logged", "free"):
        replay_law(synthetic_run, REPORT_LAW, feedback=feedback)
    assert list(compiled().replay_loop.signatures) == loaded


def test_verify_detects_wrong_gain(synthetic_run):
    wrong = RigController(a1=REPORT_LAW.a1, a2=REPORT_LAW.a2, c0=REPORT_LAW.c0, c1=REPORT_LAW.c1, two_K=REPORT_LAW.K)
    v = verify_run(synthetic_run, wrong)
    assert v.max_abs_pwm_error > 10 and v.match_within_1_pwm < 0.95


def test_run_without_needed_columns():
    import pandas as pd

    df = pd.DataFrame({"time_s": [0.0, 0.008, 0.016], "error_counts": [1.0, 1.0, 1.0],
                       "motor_speed_counts_per_s": [0.0, 0.0, 0.0]})
    with pytest.raises(LabkitError, match="pwm"):
        verify_run(df, REPORT_LAW)


def test_bad_feedback_and_controller(synthetic_run):
    with pytest.raises(LabkitError, match="feedback"):
        replay_law(synthetic_run, REPORT_LAW, feedback="magic")
    with pytest.raises(LabkitError, match="RigController"):
        replay_law(synthetic_run, (0.9, 0.1, 0.3, -0.3, 200.0))


def test_step_file_is_not_a_run(tmp_path):
    import pandas as pd

    from labkit.io import LabFile

    step = LabFile(path=tmp_path / "ROT445.M", kind="step", data=pd.DataFrame({"time_s": [0.0, 0.002]}),
                   sample_time_s=0.002, matrix_name="TEST")
    with pytest.raises(LabkitError, match="ROT445"):
        verify_run(step, REPORT_LAW)


# --- one law, two ways of running it: plain Python (a command-line check) and compiled (the rig)


@settings(max_examples=30, deadline=None)
@given(st.floats(0.5, 1.2), st.floats(0.01, 2.0), st.floats(-1.0, 1.0), st.floats(20.0, 400.0), st.integers(0, 2**16))
def test_the_plain_and_the_compiled_law_give_the_same_floats(a1, c0, c1_over_c0, two_K, seed) -> None:
    """verify_run loops in plain Python unless numba is loaded (on Python floats, with math's functions for numpy's:
    labkit.law.plain): the loops give the very same PWM, and the same as the source run with numpy's functions."""
    from labkit.law import _FEEDBACKS, _replay_loop, compiled, plain, run_arrays

    ctrl = RigController(a1=a1, a2=1.0 - a1, c0=c0, c1=c1_over_c0 * c0, two_K=two_K)
    rng = np.random.default_rng(seed)
    err = np.round(rng.normal(0.0, 300.0, 400))
    spd = np.round(rng.normal(0.0, 5000.0, 400) / 500.0) * 500.0
    pwm = np.clip(np.round(rng.normal(0.0, 60.0, 400)), -126, 126)
    _, _, e, s, p = run_arrays(_frame(err, spd, pwm))
    for mode, feedback in enumerate(_FEEDBACKS):
        numpy = _replay_loop(e, s, p, ctrl.a1, ctrl.a2, ctrl.c0, ctrl.c1, ctrl.two_K, mode)
        floats = plain().replay_loop(e.tolist(), s.tolist(), p.tolist(), ctrl.a1, ctrl.a2, ctrl.c0, ctrl.c1,
                                     ctrl.two_K, mode)
        fast = compiled().replay_loop(e, s, p, ctrl.a1, ctrl.a2, ctrl.c0, ctrl.c1, ctrl.two_K, mode)
        assert np.array_equal(numpy, fast) and np.array_equal(floats, fast), feedback
        assert np.array_equal(np.signbit(floats), np.signbit(fast)), feedback  # -0.0 where the compiled loop has it
    for k in range(0, 400, 37):  # one sample at a time too, its state as the rig keeps it
        args = (float(err[k]), float(spd[k]), 0.3 * k - 50.0, 20.0 - 0.1 * k, 0.01 * k, *(ctrl.a1, ctrl.a2, ctrl.c0,
                ctrl.c1, ctrl.two_K))
        for quantise, saturate in ((True, True), (False, True), (True, False)):
            assert tuple(map(float, law_sample(*args, quantise, saturate))) == tuple(
                map(float, compiled().law_sample(*args, quantise, saturate))) == tuple(
                map(float, plain().law_sample(*args, quantise, saturate)))
