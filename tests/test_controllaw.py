"""The rig software's law (labkit.controllaw) on synthetic signals: formula, rounding,
clipping, the batched step the virtual rig uses, replay and identification."""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from labkit.controllaw import (
    PWM_LIMIT,
    PWM_PER_VOLT,
    LawState,
    RigController,
    identify_run,
    law_step,
    pwm_from_volts,
    replay_law,
    velocity_error_rad_s,
    verify_run,
)
from labkit.errors import LabkitError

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


def _closed_loop_run(ctrl: RigController, setpoints, n_per_step=250, T=0.008, gear=38.4, seed=0):
    """A synthetic closed-loop run: the law in the loop with a discrete motor model.

    The motor speed follows g(z + z1)/(z(z − a)) in rad/s per volt (the report's plant
    numbers), encoders count whole counts; a small random load torque adds variety.
    """
    rng = np.random.default_rng(seed)
    g, z1, a = 0.24570, 0.98153, 0.94559
    n = n_per_step * len(setpoints)
    sp = np.repeat(np.asarray(setpoints, dtype=float), n_per_step)
    state = LawState.zeros(1)
    theta = 0.0  # motor angle, rad
    w1 = 0.0
    v1 = v2 = 0.0  # applied volts at k-1, k-2
    prev_counts = 0.0
    rows = []
    for k in range(n):
        w = a * w1 + g * (v1 + z1 * v2) + rng.normal(0.0, 0.5)
        theta += T * w
        motor_counts = math.floor(theta * 8192 / (2 * math.pi))
        out_counts = math.floor(motor_counts / gear)
        speed = (motor_counts - prev_counts) / T
        err = sp[k] - out_counts
        pwm, state = law_step(state, np.array([err]), np.array([speed]), ctrl)
        rows.append((k * T, sp[k], motor_counts, out_counts, err, speed, pwm[0]))
        v2, v1 = v1, pwm[0] * 24 / 128
        w1, prev_counts = w, motor_counts
    cols = ("time_s", "setpoint_counts", "motor_counts", "output_counts", "error_counts",
            "motor_speed_counts_per_s", "pwm")
    return pd.DataFrame(rows, columns=cols)


@pytest.fixture(scope="module")
def synthetic_run() -> pd.DataFrame:
    return _closed_loop_run(REPORT_LAW, [3072, 1024, 2048, 2560, 0, 1536])


def test_constants():
    assert PWM_PER_VOLT == pytest.approx(128 / 24)
    assert PWM_LIMIT == 126


def test_velocity_error_formula():
    # 2K = 10, 1 count of error and 100 counts/s: (2π/8192)(10 − 100)
    assert velocity_error_rad_s(1.0, 100.0, 10.0) == pytest.approx(2 * math.pi / 8192 * (10 - 100))
    e = velocity_error_rad_s(np.array([0.0, 8192.0]), np.array([8192.0, 0.0]), 1.0)
    np.testing.assert_allclose(e, [-2 * math.pi, 2 * math.pi])


def test_pwm_rounding_half_away_and_clipping():
    volts = np.array([1.0, 2.5 / PWM_PER_VOLT, -2.5 / PWM_PER_VOLT, 0.49 / PWM_PER_VOLT, 30.0, -30.0, 23.625])
    np.testing.assert_array_equal(pwm_from_volts(volts), [5.0, 3.0, -3.0, 0.0, 126.0, -126.0, 126.0])
    assert pwm_from_volts(-24.0) == -126.0
    assert pwm_from_volts(np.zeros((2, 3))).shape == (2, 3)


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


def test_law_step_matches_literal_formula():
    rng = np.random.default_rng(1)
    err = rng.integers(-400, 400, 300).astype(float)
    spd = rng.integers(-80, 80, 300).astype(float) * 125.0
    state = LawState.zeros(1)
    got = [law_step(state, err[k], spd[k], REPORT_LAW)[0][0] for k in range(err.size)]
    np.testing.assert_array_equal(got, _reference_law(REPORT_LAW, err, spd))
    # saturated samples occur, so the clipping path is exercised
    assert np.any(np.abs(got) == 126) and np.any(np.abs(got) < 126)


def test_law_step_batch_equals_single_rigs_and_updates_in_place():
    rng = np.random.default_rng(2)
    n, batch = 100, 4
    err = rng.integers(-300, 300, (n, batch)).astype(float)
    spd = rng.integers(-50, 50, (n, batch)).astype(float) * 125.0
    state = LawState.zeros(batch)
    assert state.batch == batch
    out = np.empty((n, batch))
    for k in range(n):
        pwm, new = law_step(state, err[k], spd[k], REPORT_LAW)
        assert new is state
        out[k] = pwm
    for b in range(batch):
        np.testing.assert_array_equal(out[:, b], _reference_law(REPORT_LAW, err[:, b], spd[:, b]))


def test_fed_back_output_is_clipped_volts_not_wound_up():
    state = LawState.zeros(1)
    for _ in range(50):  # a huge error for a long time
        law_step(state, 5000.0, 0.0, REPORT_LAW)
    assert state.m1_volts[0] == 126 * 24 / 128
    assert state.m2_volts[0] == 126 * 24 / 128


def test_law_state_batch_must_be_positive():
    with pytest.raises(LabkitError, match="batch"):
        LawState.zeros(0)


def test_verify_synthetic_run_exactly(synthetic_run):
    v = verify_run(synthetic_run, REPORT_LAW)
    assert v.n_samples == len(synthetic_run)
    assert v.T_s == pytest.approx(0.008)
    # the law that made the run, replayed with its internal state kept: every sample
    assert v.match_exact == 1.0 and v.max_abs_pwm_error == 0.0
    # feeding back the rounded PWM instead is not the same law
    assert verify_run(synthetic_run, REPORT_LAW, feedback="logged").match_exact < 0.99


def test_verify_detects_wrong_gain(synthetic_run):
    wrong = RigController(REPORT_LAW.a1, REPORT_LAW.a2, REPORT_LAW.c0, REPORT_LAW.c1, REPORT_LAW.K)
    v = verify_run(synthetic_run, wrong)
    assert v.max_abs_pwm_error > 10 and v.match_within_1_pwm < 0.95


def test_identify_synthetic_run(synthetic_run):
    ident = identify_run(synthetic_run)
    assert ident.a1 + ident.a2 == pytest.approx(1.0, abs=1e-12)
    assert ident.two_K == pytest.approx(REPORT_LAW.two_K, rel=0.02)
    assert abs(ident.two_K - REPORT_LAW.two_K) < 4 * ident.stderr["two_K"]
    assert ident.K == pytest.approx(ident.two_K / 2)
    assert ident.stderr["K"] == pytest.approx(ident.stderr["two_K"] / 2)
    for name in ("a2", "c0", "c1"):
        assert abs(getattr(ident, name) - getattr(REPORT_LAW, name)) < 4 * ident.stderr[name] + 1e-3
    assert ident.match_within_1_pwm > 0.98
    assert 0 < ident.n_used <= len(synthetic_run) - 2
    assert ident.controller().two_K == ident.two_K


def test_identify_is_deterministic(synthetic_run):
    assert identify_run(synthetic_run) == identify_run(synthetic_run)


def test_run_without_needed_columns():
    df = pd.DataFrame({"time_s": [0.0, 0.008, 0.016], "error_counts": [1.0, 1.0, 1.0],
                       "motor_speed_counts_per_s": [0.0, 0.0, 0.0]})
    with pytest.raises(LabkitError, match="pwm"):
        verify_run(df, REPORT_LAW)


def test_bad_feedback_and_controller(synthetic_run):
    with pytest.raises(LabkitError, match="feedback"):
        replay_law(synthetic_run, REPORT_LAW, feedback="magic")
    with pytest.raises(LabkitError, match="RigController"):
        replay_law(synthetic_run, (0.9, 0.1, 0.3, -0.3, 200.0))


def test_identify_refuses_a_run_at_rest():
    n = 200
    df = pd.DataFrame({"time_s": np.arange(n) * 0.008, "error_counts": np.zeros(n),
                       "motor_speed_counts_per_s": np.zeros(n), "pwm": np.zeros(n)})
    with pytest.raises(LabkitError, match="excite"):
        identify_run(df)


def test_step_file_is_not_a_run(tmp_path):
    from labkit.io import LabFile

    step = LabFile(path=tmp_path / "ROT445.M", kind="step", data=pd.DataFrame({"time_s": [0.0, 0.002]}),
                   sample_time_s=0.002, matrix_name="TEST")
    with pytest.raises(LabkitError, match="ROT445"):
        verify_run(step, REPORT_LAW)
