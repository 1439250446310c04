"""What chapter 6 asks of labkit.lab.Part: step measures, the run's time at the clip, the linear drive, RMS.

Kept apart from tests/test_lab.py, which chapter 7's work adds at the same time.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from labkit import Lab
from labkit.io import read_run, write_run
from labkit.units import PWM_LIMIT

DATA = Path(__file__).resolve().parents[1] / "data"


@pytest.fixture(scope="module")
def lab(configured_lab):
    return configured_lab


def test_the_simulations_distance_is_the_linear_simulations_not_the_rigs_linear_model(lab):
    part = lab.part_a
    diff = part.linear.output_counts - part.run.data["output_counts"].to_numpy()
    assert part.simulation_rms_counts == pytest.approx(np.linalg.norm(diff) / np.sqrt(diff.size))
    # the virtual rig's all-off model has its own constants: another linear model, another distance
    assert part.simulation_rms_counts != pytest.approx(part.gap_shares.linear_rms_counts, rel=1e-3)
    assert part.gap_shares.full_rms_counts < part.simulation_rms_counts


def test_the_share_of_samples_at_the_clip_counts_the_logged_drive(tmp_path, lab_toml, shipped_sections):
    run = read_run(DATA / "A_VIRTUAL.M").data.copy()
    pwm = np.zeros(len(run), dtype=int)
    pwm[[3, 10, 11, 500]] = [PWM_LIMIT, -PWM_LIMIT, PWM_LIMIT, -PWM_LIMIT]
    pwm[[20, 21]] = [PWM_LIMIT - 1, 1 - PWM_LIMIT]  # one unit short of the clip: not at it
    run["pwm"] = pwm
    write_run(tmp_path / "A_CLIP.M", run)
    part = Lab.load(lab_toml(**shipped_sections(part_a={"run_file": tmp_path / "A_CLIP.M"}))).part_a
    assert part.saturated_fraction == pytest.approx(4 / len(run))
