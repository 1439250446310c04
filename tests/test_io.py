"""labkit.io on files written into tmp_path: parsing, every bad input, the writers."""

from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit import io
from labkit.errors import LabkitError

# Made-up rows in the course's fixed-width layout (speed = change of counts / T).
STEP_ROWS = """\
      0        0           0.000  127    18
      2       12        6000.000  127    18
      4       60       24000.000  127    18
      6      150       45000.000  127    18
"""
RUN_ROWS = """\
      0   2048        0      0     2048           0.0  126
      8   2048      300      0     2048       37500.0  120
     16   2048      900      5     2043       75000.0  110
"""


def put(tmp_path: Path, name: str, text: str | bytes) -> Path:
    path = tmp_path / name
    if isinstance(text, bytes):
        path.write_bytes(text)
    else:
        path.write_bytes(text.encode("ascii"))
    return path


def step_frame(n: int = 10, T: float = 0.002) -> pd.DataFrame:
    import pandas as pd

    k = np.arange(n)
    motor = (k**2 * 7).astype(float)
    speed = np.r_[0.0, np.diff(motor) / T]
    return pd.DataFrame(
        {
            "time_s": k * 1000 * T / 1000,
            "motor_counts": motor,
            "motor_speed_counts_per_s": speed,
            "drive_pwm": np.where(k < n // 2, 127.0, -127.0),
            "flag": np.full(n, 18.0),
        }
    )


def run_frame(n: int = 12, T: float = 0.008) -> pd.DataFrame:
    import pandas as pd

    k = np.arange(n)
    setpoint = np.where(k < n // 2, 3072.0, 1024.0)
    output = np.minimum(k * 300.0, 2000.0)
    motor = output * 38 + k
    return pd.DataFrame(
        {
            "time_s": k * round(T * 1000) / 1000,
            "setpoint_counts": setpoint,
            "motor_counts": motor,
            "output_counts": output,
            "error_counts": setpoint - output,
            "motor_speed_counts_per_s": np.r_[0.0, np.diff(motor) * (1000 / round(T * 1000))],
            "pwm": np.clip(k * 20.0 - 120, -126, 126),
        }
    )


# ----------------------------------------------------------------------------- parsing


def test_step_matrix_parses(tmp_path):
    path = put(tmp_path, "ROT999.M", "TEST = [\n" + STEP_ROWS + "];\n")
    lab = io.read_step_test(path)
    assert lab.kind == "step" and lab.matrix_name == "TEST" and lab.path == path
    assert tuple(lab.data.columns) == io.STEP_COLUMNS
    assert lab.sample_time_s == 0.002
    np.testing.assert_array_equal(lab.data["time_s"], [0.0, 0.002, 0.004, 0.006])
    np.testing.assert_array_equal(lab.data["motor_speed_counts_per_s"], [0, 6000, 24000, 45000])
    assert lab.data.shape == (4, 5)


def test_run_matrix_parses(tmp_path):
    path = put(tmp_path, "A_TEST.m", "RUN = [\n" + RUN_ROWS + "];\n")
    lab = io.read_lab_file(path)
    assert lab.kind == "run" and lab.matrix_name == "RUN" and lab.sample_time_s == 0.008
    assert tuple(lab.data.columns) == io.RUN_COLUMNS
    np.testing.assert_array_equal(lab.data["error_counts"], [2048, 2048, 2043])


def test_profile_txt_crlf(tmp_path):
    path = put(tmp_path, "input.txt", "  3072\r\n  3072\r\n  1024\r\n")
    lab = io.read_lab_file(path)
    assert lab.kind == "profile" and lab.sample_time_s is None and lab.matrix_name is None
    np.testing.assert_array_equal(lab.data["setpoint_counts"], [3072, 3072, 1024])


def test_read_matrix_text_free_form(tmp_path):
    # data on the '[' line, ';' and ',' separators, comments, CRLF, no final ';'
    text = "% a comment\r\nM = [1, 2 3; 4 5 6 % row two\r\n 7 8 9]\r\n% end\r\n"
    name, values = io.read_matrix_text(put(tmp_path, "free.m", text))
    assert name == "M"
    np.testing.assert_array_equal(values, [[1, 2, 3], [4, 5, 6], [7, 8, 9]])


@pytest.mark.parametrize("suffix", [".M", ".m", ".TXT", ".txt"])
def test_either_case_of_extension(tmp_path, suffix):
    text = STEP_ROWS if suffix.lower() == ".txt" else "TEST = [\n" + STEP_ROWS + "];\n"
    lab = io.read_lab_file(put(tmp_path, "rot" + suffix, text))
    assert lab.kind == "step" and lab.sample_time_s == 0.002


def test_txt_may_hold_a_matrix(tmp_path):
    lab = io.read_lab_file(put(tmp_path, "rot.TXT", "TEST = [\r\n" + STEP_ROWS.replace("\n", "\r\n") + "];\r\n"))
    assert lab.kind == "step" and lab.matrix_name == "TEST" and lab.data.shape == (4, 5)


@pytest.mark.parametrize("suffix", [".CSV", ".csv"])
def test_csv_with_header(tmp_path, suffix):
    # time in s with float round-off (0.1 + 0.2 style) must be tolerated
    times = [k * 0.008 for k in range(3)] + [0.008 + 0.008 + 0.008]
    rows = [",".join(io.RUN_COLUMNS)] + [f"{t!r},1,2,3,-2,0.0,5" for t in times]
    lab = io.read_run(put(tmp_path, "run" + suffix, "\n".join(rows) + "\n"))
    assert lab.sample_time_s == 0.008 and lab.data.shape == (4, 7)


def test_csv_kind_from_header(tmp_path):
    text = "setpoint_counts\n5\n6\n"
    lab = io.read_lab_file(put(tmp_path, "p.csv", text))
    assert lab.kind == "profile"
    np.testing.assert_array_equal(lab.data["setpoint_counts"], [5, 6])


# ----------------------------------------------------------------------------- errors


def _raises(path: Path, pattern: str, reader=io.read_lab_file, **kw):
    """Expect LabkitError whose message starts with the file's path, then ``pattern``."""
    with pytest.raises(LabkitError, match=re.escape(str(path)) + ": " + pattern):
        reader(path, **kw)


def test_missing_file(tmp_path):
    _raises(tmp_path / "NOPE.M", "file not found")


def test_binary_file_nul(tmp_path):
    _raises(put(tmp_path, "bin.M", b"TEST = [\x00\x01\x02"), "binary file")


def test_binary_file_not_text(tmp_path):
    _raises(put(tmp_path, "bin.txt", bytes([0xFF, 0xFE, 0x80, 0x81])), "binary file")


@pytest.mark.parametrize("content", ["", "  \n\r\n\t\n"])
def test_empty_file(tmp_path, content):
    _raises(put(tmp_path, "empty.M", content), "empty file")


def test_no_matrix(tmp_path):
    _raises(put(tmp_path, "plain.M", STEP_ROWS), r"no matrix found \(expected a MATLAB assignment")


def test_unclosed_matrix(tmp_path):
    _raises(put(tmp_path, "open.M", "\nTEST = [\n" + STEP_ROWS), r"line 2: unclosed matrix")


def test_empty_matrix(tmp_path):
    _raises(put(tmp_path, "none.M", "TEST = [\n];\n"), r"line 1: the matrix TEST is empty")


def test_text_after_matrix(tmp_path):
    _raises(put(tmp_path, "two.M", "A = [1];\nB = [2];\n"), r"line 2: unexpected text after the matrix")


@pytest.mark.parametrize("suffix", [".M", ".TXT"])
@pytest.mark.parametrize(
    "text,pattern",
    [
        ("% saved by the rig\nrun 7\nTEST = [\n" + STEP_ROWS + "];\n",
         r"line 2: unexpected text before the matrix: 'run 7'"),
        ("TEST = [\n" + STEP_ROWS + "];\n\nrun 7 % done\n", r"line 8: unexpected text after the matrix: 'run 7'"),
    ],
)
def test_text_before_and_after_the_matrix_alike(tmp_path, suffix, text, pattern):
    _raises(put(tmp_path, "rot" + suffix, text), pattern + r" \(expected one matrix per file, with only % comments")


def test_comments_and_blanks_around_the_matrix(tmp_path):
    text = "% ROT999: made up\n\n   % arm 445 mm\nTEST = [\n" + STEP_ROWS + "];\n% end\n\n"
    lab = io.read_step_test(put(tmp_path, "ROT999.M", text))
    assert lab.data.shape == (4, 5) and lab.data["motor_counts"].iloc[-1] == 150


def test_plain_text_strips_comments_like_the_matrix_reader(tmp_path):
    text = "% INPUT profile, counts\r\n  3072 % first step\r\n%\r\n  1024\r\n  % a note\r\n     0\r\n"
    lab = io.read_profile(put(tmp_path, "input.txt", text))
    np.testing.assert_array_equal(lab.data["setpoint_counts"], [3072, 1024, 0])
    commented = "% no matrix here\n" + STEP_ROWS.replace("127    18\n", "127    18 % on\n")
    rows = io.read_step_test(put(tmp_path, "rot.TXT", commented))
    assert rows.matrix_name is None and rows.data.shape == (4, 5)
    # a line number still points at the right line once comments are gone
    _raises(put(tmp_path, "bad.txt", "% head\n1\n% note\nx\n"), r"line 4: 'x' is not a number")


def test_ragged_rows(tmp_path):
    text = "TEST = [\n" + STEP_ROWS + "      8      300       50000.000  127\n];\n"
    _raises(put(tmp_path, "ragged.M", text), r"line 6: ragged rows: 4 values, expected 5 as on line 2")


def test_ragged_rows_txt(tmp_path):
    _raises(put(tmp_path, "ragged.TXT", "1\r\n2\r\n3 4\r\n"), r"line 3: ragged rows")


@pytest.mark.parametrize("cell", ["abc", "1_000", "0x10", "3..2"])
def test_non_numeric_cell(tmp_path, cell):
    text = "TEST = [\n" + STEP_ROWS + f"      8  {cell}  50000.000  127  18\n];\n"
    _raises(put(tmp_path, "word.M", text), rf"line 6: '{re.escape(cell)}' is not a number")


@pytest.mark.parametrize("cell", ["NaN", "nan", "Inf", "-inf", "+Infinity"])
def test_nan_inf(tmp_path, cell):
    text = "TEST = [\n" + STEP_ROWS + f"      8  {cell}  50000.000  127  18\n];\n"
    _raises(put(tmp_path, "nan.M", text), rf"line 6: '{re.escape(cell)}' is NaN/Inf")


def test_overflow_is_inf(tmp_path):
    _raises(put(tmp_path, "big.txt", "1\n1e999\n"), r"line 2: '1e999' overflows to Inf")


def test_wrong_column_count_guess(tmp_path):
    text = "X = [\n1 2 3 4\n5 6 7 8\n];\n"
    _raises(put(tmp_path, "four.M", text), r"line 2: wrong column count 4 \(expected 5 for a step test, 7")


def test_wrong_column_count_for_kind(tmp_path):
    path = put(tmp_path, "RUN.M", "RUN = [\n" + RUN_ROWS + "];\n")
    _raises(path, r"line 2: wrong column count 7 \(expected 5 for a step test\)", io.read_step_test)
    _raises(path, r"line 2: wrong column count 7 \(expected 1 for a set-point profile\)", io.read_profile)


@pytest.mark.parametrize("t3", ["4", "1"])
def test_time_not_strictly_increasing(tmp_path, t3):
    rows = STEP_ROWS.splitlines()
    rows[3] = f"{t3:>7}" + rows[3][7:]
    text = "TEST = [\n" + "\n".join(rows) + "\n];\n"
    _raises(put(tmp_path, "back.M", text), rf"line 5: time not strictly increasing \({t3} ms after 4 ms\)")


def test_not_uniformly_sampled(tmp_path):
    rows = STEP_ROWS.splitlines()
    rows[3] = "      7" + rows[3][7:]
    text = "TEST = [\n" + "\n".join(rows) + "\n];\n"
    _raises(put(tmp_path, "jitter.M", text), r"line 5: not uniformly sampled \(time step 3 ms, expected 2 ms")


def test_not_uniformly_sampled_csv(tmp_path):
    rows = [",".join(io.RUN_COLUMNS)] + [f"{t},1,2,3,-2,0,5" for t in (0, 0.008, 0.016, 0.0241)]
    _raises(put(tmp_path, "jitter.csv", "\n".join(rows)), r"line 5: not uniformly sampled")


def test_single_sample(tmp_path):
    _raises(put(tmp_path, "one.M", "TEST = [ 0 0 0 127 18 ];"), r"line 1: only one sample")


def test_unsupported_extension(tmp_path):
    _raises(put(tmp_path, "rot.dat", STEP_ROWS), r"unsupported extension '\.dat'")


def test_unknown_kind(tmp_path):
    _raises(put(tmp_path, "rot.M", "TEST = [\n" + STEP_ROWS + "];\n"), r"unknown kind 'steps'", kind="steps")


def test_csv_unknown_header(tmp_path):
    _raises(put(tmp_path, "h.csv", "t,x\n0,1\n"), r"line 1: unknown header 't,x'")


def test_csv_header_wrong_kind(tmp_path):
    path = put(tmp_path, "h.csv", "setpoint_counts\n0\n")
    _raises(path, r"line 1: header 'setpoint_counts' \(expected 'time_s,", io.read_run)


def test_csv_ragged_and_non_numeric(tmp_path):
    head = ",".join(io.STEP_COLUMNS)
    _raises(put(tmp_path, "r.csv", f"{head}\n0,1,2,3,4\n0.002,1,2\n"), r"line 3: ragged rows: 3 values, expected 5")
    _raises(put(tmp_path, "n.csv", f"{head}\n0,1,,3,4\n"), r"line 2: '<empty>' is not a number")


# ----------------------------------------------------------------------------- writing


def test_step_writer_layout(tmp_path):
    path = tmp_path / "ROT001.M"
    io.write_step_test(path, io.read_step_test(put(tmp_path, "src.M", "TEST = [\n" + STEP_ROWS + "];\n")))
    assert path.read_bytes() == ("TEST = [\n" + STEP_ROWS + "];\n").encode()


def test_run_writer_layout(tmp_path):
    path = tmp_path / "A_X.M"
    io.write_run(path, io.read_run(put(tmp_path, "src.M", "RUN = [\n" + RUN_ROWS + "];\n")).data)
    assert path.read_bytes() == ("RUN = [\n" + RUN_ROWS + "];\n").encode()


def test_profile_writer_layout(tmp_path):
    path = tmp_path / "P.TXT"
    io.write_profile(path, [3072, 1024, 0, -5])
    assert path.read_bytes() == b"  3072\r\n  1024\r\n     0\r\n    -5\r\n"
    io.write_profile(path, [3072, 1024, 0, -5], newline="\n")
    assert path.read_bytes() == b"  3072\n  1024\n     0\n    -5\n"
    np.testing.assert_array_equal(io.read_profile(path).data["setpoint_counts"], [3072, 1024, 0, -5])
    with pytest.raises(LabkitError, match=r"P.TXT: newline must be CRLF or LF"):
        io.write_profile(path, [1, 2], newline="\r")


@pytest.mark.parametrize("suffix", [".M", ".csv", ".TXT"])
def test_round_trip_step_and_run(tmp_path, suffix):
    import pandas as pd

    for frame, write, read in ((step_frame(), io.write_step_test, io.read_step_test),
                               (run_frame(), io.write_run, io.read_run)):
        path = tmp_path / ("f" + suffix)
        write(path, frame)
        back = read(path)
        pd.testing.assert_frame_equal(back.data, frame)
        assert back.sample_time_s == round(frame["time_s"][1], 12)


@pytest.mark.parametrize("suffix", [".TXT", ".m", ".CSV"])
def test_round_trip_profile(tmp_path, suffix):
    values = np.array([1536.0, 1536, 768, 0, -2048])
    path = tmp_path / ("p" + suffix)
    io.write_profile(path, values)
    np.testing.assert_array_equal(io.read_profile(path).data["setpoint_counts"], values)


# bounds: every value fits the course's field widths (motor 9, speed 16 characters)
@settings(max_examples=40, deadline=None, derandomize=True)
@given(
    counts=st.lists(st.integers(-999_999, 9_999_999), min_size=2, max_size=30),
    t_ms=st.integers(2, 50),
)
def test_round_trip_property(tmp_path_factory, counts, t_ms):
    import pandas as pd

    n = len(counts)
    motor = np.array(counts, dtype=float)
    frame = pd.DataFrame(
        {
            "time_s": np.arange(n) * t_ms / 1000,
            "motor_counts": motor,
            "motor_speed_counts_per_s": np.round(np.r_[0.0, np.diff(motor) * 1000 / t_ms], 3),
            "drive_pwm": np.full(n, -127.0),
            "flag": np.full(n, 18.0),
        }
    )
    path = tmp_path_factory.mktemp("rt") / "ROT.M"
    io.write_step_test(path, frame)
    first = path.read_bytes()
    back = io.read_step_test(path)
    pd.testing.assert_frame_equal(back.data, frame)
    io.write_step_test(path, back)
    assert path.read_bytes() == first


def test_writer_deterministic_and_atomic(tmp_path):
    a, b = tmp_path / "a.M", tmp_path / "b.M"
    b.write_text("old content")
    io.write_run(a, run_frame())
    io.write_run(b, run_frame())
    assert a.read_bytes() == b.read_bytes()
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.M", "b.M"]  # no temp files left


def test_writer_failure_keeps_old_file(tmp_path):
    path = tmp_path / "keep.M"
    path.write_text("old content")
    frame = run_frame()
    frame.loc[3, "motor_counts"] = 12.5
    with pytest.raises(LabkitError, match=r"keep\.M: cannot write row 3, column motor_counts: 12\.5 is not a whole"):
        io.write_run(path, frame)
    assert path.read_text() == "old content"
    assert [p.name for p in tmp_path.iterdir()] == ["keep.M"]


def test_speed_rounded_to_file_decimals_no_negative_zero(tmp_path):
    frame = run_frame()
    frame.loc[1, "motor_speed_counts_per_s"] = 35749.96
    frame.loc[2, "motor_speed_counts_per_s"] = -0.04
    path = tmp_path / "r.M"
    io.write_run(path, frame)
    back = io.read_run(path).data["motor_speed_counts_per_s"]
    assert back[1] == 35750.0 and back[2] == 0.0
    assert "-0.0" not in path.read_text()


def test_writer_errors(tmp_path):
    out = tmp_path / "w.M"
    name = re.escape(str(out))
    with pytest.raises(LabkitError, match=name + r": cannot write: columns"):
        io.write_step_test(out, run_frame())
    bad = step_frame()
    bad.loc[2, "motor_counts"] = np.nan
    with pytest.raises(LabkitError, match=name + r": cannot write NaN/Inf \(row 2, column motor_counts\)"):
        io.write_step_test(out, bad)
    wide = step_frame()
    wide.loc[2, "motor_counts"] = 1e9
    with pytest.raises(LabkitError, match=name + r": cannot write row 2, column motor_counts: .* does not fit"):
        io.write_step_test(out, wide)
    jitter = step_frame()
    jitter.loc[4, "time_s"] = 0.0085
    with pytest.raises(LabkitError, match=name + r": cannot write row 4: not uniformly sampled"):
        io.write_step_test(out, jitter)
    off_ms = step_frame(T=0.0005)
    with pytest.raises(LabkitError, match=name + r": cannot write row 1, column time_s: .* not a whole number"):
        io.write_step_test(out, off_ms)
    with pytest.raises(LabkitError, match=r"profile of shape \(2, 2\)"):
        io.write_profile(tmp_path / "p.TXT", [[1, 2], [3, 4]])
    text = step_frame().astype(object)
    text.loc[1, "flag"] = "x"
    with pytest.raises(LabkitError, match=name + r": cannot write non-numeric values"):
        io.write_step_test(out, text)
    missing = tmp_path / "no" / "such" / "ROT.M"
    with pytest.raises(LabkitError, match=re.escape(str(missing)) + r": cannot write: folder .* does not exist"):
        io.write_step_test(missing, step_frame())
    assert not out.exists()


@pytest.mark.parametrize("name", ["ROT445.M", "A_VIRTUAL.M", "INPUT.TXT"])
def test_a_files_columns_are_its_dataframes_columns(name) -> None:
    """LabFile.column reads the parsed table without pandas: the same numbers as the DataFrame made on first use."""
    path = Path(__file__).resolve().parents[1] / "data" / name
    before = io.read_lab_file(path)
    columns, n_rows = before.columns, before.n_rows
    values = {c: before.column(c).copy() for c in columns}
    assert "data" not in vars(before)  # nothing has asked for the DataFrame yet
    frame = before.data
    assert columns == tuple(frame.columns) == io._COLUMNS[before.kind] and n_rows == len(frame)
    for c in columns:
        assert np.array_equal(values[c], frame[c].to_numpy(dtype=float)), c
        assert np.array_equal(before.column(c), values[c]), c
    with pytest.raises(KeyError):
        before.column("no_such_column")
    given = io.LabFile(path=path, kind=before.kind, data=frame, sample_time_s=before.sample_time_s,
                       matrix_name=before.matrix_name)
    assert given.columns == columns and given.n_rows == n_rows and given.data is frame
    with pytest.raises(TypeError):
        io.LabFile(path=path, kind=before.kind, sample_time_s=None, matrix_name=None)


_NUMBERS = st.one_of(st.integers(-10**6, 10**6).map(str), st.floats(-1e6, 1e6, allow_nan=False).map(repr),
                     st.floats(allow_nan=False, allow_infinity=False).map(lambda x: f"{x:.6e}"))
_CELLS = st.one_of(_NUMBERS, _NUMBERS, st.text(alphabet="0123456789.+-eE", min_size=1, max_size=6))


@settings(deadline=None)
@given(st.lists(st.lists(_CELLS, min_size=1, max_size=4), min_size=1, max_size=5),
       st.sampled_from([" ", "  ", "\t", " \t "]))
def test_a_block_of_plain_rows_reads_as_each_row_alone(rows, blank) -> None:
    """io._plain_rows reads a matrix's rows at once: it reads exactly the blocks whose every line the
    line-by-line reading (io._row) reads, as many numbers on each, and gives the same numbers."""
    lines = [blank + blank.join(cells) for cells in rows]
    block = io._plain_rows(lines)
    alone = []
    for k, line in enumerate(lines):
        try:
            alone.append(io._row(Path("M.M"), k + 1, line))
        except LabkitError:
            alone.append(None)
    if block is not None:
        assert block == alone
    else:  # a cell that is not a number, or not finite, or ragged rows: left to the line-by-line reading
        assert None in alone or len({len(row) for row in alone}) > 1, lines


@pytest.mark.parametrize("edit", [
    lambda t: t,                                                     # as shipped: read at once
    lambda t: t.replace("\n", " % a comment\n", 3),                  # comments: line by line
    lambda t: re.sub(r"(\d) +(?=[-\d])", r"\1, ", t),                # commas between the cells
    lambda t: t.replace("\n", ";\n", 5),                             # rows ended by semicolons
    lambda t: t.replace("\n", "\n\n", 4),                            # blank lines
    lambda t: t.replace("\n", "\t \n"),                              # trailing blanks
    lambda t: t.replace("0", "O", 1),                                # a cell that is not a number
])
@pytest.mark.parametrize("name", ["ROT445.M", "A_VIRTUAL.M", "INPUT.TXT"])
def test_a_file_reads_the_same_at_once_and_line_by_line(tmp_path, monkeypatch, name, edit) -> None:
    """The usual layout is read at once (io._plain_rows), anything else line by line: the same table, or the
    same error naming the same line."""
    text = edit((Path(__file__).resolve().parents[1] / "data" / name).read_text(encoding="utf-8"))
    path = tmp_path / name
    path.write_text(text, encoding="utf-8")

    def read():
        try:
            f = io.read_lab_file(path)
        except LabkitError as exc:
            return str(exc)
        return f._table, f.sample_time_s, f.kind

    at_once = read()
    monkeypatch.setattr(io, "_plain_rows", lambda lines: None)
    monkeypatch.setattr(io, "_READ", {})
    alone = read()
    if isinstance(alone, str):
        assert at_once == alone
    else:
        assert np.array_equal(at_once[0], alone[0]) and at_once[1:] == alone[1:]
