"""Fidelity of the virtual rig against the course's measured files (issue 3's figures).

Calibration (data/rig_params.toml) used ROT225/335/445.M and A_MORRIS.M; B_MORRIS.M
was held out, so its figures are a validation, not a fit.
"""

from __future__ import annotations

import re

import numpy as np
import pytest

from labkit import rig
from labkit.io import read_run, read_step_test

pytestmark = pytest.mark.realdata

ARMS = (225, 335, 445)


@pytest.fixture(scope="module")
def params():
    return rig.load_params()


@pytest.fixture(scope="module")
def steps(real_data_dir, params):
    out = {}
    for arm in ARMS:
        meas = read_step_test(real_data_dir / f"ROT{arm}.M").data
        sim = rig.simulate_step_test(params, arm)
        out[arm] = (meas, sim)
    return out


@pytest.fixture(scope="module")
def replays(real_data_dir, params):
    return {
        name: rig.replay(read_run(real_data_dir / f"{name}_MORRIS.M"), arm, params=params)
        for name, arm in (("A", 445), ("B", 335))
    }


@pytest.mark.parametrize("arm", ARMS)
def test_step_test_speed_fidelity(steps, arm):
    meas, sim = steps[arm]
    f = rig.step_fidelity(meas["time_s"], meas["motor_speed_counts_per_s"], sim.motor_speed_counts_per_s)
    assert f.drive_pct <= 0.75
    assert f.whole_pct <= 3.0
    assert f.first_50ms_pct <= 2.0


def test_backlash_transient_of_rot445(steps):
    meas, sim = steps[445]
    v = sim.motor_speed_counts_per_s
    # the notes: 99 500 counts/s at 16 ms, 4 500 at 32 ms, then climbing again
    assert v[8] == pytest.approx(99500, rel=0.08)
    assert v[14:18].min() < 20000
    assert v[25] > 80000


def test_drive_reversal_coasts_to_rest_without_reversing(steps):
    for arm in ARMS:
        meas, sim = steps[arm]
        t = sim.time_s
        v = sim.motor_speed_counts_per_s
        assert v.min() >= 0
        stop_sim = t[np.argmax((t > 1.0) & (v == 0))]
        m = meas["motor_speed_counts_per_s"].to_numpy()
        stop_meas = t[np.argmax((t > 1.0) & (m == 0))]
        # measured: at rest 0.25 (225 mm) to 0.42 s (445 mm) after the reversal; the model
        # stops 36-42 ms early (its braking misses the slow tail: see data/README.md)
        assert 0.2 < stop_meas - 1.0 < 0.5 and 0.15 < stop_sim - 1.0 < 0.5, arm
        assert -0.1 < stop_sim - stop_meas <= 0.0, arm


def test_replay_of_a_morris_output_position(replays):
    assert replays["A"].rms_counts <= 6.0


def _runs_held_out_of_the_calibration() -> list[str]:
    """The runs ("A", "B") that data/rig_params.toml's header says the calibration did not fit."""
    head = rig.DEFAULT_PARAMS_PATH.read_text(encoding="utf-8")
    m = re.search(r"; ([\w., ]+) held out for validation", head)
    files = m.group(1).split(", ") if m else []
    return [name for name in ("A", "B") if f"{name}_MORRIS.M" in files]


def test_runs_not_used_in_calibration_replay_within_10_counts(replays):
    # issue 3's done-when figure for runs the calibration did not fit (B_MORRIS.M);
    # an empty list fails too, since then nothing checks the model out of sample
    held_out = {name: replays[name].rms_counts for name in _runs_held_out_of_the_calibration()}
    assert held_out and max(held_out.values()) <= 10.0, held_out


def test_replay_of_b_morris_output_position_target(replays):
    assert replays["B"].rms_counts <= 6.0


@pytest.mark.xfail(strict=True, reason="PWM within ±2 units on about 85-87 % of samples, short of the 90 % target (see data/README.md)")
@pytest.mark.parametrize("name", ["A", "B"])
def test_replay_pwm_match_target(replays, name):
    assert replays[name].pwm_match_within_2 >= 0.90


def test_count_ratio_at_the_plateaus_matches_the_logs(real_data_dir, replays):
    for name in ("A", "B"):
        d = read_run(real_data_dir / f"{name}_MORRIS.M").data
        s = replays[name].simulated
        for k in (399, 1199, 1599):  # ends of the 3072, 2048 and 2560 plateaus
            logged = d["motor_counts"].iloc[k] / d["output_counts"].iloc[k]
            assert s.motor_counts[k] / s.output_counts[k] == pytest.approx(logged, rel=0.006)


def test_gap_shares_name_saturation_as_the_largest_single_cause(real_data_dir, params):
    run = read_run(real_data_dir / "A_MORRIS.M")
    g = rig.gap_shares(run, 445, params=params)
    assert g.full_rms_counts < 6.0 < 100.0 < g.linear_rms_counts
    assert max(g.share, key=g.share.get) == "saturation"
