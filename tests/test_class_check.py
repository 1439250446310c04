"""``labkit class-check``: a class folder made here from the shipped files and the virtual rig, checked row by row.

The test makes each student's runs itself, with a controller it chooses (the lab's own design,
a rival design, the design with 2K typed for K, with its coefficients typed with one decimal,
at another sample time), so each row is checked against what made it: its verdicts, the B
the rig ran, the slips, the copies; and the broken labs against the error the docs give.
"""

from __future__ import annotations

import csv
import dataclasses
import io
import os
import shutil
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from labkit import classcheck
from labkit.cli import main
from labkit.config import DEFAULT_LAB, lab_text
from labkit.errors import LabkitError
from labkit.design import design_chain
from labkit.io import read_run, write_run
from labkit.lab import Lab
from labkit.rig import course_profile, load_params, simulate_run, simulate_runs_batch
from labkit.units import typed_with

SHIPPED = DEFAULT_LAB.parent

def student_lab(folder: Path, *, controller_a=None, controller_b=None, seed: int = 1, T: float = 0.008,
                run_T: float | None = None, name: str = "", number: str = "", tau: float = 0.041,
                run_a_named: str | None = None) -> Path:
    """A student's folder: the shipped step tests, a lab.toml, and a run per Part made with the controller given.

    A Part whose controller is None has no run_file key (before the session); ``run_a_named`` is the name
    the lab file gives Part A's run instead of the run's own. Returns the lab file.
    """
    folder.mkdir(parents=True)
    for f in ("ROT445.M", "ROT335.M"):
        shutil.copy(SHIPPED / f, folder / f)
    params, sp = load_params(), course_profile()
    runs = {}
    for part, ctl, arm, k in (("A", controller_a, 445, 0), ("B", controller_b, 335, 1)):
        if ctl is None:
            runs[part] = None
            continue
        sim = simulate_run(params, arm, sp, ctl, T_s=run_T or T, seed=seed + k, warn=False)
        write_run(folder / f"{part}_RUN.M", sim.frame())
        runs[part] = f"{part}_RUN.M"
    # lab_text, not the lab_toml fixture: made_class, a session fixture, makes its class with this helper
    text = lab_text(student={"name": name or folder.name.title(), "student_number": number or str(seed)},
                    design={"step_file": "ROT445.M", "sample_time": T, "tau": tau, "gear_ratio": 38.4},
                    part_a={"run_file": run_a_named or runs["A"], "arm_mm": 445},
                    part_b={"run_file": runs["B"], "step_file": "ROT335.M", "arm_mm": 335})
    (folder / "lab.toml").write_text(text, encoding="utf-8")
    return folder / "lab.toml"


def design_of(T: float = 0.008, tau: float = 0.041) -> Lab:
    """The lab the test's lab files describe (the shipped step test, fitted as the book fits it)."""
    return Lab.load(DEFAULT_LAB, sample_time=T, tau=tau)


def rival(lab: Lab, B_factor: float):
    """The Ragazzini design of the same T and τ for a plant with B × ``B_factor``: another controller."""
    return design_chain(A=lab.A, B=lab.B * B_factor, T=lab.T_s, tau=lab.tau_s, gear_ratio=lab.gear_ratio).controller()


def near_copy(source: Path, target: Path) -> None:
    """``source``'s run re-saved with one output count changed on a few samples: within rounding, not byte-identical."""
    run = read_run(source)
    d = run.data.copy()
    d.loc[d.index[::500], "output_counts"] += 1
    d["error_counts"] = d["setpoint_counts"] - d["output_counts"]
    write_run(target, d)


@dataclasses.dataclass(frozen=True)
class Truth:
    """What the test made a student's lab with: the verdict each Part must get, the B it ran, the slips, the copies."""

    verdict: str
    part_a: str
    part_b: str
    ran_B_a: float | None = None
    ran_B_b: float | None = None
    slips_a: str = ""
    copies: tuple[str, ...] = ()
    error: str | None = None


@pytest.fixture(scope="session")
def made_class(tmp_path_factory):
    """The class folder, its truth, and the check of it (once per session, 2 jobs)."""
    root = tmp_path_factory.mktemp("class")
    lab = design_of()
    c, B = lab.controller, lab.B
    other = rival(lab, 1.1)
    truth = {}
    student_lab(root / "alice", controller_a=c, controller_b=c, seed=10, name="Alice", number="=1+1")
    truth["alice"] = Truth("made", "made", "made", B, B, copies=("frank", "gus"))
    student_lab(root / "bob", controller_a=other, controller_b=other, seed=20)
    truth["bob"] = Truth("not made", "not made", "not made", 1.1 * B, 1.1 * B)
    student_lab(root / "carol", controller_a=dataclasses.replace(c, two_K=2 * c.two_K), controller_b=c, seed=30)
    truth["carol"] = Truth("not made", "not made", "made", B, B, slips_a="2K typed for K")
    slow = design_of(tau=0.074).controller  # its c0 and c1 typed with 2 decimals move by about 2 %
    two = dataclasses.replace(slow, **{k: typed_with(getattr(slow, k), 2) for k in ("a1", "a2", "c0", "c1")})
    student_lab(root / "dave", controller_a=two, seed=40, tau=0.074)
    truth["dave"] = Truth("not made", "not made", "not recorded", slips_a="coefficients typed with 2 decimals")
    student_lab(root / "erin", seed=50)
    truth["erin"] = Truth("not recorded", "not recorded", "not recorded")
    student_lab(root / "fay", seed=55, run_a_named="A_FAY.M")
    truth["fay"] = Truth("file missing", "file missing", "not recorded")
    student_lab(root / "frank", controller_a=c, controller_b=c, seed=60)
    shutil.copy(root / "alice" / "A_RUN.M", root / "frank" / "A_RUN.M")  # byte for byte
    truth["frank"] = Truth("made", "made", "made", B, B, copies=("alice", "gus"))
    student_lab(root / "gus", controller_a=c, controller_b=c, seed=65)
    near_copy(root / "alice" / "A_RUN.M", root / "gus" / "A_RUN.M")
    truth["gus"] = Truth("made", "made", "made", B, B, copies=("alice", "frank"))
    student_lab(root / "hana", controller_a=c, controller_b=c, seed=70, run_a_named="../alice/A_RUN.M")
    truth["hana"] = Truth("error", "", "", error="a path outside the lab's folder")
    student_lab(root / "ivan", controller_a=c, controller_b=c, seed=80)
    (root / "ivan" / "A_RUN.M").unlink()
    (root / "ivan" / "A_RUN.M").symlink_to(root / "alice" / "A_RUN.M")
    truth["ivan"] = Truth("error", "", "", error="a symbolic link out of the lab's folder")
    lab_file = student_lab(root / "jack", controller_a=c, controller_b=c, seed=90)
    lab_file.write_text("[design\nsample_time = 0.008\n")  # malformed on purpose: not TOML
    truth["jack"] = Truth("error", "", "", error="lab.toml: not a valid TOML file")
    student_lab(root / "kim", controller_a=c, controller_b=c, seed=100)
    (root / "kim" / "B_RUN.M").write_text("RUN = [\n 0 0 0 0 0 0 0\n 8 0 0 0 0 0\n];\n")
    truth["kim"] = Truth("error", "", "", error="B_RUN.M: line 3: ragged rows")
    student_lab(root / "lena", controller_a=c, controller_b=c, seed=110, run_T=0.010)
    truth["lena"] = Truth("not made", "not made", "not made", slips_a="run at T = 10 ms")
    (root / "notes.txt").write_text("not a student")
    (root / ".hidden").mkdir()
    started = time.perf_counter()
    result = classcheck.check_class(root, jobs=2)
    return root, truth, result, time.perf_counter() - started


def rows_of(path: Path) -> dict[str, dict[str, str]]:
    with path.open(newline="", encoding="utf-8") as fh:
        return {r["student"]: r for r in csv.DictReader(fh)}


def test_one_row_per_student_folder_sorted_by_name(made_class) -> None:
    root, truth, result, _ = made_class
    text = (root / classcheck.CSV_NAME).read_text(encoding="utf-8")
    reader = list(csv.reader(io.StringIO(text)))
    assert tuple(reader[0]) == classcheck.COLUMNS
    assert [r[0] for r in reader[1:]] == sorted(truth)
    assert [r["student"] for r in result.rows] == sorted(truth)


def test_each_row_says_what_the_test_made(made_class) -> None:
    root, truth, _, _ = made_class
    rows = rows_of(root / classcheck.CSV_NAME)
    for student, t in truth.items():
        r = rows[student]
        assert r["verdict"] == t.verdict, student
        if t.error is not None:
            assert r["status"] == "error" and t.error in r["message"], (student, r["message"])
            assert "\n" not in r["message"] and str(root) not in r["message"]
            continue
        assert r["status"] == "ok" and r["message"] == "", (student, r["message"])
        assert (r["part_a_verdict"], r["part_b_verdict"]) == (t.part_a, t.part_b), student
        for part, ran_B in (("part_a", t.ran_B_a), ("part_b", t.ran_B_b)):
            if ran_B is None:
                continue
            got, se = float(r[f"{part}_ran_B"]), float(r[f"{part}_ran_B_stderr"])
            assert abs(got - ran_B) <= 3 * se + 0.015 * ran_B, (student, part, got, se, ran_B)
            assert float(r[f"{part}_rms_counts"]) >= 0
        assert t.slips_a in r["part_a_slips"], (student, r["part_a_slips"])


def test_the_design_and_the_five_numbers_are_the_books(made_class) -> None:
    root, _, _, _ = made_class
    lab, r = design_of(), rows_of(root / classcheck.CSV_NAME)["alice"]
    ri = lab.rig_inputs
    assert float(r["B"]) == pytest.approx(lab.B, rel=1e-5) and float(r["T"]) == lab.T_s
    for n in ("a1", "a2", "c0", "c1"):
        assert r[n] == f"{typed_with(getattr(ri, n), 5):.5f}"
    assert r["K"] == f"{typed_with(ri.K, 2):.2f}"
    assert r["name"] == "Alice"


def test_a_run_made_with_2K_differs_in_K_and_the_rival_in_B(made_class) -> None:
    root, _, _, _ = made_class
    rows = rows_of(root / classcheck.CSV_NAME)
    K = design_of().outer.K_break
    assert rows["carol"]["part_a_differs"] == "K"
    assert float(rows["carol"]["part_a_ran_K"]) == pytest.approx(2 * K, rel=0.02)
    assert "B" in rows["bob"]["part_a_differs"].split()
    assert rows["alice"]["part_a_differs"] == "" and rows["alice"]["same_controller"] == "yes"
    assert "T" in rows["lena"]["part_a_differs"].split()


def test_copies_are_flagged_in_both_rows_and_honest_runs_are_not(made_class) -> None:
    root, truth, _, _ = made_class
    rows = rows_of(root / classcheck.CSV_NAME)
    for student, t in truth.items():
        flags = rows[student]["flags"]
        if t.copies:
            assert flags == f"part_a: same run as {', '.join(t.copies)}", (student, flags)
        else:
            assert flags == "", (student, flags)


def test_two_honest_runs_of_one_design_do_not_replay_each_other(tmp_path) -> None:
    # the virtual rig's run-to-run noise is the encoders' sub-count phase: ten runs of one design, phases 0.1 count apart
    lab, sp = design_of(), course_profile()
    phases = np.array([[i / 10 for i in range(10)], [(3 * i % 10) / 10 + 0.05 for i in range(10)]])
    b = simulate_runs_batch(load_params(), 445, sp, [lab.controller] * 10, encoder_offsets=phases, warn=False)
    traces = {}
    for k in range(10):
        frame = {"time_s": b.time_s, "setpoint_counts": sp, "motor_counts": b.motor_counts[:, k],
                 "output_counts": b.output_counts[:, k], "error_counts": sp - b.output_counts[:, k],
                 "motor_speed_counts_per_s": b.motor_speed_counts_per_s[:, k], "pwm": b.pwm[:, k]}
        write_run(tmp_path / f"A_{k}.M", pd.DataFrame(frame))
        traces[(f"s{k}", "part_a")] = classcheck.run_trace(tmp_path / f"A_{k}.M")
    assert classcheck.same_runs(traces) == {}
    near_copy(tmp_path / "A_1.M", tmp_path / "copy.M")
    copy = classcheck.run_trace(tmp_path / "copy.M")
    assert copy.digest != traces[("s1", "part_a")].digest
    assert classcheck.replay_each_other(traces[("s1", "part_a")], copy)
    found = classcheck.same_runs({**traces, ("z", "part_b"): copy})
    assert found == {("s1", "part_a"): (("z", "part_b"),), ("z", "part_b"): (("s1", "part_a"),)}


def test_the_summary_counts_the_rows(made_class) -> None:
    _, truth, result, _ = made_class
    verdicts = [t.verdict for t in truth.values()]
    expected = (f"{len(truth)} labs: {verdicts.count('made')} made, {verdicts.count('not made')} not made,"
                f" {verdicts.count('not recorded')} not recorded, {verdicts.count('file missing')} file missing,"
                f" {verdicts.count('error')} errors; 3 with copied runs")
    assert result.summary == expected
    page = (Path(result.html_path)).read_text(encoding="utf-8")
    assert expected in page


def test_the_page_is_self_contained_and_escapes_what_students_typed(made_class, tmp_path) -> None:
    root, truth, result, _ = made_class
    page = result.html_path.read_text(encoding="utf-8")
    assert "<script" not in page and "http" not in page.replace('lang="en"', "")
    assert page.count("<tr class=") == len(truth)
    assert page.count('class="v-error"') == sum(t.verdict == "error" for t in truth.values())
    assert page.count('class="v-not-made"') == sum(t.verdict == "not made" for t in truth.values())
    rows = [{**r, "name": "<b>x</b>"} for r in result.rows]
    assert "<b>x</b>" not in classcheck.html_text(rows, result.summary, "t")


@pytest.mark.book
def test_the_page_shows_every_row_and_the_summary_offline_in_chromium(made_class) -> None:
    from browser import chromium

    _, truth, result, _ = made_class
    with chromium() as browser:
        context = browser.new_context(offline=True)
        page = context.new_page()
        asked = []
        page.on("request", lambda r: asked.append(r.url))
        page.goto(result.html_path.as_uri())
        assert page.locator("tbody tr").count() == len(truth)
        assert page.locator("tbody tr.v-error").count() == sum(t.verdict == "error" for t in truth.values())
        assert result.summary in page.inner_text("p.summary")
        context.close()
    assert asked == [result.html_path.as_uri()]


def test_a_formula_typed_by_a_student_is_not_one_in_the_csv(made_class) -> None:
    root, _, _, _ = made_class
    text = (root / classcheck.CSV_NAME).read_text(encoding="utf-8")
    assert ",'=1+1," in text
    assert rows_of(root / classcheck.CSV_NAME)["alice"]["student_number"] == "'=1+1"
    assert classcheck._read_rows(root / classcheck.CSV_NAME)[0]["student_number"] == "=1+1"


def test_only_rewrites_one_row_and_the_outputs_are_the_same_bytes(made_class, tmp_path) -> None:
    root, truth, result, _ = made_class
    out = tmp_path / "out"
    out.mkdir()
    for f in (classcheck.CSV_NAME, classcheck.HTML_NAME):
        shutil.copy(root / f, out / f)
    again = classcheck.check_class(root, out_dir=out, only="alice", jobs=1)
    for f in (classcheck.CSV_NAME, classcheck.HTML_NAME):
        assert (out / f).read_bytes() == (root / f).read_bytes(), f
    assert again.summary == result.summary
    # the copy is withdrawn: frank's own run replaces alice's; the rows of alice, frank and gus change
    fixed = tmp_path / "class"
    shutil.copytree(root, fixed, symlinks=True)
    lab = design_of()
    student_lab(tmp_path / "frank_new", controller_a=lab.controller, controller_b=lab.controller, seed=61)
    shutil.copy(tmp_path / "frank_new" / "A_RUN.M", fixed / "frank" / "A_RUN.M")
    before = rows_of(fixed / classcheck.CSV_NAME)
    classcheck.check_class(fixed, only="frank", jobs=1)
    after = rows_of(fixed / classcheck.CSV_NAME)
    assert after["frank"]["flags"] == "" and after["alice"]["flags"] == "part_a: same run as gus"
    assert after["frank"]["part_a_ran_B"] != before["frank"]["part_a_ran_B"]
    for student in set(truth) - {"alice", "frank", "gus"}:
        assert after[student] == before[student], student


def test_only_needs_a_student_and_earlier_outputs(made_class, tmp_path, capsys) -> None:
    root, _, _, _ = made_class
    assert main(["class-check", str(root), "--only", "nobody"]) == 2
    assert "no such student folder" in capsys.readouterr().err
    assert main(["class-check", str(root), "--only", "alice", "--out", str(tmp_path / "empty")]) == 2
    assert "check the whole class first" in capsys.readouterr().err


def test_the_instructors_mistakes_exit_2_with_one_line(tmp_path, capsys) -> None:
    for argv, words in (([str(tmp_path / "none")], "no such folder"), ([str(tmp_path), "--jobs", "0"], "--jobs"),
                        ([str(tmp_path), "--timeout", "-1"], "--timeout"), ([], "DIR")):
        assert main(["class-check", *argv]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and words in err[0], err


class Terminal(io.StringIO):
    """stderr as a terminal: what is written to it is kept."""

    def isatty(self) -> bool:
        return True


def test_a_progress_bar_on_a_terminal_and_nothing_but_the_summary_on_a_pipe(tmp_path, monkeypatch, capsys) -> None:
    student_lab(tmp_path / "one", seed=3)
    summary = "1 lab: 0 made, 0 not made, 1 not recorded, 0 file missing, 0 errors; 0 with copied runs\n"
    assert main(["class-check", str(tmp_path)]) == 0
    assert capsys.readouterr() == (summary, "")
    terminal = Terminal()
    monkeypatch.setattr("sys.stderr", terminal)
    assert main(["class-check", str(tmp_path)]) == 0
    assert capsys.readouterr().out == summary
    assert "1/1" in terminal.getvalue() and "lab" in terminal.getvalue()


def slow_check(original, slow: str, crash: str):
    def check(lab_file: Path):
        if lab_file.parent.name == slow:
            time.sleep(3600)  # a test hook: this lab never ends
        if lab_file.parent.name == crash:
            os._exit(3)  # and this one ends its process
        return original(lab_file)
    return check


def test_a_slow_lab_is_a_timeout_row_a_crash_an_error_row_and_the_batch_goes_on(tmp_path, lab_toml, monkeypatch,
                                                                                  capsys) -> None:
    lab = design_of()
    student_lab(tmp_path / "a_slow", controller_a=lab.controller, controller_b=lab.controller, seed=1)
    student_lab(tmp_path / "b_quick", seed=2)
    lab_toml(path=tmp_path / "c_broken" / "lab.toml", design={})  # broken: a [design] without a key
    student_lab(tmp_path / "d_crash", seed=4)
    monkeypatch.setattr(classcheck, "check_lab", slow_check(classcheck.check_lab, "a_slow", "d_crash"))
    started = time.perf_counter()
    assert main(["class-check", str(tmp_path), "--jobs", "1", "--timeout", "4"]) == 0
    assert time.perf_counter() - started < 60
    out = capsys.readouterr().out
    assert out == "4 labs: 0 made, 0 not made, 1 not recorded, 0 file missing, 3 errors; 0 with copied runs\n"
    rows = rows_of(tmp_path / classcheck.CSV_NAME)
    assert (rows["a_slow"]["status"], rows["a_slow"]["message"]) == ("error", "timeout")
    assert rows["b_quick"]["status"] == "ok" and rows["b_quick"]["verdict"] == "not recorded"
    assert rows["c_broken"]["message"] == "lab.toml: [design] missing key 'gear_ratio'"
    assert rows["d_crash"]["message"] == "the check stopped (its process ended with status 3)"


def test_identical_labs_are_computed_once_and_the_outputs_repeat(tmp_path, monkeypatch) -> None:
    student_lab(tmp_path / "one", seed=5, name="Same")
    shutil.copytree(tmp_path / "one", tmp_path / "two")
    shutil.copytree(tmp_path / "one", tmp_path / "three")
    # text on purpose: the same lab in other bytes (one more blank line) is another hand-in
    (tmp_path / "three" / "lab.toml").write_text((tmp_path / "three" / "lab.toml").read_text() + "\n")
    computed, original = tmp_path / "computed.txt", classcheck.check_lab

    def counted(lab_file: Path):  # the workers are forked: they tell the test through a file
        with computed.open("a") as fh:
            fh.write(f"{lab_file.parent.name}\n")
        return original(lab_file)

    monkeypatch.setattr(classcheck, "check_lab", counted)
    first = classcheck.check_class(tmp_path, jobs=2, out_dir=tmp_path / "marks")
    assert sorted(computed.read_text().split()) == ["one", "three"]
    assert [r["student"] for r in first.rows] == ["one", "three", "two"]  # the output folder is no student
    keys = {h.student: h.key for h in classcheck.find_hand_ins(tmp_path)}
    assert keys["one"] == keys["two"] != keys["three"]
    csv_bytes, html_bytes = first.csv_path.read_bytes(), first.html_path.read_bytes()
    again = classcheck.check_class(tmp_path, jobs=1, out_dir=tmp_path / "marks")
    assert again.csv_path.read_bytes() == csv_bytes and again.html_path.read_bytes() == html_bytes
    assert [r["verdict"] for r in again.rows] == ["not recorded"] * 3


def test_nothing_outside_a_lab_folder_is_read(tmp_path, lab_toml) -> None:
    folder = tmp_path / "x"
    for raw, words in (("/etc/hostname", "an absolute path"), ("../x/../../y.M", "a path outside"),
                       ("sub/../../y.M", "a path outside")):
        lab_toml(path=folder / "lab.toml", part_a={"run_file": raw})
        with pytest.raises(LabkitError, match=words):
            classcheck.named_files(folder / "lab.toml")
    lab_toml(path=folder / "lab.toml", design={"step_file": "sub/../ROT.M"})
    assert classcheck.named_files(folder / "lab.toml") == (("[design] step_file", (folder / "ROT.M").resolve()),)
