"""Plant, ZOH discretisation and velocity plant against the report and closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.errors import LabkitError
from labkit.plant import VelocityPlant, motor_plant, velocity_plant


def agrees_to(x: float, ref: float, digits: int = 4) -> bool:
    """x agrees with ref to `digits` significant figures (within one unit of the last one).

    One unit rather than half allows for the report's own rounding of intermediate values.
    """
    unit = 10.0 ** (math.floor(math.log10(abs(ref))) - digits + 1)
    return abs(x - ref) <= unit


@pytest.fixture(scope="module")
def report_plant():
    return velocity_plant(11667.0, 0.143, 0.008)


def test_motor_plant_is_Kv_over_s_1_plus_Bs(report):
    import control

    gp = motor_plant(report["A"], report["B"])
    assert isinstance(gp, control.TransferFunction)
    assert gp.dt == 0 or gp.dt is None
    kv = report["A"] * 2 * math.pi / 8192
    for s in (0.3j, 1 + 2j, 10.0, -3 + 0.5j):
        assert complex(gp(s)) == pytest.approx(kv / (s * (1 + report["B"] * s)), rel=1e-12)
    np.testing.assert_allclose(np.sort(gp.poles().real), [-1 / report["B"], 0.0], atol=1e-12)


def test_report_numbers(report, report_plant):
    p = report_plant
    assert isinstance(p, VelocityPlant)
    checks = {
        "Kv": p.Kv_rad_per_s_per_V,
        "Gp_z_gain": p.gp_z_gain,
        "z1": p.z1,
        "a": p.a,
        "gv": p.gv,
    }
    bad = {k: (v, report[k]) for k, v in checks.items() if not agrees_to(v, report[k])}
    assert not bad, f"disagree with the report to 4 significant figures: {bad}"


def test_gp_z_is_the_zoh_of_gp_s(report_plant):
    """Against python-control's numeric ZOH of Gp(s), accurate at the report's magnitudes."""
    import control

    p = report_plant
    ref = control.c2d(p.Gp_s, 0.008, "zoh")
    assert p.Gp_z.dt == pytest.approx(0.008)
    for z in (0.5 + 0.5j, -0.3 + 0.1j, 2.0, np.exp(1j * 0.7)):
        assert complex(p.Gp_z(z)) == pytest.approx(complex(ref(z)), rel=1e-9)


def test_gv_is_gp_times_z_minus_1_over_Tz(report_plant):
    import control

    p = report_plant
    T = p.T_s
    product = control.minreal(p.Gp_z * control.tf([1.0, -1.0], [T, 0.0], T), tol=1e-8, verbose=False)
    assert len(product.poles()) == 2
    for z in np.exp(1j * np.linspace(0.01, 3.1, 25)):
        assert complex(p.Gv_z(z)) == pytest.approx(complex(product(z)), rel=1e-8)
        assert complex(p.Gv_z(z)) == pytest.approx(complex(p.Gp_z(z)) * (z - 1) / (T * z), rel=1e-8)
    # the form g (z + z1) / (z (z - a)): poles 0 and a, zero -z1
    np.testing.assert_allclose(np.sort(p.Gv_z.poles().real), [0.0, p.a], atol=1e-12)
    np.testing.assert_allclose(p.Gv_z.zeros().real, [-p.z1], atol=1e-12)


@pytest.mark.parametrize("kw", [dict(A=0.0), dict(A=-5.0), dict(B=0.0), dict(B=float("nan")),
                                dict(T=0.0), dict(T=-0.008), dict(T=float("inf"))])
def test_refuses_non_positive_parameters(kw):
    args = dict(A=11667.0, B=0.143, T=0.008) | kw
    name = next(iter(kw))
    with pytest.raises(LabkitError, match=rf"{name}=.*positive"):
        velocity_plant(**args)


def test_refuses_non_number():
    with pytest.raises(LabkitError, match="A='x'"):
        motor_plant("x", 0.1)


def log_uniform(lo: float, hi: float):
    return st.floats(math.log10(lo), math.log10(hi)).map(lambda e: 10.0**e)


def closed_form_50_digits(A: float, B: float, T: float) -> tuple[float, float, float]:
    """z1, g and a of the ZOH of A·2π/8192/(s(1 + Bs)) at T, evaluated with 50 digits."""
    import mpmath

    with mpmath.workdps(50):
        x = mpmath.mpf(T) / mpmath.mpf(B)
        e = mpmath.exp(-x)
        p = x - 1 + e
        q = 1 - e - x * e
        kv = mpmath.mpf(A) * 2 * mpmath.pi / 8192
        return float(q / p), float(kv * p / x), float(e)


# 150 examples (300 before): the plants numeric c2d got wrong stay pinned in test_former_c2d_failures; the
# random ones are several per decade of T/B, where the closed form's cancellations would show.
@settings(max_examples=150, deadline=None, derandomize=True)
@given(A=log_uniform(1e2, 1e30), B=log_uniform(1e-3, 10.0), T=log_uniform(1e-6, 0.1))
def test_closed_form_agrees_with_50_digits(A, B, T):
    p = velocity_plant(A, B, T)
    z1, g, a = closed_form_50_digits(A, B, T)
    assert p.z1 == pytest.approx(z1, rel=1e-9)
    assert p.gv == pytest.approx(g, rel=1e-9)
    assert p.a == pytest.approx(a, rel=1e-12)
    assert 0.0 < p.z1 < 1.0


@pytest.mark.parametrize(
    "A,B,T",
    [
        (100.0, 0.143, 1e-6),  # numeric c2d gave z1 = 0.99959 instead of 0.9999977
        (11667.0, 0.143, 1e-6),  # ... and refused this plant (no pole at z = 1)
        (1e28, 0.143, 0.008),  # ... and z1 = -0.0 instead of the report's 0.98153
    ],
)
def test_former_c2d_failures(A, B, T):
    z1, g, _ = closed_form_50_digits(A, B, T)
    p = velocity_plant(A, B, T)
    assert p.z1 == pytest.approx(z1, rel=1e-12) and p.gv == pytest.approx(g, rel=1e-12)


@settings(max_examples=40, deadline=None, derandomize=True)
@given(A=st.floats(2000.0, 30000.0), B=st.floats(0.05, 0.5), T=st.floats(0.002, 0.020))
def test_python_control_c2d_agrees_where_it_is_accurate(A, B, T):
    """control.c2d (numeric ZOH) as the oracle of Gp(z), for the course's magnitudes."""
    import control

    p = velocity_plant(A, B, T)
    ref = control.c2d(motor_plant(A, B), T, "zoh")
    num = np.trim_zeros(np.asarray(ref.num[0][0], float), "f")
    den = np.asarray(ref.den[0][0], float)
    num, den = num / den[0], den / den[0]
    np.testing.assert_allclose(num, [p.gp_z_gain, p.gp_z_gain * p.z1], rtol=1e-7)
    np.testing.assert_allclose(den, [1.0, -(1.0 + p.a), p.a], rtol=1e-9)
    for z in np.exp(1j * np.linspace(0.05, 3.0, 5)):
        assert complex(p.Gp_z(z)) == pytest.approx(complex(ref(z)), rel=1e-7)


def test_z1_does_not_depend_on_A():
    z1 = {velocity_plant(A, 0.143, 0.008).z1 for A in (1e-3, 1.0, 11667.0, 1e28, 1e300)}
    assert len(z1) == 1


@pytest.mark.parametrize("B", [1e15, 1.6e14])  # T/B = 1e-17: a = 1; 6.3e-17: a < 1 but z1 = 1
def test_refuses_a_pole_or_zero_that_is_one_in_floating_point(B):
    with pytest.raises(LabkitError, match=r"so small that in floating point the pole e\^\(-T/B\) is at 1 or the zero at -1"):
        velocity_plant(11667.0, B, 0.01)


def test_refuses_a_gain_that_overflows():
    with pytest.raises(LabkitError, match=r"A=1e\+300, B=1e-300, T=1e\+300: the gain overflows"):
        velocity_plant(1e300, 1e-300, 1e300)


# --- chapters 0-2: the closed form against c2d, and Gv's step against the mean speed
from labkit.fit import first_order_logged_speed  # noqa: E402
from labkit.plant import velocity_step, zoh_check  # noqa: E402
from labkit.units import RAD_PER_COUNT  # noqa: E402


def test_c2d_agrees_with_the_closed_form_and_the_report(report_plant, report):
    check = zoh_check(report_plant)
    assert check.largest_gap < 1e-12
    num = np.asarray(check.c2d.num_array[0, 0], dtype=float)
    assert agrees_to(num[0], report["Gp_z_gain"], 4)
    assert agrees_to(-np.roots(num)[0].real, report["z1"], 5)
    assert agrees_to(min(np.roots(np.asarray(check.c2d.den_array[0, 0], dtype=float)).real), report["a"], 5)


def test_c2d_loses_digits_for_a_short_sample_where_the_closed_form_does_not():
    """For x = T/B ≪ 1 the ZOH zero is −(1 − x/3 + x²/18 …): the closed form keeps that, c2d does not."""
    B, T = 0.145, 1e-5
    p = velocity_plant(11600.0, B, T)
    x = T / B
    assert abs(p.z1 - (1.0 - x / 3.0 + x * x / 18.0)) < x**3
    assert zoh_check(p).largest_gap > 1e-9


def test_velocity_step_samples_are_the_mean_speed_over_each_sample(report_plant):
    step = velocity_step(report_plant)
    assert step.largest_gap_rad_per_s < 1e-12
    A, B, T = report_plant.A_counts_per_s_per_V, report_plant.B_s, report_plant.T_s
    # first sample by hand: the angle after T over T, with the angle Kv·(t + B(e^(−t/B) − 1))
    assert step.gv_rad_per_s[1] == pytest.approx(A * RAD_PER_COUNT * (T + B * math.expm1(-T / B)) / T, rel=1e-12)
    np.testing.assert_allclose(step.mean_rad_per_s, first_order_logged_speed(step.t_s, A, B, T, 1.0) * RAD_PER_COUNT)
    assert step.t_s[-1] == pytest.approx(5 * B, abs=T) and step.t_fine_s[-1] == step.t_s[-1]
    assert np.all(step.gv_rad_per_s[1:] < report_plant.Kv_rad_per_s_per_V * -np.expm1(-step.t_s[1:] / B))


def test_velocity_step_refuses_a_negative_span(report_plant):
    with pytest.raises(LabkitError, match="seconds"):
        velocity_step(report_plant, -1.0)


# --- chapter 7: a printed plant checked against the zero-order hold
from labkit.plant import zoh_consistency  # noqa: E402


def test_the_reports_part_b_zero_is_not_the_one_its_pole_implies(report):
    c = zoh_consistency(report["partB_gv"], report["partB_z1"], report["partB_a"], report["T"])
    # rig-facts: a ZOH plant with pole 0.9253 has its zero at about -0.974, not the printed -0.9630
    assert c.z1_zoh == pytest.approx(0.974, abs=0.001)
    assert abs(c.z1_zoh - report["partB_z1"]) > 0.01
    # the pole itself fits the 335 mm arm: the least-squares fit of ROT335.M gives B ≈ 0.1039 s
    assert c.B_s == pytest.approx(0.1039, rel=0.01)
    # and the printed gain implies a speed gain close to the report's A
    assert c.A_counts_per_s_per_V == pytest.approx(report["A"], rel=0.01)


@settings(deadline=None, max_examples=60)
@given(st.floats(5000.0, 20000.0), st.floats(0.02, 0.5), st.floats(0.001, 0.02))
def test_zoh_consistency_gives_back_a_zoh_plant_and_agrees_with_c2d(A, B, T):
    import control

    p = velocity_plant(A, B, T)
    c = zoh_consistency(p.gv, p.z1, p.a, T)
    assert c.B_s == pytest.approx(B, rel=1e-9)
    assert c.A_counts_per_s_per_V == pytest.approx(A, rel=1e-9)
    zoh_zero = control.zeros(control.c2d(motor_plant(A, B), T, method="zoh"))
    assert c.z1_zoh == pytest.approx(-float(np.real(zoh_zero[0])), rel=1e-6)


@pytest.mark.parametrize(("args", "message"), [
    ((0.3, 0.97, 1.2, 0.008), r"pole a=1\.2: a ZOH plant of a first-order motor has its pole between 0 and 1"),
    ((0.3, 0.97, 0.0, 0.008), r"pole a=0\.0"),
    ((-0.3, 0.97, 0.9, 0.008), r"g='?-0\.3'?"),
    ((0.3, 0.97, 0.9, 0.0), r"sample time T"),
])
def test_zoh_consistency_refuses_impossible_plants(args, message):
    with pytest.raises(LabkitError, match=message):
        zoh_consistency(*args)
