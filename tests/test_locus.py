"""labkit.locus: the position loop's root locus in closed form, checked against the roots themselves."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.design import closed_loop_poles, design_chain, gain_at, outer_loop, ragazzini
from labkit.errors import LabkitError
from labkit.locus import root_locus
from labkit.plant import velocity_plant


@pytest.fixture(scope="module")
def outer():
    return design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4).outer


def _outer(A, B, T, tau, gear):
    """An outer loop without design_chain's plausibility warnings (for unusual but valid loops)."""
    return outer_loop(ragazzini(velocity_plant(A, B, T), tau), gear)


def _K(outer, z):
    """The complex K that puts a closed-loop pole at z: −(z − 1)(z − zp)/(k (z + z1))."""
    zp, z1 = outer.inner.zp, outer.inner.plant.z1
    return -(z - 1.0) * (z - zp) / (outer.k_outer * (z + z1))


loops = st.builds(
    _outer,
    A=st.floats(2000.0, 40000.0),
    B=st.floats(0.02, 0.5),
    T=st.floats(0.001, 0.05),
    tau=st.floats(0.01, 0.3),
    gear=st.floats(5.0, 100.0),
)


def test_the_reports_locus(outer, report):
    loc = root_locus(outer)
    assert loc.z_break == pytest.approx(report["z_break"], abs=1e-5)
    assert loc.K_break == pytest.approx(report["K_rlocfind"], abs=0.02)  # rlocfind's click
    assert loc.poles == (1.0, pytest.approx(report["zp"], abs=1e-5))
    assert loc.zero == pytest.approx(-report["z1"], abs=1e-5)
    assert loc.k == pytest.approx(report["k_outer"], rel=1e-3)


def test_the_reentry_point_is_a_double_pole_of_its_gain(outer):
    loc = root_locus(outer)
    assert loc.K_reentry == pytest.approx(gain_at(outer, loc.z_reentry), rel=1e-9)
    p = np.array(closed_loop_poles(outer, loc.K_reentry))
    assert np.allclose(p, loc.z_reentry, atol=1e-5)
    assert loc.z_reentry < loc.zero < loc.poles[1]


@settings(deadline=None, max_examples=60)
@given(loops, st.floats(0.0, 1.0))
def test_the_circle_is_on_the_locus(outer, where):
    loc = root_locus(outer)
    z = loc.zero + loc.radius * np.exp(1j * np.pi * (0.01 + 0.98 * where))  # off the real axis
    K = _K(outer, z)
    assert abs(K.imag) <= 1e-7 * abs(K)  # the angle condition: K is real ...
    assert K.real > 0.0  # ... and positive
    poles = closed_loop_poles(outer, K.real)
    assert min(abs(p - z) for p in poles) <= 1e-6 * max(1.0, abs(z))


@settings(deadline=None, max_examples=60)
@given(loops, st.floats(0.001, 0.999))
def test_the_real_axis_parts_and_only_they_are_on_it(outer, where):
    loc = root_locus(outer)
    (a, b), (_, zero) = loc.real_axis
    assert _K(outer, a + where * (b - a)).real >= 0.0  # between zp and 1
    assert _K(outer, zero - where * 10.0).real >= 0.0  # left of the zero
    assert _K(outer, zero + where * (a - zero)).real < 0.0  # between the zero and zp: not on the locus


@settings(deadline=None, max_examples=60)
@given(loops, st.floats(0.02, 0.98))
def test_the_poles_run_as_the_docstring_says(outer, share):
    loc = root_locus(outer)
    below = closed_loop_poles(outer, share * loc.K_break)
    assert all(abs(p.imag) == 0.0 and loc.poles[1] <= p.real <= 1.0 for p in below)
    K = loc.K_break + share * (loc.K_reentry - loc.K_break)
    for p in closed_loop_poles(outer, K):
        assert abs(abs(p - loc.zero) - loc.radius) <= 1e-6 * loc.radius
    assert np.allclose(sorted(loc.closed_loop_poles(K), key=lambda p: p.imag),
                       sorted(closed_loop_poles(outer, K), key=lambda p: p.imag), atol=1e-9)


@settings(deadline=None, max_examples=60)
@given(loops)
def test_the_stability_limit_is_where_a_pole_reaches_the_unit_circle(outer):
    loc = root_locus(outer)
    inside = max(abs(p) for p in closed_loop_poles(outer, loc.K_limit * (1.0 - 1e-6)))
    outside = max(abs(p) for p in closed_loop_poles(outer, loc.K_limit * (1.0 + 1e-6)))
    assert inside < 1.0 < outside
    assert min(abs(p - loc.z_limit) for p in closed_loop_poles(outer, loc.K_limit)) <= 1e-4


def test_a_real_pole_can_leave_first_at_minus_one():
    outer = _outer(11667.0, 0.143, 1.0, 0.5, 38.4)  # z1 small: the re-entry point is inside the unit circle
    loc = root_locus(outer)
    assert loc.z_reentry > -1.0
    assert loc.z_limit == complex(-1.0, 0.0)
    p = closed_loop_poles(outer, loc.K_limit)
    assert min(abs(x + 1.0) for x in p) <= 1e-9
    assert max(abs(x) for x in closed_loop_poles(outer, loc.K_limit * 0.999)) < 1.0


def test_the_circle_starts_and_ends_at_the_breakaway_point(outer):
    loc = root_locus(outer)
    c = loc.circle(361)
    assert c[0] == pytest.approx(loc.z_break, abs=1e-12) and c[-1] == pytest.approx(loc.z_break, abs=1e-12)
    assert np.min(c.real) == pytest.approx(loc.z_reentry, abs=1e-12)
    assert loc.real_axis[1][0] == -math.inf


def test_bad_gain_is_refused(outer):
    with pytest.raises(LabkitError, match="K"):
        root_locus(outer).closed_loop_poles(float("nan"))
