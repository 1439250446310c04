"""labkit.lab: the Part object's results (the chapters ask these)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from labkit import Lab, rig
from labkit.metrics import limit_time_s, segment_metrics
from labkit.sim import loop_poles

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"


# --- chapter 7: the loop on Part B's arm, the drive at its limit, other arms and play


@pytest.fixture(scope="module")
def shipped(configured_lab):
    return configured_lab


def test_the_other_part(shipped):
    assert shipped.part_b.other is shipped.part_a and shipped.part_a.other is shipped.part_b


def test_poles_are_those_of_the_parts_controller_on_each_plant(shipped):
    b = shipped.part_b
    c = b.controller
    for got, plant in ((b.poles, b.plant), (b.design_plant_poles, b.design_plant)):
        assert got == loop_poles(c, c.two_K, shipped.gear_ratio, plant)
    assert b.poles != b.design_plant_poles  # the 335 mm arm's plant is not the design plant


@pytest.mark.parametrize("name", ["a", "b"])
def test_steps_measure_the_run_and_each_simulation(shipped, name):
    p = getattr(shipped, f"part_{name}")
    d = p.run.data
    t, sp = d["time_s"].to_numpy(), d["setpoint_counts"].to_numpy()
    assert p.steps.experiment == segment_metrics(t, sp, d["output_counts"].to_numpy())
    assert p.steps.linear == segment_metrics(t, sp, p.linear.output_counts)
    assert p.steps.linear_design_plant == segment_metrics(t, sp, p.linear_design_plant.output_counts)
    assert p.steps.virtual == segment_metrics(t, sp, p.virtual)
    assert p.limit_s == limit_time_s(t, sp, d["pwm"].to_numpy())
    assert len(p.limit_s) == len(p.steps.experiment) == 5
    # INPUT.TXT (data/README.md): 3072, 1024, 2048, 2560, 0 counts, 400 samples of 8 ms each; every signal has them
    steps = p.steps.experiment
    assert [(m.setpoint_from_counts, m.setpoint_to_counts) for m in steps] == [
        (0, 3072), (3072, 1024), (1024, 2048), (2048, 2560), (2560, 0)]
    assert [m.t_step_s for m in steps] == pytest.approx([0.0, 3.2, 6.4, 9.6, 12.8])
    for other in (p.steps.linear, p.steps.linear_design_plant, p.steps.virtual):
        assert [m.t_step_s for m in other] == [m.t_step_s for m in steps]
    logged = d["output_counts"].to_numpy()
    assert [m.steady_state_error_counts for m in steps] == [m.setpoint_to_counts - logged[i]
                                                            for m, i in zip(steps, (399, 799, 1199, 1599, 1999))]


def test_the_lighter_arm_sits_less_at_the_limit_on_every_step(shipped):
    """The 335 mm arm reaches its speed sooner at the clip (B_VIRTUAL.M against A_VIRTUAL.M)."""
    a, b = shipped.part_a, shipped.part_b
    assert all(tb < ta for ta, tb in zip(a.limit_s, b.limit_s))


def test_robustness_sweep_is_the_virtual_rig_of_this_part(shipped):
    b = shipped.part_b
    s = b.robustness
    assert s.arms_mm == rig.robustness_arms(b.arm_mm) and s.play_factors == rig.ROBUSTNESS_PLAY
    assert s.slip_phase_counts == b.gap_shares.slip_phase_counts
    np.testing.assert_array_equal(s.output(b.arm_mm), b.virtual)  # the same model as the comparisons
    c = b.clip_check
    assert c.arms_mm == (shipped.part_a.arm_mm, b.arm_mm) and c.switches[0] == rig.FULL
    assert not c.switches[1].saturation
    np.testing.assert_array_equal(c.output(b.arm_mm), b.virtual)


def test_a_part_on_the_design_arm_has_the_design_plants_poles(lab_toml):
    lab = Lab.load(lab_toml(
        design={"step_file": DATA / "ROT335.M", "fit": "lsq", "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
        part_a={"run_file": DATA / "A_VIRTUAL.M", "arm_mm": 445},
        part_b={"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / "ROT335.M", "arm_mm": 335}))
    b = lab.part_b
    assert (b.plant.a, b.plant.gv) == (b.design_plant.a, b.design_plant.gv)
    assert b.poles == b.design_plant_poles
    assert not b.made_with_design  # B_VIRTUAL.M was made with the report's controller
