"""labkit.lab: the lab pipeline and its helpers."""

from __future__ import annotations

from importlib import resources
from pathlib import Path

import pytest

from labkit import Lab
from labkit.errors import LabkitError

SHIPPED = Path(str(resources.files("labkit.shipped")))


# --- chapters 8-9: the lab against the report, and the lab file as used
from labkit.lab import changed_in_code, design_on  # noqa: E402


def _sections(part_a_arm: int = 445, **design) -> dict:
    """A lab's sections: ``design`` with the report's T, tau and N; runs not yet recorded."""
    return {"design": {**design, "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
            "part_a": {"run_file": "A.M", "arm_mm": part_a_arm},
            "part_b": {"run_file": "B.M", "step_file": SHIPPED / "ROT335.M", "arm_mm": 335}}


@pytest.mark.parametrize(("name", "arm"), [("ROT445.M", 445.0), ("rot225.m", 225.0), ("ROT335.csv", 335.0),
                                           ("mystep.M", 123.0), ("step445.M", 123.0)])
def test_the_design_arm_is_the_step_tests_name_else_part_as(tmp_path, lab_toml, name, arm):
    (tmp_path / name).write_bytes((SHIPPED / "ROT445.M").read_bytes())
    lab = Lab.load(lab_toml(**_sections(step_file=name, part_a_arm=123)))
    assert lab.design_arm_mm == arm


def test_the_design_arm_of_a_lab_of_values_is_not_known(lab_toml):
    assert Lab.load(lab_toml(**_sections(A=11667, B=0.143, part_a_arm=445))).design_arm_mm == 445.0
    assert Lab.from_values(A=11667, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4).design_arm_mm is None


def test_changed_in_code_names_what_differs_from_the_file():
    assert changed_in_code(Lab.load()) == {}
    assert changed_in_code(Lab.load(tau=0.03)) == {"tau": 0.03}
    assert changed_in_code(Lab.load().with_values(A=12000.0, B=0.15, T=0.005)) == {
        "sample_time": 0.005, "A": 12000.0, "B": 0.15}
    assert changed_in_code(Lab.load(tau=0.041)) == {}  # the file's own value is no change
    assert changed_in_code(Lab.from_values(A=11667, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)) == {}


def test_design_on_part_b_is_the_design_made_on_its_fit():
    lab = Lab.load(fit="lsq")
    other = design_on(lab.part_b)
    fit = lab.part_b.fit
    assert fit.method == "lsq" and (other.A, other.B) == (fit.A_counts_per_s_per_V, fit.B_s)
    assert (other.T_s, other.tau_s, other.gear_ratio) == (lab.T_s, lab.tau_s, lab.gear_ratio)
    assert other.inner.c0 != lab.inner.c0


def test_design_on_a_part_without_a_step_test_is_refused(lab_toml):
    lab = Lab.load(lab_toml(**_sections(A=11667, B=0.143)))
    with pytest.raises(LabkitError, match="Part A has no step test to design on"):
        design_on(lab.part_a)
