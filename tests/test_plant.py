"""Plant, ZOH discretisation and velocity plant against the report and closed forms."""

from __future__ import annotations

import math

import control
import numpy as np
import pytest

from labkit.errors import LabkitError
from labkit.plant import COUNTS_PER_REV, VelocityPlant, motor_plant, velocity_plant


def agrees_to(x: float, ref: float, digits: int = 4) -> bool:
    """x agrees with ref to `digits` significant figures (within one unit of the last one).

    One unit rather than half allows for the report's own rounding of intermediate values.
    """
    unit = 10.0 ** (math.floor(math.log10(abs(ref))) - digits + 1)
    return abs(x - ref) <= unit


@pytest.fixture(scope="module")
def report_plant():
    return velocity_plant(11667.0, 0.143, 0.008)


def test_counts_per_rev():
    assert COUNTS_PER_REV == 8192


def test_motor_plant_is_Kv_over_s_1_plus_Bs(report):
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


def test_gp_z_has_the_report_form(report_plant):
    p = report_plant
    z1, a, g, T = p.z1, p.a, p.gv, p.T_s
    assert p.Gp_z.dt == pytest.approx(0.008)
    for z in (0.5 + 0.5j, -0.3 + 0.1j, 2.0, np.exp(1j * 0.7)):
        expected = g * T * (z + z1) / ((z - 1) * (z - a))
        assert complex(p.Gp_z(z)) == pytest.approx(expected, rel=1e-9)


def test_gv_is_gp_times_z_minus_1_over_Tz(report_plant):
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


def test_pole_is_exp_minus_T_over_B(report_plant):
    assert report_plant.a == pytest.approx(math.exp(-0.008 / 0.143), rel=1e-12)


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
