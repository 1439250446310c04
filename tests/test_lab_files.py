"""labkit.lab: the lab pipeline's helpers for the chapters."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.config import DEFAULT_LAB
from labkit.design import design_chain
from labkit.lab import Lab


# --- chapters 0-2: the lab's files, and the design with each plant
from labkit.lab import lab_files, plant_choices  # noqa: E402

DATA = DEFAULT_LAB.parent


def _sections(run_a: str | Path, run_b: str | Path, step_b: str | Path, **design) -> dict:
    """A lab's sections: ``design`` with the report's T, tau and N, Part A on 445 mm, Part B on 335 mm."""
    return {"design": {**design, "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
            "part_a": {"run_file": run_a, "arm_mm": 445},
            "part_b": {"run_file": run_b, "step_file": step_b, "arm_mm": 335}}


def test_the_shipped_labs_files_are_all_the_virtual_rigs():
    files = lab_files(Lab.load(DEFAULT_LAB))
    assert [f.role for f in files] == ["design step test", "Part A run", "Part B run", "Part B step test"]
    assert all(f.exists and f.virtual for f in files)
    assert [(f.kind, f.rows, f.sample_time_s) for f in files] == [
        ("step", 720, 0.002), ("run", 2000, 0.008), ("run", 2000, 0.008), ("step", 720, 0.002)]


def test_lab_files_tell_copies_edits_and_missing_runs_apart(tmp_path, lab_toml):
    shutil.copy(DATA / "ROT445.M", tmp_path / "ROT445.M")  # a shipped file elsewhere is still the virtual rig's
    edited = (DATA / "ROT335.M").read_text(encoding="utf-8").replace("18", "19", 1)  # one character changed
    (tmp_path / "ROT335.M").write_text(edited, encoding="utf-8")
    lab = Lab.load(lab_toml(**_sections("A_NOT_YET.M", DATA / "B_VIRTUAL.M", "ROT335.M", step_file="ROT445.M")))
    files = {f.role: f for f in lab_files(lab)}
    assert files["design step test"].virtual and files["Part B run"].virtual
    assert files["Part B step test"].exists and not files["Part B step test"].virtual
    missing = files["Part A run"]
    assert (missing.exists, missing.kind, missing.rows, missing.virtual) == (False, None, None, False)
    assert missing.key == "[part_a] run_file"


def test_a_lab_given_by_values_has_no_files():
    assert lab_files(Lab.from_values(A=11667, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)) == ()


def test_plant_choices_put_the_designs_own_plant_first(lab_toml):
    shipped = Lab.load(DEFAULT_LAB)
    choices = plant_choices(shipped)
    assert list(choices) == ["graphical", "lsq"] and choices["graphical"] is shipped.design
    lsq = shipped.with_values(fit="lsq")
    assert list(plant_choices(lsq)) == ["lsq", "graphical"]
    assert plant_choices(lsq)["graphical"].inner.c0 == pytest.approx(shipped.inner.c0, rel=1e-12)
    given = Lab.load(lab_toml(**_sections(DATA / "A_VIRTUAL.M", DATA / "B_VIRTUAL.M", DATA / "ROT335.M",
                                          A=11667, B=0.143, step_file=DATA / "ROT445.M")))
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
