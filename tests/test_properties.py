"""Hypothesis properties of the design chain over random plants and designs.

Ranges: B 0.05–0.5 s, T 2–20 ms, τ 10–200 ms, A 2000–30000 counts/s/V, gear 5–100.
"""

from __future__ import annotations

import math

import numpy as np
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit.design import closed_loop_poles, design_chain, gain_at
from labkit.plant import velocity_plant

A_S = st.floats(2000.0, 30000.0)
B_S = st.floats(0.05, 0.5)
T_S = st.floats(0.002, 0.020)
TAU_S = st.floats(0.010, 0.200)
GEAR_S = st.floats(5.0, 100.0)
SETTINGS = settings(max_examples=50, deadline=None)

UNIT_CIRCLE = np.exp(1j * np.linspace(0.02, math.pi - 0.02, 15))


def zoh_closed_form(Kv: float, B: float, T: float) -> tuple[float, float, float]:
    """ZOH of Kv/(s(1+Bs)) written out by hand: (n1 z + n0)/((z − 1)(z − a)).

    (1 − z⁻¹)·Z{Kv/(s²(1+Bs))} gives n1 = Kv·B·(x − 1 + e^(−x)), n0 = Kv·B·(1 − e^(−x) − x·e^(−x)),
    x = T/B, a = e^(−x); written with expm1 to avoid cancellation.
    """
    x = T / B
    a = math.exp(-x)
    n1 = Kv * B * (x + math.expm1(-x))
    n0 = Kv * B * (-math.expm1(-x) - x * a)
    return n1, n0, a


@SETTINGS
@given(A=A_S, B=B_S, T=T_S)
def test_zoh_matches_the_closed_form(A, B, T):
    p = velocity_plant(A, B, T)
    n1, n0, a = zoh_closed_form(A * 2 * math.pi / 8192, B, T)
    assert math.isclose(p.gp_z_gain, n1, rel_tol=1e-7)
    assert math.isclose(p.z1, n0 / n1, rel_tol=1e-7)
    assert math.isclose(p.a, a, rel_tol=1e-9)
    assert math.isclose(p.gv, n1 / T, rel_tol=1e-7)
    for z in UNIT_CIRCLE[::3]:
        expected = (n1 * z + n0) / ((z - 1) * (z - a))
        got = complex(p.Gp_z(z))
        assert abs(got - expected) <= 1e-6 * abs(expected)


@SETTINGS
@given(A=A_S, B=B_S, T=T_S, tau=TAU_S, gear=GEAR_S)
def test_design_invariants(A, B, T, tau, gear):
    d = design_chain(A, B, T, tau, gear)
    i, p, o = d.inner, d.plant, d.outer
    # plant: the ZOH zero of this plant lies in (−1, 0)
    assert 0.0 < p.z1 < 1.0 and 0.0 < p.a < 1.0
    # F(1) = 1 and zp = e^(−T/τ)
    assert abs(complex(i.F(1.0)) - 1.0) < 1e-9
    assert math.isclose(i.zp, math.exp(-T / tau), rel_tol=1e-12)
    # Gc has a pole at z = 1 (integral action): its denominator vanishes there, a1 + a2 = 1
    assert abs(1.0 - i.a1 - i.a2) < 1e-12
    assert min(abs(r - 1.0) for r in i.Gc.poles()) < 1e-9
    # the closed inner loop reproduces F(z)
    for z in UNIT_CIRCLE:
        L = complex(i.Gc(z)) * complex(p.Gv_z(z))
        f = complex(i.F(z))
        assert abs(L / (1 + L) - f) <= 1e-7 * max(abs(f), 1e-6)
    # outer loop: k = 2·b0·T/gear, breakaway between zp and 1
    assert math.isclose(o.k_outer, 2 * i.b0 * T / gear, rel_tol=1e-12)
    assert i.zp < o.z_break < 1.0
    assert o.K_break > 0


@SETTINGS
@given(A=A_S, B=B_S, T=T_S, tau=TAU_S, gear=GEAR_S)
def test_breakaway_gain_gives_a_double_real_pole(A, B, T, tau, gear):
    o = design_chain(A, B, T, tau, gear).outer
    z1, zp, k, K = o.inner.plant.z1, o.inner.zp, o.k_outer, o.K_break
    # independent check: discriminant of (z − 1)(z − zp) + K k (z + z1) vanishes at K_break
    b = K * k - (1 + zp)
    c = zp + K * k * z1
    disc = b * b - 4 * c
    assert abs(disc) <= 1e-9 * (b * b + 4 * abs(c))
    # the double root −b/2 is the breakaway point
    assert math.isclose(-b / 2, o.z_break, rel_tol=1e-9)
    # and the numerical poles agree: two (nearly) equal real poles at z_break
    p1, p2 = o.closed_loop_poles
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
    # the equivalent time constant is that of the double pole
    assert math.isclose(o.closed_loop_tau_s, -T / math.log(o.z_break), rel_tol=1e-5)
