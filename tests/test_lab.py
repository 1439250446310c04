"""labkit.lab: the one lab pipeline the chapters, the command line and the tests call."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from labkit import display
from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.fit import fit_step
from labkit.io import read_profile, read_run, read_step_test
from labkit.lab import Lab
from labkit.sim import simulate_linear
from labkit.verdict import judge_run
import shutil
from hypothesis import given, settings
from hypothesis import strategies as st
from labkit.config import DEFAULT_LAB

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
REPORT = {"A": 11667.0, "B": 0.143, "T": 0.008, "tau": 0.041, "gear_ratio": 38.4}


def write_lab(tmp_path: Path, design: str, part_a: str = 'run_file = "{d}/A_VIRTUAL.M"\narm_mm = 445',
              part_b: str = 'run_file = "{d}/B_VIRTUAL.M"\nstep_file = "{d}/ROT335.M"\narm_mm = 335') -> Path:
    text = f"[design]\n{design}\n\n[part_a]\n{part_a}\n\n[part_b]\n{part_b}\n".replace("{d}", str(DATA))
    path = tmp_path / "lab.toml"
    path.write_text(text, encoding="utf-8")
    return path


@pytest.fixture(scope="module")
def shipped() -> Lab:
    return Lab.load(DATA / "lab.toml")


def test_the_design_is_the_chain_on_the_fitted_step(shipped):
    fit = fit_step(read_step_test(DATA / "ROT445.M"), method="graphical")
    d = design_chain(A=fit.A_counts_per_s_per_V, B=fit.B_s, T=0.008, tau=0.041, gear_ratio=38.4)
    assert shipped.fit == fit
    assert (shipped.inner.c0, shipped.inner.c1, shipped.outer.K_break) == (d.inner.c0, d.inner.c1, d.outer.K_break)
    r = shipped.rig_inputs
    assert (r.a1, r.a2, r.c0, r.c1, r.K) == (d.inner.a1, d.inner.a2, d.inner.c0, d.inner.c1, d.outer.K_break)
    assert shipped.controller.two_K == 2.0 * r.K  # the rig multiplies the typed K by 2


def test_results_are_computed_once(shipped):
    assert shipped.design is shipped.design and shipped.part_a is shipped.part_a
    assert shipped.part_a.verdict is shipped.part_a.verdict


def test_values_changed_in_code(shipped):
    faster = Lab.load(DATA / "lab.toml", tau=0.030)
    assert faster.tau_s == 0.030 and faster.inner.zp == pytest.approx(math.exp(-0.008 / 0.030), rel=1e-15)
    assert faster.A == shipped.A  # the same fit
    lsq = shipped.with_values(fit="lsq")
    assert lsq.fit.method == "lsq" and lsq.A == lsq.fits["lsq"].A_counts_per_s_per_V
    given = Lab.load(DATA / "lab.toml", A=11667, B=0.143)
    assert given.plant_given and given.fit is None and given.A == 11667.0


@pytest.mark.parametrize(("changes", "match"), [
    ({"tua": 0.03}, "unknown value 'tua'"),
    ({"T": -1.0}, "T=-1.0"),
    ({"A": 11667}, "A and B go together"),
    ({"fit": "eyeball"}, "fit='eyeball'"),
    ({"A": 11667, "B": 0.143, "fit": "lsq"}, "cannot be used with A and B"),
    ({"step_file": "/no/such/ROT.M"}, "no such file"),
])
def test_impossible_changes_are_one_clear_error(changes, match):
    with pytest.raises(LabkitError, match=match):
        Lab.load(DATA / "lab.toml", **changes)


def test_a_lab_given_by_its_values_has_the_reports_design():
    lab = Lab.from_values(**REPORT)
    assert lab.rig_inputs.c0 == pytest.approx(0.36410, abs=1e-5) and lab.rig_inputs.K == pytest.approx(111.40, abs=0.01)
    with pytest.raises(LabkitError, match="no Part A"):
        lab.part_a.run


def test_lab_toml_may_give_A_and_B(tmp_path):
    lab = Lab.load(write_lab(tmp_path, "A = 11667\nB = 0.143\nsample_time = 0.008\ntau = 0.041\ngear_ratio = 38.4"))
    assert lab.plant_given and lab.step is None and lab.fits == {}
    # the shipped runs were made with the report's design, and the verdict says so
    assert lab.part_a.made_with_design and lab.part_b.made_with_design
    assert lab.part_a.controller is lab.controller


def test_the_verdict_is_judge_run_on_the_parts_run(shipped):
    for part, name in ((shipped.part_a, "A_VIRTUAL.M"), (shipped.part_b, "B_VIRTUAL.M")):
        v = judge_run(read_run(DATA / name), shipped.controller, sample_time_s=0.008)
        assert part.verdict == v
        # the book's graphical fit is not the report's controller that made the shipped runs
        assert not part.made_with_design
        assert part.controller == part.identification.controller()


def test_a_run_at_another_sample_time_is_simulated_at_its_own(tmp_path):
    lab = Lab.load(write_lab(tmp_path, f'step_file = "{DATA}/ROT335.M"\nsample_time = 0.005\ntau = 0.030\ngear_ratio = 38.4'))
    part = lab.part_a
    assert lab.T_s == 0.005 and part.T_s == pytest.approx(0.008)
    assert part.design_plant.T_s == pytest.approx(0.008) and part.design_plant.B_s == lab.B
    assert not part.made_with_design and any("sample time" in r for r in part.verdict.reasons)
    assert part.linear.T_s == pytest.approx(0.008)


def test_the_arms_own_plant_for_part_b(shipped):
    b = shipped.part_b
    assert b.own_step and b.fit.B_s < shipped.B  # a shorter arm has less inertia
    assert b.plant is not b.design_plant and b.plant.B_s == b.fit.B_s
    assert shipped.part_a.plant is shipped.part_a.design_plant


def test_a_run_not_recorded_yet_is_named(tmp_path):
    lab = Lab.load(write_lab(tmp_path, f'step_file = "{DATA}/ROT445.M"\nsample_time = 0.008\ntau = 0.041\ngear_ratio = 38.4',
                             part_a='run_file = "A_NOT_YET.M"\narm_mm = 445'))
    assert lab.rig_inputs.K > 0  # the design needs no run
    with pytest.raises(LabkitError, match=r"\[part_a\] run_file: no such file"):
        lab.part_a.verdict


def test_the_shipped_runs_are_the_virtual_rigs(shipped, tmp_path):
    assert shipped.virtual_step and shipped.part_a.virtual_run and shipped.part_b.virtual_run


SHIPPED = DATA / "lab.toml"


# --- the command line: Lab.from_step_test


@pytest.mark.parametrize("fit", ["graphical", "lsq"])
def test_a_step_test_and_values_design_as_the_lab_file_does(fit) -> None:
    """The shipped lab.toml names ROT445.M, T = 8 ms, tau = 41 ms, gear 38.4: the same lab without the file."""
    from_file = Lab.load(SHIPPED, fit=fit)
    alone = Lab.from_step_test(DATA / "ROT445.M", T=0.008, tau=0.041, gear_ratio=38.4, fit=fit)
    assert alone.fit == from_file.fit and alone.fit.method == fit
    assert alone.rig_inputs == from_file.rig_inputs
    assert not alone.plant_given and alone.config.path is None


def test_a_relative_step_file_is_the_working_folders(monkeypatch) -> None:
    monkeypatch.chdir(DATA)
    lab = Lab.from_step_test("ROT335.M", T=0.005, tau=0.03, gear_ratio=38.4)
    assert lab.config.design.step_file == DATA / "ROT335.M"
    assert lab.fit.method == "graphical"


@pytest.mark.parametrize(
    ("step_file", "values", "match"),
    [
        ("nope/ROT999.M", {}, r"step_file='nope/ROT999.M': no such file"),
        (DATA / "ROT445.M", {"fit": "eyeball"}, r"fit='eyeball': expected one of graphical, lsq"),
        (DATA / "ROT445.M", {"T": -0.008}, r"T=-0.008: expected a positive number"),
        (DATA / "ROT445.M", {"tau": 0.0}, r"tau=0.0: expected a positive number"),
    ],
)
def test_a_step_test_lab_refuses_bad_values_by_name(step_file, values, match) -> None:
    kwargs = {"T": 0.008, "tau": 0.041, "gear_ratio": 38.4, **values}
    with pytest.raises(LabkitError, match=match):
        Lab.from_step_test(step_file, **kwargs)


def test_a_step_test_lab_has_no_parts() -> None:
    lab = Lab.from_step_test(DATA / "ROT445.M", T=0.008, tau=0.041, gear_ratio=38.4)
    with pytest.raises(LabkitError, match="no Part A"):
        lab.part_a

# --- chapters 4-5: the root locus, the design's linear simulation and its drive

LAB = """\
[design]
step_file = "{data}/ROT335.M"
sample_time = 0.005
tau = 0.030
gear_ratio = 38.4
fit = "lsq"

[part_a]
run_file = "{run}"
arm_mm = 335

[part_b]
run_file = "{data}/A_VIRTUAL.M"
step_file = "{data}/ROT445.M"
arm_mm = 445
"""


def _lab(tmp_path, run: str) -> Lab:
    path = tmp_path / "lab.toml"
    path.write_text(LAB.format(data=DATA, run=run), encoding="utf-8")
    return Lab.load(path)


def test_the_locus_is_the_designs():
    lab = Lab.load()
    assert lab.locus.z_break == lab.outer.z_break and lab.locus.K_break == lab.outer.K_break
    assert lab.locus is lab.locus  # computed once


def test_the_design_is_simulated_with_the_part_a_runs_set_points_at_its_own_sample_time(tmp_path):
    lab = _lab(tmp_path, f"{DATA}/B_VIRTUAL.M")  # a run logged at 8 ms; the design is at 5 ms
    run = read_run(DATA / "B_VIRTUAL.M")
    assert lab.setpoints.from_run and lab.setpoints.path.name == "B_VIRTUAL.M"
    assert np.array_equal(lab.setpoints.counts, run.data["setpoint_counts"].to_numpy())
    assert lab.linear.T_s == pytest.approx(0.005)  # one set point per sample, as the rig reads its file
    expected = simulate_linear(lab.inner, 2 * lab.outer.K_break, 38.4, run.data["setpoint_counts"].to_numpy(),
                               T_s=0.005)
    assert np.allclose(lab.linear.output_counts, expected.output_counts)
    assert display.setpoint_source(lab) == "the set points of the Part A run B_VIRTUAL.M"


def test_a_run_not_yet_recorded_falls_back_to_the_shipped_profile(tmp_path):
    lab = _lab(tmp_path, "A_NOT_YET.M")
    assert not lab.setpoints.from_run and lab.setpoints.path.name == "INPUT.TXT"
    shipped = read_profile(DATA / "INPUT.TXT").data["setpoint_counts"].to_numpy()
    assert np.array_equal(lab.setpoints.counts, shipped)
    text = display.setpoint_source(lab)
    assert "INPUT.TXT" in text and "A_NOT_YET.M has not been recorded yet" in text
    assert len(lab.demand.steps) == 5


def test_a_lab_of_values_alone_uses_the_shipped_profile():
    lab = Lab.from_values(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    assert not lab.setpoints.from_run
    assert "names no Part A run" in display.setpoint_source(lab)
    assert lab.demand.pwm_per_count == pytest.approx(lab.inner.c0 * 2 * lab.outer.K_break * 2 * np.pi / 8192 * 128 / 24)


def test_the_set_points_cannot_be_changed_in_place():
    with pytest.raises(ValueError, match="read-only"):
        Lab.load().setpoints.counts[0] = 1.0

# --- chapters 0-2: the lab's files, and the design with each plant
from labkit.lab import lab_files, plant_choices  # noqa: E402
from labkit import Lab, rig
from labkit.metrics import limit_time_s, segment_metrics
from labkit.sim import loop_poles

DATA = DEFAULT_LAB.parent


def _lab_toml(tmp_path, design: str, run_a: str, run_b: str, step_b: str) -> Lab:
    path = tmp_path / "lab.toml"
    path.write_text(f"[design]\n{design}\nsample_time = 0.008\ntau = 0.041\ngear_ratio = 38.4\n"
                    f'[part_a]\nrun_file = "{run_a}"\narm_mm = 445\n'
                    f'[part_b]\nrun_file = "{run_b}"\nstep_file = "{step_b}"\narm_mm = 335\n', encoding="utf-8")
    return Lab.load(path)


def test_the_shipped_labs_files_are_all_the_virtual_rigs():
    files = lab_files(Lab.load(DEFAULT_LAB))
    assert [f.role for f in files] == ["design step test", "Part A run", "Part B run", "Part B step test"]
    assert all(f.exists and f.virtual for f in files)
    assert [(f.kind, f.rows, f.sample_time_s) for f in files] == [
        ("step", 720, 0.002), ("run", 2000, 0.008), ("run", 2000, 0.008), ("step", 720, 0.002)]


def test_lab_files_tell_copies_edits_and_missing_runs_apart(tmp_path):
    shutil.copy(DATA / "ROT445.M", tmp_path / "ROT445.M")  # a shipped file elsewhere is still the virtual rig's
    edited = (DATA / "ROT335.M").read_text(encoding="utf-8").replace("18", "19", 1)  # one character changed
    (tmp_path / "ROT335.M").write_text(edited, encoding="utf-8")
    lab = _lab_toml(tmp_path, 'step_file = "ROT445.M"', "A_NOT_YET.M", str(DATA / "B_VIRTUAL.M"), "ROT335.M")
    files = {f.role: f for f in lab_files(lab)}
    assert files["design step test"].virtual and files["Part B run"].virtual
    assert files["Part B step test"].exists and not files["Part B step test"].virtual
    missing = files["Part A run"]
    assert (missing.exists, missing.kind, missing.rows, missing.virtual) == (False, None, None, False)
    assert missing.key == "[part_a] run_file"


def test_a_lab_given_by_values_has_no_files():
    assert lab_files(Lab.from_values(A=11667, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)) == ()


def test_plant_choices_put_the_designs_own_plant_first(tmp_path):
    shipped = Lab.load(DEFAULT_LAB)
    choices = plant_choices(shipped)
    assert list(choices) == ["graphical", "lsq"] and choices["graphical"] is shipped.design
    lsq = shipped.with_values(fit="lsq")
    assert list(plant_choices(lsq)) == ["lsq", "graphical"]
    assert plant_choices(lsq)["graphical"].inner.c0 == pytest.approx(shipped.inner.c0, rel=1e-12)
    given = _lab_toml(tmp_path, f'A = 11667\nB = 0.143\nstep_file = "{DATA / "ROT445.M"}"', str(DATA / "A_VIRTUAL.M"),
                      str(DATA / "B_VIRTUAL.M"), str(DATA / "ROT335.M"))
    assert list(plant_choices(given)) == ["given", "graphical", "lsq"]
    alone = Lab.from_values(A=11667, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    assert list(plant_choices(alone)) == ["given"]


@settings(deadline=None, max_examples=60)
@given(st.floats(2000.0, 50000.0), st.floats(0.03, 0.5), st.floats(0.5, 2.0))
def test_A_moves_only_c0_and_c1_and_by_its_own_factor(A, B, factor):
    """What chapter 1 says of the volts convention: A scales c0 and c1 by 1/A and leaves the rest alone."""
    one = design_chain(A=A, B=B, T=0.008, tau=0.041, gear_ratio=38.4)
    two = design_chain(A=A * factor, B=B, T=0.008, tau=0.041, gear_ratio=38.4)
    assert two.inner.c0 == pytest.approx(one.inner.c0 / factor, rel=1e-9)
    assert two.inner.c1 == pytest.approx(one.inner.c1 / factor, rel=1e-9)
    for get in (lambda d: d.plant.a, lambda d: d.plant.z1, lambda d: d.inner.zp, lambda d: d.inner.b0,
                lambda d: d.inner.a1, lambda d: d.inner.a2, lambda d: d.outer.K_break):
        assert get(two) == pytest.approx(get(one), rel=1e-12)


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
