"""labkit.saturation: the linear drive against the rig's ±126 limit, step by step."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.saturation import drive_demand
from labkit.sim import simulate_linear
from labkit.units import PWM_LIMIT


@pytest.fixture(scope="module")
def design():
    return design_chain(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)


def _demand(design, setpoints):
    ctl = design.controller()
    sim = simulate_linear(design.inner, ctl.two_K, 38.4, np.asarray(setpoints, dtype=float))
    return sim, drive_demand(sim, ctl)


COURSE = np.repeat([3072.0, 1024.0, 2048.0, 2560.0, 0.0], 400)


@pytest.fixture(scope="module")
def course(design):
    return _demand(design, COURSE)


def test_the_course_profile(course, report):
    sim, d = course
    assert [(s.setpoint_from_counts, s.setpoint_to_counts) for s in d.steps] == [
        (0.0, 3072.0), (3072.0, 1024.0), (1024.0, 2048.0), (2048.0, 2560.0), (2560.0, 0.0)]
    assert [s.t_step_s for s in d.steps] == pytest.approx([0.0, 3.2, 6.4, 9.6, 12.8])
    # the report's numbers: c0 · 2K · 2π/8192 · 128/24 PWM units per count of step
    per_count = report["c0"] * 2 * report["K_rlocfind"] * 2 * np.pi / 8192 * 128 / 24
    assert d.pwm_per_count == pytest.approx(per_count, rel=1e-3)
    assert d.largest.setpoint_to_counts == 3072.0 and d.largest.t_peak_s == 0.0
    assert d.largest.peak_pwm == pytest.approx(3072 * per_count, rel=1e-3)  # about eight times the limit
    assert len(d.steps_beyond) == 5 and 0 < np.count_nonzero(d.beyond) < 0.1 * d.beyond.size


def test_the_jump_at_each_step_is_the_closed_form(course):
    sim, d = course
    jumps = np.diff(np.concatenate([[0.0], sim.m_volts])) * 128 / 24  # python-control's drive, per sample
    for s in d.steps:
        k = int(round(s.t_step_s / sim.T_s))
        step = s.setpoint_to_counts - s.setpoint_from_counts
        assert jumps[k] == pytest.approx(d.pwm_per_count * step, rel=1e-6)


def test_time_beyond_the_limit_counts_the_samples_the_rig_would_clip(course):
    sim, d = course
    drive = np.asarray(sim.m_volts) * 128 / 24
    clipped = np.abs(np.floor(np.abs(drive) + 0.5)) > PWM_LIMIT  # rounded half away from zero
    assert sum(s.beyond_s for s in d.steps) == pytest.approx(np.count_nonzero(clipped) * sim.T_s)
    assert np.array_equal(d.beyond, clipped)


@settings(deadline=None, max_examples=8)
@given(st.floats(0.2, 0.95))
def test_steps_below_the_largest_within_stay_within(design, course, share):
    within = course[1].largest_step_within_counts
    _, d = _demand(design, np.repeat([share * within, 0.0], 150))
    assert d.largest.peak_pwm <= PWM_LIMIT and not d.steps_beyond
    _, d = _demand(design, np.repeat([within / share, 0.0], 150))
    assert d.largest.peak_pwm > PWM_LIMIT and d.steps_beyond


def test_a_set_point_that_never_moves_is_refused(design):
    with pytest.raises(LabkitError, match="never leaves 0 counts"):
        _demand(design, np.zeros(50))
