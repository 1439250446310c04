"""The lab file: keys, paths relative to the file, LABKIT_CONFIG, and its errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from labkit.config import SHIPPED_LAB_TOML, load_lab
from labkit.errors import LabkitError

#: The lab the tests read, as lab_toml writes it; its files are named relative to the lab file.
GOOD = {"design": {"step_file": "ROT445.M", "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4, "fit": "graphical"},
        "part_a": {"run_file": "A_VIRTUAL.M", "arm_mm": 445},
        "part_b": {"run_file": "B_VIRTUAL.M", "step_file": "ROT335.M", "arm_mm": 335}}


def changed(sections: dict, **changes: dict) -> dict:
    """``sections`` with the keys of each section in ``changes`` changed (a value None leaves the key out)."""
    return {**sections, **{name: {**sections[name], **keys} for name, keys in changes.items()}}


#: The lab giving the report's plant as A and B, without a step test.
REPORT_PLANT = changed(GOOD, design={"step_file": None, "fit": None, "A": 11667, "B": 0.143})


@pytest.fixture
def lab_dir(tmp_path: Path, lab_toml) -> Path:
    for name in ("ROT445.M", "ROT335.M", "A_VIRTUAL.M", "B_VIRTUAL.M"):
        (tmp_path / name).write_text("X = [ 1 ];\n")
    lab_toml(**GOOD)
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


def test_absolute_paths_are_kept(lab_dir: Path, lab_toml, tmp_path_factory) -> None:
    other = tmp_path_factory.mktemp("elsewhere")
    step = other / "MYSTEP.M"
    step.write_text("X = [ 1 ];\n")
    lab_toml(**changed(GOOD, design={"step_file": str(step)}))
    assert load_lab(lab_dir / "lab.toml").design.step_file == step.resolve()


def test_environment_variable_points_to_another_file(lab_dir: Path, lab_toml, monkeypatch) -> None:
    other = lab_toml(path=lab_dir / "other.toml", **changed(GOOD, design={"tau": 0.03}))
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


def test_fit_defaults_to_graphical(lab_dir: Path, lab_toml) -> None:
    lab_toml(**changed(GOOD, design={"fit": None}))
    assert load_lab(lab_dir / "lab.toml").design.fit == "graphical"


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"design": {"tau": None}}, r"\[design\] missing key 'tau'"),
        ({"part_a": {"arm_mm": None}}, r"\[part_a\] missing key 'arm_mm'"),
        ({"part_b": {"step_file": "ROT999.M"}}, r"\[part_b\] step_file = 'ROT999.M': no such file"),
        ({"design": {"fit": "eyeball"}}, r"fit = 'eyeball': expected one of graphical, lsq"),
        ({"design": {"tau": -0.041}}, r"\[design\] tau=-0.041: expected a positive number"),
        ({"design": {"tau": "fast"}}, r"\[design\] tau: expected a number"),
        ({"part_a": {"arm_mm": 0}}, r"\[part_a\] arm_mm=0: expected a positive number"),
    ],
)
def test_bad_lab_files_name_the_file_and_the_key(lab_dir: Path, lab_toml, change: dict, match: str) -> None:
    lab_toml(**changed(GOOD, **change))
    with pytest.raises(LabkitError, match=match) as info:
        load_lab(lab_dir / "lab.toml")
    assert "lab.toml" in str(info.value)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("gear_ratio = 38.4", "gear_ratio = 38.4\ncolour = 1", r"\[design\] unknown key 'colour'"),
        ("[part_b]", "[part_c]", r"unknown section \[part_c\]"),
        ("sample_time = 0.008", "sample_time = = 0.008", r"not a valid TOML file"),
    ],
)
def test_malformed_lab_files_name_the_file_and_the_mistake(lab_dir: Path, old: str, new: str, match: str) -> None:
    # Text on purpose: an unknown key or section, or a TOML mistake, is a file no writer writes (lab_text refuses them)
    path = lab_dir / "lab.toml"
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(LabkitError, match=match) as info:
        load_lab(path)
    assert "lab.toml" in str(info.value)


def test_missing_section_and_missing_file(lab_dir: Path, lab_toml) -> None:
    lab_toml(**{**GOOD, "part_b": None})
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


def test_a_run_before_its_session_may_leave_run_file_out(lab_dir: Path, lab_toml) -> None:
    lab_toml(**changed(GOOD, part_a={"run_file": None}, part_b={"run_file": None}))
    lab = load_lab(lab_dir / "lab.toml")
    for part in (lab.part_a, lab.part_b):
        assert part.run_file is None and not part.run_named and not part.run_exists
        with pytest.raises(LabkitError, match=rf"\[{part.section}\] names no run_file"):
            part.existing_run_file()


def test_step_tests_must_still_exist(lab_dir: Path) -> None:
    (lab_dir / "ROT445.M").unlink()
    with pytest.raises(LabkitError, match=r"\[design\] step_file = 'ROT445.M': no such file"):
        load_lab(lab_dir / "lab.toml")



def test_the_plant_may_be_given_as_A_and_B_without_a_step_test(lab_dir: Path, lab_toml) -> None:
    (lab_dir / "ROT445.M").unlink()
    lab_toml(**REPORT_PLANT)
    d = load_lab(lab_dir / "lab.toml").design
    assert (d.A_counts_per_s_per_V, d.B_s, d.step_file) == (11667.0, 0.143, None)
    assert (d.sample_time_s, d.tau_s, d.gear_ratio) == (0.008, 0.041, 38.4)


def test_with_A_and_B_a_step_test_may_still_be_named_and_must_exist(lab_dir: Path, lab_toml) -> None:
    lab_toml(**changed(REPORT_PLANT, design={"step_file": "ROT445.M"}))
    d = load_lab(lab_dir / "lab.toml").design
    assert d.step_file == (lab_dir / "ROT445.M").resolve() and d.A_counts_per_s_per_V == 11667.0
    (lab_dir / "ROT445.M").unlink()
    with pytest.raises(LabkitError, match=r"\[design\] step_file = 'ROT445.M': no such file"):
        load_lab(lab_dir / "lab.toml")


@pytest.mark.parametrize(
    ("change", "match"),
    [
        ({"B": None}, r"\[design\] A and B go together"),
        ({"A": None}, r"\[design\] A and B go together"),
        ({"fit": "lsq"}, r"\[design\] fit = 'lsq' cannot be used with A and B"),
        ({"A": None, "B": None}, r"\[design\] missing key 'step_file' \(or give the plant as A and B\)"),
        ({"A": -11667}, r"\[design\] A=-11667: expected a positive number"),
        ({"B": "0.143"}, r"\[design\] B: expected a number"),
    ],
)
def test_a_plant_given_half_or_twice_is_refused(lab_dir: Path, lab_toml, change: dict, match: str) -> None:
    lab_toml(**changed(REPORT_PLANT, design=change))
    with pytest.raises(LabkitError, match=match) as info:
        load_lab(lab_dir / "lab.toml")
    assert "lab.toml" in str(info.value)


@pytest.mark.parametrize(
    ("old", "new", "match"),
    [
        ("A = 11667", "A = true", r"\[design\] A: expected a number"),
        ("B = 0.143", "B = 0.143\nb = 1", r"\[design\] unknown key 'b'"),
    ],
)
def test_a_plant_typed_wrong_is_refused(lab_dir: Path, lab_toml, old: str, new: str, match: str) -> None:
    # Text on purpose: a bool or an unknown key is a file no writer writes (lab_text refuses them)
    path = lab_toml(**REPORT_PLANT)
    text = path.read_text(encoding="utf-8")
    assert old in text
    path.write_text(text.replace(old, new, 1), encoding="utf-8")
    with pytest.raises(LabkitError, match=match) as info:
        load_lab(path)
    assert "lab.toml" in str(info.value)


def test_results_are_frozen(lab_dir: Path) -> None:
    lab = load_lab(lab_dir / "lab.toml")
    for obj, field in ((lab, "path"), (lab.design, "tau_s"), (lab.part_a, "arm_mm")):
        with pytest.raises(AttributeError, match="cannot assign"):
            setattr(obj, field, None)
