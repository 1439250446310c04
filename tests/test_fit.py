"""First-order step fit on synthetic step tests with known A and B, and its refusals."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit import io
from labkit.errors import LabkitError
from labkit.fit import StepFit, drive_volts, first_order_logged_speed, first_order_speed, fit_step
from labkit.io import STEP_COLUMNS, LabFile
from labkit.units import REPORT_DRIVE_VOLTS, STEP_DRIVE_VOLTS

DT = 0.002


def exact_position(t: np.ndarray, A: float, B: float, n_on: int, volts: float = 24.0) -> np.ndarray:
    """Motor position (counts) of the ideal plant V·A/(1 + Bs) driven by +V from t = 0 for n_on samples,
    then by −V: the integral of the speed, written out by hand."""
    t_off = n_on * DT
    w_off = volts * A * -math.expm1(-t_off / B)
    x_off = volts * A * (t_off + B * math.expm1(-t_off / B))
    s = np.maximum(t - t_off, 0.0)
    on = volts * A * (t + B * np.expm1(-t / B))
    # after the reversal the speed is −V·A + (w_off + V·A)·e^(−s/B)
    off = x_off - volts * A * s + (w_off + volts * A) * B * -np.expm1(-s / B)
    return np.where(t <= t_off, on, off)


def course_step(A: float, B: float, *, n_on: int = 500, n_off: int = 220, t_start: float = 0.0,
                pwm_on: float = 127.0, whole_counts: bool = False, phase: float = 0.0) -> pd.DataFrame:
    """A step test written the way the rig logs it: the counts at each row, and the speed as the
    count change over the sample that ends there (so a mean speed, not the speed at the row)."""
    import pandas as pd

    k = np.arange(n_on + n_off)
    x = exact_position(k * DT, A, B, n_on)
    counts = np.floor(x + phase) - math.floor(phase) if whole_counts else x
    speed = np.r_[0.0, np.diff(counts) / DT]
    return pd.DataFrame(
        {"time_s": t_start + k * DT, "motor_counts": counts, "motor_speed_counts_per_s": speed,
         "drive_pwm": np.where(k < n_on, pwm_on, -127.0), "flag": np.full(k.size, 18.0)}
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


def test_logged_speed_is_the_mean_over_the_sample():
    """v̄(t) against the position difference of the integral written out by hand, for samples before,
    across and after the start of the drive."""
    A, B, T = 11667.0, 0.143, DT
    t = np.array([-0.003, 0.0, 0.0005, 0.0015, T, 0.0021, 0.05, 0.3, 0.998])

    def pos(u):
        u = np.maximum(u, 0.0)
        return 24.0 * A * (u - B * (1.0 - np.exp(-u / B)))

    np.testing.assert_allclose(first_order_logged_speed(t, A, B, T), (pos(t) - pos(t - T)) / T,
                               rtol=1e-9, atol=1e-9)
    # midpoint rule: the mean over a sample is the speed at its middle, within V·A·(T/2B)²/6
    late = np.linspace(0.01, 1.0, 50)
    np.testing.assert_allclose(first_order_logged_speed(late, A, B, T), first_order_speed(late - T / 2, A, B),
                               rtol=0, atol=24.0 * A * (T / (2 * B)) ** 2 / 6 * 1.01)


@pytest.mark.parametrize("A,B", [(11667.0, 0.05), (5000.0, 0.08), (20000.0, 0.03)])
def test_graphical_recovers_known_plant(A, B):
    fit = fit_step(course_step(A, B))
    # the plateau mean (last 0.1 s) falls short of A by at most e^(-0.898/B)
    shortfall = math.exp(-0.898 / B)
    assert isinstance(fit, StepFit)
    assert fit.method == "graphical"
    assert A * (1 - shortfall) - 1e-9 <= fit.A_counts_per_s_per_V <= A * (1 + 1e-12)
    # the plot reads the sample means at the sample ends: the crossing comes about T/2 late,
    # less the curvature of the exponential between samples
    assert fit.B_s - B == pytest.approx(DT / 2, abs=DT**2 / (2 * B) + 1e-5)
    assert fit.A_stderr is None and fit.B_stderr is None and fit.hac_lag_samples is None
    assert fit.drive_volts == 24.0 and fit.sample_time_s == pytest.approx(DT)
    assert fit.t_end_s == pytest.approx(499 * DT)


@pytest.mark.parametrize("A,B", [(11643.0, 0.1452), (11686.0, 0.1039), (3000.0, 0.4)])
def test_lsq_recovers_known_plant_exactly(A, B):
    fit = fit_step(course_step(A, B), method="lsq")
    assert fit.method == "lsq"
    assert fit.A_counts_per_s_per_V == pytest.approx(A, rel=1e-9)
    assert fit.B_s == pytest.approx(B, rel=1e-9)
    assert fit.residual_rms_counts_per_s < 1e-6 * 24 * A
    assert fit.A_stderr is not None and fit.A_stderr < 1e-6 * A
    # the first -127 row logs the drive's last sample and belongs to the fit
    assert fit.t_end_s == pytest.approx(500 * DT)


@settings(max_examples=30, deadline=None, derandomize=True)
@given(B=st.floats(0.080, 0.145), A=st.floats(9000.0, 14000.0), phase=st.floats(0.0, 0.999))
def test_lsq_of_an_ideal_step_test_in_the_course_format(tmp_path_factory, A, B, phase):
    """Whole counts, speed = count change over 2 ms, +127 for 1 s, written by labkit.io and read
    back: B within 0.1 ms and A within 0.2 % of the final speed over 24 V."""
    path = tmp_path_factory.mktemp("step") / "ROTSYN.M"
    io.write_step_test(path, course_step(A, B, whole_counts=True, phase=phase))
    step = io.read_step_test(path)
    fit = fit_step(step, method="lsq")
    final_speed_A = 24.0 * A * -math.expm1(-1.0 / B) / 24.0
    assert abs(fit.B_s - B) < 1e-4
    assert fit.A_counts_per_s_per_V == pytest.approx(final_speed_A, rel=2e-3)
    # the same check on the graphical reading of the final speed
    assert fit.A_counts_per_s_per_V == pytest.approx(fit_step(step).A_counts_per_s_per_V, rel=2e-3)


def _ar1(rng: np.random.Generator, n: int, phi: float, sigma: float) -> np.ndarray:
    e = rng.normal(0.0, sigma, n)
    out = np.empty(n)
    out[0] = e[0] / math.sqrt(1.0 - phi**2)
    for i in range(1, n):
        out[i] = phi * out[i - 1] + e[i]
    return out


def test_standard_errors_allow_for_correlated_residuals():
    """Monte Carlo: with AR(1) noise (φ = 0.6) on the logged speed the Newey–West errors match the
    spread of the estimates; errors that ignore the correlation (lag 0) are about half of it."""
    # 150 runs (two fits each): the spread is then known to about 6 % (1/sqrt(2·150)), so the ±25 % band is
    # 4 of its standard errors wide and the errors that ignore the correlation (0.46 and 0.49 of the spread
    # here) stay 3 of them below 0.65; 300 runs cost 1 s more of CPU for the same verdicts.
    A, B, reps = 11667.0, 0.143, 150
    base = course_step(A, B)
    rng = np.random.default_rng(7)
    est, se, se0 = [], [], []
    for _ in range(reps):
        df = base.copy()
        df["motor_speed_counts_per_s"] += _ar1(rng, len(df), 0.6, 2000.0)
        fit = fit_step(df, method="lsq")
        est.append((fit.A_counts_per_s_per_V, fit.B_s))
        se.append((fit.A_stderr, fit.B_stderr))
        white = fit_step(df, method="lsq", hac_lag_s=0.0)
        se0.append((white.A_stderr, white.B_stderr))
    spread = np.std(np.array(est), axis=0, ddof=1)
    ratio = np.mean(np.array(se), axis=0) / spread
    ratio0 = np.mean(np.array(se0), axis=0) / spread
    assert np.all((ratio > 0.75) & (ratio < 1.25)), ratio
    assert np.all(ratio0 < 0.65), ratio0
    assert fit.hac_lag_samples == 5 and white.hac_lag_samples == 0


def test_standard_errors_of_independent_noise_match_its_spread():
    # 120 runs: the spread known to about 6.5 % (1/sqrt(2·120)), the ±20 % band 3 of its standard errors wide
    A, B, reps = 11667.0, 0.143, 120
    base = course_step(A, B)
    rng = np.random.default_rng(3)
    fits = []
    for _ in range(reps):
        df = base.copy()
        df["motor_speed_counts_per_s"] += rng.normal(0.0, 2000.0, len(df))
        fits.append(fit_step(df, method="lsq"))
    spread = np.std([(f.A_counts_per_s_per_V, f.B_s) for f in fits], axis=0, ddof=1)
    ratio = np.mean([(f.A_stderr, f.B_stderr) for f in fits], axis=0) / spread
    assert np.all((ratio > 0.8) & (ratio < 1.2)), ratio
    assert np.mean([f.residual_rms_counts_per_s for f in fits]) == pytest.approx(2000.0, rel=0.05)


def test_segment_starting_later_uses_its_own_time_origin():
    A, B = 8000.0, 0.05
    df = course_step(A, B, t_start=0.5)
    fit = fit_step(df, method="lsq")
    assert fit.t0_s == pytest.approx(0.5)
    assert fit.t_end_s == pytest.approx(0.5 + 500 * DT)
    assert fit.B_s == pytest.approx(B, rel=1e-9)


def test_drive_segment_at_the_end_of_the_file():
    A, B = 8000.0, 0.05
    df = course_step(A, B, n_off=0)
    fit = fit_step(df, method="lsq")
    assert fit.t_end_s == pytest.approx(499 * DT)
    assert fit.B_s == pytest.approx(B, rel=1e-9)


def test_volts_option_scales_A():
    A, B = 10000.0, 0.05
    df = course_step(A, B)
    for method in ("graphical", "lsq"):
        report = fit_step(df, method)
        true = fit_step(df, method, volts=STEP_DRIVE_VOLTS)
        assert true.drive_volts == STEP_DRIVE_VOLTS and report.drive_volts == REPORT_DRIVE_VOLTS
        assert true.A_counts_per_s_per_V == pytest.approx(report.A_at(STEP_DRIVE_VOLTS), rel=1e-9)
        assert true.B_s == pytest.approx(report.B_s, rel=1e-9)
    # the report's 24 V against the true 127·24/128 V: A is 0.79 % larger at the true volts
    assert report.A_at(STEP_DRIVE_VOLTS) / report.A_counts_per_s_per_V - 1 == pytest.approx(0.0078740, rel=1e-4)
    with pytest.raises(LabkitError, match="volts=0"):
        report.A_at(0)


def test_accepts_labfile_and_names_it_in_errors():
    df = course_step(9000.0, 0.06)
    lab = LabFile(path=Path("ROTXYZ.M"), kind="step", data=df, sample_time_s=DT, matrix_name="TEST")
    assert fit_step(lab, "lsq") == fit_step(df, "lsq")
    flat = df.copy()
    flat["motor_speed_counts_per_s"] = 0.0
    bad = LabFile(path=Path("FLAT.M"), kind="step", data=flat, sample_time_s=DT, matrix_name="TEST")
    with pytest.raises(LabkitError, match=r"FLAT\.M.*does not rise"):
        fit_step(bad)


def test_no_drive_step_is_refused():
    df = course_step(9000.0, 0.06, pwm_on=100.0)
    with pytest.raises(LabkitError, match=r"no \+127 PWM drive step"):
        fit_step(df)


@pytest.mark.parametrize("value", [0.0, 1500.0, -20000.0])
def test_flat_or_negative_speed_is_refused(value):
    df = course_step(9000.0, 0.06)
    df["motor_speed_counts_per_s"] = value
    with pytest.raises(LabkitError, match="does not rise"):
        fit_step(df, method="lsq")


def test_too_short_segment_is_refused():
    with pytest.raises(LabkitError, match="at least 10 are needed"):
        fit_step(course_step(9000.0, 0.06, n_on=4))


@pytest.mark.parametrize("lag,match", [(-0.01, "hac_lag_s=-0.01: expected a lag of 0 s or more"),
                                       (2.0, "not shorter than the 500 drive rows"),
                                       ("x", "hac_lag_s='x': expected a number")])
def test_bad_lag_is_refused(lag, match):
    with pytest.raises(LabkitError, match=match):
        fit_step(course_step(9000.0, 0.06), "lsq", hac_lag_s=lag)


def test_unknown_method_is_refused():
    with pytest.raises(LabkitError, match="fit method 'spline' is unknown"):
        fit_step(course_step(9000.0, 0.06), method="spline")


def test_missing_columns_are_refused():
    df = course_step(9000.0, 0.06).drop(columns=["drive_pwm"])
    with pytest.raises(LabkitError, match="drive_pwm"):
        fit_step(df)


def test_not_a_table_is_refused():
    with pytest.raises(LabkitError, match="expected a step test"):
        fit_step(np.zeros((10, 5)))


def test_time_going_backwards_is_refused():
    df = course_step(9000.0, 0.06)
    df.loc[3, "time_s"] = 0.0
    with pytest.raises(LabkitError, match="time_s must increase"):
        fit_step(df, "lsq")


# --- chapters 0-2: the models beside the logged speed
from labkit.fit import fit_curve, model_curve  # noqa: E402


@pytest.mark.parametrize("method", ["graphical", "lsq"])
def test_fit_curve_is_what_the_fit_measured(method):
    """The curve a chapter plots has the RMS that fit_step reports for its own residuals."""
    step = course_step(11000.0, 0.12, whole_counts=True, phase=0.3)
    f = fit_step(step, method=method)
    c = fit_curve(step, f)
    assert c.rms_counts_per_s == pytest.approx(f.residual_rms_counts_per_s, rel=1e-12)
    assert c.t0_s == f.t0_s and c.t_s[-1] == pytest.approx(f.t_end_s)


def test_the_logged_model_of_an_ideal_step_test_is_exact():
    """A step test logged from the exact integral of the first-order speed is the logged model, row for row."""
    A, B = 11667.0, 0.143
    c = model_curve(course_step(A, B), A, B, logged=True)
    assert np.max(np.abs(c.residual_counts_per_s)) < 1e-6 * 24.0 * A
    instant = model_curve(course_step(A, B), A, B, logged=False)  # the speed at the row: it leads the log
    assert np.all(instant.residual_counts_per_s[1:] <= 1e-6)
    assert instant.rms_counts_per_s > 100.0


@settings(deadline=None, max_examples=40)
@given(st.floats(0.002, 0.5), st.floats(0.05, 0.3))
def test_share_before_is_a_fraction_that_grows_with_the_window(early, B):
    c = fit_curve(course_step(11000.0, B, whole_counts=True), fit_step(course_step(11000.0, B, whole_counts=True)))
    s1, s2 = c.share_before(early), c.share_before(2 * early)
    assert 0.0 <= s1 <= s2 <= 1.0


def test_model_curve_refuses_what_is_not_a_step_test():
    import pandas as pd

    with pytest.raises(LabkitError, match="not a step test"):
        model_curve(pd.DataFrame({"time_s": [0.0, 0.002]}), 1.0, 0.1, logged=True)
    with pytest.raises(LabkitError, match="B="):
        model_curve(course_step(1000.0, 0.1), 1000.0, -0.1, logged=True)


# 100 examples (Hypothesis's default; 200 before): lists of 1 to 40 values, odd and even lengths, ties
# and one value among them, each compared float for float.
@settings(max_examples=100, deadline=None)
@given(st.lists(st.floats(-1e6, 1e6, allow_nan=False), min_size=1, max_size=40))
def test_the_median_is_numpys(values) -> None:
    """labkit.fit._median (which spares the command line numpy.ma's import) gives np.median's very float."""
    from labkit.fit import _median

    x = np.array(values)
    assert _median(x) == float(np.median(x))
    steps = np.diff(np.round(np.cumsum(np.abs(x)) + 1.0, 3))  # time steps, as the fits take them
    if steps.size:
        assert _median(steps) == float(np.median(steps))
