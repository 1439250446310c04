"""The facts chapters 1-5 state, each against an independent computation.

- chapter 3: the cancelled plant pole a is excited by a set-point step in neither the drive nor the
  speed, and it shows in the speed after a disturbance at the plant's input, dying away with B
  (tested on the closed-loop transfer functions python-control builds with ``feedback``);
- chapter 4: the typed-2K loop's damping and overshoot (ζ ≈ 0.69, about 5 % for the report's
  design), the double pole's 10–90 % rise of 3.36 τc and 2 % settling of 5.83 τc (against a
  simulation), and K_max bounding the stable gains of the linear loop;
- chapter 1: A and B against a least-squares fit in its standard errors; the step test a given
  A and B are set against.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st

from draws import settings

from labkit.config import DEFAULT_LAB
from labkit.design import cancellation, design_chain, double_pole_time, outer_loop, ragazzini
from labkit.errors import LabkitError
from labkit.fit import fit_difference, fit_step, lsq_differences
from labkit.lab import Lab
from labkit.locus import root_locus
from labkit.metrics import step_metrics
from labkit.plant import velocity_plant

DATA = DEFAULT_LAB.parent


@pytest.fixture(scope="module")
def report():
    return design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)


def _inner(A, B, T, tau):
    return ragazzini(velocity_plant(A, B, T), tau)


inners = st.builds(_inner, A=st.floats(2000.0, 40000.0), B=st.floats(0.03, 0.5), T=st.floats(0.002, 0.02),
                   tau=st.floats(0.015, 0.2))


def _step(H, n):
    """The first n samples of the unit-step response of the discrete SISO transfer function H (from rest).

    scipy's lfilter runs H's own difference equation (its numerator and denominator in powers of z, the
    numerator padded with leading zeros for the delay), in C. python-control's forced_response gives the
    same samples (within 2e-12 of the response's scale over 1 500 random loops) through a state-space model
    and scipy's dlsim, a Python loop over the samples that took 2 s of the fast suite's CPU.
    """
    from scipy.signal import lfilter

    assert H.dt and H.ninputs == H.noutputs == 1, H
    num, den = (np.trim_zeros(np.asarray(c[0][0], dtype=float), "f") for c in (H.num, H.den))
    num = np.concatenate([np.zeros(den.size - num.size), num])
    return lfilter(num, den, np.ones(n))


def _modes(y, poles, start):
    """Least-squares amplitudes of c + Σ d_i p_i^k over samples k ≥ start (c the final value)."""
    k = np.arange(start, y.size)
    M = np.column_stack([np.ones(k.size)] + [p ** k for p in poles])
    coef, *_ = np.linalg.lstsq(M, y[start:], rcond=None)
    return coef


# ---------------------------------------------------------------- chapter 3: the cancelled pole
@settings(deadline=None, max_examples=40)
@given(inners)
def test_a_set_point_step_excites_the_cancelled_mode_in_neither_the_drive_nor_the_speed(inner):
    import control

    Gc, Gv, a, zp = inner.Gc, inner.plant.Gv_z, inner.plant.a, inner.zp
    assume(abs(a - zp) > 0.02)  # two modes the fit can tell apart
    n = 400
    drive = _step(control.feedback(Gc, Gv), n)         # drive per speed request, built by python-control
    speed = _step(control.feedback(Gc * Gv, 1), n)     # speed per speed request
    for y in (drive, speed):
        c, d_zp, d_a = _modes(y, (zp, a), 3)
        scale = max(abs(d_zp), abs(c))
        assert abs(d_a) <= 1e-6 * scale, (d_a, d_zp)   # no a^k in it: it settles with τ alone
    # and the closed form the chapter shows is the drive python-control gives
    assert np.allclose(_step(cancellation(inner).drive_per_request, n), drive, rtol=1e-9, atol=1e-12)


@settings(deadline=None, max_examples=40)
@given(inners)
def test_the_cancelled_mode_shows_in_the_speed_after_a_disturbance_and_dies_away_with_B(inner):
    import control

    hidden = cancellation(inner)
    Gc, Gv, a, zp = inner.Gc, inner.plant.Gv_z, inner.plant.a, inner.zp
    assume(abs(a - zp) > 0.02)
    n = 600
    speed = _step(control.feedback(Gv, Gc), n)         # speed per volt added at the plant's input
    assert np.allclose(_step(hidden.speed_per_disturbance, n), speed, rtol=1e-9, atol=1e-12)
    c, d_zp, d_a = _modes(speed, (zp, a), 3)
    assert abs(c) <= 1e-6 * abs(d_a)                    # the integrator takes the speed back to the request
    assert d_a == pytest.approx(hidden.disturbance_modes[0], rel=1e-6)
    assert d_zp == pytest.approx(hidden.disturbance_modes[1], rel=1e-6, abs=1e-9 * abs(d_a))
    assert abs(d_a) > 1e-3 * abs(hidden.speed_per_disturbance.num_array[0, 0][0])
    k = np.arange(n)
    predicted = hidden.disturbance_modes[0] * a ** k + hidden.disturbance_modes[1] * zp ** k
    assert np.allclose(speed[2:], predicted[2:], rtol=1e-8, atol=1e-12 * abs(d_a))
    assert hidden.B_s == pytest.approx(-inner.plant.T_s / math.log(a)) and hidden.slower == hidden.B_s / inner.tau_s


def test_tau_equal_to_B_makes_one_double_pole_and_no_two_modes():
    assert cancellation(_inner(11667.0, 0.1, 0.008, 0.1)).disturbance_modes is None


def test_the_reports_cancelled_mode_is_three_and_a_half_times_slower_than_tau(report):
    import control

    hidden = cancellation(report.inner)
    assert hidden.slower == pytest.approx(0.143 / 0.041)
    assert np.all(np.abs(control.poles(hidden.drive_per_request) - report.inner.zp) < 1e-12)


# ---------------------------------------------------------------- chapter 4: K, 2K and the double pole
def test_the_double_pole_times_against_a_simulation():
    from labkit.design import DOUBLE_POLE_RISE_TAUS, DOUBLE_POLE_SETTLING_TAUS

    import control

    tau = 0.1
    H = control.tf([1.0], [tau * tau, 2 * tau, 1.0])  # 1/(1 + τs)²
    # step_metrics interpolates its crossings: 20 001 samples already put both times within 2e-7 τc of
    # the closed form (200 001 took seven times as long for 1e-9), far inside the 1e-3 asked here
    t = np.linspace(0.0, 20 * tau, 20_001)
    y = np.asarray(control.step_response(H, T=t).outputs).reshape(-1)
    m = step_metrics(t, y, 0.0, 1.0, 0.0)
    assert m.rise_time_s / tau == pytest.approx(DOUBLE_POLE_RISE_TAUS, abs=1e-3)
    assert m.settling_time_s / tau == pytest.approx(DOUBLE_POLE_SETTLING_TAUS, abs=1e-3)
    assert round(DOUBLE_POLE_RISE_TAUS, 2) == 3.36 and round(DOUBLE_POLE_SETTLING_TAUS, 1) == 5.8
    for f in (0.1, 0.5, 0.9, 0.98):
        x = double_pole_time(f)
        assert 1 - (1 + x) * math.exp(-x) == pytest.approx(f, abs=1e-12)
    with pytest.raises(LabkitError, match="between 0 and 1"):
        double_pole_time(1.0)


@settings(deadline=None, max_examples=30)
@given(inners, st.floats(10.0, 80.0))
def test_the_designed_loop_rises_and_settles_as_its_double_pole_says_within_a_sample(inner, gear):
    import control

    outer = outer_loop(inner, gear)
    T = inner.plant.T_s
    closed = control.feedback(outer.K_break * outer.G, 1)
    n = int(12 * outer.double_pole_settling_s / T) + 50
    t = np.arange(n) * T
    y = _step(closed, n)
    m = step_metrics(t, y, 0.0, 1.0, 0.0)
    assert abs(m.rise_time_s - outer.double_pole_rise_s) < T
    assert abs(m.settling_time_s - outer.double_pole_settling_s) < T
    assert m.overshoot_pct < 1e-6


def test_the_reports_design_with_2K_typed(report):
    """The issue's numbers: ζ ≈ 0.69 and about 5 % overshoot; the chapter's 283 and 491 ms."""
    import control

    loc = root_locus(report.outer)
    doubled = loc.closed_loop(2 * report.outer.K_break)
    assert doubled.complex_pair and doubled.damping == pytest.approx(0.689, abs=0.001)
    assert doubled.pair_overshoot_pct == pytest.approx(5.03, abs=0.01)
    closed = control.feedback(2 * report.outer.K_break * report.outer.G, 1)
    y = _step(closed, 400)
    assert doubled.overshoot_pct == pytest.approx(100 * (y.max() - 1), rel=1e-9)
    assert doubled.overshoot_pct == pytest.approx(5.03, abs=0.01)
    assert 1e3 * report.outer.double_pole_rise_s == pytest.approx(282.5, abs=0.1)
    assert 1e3 * report.outer.double_pole_settling_s == pytest.approx(490.8, abs=0.1)
    at_break = loc.closed_loop(report.outer.K_break)
    assert not at_break.complex_pair and at_break.damping == pytest.approx(1.0, abs=1e-9)
    assert at_break.overshoot_pct == pytest.approx(0.0, abs=1e-9)
    below = loc.closed_loop(0.5 * report.outer.K_break)
    assert not below.complex_pair and below.damping > 1 and below.overshoot_pct < 1e-9


@settings(deadline=None, max_examples=40)
@given(inners, st.floats(10.0, 80.0))
def test_K_max_bounds_the_stable_gains_of_the_linear_loop(inner, gear):
    import control

    outer = outer_loop(inner, gear)
    loc = root_locus(outer)
    assert loc.K_limit == min(loc.K_pair_limit, loc.K_real_limit)
    for K, stable in ((0.999 * loc.K_limit, True), (1.001 * loc.K_limit, False)):
        poles = control.poles(control.feedback(K * outer.G, 1))
        assert (np.max(np.abs(poles)) < 1.0) == stable
        assert loc.closed_loop(K).stable == stable
    assert loc.closed_loop(1.001 * loc.K_limit).overshoot_pct is None


# ---------------------------------------------------------------- chapter 1: a plant against a fit
def test_fit_difference_counts_the_least_squares_standard_errors():
    lab = Lab.load(DEFAULT_LAB)
    g, q = lab.fits["graphical"], lab.fits["lsq"]
    d = fit_difference(g.A_counts_per_s_per_V, g.B_s, q)
    assert d.dA_counts_per_s_per_V == g.A_counts_per_s_per_V - q.A_counts_per_s_per_V
    assert d.A_in_stderr == abs(d.dA_counts_per_s_per_V) / q.A_stderr
    assert d.B_in_stderr == abs(g.B_s - q.B_s) / q.B_stderr
    assert d.B_rel == pytest.approx(g.B_s / q.B_s - 1)
    assert fit_difference(q.A_counts_per_s_per_V, q.B_s, q).A_in_stderr == 0.0
    with pytest.raises(LabkitError, match="no standard errors"):
        fit_difference(11667.0, 0.143, g)


def test_lsq_differences_set_every_plant_against_the_least_squares_fit():
    lab = Lab.load(DEFAULT_LAB)
    fits = dict(lab.fits)
    d = lsq_differences(fits, given=(11667.0, 0.143))
    assert list(d) == ["given", "graphical", "lsq"]  # the given plant first, as the fit table's rows
    assert d["given"] == fit_difference(11667.0, 0.143, fits["lsq"])
    assert d["lsq"].A_in_stderr == d["lsq"].B_in_stderr == 0.0  # the fit against itself
    assert lsq_differences({"graphical": fits["graphical"]}, given=(11667.0, 0.143)) == {}  # no least squares


def test_a_given_plant_is_set_against_the_step_test_it_matches(lab_toml):
    g = fit_step(Lab.load(DEFAULT_LAB).part_b.step, method="graphical")
    lab = Lab.load(lab_toml(
        design={"A": round(g.A_counts_per_s_per_V), "B": round(g.B_s, 4), "sample_time": 0.008, "tau": 0.041,
                "gear_ratio": 38.4},
        part_a={"run_file": DATA / "A_VIRTUAL.M", "step_file": DATA / "ROT445.M", "arm_mm": 445},
        part_b={"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / "ROT335.M", "arm_mm": 335}))
    assert lab.step is None and lab.reference_step.path.name == "ROT335.M"
    assert lab.plant_match.matched.path == lab.reference_step.path
    shipped = Lab.load(DEFAULT_LAB)
    assert shipped.reference_step is shipped.step
