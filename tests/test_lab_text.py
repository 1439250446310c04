"""The one writer of lab files (labkit.config.lab_text): its text, read back by load_lab, gives the sections' values."""

from __future__ import annotations

import datetime
import tempfile
import tomllib
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit.config import lab_text, load_lab
from labkit.errors import LabkitError

#: Positive finite numbers, as the lab file's number keys take them (ints and floats, tiny and huge).
numbers = st.one_of(st.integers(min_value=1, max_value=10**12),
                    st.floats(min_value=1e-300, max_value=1e300, allow_nan=False, allow_infinity=False))
#: Text the lab file may hold (a file system's names and a student's words): no surrogates, no NUL.
text = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), min_size=1, max_size=20)
names = text.filter(lambda s: "/" not in s and s.strip() not in ("", ".", ".."))


@settings(max_examples=60, deadline=None)
@given(T=numbers, tau=numbers, N=numbers, A=numbers, B=numbers, arm=numbers, arm_b=numbers,
       step=names, run_a=names, student=st.lists(text.filter(str.strip), min_size=4, max_size=4),
       date=st.dates(min_value=datetime.date(1, 1, 1)))
def test_the_writers_text_reads_back_as_the_sections_values(T, tau, N, A, B, arm, arm_b, step, run_a, student, date):
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        (folder / step).write_text("X = [ 1 ];\n", encoding="utf-8")
        path = folder / "lab.toml"
        path.write_text(lab_text(
            comment="a lab\nof two lines",
            design={"step_file": folder / step, "sample_time": T, "tau": tau, "gear_ratio": N, "A": A, "B": B,
                    "arm_mm": arm},
            part_a={"run_file": run_a, "arm_mm": arm},
            part_b={"run_file": None, "step_file": step, "arm_mm": arm_b},
            student=dict(zip(("name", "student_number", "group", "bench"), student), date=date)),
            encoding="utf-8")
        lab = load_lab(path)
        d = lab.design
        assert (d.step_file, d.sample_time_s, d.tau_s, d.gear_ratio) == ((folder / step).resolve(), T, tau, N)
        assert (d.A_counts_per_s_per_V, d.B_s, d.arm_mm, d.fit, d.setpoint_file) == (A, B, arm, "graphical", None)
        assert (lab.part_a.run_file, lab.part_a.step_file, lab.part_a.arm_mm) == ((folder / run_a).resolve(), None, arm)
        assert (lab.part_b.run_file, lab.part_b.step_file, lab.part_b.arm_mm) == (None, (folder / step).resolve(), arm_b)
        s = lab.student
        assert [s.name, s.student_number, s.group, s.bench, s.date] == [*student, date.isoformat()]


@settings(max_examples=30, deadline=None)
@given(value=st.one_of(numbers, st.floats(), text, st.dates()))
def test_a_value_reads_back_as_itself_in_toml(value):
    # the values the reader refuses (a negative number, nan) are written as they are, for it to refuse
    back = tomllib.loads(lab_text(design={"tau": value}))["design"]["tau"]
    assert back == value or (back != back and value != value)


@pytest.mark.parametrize(("sections", "match"), [
    ({"design": {"T": 0.008}}, r"lab_text: \[design\] unknown key 'T'; expected one of step_file, sample_time"),
    ({"part_a": {"fit": "lsq"}}, r"lab_text: \[part_a\] unknown key 'fit'; expected one of run_file, step_file, arm_mm"),
    ({"student": {"email": "a@b"}}, r"lab_text: \[student\] unknown key 'email'"),
    ({"part_c": {}}, r"lab_text: unknown section \[part_c\]; expected one of design, part_a, part_b, student"),
    ({"design": {"tau": True}}, r"lab_text: \[design\] tau: expected a number, a string, a path or a date, got True"),
    ({"design": {"tau": [0.041]}}, r"lab_text: \[design\] tau: expected a number"),
])
def test_the_writer_refuses_what_the_declaration_does_not_know(sections, match):
    with pytest.raises(LabkitError, match=match):
        lab_text(**sections)


def test_the_fixture_writes_the_text_into_the_tests_folder(lab_toml, tmp_path):
    path = lab_toml(design={"A": 11667, "B": 0.143}, part_a={"arm_mm": 445})
    assert path == tmp_path / "lab.toml"
    assert path.read_text(encoding="utf-8") == lab_text(design={"A": 11667, "B": 0.143}, part_a={"arm_mm": 445})
    assert lab_toml(path=tmp_path / "b" / "other.toml", part_b={}).read_text(encoding="utf-8") == "[part_b]\n"
