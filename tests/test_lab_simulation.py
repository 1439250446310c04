"""labkit.lab: the Lab pipeline's results."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from labkit import Lab
from labkit.io import read_profile, read_run
from labkit.sim import simulate_linear

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"


# --- chapters 4-5: the root locus, the design's linear simulation and its drive

def _lab(lab_toml, run: str | Path, **design) -> Lab:
    return Lab.load(lab_toml(
        design={"step_file": DATA / "ROT335.M", "sample_time": 0.005, "tau": 0.030, "gear_ratio": 38.4, "fit": "lsq",
                **design},
        part_a={"run_file": run, "arm_mm": 335},
        part_b={"run_file": DATA / "A_VIRTUAL.M", "step_file": DATA / "ROT445.M", "arm_mm": 445}))


def test_the_locus_is_the_designs():
    lab = Lab.load()
    assert lab.locus.z_break == lab.outer.z_break and lab.locus.K_break == lab.outer.K_break
    assert lab.locus is lab.locus  # computed once


def test_the_design_is_simulated_with_the_labs_profile_at_its_own_sample_time(lab_toml):
    lab = _lab(lab_toml, DATA / "B_VIRTUAL.M")  # a run logged at 8 ms; the design is at 5 ms
    shipped = read_profile(DATA / "INPUT.TXT").data["setpoint_counts"].to_numpy()
    assert lab.setpoints.shipped and lab.setpoints.path.name == "INPUT.TXT"
    assert np.array_equal(lab.setpoints.counts, shipped)
    assert lab.linear.T_s == pytest.approx(0.005)  # one set point per sample, as the rig reads its file
    expected = simulate_linear(lab.inner, 2 * lab.outer.K_break, 38.4, shipped, T_s=0.005)
    assert np.allclose(lab.linear.output_counts, expected.output_counts)


def test_the_labs_profile_is_its_setpoint_file(lab_toml, tmp_path):
    """A profile of the lab's own (here the steps halved) is what the design is simulated with."""
    from labkit.io import write_profile

    half = read_profile(DATA / "INPUT.TXT").data["setpoint_counts"].to_numpy() / 2
    write_profile(tmp_path / "HALF.TXT", half)
    lab = _lab(lab_toml, "A_NOT_YET.M", setpoint_file="HALF.TXT")
    assert not lab.setpoints.shipped and lab.setpoints.path == tmp_path / "HALF.TXT"
    assert np.array_equal(lab.setpoints.counts, half)
    assert lab.linear.setpoint_counts.max() == 1536


def test_a_run_not_yet_recorded_changes_nothing_of_the_design(lab_toml):
    lab = _lab(lab_toml, "A_NOT_YET.M")
    assert lab.setpoints.shipped and lab.setpoints.path.name == "INPUT.TXT"
    assert len(lab.demand.steps) == 5


def test_a_lab_of_values_alone_uses_the_shipped_profile():
    lab = Lab.from_values(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    assert lab.setpoints.shipped
    assert lab.demand.pwm_per_count == pytest.approx(lab.inner.c0 * 2 * lab.outer.K_break * 2 * np.pi / 8192 * 128 / 24)


def test_the_set_points_cannot_be_changed_in_place():
    with pytest.raises(ValueError, match="read-only"):
        Lab.load().setpoints.counts[0] = 1.0
