"""labkit.io on the course's measured files (skipped when they are absent)."""

from __future__ import annotations

import numpy as np
import pytest

from labkit import io

pytestmark = pytest.mark.realdata

STEPS = ["ROT225.M", "ROT335.M", "ROT445.M"]
RUNS = ["A_MORRIS.M", "B_MORRIS.M"]
PROFILES = ["INPUT.TXT", "SMALSTEP.TXT"]


@pytest.mark.parametrize("name", STEPS)
def test_step_files(real_data_dir, name):
    lab = io.read_lab_file(real_data_dir / name)
    assert lab.kind == "step" and lab.matrix_name == "TEST"
    assert lab.data.shape == (720, 5) and lab.sample_time_s == 0.002
    d = lab.data
    # speed is the change of position over one 2 ms sample: diff/0.002 = diff*500, exactly
    np.testing.assert_array_equal(d["motor_speed_counts_per_s"].to_numpy()[1:], np.diff(d["motor_counts"]) * 500)
    assert set(d["drive_pwm"]) == {127.0, -127.0} and set(d["flag"]) == {18.0}
    assert (d.loc[d["time_s"] < 1.0, "drive_pwm"] == 127).all()


@pytest.mark.parametrize("name", RUNS)
def test_run_files(real_data_dir, name):
    lab = io.read_run(real_data_dir / name)
    assert lab.matrix_name == "RUN" and lab.data.shape == (2000, 7) and lab.sample_time_s == 0.008
    d = lab.data
    np.testing.assert_array_equal(d["error_counts"], d["setpoint_counts"] - d["output_counts"])
    # speed = diff(motor)/T with T = 8 ms: diff*125, exactly
    np.testing.assert_array_equal(d["motor_speed_counts_per_s"].to_numpy()[1:], np.diff(d["motor_counts"]) * 125)
    np.testing.assert_allclose(d["time_s"], np.arange(2000) * 0.008, rtol=0, atol=1e-12)
    assert d["pwm"].abs().max() == 126


@pytest.mark.parametrize("name", PROFILES)
def test_profile_files(real_data_dir, name):
    lab = io.read_profile(real_data_dir / name)
    assert lab.data.shape == (2000, 1) and lab.sample_time_s is None


def test_input_profile_is_the_runs_setpoint(real_data_dir):
    profile = io.read_profile(real_data_dir / "INPUT.TXT").data["setpoint_counts"].to_numpy()
    np.testing.assert_array_equal(profile[::400], [3072, 1024, 2048, 2560, 0])
    for name in RUNS:
        np.testing.assert_array_equal(io.read_run(real_data_dir / name).data["setpoint_counts"], profile)


@pytest.mark.parametrize("name", STEPS + RUNS + PROFILES)
def test_writer_round_trip(real_data_dir, tmp_path, name):
    import pandas as pd

    src = real_data_dir / name
    lab = io.read_lab_file(src)
    write = {"step": io.write_step_test, "run": io.write_run, "profile": io.write_profile}[lab.kind]
    out = tmp_path / name
    write(out, lab.data)
    back = io.read_lab_file(out)
    pd.testing.assert_frame_equal(back.data, lab.data)
    assert back.kind == lab.kind and back.sample_time_s == lab.sample_time_s
    if name != "SMALSTEP.TXT":
        # the writer reproduces the course's bytes: the format matches exactly
        assert out.read_bytes() == src.read_bytes()


def test_smalstep_layout_quirk(real_data_dir, tmp_path):
    # SMALSTEP.TXT writes 768 in 5 characters where every other value uses 6;
    # the writer uses 6 throughout, so only those lines differ.
    src = (real_data_dir / "SMALSTEP.TXT").read_bytes().split(b"\r\n")
    out = tmp_path / "S.TXT"
    io.write_profile(out, io.read_profile(real_data_dir / "SMALSTEP.TXT").data)
    mine = out.read_bytes().split(b"\r\n")
    assert len(mine) == len(src)
    differ = {(a, b) for a, b in zip(src, mine) if a != b}
    assert differ == {(b"  768", b"   768")}


@pytest.mark.parametrize("suffix", [".csv", ".CSV"])
def test_csv_round_trip_of_real_run(real_data_dir, tmp_path, suffix):
    import pandas as pd

    lab = io.read_run(real_data_dir / "A_MORRIS.M")
    out = tmp_path / ("A_MORRIS" + suffix)
    io.write_run(out, lab)
    back = io.read_lab_file(out)
    pd.testing.assert_frame_equal(back.data, lab.data)
    assert back.sample_time_s == 0.008
