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


def lab_file(tmp_path: Path, design: str, part_b: str) -> Path:
    """A lab.toml in tmp_path with the shipped runs, the given [design] body and [part_b] extras."""
    path = tmp_path / "lab.toml"
    path.write_text(f"""[design]
{design}
sample_time = 0.008
tau = 0.041
gear_ratio = 38.4

[part_a]
run_file = "{DATA}/A_VIRTUAL.M"
arm_mm = 445

[part_b]
run_file = "{DATA}/B_VIRTUAL.M"
{part_b}
""", encoding="utf-8")
    return path


# --- chapter 7: the loop on Part B's arm, the drive at its limit, other arms and play


@pytest.fixture(scope="module")
def shipped():
    return Lab.load()


def test_the_other_part(shipped):
    assert shipped.part_b.other is shipped.part_a and shipped.part_a.other is shipped.part_b


def test_poles_are_those_of_the_parts_controller_on_each_plant(shipped):
    b = shipped.part_b
    c = b.controller
    for got, plant in ((b.poles, b.plant), (b.design_plant_poles, b.design_plant)):
        assert got == loop_poles(c, c.two_K, shipped.gear_ratio, plant)
    assert b.poles != b.design_plant_poles  # the 335 mm arm's plant is not the design plant


def test_steps_measure_the_run_and_each_simulation(shipped):
    b = shipped.part_b
    d = b.run.data
    t, sp = d["time_s"].to_numpy(), d["setpoint_counts"].to_numpy()
    assert b.steps.experiment == segment_metrics(t, sp, d["output_counts"].to_numpy())
    assert b.steps.linear == segment_metrics(t, sp, b.linear.output_counts)
    assert b.steps.linear_design_plant == segment_metrics(t, sp, b.linear_design_plant.output_counts)
    assert b.steps.virtual == segment_metrics(t, sp, b.virtual)
    assert b.limit_s == limit_time_s(t, sp, d["pwm"].to_numpy())
    assert len(b.limit_s) == len(b.steps.experiment) == 5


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


def test_a_part_on_the_design_arm_has_the_design_plants_poles(tmp_path):
    lab = Lab.load(lab_file(tmp_path, f'step_file = "{DATA}/ROT335.M"\nfit = "lsq"', f'step_file = "{DATA}/ROT335.M"\narm_mm = 335'))
    b = lab.part_b
    assert (b.plant.a, b.plant.gv) == (b.design_plant.a, b.design_plant.gv)
    assert b.poles == b.design_plant_poles
    assert not b.made_with_design  # B_VIRTUAL.M was made with the report's controller
