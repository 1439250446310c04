"""labkit.lab.Lab: one lab, computed once, the same for the book and the command line."""

from __future__ import annotations

from pathlib import Path

import pytest

from labkit.errors import LabkitError
from labkit.lab import Lab

DATA = Path(__file__).resolve().parents[1] / "data"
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
