"""Identification of the law from a run alone (labkit.identify) on virtual and synthetic runs."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit import rig
from labkit.errors import LabkitError
from labkit.identify import Identification, identify_run
from labkit.law import RigController

#: The controller the virtual run is made with: the report's design, not rounded.
MADE_WITH = RigController(a1=0.912193529, a2=0.087806471, c0=0.364093610, c1=-0.344284017, two_K=222.80135)


@pytest.fixture(scope="module")
def virtual_run() -> pd.DataFrame:
    import pandas as pd

    sim = rig.simulate_run(rig.load_params(), 445, rig.course_profile(), MADE_WITH,
                           switches=replace(rig.FULL, coefficient_rounding=False), seed=7)
    return sim.frame()


def test_identify_recovers_the_controller_of_a_virtual_run(virtual_run):
    ident = identify_run(virtual_run)
    assert ident.a1 + ident.a2 == pytest.approx(1.0, abs=1e-12)
    assert ident.K == pytest.approx(ident.two_K / 2)
    assert ident.stderr["K"] == pytest.approx(ident.stderr["two_K"] / 2)
    assert ident.two_K == pytest.approx(MADE_WITH.two_K, rel=0.02)
    for name in ("a2", "c0", "c1", "two_K"):
        assert abs(getattr(ident, name) - getattr(MADE_WITH, name)) < 4 * ident.stderr[name] + 1e-3, name
    assert ident.match_within_1_pwm > 0.98
    assert 0 < ident.n_used <= len(virtual_run) - 4
    assert ident.controller() == RigController(a1=ident.a1, a2=ident.a2, c0=ident.c0, c1=ident.c1, two_K=ident.two_K)


def test_identify_is_deterministic(virtual_run):
    assert identify_run(virtual_run) == identify_run(virtual_run.copy())


def test_identify_refuses_a_run_at_rest():
    import pandas as pd

    n = 200
    df = pd.DataFrame({"time_s": np.arange(n) * 0.008, "error_counts": np.zeros(n),
                       "motor_speed_counts_per_s": np.zeros(n), "pwm": np.zeros(n)})
    with pytest.raises(LabkitError, match="excite"):
        identify_run(df)


def _two_error_spikes(seed: int) -> pd.DataFrame:
    """68 samples of noise PWM and speed; the position error is zero except at two samples."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    n = 68
    err = np.zeros(n)
    err[30], err[55] = 3.0, -3.0
    return pd.DataFrame({"time_s": np.arange(n) * 0.008, "error_counts": err,
                         "motor_speed_counts_per_s": rng.integers(-3, 4, n) * 125.0,
                         "pwm": rng.integers(-2, 3, n).astype(float)})


def test_a_singular_identification_is_one_labkit_error():
    # Seed 3: the two samples with an error are the ones dropped as outliers, so the kept
    # samples leave 2K without data and the least-squares covariance is singular.
    # (It was a numpy.linalg.LinAlgError traceback.)
    with pytest.raises(LabkitError, match=r"run DataFrame: .*do not determine it"):
        identify_run(_two_error_spikes(3))


@pytest.mark.parametrize("seed", range(12))
def test_identification_of_noise_fails_only_with_labkit_error(seed):
    try:
        ident = identify_run(_two_error_spikes(seed))
    except LabkitError as exc:
        assert str(exc).startswith("run DataFrame: ") and "\n" not in str(exc)
    else:
        assert isinstance(ident, Identification) and ident.two_K > 0


# ----------------------------------------------------------------------------- which number of a law is off


def _ident(**values) -> Identification:
    base = dict(T_s=0.008, a1=0.912, a2=0.088, c0=0.364, c1=-0.344, two_K=222.8, K=111.4,
                stderr={"a1": 0.002, "a2": 0.002, "c0": 0.0007, "c1": 0.0007, "two_K": 3.0, "K": 1.5},
                match_within_1_pwm=0.99, n_used=1900, n_rejected=0, residual_rms_pwm=0.4)
    return Identification(**{**base, **values})


def test_a_number_is_off_when_it_is_beyond_three_standard_errors_and_the_tolerance():
    from labkit.identify import law_difference

    design = RigController(a1=0.912, a2=0.088, c0=0.364, c1=-0.344, two_K=222.8)
    # c0 1 % off at 5 standard errors (A_MORRIS.M's case): more than noise, less than the tolerance: not off
    # c1 2 % off at 10 standard errors: off; 2K 2 % off but within 3 standard errors: not off
    found = {d.name: d for d in law_difference(_ident(c0=0.364 * 0.99, c1=-0.344 * 1.02, two_K=222.8 * 1.02), design)}
    assert list(found) == ["a2", "c0", "c1", "two_K"]
    assert [found[n].off for n in found] == [False, False, True, False]
    assert found["c0"].rel_diff == pytest.approx(-0.01) and found["c0"].stderrs == pytest.approx(-0.00364 / 0.0007)
    assert found["c1"].rel_diff == pytest.approx(-0.02)  # c1 is negative: larger in magnitude is a negative change
    assert found["two_K"].rel_stderr == pytest.approx(3.0 / 222.8)


def test_the_books_design_has_its_c0_and_c1_off_and_its_2K_right(virtual_run):
    """The graphical fit of the virtual ROT445.M changes c0 and c1 by 2.3 % and K hardly: the law names them, not 2K."""
    from pathlib import Path

    from labkit.design import design_chain
    from labkit.fit import fit_step
    from labkit.identify import law_difference
    from labkit.io import read_step_test

    fit = fit_step(read_step_test(Path(__file__).resolve().parents[1] / "data" / "ROT445.M"), method="graphical")
    book = design_chain(A=fit.A_counts_per_s_per_V, B=fit.B_s, T=0.008, tau=0.041, gear_ratio=38.4).controller()
    ident = identify_run(virtual_run)
    off = {d.name: d.off for d in law_difference(ident, book)}
    assert off == {"a2": False, "c0": True, "c1": True, "two_K": False}
    assert not any(d.off for d in law_difference(ident, rig.report_controller()))


# ----------------------------------------------------------------------------- the fit against scipy's least_squares
# identify_run fits (a2, c0, c1, 2K) with its own Levenberg–Marquardt (labkit.identify._levenberg_marquardt), not
# scipy's least_squares, whose import would be most of the command line's time. scipy's is the oracle here: at every
# fit identify_run makes, scipy's least_squares started from our minimum finds none lower (it moves the estimates by
# less than 1e-10 of themselves), so the identification it gives agrees with ours within 1e-9 in every estimate and
# standard error; and scipy's fit from identify_run's own starts (the unconstrained linear fit, then each refit's
# previous minimum) keeps the same samples and agrees within what its termination leaves (MINPACK stops up to about
# 2e-7 short in the estimates on virtual runs with tolerances of 1e-15, up to 1.1e-5 in 2K on data/B_VIRTUAL.M with
# its defaults of 1e-8, which identify_run used).


def _scipy_fit(fun, x0, jac, curvature=None):
    """scipy's least_squares as identify_run called it (MINPACK's Levenberg–Marquardt, the Jacobian's scale), tight."""
    from scipy.optimize import least_squares

    return least_squares(fun, x0, jac=jac, method="lm", x_scale="jac", ftol=1e-15, xtol=1e-15, gtol=1e-15).x


def _scipy_from_ours(fun, x0, jac, curvature):
    """Our fit, then scipy's started from it: scipy's minimum near ours, which must be ours."""
    from labkit.identify import _levenberg_marquardt

    ours = _levenberg_marquardt(fun, x0, jac, curvature)
    theirs = _scipy_fit(fun, ours, jac)
    np.testing.assert_allclose(theirs, ours, rtol=1e-10, err_msg="scipy's least_squares moves from our minimum")
    return theirs


def _identified_with(fit, run):
    """identify_run(run) with ``fit`` as its fit (``_fit``): the Identification, or the NotIdentifiable's cause."""
    from labkit import identify

    saved, identify._fit = identify._fit, fit
    try:
        return identify_run(run)
    except identify.NotIdentifiable as exc:
        return exc.cause
    finally:
        identify._fit = saved


def assert_fit_agrees_with_scipy(run) -> None:
    from labkit.identify import _levenberg_marquardt

    ours = _identified_with(_levenberg_marquardt, run)
    polished = _identified_with(_scipy_from_ours, run)
    independent = _identified_with(_scipy_fit, run)
    if isinstance(ours, str):
        assert ours == polished == independent
        return
    for theirs, rtol_estimates, rtol_stderr in ((polished, 1e-9, 1e-9), (independent, 1e-6, 1e-5)):
        assert not isinstance(theirs, str), theirs
        assert (ours.n_used, ours.n_rejected, ours.n_rejected_reversing, ours.match_within_1_pwm) == \
            (theirs.n_used, theirs.n_rejected, theirs.n_rejected_reversing, theirs.match_within_1_pwm)
        np.testing.assert_allclose(ours.values, theirs.values, rtol=rtol_estimates)
        np.testing.assert_allclose([ours.stderr[k] for k in ours.stderr], [theirs.stderr[k] for k in ours.stderr],
                                   rtol=rtol_stderr)


def _law_run(controller: RigController, seed: int, n: int = 600):
    """A run made by the rig's law (labkit.law.law_sample) on noisy signals: speed following the drive a little."""
    import pandas as pd

    from labkit.law import law_sample
    from labkit.units import PWM_PER_VOLT, RAD_PER_COUNT

    rng = np.random.default_rng(seed)
    c = controller
    S = 40.0 / (RAD_PER_COUNT * PWM_PER_VOLT * c.c0)  # a speed change that moves the PWM by about 40 units
    err = np.round(rng.normal(0.0, S / (3.0 * c.two_K), n))
    noise = rng.normal(0.0, S, n)
    pwm, spd = np.zeros(n), np.zeros(n)
    m1 = m2 = e1 = 0.0
    for k in range(n):
        spd[k] = 125.0 * np.round((0.05 * pwm[k - 1] * S / 40.0 * (k > 0) + noise[k]) / 125.0)
        pwm[k], m, e = law_sample(err[k], spd[k], m1, m2, e1, c.a1, c.a2, c.c0, c.c1, c.two_K, True, True)
        m2, m1, e1 = m1, m, e
    return pd.DataFrame({"time_s": 0.008 * np.arange(n), "error_counts": err, "motor_speed_counts_per_s": spd,
                         "pwm": pwm})


@settings(max_examples=25, deadline=None)
@given(st.floats(0.02, 0.2), st.floats(0.1, 1.0), st.floats(0.85, 0.98), st.floats(50.0, 500.0),
       st.integers(0, 2**32 - 1))
def test_the_fit_is_scipys_on_runs_of_any_law(a2, c0, zero, two_K, seed):
    assert_fit_agrees_with_scipy(_law_run(RigController(1.0 - a2, a2, c0, -zero * c0, two_K), seed))


@settings(max_examples=8, deadline=None)
@given(st.floats(0.9, 1.1), st.floats(0.8, 1.2), st.sampled_from([225, 335, 445]), st.integers(0, 2**16))
def test_the_fit_is_scipys_on_virtual_runs(gain, gain_2K, arm_mm, seed):
    c = rig.report_controller()
    made_with = RigController(a1=c.a1, a2=c.a2, c0=gain * c.c0, c1=gain * c.c1, two_K=gain_2K * c.two_K)
    run = rig.simulate_run(rig.load_params(), arm_mm, rig.course_profile(), rig.round_controller(made_with),
                           seed=seed, warn=False).frame()
    assert_fit_agrees_with_scipy(run)


@pytest.mark.parametrize("name", ["A_VIRTUAL.M", "B_VIRTUAL.M"])
def test_the_fit_is_scipys_on_the_shipped_runs(name):
    from pathlib import Path

    from labkit.io import read_run

    assert_fit_agrees_with_scipy(read_run(Path(__file__).resolve().parents[1] / "data" / name))


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["A_MORRIS.M", "B_MORRIS.M"])
def test_the_fit_is_scipys_on_the_courses_runs(real_data_dir, name):
    from labkit.io import read_run

    assert_fit_agrees_with_scipy(read_run(real_data_dir / name))


@pytest.mark.parametrize("seed", range(12))
def test_the_fit_fails_as_scipys_does_on_noise(seed):
    """Runs of noise (tests above): where scipy's fit identifies no law, neither does ours, for the same cause."""
    from labkit.identify import _levenberg_marquardt

    ours, theirs = _identified_with(_levenberg_marquardt, _two_error_spikes(seed)), \
        _identified_with(_scipy_fit, _two_error_spikes(seed))
    assert isinstance(ours, str) == isinstance(theirs, str) and (not isinstance(ours, str) or ours == theirs)
