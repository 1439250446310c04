"""Lab.load, lab.with_values and the lab of values alone take the lab file's own names.

The names are those of lab.toml's ``[design]`` section (labkit.config.DESIGN_KEYS, declared
once); ``T`` is another name for ``sample_time``. A value changed in code is checked as the
file's value is, and the message names it as the caller wrote it.
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from labkit.config import DESIGN_KEYS, load_lab
from labkit.errors import LabkitError
from labkit.lab import Lab, changed_in_code

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
SHIPPED = DATA / "lab.toml"


def test_sample_time_is_the_lab_files_name():
    lab = Lab.load(SHIPPED, sample_time=0.005)
    assert lab.T_s == 0.005 and lab.plant.T_s == 0.005
    assert lab.inner.zp == pytest.approx(math.exp(-0.005 / lab.tau_s), rel=1e-15)
    assert Lab.load(SHIPPED, T=0.005).rig_inputs == lab.rig_inputs  # T stays another name for it
    assert changed_in_code(lab) == {"sample_time": 0.005}


@pytest.mark.parametrize("name", [k.key for k in DESIGN_KEYS])
def test_every_key_of_the_design_section_can_be_changed_in_code(name, tmp_path):
    profile = tmp_path / "PROFILE.TXT"
    profile.write_text("".join(f"{v}\n" for v in [0] * 10 + [1000] * 190), encoding="ascii")
    values = {"step_file": DATA / "ROT335.M", "sample_time": 0.004, "tau": 0.03, "gear_ratio": 40.0, "fit": "lsq",
              "A": 11000.0, "B": 0.12, "arm_mm": 335.0, "setpoint_file": profile}
    changes = {name: values[name], **({"B": 0.12} if name == "A" else {"A": 11000.0} if name == "B" else {})}
    lab = Lab.load(SHIPPED).with_values(**changes)
    key = next(k for k in DESIGN_KEYS if k.key == name)
    assert getattr(lab.config.design, key.field) == values[name]
    assert name in changed_in_code(lab)


def test_the_lab_of_values_alone_takes_the_same_names():
    by_name = Lab.from_values(A=11667, B=0.143, sample_time=0.008, tau=0.041, gear_ratio=38.4)
    by_alias = Lab.from_values(A=11667, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)
    assert by_name.rig_inputs == by_alias.rig_inputs
    step = Lab.from_step_test(DATA / "ROT445.M", sample_time=0.008, tau=0.041, gear_ratio=38.4)
    assert step.rig_inputs == Lab.load(SHIPPED).rig_inputs


@pytest.mark.parametrize(("call", "match"), [
    (lambda: Lab.load(SHIPPED, T=0.005, sample_time=0.005), "T and sample_time are one value"),
    (lambda: Lab.load(SHIPPED, sample_time=-1), r"Lab\.load: sample_time=-1: expected a positive number"),
    (lambda: Lab.load(SHIPPED, tau=-1), r"Lab\.load: tau=-1: expected a positive number"),
    (lambda: Lab.load(SHIPPED, taux=0.03), r"Lab\.load: unknown value 'taux'; expected one of step_file, sample_time, T"),
    (lambda: Lab.load(SHIPPED).with_values(arm_mm=0), r"with_values: arm_mm=0: expected a positive number"),
    (lambda: Lab.load(SHIPPED, setpoint_file="NOPE.TXT"), r"setpoint_file='NOPE.TXT': no such file"),
    (lambda: Lab.from_values(A=1, B=1, tau=1, gear_ratio=1), r"Lab\.from_values: missing sample_time"),
])
def test_a_bad_name_or_value_in_code_is_one_error_naming_it(call, match):
    with pytest.raises(LabkitError, match=match):
        call()


def test_the_file_and_code_share_one_check(lab_toml, shipped_sections):
    """The same impossible value is refused by the file and by code, for the same reason."""
    with pytest.raises(LabkitError, match=r"\[design\] tau=-1: expected a positive number") as in_file:
        load_lab(lab_toml(**shipped_sections(design={"tau": -1})))
    with pytest.raises(LabkitError, match=r"tau=-1: expected a positive number") as in_code:
        Lab.load(SHIPPED, tau=-1)
    assert str(in_file.value).split("tau=-1")[1] == str(in_code.value).split("tau=-1")[1]
