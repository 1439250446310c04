"""labkit.rig.sweep: a run's controller over arms × gear play × switches, modelled as the replay is."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from labkit import rig
from labkit.errors import LabkitError
from labkit.io import read_run
from labkit.metrics import overshoot_counts, segment_metrics

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def run():
    return read_run(ROOT / "data" / "B_VIRTUAL.M")


@pytest.fixture(scope="module")
def ctl():
    return rig.report_controller()


@pytest.fixture(scope="module")
def grid(run, ctl):
    no_clip = replace(rig.FULL, saturation=False)
    return rig.sweep(run, 335, ctl, (225, 335, 445), play_factors=(0.0, 1.0, 2.0), switches=(rig.FULL, no_clip))


def test_the_run_arm_member_is_the_replay_of_the_run(run, ctl, grid):
    """Same modelling as labkit.rig.replay: the slip phase from the run, the shipped parameters."""
    r = rig.replay(run, 335, ctl)
    np.testing.assert_array_equal(grid.output(335), r.simulated.output_counts)
    assert grid.slip_phase_counts == r.slip_phase_counts


def test_other_members_are_single_runs_with_that_arm_play_and_switches(run, ctl, grid):
    p = rig.load_params()
    sp = run.data["setpoint_counts"].to_numpy()
    no_clip = replace(rig.FULL, saturation=False)
    for arm, play, sw in ((225, 0.0, rig.FULL), (445, 2.0, no_clip)):
        one = rig.simulate_run(replace(p, backlash_motor_rad=play * p.backlash_motor_rad), arm, sp, ctl,
                               switches=sw, slip_phase_counts=grid.slip_phase_counts)
        np.testing.assert_array_equal(grid.output(arm, play, sw), one.output_counts)


def test_grids_are_the_members_measures(grid):
    assert grid.n_runs == 2 * 3 * 3 == grid.output_counts.shape[1] * 3 * 3
    assert grid.output_counts.shape == (2000, 2, 3, 3)
    assert not grid.output_counts.flags.writeable
    for i, sw in enumerate(grid.switches):
        for j, play in enumerate(grid.play_factors):
            for k, arm in enumerate(grid.arms_mm):
                ms = segment_metrics(grid.time_s, grid.setpoint_counts, grid.output(arm, play, sw))
                assert grid.measures(arm, play, sw) == ms
                assert grid.overshoot_counts[i, j, k] == max(overshoot_counts(m) for m in ms)
                assert grid.final_error_counts[i, j, k] == max(abs(m.steady_state_error_counts) for m in ms)
                assert grid.settling_s[i, j, k] == max(m.settling_time_s for m in ms)


def test_without_the_clip_the_drive_goes_beyond_126(run, ctl, grid):
    """The clip switch is what it says: the model's drive exceeds ±126 only without it."""
    p = rig.load_params()
    sp = run.data["setpoint_counts"].to_numpy()
    no_clip = replace(rig.FULL, saturation=False)
    b = rig.simulate_runs_batch(p, 335, sp, ctl, switches=[rig.FULL, no_clip], slip_phase_counts=grid.slip_phase_counts)
    assert np.max(np.abs(b.pwm[:, 0])) == 126 and np.max(np.abs(b.pwm[:, 1])) > 126
    np.testing.assert_array_equal(b.output_counts[:, 1], grid.output(335, 1.0, no_clip))


def test_the_robustness_arms_hold_the_runs_own():
    assert rig.ROBUSTNESS_ARMS_MM == (225.0, 280.0, 335.0, 390.0, 445.0)
    assert rig.robustness_arms(335) == rig.ROBUSTNESS_ARMS_MM
    assert rig.robustness_arms(300) == (225.0, 280.0, 300.0, 335.0, 390.0, 445.0)


def test_bad_requests_are_refused_by_name(run, ctl, grid):
    with pytest.raises(LabkitError, match=r"play factors must be finite and at least 0"):
        rig.sweep(run, 335, ctl, (335,), play_factors=(-1.0,))
    with pytest.raises(LabkitError, match=r"play factors must be numbers"):
        rig.sweep(run, 335, ctl, (335,), play_factors=("lots",))
    with pytest.raises(LabkitError, match=r"at least one arm"):
        rig.sweep(run, 335, ctl, ())
    with pytest.raises(LabkitError, match=r"arm length: expected a positive number of mm"):
        rig.sweep(run, 335, ctl, (-5,))
    with pytest.raises(LabkitError, match=r"switches must be labkit.rig.Switches"):
        rig.sweep(run, 335, ctl, (335,), switches=("full",))
    with pytest.raises(LabkitError, match=r"no member with arm 300 mm"):
        grid.output(300)


def test_an_arm_outside_the_calibration_warns_unless_told_not_to(run, ctl):
    with pytest.warns(rig.RigWarning, match=r"arm length 500 mm is outside the calibrated 225–445 mm"):
        rig.sweep(run, 335, ctl, (500,), slip_phase_counts=0.0)
    rig.sweep(run, 335, ctl, (500,), slip_phase_counts=0.0, warn=False)  # filterwarnings=error: no warning


def test_the_sweep_is_deterministic(run, ctl, grid):
    again = rig.sweep(run, 335, ctl, (225, 335, 445), play_factors=(0.0, 1.0, 2.0), switches=grid.switches)
    np.testing.assert_array_equal(again.output_counts, grid.output_counts)
