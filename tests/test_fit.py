"""First-order step fit on synthetic step tests with known A and B, and its refusals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labkit.errors import LabkitError
from labkit.fit import StepFit, drive_volts, first_order_speed, fit_step
from labkit.io import STEP_COLUMNS, LabFile

DT = 0.002


def synthetic_step(A: float, B: float, *, n_on: int = 500, n_off: int = 220, t_start: float = 0.0,
                   pwm_on: float = 127.0) -> pd.DataFrame:
    """A step test like the course's: +127 for n_on samples, then -127 (speed decays)."""
    t = t_start + DT * np.arange(n_on + n_off)
    tt = t - t_start
    speed = np.where(np.arange(t.size) < n_on, 24.0 * A * -np.expm1(-tt / B), 0.0)
    t_off = tt[n_on]
    v_off = 24.0 * A * -math.expm1(-t_off / B)
    speed[n_on:] = v_off * np.exp(-(tt[n_on:] - t_off) / B)
    pwm = np.where(np.arange(t.size) < n_on, pwm_on, -127.0)
    counts = np.cumsum(speed * DT)
    return pd.DataFrame(
        {"time_s": t, "motor_counts": counts, "motor_speed_counts_per_s": speed, "drive_pwm": pwm,
         "flag": np.full(t.size, 18.0)}
    )[list(STEP_COLUMNS)]


def test_drive_volts_scale():
    assert drive_volts(128) == pytest.approx(24.0)
    assert drive_volts(-64) == pytest.approx(-12.0)
    np.testing.assert_allclose(drive_volts(np.array([127, -127])), [23.8125, -23.8125])


def test_first_order_speed_values():
    A, B = 1000.0, 0.1
    assert first_order_speed(0.0, A, B) == 0.0
    assert float(first_order_speed(B, A, B)) == pytest.approx(24.0 * A * (1 - math.exp(-1)))
    assert float(first_order_speed(-1.0, A, B)) == 0.0
    assert float(first_order_speed(50 * B, A, B, volts=12.0)) == pytest.approx(12.0 * A)


@pytest.mark.parametrize("A,B", [(11667.0, 0.05), (5000.0, 0.08), (20000.0, 0.03)])
def test_graphical_recovers_known_plant(A, B):
    fit = fit_step(synthetic_step(A, B))
    # the plateau mean (last 0.1 s) falls short of A by at most e^(-0.898/B)
    shortfall = math.exp(-0.898 / B)
    assert isinstance(fit, StepFit)
    assert fit.method == "graphical"
    assert A * (1 - shortfall) - 1e-9 <= fit.A_counts_per_s_per_V <= A * (1 + 1e-12)
    # linear interpolation of an exponential between 2 ms samples: error ~ dt^2/(8B)
    assert fit.B_s == pytest.approx(B, abs=DT**2 / (4 * B))
    assert fit.A_stderr is None and fit.B_stderr is None
    assert fit.drive_volts == 24.0


@pytest.mark.parametrize("A,B", [(11643.0, 0.1452), (11686.0, 0.1039), (3000.0, 0.4)])
def test_lsq_recovers_known_plant_exactly(A, B):
    fit = fit_step(synthetic_step(A, B), method="lsq")
    assert fit.method == "lsq"
    assert fit.A_counts_per_s_per_V == pytest.approx(A, rel=1e-7)
    assert fit.B_s == pytest.approx(B, rel=1e-7)
    assert fit.residual_rms_counts_per_s < 1e-6 * 24 * A
    assert fit.A_stderr is not None and fit.A_stderr < 1e-6 * A


def test_lsq_standard_errors_reflect_noise():
    A, B = 11667.0, 0.143
    df = synthetic_step(A, B)
    rng = np.random.default_rng(1)
    noise = 2000.0
    df["motor_speed_counts_per_s"] = df["motor_speed_counts_per_s"] + rng.normal(0.0, noise, len(df))
    fit = fit_step(df, method="lsq")
    assert fit.residual_rms_counts_per_s == pytest.approx(noise, rel=0.1)
    # the truth lies within 4 standard errors, and the errors are not zero
    assert abs(fit.A_counts_per_s_per_V - A) < 4 * fit.A_stderr
    assert abs(fit.B_s - B) < 4 * fit.B_stderr


def test_segment_starting_later_uses_its_own_time_origin():
    A, B = 8000.0, 0.05
    df = synthetic_step(A, B, t_start=0.5)
    fit = fit_step(df, method="lsq")
    assert fit.t0_s == pytest.approx(0.5)
    assert fit.t_end_s == pytest.approx(0.5 + 499 * DT)
    assert fit.B_s == pytest.approx(B, rel=1e-7)


def test_volts_option_scales_A():
    A, B = 10000.0, 0.05
    df = synthetic_step(A, B)
    fit = fit_step(df, volts=drive_volts(127))
    assert fit.A_counts_per_s_per_V == pytest.approx(A * 24.0 / drive_volts(127), rel=1e-6)


def test_accepts_labfile_and_names_it_in_errors(tmp_path):
    df = synthetic_step(9000.0, 0.06)
    lab = LabFile(path=Path("ROTXYZ.M"), kind="step", data=df, sample_time_s=DT, matrix_name="TEST")
    assert fit_step(lab).A_counts_per_s_per_V == pytest.approx(fit_step(df).A_counts_per_s_per_V)
    flat = df.copy()
    flat["motor_speed_counts_per_s"] = 0.0
    bad = LabFile(path=Path("FLAT.M"), kind="step", data=flat, sample_time_s=DT, matrix_name="TEST")
    with pytest.raises(LabkitError, match=r"FLAT\.M.*does not rise"):
        fit_step(bad)


def test_no_drive_step_is_refused():
    df = synthetic_step(9000.0, 0.06, pwm_on=100.0)
    with pytest.raises(LabkitError, match=r"no \+127 PWM drive step"):
        fit_step(df)


@pytest.mark.parametrize("value", [0.0, 1500.0, -20000.0])
def test_flat_or_negative_speed_is_refused(value):
    df = synthetic_step(9000.0, 0.06)
    df["motor_speed_counts_per_s"] = value
    with pytest.raises(LabkitError, match="does not rise"):
        fit_step(df, method="lsq")


def test_too_short_segment_is_refused():
    with pytest.raises(LabkitError, match="at least 10 are needed"):
        fit_step(synthetic_step(9000.0, 0.06, n_on=4))


def test_unknown_method_is_refused():
    with pytest.raises(LabkitError, match="fit method 'spline' is unknown"):
        fit_step(synthetic_step(9000.0, 0.06), method="spline")


def test_missing_columns_are_refused():
    df = synthetic_step(9000.0, 0.06).drop(columns=["drive_pwm"])
    with pytest.raises(LabkitError, match="drive_pwm"):
        fit_step(df)


def test_not_a_table_is_refused():
    with pytest.raises(LabkitError, match="expected a step test"):
        fit_step(np.zeros((10, 5)))
