"""Step-response measures (labkit.metrics) on responses with known values."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from labkit.errors import LabkitError
from labkit.metrics import segment_metrics, step_metrics

DT = 1e-4


def first_order(t, tau):
    return 1.0 - np.exp(-t / tau)


def second_order(t, zeta, wn):
    wd = wn * math.sqrt(1 - zeta**2)
    phi = math.acos(zeta)
    return 1.0 - np.exp(-zeta * wn * t) * np.sin(wd * t + phi) / math.sqrt(1 - zeta**2)


def test_first_order_closed_forms():
    tau = 0.1
    t = np.arange(0.0, 2.0, DT)
    m = step_metrics(t, 1000.0 * first_order(t, tau), 0.0, 1000.0, 0.0)
    assert m.rise_time_s == pytest.approx(tau * math.log(9.0), abs=2 * DT)
    assert m.settling_time_s == pytest.approx(tau * math.log(50.0), abs=2 * DT)
    assert m.overshoot_pct == 0.0
    assert m.steady_state_error_counts == pytest.approx(1000.0 * math.exp(-t[-1] / tau), abs=1e-9)


def test_second_order_closed_forms():
    zeta, wn = 0.3, 10.0
    t = np.arange(0.0, 3.0, DT)
    m = step_metrics(t, second_order(t, zeta, wn), 0.0, 1.0, 0.0)
    assert m.overshoot_pct == pytest.approx(100 * math.exp(-math.pi * zeta / math.sqrt(1 - zeta**2)), rel=1e-4)
    t10 = brentq(lambda s: second_order(s, zeta, wn) - 0.1, 0.0, 0.15)
    t90 = brentq(lambda s: second_order(s, zeta, wn) - 0.9, 0.0, 0.2)
    assert m.rise_time_s == pytest.approx(t90 - t10, abs=2 * DT)
    # last entry into the 2 % band: the envelope bounds it, the exact crossing is found by root finding
    env = -math.log(0.02 * math.sqrt(1 - zeta**2)) / (zeta * wn)
    dev = lambda s: abs(second_order(s, zeta, wn) - 1.0) - 0.02  # noqa: E731
    grid = np.arange(0.0, env + 0.01, 1e-3)
    last_out = grid[np.flatnonzero(np.array([dev(s) for s in grid]) > 0)[-1]]
    ts = brentq(dev, last_out, last_out + 1e-3)
    assert m.settling_time_s == pytest.approx(ts, abs=2 * DT)
    assert ts <= env


def test_downward_step_mirrors_upward():
    t = np.arange(0.0, 1.0, 1e-3)
    up = step_metrics(t, 1024 + 2048 * first_order(t, 0.05), 1024.0, 3072.0, 0.0)
    down = step_metrics(t, 3072 - 2048 * first_order(t, 0.05), 3072.0, 1024.0, 0.0)
    assert up.rise_time_s == pytest.approx(down.rise_time_s)
    assert up.settling_time_s == pytest.approx(down.settling_time_s)
    assert up.steady_state_error_counts == pytest.approx(-down.steady_state_error_counts)


def test_undefined_measures_are_none():
    t = np.arange(0.0, 0.1, 1e-3)
    m = step_metrics(t, first_order(t, 1.0), 0.0, 1.0, 0.0)  # far too slow for the window
    assert m.rise_time_s is None and m.settling_time_s is None


def test_segment_metrics_of_a_run_like_signal():
    T = 0.008
    t = np.arange(1000) * T
    r = np.repeat([3072.0, 1024.0], 500)
    y = np.where(t < 4.0, 3072 * first_order(t, 0.1), 3072 - 2048 * first_order(t - 4.0, 0.2))
    segs = segment_metrics(t, r, y, initial=0.0)
    assert [(s.setpoint_from_counts, s.setpoint_to_counts) for s in segs] == [(0.0, 3072.0), (3072.0, 1024.0)]
    assert segs[0].t_step_s == 0.0 and segs[1].t_step_s == pytest.approx(4.0)
    assert segs[0].rise_time_s == pytest.approx(0.1 * math.log(9), abs=T)
    assert segs[1].rise_time_s == pytest.approx(0.2 * math.log(9), abs=T)
    assert segs[1].settling_time_s == pytest.approx(0.2 * math.log(50), abs=T)


def test_bad_inputs():
    t = np.arange(10.0)
    with pytest.raises(LabkitError, match="different"):
        step_metrics(t, t, 1.0, 1.0, 0.0)
    with pytest.raises(LabkitError, match="length"):
        step_metrics(t, t[:5], 0.0, 1.0, 0.0)
    with pytest.raises(LabkitError, match="window"):
        step_metrics(t, t, 0.0, 1.0, 20.0)
    with pytest.raises(LabkitError, match="increasing"):
        step_metrics(t[::-1], t, 0.0, 1.0, 0.0)
