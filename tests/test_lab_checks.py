"""A lab's inputs checked against each other: every plant has an arm, runs against their Parts, predictions.

- ``Lab.design_arm``: ``[design] arm_mm``, else the step test the plant is fitted to, else the
  step test a given A and B match, else Part A's arm; ``Lab.plant_match`` says which.
- ``Lab.checks`` / ``labkit design --config``: a design for another arm than Part A's is named,
  with both arms in mm, as are runs whose sample time, set points or arm disagree with their Part.
- Each Part is simulated on the plant of its own arm where the lab names that arm's step test.
- ``Part.recorded`` and ``Part.prediction``: before the session the design's prediction of a run
  is the linear simulation (labkit.sim) and the virtual rig (labkit.rig) on the Part's arm.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from labkit.cli import main
from labkit.errors import LabkitError, LabkitWarning
from labkit.fit import fit_step
from labkit.io import read_profile, read_run, read_step_test, write_profile
from labkit.lab import MATCH_TOLERANCE_B, Lab, lab_files

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"


T_TAU = {"sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4}
PART_A_445 = {"run_file": DATA / "A_VIRTUAL.M", "step_file": DATA / "ROT445.M", "arm_mm": 445}
PART_B_335 = {"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / "ROT335.M", "arm_mm": 335}
STEP_445 = {"step_file": DATA / "ROT445.M"}


def rot335_design() -> dict[str, object]:
    """[design] with A and B as a student reads them off the 335 mm arm's step test (its graphical fit, rounded):
    the design of conftest's ``given_335`` lab (Part A on the 445 mm arm with its step test, Part B on 335 mm)."""
    f = fit_step(read_step_test(DATA / "ROT335.M"), method="graphical")
    return {"A": round(f.A_counts_per_s_per_V), "B": round(f.B_s, 4), **T_TAU}


# --- every plant has an arm


def test_the_shipped_design_is_made_for_part_as_arm():
    lab = Lab.load(DATA / "lab.toml")
    assert (lab.design_arm.arm_mm, lab.design_arm.source) == (445.0, "step_file")
    assert lab.part_a.on_design_arm and not lab.part_b.on_design_arm
    assert all(c.ok for c in lab.checks)


def test_a_given_plant_belongs_to_the_arm_whose_step_test_it_matches(given_335):
    lab = Lab.load(given_335)
    arm = lab.design_arm
    assert (arm.arm_mm, arm.source, arm.step_file.name) == (335.0, "match", "ROT335.M")
    by_name = {m.path.name: m for m in lab.plant_match.step_tests}
    assert by_name["ROT335.M"].matches and abs(by_name["ROT335.M"].B_rel_diff) < 1e-3
    # the 445 mm arm's B is some 40 % longer: far outside the band
    assert not by_name["ROT445.M"].matches and by_name["ROT445.M"].B_rel_diff < -2 * MATCH_TOLERANCE_B
    assert lab.plant_match.matched is by_name["ROT335.M"]


@pytest.mark.parametrize("step", ["ROT225.M", "ROT335.M", "ROT445.M"])
@pytest.mark.parametrize("method", ["graphical", "lsq"])
def test_either_reading_of_an_arms_step_test_matches_that_arm_and_no_other(lab_toml, step, method):
    """The match rule against the shipped step tests: any reading of one arm's test matches that arm only."""
    f = fit_step(read_step_test(DATA / step), method=method)
    lab = Lab.load(lab_toml(
        design={"A": f.A_counts_per_s_per_V, "B": f.B_s, "step_file": DATA / "ROT225.M", **T_TAU},
        part_a={**PART_A_445, "run_file": "A.M"}, part_b={**PART_B_335, "run_file": "B.M"}))
    matches = [m.path.name for m in lab.plant_match.step_tests if m.matches]
    assert matches == [step]
    assert lab.design_arm.arm_mm == float(step[3:6])


def test_arm_mm_in_the_lab_file_comes_first(lab_toml):
    lab = Lab.load(lab_toml(design={**STEP_445, "arm_mm": 335, **T_TAU}, part_a=PART_A_445, part_b=PART_B_335))
    assert (lab.design_arm.arm_mm, lab.design_arm.source) == (335.0, "arm_mm")
    failed = {c.name: c.message for c in lab.checks if not c.ok}
    assert "ROT445.M" in failed["design step test"] and "445 mm" in failed["design step test"]
    assert "335 mm" in failed["design arm"] and "445 mm" in failed["design arm"]


def test_without_anything_else_the_design_is_for_part_as_arm(lab_toml):
    """The report's lab: A and B given, no step test of Part A's arm; they match no step test the lab names."""
    lab = Lab.load(lab_toml(design={"A": 11667, "B": 0.143, **T_TAU}, part_a={"arm_mm": 445}, part_b=PART_B_335))
    assert (lab.design_arm.arm_mm, lab.design_arm.source) == (445.0, "part_a")
    assert lab.plant_match.matched is None
    assert all(c.ok for c in lab.checks)  # nothing of Part A's arm to hold them against


def test_a_given_plant_that_matches_no_test_of_part_as_arm_is_named(lab_toml):
    lab = Lab.load(lab_toml(design={"A": 11667, "B": 0.2, **T_TAU}, part_a=PART_A_445, part_b=PART_B_335))
    (check,) = [c for c in lab.checks if c.name == "plant match"]
    assert not check.ok and "match none" in check.message and "ROT445.M" in check.message


# --- each Part on its own arm's plant


def test_each_part_runs_on_its_own_arms_plant(given_335):
    lab = Lab.load(given_335)
    a, b = lab.part_a, lab.part_b
    own_a = fit_step(read_step_test(DATA / "ROT445.M"), method="graphical")
    assert not a.on_design_arm and a.own_step and not a.plant_is_design
    assert a.plant.B_s == own_a.B_s and a.plant.B_s > 1.3 * lab.B  # the 445 mm arm, not the design's 335 mm
    assert b.on_design_arm and b.plant.B_s == pytest.approx(lab.B, rel=1e-3)  # two readings of one arm


def test_a_part_on_another_arm_without_its_step_test_is_simulated_on_the_design_plant_and_warned(lab_toml):
    """The given_335 lab without Part A's step test."""
    lab = Lab.load(lab_toml(design=rot335_design(), part_a={**PART_A_445, "step_file": None}, part_b=PART_B_335))
    assert lab.part_a.plant is lab.part_a.design_plant
    (check,) = [c for c in lab.checks if c.name == "design arm"]
    assert not check.ok and "[part_a] step_file" in check.message


# --- the command line warns


def test_design_config_warns_naming_both_arms(given_335, capsys):
    assert main(["design", "--config", str(given_335)]) == 0
    out, err = capsys.readouterr()
    warnings = [line for line in err.splitlines() if line.startswith("labkit: warning:")]
    assert len(warnings) == 1 and err.count("\n") == 1, err
    assert "335 mm" in warnings[0] and "445 mm" in warnings[0] and str(given_335) in warnings[0]
    assert "Type K =" in out  # the design is printed all the same


def test_the_shipped_lab_gives_no_warning(capsys):
    assert main(["design", "--config", str(DATA / "lab.toml")]) == 0
    assert capsys.readouterr().err == ""


def test_lab_warn_is_a_labkit_warning(given_335):
    with pytest.warns(LabkitWarning, match="335 mm arm.*445 mm arm"):
        Lab.load(given_335).warn()


# --- a run against its Part


def test_a_run_that_disagrees_with_its_part_is_named(tmp_path, lab_toml, capsys):
    """The shipped 335 mm run named as Part A's 445 mm one, at another sample time, on another profile."""
    half = read_profile(DATA / "INPUT.TXT").data["setpoint_counts"].to_numpy() / 2
    write_profile(tmp_path / "HALF.TXT", half)
    lab_path = lab_toml(design={**STEP_445, "setpoint_file": "HALF.TXT", **T_TAU, "sample_time": 0.005},
                        part_a={"run_file": DATA / "B_VIRTUAL.M", "arm_mm": 445}, part_b=PART_B_335)
    rc = Lab.load(lab_path).part_a.run_check
    assert rc.recorded and not rc.ok
    assert (rc.sample_time_s, rc.sample_time_ok) == (pytest.approx(0.008), False)
    assert rc.setpoints_ok is False and rc.setpoint_difference_s == 0.0
    assert (rc.made_on_arm_mm, rc.arm_ok) == (335.0, False)
    assert main(["design", "--config", str(lab_path)]) == 0
    err = capsys.readouterr().err
    part_a = [line for line in err.splitlines() if "[part_a] run_file B_VIRTUAL.M" in line]
    assert len(part_a) == 3, err
    assert "8 ms" in part_a[0] and "5 ms" in part_a[0]
    assert "HALF.TXT" in part_a[1] and "335 mm" in part_a[2] and "445" in part_a[2]


def test_a_measured_run_cannot_tell_its_arm(tmp_path, lab_toml):
    """A run file that is not one of the virtual rig's: its arm is not checked (not a failure)."""
    text = (DATA / "A_VIRTUAL.M").read_text(encoding="ascii")
    (tmp_path / "A_MINE.M").write_text(text + "% logged on the rig\n", encoding="ascii")  # the same rows, another file
    lab = Lab.load(lab_toml(design={**STEP_445, **T_TAU}, part_a={"run_file": "A_MINE.M", "arm_mm": 335},
                            part_b=PART_B_335))
    assert np.array_equal(lab.part_a.run.data.to_numpy(), read_run(DATA / "A_VIRTUAL.M").data.to_numpy())
    rc = lab.part_a.run_check
    assert rc.made_on_arm_mm is None and rc.arm_ok is None and rc.ok


# --- before the session: the runs named, not recorded


@pytest.fixture
def before(lab_toml) -> Lab:
    return Lab.load(lab_toml(design={**STEP_445, "sample_time": 0.005, "tau": 0.035, "gear_ratio": 38.4},
                             part_a={"run_file": "A_MINE.M", "arm_mm": 445},
                             part_b={**PART_B_335, "run_file": "B_MINE.M"}))


def test_a_run_not_recorded_yet_is_named_by_file_and_key(before):
    """Named but not there: the file itself raises; every measure is the prediction's; what only a run says is None."""
    part = before.part_a
    assert not part.recorded and part.file_missing and part.state == "file missing"
    assert part.measured_on == "prediction" and not part.run_check.recorded and not part.run_check.ok
    with pytest.raises(LabkitError, match=r"\[part_a\] run_file: no such file.*A_MINE\.M"):
        part.run  # noqa: B018
    assert part.verdict is None and part.identification is None and part.ran_design is None
    assert part.made_with_design is None and part.law_difference == () and part.ran_design_differs == ()
    p = part.prediction
    assert part.steps.experiment == p.steps.virtual == part.steps.virtual and part.steps.linear == p.steps.linear
    assert part.gap_shares is p.gap_shares and part.replay_rms_counts == 0.0
    assert part.limit_s == p.limit_s and part.run_frame is p.run_frame
    assert part.saturated_fraction == p.saturated_fraction and part.simulation_rms_counts == p.simulation_rms_counts
    assert before.same_controller is None
    warned = [c.message for c in before.checks if not c.ok and "run_file" in c.message]
    assert len(warned) == 2 and all("no such file" in m for m in warned), warned


def test_a_run_left_out_of_the_lab_file_is_not_recorded_and_not_warned(lab_toml):
    lab = Lab.load(lab_toml(design={**STEP_445, **T_TAU}, part_a={"arm_mm": 445},
                            part_b={**PART_B_335, "run_file": None}))
    for part in (lab.part_a, lab.part_b):
        assert part.config.run_file is None and part.state == "not recorded" and not part.file_missing
        assert part.run_check.ok and part.verdict is None and part.measured_on == "prediction"
        with pytest.raises(LabkitError, match=r"\[part_(a|b)\] names no run_file"):
            part.run  # noqa: B018
    assert all(c.ok for c in lab.checks if "run" in c.name)
    assert [f.role for f in lab_files(lab)] == ["design step test", "Part B step test"]


def test_a_mistyped_run_file_is_one_warning_naming_the_file_of_a_close_name(tmp_path, lab_toml, capsys):
    import shutil

    shutil.copy(DATA / "A_VIRTUAL.M", tmp_path / "A_MORRIS.M")
    path = lab_toml(design={**STEP_445, **T_TAU}, part_a={"run_file": "A_MORIS.M", "arm_mm": 445}, part_b=PART_B_335)
    lab = Lab.load(path)
    assert lab.part_a.state == "file missing" and lab.part_a.run_check.close_name == "A_MORRIS.M"
    assert main(["design", "--config", str(path)]) == 0
    err = [line for line in capsys.readouterr().err.splitlines() if "[part_a]" in line]
    assert len(err) == 1 and "A_MORIS.M: no such file" in err[0] and "did you mean A_MORRIS.M?" in err[0], err


def test_the_prediction_is_the_designs_controller_on_the_parts_arm(before):
    from labkit.rig import load_params, simulate_run
    from labkit.sim import simulate_linear

    for part in (before.part_a, before.part_b):
        p = part.prediction
        assert p.controller is before.controller and p.T_s == 0.005 and p.arm_mm == part.arm_mm
        assert np.array_equal(p.setpoints_counts, read_profile(DATA / "INPUT.TXT").data["setpoint_counts"].to_numpy())
        lin = simulate_linear(before.controller, before.controller.two_K, 38.4, p.setpoints_counts, T_s=0.005,
                              plant=part.plant_at(0.005))
        assert np.array_equal(p.linear.output_counts, lin.output_counts)
        rig = simulate_run(load_params(), part.arm_mm, p.setpoints_counts, before.controller, T_s=0.005, warn=False)
        assert np.array_equal(p.virtual.output_counts, rig.output_counts)
        assert len(p.steps.linear) == len(p.steps.virtual) == 5
        # until the run is recorded the Part's simulations are the prediction
        assert part.linear is p.linear and np.array_equal(part.virtual, p.virtual.output_counts)
    assert before.part_b.prediction.plant.B_s < before.part_a.prediction.plant.B_s  # Part B's own, shorter arm


def test_the_linear_prediction_settles_as_its_closed_loop_says(before):
    """The linear loop on the design plant (Part A's arm) has the double pole at the breakaway point."""
    p = before.part_a.prediction
    zb = before.outer.z_break
    tau = -before.T_s / math.log(zb)
    first = p.steps.linear[0]
    # a double real pole at zb: the step reaches 90 % near 3.89 time constants, 10 % near 0.53
    assert first.rise_time_s == pytest.approx((3.890 - 0.532) * tau, rel=0.05)


def test_the_predicted_run_is_made_with_the_design(before):
    from labkit.verdict import judge_run

    p = before.part_a.prediction
    v = judge_run(p.run_frame, before.controller, sample_time_s=before.T_s)
    assert v.made_with_design
    assert p.gap_shares.full_rms_counts == 0.0  # the full model is the prediction itself


@pytest.mark.realdata
def test_a_course_run_on_a_part_of_another_arm_is_one_warning_naming_both_arms(tmp_path, lab_toml, real_data_dir):
    """A_MORRIS.M is the 445 mm arm's run (rig-facts), told by its content whatever it is called."""
    import shutil

    shutil.copy(real_data_dir / "A_MORRIS.M", tmp_path / "B_MINE.M")
    lab = Lab.load(lab_toml(design={**STEP_445, **T_TAU}, part_a=PART_A_445,
                            part_b={**PART_B_335, "run_file": "B_MINE.M"}))
    rc = lab.part_b.run_check
    assert (rc.known_as, rc.known_kind, rc.made_on_arm_mm, rc.arm_ok) == ("A_MORRIS.M", "measured", 445.0, False)
    (check,) = [c for c in lab.checks if not c.ok]
    assert "A_MORRIS.M" in check.message and "445 mm" in check.message and "arm_mm = 335" in check.message


@pytest.mark.realdata
def test_the_replay_beside_a_run_is_what_the_calibration_saw_of_it(tmp_path, lab_toml, real_data_dir):
    """The rig's calibration is fitted to the course's Part A run and holds Part B's out (``labkit rig calibrate``'s
    default); a shipped virtual run is the model's own output; the same bytes under another name are the same run,
    and a run the calibration never saw (here A_MORRIS.M with one line more) is a prediction's."""
    import shutil

    shutil.copy(real_data_dir / "B_MORRIS.M", tmp_path / "MINE_B.M")
    seen = Lab.load(lab_toml(design={**STEP_445, **T_TAU}, part_a={**PART_A_445, "run_file": real_data_dir / "A_MORRIS.M"},
                             part_b={**PART_B_335, "run_file": tmp_path / "MINE_B.M"}))
    assert (seen.part_a.replay_kind, seen.part_b.replay_kind) == ("fitted", "held_out")
    (tmp_path / "A_MINE.M").write_bytes((real_data_dir / "A_MORRIS.M").read_bytes() + b"\n")
    other = Lab.load(lab_toml(tmp_path / "other" / "lab.toml", design={**STEP_445, **T_TAU},
                              part_a={**PART_A_445, "run_file": tmp_path / "A_MINE.M"},
                              part_b={**PART_B_335, "run_file": None}))
    assert other.part_a.recorded and other.part_a.replay_kind == "unseen"
    assert other.part_b.replay_kind is None  # no run yet: no replay beside it
    shipped = Lab.load(lab_toml(tmp_path / "shipped" / "lab.toml", design={**STEP_445, **T_TAU}, part_a=PART_A_445,
                                part_b=PART_B_335))
    assert (shipped.part_a.replay_kind, shipped.part_b.replay_kind) == ("virtual", "virtual")
