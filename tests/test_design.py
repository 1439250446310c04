"""Ragazzini inner loop and outer root-locus design against the report and closed forms."""

from __future__ import annotations

import dataclasses
import math
import warnings

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.law import RigController
from labkit.design import (
    Design,
    InnerDesign,
    OuterLoop,
    closed_loop_poles,
    design_chain,
    gain_at,
    outer_loop,
    ragazzini,
)
from labkit.errors import LabkitError, LabkitWarning
from labkit.plant import velocity_plant


def agrees_to(x: float, ref: float, digits: int = 4) -> bool:
    """x agrees with ref to `digits` significant figures (within one unit of the last one).

    One unit rather than half allows for the report's own rounding of intermediate values
    (its k = 0.00003728 is 2·0.08946·0.008/38.4 = 0.000037275 from the rounded b0).
    """
    unit = 10.0 ** (math.floor(math.log10(abs(ref))) - digits + 1)
    return abs(x - ref) <= unit


@pytest.fixture(scope="module")
def design() -> Design:
    return design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)


def test_report_numbers(report, design):
    d = design
    checks = {
        "Kv": d.plant.Kv_rad_per_s_per_V,
        "Gp_z_gain": d.plant.gp_z_gain,
        "z1": d.plant.z1,
        "a": d.plant.a,
        "gv": d.plant.gv,
        "zp": d.inner.zp,
        "b0": d.inner.b0,
        "c0": d.inner.c0,
        "c1": d.inner.c1,
        "a1": d.inner.a1,
        "a2": d.inner.a2,
        "k_outer": d.outer.k_outer,
        "K_break": d.outer.K_break,
        "z_break": d.outer.z_break,
    }
    bad = {k: (v, report[k]) for k, v in checks.items() if not agrees_to(v, report[k])}
    assert not bad, f"disagree with the report to 4 significant figures: {bad}"
    # the two the report prints to 5 figures
    assert agrees_to(d.outer.K_break, report["K_break"], 5)
    assert agrees_to(d.outer.z_break, report["z_break"], 5)
    # eq. 20: k·K
    assert agrees_to(d.outer.k_outer * d.outer.K_break, report["open_loop_gain_K"], 4)


def test_rlocfind_gain_near_the_breakaway(report, design):
    # the report picked a point next to the breakaway with rlocfind: 111.39
    assert gain_at(design.outer, report["z_break"]) == pytest.approx(report["K_rlocfind"], abs=0.015)


def test_closed_loop_time_constant(design):
    # the notes: a closed-loop time constant of about 84 ms
    assert design.outer.closed_loop_tau_s == pytest.approx(0.084, abs=0.0005)
    # that of the largest numerical pole at K_break (np.roots splits the double pole by ~1e-8)
    r = max(abs(p) for p in closed_loop_poles(design.outer, design.outer.K_break))
    assert design.outer.closed_loop_tau_s == pytest.approx(-0.008 / math.log(r), rel=1e-6)


def test_controller_factored_form(design):
    i, p = design.inner, design.plant
    # Gc = c0 z (z - a)/((z - 1)(z + a2)), the report's eq. 15
    for z in (0.3 + 0.4j, -0.5j, 2.0, np.exp(0.9j)):
        expected = i.c0 * z * (z - p.a) / ((z - 1) * (z + i.a2))
        assert complex(i.Gc(z)) == pytest.approx(expected, rel=1e-9)
    np.testing.assert_allclose(np.sort(i.Gc.poles().real), [-i.a2, 1.0], atol=1e-12)


def test_gc_from_control_algebra_matches_closed_form(design):
    import control

    i, p = design.inner, design.plant
    one = control.tf([1.0], [1.0], p.T_s)
    gc_algebra = control.minreal(i.F / (p.Gv_z * (one - i.F)), tol=1e-7, verbose=False)
    assert len(gc_algebra.poles()) == 2
    num = np.asarray(gc_algebra.num[0][0], float)
    den = np.asarray(gc_algebra.den[0][0], float)
    num, den = num / den[0], den / den[0]
    num = np.concatenate([num, [0.0]]) if num.size == 2 else num  # (c0 z^2 + c1 z) may lose its trailing 0
    np.testing.assert_allclose(num, [i.c0, i.c1, 0.0], rtol=1e-6, atol=1e-9)
    np.testing.assert_allclose(den, [1.0, -i.a1, -i.a2], rtol=1e-6, atol=1e-9)


def test_closed_inner_loop_equals_F_polynomials(design):
    import control

    i, p = design.inner, design.plant
    cl = control.minreal(control.feedback(i.Gc * p.Gv_z, 1), tol=1e-7, verbose=False)
    num = np.asarray(cl.num[0][0], float)
    den = np.asarray(cl.den[0][0], float)
    num, den = num / den[0], den / den[0]
    np.testing.assert_allclose(num, [i.b0, i.b0 * p.z1], rtol=1e-6)
    np.testing.assert_allclose(den, [1.0, -i.zp, 0.0], rtol=1e-6, atol=1e-9)


def test_closed_inner_loop_equals_F_on_the_unit_circle(design):
    i, p = design.inner, design.plant
    for w in np.linspace(0.01, math.pi - 0.01, 60):
        z = np.exp(1j * w)
        L = complex(i.Gc(z)) * complex(p.Gv_z(z))
        assert L / (1 + L) == pytest.approx(complex(i.F(z)), rel=1e-9, abs=1e-12)
    assert complex(i.F(1.0)) == pytest.approx(1.0, rel=1e-12)


def test_outer_forward_path_form(design):
    o, i = design.outer, design.inner
    k, z1, zp = o.k_outer, design.plant.z1, i.zp
    assert k == pytest.approx(2 * i.b0 * 0.008 / 38.4, rel=1e-12)
    for z in (0.5 + 0.2j, 2.0, -0.4 + 0.9j):
        assert complex(o.G(z)) == pytest.approx(k * (z + z1) / ((z - 1) * (z - zp)), rel=1e-9)


def test_breakaway_is_a_stationary_point_of_K(design):
    o = design.outer
    h = 1e-5
    K = lambda z: gain_at(o, z)  # noqa: E731
    assert K(o.z_break) == pytest.approx(o.K_break, rel=1e-12)
    # maximum of K along the real axis between zp and 1
    assert K(o.z_break - h) < o.K_break and K(o.z_break + h) < o.K_break
    assert (K(o.z_break + h) - K(o.z_break - h)) / (2 * h) == pytest.approx(0.0, abs=1e-3)


def test_breakaway_gives_a_double_pole(design):
    o = design.outer
    p1, p2 = closed_loop_poles(o, o.K_break)
    assert abs(p1.imag) < 1e-6 and abs(p2.imag) < 1e-6
    assert p1.real == pytest.approx(o.z_break, abs=1e-6)
    assert p2.real == pytest.approx(o.z_break, abs=1e-6)
    below = closed_loop_poles(o, 0.95 * o.K_break)
    above = closed_loop_poles(o, 1.05 * o.K_break)
    assert all(abs(p.imag) < 1e-12 for p in below) and abs(below[0] - below[1]) > 1e-3
    assert all(abs(p.imag) > 1e-3 for p in above)


def test_gain_at_reproduces_a_pole_of_that_gain(design):
    o = design.outer
    for K in (20.0, 111.4, 300.0, 2000.0):
        for pole in closed_loop_poles(o, K):
            assert gain_at(o, pole) == pytest.approx(K, rel=1e-9)


def test_closed_loop_poles_match_control_feedback(design):
    import control

    o = design.outer
    K = 150.0
    cl = control.feedback(K * o.G, 1)
    expected = sorted(cl.poles(), key=lambda r: (r.real, r.imag))
    got = sorted(closed_loop_poles(o, K), key=lambda r: (r.real, r.imag))
    np.testing.assert_allclose(got, expected, atol=1e-10)


def test_gain_at_the_zero_is_refused(design):
    with pytest.raises(LabkitError, match="open-loop zero"):
        gain_at(design.outer, -design.plant.z1)


def test_dataclasses_frozen(design):
    for obj in (design, design.plant, design.inner, design.outer):
        first = dataclasses.fields(obj)[0].name
        with pytest.raises(dataclasses.FrozenInstanceError):
            setattr(obj, first, None)
    assert isinstance(design.inner, InnerDesign) and isinstance(design.outer, OuterLoop)


def test_controller_uses_twice_K(design):
    c = design.controller()
    assert isinstance(c, RigController)
    assert (c.a1, c.a2, c.c0, c.c1) == (design.inner.a1, design.inner.a2, design.inner.c0, design.inner.c1)
    assert c.two_K == pytest.approx(2 * design.outer.K_break, rel=1e-15)


# ---- refusals -------------------------------------------------------------------------------------

@pytest.fixture(scope="module")
def plant():
    return velocity_plant(11667.0, 0.143, 0.008)


@pytest.mark.parametrize("tau", [0.0, -0.041])
def test_refuses_non_positive_tau(plant, tau):
    with pytest.raises(LabkitError, match="tau=.*must be positive"):
        ragazzini(plant, tau)


@pytest.mark.parametrize("T", [0.0, -0.008])
def test_refuses_non_positive_sample_time(plant, T):
    with pytest.raises(LabkitError, match="sample time T=.*must be positive"):
        ragazzini(dataclasses.replace(plant, T_s=T), 0.041)


@pytest.mark.parametrize("z1", [1.0, 1.3, -1.0, -2.0])
def test_refuses_cancelling_a_zero_on_or_outside_the_unit_circle(plant, z1):
    with pytest.raises(LabkitError, match="zero at z = .* on or outside the unit circle"):
        ragazzini(dataclasses.replace(plant, z1=z1), 0.041)


def test_refuses_cancelling_an_unstable_pole(plant):
    with pytest.raises(LabkitError, match="pole at z = 1.2 is on or outside"):
        ragazzini(dataclasses.replace(plant, a=1.2), 0.041)


@pytest.mark.parametrize("T,tau", [(0.008, 1e-6), (0.001, 1e14)])
def test_refuses_a_desired_pole_not_strictly_inside_0_1(T, tau):
    # e^(-8000) underflows to 0; e^(-1e-17) rounds to 1
    p = velocity_plant(11667.0, 0.143, T)
    with pytest.raises(LabkitError, match=r"desired pole .* not inside \(0, 1\)"):
        ragazzini(p, tau)


@pytest.mark.parametrize("gear", [0.0, -38.4, float("nan")])
def test_refuses_bad_gear_ratio(plant, gear):
    with pytest.raises(LabkitError, match="gear_ratio="):
        outer_loop(ragazzini(plant, 0.041), gear)


def test_refuses_a_zero_right_of_zp_before_taking_a_square_root(plant):
    # (1 + z1)(zp + z1) < 0: the old code took its square root first (math domain error)
    inner = ragazzini(dataclasses.replace(plant, z1=-0.9), 0.041)
    match = r"no breakaway point between zp=0\.822734 and 1 for the zero at 0\.9 \(the zero -z1 must lie left of zp\)"
    with pytest.raises(LabkitError, match=match):
        outer_loop(inner, 38.4)


def test_design_chain_passes_errors_through():
    with pytest.raises(LabkitError, match="tau="):
        design_chain(A=11667.0, B=0.143, T=0.008, tau=-1.0, gear_ratio=38.4)


def test_design_chain_takes_keywords_only():
    with pytest.raises(TypeError, match="positional"):
        design_chain(11667.0, 0.143, 0.008, 0.041, 38.4)  # type: ignore[misc]


# ---- plausibility warnings ----------------------------------------------------------------------

REPORT_INPUTS = dict(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)


def test_the_reports_design_draws_no_warning():
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        design_chain(**REPORT_INPUTS)


@pytest.mark.parametrize(
    "change,match",
    [
        # ms typed as s
        (dict(T=8.0, tau=41.0), r"T = 8 s is not shorter than the plant's time constant B = 0\.143 s"),
        (dict(T=0.05), r"T = 0\.05 s is not shorter than the desired time constant tau = 0\.041 s"),
        (dict(B=0.005), r"T = 0\.008 s is not shorter than the plant's time constant B = 0\.005 s"),
        (dict(tau=41.0), r"tau = 41 s is 287 times the plant's time constant"),
        (dict(tau=41.0), r"K = 0\.1171 typed with 2 decimals is 0\.12 \(2K = 0\.24\)"),
        (dict(tau=1e9), r"K = 4\.8e-09 typed with 2 decimals is 0\.00 \(2K = 0\.00\)"),
        (dict(tau=1e9), r"c0 = 1\.643e-11 typed with 5 decimals is 0\.00000"),
        (dict(A=1e300), r"c0 = 4\.248e-297 typed with 5 decimals is 0\.00000; c1 = -4\.017e-297 typed"),
        # A in rad/s per volt instead of counts/s per volt: one count of speed error saturates the drive
        (dict(A=8.9485),
         r"c0 = 474\.7 V per rad/s turns one count of speed change per sample into 45\.5 V, beyond the rig's 23\.625 V"),
    ],
)
def test_unit_slips_warn(change, match):
    with pytest.warns(LabkitWarning, match=match):
        d = design_chain(**(REPORT_INPUTS | change))
    assert isinstance(d, Design)


def test_warning_names_the_inputs():
    match = r"implausible design \(A=11667, B=0\.143 s, T=8 s, tau=41 s, gear_ratio=38\.4\)"
    with pytest.warns(LabkitWarning, match=match):
        design_chain(**(REPORT_INPUTS | dict(T=8.0, tau=41.0)))


# ---- extreme inputs -----------------------------------------------------------------------------

def _exponent(lo: float, hi: float):
    return st.floats(lo, hi).map(lambda e: 10.0**e)


MAGNITUDE = _exponent(-300.0, 300.0)


# 200 examples (400 before), over 600 decades of each input: the extremes where a design once took the square
# root of a negative number are pinned in test_extreme_inputs_give_a_design_or_a_labkit_error below.
@settings(max_examples=200, deadline=None, derandomize=True)
@given(A=MAGNITUDE, B=MAGNITUDE, T=MAGNITUDE, tau=MAGNITUDE, gear=MAGNITUDE)
def test_any_positive_inputs_give_a_design_or_one_labkit_error(A, B, T, tau, gear):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)  # implausible designs are expected here
        try:
            d = design_chain(A=A, B=B, T=T, tau=tau, gear_ratio=gear)
        except LabkitError:
            return
    i, o = d.inner, d.outer
    for x in (d.plant.gv, d.plant.z1, d.plant.a, i.zp, i.b0, i.c0, i.c1, i.a1, i.a2, o.k_outer, o.K_break,
              o.z_break, o.closed_loop_tau_s):
        assert math.isfinite(x)
    assert 0.0 <= d.plant.z1 < 1.0 and i.zp < o.z_break < 1.0 and o.K_break > 0.0


@pytest.mark.parametrize(
    "inputs",
    [
        dict(A=1e300, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4),  # sqrt of a negative number before
        dict(A=1e-300, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4),
        dict(A=11667.0, B=1e-300, T=1e300, tau=0.041, gear_ratio=38.4),
        dict(A=11667.0, B=0.143, T=1e-300, tau=0.041, gear_ratio=38.4),
        dict(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=1e-300),
        dict(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=1e300),
    ],
)
def test_extreme_inputs_give_a_design_or_a_labkit_error(inputs):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)
        try:
            d = design_chain(**inputs)
        except LabkitError as exc:
            assert str(exc)
        else:
            assert math.isfinite(d.outer.K_break) and d.outer.K_break > 0


def _breakaway_50_digits(T: float, tau: float, z1: float, k: float) -> tuple[float, float]:
    """z_break and K_break from the textbook formulas, evaluated with 50 digits."""
    import mpmath

    with mpmath.workdps(50):
        zp = mpmath.exp(-mpmath.mpf(T) / mpmath.mpf(tau))
        z1 = mpmath.mpf(z1)
        zb = -z1 + mpmath.sqrt((1 + z1) * (zp + z1))
        K = (1 - zb) * (zb - zp) / (mpmath.mpf(k) * (zb + z1))
        return float(zb), float(K)


@pytest.mark.parametrize("tau", [0.01, 0.041, 1.0, 41.0, 1e4, 1e9, 1e12])
def test_breakaway_gain_keeps_its_digits_when_zp_is_near_one(tau):
    """At tau = 1e9 s, zp = 1 - 8e-12: (1 - z)(z - zp) cancels to a few digits in floating point."""
    import mpmath

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)
        o = design_chain(**(REPORT_INPUTS | dict(tau=tau))).outer
    zb, K = _breakaway_50_digits(0.008, tau, o.inner.plant.z1, o.k_outer)
    assert o.z_break == pytest.approx(zb, rel=1e-15)
    assert o.K_break == pytest.approx(K, rel=1e-12)
    assert o.closed_loop_tau_s == pytest.approx(-0.008 / float(mpmath.log(mpmath.mpf(zb))), rel=1e-3)
