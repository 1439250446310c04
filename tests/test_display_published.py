"""labkit.display.published and labkit.display.files: the audit's tables, a lab against the report, the lab's files.

What each table shows is tested against the facts it stands for (labkit.published, labkit.lab),
not against sentences: the chapters' sentences are their Markdown.
"""

from __future__ import annotations

import re
import shlex
from importlib import resources
from pathlib import Path

import pytest

from labkit import Lab, display, published
from labkit.display.files import LINE_CHARACTERS
from labkit.display.published import audit_label, CAUSE_WORDS, printed_format
from labkit.errors import LabkitError
from labkit.lab import changed_in_code, file_origins, lab_files, project_folder
from labkit.verdict import TOLERANCE

SHIPPED = Path(str(resources.files("labkit.shipped")))
NEGATIVE_ZERO = re.compile(r"(?<![\d.])-0(?:\.0+)?(?![\d.])")
STUDENT = {"step_file": SHIPPED / "ROT335.M", "sample_time": 0.005, "tau": 0.030, "gear_ratio": 38.4, "fit": "lsq"}
REPORTS = {"sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4}
GIVEN = {"A": 11667, "B": 0.143, **REPORTS}


def _sections(design: dict, part_a_arm: int = 445, run_a: Path = SHIPPED / "A_VIRTUAL.M", arm_b: int = 335) -> dict:
    """A lab's sections: ``design``, Part A's run on ``part_a_arm``, the shipped Part B on ``arm_b``."""
    return {"design": design, "part_a": {"run_file": run_a, "arm_mm": part_a_arm},
            "part_b": {"run_file": SHIPPED / "B_VIRTUAL.M", "step_file": SHIPPED / f"ROT{arm_b}.M", "arm_mm": arm_b}}


# ---------------------------------------------------------------- the lab's files (chapter 0) and the rig's scales
def test_the_project_folder_is_the_nearest_with_a_toc_and_paths_are_shown_from_it(tmp_path, monkeypatch):
    project = (tmp_path / "project").resolve()
    (project / "book").mkdir(parents=True)
    (project / "_toc.yml").write_text("root: x\n", encoding="utf-8")
    monkeypatch.chdir(project / "book")  # a chapter runs in book/
    assert project_folder() == project == Lab.load().project_folder
    assert project_folder(project) == project
    assert display.path(project / "data" / "lab.toml", project) == "data/lab.toml"
    elsewhere = tmp_path.resolve() / "elsewhere.toml"
    assert display.path(elsewhere, project) == str(elsewhere)
    monkeypatch.chdir(tmp_path)  # no project folder above: absolute
    assert project_folder() is None is Lab.load().project_folder
    assert display.path(project / "data" / "lab.toml", None) == str(project / "data" / "lab.toml")


def test_the_display_names_a_path_without_looking_at_the_disk(tmp_path, monkeypatch):
    """No file, no working folder: the same text wherever it is asked for."""
    root = Path("/nowhere/project")
    shown = display.path(root / "data" / "lab.toml", root)
    monkeypatch.chdir(tmp_path)
    assert shown == display.path(root / "data" / "lab.toml", root) == "data/lab.toml"


def test_the_rigs_scales_come_from_labkit_units():
    s = display.scales()
    assert (str(s.counts_per_rev), str(s.pwm_full), str(s.volts_full), str(s.pwm_limit)) == (
        "8192 counts/rev", "128 PWM units", "24 V", "126 PWM units")
    assert (str(s.step_pwm), str(s.step_volts), str(s.report_volts), str(s.rig_factor)) == (
        "127 PWM units", "23.81 V", "24 V", "2")
    assert str(s.drive_gap) == "0.79 %"  # 24/23.8125 = 1.00787


def test_the_files_table_has_a_row_per_file_the_lab_names():
    lab = Lab.load()
    t = display.files_table(lab_files(lab), lab.project_folder)
    assert [r[0] for r in t.rows] == [f.role for f in lab_files(lab)] == [
        "design step test", "Part A run", "Part B run", "Part B step test"]
    assert t.rows[0][1:] == ("data/ROT445.M", "step test", "720", "2", "yes")  # Δt = 2 ms, 720 rows (rig-facts)
    assert t.rows[1][3:5] == ("2000", "8")  # a run: 2000 rows at T = 8 ms
    o = file_origins(lab)
    assert o.virtual == tuple(r[0] for r in t.rows) and o.other == () and o.missing == () and o.named == 4


def test_file_origins_tell_the_virtual_the_other_and_the_missing_files(tmp_path, lab_toml):
    # an edited copy of a shipped step test is no longer the virtual rig's file
    (tmp_path / "ROT445.M").write_text((SHIPPED / "ROT445.M").read_text(encoding="utf-8").replace("18", "19", 1),
                                       encoding="utf-8")
    lab = Lab.load(lab_toml(**_sections({"step_file": tmp_path / "ROT445.M", **REPORTS}, run_a=tmp_path / "A_NOT_YET.M")))
    o = file_origins(lab)
    assert o == type(o)(virtual=("Part B run", "Part B step test"), other=("design step test",),
                        missing=("Part A run",))
    row = next(r for r in display.files_table(lab_files(lab), lab.project_folder).rows if r[0] == "Part A run")
    assert row[2:] == ("to record", "–", "–", "–")


# ---------------------------------------------------------------- the audit's tables (chapter 8)
def test_printed_numbers_are_written_with_their_printed_digits():
    for p in published.PRINTED.values():
        text = display.Number(value=p.value, format=printed_format(p)).bare
        if abs(p.value) >= 1e-3:
            assert text == p.text.replace("-", "\u2212"), p.key   # the report's hyphen is the book's minus sign
        else:  # 0.00003728 is written 3.728 × 10⁻⁵: the same significant figures
            digits = text.split(" × ")[0].replace(".", "")
            assert digits == p.text.replace("0.", "").lstrip("0"), p.key
    assert str(display.Number(value=3.72747e-5, format=printed_format(published.PRINTED["k"]))) == "3.727 × 10⁻⁵"


def test_the_audit_table_says_which_printed_numbers_the_chain_gives():
    audit = published.audit()
    t = display.audit_table(audit)
    assert [r[4] for r in t.rows[:2]] == ["input", "input"]
    assert [r[4] == "yes" for r in t.rows[2:]] == [f.agrees for f in audit.findings]
    for r, f in zip(t.rows[2:], audit.findings):
        assert (r[2] == r[3]) == f.agrees, f.key  # written to the printed digits, agreeing reads the same
        if not f.agrees:
            assert r[4] == f"no: {CAUSE_WORDS[f.cause]}"
    cells = " ".join(" ".join(r) for r in t.rows)
    assert not re.search(r"0\.0000\d", cells), "a small number written out in decimals"
    assert not NEGATIVE_ZERO.search(cells)


def test_the_routes_table_gives_back_the_printed_digits():
    audit = published.audit()
    t = display.routes_table(audit)
    assert [r[0] for r in t.rows] == [audit_label(f.key) for f in audit.with_route()]
    assert len(t.rows) == 5 and len(audit.differing) - len(audit.with_route()) == 3  # Kv, K, zp of eq. 18: none
    for row, f in zip(t.rows, audit.with_route()):
        assert row[1] == row[3]  # printed == the route written to the printed digits
        assert row[4] == CAUSE_WORDS[f.cause]


def test_the_audits_facts_are_what_the_text_quotes():
    audit, s = published.audit(), published.slips()
    assert audit.largest_relative_difference == max(abs(f.relative_difference) for f in audit.differing)
    low, high = s.c0_for_B_range
    assert s.c0_half_spread == pytest.approx((high - low) / 2 / audit.design.inner.c0, rel=1e-12)
    assert s.c0_half_spread > 100 * s.K_half_spread  # the reading of B moves c0, hardly K
    p, q = s.printed_K_poles
    assert s.printed_K_poles_real and s.printed_K_pole_gap == pytest.approx(abs(p.real - q.real), rel=1e-12)
    assert s.A_volts_change == pytest.approx(128 / 127 - 1, rel=1e-12)
    assert s.c0_volts_change == pytest.approx(127 / 128 - 1, rel=1e-12)
    # typing 2K for K: the "ζ ≈ 0.69, about 5 % overshoot"
    assert s.double_K_damping == pytest.approx(0.69, abs=0.005) and s.double_K_overshoot == pytest.approx(0.05, abs=0.003)


def test_audit_values_are_magnitudes_where_the_text_says_how_far():
    r = display.audit_values(published.audit(), published.slips(), published.PRINTED, TOLERANCE)
    for name in ("K_change", "Kv_change", "c0_spread", "K_spread", "coefficient_change", "largest_difference"):
        assert not getattr(r, name).bare.startswith(("-", "+", "\u2212")), name
    assert (r.n_agree.value + r.n_differ.value, r.n_design.bare, r.n_routes.bare) == (r.n_design.value, "17", "5")
    assert str(r.k) == "3.728 × 10⁻⁵ s" and str(r.K_break) == "111.40 1/s" and str(r.zp_eq18) == "0.822273"
    assert r.A_low.bare < str(int(280000 / 24 * 100) / 100) < r.A_high.bare
    for value in vars(r).values():
        assert not NEGATIVE_ZERO.search(value.bare)


# ---------------------------------------------------------------- a lab beside the report (chapter 8)
def test_a_labs_inputs_beside_the_reports(lab_toml):
    student = published.compare_lab(Lab.load(lab_toml(**_sections(STUDENT, 335))))
    t = display.inputs_table(student)
    assert [r[0] for r in t.rows] == ["arm (mm)", "$T$ (ms)", "$\\tau$ (ms)", "$N$"]
    assert [r[1:] for r in t.rows] == [("335", "445", "no"), ("5", "8", "no"), ("30", "41", "no"), ("38.4", "38.4", "yes")]
    assert (student.same, student.n_same, [d.key for d in student.differences]) == (False, 1, ["arm", "T", "tau"])
    assert display.lab_audit_table(published.audit(), student) is None  # not the report's design: nothing to compare
    unknown = published.compare_lab(published.report_lab())  # no arm can be told
    assert display.inputs_table(unknown).rows[0][1:] == ("–", "445", "no")


@pytest.mark.parametrize(("design", "case"), [(None, "virtual"), (GIVEN, "reports"),
                                              ({**GIVEN, "A": 12000}, "given")])
def test_what_a_labs_numbers_beside_the_printed_ones_can_show(lab_toml, design, case):
    lab = Lab.load() if design is None else Lab.load(lab_toml(**_sections(design)))
    here = published.compare_lab(lab)
    assert here.same and here.n_same == 4 and here.case == case
    audit = published.audit()
    t = display.lab_audit_table(audit, here)
    keys = ["A", "B", *(f.key for f in audit.findings if f.key not in ("zp_eq18", "z1_eq19"))]
    assert [r[0].replace("\u2212", "-") for r in t.rows] == [audit_label(k) for k in keys]  # tables write −
    for row, key in zip(t.rows, keys):
        p = published.PRINTED[key]
        # a number that gives the printed digits is "0" (under the printed resolution), never "1.6 × 10⁻⁵ %"
        assert (row[3] == "0") == p.agrees(here.numbers[key]), key
        assert "×" not in row[3], key
    if case == "reports":  # the report's own A and B: the chain again, so only the audit's differences remain
        assert {k for row, k in zip(t.rows, keys) if row[3] != "0"} == {f.key for f in audit.differing} - {"zp_eq18"}


# ---------------------------------------------------------------- the lab file and its commands (chapter 9)
def test_lab_file_shows_the_file_and_changed_values_name_what_code_changed():
    lab = Lab.load()
    shown = display.lab_file(lab.config.text)._repr_markdown_()
    assert shown == "```toml\n" + lab.config.path.read_text(encoding="utf-8").rstrip("\n") + "\n```"
    assert display.changed_values(changed_in_code(lab)) == ""
    assert display.changed_values(changed_in_code(Lab.load(tau=0.03, fit="lsq"))) == "tau = 30 ms; fit = lsq"
    with pytest.raises(LabkitError, match="no lab file"):
        display.lab_file(published.report_lab().config.text)


def _commands(lab):
    """The commands a lab's chapter 9 shows."""
    return display.commands(lab.config, changed_in_code(lab), lab.plant_given, lab.project_folder)


def _command_lines(block) -> list[str]:
    text = block._repr_markdown_()
    return text.split("\n", 1)[1].rsplit("\n", 1)[0].splitlines()


@pytest.mark.parametrize("changes", [{}, {"tau": 0.03}, {"A": 11667.0, "B": 0.143}])
def test_the_commands_shown_run_and_carry_the_changes(changes, capsys):
    from labkit.cli import main

    lab = Lab.load(**changes)
    lines = " ".join(_command_lines(_commands(lab))).replace(" \\    ", " ").replace("\\ ", "")
    commands = [c for c in re.split(r"(?=labkit )", lines) if c.strip()]
    assert [shlex.split(c)[1] for c in commands] == ["design", "verify-run", "verify-run"]
    assert main(shlex.split(commands[0])[1:]) == 0
    assert f"K = {display.values(lab).K.bare}" in capsys.readouterr().out
    assert main(shlex.split(commands[1])[1:]) == 0
    assert "made with this design" in capsys.readouterr().out
    with pytest.raises(LabkitError, match="no lab file"):
        _commands(published.report_lab())


def test_long_commands_are_continued_an_option_a_line(tmp_path, lab_toml):
    deep = tmp_path / ("a_rather_long_folder_name_for_a_students_lab" * 2)
    lab = Lab.load(lab_toml(path=deep / "lab.toml", **_sections({"step_file": SHIPPED / "ROT445.M", **REPORTS})))
    lines = _command_lines(_commands(lab.with_values(tau=0.03)))
    assert len(lines) > 3  # continued
    for line in lines:
        # each line short, or one piece (the command and its file, or one option and its value)
        assert len(line) <= LINE_CHARACTERS or len(shlex.split(line.rstrip(" \\"))) <= 3, line
    assert sum(line.startswith("labkit ") for line in lines) == 3 and lines[-1].startswith("    --")


# ---------------------------------------------------------------- the report's Part B plant (chapter 7's note)
def test_the_report_plant_note_only_on_the_reports_arm(lab_toml):
    shipped_b = Lab.load().part_b
    c = published.part_b_plant()
    note = display.report_plant_note(shipped_b, published.PRINTED, c)
    assert note is not None and note.title == "The report's Part B plant"
    # the zero a ZOH plant with the printed pole has (≈ 0.974, rig-facts), computed, not typed
    assert display.number(c.z1_zoh, "z1").latex in note.body and published.PRINTED["b_z1"].text in note.body
    path = lab_toml(**_sections(GIVEN, arm_b=225))
    assert display.report_plant_note(Lab.load(path).part_b, published.PRINTED, c) is None
