"""The lab checklist (labkit.checklist, chapter 11): this lab's numbers as typed, what to record, what is done."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

from labkit import Lab, display
from labkit.checklist import RUN_NAME, STEP_TEST_NAME, checklist
from labkit.config import DEFAULT_LAB, lab_text
from labkit.errors import LabkitError
from labkit.units import RIG_GAIN_FACTOR
from labkit.verdict import TOLERANCE

DATA = DEFAULT_LAB.parent
ROOT = Path(__file__).resolve().parents[1]
NOTEBOOK = ROOT / "book" / "11_checklist.ipynb"

#: Another student's lab before the session: the design on the 335 mm arm at 5 ms and 30 ms, by least
#: squares, Part A on the 445 mm arm with no step test of its own, Part B on the 225 mm arm; no run recorded
#: (Part A's named where it will be saved, Part B's not named yet).
BEFORE = {"design": {"step_file": DATA / "ROT335.M", "sample_time": 0.005, "tau": 0.030, "gear_ratio": 38.4, "fit": "lsq"},
          "part_a": {"run_file": "A_SMITH.M", "arm_mm": 445},
          "part_b": {"step_file": DATA / "ROT225.M", "arm_mm": 225}}


@pytest.fixture(scope="module")
def shipped(configured_lab):
    return checklist(configured_lab)


@pytest.fixture(scope="module")
def before(tmp_path_factory):
    folder = tmp_path_factory.mktemp("before")
    path = folder / "lab.toml"
    path.write_text(lab_text(**BEFORE), encoding="utf-8")  # lab_text: the lab_toml fixture is the test's, not the module's
    return Lab.load(path)


def test_the_five_numbers_are_the_designs_with_the_decimals_they_are_typed_with(shipped):
    lab = Lab.load()
    ri = lab.rig_inputs
    assert [t.name for t in shipped.typed] == ["a1", "a2", "c0", "c1", "K"]
    for t in shipped.typed:
        assert t.value == getattr(ri, t.name)
        assert t.decimals == (2 if t.name == "K" else 5)
        assert abs(t.typed - t.value) <= 0.5 * 10.0 ** -t.decimals * (1 + 1e-12)
    # K, not 2K: the rig forms 2K from the K typed (rig-facts: 2K = 2 × 111.39 for the report)
    assert shipped.two_K_typed == RIG_GAIN_FACTOR * shipped["K"].typed == pytest.approx(222.80)
    # typing moves no number by as much as a tenth of the verdict's tolerance
    assert 0.0 < shipped.largest_rounding_change < TOLERANCE / 10
    assert shipped.verdict_tolerance == TOLERANCE


def test_the_numbers_are_written_as_they_are_typed(shipped):
    shown = display.typed_numbers(shipped)
    for x in shipped.typed:
        written = getattr(shown, x.name).bare.replace("\u2212", "-")  # one minus sign, whichever the book writes
        assert written == f"{x.typed:.{x.decimals}f}", x.name
    assert str(shown.K).endswith(" 1/s") and str(shown.c0) == shown.c0.bare


def test_the_shipped_profile_is_the_courses_input_txt(shipped):
    p = shipped.profile
    # rig-facts: INPUT.TXT is 3072, 1024, 2048, 2560, 0 counts, changing every 400 samples, 2000 samples
    assert p.shipped and p.path.name == "INPUT.TXT" and p.n_samples == 2000
    assert p.levels_counts == (3072.0, 1024.0, 2048.0, 2560.0, 0.0)
    assert p.duration_s == pytest.approx(2000 * 0.008)


def test_a_recorded_labs_runs_carry_the_labs_verdicts(shipped):
    lab = Lab.load()
    assert [r.part for r in shipped.runs] == ["A", "B"] and shipped.recorded == 2 and shipped.to_record == ()
    for r, part in zip(shipped.runs, (lab.part_a, lab.part_b)):
        assert (r.key, r.path, r.arm_mm) == (f"[{part.config.section}] run_file", part.config.run_file, part.arm_mm)
        assert r.made_with_design == part.made_with_design and r.run_ok == part.run_check.ok
        assert r.course_name  # A_VIRTUAL.M, B_VIRTUAL.M: the course's A_<name>.M, B_<name>.M
        assert r.state == part.state == "made" and display.record_state(r) == "made"
    # the shipped runs were made with the shipped lab's own design (data/README.md): both are done
    assert shipped.done == shipped.runs and shipped.missing == ()
    uses = [(s.use, s.course_file, s.exists) for s in shipped.step_tests]
    assert uses == [("design", "ROT445.M", True), ("part_b", "ROT335.M", True)] and shipped.step_tests_to_record == ()


def test_a_lab_before_its_session_lists_its_runs_and_step_test_to_record(before):
    c = checklist(before)
    ri = before.rig_inputs
    shipped_c0 = Lab.load().rig_inputs.c0
    assert c["c0"].value == ri.c0 != shipped_c0 and c.T_s == 0.005  # that lab's numbers, not the shipped ones
    assert c.recorded == 0 and [r.part for r in c.to_record] == ["A", "B"] and c.done == ()
    a, b = c.runs
    assert a.path == before.config.path.parent / "A_SMITH.M" and b.path is None
    assert (a.state, b.state) == ("file missing", "not recorded") and c.missing == (a,)
    assert (a.arm_mm, b.arm_mm) == (445.0, 225.0) and a.made_with_design is None and a.run_ok is None
    # Part A's arm is not the design's and the lab names no step test of it: the course's ROT445.M, to record
    assert [(s.use, s.key, s.course_file, s.named) for s in c.step_tests_to_record] == [
        ("part_a", "[part_a] step_file", "ROT445.M", False)]
    rows = display.record_table(c, before.project_folder).rows
    assert [r[-1] for r in rows] == ["recorded", "to record", "recorded", "not found", "to record"]
    assert rows[1][0] == "ROT445.M" and rows[3][1] == "`[part_a] run_file`"
    assert c.profile.duration_s == pytest.approx(2000 * 0.005)


def test_a_run_at_another_sample_time_is_a_mismatch(tmp_path):
    lab = Lab.load(DEFAULT_LAB).with_values(sample_time=0.005)
    c = checklist(lab)
    assert all(r.recorded and r.run_ok is False and not r.done for r in c.runs)
    assert [display.record_state(r) for r in c.runs] == ["mismatch", "mismatch"]


def test_the_courses_names():
    assert RUN_NAME.match("A_MORRIS.M") and RUN_NAME.match("B_MORRIS.M") and not RUN_NAME.match("MORRIS.M")
    assert STEP_TEST_NAME.match("ROT445.M").group(1) == "445" and not STEP_TEST_NAME.match("A_MORRIS.M")


def test_a_lab_of_values_alone_has_no_checklist():
    with pytest.raises(LabkitError, match="no Part A"):
        checklist(Lab.from_values(A=11667, B=0.143, sample_time=0.008, tau=0.041, gear_ratio=38.4))


# ---------------------------------------------------------------- the page, executed for another lab
_EVAL = re.compile(r"\{eval\}`([^`]+)`")


@pytest.mark.book
def test_the_checklist_page_is_regenerated_for_another_lab(before, tmp_path):
    """Chapter 11 run for a lab before its session: its sentences carry that lab's numbers and files."""
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    markdown = "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")
    names = sorted(set(_EVAL.findall(markdown)))
    code = "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "code")
    script = tmp_path / "page.py"
    script.write_text("import json\n" + "\n".join(line for line in code.splitlines() if not line.startswith("display."))
                      + f"\nprint(json.dumps({{n: str(eval(n)) for n in {names!r}}}))\n", encoding="utf-8")
    out = subprocess.run([sys.executable, str(script)], cwd=ROOT / "book", capture_output=True, text=True, timeout=300,
                         env=dict(os.environ, LABKIT_CONFIG=str(before.config.path)))
    assert out.returncode == 0, out.stderr[-2000:]
    shown = json.loads(out.stdout.strip().splitlines()[-1])
    text = _EVAL.sub(lambda m: shown[m.group(1)], markdown)
    v = display.values(before)
    for name in ("A", "B", "T", "tau", "zp", "K"):
        assert str(getattr(v, name)) in text, name
    assert shown["n_recorded"] == "0" and shown["n_made"] == "0" and shown["n_runs"] == "2"
    assert shown["arm_a"] == "445 mm" and shown["arm_b"] == "225 mm"
    assert shown["file_a"].endswith("A_SMITH.M") and shown["file_b"] == "B_<name>.M"  # Part B's not named yet
    assert (shown["state_a"], shown["state_b"]) == ("not found", "to record")
    assert shown["duration"] == "10 s" and shown["two_K"] == f"{2 * float(v.K.bare):.2f} 1/s"
