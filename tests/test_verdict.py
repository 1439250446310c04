"""The verdict "was this run made with this design?" (labkit.verdict), from the law identified from the run.

References: the report's design (A = 11667, B = 0.143, T = 8 ms, τ = 41 ms, gear 38.4) and the
course's A_MORRIS.M and B_MORRIS.M, made with it (rig-facts); the book's design is the graphical
fit of data/ROT445.M, whose c0 is 2.3 % above the report's. The virtual runs here are made in the
test by the virtual rig with the coefficients as typed (labkit.rig.round_controller); synthetic
runs by labkit.law.law_sample, the rig's law, which the verdict does not use.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import example, given
from hypothesis import strategies as st

from draws import settings

from labkit import rig
from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.fit import fit_step
from labkit.identify import CoefficientDifference
from labkit.io import read_run, read_step_test
from labkit.law import RigController, law_sample
from labkit.units import PWM_PER_VOLT, RAD_PER_COUNT
from labkit.verdict import (MAX_STDERR, REASON_CODES, TOLERANCE, NotIdentified, SampleTimeCheck, ShapeCheck,
                            TooLittleMotion, judge_run)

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


def virtual_run(controller: RigController, arm_mm: float, seed: int, T_s: float = T) -> pd.DataFrame:
    """The virtual rig's run of the course's profile with ``controller`` typed into it."""
    return rig.simulate_run(rig.load_params(), arm_mm, rig.course_profile(), rig.round_controller(controller),
                            T_s=T_s, seed=seed, warn=False).frame()


@pytest.fixture(scope="module")
def virtual_runs(report_design):
    return {"A": virtual_run(report_design, 445, 1), "B": virtual_run(report_design, 335, 2)}


def scaled(c: RigController, gain: float = 0.0, two_K: float = 0.0) -> RigController:
    """c with c0 and c1 (its gain) and 2K moved by the given fractions."""
    return dataclasses.replace(c, c0=c.c0 * (1 + gain), c1=c.c1 * (1 + gain), two_K=c.two_K * (1 + two_K))


@pytest.mark.parametrize("name", ["A", "B"])
def test_virtual_runs_are_made_with_the_design_that_made_them(virtual_runs, report_design, name) -> None:
    v = judge_run(virtual_runs[name], report_design, sample_time_s=T)
    assert v.made_with_design and v.tells and v.same_T and v.off == ()
    kinds = [type(r) for r in v.reasons]
    assert kinds == [SampleTimeCheck, *[CoefficientDifference] * 4, ShapeCheck]
    assert {r.code for r in v.reasons} <= set(REASON_CODES)
    assert [d.name for d in v.differences] == ["a2", "c0", "c1", "two_K"]
    assert v.shape_matches
    # the law that made the run leaves only rounding: hardly a sample beyond the 1-unit bound
    assert v.n_unsaturated > 1900 and v.n_dropped <= 2
    for d in v.differences:
        assert abs(d.stderrs) < 4, d


@pytest.mark.parametrize("name", ["A", "B"])
def test_virtual_runs_were_not_made_with_the_books_design(virtual_runs, report_design, book_design, name) -> None:
    """The graphical fit's c0 is 2.3 % above the report's, its 2K the same: the verdict names c0 and c1, not 2K."""
    assert book_design.c0 / report_design.c0 - 1 == pytest.approx(0.023, abs=0.001)
    v = judge_run(virtual_runs[name], book_design, sample_time_s=T)
    assert not v.made_with_design and v.tells
    assert v.off == ("c0", "c1")
    assert v.difference("c0").rel_diff == pytest.approx(report_design.c0 / book_design.c0 - 1, abs=0.006)


@pytest.mark.parametrize(("gain", "two_K", "off"), [(-0.03, 0, ("c0", "c1")), (0.03, 0, ("c0", "c1")),
                                                    (0, -0.5, ("two_K",)), (0, 1.0, ("two_K",))])
@pytest.mark.parametrize("name", ["A", "B"])
def test_perturbed_designs_are_refused(virtual_runs, report_design, name, gain, two_K, off) -> None:
    v = judge_run(virtual_runs[name], scaled(report_design, gain, two_K), sample_time_s=T)
    assert not v.made_with_design
    assert v.off == off


def test_another_sample_time_is_refused(virtual_runs, report_design) -> None:
    v = judge_run(virtual_runs["A"], report_design, sample_time_s=0.005)
    assert not v.made_with_design and not v.same_T
    assert v.run_T_s == pytest.approx(T) and v.design_T_s == 0.005
    assert v.reasons[0] == SampleTimeCheck(run_T_s=v.run_T_s, design_T_s=0.005) and not v.reasons[0].same


# ----------------------------------------------------------------------------- runs made with another design


#: A real lab whose runs were made with another controller than its lab file's (issue 21).
LAB = {"A": 11686.0, "B": 0.1039, "T": 0.008, "tau": 0.048, "gear_ratio": 38.4}


@pytest.fixture(scope="module")
def lab_design():
    return design_chain(**LAB).controller()


@pytest.mark.parametrize(("made_with", "off"), [
    ({"B": 0.110}, ("c0", "c1")),          # another plant: c0 grows about as B does
    ({"tau": 0.041}, ("a2", "c0", "c1", "two_K")),  # another τ: b0 and so a2 and c0, and the breakaway K
    ({"T": 0.010}, None),                  # another sample time: the run's own
])
def test_runs_made_with_another_design_are_not_made_with_the_lab_files(lab_design, made_with, off) -> None:
    values = {**LAB, **made_with}
    run = virtual_run(design_chain(**values).controller(), 335, 5, T_s=values["T"])
    v = judge_run(run, lab_design, sample_time_s=LAB["T"])
    assert not v.made_with_design
    if off is None:
        assert not v.same_T and v.run_T_s == pytest.approx(0.010)
    else:
        assert v.same_T and v.off == off


def test_a_run_made_with_K_doubled_is_off_in_2K_alone(lab_design) -> None:
    run = virtual_run(dataclasses.replace(lab_design, two_K=2 * lab_design.two_K), 335, 6)
    v = judge_run(run, lab_design, sample_time_s=T)
    assert not v.made_with_design and v.tells and "two_K" in v.off
    assert v.difference("two_K").rel_diff == pytest.approx(1.0, abs=0.1)
    assert not any(isinstance(r, TooLittleMotion) for r in v.reasons)  # a number off tells on its own


# ----------------------------------------------------------------------------- runs that cannot tell


def run_frame(error, speed, pwm, T_s=T) -> pd.DataFrame:
    import pandas as pd

    n = len(pwm)
    return pd.DataFrame({
        "time_s": T_s * np.arange(n),
        "error_counts": np.asarray(error, dtype=float),
        "motor_speed_counts_per_s": np.asarray(speed, dtype=float),
        "pwm": np.asarray(pwm, dtype=float),
    })


@pytest.mark.parametrize(("n", "cause"), [(3, "few_samples"), (2000, "not_excited")])
def test_a_run_at_rest_cannot_tell(report_design, n, cause) -> None:
    v = judge_run(run_frame(np.zeros(n), np.zeros(n), np.zeros(n)), report_design, sample_time_s=T)
    assert not v.made_with_design and not v.tells
    assert v.identification is None and v.differences == () and v.shape is None
    assert v.reasons[1:] == (NotIdentified(cause=cause),) and v.not_identified == cause
    assert v.difference("c0") is None and v.n_used == 0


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


def test_a_run_that_barely_moves_cannot_tell(report_design) -> None:
    """Small random nudges of speed and error: the law moves the PWM by a unit or two, too little to tell 1.5 %."""
    rng = np.random.default_rng(4)
    n = 400
    speed = 125.0 * rng.integers(-2, 3, n)
    err = rng.integers(-1, 2, n).astype(float)
    pwm = drive(report_design, err, speed)
    assert 1 <= np.abs(pwm).max() <= 10
    v = judge_run(run_frame(err, speed, pwm), report_design, sample_time_s=T)
    assert not v.made_with_design and not v.tells and v.off == ()
    slack = [r for r in v.reasons if isinstance(r, TooLittleMotion)]
    assert slack and all(r.rel_stderr > r.limit for r in slack)
    assert any(r.name in ("c0", "c1") and r.limit == MAX_STDERR for r in slack)


# ----------------------------------------------------------------------------- any law


def synthetic_run(controller: RigController, seed: int, n: int = 600) -> pd.DataFrame:
    """A run made by the law: noisy speed that follows the drive a little (so the PWM stays off the clip)."""
    import pandas as pd

    rng = np.random.default_rng(seed)
    g = RAD_PER_COUNT * PWM_PER_VOLT * controller.c0
    # a speed change that moves the PWM by about 40 units (a few per cent of the samples at the clip); the
    # logged PWM is rounded, and plain least squares on its rounded past puts a small a2 0.1-0.3 standard
    # errors high, where the identification's two-stage fit leaves it within 0.1 (200 runs of a2 = 0.02, 0.03)
    S = 40.0 / g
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
# found by hypothesis: a2 = 0.029 from a run made with itself comes out 3.06 standard errors (4.3 %) low, "off"
@example(controller=RigController(a1=0.970703125, a2=0.029296875, c0=0.7923515487747048, c1=-0.7420903376899564, two_K=65.75),
         seed=6223, size=0.0625, sign=-1.0)
# found by hypothesis: 2K = 50 from a run made with itself comes out 4.77 standard errors (0.43 %) low
@example(controller=RigController(a1=0.8515625, a2=0.1484375, c0=0.5, c1=-0.4482421875, two_K=50.0),
         seed=303711, size=0.0625, sign=-1.0)
def test_any_law_is_told_from_itself_scaled(controller, seed, size, sign) -> None:
    run = synthetic_run(controller, seed)
    same = judge_run(run, controller, sample_time_s=T)
    # The law itself comes out within its standard errors: never 5 of them away. Not 4.5: the estimates' tails are
    # about twice the normal's beyond 3 standard errors (2K of the law of the second example over 20 000 seeds:
    # 87 beyond 3, 3 beyond 4, at most 4.35; the normal's 54 and 1.3), and hypothesis found that law 4.77 away
    # with seed 303711 (no sample rejected: the statistics, not the fit, which scipy's least_squares repeats).
    # "Off" it can be, by chance, as any run made with its design: beyond 3 standard errors once in 370 for a
    # number whose 3 standard errors exceed the 1.5 % tolerance, as a2's do in most examples (so that
    # `same.off == ()` failed about one CI run in 20, 25 examples each, with estimates that are not biased).
    assert all(abs(d.stderrs) < 5.0 for d in same.differences), same.differences
    v = judge_run(run, scaled(controller, gain=sign * size), sample_time_s=T)
    assert not v.made_with_design
    assert {"c0", "c1"} & set(v.off) and set(v.off) - {"c0", "c1"} <= set(same.off)
    for d in v.differences:  # c0 and c1 come out the scaling's inverse (c1 is negative: its sign turns)
        if d.name in ("c0", "c1"):
            expected = (1 / (1 + sign * size) - 1) * (1 if d.name == "c0" else -1)
            assert d.rel_diff == pytest.approx(expected, abs=4 * d.rel_stderr + 1e-3)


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
    assert v.made_with_design and v.tells, v.reasons
    # the real rig's jitter: a few samples beyond rounding; c0 off by more than noise (A: 5 standard errors), not the tolerance
    assert 0 < v.n_dropped < 0.05 * v.n_unsaturated
    assert abs(v.difference("c0").rel_diff) < 0.011


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["A", "B"])
def test_real_runs_were_not_made_with_other_designs(real_runs, report_design, book_design, name) -> None:
    near = design_chain(A=11667.0 / 1.023, B=0.143, **REPORT_CHAIN).controller()  # c0 2.3 % away
    assert near.c0 / report_design.c0 - 1 == pytest.approx(0.023, abs=1e-3)
    other_tau = design_chain(A=11667.0, B=0.143, T=T, tau=0.048, gear_ratio=38.4).controller()
    for design, off in ((book_design, {"c0", "c1"}), (near, {"c0", "c1"}), (scaled(report_design, gain=-0.03), {"c0"}),
                        (dataclasses.replace(report_design, two_K=report_design.K), {"two_K"}),
                        (other_tau, {"a2", "c0"})):
        v = judge_run(real_runs[name], design, sample_time_s=T)
        assert not v.made_with_design and off <= set(v.off), (design, v.off)


@pytest.mark.realdata
@pytest.mark.parametrize("name", ["A", "B"])
def test_the_samples_a_real_run_leaves_out_are_reversals_of_its_drive(real_runs, report_design, name) -> None:
    """On the course's runs every sample the identification leaves out is one where the drive changes sign,
    logged 1 to 2.5 units nearer zero than the law gives (A_MORRIS.M: 50 samples)."""
    v = judge_run(real_runs[name], report_design, sample_time_s=T)
    assert v.n_dropped > 0 and v.n_dropped_reversing == v.n_dropped
    assert 1.0 < v.dropped_nearer_zero_pwm < 2.5


def test_a_virtual_run_leaves_no_sample_out(virtual_runs, report_design) -> None:
    v = judge_run(virtual_runs["B"], report_design, sample_time_s=T)
    assert v.n_dropped == v.n_dropped_reversing == 0 and math.isnan(v.dropped_nearer_zero_pwm)


# ----------------------------------------------------------------------------- how sure the verdict is


def test_the_standard_errors_match_virtual_runs_that_differ_only_in_their_encoders(report_design) -> None:
    """Runs of the virtual rig with the report's design, each with other sub-count phases of its encoders:
    the spread of each identified number over them is its standard error (Newey–West, from one run)."""
    from labkit.rig import course_profile, load_params, round_controller, simulate_runs_batch

    n = 40
    off = np.random.default_rng(3).uniform(0.0, 1.0, (2, n))
    b = simulate_runs_batch([load_params()] * n, 445.0, course_profile(), round_controller(report_design),
                            encoder_offsets=off, warn=False)
    verdicts = [judge_run(run_frame(b.setpoint_counts - b.output_counts[:, j], b.motor_speed_counts_per_s[:, j],
                                    b.pwm[:, j]), report_design, sample_time_s=T) for j in range(n)]
    assert sum(v.made_with_design for v in verdicts) >= n - 2  # 3 standard errors: hardly ever off by chance
    for i, name in enumerate(("a2", "c0", "c1", "two_K")):
        values = [v.differences[i].identified for v in verdicts]
        se = np.mean([v.differences[i].stderr for v in verdicts])
        assert 0.6 < np.std(values, ddof=1) / se < 1.5, name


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


# ----------------------------------------------------------------------------- the design's own law (the figure)


def test_evidence_is_the_residual_of_the_rigs_law_written_out(virtual_runs, report_design) -> None:
    """r(k) = p(k) − a1·p(k−1) − a2·p(k−2) − g·(c0·e(k) + c1·e(k−1)), e from the log (rig-facts)."""
    from labkit.verdict import evidence

    c = rig.round_controller(report_design)  # what the rig ran
    run = virtual_runs["A"]
    ev = evidence(run, c)
    p = run["pwm"].to_numpy(float)
    e = RAD_PER_COUNT * (c.two_K * run["error_counts"].to_numpy(float)
                         - run["motor_speed_counts_per_s"].to_numpy(float))
    k = np.array([i for i in range(2, p.size) if abs(p[i]) < 126])
    u = PWM_PER_VOLT * (c.c0 * e[k] + c.c1 * e[k - 1])
    assert ev.increment_pwm == pytest.approx(u, abs=1e-9)
    assert ev.residual_pwm == pytest.approx(p[k] - c.a1 * p[k - 1] - c.a2 * p[k - 2] - u, abs=1e-9)
    # made with this law: every residual is the rounding of three outputs, within 1 unit
    assert np.all(np.abs(ev.residual_pwm) <= 1.0 + 1e-9) and ev.kept.all()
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


def test_the_rounding_covariance_is_the_spread_of_rounding_alone(virtual_runs, report_design) -> None:
    """A Monte Carlo of the rounding itself on a virtual run's samples: δ(k) independent and uniform over ±½ unit.

    d(k) = δ(k) − a1·δ(k−1) − a2·δ(k−2), so neighbouring residuals are correlated; the covariance
    of the figure's fit must be the spread of the fit over many such draws.
    """
    from labkit.law import run_arrays
    from labkit.verdict import evidence, rounding_covariance

    c = rig.round_controller(report_design)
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
