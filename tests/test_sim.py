"""Linear simulation of the report's block diagram (labkit.sim)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from labkit.design import closed_loop_poles, design_chain
from labkit.errors import LabkitError
from labkit.metrics import step_metrics
from labkit.plant import velocity_plant
from labkit.sim import loop_transfer_functions, simulate_linear

PROFILE = np.repeat([3072.0, 1024.0, 2048.0, 2560.0, 0.0], 400)  # the shape of INPUT.TXT


@pytest.fixture(scope="module")
def design(report):
    return design_chain(A=report["A"], B=report["B"], T=report["T"], tau=report["tau"], gear_ratio=report["gear_ratio"])


def _by_hand(inner, Gv_num, Gv_den, two_K, gear, r_counts):
    """The diagram as difference equations, sample by sample (independent of python-control)."""
    T = inner.plant.T_s
    c = 2 * math.pi / 8192
    # Gv = (n0 z + n1)/(z^2 + d1 z + d2): w(k) = -d1 w(k-1) - d2 w(k-2) + n0 m(k-1) + n1 m(k-2)
    n0, n1 = Gv_num
    _, d1, d2 = Gv_den
    w = np.zeros(r_counts.size)
    m = np.zeros(r_counts.size)
    y = np.zeros(r_counts.size)
    theta = 0.0
    e1 = 0.0
    for k in range(r_counts.size):
        wk = 0.0
        if k >= 1:
            wk += -d1 * w[k - 1] + n0 * m[k - 1]
        if k >= 2:
            wk += -d2 * w[k - 2] + n1 * m[k - 2]
        w[k] = wk
        theta += T * wk
        y[k] = theta / gear
        e = two_K * (c * r_counts[k] - y[k]) - wk
        mk = inner.c0 * e + inner.c1 * e1
        if k >= 1:
            mk += inner.a1 * m[k - 1]
        if k >= 2:
            mk += inner.a2 * m[k - 2]
        m[k] = mk
        e1 = e
    return y / c, w, m


def _num_den(gv):
    num = np.trim_zeros(np.asarray(gv.num[0][0], dtype=float), "f")
    den = np.asarray(gv.den[0][0], dtype=float)
    num, den = num / den[0], den / den[0]
    return num, den


@pytest.mark.parametrize("K", [None, 40.0, 250.0])
def test_outer_closed_loop_has_the_design_poles(design, K):
    import control

    K = design.outer.K_break if K is None else K
    sim = simulate_linear(design.inner, 2 * K, design.outer.gear_ratio, PROFILE[:50])
    reduced = control.minreal(sim.closed_loop, tol=1e-7, verbose=False)
    want = np.poly(closed_loop_poles(design.outer, K))
    got = np.poly(reduced.poles())
    np.testing.assert_allclose(got.real, want.real, atol=1e-9)
    assert np.allclose(got.imag, 0.0, atol=1e-9)


def test_forward_path_is_the_outer_loop_G_times_K(design):
    K = design.outer.K_break
    tfs = loop_transfer_functions(design.inner, 2 * K, design.outer.gear_ratio)
    for z in (0.5 + 0.3j, -0.2 + 0.7j, 1.7):
        assert complex(tfs["forward"](z)) == pytest.approx(K * complex(design.outer.G(z)), rel=1e-9)


def test_simulation_matches_difference_equations(design):
    two_K = 2 * design.outer.K_break
    sim = simulate_linear(design.inner, two_K, 38.4, PROFILE)
    num, den = _num_den(design.plant.Gv_z)
    y, w, m = _by_hand(design.inner, num, den, two_K, 38.4, PROFILE)
    np.testing.assert_allclose(sim.output_counts, y, atol=1e-6 * 3072)
    np.testing.assert_allclose(sim.motor_speed_rad_s, w, atol=1e-6 * np.abs(w).max())
    np.testing.assert_allclose(sim.m_volts, m, atol=1e-6 * np.abs(m).max())
    # the first controller output: c0·2K·(2π/8192)·3072 volts (no saturation in the model)
    assert sim.m_volts[0] == pytest.approx(design.inner.c0 * two_K * 2 * math.pi / 8192 * 3072)


def test_part_b_plant_swap_matches_difference_equations(design, report):
    import control

    two_K = 2 * design.outer.K_break
    gv_b = control.tf([report["partB_gv"], report["partB_gv"] * report["partB_z1"]], [1, -report["partB_a"], 0], 0.008)
    sim = simulate_linear(design.inner, two_K, 38.4, PROFILE, plant=gv_b)
    num, den = _num_den(gv_b)
    y, _, _ = _by_hand(design.inner, num, den, two_K, 38.4, PROFILE)
    np.testing.assert_allclose(sim.output_counts, y, atol=1e-6 * 3072)


def test_steady_state_equals_set_point_and_dc_gain_one(design):
    import control

    for plant in (None, velocity_plant(11686.0, 0.1039, 0.008)):
        sim = simulate_linear(design.inner, 2 * design.outer.K_break, 38.4, PROFILE, plant=plant)
        assert control.dcgain(sim.closed_loop) == pytest.approx(1.0, abs=1e-9)
        ends = np.arange(399, 2000, 400)
        np.testing.assert_allclose(sim.output_counts[ends], PROFILE[ends], atol=1e-3)
        np.testing.assert_allclose(sim.motor_speed_rad_s[ends], 0.0, atol=1e-3)


def test_own_plant_is_critically_damped_with_design_time_constant(design):
    """At the breakaway gain the loop is a double real pole: no overshoot, and a 10–90 %
    rise of about 3.36 equivalent time constants (critically damped second order)."""
    sim = simulate_linear(design.inner, 2 * design.outer.K_break, 38.4, PROFILE[:400])
    sm = step_metrics(sim.time_s, sim.output_counts, 0.0, 3072.0, 0.0)
    assert sm.overshoot_pct < 1e-6
    assert sm.rise_time_s == pytest.approx(3.3579 * design.outer.closed_loop_tau_s, rel=0.01)


def test_part_b_lighter_arm_overshoots(design):
    """Report, Part B: the controller designed on ROT445 overshoots a little on the 335 mm plant."""
    own = simulate_linear(design.inner, 2 * design.outer.K_break, 38.4, PROFILE[:400])
    b = simulate_linear(design.inner, 2 * design.outer.K_break, 38.4, PROFILE[:400], plant=velocity_plant(11686.0, 0.1039, 0.008))
    o_own = step_metrics(own.time_s, own.output_counts, 0.0, 3072.0, 0.0).overshoot_pct
    o_b = step_metrics(b.time_s, b.output_counts, 0.0, 3072.0, 0.0).overshoot_pct
    assert o_b > o_own + 0.05


def test_result_is_frozen_and_read_only(design):
    sim = simulate_linear(design.inner, 2 * design.outer.K_break, 38.4, PROFILE[:20])
    with pytest.raises(AttributeError):
        sim.T_s = 1.0  # type: ignore[misc]
    with pytest.raises(ValueError):
        sim.output_counts[0] = 1.0
    assert sim.time_s[1] == pytest.approx(0.008)
    np.testing.assert_allclose(sim.motor_speed_counts_per_s, sim.motor_speed_rad_s * 8192 / (2 * math.pi))


def test_refuses_bad_inputs(design):
    with pytest.raises(LabkitError, match="sample time"):
        simulate_linear(design.inner, 200.0, 38.4, PROFILE[:10], plant=velocity_plant(11686.0, 0.1039, 0.002))
    with pytest.raises(LabkitError, match="T_s"):
        simulate_linear(design.inner, 200.0, 38.4, PROFILE[:10], T_s=0.01)
    with pytest.raises(LabkitError, match="two_K"):
        simulate_linear(design.inner, -1.0, 38.4, PROFILE[:10])
    with pytest.raises(LabkitError, match="gear_ratio"):
        simulate_linear(design.inner, 200.0, 0.0, PROFILE[:10])
    with pytest.raises(LabkitError, match="NaN"):
        simulate_linear(design.inner, 200.0, 38.4, [0.0, math.nan, 1.0])
    with pytest.raises(LabkitError, match="plant"):
        simulate_linear(design.inner, 200.0, 38.4, PROFILE[:10], plant="ROT335")


def test_a_controller_given_by_its_coefficients_simulates_like_its_design():
    """The difference equation typed into the rig (a RigController) is the design's Gc(z)."""
    from labkit.design import design_chain

    d = design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    sp = np.repeat([0.0, 3072.0, 1024.0], 150)
    ctl = d.controller()
    by_design = simulate_linear(d.inner, ctl.two_K, 38.4, sp)
    by_coefficients = simulate_linear(ctl, ctl.two_K, 38.4, sp, plant=d.plant)
    np.testing.assert_allclose(by_coefficients.output_counts, by_design.output_counts, rtol=1e-9, atol=1e-6)
    np.testing.assert_allclose(by_coefficients.m_volts, by_design.m_volts, rtol=1e-9, atol=1e-9)
    with pytest.raises(LabkitError, match="needs the plant"):
        simulate_linear(ctl, ctl.two_K, 38.4, sp)


# --- chapter 7: the loop's poles with a controller on another plant
from hypothesis import given  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from draws import settings  # noqa: E402

from labkit.sim import LoopPoles, loop_poles  # noqa: E402


def _characteristic_roots(ctl, plant, gear):
    """Roots of gear·(z − 1)·(Dc·Dv + Nc·Nv) + 2K·T·z·Nc·Nv, built by hand (nothing cancelled)."""
    T = plant.T_s
    Nc, Dc = np.array([ctl.c0, ctl.c1, 0.0]), np.array([1.0, -ctl.a1, -ctl.a2])
    Nv, Dv = np.array([plant.gv, plant.gv * plant.z1]), np.array([1.0, -plant.a, 0.0])
    inner = np.polyadd(np.polymul(Dc, Dv), np.polymul(Nc, Nv))
    char = np.polyadd(gear * np.polymul([1.0, -1.0], inner), ctl.two_K * T * np.polymul([1.0, 0.0], np.polymul(Nc, Nv)))
    return np.roots(char)


def test_design_loop_poles_are_the_breakaway_double_pole(design):
    lp = loop_poles(design.controller(), design.controller().two_K, 38.4, design.plant)
    expected = closed_loop_poles(design.outer, design.outer.K_break)
    assert len(lp.poles) == 2
    assert sorted(p.real for p in lp.poles) == pytest.approx(sorted(z.real for z in expected), abs=1e-6)
    assert all(p.imag == 0.0 for p in lp.poles)  # a rounding-level imaginary part is dropped
    # the report's breakaway point and its time constant (rig-facts: z = 0.90929, about 84 ms)
    assert lp.poles[0].real == pytest.approx(0.90929, abs=1e-5)
    assert lp.time_constant_s(lp.poles[0]) == pytest.approx(0.084, abs=0.001)
    assert lp.damping_ratio(lp.poles[0]) == 1.0


@pytest.mark.parametrize("B_arm", [0.0818, 0.1039, 0.2])  # lsq fits of ROT225 and ROT335, and a heavier arm
def test_mismatched_loop_poles_are_roots_of_the_characteristic_polynomial(design, B_arm):
    ctl = design.controller()
    plant = velocity_plant(11700.0, B_arm, 0.008)
    lp = loop_poles(ctl, ctl.two_K, 38.4, plant)
    roots = _characteristic_roots(ctl, plant, 38.4)
    assert len(lp.poles) == 4  # nothing cancels: the controller's zero misses the plant's pole
    for p in lp.poles:
        assert np.min(np.abs(roots - p)) < 1e-6
    # the fifth root is the origin, cancelled by the controller's zero at z = 0
    assert np.min(np.abs(roots)) < 1e-9 and all(abs(z) > 1e-9 for z in lp.zeros[:-1])
    # conjugate pairs come upper pole first; order is by magnitude
    mags = [abs(p) for p in lp.poles]
    assert mags == sorted(mags, reverse=True)


@settings(deadline=None, max_examples=50)
@given(st.floats(0.1, 0.99), st.floats(1.0, 60.0), st.floats(0.001, 0.02))
def test_time_constant_and_damping_ratio_of_a_sampled_pole(zeta, wn, T):
    s = complex(-zeta * wn, wn * math.sqrt(1.0 - zeta**2))
    z = complex(np.exp(s * T))
    poles = LoopPoles(poles=(z, z.conjugate()), zeros=(), T_s=T)
    assert poles.damping_ratio(z) == pytest.approx(zeta, rel=1e-9)
    assert poles.time_constant_s(z) == pytest.approx(1.0 / (zeta * wn), rel=1e-9)


# --- chapter 7: which pole dominates, and which are dipoles


def _loop(zeros, poles, T=0.008):
    """The poles and zeros of a loop built by hand: unit gain at z = 1, as a position loop has."""
    import control

    num, den = np.poly(zeros), np.poly(poles)
    tf = control.tf(num * np.polyval(den, 1.0) / np.polyval(num, 1.0), den, T)
    return tf, LoopPoles(poles=tuple(complex(p) for p in poles), zeros=tuple(complex(z) for z in zeros), T_s=T)


def test_a_pole_beside_a_zero_is_a_dipole_and_the_slowest_other_pole_dominates():
    # 0.95 sits 0.003 from the zero 0.947; the other poles are 0.8 and 0.02 (faster than a sample: e^-1 = 0.37)
    import control

    tf, lp = _loop([0.947, -0.9], [0.95, 0.8, 0.02])
    roles = {round(m.pole.real, 3): m.role for m in lp.modes}
    assert roles == {0.95: "dipole", 0.8: "dominant", 0.02: "fast"}
    assert lp.dominant.pole == 0.8 and lp.dominant.time_constant_s == pytest.approx(-0.008 / math.log(0.8))
    assert [m.pole for m in lp.dipoles] == [0.95] and lp.dipoles[0].zero == 0.947
    # the dipole hardly shows: taken out with its zero, the step response moves by a few % of the step,
    # against the whole step for the dominant pole; checked against python-control's own step response
    k = np.arange(400)
    y = control.step_response(tf, T=k * 0.008).outputs.ravel()
    without, _ = _loop([-0.9], [0.8, 0.02])
    y2 = control.step_response(without, T=k * 0.008).outputs.ravel()
    assert lp.without(lp.dipoles[0]) == pytest.approx(np.max(np.abs(y - y2)), rel=1e-6)
    assert lp.without(lp.dipoles[0]) < 0.05


def test_a_zero_far_from_its_pole_makes_no_dipole_and_each_zero_pairs_with_its_own_pole():
    _, lp = _loop([0.9], [0.95, 0.8])   # 0.05 from 0.95, against 0.15 to the other pole and 0.05 to 1
    assert [m.role for m in lp.modes] == ["dominant", "other"]
    _, lp = _loop([0.95, 0.7], [0.951, 0.702, 0.8])
    assert {round(m.pole.real, 3): m.role for m in lp.modes} == {0.951: "dipole", 0.702: "dipole", 0.8: "dominant"}
    assert {round(m.pole.real, 3): m.zero for m in lp.dipoles} == {0.951: 0.95, 0.702: 0.7}


def test_the_breakaway_double_pole_is_one_dominant_mode_counted_twice(design):
    lp = loop_poles(design.inner, design.controller().two_K, 38.4)
    (m,) = [x for x in lp.modes if x.role != "fast"]
    assert m.role == "dominant" and m.multiplicity == 2 and not m.pair
    assert m.pole.real == pytest.approx(design.outer.z_break, abs=1e-6)


def test_a_mismatched_loop_names_its_pair_and_the_dipole_of_the_controllers_zero(design, report):
    """The design's controller on a lighter arm's plant (B = 0.104 s): its zero no longer cancels the plant's pole."""
    c = design.controller()
    lp = loop_poles(c, c.two_K, 38.4, velocity_plant(report["A"], 0.104, 0.008))
    dom = lp.dominant
    assert dom.pair and 0.9 < dom.damping_ratio < 1.0
    assert dom.time_constant_s == max(m.time_constant_s for m in lp.modes if m.role not in ("dipole", "fast"))
    own = loop_poles(design.inner, c.two_K, 38.4)  # on its own plant the zero cancels exactly: no dipole is left
    assert own.dipoles == ()
