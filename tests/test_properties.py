"""Hypothesis properties of the design chain over random plants and designs.

Ranges: B 0.05–0.5 s, T 2–20 ms, τ 10–200 ms, A 2000–30000 counts/s/V, gear 5–100.
(The ZOH plant itself is checked against mpmath and control.c2d in test_plant.py.)
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.design import closed_loop_poles, design_chain, gain_at

# These are properties of the algebra; some corners of the ranges (T ≥ τ) are implausible on the
# rig and warn, which test_design.py checks on its own.
pytestmark = pytest.mark.filterwarnings("ignore::labkit.errors.LabkitWarning")

A_S = st.floats(2000.0, 30000.0)
B_S = st.floats(0.05, 0.5)
T_S = st.floats(0.002, 0.020)
TAU_S = st.floats(0.010, 0.200)
GEAR_S = st.floats(5.0, 100.0)
SETTINGS = settings(max_examples=50, deadline=None)

UNIT_CIRCLE = np.exp(1j * np.linspace(0.02, math.pi - 0.02, 15))


@SETTINGS
@given(A=A_S, B=B_S, T=T_S, tau=TAU_S, gear=GEAR_S)
def test_design_invariants(A, B, T, tau, gear):
    d = design_chain(A=A, B=B, T=T, tau=tau, gear_ratio=gear)
    i, p, o = d.inner, d.plant, d.outer
    # plant: the ZOH zero of this plant lies in (−1, 0)
    assert 0.0 < p.z1 < 1.0 and 0.0 < p.a < 1.0
    # F(1) = 1: no steady-state speed error
    assert abs(complex(i.F(1.0)) - 1.0) < 1e-9
    # Gc has a pole at z = 1 (integral action)
    assert min(abs(r - 1.0) for r in i.Gc.poles()) < 1e-9
    # the closed inner loop reproduces F(z)
    for z in UNIT_CIRCLE:
        L = complex(i.Gc(z)) * complex(p.Gv_z(z))
        f = complex(i.F(z))
        assert abs(L / (1 + L) - f) <= 1e-7 * max(abs(f), 1e-6)
    # the closed inner loop's characteristic polynomial is z²(z − a)(z − e^(−T/τ)): the desired pole,
    # the delay, and the plant pole the controller cancels
    loop = i.Gc * p.Gv_z
    char = np.polyadd(loop.den[0][0], loop.num[0][0])
    np.testing.assert_allclose(char / char[0], np.poly([0.0, 0.0, p.a, math.exp(-T / tau)]), atol=1e-9)
    # outer loop: the forward path per unit K is 2·F(z)·Tz/(z − 1)/gear, breakaway between zp and 1
    for z in UNIT_CIRCLE[::4]:
        composed = 2.0 * complex(i.F(z)) * T * z / (z - 1.0) / gear
        assert abs(complex(o.G(z)) - composed) <= 1e-9 * abs(composed)
    assert i.zp < o.z_break < 1.0
    assert o.K_break > 0


@SETTINGS
@given(A=A_S, B=B_S, T=T_S, tau=TAU_S, gear=GEAR_S)
def test_breakaway_gain_gives_a_double_real_pole(A, B, T, tau, gear):
    o = design_chain(A=A, B=B, T=T, tau=tau, gear_ratio=gear).outer
    z1, zp, k, K = o.inner.plant.z1, o.inner.zp, o.k_outer, o.K_break
    # independent check: discriminant of (z − 1)(z − zp) + K k (z + z1) vanishes at K_break
    b = K * k - (1 + zp)
    c = zp + K * k * z1
    disc = b * b - 4 * c
    assert abs(disc) <= 1e-9 * (b * b + 4 * abs(c))
    # the double root −b/2 is the breakaway point
    assert math.isclose(-b / 2, o.z_break, rel_tol=1e-9)
    # and the numerical poles agree: two (nearly) equal real poles at z_break
    p1, p2 = closed_loop_poles(o, K)
    spread = 1e-6
    assert abs(p1.imag) < spread and abs(p2.imag) < spread
    assert abs(p1.real - o.z_break) < spread and abs(p2.real - o.z_break) < spread
    # a little below the gain the poles are real and apart; a little above, complex
    lo = closed_loop_poles(o, 0.9 * K)
    hi = closed_loop_poles(o, 1.1 * K)
    assert all(abs(p.imag) == 0.0 for p in lo) and abs(lo[0] - lo[1]) > 0
    assert all(abs(p.imag) > 0 for p in hi)
    # rlocfind at the breakaway returns that gain
    assert math.isclose(gain_at(o, o.z_break), K, rel_tol=1e-9)
    # the equivalent time constant is that of the (numerical) double pole
    r = max(abs(p) for p in closed_loop_poles(o, K))
    assert math.isclose(o.closed_loop_tau_s, -T / math.log(r), rel_tol=1e-5)
