"""The lab file: keys, paths relative to the file, LABKIT_CONFIG, and its errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from labkit.config import DEFAULT_LAB, load_lab
from labkit.errors import LabkitError

GOOD = """\
[design]
step_file = "ROT445.M"
sample_time = 0.008   # s
tau = 0.041           # s
gear_ratio = 38.4
fit = "graphical"
[part_a]
run_file = "A_VIRTUAL.M"
arm_mm = 445
[part_b]
run_file = "B_VIRTUAL.M"
step_file = "ROT335.M"
arm_mm = 335
"""


@pytest.fixture
def lab_dir(tmp_path: Path) -> Path:
    for name in ("ROT445.M", "ROT335.M", "A_VIRTUAL.M", "B_VIRTUAL.M"):
        (tmp_path / name).write_text("X = [ 1 ];\n")
    (tmp_path / "lab.toml").write_text(GOOD)
    return tmp_path


def test_reads_every_key_with_paths_relative_to_the_file(lab_dir: Path, monkeypatch) -> None:
    monkeypatch.chdir(lab_dir.parent)  # the working folder must not matter
    lab = load_lab(lab_dir / "lab.toml")
    assert lab.path == (lab_dir / "lab.toml").resolve()
    assert lab.design.step_file == (lab_dir / "ROT445.M").resolve()
    assert (lab.design.sample_time_s, lab.design.tau_s, lab.design.gear_ratio) == (0.008, 0.041, 38.4)
    assert lab.design.fit == "graphical"
    assert lab.part_a.run_file.name == "A_VIRTUAL.M" and lab.part_a.arm_mm == 445.0
    assert lab.part_a.step_file is None
    assert lab.part_b.step_file == (lab_dir / "ROT335.M").resolve() and lab.part_b.arm_mm == 335.0


def test_absolute_paths_are_kept(lab_dir: Path, tmp_path_factory) -> None:
    other = tmp_path_factory.mktemp("elsewhere")
    step = other / "MYSTEP.M"
    step.write_text("X = [ 1 ];\n")
    (lab_dir / "lab.toml").write_text(GOOD.replace('"ROT445.M"', f'"{step}"'))
    assert load_lab(lab_dir / "lab.toml").design.step_file == step.resolve()


def test_environment_variable_points_to_another_file(lab_dir: Path, monkeypatch) -> None:
    other = lab_dir / "other.toml"
    other.write_text(GOOD.replace("tau = 0.041", "tau = 0.03"))
    monkeypatch.setenv("LABKIT_CONFIG", str(other))
    assert load_lab().design.tau_s == 0.03
    assert load_lab().path == other.resolve()


def test_default_is_the_projects_lab_file(monkeypatch) -> None:
    monkeypatch.delenv("LABKIT_CONFIG", raising=False)
    assert DEFAULT_LAB == Path(__file__).resolve().parents[1] / "data" / "lab.toml"
    if DEFAULT_LAB.is_file():
        assert load_lab().path == DEFAULT_LAB


def test_fit_defaults_to_graphical(lab_dir: Path) -> None:
    (lab_dir / "lab.toml").write_text(GOOD.replace('fit = "graphical"\n', ""))
    assert load_lab(lab_dir / "lab.toml").design.fit == "graphical"


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("gear_ratio = 38.4", "gear_ratio = 38.4\ncolour = 1", r"\[design\] unknown key 'colour'"),
        ("tau = 0.041           # s\n", "", r"\[design\] missing key 'tau'"),
        ('run_file = "A_VIRTUAL.M"\n', "", r"\[part_a\] missing key 'run_file'"),
        ('"ROT335.M"', '"ROT999.M"', r"\[part_b\] step_file = 'ROT999.M': no such file"),
        ('fit = "graphical"', 'fit = "eyeball"', r"fit = 'eyeball'; expected one of graphical, lsq"),
        ("tau = 0.041", "tau = -0.041", r"\[design\] tau=-0.041: expected a positive number"),
        ("tau = 0.041", 'tau = "fast"', r"\[design\] tau: expected a number"),
        ("arm_mm = 445", "arm_mm = 0", r"\[part_a\] arm_mm=0: expected a positive number"),
        ("[part_b]", "[part_c]", r"unknown section \[part_c\]"),
        ("sample_time = 0.008", "sample_time = = 0.008", r"not a valid TOML file"),
    ],
)
def test_bad_lab_files_name_the_file_and_the_key(lab_dir: Path, old: str, new: str, match: str) -> None:
    assert old in GOOD
    (lab_dir / "lab.toml").write_text(GOOD.replace(old, new, 1))
    with pytest.raises(LabkitError, match=match) as info:
        load_lab(lab_dir / "lab.toml")
    assert "lab.toml" in str(info.value)


def test_missing_section_and_missing_file(lab_dir: Path) -> None:
    text = GOOD.split("[part_b]")[0]
    (lab_dir / "lab.toml").write_text(text)
    with pytest.raises(LabkitError, match=r"missing section \[part_b\]"):
        load_lab(lab_dir / "lab.toml")
    with pytest.raises(LabkitError, match="nope.toml: no such lab file"):
        load_lab(lab_dir / "nope.toml")
