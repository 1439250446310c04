"""The verdict "was this run made with this design?" (labkit.verdict).

References: the report's design (A = 11667, B = 0.143, T = 8 ms, τ = 41 ms, gear 38.4)
made data/A_VIRTUAL.M and data/B_VIRTUAL.M (data/README.md) and the course's
A_MORRIS.M and B_MORRIS.M (rig-facts); the book's design is the graphical fit of
data/ROT445.M, whose c0 is 2.3 % above the report's. Synthetic runs are made by
labkit.law.law_sample, the rig's law, which the verdict does not use.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit.law import RigController, law_sample
from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.fit import fit_step
from labkit.io import read_run, read_step_test
from labkit.units import PWM_PER_VOLT, RAD_PER_COUNT
from labkit.verdict import TOLERANCE, judge_run

DATA = Path(__file__).resolve().parents[1] / "data"
T = 0.008
REPORT_CHAIN = {"T": T, "tau": 0.041, "gear_ratio": 38.4}


@pytest.fixture(scope="module")
def report_design():
    return design_chain(A=11667.0, B=0.143, **REPORT_CHAIN).controller()


@pytest.fixture(scope="module")
def book_design():
    fit = fit_step(read_step_test(DATA / "ROT445.M"), method="graphical")
    return design_chain(A=fit.A_counts_per_s_per_V, B=fit.B_s, fit=fit, **REPORT_CHAIN).controller()


@pytest.fixture(scope="module")
def virtual_runs():
    return {name: read_run(DATA / f"{name}_VIRTUAL.M") for name in ("A", "B")}


def scaled(c: RigController, gain: float = 0.0, two_K: float = 0.0) -> RigController:
    """c with c0 and c1 (its gain) and 2K moved by the given fractions."""
    return dataclasses.replace(c, c0=c.c0 * (1 + gain), c1=c.c1 * (1 + gain), two_K=c.two_K * (1 + two_K))


@pytest.mark.parametrize("name", ["A", "B"])
def test_virtual_runs_were_made_with_the_reports_design(virtual_runs, report_design, name) -> None:
    v = judge_run(virtual_runs[name], report_design, sample_time_s=T)
    assert v.made_with_design, v.reasons
    # the law that made the run leaves only rounding: no sample beyond the 1-unit bound
    assert v.n_used == v.n_unsaturated > 1900
    assert abs(v.gain_error) <= 3 * v.gain_error_stderr and abs(v.two_K_error) <= 3 * v.two_K_error_stderr
    assert any("within" in r for r in v.reasons)


@pytest.mark.parametrize("name", ["A", "B"])
def test_virtual_runs_were_not_made_with_the_books_design(virtual_runs, report_design, book_design, name) -> None:
    """The graphical fit's c0 is 2.3 % above the report's: the run's law must come out that much weaker."""
    assert book_design.c0 / report_design.c0 - 1 == pytest.approx(0.023, abs=0.001)
    v = judge_run(virtual_runs[name], book_design, sample_time_s=T)
    assert not v.made_with_design
    assert v.gain_error == pytest.approx(report_design.c0 / book_design.c0 - 1, abs=0.005)
    assert any("weaker" in r and "more than the 1.5 %" in r for r in v.reasons), v.reasons


@pytest.mark.parametrize(
    ("gain", "two_K"),
    [(-0.03, 0), (0.03, 0), (0, -0.05), (0, 0.05)],
)
@pytest.mark.parametrize("name", ["A", "B"])
def test_perturbed_designs_are_refused(virtual_runs, report_design, name, gain, two_K) -> None:
    v = judge_run(virtual_runs[name], scaled(report_design, gain, two_K), sample_time_s=T)
    assert not v.made_with_design
    # the fit recovers the perturbation: the run's law is 1/(1 + s) times the design's
    assert v.gain_error == pytest.approx(1 / (1 + gain) - 1, abs=0.005)
    assert v.two_K_error == pytest.approx(1 / (1 + two_K) - 1, abs=0.006)


def test_another_sample_time_is_refused(virtual_runs, report_design) -> None:
    v = judge_run(virtual_runs["A"], report_design, sample_time_s=0.005)
    assert not v.made_with_design
    assert (v.run_T_s, v.design_T_s) == (T, 0.005)
    assert "The run's sample time is 8 ms, the design's 5 ms." in v.reasons


def run_frame(error, speed, pwm, T_s=T) -> pd.DataFrame:
    import pandas as pd

    n = len(pwm)
    return pd.DataFrame({
        "time_s": T_s * np.arange(n),
        "error_counts": np.asarray(error, dtype=float),
        "motor_speed_counts_per_s": np.asarray(speed, dtype=float),
        "pwm": np.asarray(pwm, dtype=float),
    })


@pytest.mark.parametrize("n", [3, 2000])
def test_a_run_at_rest_cannot_tell(report_design, n) -> None:
    v = judge_run(run_frame(np.zeros(n), np.zeros(n), np.zeros(n)), report_design, sample_time_s=T)
    assert not v.made_with_design
    assert math.isnan(v.gain_error) and math.isinf(v.gain_error_stderr)
    assert any("never moves" in r for r in v.reasons)


def test_a_run_that_barely_moves_cannot_tell(report_design) -> None:
    """A short nudge of speed and error: the law moves the PWM by a few units, too few to tell 1.5 %."""
    n = 400
    speed = np.zeros(n)
    speed[100:110] = 2000.0
    err = np.zeros(n)
    err[200:210] = 5.0
    pwm = drive(report_design, err, speed)
    assert 2 <= np.abs(pwm).max() <= 10
    v = judge_run(run_frame(err, speed, pwm), report_design, sample_time_s=T)
    assert not v.made_with_design
    assert v.gain_error_stderr > TOLERANCE / 3
    assert any("moves too little" in r for r in v.reasons)


def drive(controller: RigController, error, speed) -> np.ndarray:
    """The PWM the rig's law (labkit.law.law_sample) gives on these signals."""
    out = np.empty(len(error))
    state = (0.0, 0.0, 0.0)  # m(k-1), m(k-2), e(k-1)
    for k, (e, s) in enumerate(zip(error, speed)):
        out[k], state = step(controller, state, float(e), float(s))
    return out


def step(controller: RigController, state: tuple[float, float, float], err: float, speed: float):
    """One sample of the law: the PWM and the new state (m(k), m(k-1), e(k))."""
    c = controller
    m1, m2, e1 = state
    pwm, m, e = law_sample(err, speed, m1, m2, e1, c.a1, c.a2, c.c0, c.c1, c.two_K, True, True)
    return pwm, (m, m1, e)


def synthetic_run(controller: RigController, seed: int, n: int = 600) -> pd.DataFrame:
    """A run made by the law: noisy speed that follows the drive a little (so the PWM stays off the clip)."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    g = RAD_PER_COUNT * PWM_PER_VOLT * controller.c0
    S = 20.0 / g  # a speed change that moves the PWM by about 20 units
    err = np.round(rng.normal(0.0, S / (3.0 * controller.two_K), n))
    noise = rng.normal(0.0, S, n)
    state = (0.0, 0.0, 0.0)
    pwm, spd = np.zeros(n), np.zeros(n)
    for k in range(n):
        spd[k] = 125.0 * np.round((0.05 * pwm[k - 1] / g * (k > 0) + noise[k]) / 125.0)
        pwm[k], state = step(controller, state, float(err[k]), float(spd[k]))
    return run_frame(err, spd, pwm)


controllers = st.builds(
    lambda a2, c0, zero, two_K: RigController(1.0 - a2, a2, c0, -zero * c0, two_K),
    st.floats(0.02, 0.2), st.floats(0.1, 1.0), st.floats(0.85, 0.98), st.floats(50.0, 500.0),
)


@settings(max_examples=25, deadline=None)
@given(controllers, st.integers(0, 2**32 - 1), st.floats(0.03, 0.1), st.sampled_from([-1.0, 1.0]))
def test_any_law_is_told_from_itself_scaled(controller, seed, size, sign) -> None:
    run = synthetic_run(controller, seed)
    same = judge_run(run, controller, sample_time_s=T)
    assert same.made_with_design, same.reasons
    # rounding alone keeps the true law's residual within 1 unit; the fitted law, off by its own
    # rounding noise, may push one or two samples just past it
    assert same.n_unsaturated - same.n_used <= 0.01 * same.n_unsaturated
    s = sign * size
    for design, fitted in ((scaled(controller, gain=s), "gain_error"), (scaled(controller, two_K=s), "two_K_error")):
        v = judge_run(run, design, sample_time_s=T)
        assert not v.made_with_design
        se = getattr(v, f"{fitted}_stderr")
        assert getattr(v, fitted) == pytest.approx(1 / (1 + s) - 1, abs=5 * se + 1e-3)


def test_verdict_is_frozen_and_refuses_bad_input(virtual_runs, report_design) -> None:
    v = judge_run(virtual_runs["A"], report_design, sample_time_s=T)
    with pytest.raises(dataclasses.FrozenInstanceError, match="made_with_design"):
        v.made_with_design = False  # type: ignore[misc]
    with pytest.raises(LabkitError, match="expected a RigController"):
        judge_run(virtual_runs["A"], (0.9, 0.1, 0.36, -0.34, 222.8), sample_time_s=T)
    with pytest.raises(LabkitError, match="sample_time_s=0: expected a positive number"):
        judge_run(virtual_runs["A"], report_design, sample_time_s=0)
    with pytest.raises(LabkitError, match="ROT445.M: a closed-loop run"):
        judge_run(read_step_test(DATA / "ROT445.M"), report_design, sample_time_s=T)


# ----------------------------------------------------------------------------- the course's runs


@pytest.fixture(scope="module")
def real_runs(real_data_dir):
    return {name: read_run(real_data_dir / f"{name}_MORRIS.M") for name in ("A", "B")}


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["A", "B"])
def test_real_runs_were_made_with_the_reports_design_despite_their_noise(real_runs, report_design, name) -> None:
    v = judge_run(real_runs[name], report_design, sample_time_s=T)
    assert v.made_with_design, v.reasons
    # the real rig's jitter: a few samples beyond rounding, and the gain off by more than rounding explains
    assert 0 < v.n_unsaturated - v.n_used < 0.05 * v.n_unsaturated
    assert any("left out" in r for r in v.reasons)


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["A", "B"])
def test_real_runs_were_not_made_with_other_designs(real_runs, report_design, book_design, name) -> None:
    for design in (book_design, scaled(report_design, gain=0.03), scaled(report_design, gain=-0.03),
                   scaled(report_design, two_K=0.05), scaled(report_design, two_K=-0.05),
                   dataclasses.replace(report_design, two_K=report_design.K)):
        assert not judge_run(real_runs[name], design, sample_time_s=T).made_with_design, design


# ----------------------------------------------------------------------------- the evidence (chapter 6's figure)


def test_evidence_is_the_residual_of_the_rigs_law_written_out(virtual_runs, report_design) -> None:
    """r(k) = p(k) − a1·p(k−1) − a2·p(k−2) − g·(c0·e(k) + c1·e(k−1)), e from the log (rig-facts)."""
    from labkit.verdict import evidence

    run, c = virtual_runs["A"], report_design
    ev = evidence(run, c)
    d = run.data
    p = d["pwm"].to_numpy(float)
    e = RAD_PER_COUNT * (c.two_K * d["error_counts"].to_numpy(float) - d["motor_speed_counts_per_s"].to_numpy(float))
    k = np.array([i for i in range(2, p.size) if abs(p[i]) < 126])
    u = PWM_PER_VOLT * (c.c0 * e[k] + c.c1 * e[k - 1])
    assert ev.increment_pwm == pytest.approx(u, abs=1e-9)
    assert ev.residual_pwm == pytest.approx(p[k] - c.a1 * p[k - 1] - c.a2 * p[k - 2] - u, abs=1e-9)
    # made with this design: every kept residual is rounding, and the fit is the verdict's
    assert np.all(np.abs(ev.residual_pwm[ev.kept]) <= 1.0 + 1e-9)
    v = judge_run(run, c, sample_time_s=T)
    assert (ev.gain_error, ev.two_K_error) == (v.gain_error, v.two_K_error)
    assert np.count_nonzero(ev.kept) == v.n_used
    with pytest.raises(ValueError):
        ev.residual_pwm[0] = 0.0  # read-only


def test_evidence_of_a_run_at_rest_has_no_fit(report_design) -> None:
    import pandas as pd

    from labkit.verdict import evidence

    n = 50
    still = pd.DataFrame({"time_s": np.arange(n) * T, "setpoint_counts": 0.0, "motor_counts": 0.0,
                          "output_counts": 0.0, "error_counts": 0.0, "motor_speed_counts_per_s": 0.0, "pwm": 0.0})
    ev = evidence(still, report_design)
    assert math.isnan(ev.gain_error) and math.isnan(ev.two_K_error) and not ev.kept.any()


# ----------------------------------------------------------------------------- how sure the verdict is


def test_the_standard_errors_are_the_spread_of_rounding_alone(virtual_runs, report_design) -> None:
    """A Monte Carlo of the rounding itself on a virtual run's samples: δ(k) independent and uniform over ±½ unit.

    d(k) = δ(k) − a1·δ(k−1) − a2·δ(k−2), so neighbouring residuals are correlated; the verdict's
    standard errors must be the spread of the fit over many such draws. Counting the residuals
    as independent instead would make δK's twice too large (its regressor w is smooth, and the
    weights of d sum to 1 − a1 − a2 = 0).
    """
    from labkit.law import run_arrays
    from labkit.verdict import evidence, rounding_covariance

    c = report_design
    ev = evidence(virtual_runs["A"], c)
    _, _, _, _, p = run_arrays(virtual_runs["A"])
    X = np.column_stack([ev.increment_pwm, ev.position_pwm])[ev.kept]
    k = ev.sample[ev.kept]
    rng = np.random.default_rng(7)
    fits = []
    for _ in range(2000):
        delta = np.where(np.abs(p) >= 126, 0.0, rng.uniform(-0.5, 0.5, p.size))
        d = delta[k] - c.a1 * delta[k - 1] - c.a2 * delta[k - 2]
        fits.append(np.linalg.lstsq(X, d, rcond=None)[0])
    spread = np.std(fits, axis=0, ddof=1)
    se = np.sqrt(np.diag(rounding_covariance(X, k, p, c.a1, c.a2)))
    assert se == pytest.approx(spread, rel=0.06)
    v = judge_run(virtual_runs["A"], c, sample_time_s=T)
    assert (v.gain_error_stderr, v.two_K_error_stderr) == pytest.approx(tuple(se), rel=1e-12)
    iid = np.sqrt((1 + c.a1**2 + c.a2**2) / 12 * np.diag(np.linalg.inv(X.T @ X)))
    assert iid[1] > 1.5 * spread[1]  # what the independent-residual formula said


def test_the_standard_errors_match_virtual_runs_that_differ_only_in_their_encoders(report_design) -> None:
    """Runs of the virtual rig with the report's design, each with other sub-count phases of its encoders."""
    from labkit.rig import course_profile, load_params, round_controller, simulate_runs_batch

    n = 48
    off = np.random.default_rng(3).uniform(0.0, 1.0, (2, n))
    b = simulate_runs_batch([load_params()] * n, 445.0, course_profile(), report_design, encoder_offsets=off, warn=False)
    typed = round_controller(report_design)  # the rig runs the coefficients as typed
    verdicts = [judge_run(run_frame(b.setpoint_counts - b.output_counts[:, j], b.motor_speed_counts_per_s[:, j],
                                    b.pwm[:, j]), typed, sample_time_s=T) for j in range(n)]
    assert all(v.made_with_design for v in verdicts)
    for name in ("gain_error", "two_K_error"):
        spread = np.std([getattr(v, name) for v in verdicts], ddof=1)
        se = np.mean([getattr(v, f"{name}_stderr") for v in verdicts])
        assert 0.6 < spread / se < 1.5, (name, spread, se)


def test_a_design_whose_plant_is_off_by_less_than_the_tolerance_passes_too(virtual_runs, report_design) -> None:
    """Honest about the price of 1.5 %: A 1 % off passes, 3 % off does not (c0 ∝ 1/A; 2K does not depend on A)."""
    from labkit.verdict import plant_tolerance

    pt = plant_tolerance(11667.0, 0.143, **{"T": T, "tau": 0.041, "gear_ratio": 38.4})
    assert pt.A_rel == pytest.approx(1 - 1 / (1 + TOLERANCE))
    assert 0.012 < pt.B_rel < 0.02
    for shift, made in ((0.01, True), (-0.01, True), (0.03, False)):
        other = design_chain(A=11667.0 * (1 + shift), B=0.143, **REPORT_CHAIN).controller()
        assert other.c0 / report_design.c0 == pytest.approx(1 / (1 + shift))
        assert judge_run(virtual_runs["A"], other, sample_time_s=T).made_with_design is made


def test_the_separation_of_two_designs_is_the_verdict_of_one_against_the_other(virtual_runs, report_design,
                                                                               book_design) -> None:
    from labkit.verdict import separation

    s = separation(virtual_runs["A"], report_design, book_design, sample_time_s=T)
    assert s.c0_rel_diff == pytest.approx(book_design.c0 / report_design.c0 - 1)
    assert s.verdict == judge_run(virtual_runs["A"], book_design, sample_time_s=T)
    assert not s.verdict.made_with_design and s.stderrs > 10


def test_a_virtual_run_leaves_no_sample_out(virtual_runs, report_design) -> None:
    v = judge_run(virtual_runs["B"], report_design, sample_time_s=T)
    assert v.n_dropped == v.n_dropped_reversing == 0 and math.isnan(v.dropped_nearer_zero_pwm)
    assert not any("left out" in r for r in v.reasons)


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["A", "B"])
def test_the_samples_a_real_run_leaves_out_are_reversals_of_its_drive(real_runs, report_design, name) -> None:
    """On the course's runs every sample left out is one where the drive changes sign, logged nearer zero than the law.

    The law is evaluated on the logged speed and position error themselves, so a jitter of the
    logged speed cannot be why a sample is left out.
    """
    from labkit.verdict import evidence

    run = real_runs[name]
    v = judge_run(run, report_design, sample_time_s=T)
    ev = evidence(run, report_design)
    assert v.n_dropped > 0 and v.n_dropped_reversing == v.n_dropped
    assert 1.0 < v.dropped_nearer_zero_pwm < 2.5
    dropped = ~ev.kept
    logged = ev.law_pwm + ev.fitted_residual_pwm
    assert np.all(np.abs(logged[dropped]) < np.abs(ev.law_pwm[dropped]))  # every one of them nearer zero
    # elsewhere the logged drive is not nearer zero than the law's on average
    same_sign = ~ev.reverses & (np.abs(ev.increment_pwm) > 0.5)
    assert abs(np.mean(np.abs(ev.law_pwm[same_sign]) - np.abs(logged[same_sign]))) < 0.1
    assert any("the drive reverses" in r for r in v.reasons)
