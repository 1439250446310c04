"""The lab file: keys, paths relative to the file, LABKIT_CONFIG, and its errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from labkit.config import SHIPPED_LAB_TOML, load_lab
from labkit.errors import LabkitError

# Text, not lab_text: the reader's tests read a file as a student types it (comments, aligned values), and each
# malformed file below is this text edited (an unknown key, a wrong type, a TOML mistake).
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
    assert lab.design.A_counts_per_s_per_V is None and lab.design.B_s is None
    assert lab.part_a.run_file == (lab_dir / "A_VIRTUAL.M").resolve() and lab.part_a.arm_mm == 445.0
    assert lab.part_a.existing_run_file() == lab.part_a.run_file
    assert lab.part_a.step_file is None
    assert lab.part_b.step_file == (lab_dir / "ROT335.M").resolve() and lab.part_b.arm_mm == 335.0
    assert (lab.part_a.section, lab.part_b.section) == ("part_a", "part_b")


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


def test_without_a_name_the_shipped_lab_is_read_from_any_folder(tmp_path: Path, monkeypatch) -> None:
    """The default is the installed package data, whatever the working folder, and it is the
    file make_data writes; its named files are there (the book builds from it)."""
    monkeypatch.delenv("LABKIT_CONFIG", raising=False)
    monkeypatch.chdir(tmp_path)
    lab = load_lab()
    assert lab.path.is_absolute() and lab.path.read_text(encoding="utf-8") == SHIPPED_LAB_TOML
    assert lab.design.step_file.name == "ROT445.M" and lab.design.step_file.is_file()
    assert lab.part_b.existing_run_file().name == "B_VIRTUAL.M"


def test_fit_defaults_to_graphical(lab_dir: Path) -> None:
    (lab_dir / "lab.toml").write_text(GOOD.replace('fit = "graphical"\n', ""))
    assert load_lab(lab_dir / "lab.toml").design.fit == "graphical"


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("gear_ratio = 38.4", "gear_ratio = 38.4\ncolour = 1", r"\[design\] unknown key 'colour'"),
        ("tau = 0.041           # s\n", "", r"\[design\] missing key 'tau'"),
        ("arm_mm = 445", "", r"\[part_a\] missing key 'arm_mm'"),
        ('"ROT335.M"', '"ROT999.M"', r"\[part_b\] step_file = 'ROT999.M': no such file"),
        ('fit = "graphical"', 'fit = "eyeball"', r"fit = 'eyeball': expected one of graphical, lsq"),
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


def test_a_lab_loads_before_its_runs_exist(lab_dir: Path) -> None:
    """A student designs before the lab session: the runs are kept as paths, and only what
    needs a run fails, naming the file and the lab key."""
    (lab_dir / "A_VIRTUAL.M").unlink()
    (lab_dir / "B_VIRTUAL.M").unlink()
    lab = load_lab(lab_dir / "lab.toml")
    assert lab.design.step_file == (lab_dir / "ROT445.M").resolve()
    assert lab.part_a.run_file == (lab_dir / "A_VIRTUAL.M").resolve()
    for part, key in ((lab.part_a, r"\[part_a\] run_file"), (lab.part_b, r"\[part_b\] run_file")):
        with pytest.raises(LabkitError, match=key) as info:
            part.existing_run_file()
        assert "lab.toml" in str(info.value) and part.run_file.name in str(info.value)


def test_a_run_before_its_session_may_leave_run_file_out(lab_dir: Path) -> None:
    (lab_dir / "lab.toml").write_text(GOOD.replace('run_file = "A_VIRTUAL.M"\n', "").replace('run_file = "B_VIRTUAL.M"\n', ""))
    lab = load_lab(lab_dir / "lab.toml")
    for part in (lab.part_a, lab.part_b):
        assert part.run_file is None and not part.run_named and not part.run_exists
        with pytest.raises(LabkitError, match=rf"\[{part.section}\] names no run_file"):
            part.existing_run_file()


def test_step_tests_must_still_exist(lab_dir: Path) -> None:
    (lab_dir / "ROT445.M").unlink()
    with pytest.raises(LabkitError, match=r"\[design\] step_file = 'ROT445.M': no such file"):
        load_lab(lab_dir / "lab.toml")


REPORT_PLANT = GOOD.replace('step_file = "ROT445.M"\n', "A = 11667\nB = 0.143\n").replace('fit = "graphical"\n', "")


def test_the_plant_may_be_given_as_A_and_B_without_a_step_test(lab_dir: Path) -> None:
    (lab_dir / "ROT445.M").unlink()
    (lab_dir / "lab.toml").write_text(REPORT_PLANT)
    d = load_lab(lab_dir / "lab.toml").design
    assert (d.A_counts_per_s_per_V, d.B_s, d.step_file) == (11667.0, 0.143, None)
    assert (d.sample_time_s, d.tau_s, d.gear_ratio) == (0.008, 0.041, 38.4)


def test_with_A_and_B_a_step_test_may_still_be_named_and_must_exist(lab_dir: Path) -> None:
    text = REPORT_PLANT.replace("A = 11667", 'step_file = "ROT445.M"\nA = 11667')
    (lab_dir / "lab.toml").write_text(text)
    d = load_lab(lab_dir / "lab.toml").design
    assert d.step_file == (lab_dir / "ROT445.M").resolve() and d.A_counts_per_s_per_V == 11667.0
    (lab_dir / "ROT445.M").unlink()
    with pytest.raises(LabkitError, match=r"\[design\] step_file = 'ROT445.M': no such file"):
        load_lab(lab_dir / "lab.toml")


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("B = 0.143\n", "", r"\[design\] A and B go together"),
        ("A = 11667\n", "", r"\[design\] A and B go together"),
        ("B = 0.143", 'B = 0.143\nfit = "lsq"', r"\[design\] fit = 'lsq' cannot be used with A and B"),
        ("A = 11667\nB = 0.143\n", "", r"\[design\] missing key 'step_file' \(or give the plant as A and B\)"),
        ("A = 11667", "A = -11667", r"\[design\] A=-11667: expected a positive number"),
        ("B = 0.143", 'B = "0.143"', r"\[design\] B: expected a number"),
        ("A = 11667", "A = true", r"\[design\] A: expected a number"),
        ("B = 0.143", "B = 0.143\nb = 1", r"\[design\] unknown key 'b'"),
    ],
)
def test_a_plant_given_half_or_twice_is_refused(lab_dir: Path, old: str, new: str, match: str) -> None:
    assert old in REPORT_PLANT
    (lab_dir / "lab.toml").write_text(REPORT_PLANT.replace(old, new, 1))
    with pytest.raises(LabkitError, match=match) as info:
        load_lab(lab_dir / "lab.toml")
    assert "lab.toml" in str(info.value)


def test_results_are_frozen(lab_dir: Path) -> None:
    lab = load_lab(lab_dir / "lab.toml")
    for obj, field in ((lab, "path"), (lab.design, "tau_s"), (lab.part_a, "arm_mm")):
        with pytest.raises(AttributeError, match="cannot assign"):
            setattr(obj, field, None)
