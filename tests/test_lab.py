"""labkit.lab: the one lab pipeline the chapters, the command line and the tests call."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.fit import fit_step
from labkit.io import read_run, read_step_test
from labkit.lab import Lab
from labkit.verdict import judge_run

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
REPORT = {"A": 11667.0, "B": 0.143, "T": 0.008, "tau": 0.041, "gear_ratio": 38.4}


def _sections(part_a: dict | None = None, **design) -> dict:
    """A lab's sections: ``design``; Part A's run ``part_a`` (the shipped one by default), the shipped Part B."""
    return {"design": design, "part_a": part_a or {"run_file": DATA / "A_VIRTUAL.M", "arm_mm": 445},
            "part_b": {"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / "ROT335.M", "arm_mm": 335}}


@pytest.fixture(scope="module")
def shipped(shipped_lab) -> Lab:
    return shipped_lab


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


def test_lab_toml_may_give_A_and_B(lab_toml):
    lab = Lab.load(lab_toml(**_sections(A=11667, B=0.143, sample_time=0.008, tau=0.041, gear_ratio=38.4)))
    assert lab.plant_given and lab.step is None and lab.fits == {}
    # the shipped runs were made with the graphical reading of ROT445.M (data/README.md), not the report's plant:
    # c0 is 2.3 % away, and the verdict says so
    assert not lab.part_a.made_with_design and not lab.part_b.made_with_design
    assert set(lab.part_a.verdict.off) == {"c0", "c1"}
    assert lab.part_a.controller == lab.part_a.identification.controller()


def test_the_verdict_is_judge_run_on_the_parts_run(shipped):
    for part, name in ((shipped.part_a, "A_VIRTUAL.M"), (shipped.part_b, "B_VIRTUAL.M")):
        v = judge_run(read_run(DATA / name), shipped.controller, sample_time_s=0.008)
        assert part.verdict == v
        # the shipped runs were made with the shipped lab's own design (data/README.md)
        assert part.made_with_design and part.state == "made" and part.measured_on == "run"
        assert part.controller is shipped.controller and part.ran_design_differs == ()
    assert shipped.same_controller.same


def test_a_run_at_another_sample_time_is_simulated_at_its_own(lab_toml):
    lab = Lab.load(lab_toml(**_sections(step_file=DATA / "ROT335.M", sample_time=0.005, tau=0.030, gear_ratio=38.4)))
    part = lab.part_a
    assert lab.T_s == 0.005 and part.T_s == pytest.approx(0.008)
    assert part.design_plant.T_s == pytest.approx(0.008) and part.design_plant.B_s == lab.B
    assert not part.made_with_design and not part.verdict.same_T and part.verdict.reasons[0].code == "sample_time"
    assert part.linear.T_s == pytest.approx(0.008)


def test_the_arms_own_plant_for_part_b(shipped):
    b = shipped.part_b
    assert b.own_step and b.fit.B_s < shipped.B  # a shorter arm has less inertia
    assert b.plant is not b.design_plant and b.plant.B_s == b.fit.B_s
    assert shipped.part_a.plant is shipped.part_a.design_plant


def test_a_run_not_recorded_yet_is_named(lab_toml):
    lab = Lab.load(lab_toml(**_sections(step_file=DATA / "ROT445.M", sample_time=0.008, tau=0.041, gear_ratio=38.4,
                                        part_a={"run_file": "A_NOT_YET.M", "arm_mm": 445})))
    assert lab.rig_inputs.K > 0  # the design needs no run
    assert lab.part_a.verdict is None and lab.part_a.state == "file missing"
    with pytest.raises(LabkitError, match=r"\[part_a\] run_file: no such file"):
        lab.part_a.run  # noqa: B018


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
