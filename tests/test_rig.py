"""The virtual rig (labkit.rig) without the course's files: limits, identities, shipped data."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from labkit import rig
from labkit.cli import main
from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.fit import fit_step
from labkit.io import read_profile, read_run, read_step_test
from labkit.law import RigController, replay_law, verify_run
from labkit.sim import simulate_linear

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
SHIPPED = ("ROT225.M", "ROT335.M", "ROT445.M", "A_VIRTUAL.M", "B_VIRTUAL.M", "INPUT.TXT", "rig_params.toml", "lab.toml")
SHIPPED_ORDER = SHIPPED  # the order make_data writes them in
#: The report's printed coefficients (a1, a2, c0, c1, 2K), a controller for the error checks.
PRINTED = (0.91219, 0.08781, 0.36410, -0.34429, 2 * 111.40)


@pytest.fixture(scope="module")
def params() -> rig.RigParams:
    return rig.load_params()


# ----------------------------------------------------------------------------- parameters and errors


def test_params_file_round_trips(params, tmp_path):
    path = tmp_path / "p.toml"
    rig.save_params(params, path, "a comment\nsecond line")
    assert rig.load_params(path) == params
    assert path.read_text().startswith("# a comment\n# second line\n")


def test_shipped_params_file_names_the_refit_command():
    head = (DATA / "rig_params.toml").read_text().splitlines()[:5]
    assert any("labkit rig calibrate --data" in line and "--out data/rig_params.toml" in line for line in head)


@pytest.mark.parametrize(
    "field, value",
    [("motor_inertia_kg_m2", -1e-5), ("arm_hub_inertia_kg_m2", -0.01), ("backlash_motor_rad", -0.1),
     ("armature_resistance_ohm", 0.0), ("gear_ratio", -38.4), ("shaft_stiffness_N_m_per_rad", float("nan")),
     ("run_initial_play_fraction", 1.5)],
)
def test_impossible_parameters_are_refused(params, field, value):
    with pytest.raises(LabkitError, match=field):
        replace(params, **{field: value})


def test_saving_parameters_into_a_missing_folder_is_refused(params, tmp_path):
    with pytest.raises(LabkitError, match="does not exist"):
        rig.save_params(params, tmp_path / "no" / "p.toml")


def test_bad_parameter_files_are_refused(tmp_path, params):
    with pytest.raises(LabkitError, match="not found"):
        rig.load_params(tmp_path / "missing.toml")
    bad = tmp_path / "bad.toml"
    rig.save_params(params, bad)
    bad.write_text(bad.read_text() + "colour = 3.0\n")
    with pytest.raises(LabkitError, match="colour"):
        rig.load_params(bad)
    neg = tmp_path / "neg.toml"
    rig.save_params(params, neg)
    neg.write_text(neg.read_text().replace("backlash_motor_rad = ", "backlash_motor_rad = -"))
    with pytest.raises(LabkitError, match="backlash_motor_rad"):
        rig.load_params(neg)


def test_arm_lengths_outside_the_calibration_warn(params):
    with pytest.warns(rig.RigWarning, match="500 mm"):
        rig.simulate_step_test(params, 500)
    with pytest.warns(rig.RigWarning, match="200 mm"):
        rig.simulate_run(params, 200, np.full(20, 100.0), PRINTED)
    with pytest.raises(LabkitError, match="arm length"):
        rig.simulate_step_test(params, -5)


def test_warn_false_silences_the_calibration_warning_but_still_checks_the_arm(params):
    rig.simulate_run(params, 200, np.full(20, 100.0), PRINTED, warn=False)  # filterwarnings=error: no warning
    for bad in (-5, 0, float("nan"), "long"):
        with pytest.raises(LabkitError, match="arm length"):
            rig.simulate_runs_batch(params, bad, np.zeros(10), PRINTED, warn=False)
        with pytest.raises(LabkitError, match="arm length"):
            rig.simulate_step_tests_batch(params, bad, n_rows=10, warn=False)


def test_other_user_mistakes_raise_labkit_error(params):
    with pytest.raises(LabkitError, match="physics step"):
        rig.simulate_run(params, 445, np.zeros(10), PRINTED, dt_s=0.003)
    with pytest.raises(LabkitError, match="controller"):
        rig.simulate_run(params, 445, np.zeros(10), (1.0, 0.0, 0.3))
    with pytest.raises(LabkitError, match="set points"):
        rig.simulate_run(params, 445, [], PRINTED)
    with pytest.raises(LabkitError, match="unknown switch"):
        rig.Switches.only("gravity")


@pytest.mark.parametrize("shape", [(2,), (1, 2), (2, 2), (3,)])
def test_encoder_offsets_of_the_wrong_shape_are_refused(params, shape):
    # runs take (2, B) offsets (motor and output encoder), step tests (B,); here B = 1
    off = np.full(shape, 0.5)
    with pytest.raises(LabkitError, match=r"encoder_offsets: expected shape \(2, 1\)"):
        rig.simulate_runs_batch(params, 445, np.zeros(10), PRINTED, encoder_offsets=off)
    with pytest.raises(LabkitError, match=r"encoder_offsets: expected shape \(1,\)"):
        rig.simulate_step_tests_batch(params, 445, n_rows=10, encoder_offsets=off)


def test_arm_inertia_follows_its_law(params):
    # J(L) = J_hub + m L^2 + rho L^3 / 3, so the third difference over equal steps is constant
    L = np.array([0.2, 0.3, 0.4, 0.5])
    J = np.array([rig.arm_inertia_kg_m2(params, 1000 * x) for x in L])
    expected = params.arm_hub_inertia_kg_m2 + params.arm_tip_mass_kg * L**2 + params.arm_rod_density_kg_per_m * L**3 / 3
    np.testing.assert_allclose(J, expected, rtol=1e-12)
    assert np.all(np.diff(J) > 0)


# ----------------------------------------------------------------------------- identities


def test_without_non_idealities_the_step_test_is_first_order(params):
    from labkit.rig.simulate import STEP_ROWS, STEP_T_S

    A, B = params.first_order(445, viscous=False)
    t = np.arange(STEP_ROWS) * STEP_T_S
    volts = 24.0 * 127 / 128
    x = A * volts * (t - B * (1.0 - np.exp(-t / B)))
    exact = np.diff(x, prepend=0.0) / STEP_T_S
    errs = []
    for dt in (0.0005, 0.00025):
        counts = rig.simulate_step_tests_batch(params, 445, switches=rig.IDEAL, dt_s=dt)[:, 0]
        speed = np.diff(counts, prepend=0.0) / STEP_T_S
        drive = t < 1.0
        errs.append(np.max(np.abs(speed - exact)[drive]) / (A * volts))
    assert errs[0] < 0.01
    assert errs[1] < 0.6 * errs[0]  # converges with the step


def test_the_lsq_fit_of_an_ideal_virtual_step_test_gives_the_models_A_and_B(params):
    sim = rig.simulate_step_test(params, 335, switches=replace(rig.IDEAL, quantisation=True), dt_s=0.00025)
    fit = fit_step(sim.frame(), method="lsq")
    A, B = params.first_order(335, viscous=False)
    # fit_step normalises by 24 V, the model's armature sees 24·127/128 V
    assert fit.A_counts_per_s_per_V == pytest.approx(A * 127 / 128, rel=2e-3)
    assert fit.B_s == pytest.approx(B, rel=1e-2)


@pytest.mark.parametrize("arm", [225, 445])
def test_without_non_idealities_the_rig_is_the_reports_linear_diagram(params, arm):
    A, B = params.first_order(arm, viscous=False)
    design = design_chain(A=A, B=B, T=0.008, tau=0.041, gear_ratio=params.gear_ratio)
    ctl = design.controller()
    sp = rig.course_profile()
    lin = simulate_linear(design.inner, ctl.two_K, params.gear_ratio, sp, T_s=0.008)
    worst = []
    for dt in (0.0005, 0.00025):
        b = rig.simulate_runs_batch(params, arm, sp, ctl, switches=rig.IDEAL, dt_s=dt)
        worst.append(np.max(np.abs(b.output_counts[:, 0] - lin.output_counts)))
    assert worst[0] < 3.0
    assert worst[1] < 0.6 * worst[0]


def test_the_rig_and_the_replay_run_one_law(params):
    """The law of a simulated run, replayed on its own logged columns, gives its PWM bit for bit."""
    ctl = rig.report_controller()
    sim = rig.simulate_run(params, 445, rig.course_profile(), ctl, seed=11)
    typed = rig.round_controller(ctl)  # the rig runs the coefficients as typed (rounding switch on)
    np.testing.assert_array_equal(replay_law(sim.frame(), typed, feedback="free"), sim.pwm)
    assert np.max(np.abs(sim.pwm)) == 126 and np.any(np.abs(sim.pwm) < 126)


def test_a_batch_equals_its_members_run_alone(params):
    sp = rig.course_profile()[::4]
    other = replace(params, backlash_motor_rad=0.3, arm_coulomb_N_m=0.05)
    ctl = rig.report_controller()
    b = rig.simulate_runs_batch([params, other], [445, 300], sp, ctl)
    one = rig.simulate_runs_batch(other, 300, sp, ctl)
    np.testing.assert_array_equal(b.output_counts[:, 1], one.output_counts[:, 0])
    np.testing.assert_array_equal(b.pwm[:, 1], one.pwm[:, 0])
    assert not np.array_equal(b.output_counts[:, 0], b.output_counts[:, 1])


# ----------------------------------------------------------------------------- switches


@pytest.fixture(scope="module")
def profile_runs(params):
    names = rig.Switches.names()
    sws = [rig.IDEAL, rig.FULL] + [rig.Switches.only(n) for n in names]
    b = rig.simulate_runs_batch(params, 445, rig.course_profile(), rig.report_controller(), switches=sws)
    return {"ideal": 0, "full": 1, **{n: 2 + i for i, n in enumerate(names)}}, b


def test_saturation_switch(profile_runs):
    idx, b = profile_runs
    assert np.max(np.abs(b.pwm[:, idx["ideal"]])) > 200  # the linear design asks for far more than ±126
    assert np.max(np.abs(b.pwm[:, idx["saturation"]])) == pytest.approx(126 * 1.0, abs=1e-9)
    assert np.max(np.abs(b.pwm[:, idx["full"]])) == 126


def test_quantisation_switch(profile_runs):
    idx, b = profile_runs
    for col in ("quantisation", "full"):
        for arr in (b.pwm, b.output_counts, b.motor_counts):
            np.testing.assert_array_equal(arr[:, idx[col]], np.round(arr[:, idx[col]]))
    assert np.any(b.pwm[:, idx["ideal"]] != np.round(b.pwm[:, idx["ideal"]]))


def test_backlash_and_compliance_switches(profile_runs, params):
    idx, b = profile_runs
    N = params.gear_ratio

    def lead(col):  # motor ahead of the output, motor counts
        return b.motor_counts[:, idx[col]] - N * b.output_counts[:, idx[col]]

    half_play = 0.5 * params.backlash_motor_rad * 8192 / (2 * math.pi)
    assert np.max(np.abs(lead("ideal"))) < 1.0  # rigid, no play
    assert 0.5 * half_play < np.max(np.abs(lead("backlash"))) <= 2 * half_play + 1.0
    assert np.max(np.abs(lead("compliance"))) > 50.0


def test_encoder_slip_switch_gives_the_logged_count_ratio(profile_runs, params):
    idx, b = profile_runs
    k = 399  # end of the first plateau (3072 counts)
    ratio = b.motor_counts[k, idx["encoder_slip"]] / b.output_counts[k, idx["encoder_slip"]]
    expected = params.gear_ratio * (8192 - params.encoder_slip_counts) / 8192
    assert ratio == pytest.approx(expected, rel=2e-3)
    assert b.motor_counts[k, idx["ideal"]] / b.output_counts[k, idx["ideal"]] == pytest.approx(params.gear_ratio, rel=1e-3)


def test_coefficient_rounding():
    c = rig.round_controller(RigController(a1=0.912193529, a2=0.087806470, c0=0.364093610, c1=-0.344284017,
                                           two_K=222.80135))
    assert (c.a1, c.a2, c.c0, c.c1) == (0.91219, 0.08781, 0.36409, -0.34428)
    assert c.two_K == pytest.approx(2 * 111.40)


def test_delay_switch_delays_the_drive(params):
    slow = replace(params, computation_delay_s=0.002)
    on = rig.simulate_step_tests_batch(slow, 445, switches=rig.Switches.only("delay"))[:, 0]
    off = rig.simulate_step_tests_batch(slow, 445, switches=rig.IDEAL)[:, 0]
    t = np.arange(on.size) * 0.002
    A, _ = slow.first_order(445, viscous=False)
    # 2 ms later drive: the position lags by about speed·2 ms once the speed is up
    lag_counts = (off - on)[(t > 0.6) & (t < 1.0)]
    assert lag_counts.mean() == pytest.approx(A * 24 * 127 / 128 * 0.002, rel=0.05)


# ----------------------------------------------------------------------------- shipped data


@pytest.fixture(scope="module")
def regenerated(tmp_path_factory):
    out = tmp_path_factory.mktemp("data")
    written = rig.make_data(out)
    return out, written


def test_make_data_reproduces_the_shipped_files_byte_for_byte(regenerated):
    out, written = regenerated
    assert sorted(p.name for p in written) == sorted(SHIPPED)
    for name in SHIPPED:
        assert (out / name).read_bytes() == (DATA / name).read_bytes(), name


def test_make_data_writes_the_parameters_it_made_the_files_with(tmp_path, params):
    """rig_params.toml is the file given (byte for byte), or the parameters given, read back the same."""
    import dataclasses

    other = dataclasses.replace(params, arm_tip_mass_kg=2 * params.arm_tip_mass_kg)
    rig.make_data(tmp_path / "obj", params=other)
    assert rig.load_params(tmp_path / "obj" / "rig_params.toml") == other
    rig.save_params(other, tmp_path / "mine.toml", comment="mine")
    rig.make_data(tmp_path / "file", params=tmp_path / "mine.toml")
    assert (tmp_path / "file" / "rig_params.toml").read_bytes() == (tmp_path / "mine.toml").read_bytes()
    assert (tmp_path / "file" / "ROT445.M").read_bytes() == (tmp_path / "obj" / "ROT445.M").read_bytes()
    # its own parameter file, given back: used, and not rewritten
    written = rig.make_data(tmp_path / "file", params=tmp_path / "file" / "rig_params.toml")
    assert "rig_params.toml" not in {p.name for p in written}


def test_make_data_makes_the_runs_with_the_shipped_labs_design_or_a_rival(regenerated, tmp_path, params):
    """By default the runs are made with the shipped lab's own design (so the shipped book finds them made with it);
    a rival controller makes them with another (the report's plant here), the step tests unchanged."""
    from labkit.lab import Lab

    out, _ = regenerated
    lab = Lab.load(out / "lab.toml")
    assert rig.shipped_controller(out) == lab.controller
    assert lab.part_a.state == lab.part_b.state == "made"
    rival = rig.report_controller()
    rig.make_data(tmp_path, params=params, controller=rival)
    assert (tmp_path / "ROT445.M").read_bytes() == (out / "ROT445.M").read_bytes()
    for name in ("A_VIRTUAL.M", "B_VIRTUAL.M"):
        run = read_run(tmp_path / name)
        assert verify_run(run, rig.round_controller(rival)).match_within_1_pwm == 1.0
    assert Lab.load(tmp_path / "lab.toml").part_a.state == "not made"


def test_make_data_keeps_an_edited_lab_toml(lab_toml, tmp_path, params):
    mine = lab_toml(design={"step_file": "MY_STEP.M"}).read_text()
    written = rig.make_data(tmp_path, params=params)
    assert (tmp_path / "lab.toml").read_text() == mine
    assert sorted(p.name for p in written) == sorted(set(SHIPPED) - {"lab.toml"})
    assert all(p.is_file() for p in written)


def test_shipped_step_tests_have_the_course_layout():
    for arm in (225, 335, 445):
        f = read_step_test(DATA / f"ROT{arm}.M")
        d = f.data
        assert f.sample_time_s == pytest.approx(0.002) and len(d) == 720
        np.testing.assert_array_equal(d["motor_speed_counts_per_s"], np.diff(d["motor_counts"], prepend=0.0) / 0.002)
        np.testing.assert_array_equal(d["drive_pwm"], np.where(d["time_s"] < 1.0 - 1e-9, 127, -127))
        assert set(d["flag"]) == {18}
        # speed rises to about 280 000 counts/s and the motor coasts to rest, never reversing
        assert 0.97 < d["motor_speed_counts_per_s"][480:500].mean() / 280000 < 1.03
        assert d["motor_speed_counts_per_s"].min() >= 0 and d["motor_speed_counts_per_s"].iloc[-1] == 0


def test_shipped_runs_follow_the_law_and_the_profile():
    profile = read_profile(DATA / "INPUT.TXT").data["setpoint_counts"].to_numpy()
    np.testing.assert_array_equal(profile, np.repeat([3072, 1024, 2048, 2560, 0], 400))
    ctl = rig.round_controller(rig.shipped_controller(DATA))
    for name in ("A_VIRTUAL.M", "B_VIRTUAL.M"):
        f = read_run(DATA / name)
        d = f.data
        assert f.sample_time_s == pytest.approx(0.008) and len(d) == 2000
        np.testing.assert_array_equal(d["setpoint_counts"], profile)
        np.testing.assert_array_equal(d["error_counts"], d["setpoint_counts"] - d["output_counts"])
        np.testing.assert_array_equal(d["motor_speed_counts_per_s"], np.diff(d["motor_counts"], prepend=0.0) / 0.008)
        assert d["pwm"].abs().max() == 126
        assert verify_run(f, ctl).match_within_1_pwm == 1.0
        # settles on each plateau
        assert np.all(np.abs(d["error_counts"].to_numpy().reshape(5, 400)[:, -1]) <= 3)


def test_shipped_lab_toml_points_at_the_shipped_files():
    from labkit.config import load_lab

    lab = load_lab(DATA / "lab.toml")
    assert lab.design.step_file.name == "ROT445.M" and lab.design.step_file.is_file()
    assert lab.design.sample_time_s == 0.008 and lab.design.tau_s == 0.041 and lab.design.gear_ratio == 38.4
    assert lab.part_a.run_file.name == "A_VIRTUAL.M" and lab.part_a.arm_mm == 445
    assert lab.part_b.run_file.name == "B_VIRTUAL.M" and lab.part_b.step_file.name == "ROT335.M"
    assert lab.part_b.arm_mm == 335


def test_replaying_the_virtual_run_on_the_model_is_close(params):
    run = read_run(DATA / "A_VIRTUAL.M")
    r = rig.replay(run, 445, rig.shipped_controller(DATA), params=params)
    # only the seeded sub-count encoder phases differ from the run that made the file;
    # friction and rounding make that alone worth a few counts (the model's noise floor)
    assert r.rms_counts < 5.0
    assert r.pwm_match_within_2 > 0.95
    ident = rig.replay(run, 445, params=params)  # controller identified from the run
    assert isinstance(ident.controller, RigController)
    assert ident.rms_counts < 10.0


def test_gap_shares_on_the_virtual_run(params):
    run = read_run(DATA / "A_VIRTUAL.M")
    g = rig.gap_shares(run, 445, rig.shipped_controller(DATA), params=params)
    assert g.names == rig.Switches.names()
    assert g.full_rms_counts < 5.0 < 20.0 < g.linear_rms_counts
    assert set(g.share) == set(g.alone_rms_counts) == set(g.names)
    assert all(math.isfinite(v) for v in g.share.values())
    # each share is (linear − alone)/(linear − full)
    s = g.share["saturation"]
    assert s == pytest.approx((g.linear_rms_counts - g.alone_rms_counts["saturation"]) / (g.linear_rms_counts - g.full_rms_counts))


def test_gap_shares_full_model_is_the_replay(params):
    # the gap shares' full model is the replay: the slip phase estimated from the run (B_VIRTUAL.M
    # was made with the parameter file's, and the estimate finds it), unless a phase is given
    run = read_run(DATA / "B_VIRTUAL.M")
    ctl = rig.shipped_controller(DATA)
    r = rig.replay(run, 335, ctl, params=params)
    g = rig.gap_shares(run, 335, ctl, params=params)
    assert g.slip_phase_counts == r.slip_phase_counts == params.encoder_slip_phase_counts
    np.testing.assert_array_equal(g.full_output_counts, r.simulated.output_counts)
    assert g.full_rms_counts == r.rms_counts
    # a phase given explicitly is used as it is
    other = params.encoder_slip_phase_counts - 2000.0
    fixed = rig.gap_shares(run, 335, ctl, params=params, slip_phase_counts=other)
    b = rig.simulate_runs_batch(replace(params, encoder_slip_phase_counts=other), 335,
                                run.data["setpoint_counts"], ctl)
    assert fixed.slip_phase_counts == other
    np.testing.assert_array_equal(fixed.full_output_counts, b.output_counts[:, 0])


def test_replay_and_gap_shares_refuse_a_step_test_naming_the_file(params):
    step = read_step_test(DATA / "ROT445.M")
    for call in (lambda: rig.replay(step, 445, PRINTED, params=params),
                 lambda: rig.gap_shares(step, 445, PRINTED, params=params)):
        with pytest.raises(LabkitError, match=r"ROT445\.M.*run"):
            call()
    with pytest.raises(LabkitError, match="run DataFrame.*setpoint_counts"):
        rig.replay(read_run(DATA / "A_VIRTUAL.M").data.drop(columns="setpoint_counts"), 445, PRINTED, params=params)


# ----------------------------------------------------------------------------- command line


def _run_cli(*args: str, cwd: Path, env: dict | None = None) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "labkit.rig", *args], capture_output=True, text=True, cwd=cwd,
                          env={**os.environ, "PYTHONWARNINGS": "", **(env or {})})


def test_module_command_line_is_labkit_rig(tmp_path):
    proc = _run_cli("replay", str(tmp_path / "nope.M"), "--arm", "445", cwd=tmp_path)
    assert proc.returncode == 2 and proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1 and "nope.M" in proc.stderr and "Traceback" not in proc.stderr


def test_make_data_needs_out(capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["rig", "make-data"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--out" in err[0]
    assert list(tmp_path.iterdir()) == []


def test_make_data_prints_each_file_it_wrote(capsys, tmp_path, monkeypatch):
    """From another folder, in process: it prints each file it wrote, into --out, and nothing else anywhere."""
    package = Path(rig.__file__).resolve().parents[1]
    before = {**_snapshot(package), **_snapshot(ROOT, skip=(".git", ".venv", "_build", ".hypothesis"))}
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    assert main(["rig", "replay", str(DATA / "B_VIRTUAL.M"), "--arm", "335", "--controller",
                 ",".join(map(str, PRINTED))]) == 0
    capsys.readouterr()
    assert main(["rig", "make-data", "--out", str(tmp_path / "d")]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines == [f"wrote {tmp_path / 'd' / name}" for name in SHIPPED_ORDER]
    assert sorted(p.name for p in (tmp_path / "d").iterdir()) == sorted(SHIPPED)
    after = {**_snapshot(package), **_snapshot(ROOT, skip=(".git", ".venv", "_build", ".hypothesis"))}
    assert after == before
    assert list(work.iterdir()) == []


def test_calibrate_needs_the_course_files_named(capsys, monkeypatch):
    monkeypatch.delenv("LABKIT_REAL_DATA", raising=False)
    shipped = rig.DEFAULT_PARAMS_PATH.read_bytes()
    assert main(["rig", "calibrate", "--quick"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--data" in err[0] and "LABKIT_REAL_DATA" in err[0]
    assert rig.DEFAULT_PARAMS_PATH.read_bytes() == shipped


def test_calibrate_refuses_a_folder_without_the_course_files(capsys, tmp_path):
    assert main(["rig", "calibrate", "--data", str(tmp_path)]) == 2
    assert str(tmp_path) in capsys.readouterr().err


def _snapshot(root: Path, skip: tuple[str, ...] = ()) -> dict[str, tuple[int, int]]:
    """Every file under ``root`` (but the ``skip`` folders) with its size and modification time."""
    out = {}
    for dirpath, dirnames, filenames in os.walk(root):
        dirnames[:] = [d for d in dirnames if d not in skip]
        for f in filenames:
            st = (Path(dirpath) / f).stat()
            out[str(Path(dirpath) / f)] = (st.st_size, st.st_mtime_ns)
    return out


@pytest.mark.book  # two fresh interpreters compiling the rig's kernel into an empty cache: make test runs it
def test_the_command_line_writes_only_where_told(tmp_path):
    """From another folder: nothing new in the package or the repository, numba's cache in the user's.

    make check runs the same commands in process (test_make_data_prints_each_file_it_wrote) and
    compiles into a user's cache folder (test_numba_cache_folder_follows_the_users_settings).
    """
    package = Path(rig.__file__).resolve().parents[1]
    before = {**_snapshot(package), **_snapshot(ROOT, skip=(".git", ".venv", "_build", ".hypothesis"))}
    env = {"XDG_CACHE_HOME": str(tmp_path / "cache"), "NUMBA_CACHE_DIR": ""}
    work = tmp_path / "work"
    work.mkdir()
    proc = _run_cli("replay", str(DATA / "B_VIRTUAL.M"), "--arm", "335", "--controller", ",".join(map(str, PRINTED)),
                    cwd=work, env=env)
    assert proc.returncode == 0, proc.stderr
    proc = _run_cli("make-data", "--out", str(tmp_path / "d"), cwd=work, env=env)
    assert proc.returncode == 0, proc.stderr
    after = {**_snapshot(package), **_snapshot(ROOT, skip=(".git", ".venv", "_build", ".hypothesis"))}
    assert after == before
    assert list(work.iterdir()) == []
    cached = list((tmp_path / "cache" / "labkit" / "numba").rglob("*.nbi"))
    assert {p.name.split("-")[0] for p in cached} >= {"kernel.runs_kernel", "kernel.advance_kernel"}


def test_numba_cache_folder_follows_the_users_settings(monkeypatch, tmp_path):
    from labkit.numba_cache import cache_dir, cached_njit

    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "mine"))
    assert cache_dir().parent == tmp_path / "mine"
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_dir().parent == tmp_path / "xdg" / "labkit" / "numba"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_dir().parent == tmp_path / "home" / ".cache" / "labkit" / "numba"
    # and numba writes its cache there, not beside the sources
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    twice = cached_njit(_double)
    assert twice(21.0) == 42.0
    assert [p.name.split("-")[0] for p in cache_dir().rglob("*.nbi")] == ["test_rig._double"]
    assert not list(Path(__file__).parent.rglob("*.nbi"))


def _double(x):
    """A function for numba to compile and cache (test_numba_cache_folder_follows_the_users_settings)."""
    return 2.0 * x


def test_the_rigs_scales_are_defined_in_units_only():
    import labkit.identify
    import labkit.law
    import labkit.rig.calibrate

    scales = {"COUNTS_PER_REV", "RAD_PER_COUNT", "PWM_PER_VOLT", "VOLTS_PER_PWM", "PWM_LIMIT", "VOLT_LIMIT"}
    for module in (rig, labkit.law, labkit.identify, labkit.rig.calibrate):
        assert not scales & set(module.__all__), module.__name__
    assert not any(hasattr(rig, name) for name in scales)
    package = Path(rig.__file__).resolve().parents[1]
    defined = {p.relative_to(package).as_posix() for p in package.rglob("*.py")
               if re.search(r"^(COUNTS_PER_REV|RAD_PER_COUNT|PWM_PER_VOLT|VOLTS_PER_PWM|PWM_LIMIT|VOLT_LIMIT)\b\s*=",
                            p.read_text(encoding="utf-8"), re.MULTILINE)}
    assert defined == {"units.py"}


def test_every_compiled_module_keys_the_cache():
    """Numba checks a cached function against its own file only; the folder's hash covers the rest."""
    from labkit.numba_cache import COMPILED_MODULES

    package = Path(rig.__file__).resolve().parents[1]
    # compiled by the decorator, or by a call (labkit.law.compiled compiles the law's plain functions)
    users = {p.relative_to(package).as_posix() for p in package.rglob("*.py")
             if re.search(r"^@cached_njit|= cached_njit\(", p.read_text(encoding="utf-8"), re.MULTILINE)}
    assert users == set(COMPILED_MODULES)


def test_pyproject_installs_every_subpackage_and_the_shipped_files():
    """Without installing (make check): what a non-editable install takes, as pyproject.toml names it.

    test_installed_package_reads_its_shipped_parameters (make test) installs the package and reads it.
    """
    import tomllib

    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))["tool"]["setuptools"]
    package = ROOT / "labkit"
    subpackages = {".".join(("labkit", *p.parent.relative_to(package).parts)) for p in package.rglob("__init__.py")}
    assert set(config["packages"]) == subpackages | {"labkit.shipped"}
    assert config["package-dir"] == {"labkit.shipped": "data"}
    patterns = config["package-data"]
    shipped = {p.name for p in DATA.iterdir() if p.is_file() and p.name != "__init__.py"}
    assert shipped == {name for name in shipped if any(Path(name).match(pat) for pat in patterns["labkit.shipped"])}
    assert set(SHIPPED) <= shipped
    # the other package data: the explorer's script and stylesheet (labkit.tools.explorer)
    assets = {p.relative_to(package).as_posix() for p in package.rglob("*") if p.suffix in (".js", ".css")}
    declared = {f"{name.removeprefix('labkit.').replace('.', '/')}/{pattern}"
                for name, pats in patterns.items() if name != "labkit.shipped" for pattern in pats}
    assert assets == declared == {"tools/explorer.js", "tools/explorer.css"}


@pytest.mark.book  # pip and three fresh interpreters (one compiling the rig's kernel): make test runs it
def test_installed_package_reads_its_shipped_parameters(tmp_path):
    """A non-editable install (pip, into a folder) finds rig_params.toml as package data."""
    src = tmp_path / "src"
    for name in ("labkit", "data"):
        shutil.copytree(ROOT / name, src / name, ignore=shutil.ignore_patterns("__pycache__"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, src / name)
    site = tmp_path / "site"
    pip = subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--no-build-isolation",
                          "--no-index", "--target", str(site), str(src)], capture_output=True, text=True)
    if pip.returncode != 0:
        pytest.skip(f"cannot build the package here: {pip.stderr.strip().splitlines()[-1:]}")
    env = {"PYTHONPATH": str(site), "XDG_CACHE_HOME": str(tmp_path / "cache"), "NUMBA_CACHE_DIR": ""}
    installed = _snapshot(site)
    code = ("import labkit.rig as r; print(r.__file__); print(r.DEFAULT_PARAMS_PATH);"
            " print(r.load_params() == r.RigParams(**r.load_params().as_dict()));"
            " print(r.fidelity().path == r.DEFAULT_PARAMS_PATH and r.fidelity().runs['A_MORRIS.M'].fitted)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, **env})
    assert proc.returncode == 0, proc.stderr
    module, params_path, ok, figures = proc.stdout.splitlines()
    assert Path(module).is_relative_to(site) and Path(params_path) == site / "labkit" / "shipped" / "rig_params.toml"
    assert ok == "True" and figures == "True"  # the calibration's figures are package data too
    # the book's subpackages are installed too (each must be named in pyproject.toml's packages)
    code = ("import labkit.display.runs as d, labkit.plots.runs as p, labkit.tools.explorer as e;"
            " print(d.__file__); print(p.__file__); print(e.__file__)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, cwd=tmp_path,
                          env={**os.environ, **env, "MPLBACKEND": "Agg", "MPLCONFIGDIR": str(tmp_path / "mpl")})
    assert proc.returncode == 0, proc.stderr
    assert all(Path(f).is_relative_to(site) for f in proc.stdout.splitlines())
    # the explorer's script and stylesheet are installed beside its module
    assert {p.name for p in (site / "labkit" / "tools").iterdir()} >= {"explorer.js", "explorer.css"}
    proc = _run_cli("replay", str(DATA / "A_VIRTUAL.M"), "--arm", "445", "--json", cwd=tmp_path, env=env)
    assert proc.returncode == 0, proc.stderr
    assert json.loads(proc.stdout)["rms_counts"] < 10
    assert _snapshot(site) == installed


def test_is_virtual_tells_the_shipped_files_from_others(tmp_path):
    from labkit.rig import SHIPPED_FILES, is_virtual

    for name in SHIPPED_FILES:
        assert is_virtual(ROOT / "data" / name), name
        copy = tmp_path / name
        copy.write_bytes((ROOT / "data" / name).read_bytes())
        assert is_virtual(copy), f"a copy of {name} is still the virtual rig's"
    edited = tmp_path / "edited.M"
    data = bytearray((ROOT / "data" / "A_VIRTUAL.M").read_bytes())
    data[-10] = ord("9") if data[-10] != ord("9") else ord("8")
    edited.write_bytes(bytes(data))
    assert not is_virtual(edited)
    assert not is_virtual(ROOT / "data" / "lab.toml") and not is_virtual(tmp_path / "missing.M")


# --- chapter 7: which shipped file a file is, and the arm of a shipped run


def test_shipped_file_names_the_file_and_its_arm(tmp_path):
    from labkit.rig import SHIPPED_RUN_ARMS_MM, shipped_file, shipped_run_arm_mm

    for name in rig.SHIPPED_FILES:
        copy = tmp_path / f"copy_of_{name}"
        copy.write_bytes((ROOT / "data" / name).read_bytes())
        assert shipped_file(copy) == name
    assert shipped_run_arm_mm(ROOT / "data" / "A_VIRTUAL.M") == 445.0
    assert shipped_run_arm_mm(ROOT / "data" / "B_VIRTUAL.M") == 335.0
    assert shipped_run_arm_mm(ROOT / "data" / "ROT335.M") is None  # a step test, not a run
    assert shipped_file(ROOT / "data" / "lab.toml") is None and shipped_file(tmp_path / "missing.M") is None
    # make_data makes each run on the arm the table gives: its replay on that arm is closest
    run = read_run(ROOT / "data" / "B_VIRTUAL.M")
    ctl = rig.report_controller()
    near = {arm: rig.replay(run, arm, ctl).rms_counts for arm in (225, 335, 445)}
    assert min(near, key=near.get) == SHIPPED_RUN_ARMS_MM["B_VIRTUAL.M"]
