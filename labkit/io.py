"""Reading and writing the course's lab files.

The rig software saves MATLAB scripts that hold one matrix, ``NAME = [ rows ];``:
step tests (``ROT445.M``, matrix ``TEST``, 5 columns, time in ms) and closed-loop
runs (``A_*.M`` / ``B_*.M``, matrix ``RUN``, 7 columns, time in ms). Set-point
profiles (``INPUT.TXT``) hold one value per line. The same tables may also come as
CSV with a header row of the column names below (time already in seconds).

Files are parsed as text; nothing is ever evaluated. In the .M files and in the
plain .TXT tables alike, ``%`` starts a comment that runs to the end of the line;
outside a matrix only blank lines and comments may stand, before it as after it.
Every problem with a file raises :class:`labkit.errors.LabkitError` naming the
file, the line and what was expected.
"""

from __future__ import annotations

import csv
import itertools
import math
import os
import re
import sys
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from labkit.errors import LabkitError

if TYPE_CHECKING:  # pandas is imported when a file's DataFrame is first asked for (LabFile.data)
    import pandas as pd

__all__ = [
    "STEP_COLUMNS",
    "RUN_COLUMNS",
    "PROFILE_COLUMNS",
    "LabFile",
    "is_frame",
    "table_columns",
    "read_matrix_text",
    "read_step_test",
    "read_run",
    "read_profile",
    "read_lab_file",
    "write_step_test",
    "write_run",
    "write_profile",
    "atomic_write",
]

STEP_COLUMNS = ("time_s", "motor_counts", "motor_speed_counts_per_s", "drive_pwm", "flag")
RUN_COLUMNS = (
    "time_s",
    "setpoint_counts",
    "motor_counts",
    "output_counts",
    "error_counts",
    "motor_speed_counts_per_s",
    "pwm",
)
PROFILE_COLUMNS = ("setpoint_counts",)

_COLUMNS = {"step": STEP_COLUMNS, "run": RUN_COLUMNS, "profile": PROFILE_COLUMNS}
_KIND_WORDS = {"step": "step test", "run": "closed-loop run", "profile": "set-point profile"}
_MATRIX_NAMES = {"step": "TEST", "run": "RUN"}
# The course files' fixed-width layout: (printf format, field width) per column.
_STEP_FORMAT = (("%7d", 7), ("%9d", 9), ("%16.3f", 16), ("%5d", 5), ("%6d", 6))
_RUN_FORMAT = (("%7d", 7), ("%7d", 7), ("%9d", 9), ("%7d", 7), ("%9d", 9), ("%14.1f", 14), ("%5d", 5))
_PROFILE_FORMAT = (("%6d", 6),)

_START = re.compile(r"^\s*([A-Za-z]\w*)\s*=\s*\[")
_NUMBER_TEXT = r"[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_NUMBER = re.compile(_NUMBER_TEXT + r"\Z")
#: A row of numbers and nothing else (the usual row: read at once, each cell checked by _cells otherwise).
_ROW = re.compile(rf"{_NUMBER_TEXT}(?:[\s,]+{_NUMBER_TEXT})*")
_NANINF = re.compile(r"[+-]?(?:nan|inf|infinity)\Z", re.IGNORECASE)
_SPLIT = re.compile(r"[\s,]+")
_SUFFIXES = (".m", ".txt", ".csv")


@dataclass(frozen=True, eq=False, init=False)
class LabFile:
    """One lab file, parsed.

    Attributes
    ----------
    path : Path
        The file it came from.
    kind : str
        ``"step"``, ``"run"`` or ``"profile"``.
    data : pandas.DataFrame
        Columns :data:`STEP_COLUMNS`, :data:`RUN_COLUMNS` or :data:`PROFILE_COLUMNS`
        (float64): time in s, positions in counts, speed in counts/s, drive in PWM units.
        Made on first use from the parsed table (:meth:`column` reads a column without pandas).
    sample_time_s : float or None
        Sample time in s (None for a profile).
    matrix_name : str or None
        Name of the MATLAB matrix (``TEST``, ``RUN``), None for plain .TXT/.CSV files.
    """

    path: Path
    kind: str
    sample_time_s: float | None
    matrix_name: str | None

    def __init__(self, path: Path, kind: str, data: pd.DataFrame | None = None, sample_time_s: float | None = None,
                 matrix_name: str | None = None, *, table: np.ndarray | None = None) -> None:
        """A file's contents as ``data`` (a DataFrame) or as ``table`` (2-D, the kind's columns in order)."""
        if (data is None) == (table is None):
            raise TypeError("LabFile: give data (a DataFrame) or table (an array of the kind's columns), not both")
        for name, value in (("path", path), ("kind", kind), ("sample_time_s", sample_time_s),
                            ("matrix_name", matrix_name)):
            object.__setattr__(self, name, value)
        if data is not None:
            object.__setattr__(self, "data", data)  # in place of the cached_property below
        else:
            object.__setattr__(self, "_table", table)

    @cached_property
    def data(self) -> pd.DataFrame:  # noqa: D102 - documented in the class's Attributes
        import pandas as pd

        return pd.DataFrame(self._table, columns=list(_COLUMNS[self.kind]))

    @property
    def columns(self) -> tuple[str, ...]:
        """The names of the columns."""
        if "data" in self.__dict__:
            return tuple(self.data.columns)
        return _COLUMNS[self.kind]

    @property
    def n_rows(self) -> int:
        """The number of rows (samples)."""
        return len(self.data) if "data" in self.__dict__ else int(self._table.shape[0])

    def column(self, name: str) -> np.ndarray:
        """One column as a float array, as ``data[name].to_numpy(dtype=float)`` gives it (without pandas).

        Raises
        ------
        KeyError
            No such column.
        """
        if "data" in self.__dict__:
            return self.data[name].to_numpy(dtype=float)
        columns = _COLUMNS[self.kind]
        if name not in columns:
            raise KeyError(name)
        return self._table[:, columns.index(name)]


def is_frame(x: Any) -> bool:
    """True when ``x`` is a pandas DataFrame (asked without importing pandas: a frame means it is imported)."""
    pd = sys.modules.get("pandas")
    return pd is not None and isinstance(x, pd.DataFrame)


def table_columns(x: Any) -> tuple[tuple[str, ...], Callable[[str], np.ndarray], int] | None:
    """(column names, a float-array getter by name, row count) of a LabFile or a DataFrame; None for others."""
    if isinstance(x, LabFile):
        return x.columns, x.column, x.n_rows
    if is_frame(x):
        return tuple(x.columns), lambda name: x[name].to_numpy(dtype=float), len(x)
    return None


# ----------------------------------------------------------------------------- reading


def _read_text(path: Path) -> str:
    if not path.exists():
        raise LabkitError(f"{path}: file not found")
    if not path.is_file():
        raise LabkitError(f"{path}: not a file (expected a lab data file)")
    raw = path.read_bytes()
    if b"\x00" in raw:
        raise LabkitError(f"{path}: binary file (expected a text file of numbers)")
    try:
        text = raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise LabkitError(
            f"{path}: binary file or unknown encoding at byte {exc.start} (expected ASCII text)"
        ) from None
    if not text.strip():
        raise LabkitError(f"{path}: empty file (expected a table of numbers)")
    return text


def _lines(text: str) -> list[str]:
    return text.replace("\r\n", "\n").replace("\r", "\n").split("\n")


def _cells(path: Path, lineno: int, tokens: list[str]) -> list[float]:
    values = []
    for tok in tokens:
        if _NANINF.match(tok):
            raise LabkitError(f"{path}: line {lineno}: {tok!r} is NaN/Inf (expected a finite number)")
        if not _NUMBER.match(tok):
            raise LabkitError(f"{path}: line {lineno}: {tok!r} is not a number (expected a numeric cell)")
        value = float(tok)
        if not math.isfinite(value):
            raise LabkitError(f"{path}: line {lineno}: {tok!r} overflows to Inf (expected a finite number)")
        values.append(value)
    return values


def _row(path: Path, lineno: int, text: str) -> list[float] | None:
    """The numbers of one row's text (None when it holds none); a bad cell raises :func:`_cells`' error."""
    text = text.strip()
    if _ROW.fullmatch(text):
        values = [float(tok) for tok in _SPLIT.split(text)]
        if all(map(math.isfinite, values)):
            return values
    tokens = [t for t in _SPLIT.split(text) if t]
    return _cells(path, lineno, tokens) if tokens else None


#: Deletes the characters a row of plain numbers is written with (ASCII digits, signs, points, exponents, blanks).
_PLAIN_ROW_CHARACTERS = str.maketrans("", "", "0123456789.+-eE \t")


def _plain_rows(lines: list[str]) -> list[list[float]] | None:
    """The numbers of ``lines`` when each is a row of plain numbers, as many as the first's; else None.

    A faster reading of what :func:`_row` reads line by line: within these characters ``float`` takes
    exactly the numbers :data:`_NUMBER` matches. None for anything else (a blank line, a comment, a
    comma, another character, a cell that is not a number or not finite, ragged rows): the line by
    line reading then reads it, or names the problem.
    """
    if not lines or "".join(lines).translate(_PLAIN_ROW_CHARACTERS):
        return None
    try:
        rows = [[float(tok) for tok in line.split()] for line in lines]
    except ValueError:
        return None
    width = len(rows[0])
    if not width or any(len(row) != width for row in rows):
        return None
    if not all(map(math.isfinite, (x for row in rows for x in row))):
        return None
    return rows


def _table(path: Path, rows: list[tuple[int, list[float]]]) -> tuple[np.ndarray, list[int]]:
    if not rows:
        raise LabkitError(f"{path}: no data rows (expected at least one row of numbers)")
    first_line, first = rows[0]
    for lineno, row in rows:
        if len(row) != len(first):
            raise LabkitError(
                f"{path}: line {lineno}: ragged rows: {len(row)} values, expected {len(first)} as on line {first_line}"
            )
    cells = itertools.chain.from_iterable(r for _, r in rows)
    data = np.fromiter(cells, dtype=float, count=len(rows) * len(first)).reshape(len(rows), len(first))
    return data, [n for n, _ in rows]


def _strip_comment(line: str) -> str:
    return line.split("%", 1)[0]


def _outside_matrix(path: Path, index: int, line: str, where: str) -> None:
    """Refuse anything but blanks and % comments on line ``index`` (0-based) before or after the matrix."""
    code = _strip_comment(line).strip()
    if code:
        raise LabkitError(
            f"{path}: line {index + 1}: unexpected text {where} the matrix: {code[:40]!r} "
            "(expected one matrix per file, with only % comments outside it)"
        )


def _parse_matrix(path: Path, text: str) -> tuple[str, np.ndarray, list[int]]:
    lines = _lines(text)
    start = None
    for i, line in enumerate(lines):
        m = _START.match(_strip_comment(line))
        if m:
            start = i
            break
    if start is None:
        raise LabkitError(f"{path}: no matrix found (expected a MATLAB assignment 'NAME = [ rows ];')")
    for j in range(start):
        _outside_matrix(path, j, lines[j], "before")
    name = m.group(1)
    rows: list[tuple[int, list[float]]] = []
    first = start
    if not _strip_comment(lines[start])[m.end():].strip():
        # the usual layout, read at once: '[' ends its line, then rows of plain numbers up to the line with ']'
        close = start + 1
        while close < len(lines) and not ("]" in lines[close] or ";" in lines[close] or "%" in lines[close]):
            close += 1
        block = _plain_rows(lines[start + 1:close])
        if block is not None:
            rows, first = [(start + 2 + k, row) for k, row in enumerate(block)], close
    closed = None
    for i in range(first, len(lines)):  # line by line: whatever the block above did not read
        code = _strip_comment(lines[i])
        if i == start:
            code = code[m.end():]
        end = code.find("]")
        body = code if end < 0 else code[:end]
        for segment in body.split(";"):
            row = _row(path, i + 1, segment)
            if row is not None:
                rows.append((i + 1, row))
        if end >= 0:
            if not re.fullmatch(r"\s*;?\s*", code[end + 1:]):
                raise LabkitError(f"{path}: line {i + 1}: unexpected text after ']' (expected '];')")
            closed = i
            break
    if closed is None:
        raise LabkitError(
            f"{path}: line {start + 1}: unclosed matrix: '{name} = [' is never closed (expected '];')"
        )
    for j in range(closed + 1, len(lines)):
        _outside_matrix(path, j, lines[j], "after")
    if not rows:
        raise LabkitError(f"{path}: line {start + 1}: the matrix {name} is empty (expected rows of numbers)")
    data, linenos = _table(path, rows)
    return name, data, linenos


def _parse_plain(path: Path, text: str) -> tuple[np.ndarray, list[int]]:
    lines = _lines(text)
    n = len(lines)
    while n and not lines[n - 1].strip():
        n -= 1  # the blank lines the file ends with
    block = _plain_rows(lines[:n]) if "%" not in text else None
    if block is not None:  # one row of plain numbers per line (the usual profile), read at once
        return _table(path, [(k + 1, row) for k, row in enumerate(block)])
    rows = []
    for i, line in enumerate(lines):
        row = _row(path, i + 1, _strip_comment(line))
        if row is not None:
            rows.append((i + 1, row))
    return _table(path, rows)


def _parse_csv(path: Path, text: str) -> tuple[tuple[str, ...], np.ndarray, list[int]]:
    header = None
    rows = []
    for i, line in enumerate(_lines(text)):
        if not line.strip():
            continue
        cells = [c.strip() for c in next(csv.reader([line]))]
        if header is None:
            header = tuple(cells)
            if header not in _COLUMNS.values():
                known = "; ".join(f"{_KIND_WORDS[k]}: {','.join(c)}" for k, c in _COLUMNS.items())
                raise LabkitError(f"{path}: line {i + 1}: unknown header {','.join(header)!r} (expected {known})")
            continue
        if len(cells) != len(header):
            raise LabkitError(
                f"{path}: line {i + 1}: ragged rows: {len(cells)} values, expected {len(header)} as in the header"
            )
        rows.append((i + 1, _cells(path, i + 1, [c if c else "<empty>" for c in cells])))
    data, linenos = _table(path, rows)
    return header, data, linenos


def read_matrix_text(path: str | os.PathLike) -> tuple[str, np.ndarray]:
    """Parse a MATLAB script holding one matrix, ``NAME = [ rows ];``, as text.

    Parameters
    ----------
    path : str or path-like
        The .M file.

    Returns
    -------
    name : str
        The matrix name (``TEST``, ``RUN``, ...).
    values : numpy.ndarray
        2-D float array, one row per matrix row, in the file's own units.

    Raises
    ------
    LabkitError
        Missing, binary or empty file, no matrix, unclosed matrix, ragged rows,
        a non-numeric cell or NaN/Inf; the message names the file and line.
    """
    path = Path(path)
    name, data, _ = _parse_matrix(path, _read_text(path))
    return name, data


def _check_time(path: Path, t: np.ndarray, where: list[str], unit: str) -> float:
    """Return the sample time (in the unit of ``t``) after checking the time column."""
    if len(t) < 2:
        raise LabkitError(f"{path}: {where[0]}: only one sample (expected at least two to know the sample time)")
    d = np.diff(t)
    bad = np.flatnonzero(d <= 0)
    if bad.size:
        k = bad[0] + 1
        raise LabkitError(
            f"{path}: {where[k]}: time not strictly increasing ({t[k]:g} {unit} after {t[k - 1]:g} {unit})"
        )
    # float round-off (CSV times in s) is tolerated; a real change of step is not
    bad = np.flatnonzero(np.abs(d - d[0]) > 1e-6 * d[0])
    if bad.size:
        k = bad[0] + 1
        raise LabkitError(
            f"{path}: {where[k]}: not uniformly sampled (time step {d[k - 1]:g} {unit}, "
            f"expected {d[0]:g} {unit} as between the first two samples)"
        )
    return (t[-1] - t[0]) / (len(t) - 1)


#: The files read so far in this process, by their text (and suffix and kind asked): the lab's few files
#: are read again and again (a lab's checks, each Part, the chapters), and a text gives the same table.
_READ: dict[tuple[str, str, str | None], tuple[str, np.ndarray, float | None, str | None]] = {}
_READ_KEPT = 32


def read_lab_file(path: str | os.PathLike, kind: str | None = None) -> LabFile:
    """Read a step test, closed-loop run or set-point profile.

    Parameters
    ----------
    path : str or path-like
        A .M (MATLAB matrix, time in ms), .TXT (one row per line or a matrix, time in ms) or
        .CSV file (header row of column names, time in s); extension in either case.
    kind : {"step", "run", "profile"} or None
        What the file must be. None guesses it from the column count (5, 7, 1) or
        from the CSV header.

    Returns
    -------
    LabFile
        The named-column DataFrame (time in s) and the sample time in s.

    Raises
    ------
    LabkitError
        Any problem with the file; the message names the file, the line and what
        was expected.
    """
    path = Path(path)
    if kind is not None and kind not in _COLUMNS:
        raise LabkitError(f"{path}: unknown kind {kind!r} (expected 'step', 'run' or 'profile')")
    suffix = path.suffix.lower()
    if suffix not in _SUFFIXES:
        raise LabkitError(f"{path}: unsupported extension {path.suffix!r} (expected .M, .TXT or .CSV)")
    text = _read_text(path)
    key = (text, suffix, kind)
    if key in _READ:  # the same text read before, in this process: the same table, without parsing it again
        kind, table, sample_time, name = _READ[key]
        return LabFile(path=path, kind=kind, table=table.copy(), sample_time_s=sample_time, matrix_name=name)
    name = header = None
    if suffix == ".m":
        name, data, linenos = _parse_matrix(path, text)
    elif suffix == ".txt":
        if "[" in text and any(_START.match(_strip_comment(line)) for line in _lines(text)):
            name, data, linenos = _parse_matrix(path, text)
        else:
            data, linenos = _parse_plain(path, text)
    else:
        header, data, linenos = _parse_csv(path, text)
    ncol = data.shape[1]
    if kind is None:
        by_count = {len(c): k for k, c in _COLUMNS.items()}
        if header is not None:
            kind = next(k for k, c in _COLUMNS.items() if c == header)
        elif ncol in by_count:
            kind = by_count[ncol]
        else:
            raise LabkitError(
                f"{path}: line {linenos[0]}: wrong column count {ncol} "
                "(expected 5 for a step test, 7 for a run or 1 for a profile)"
            )
    columns = _COLUMNS[kind]
    if header is not None and header != columns:
        raise LabkitError(
            f"{path}: line 1: header {','.join(header)!r} "
            f"(expected {','.join(columns)!r} for a {_KIND_WORDS[kind]})"
        )
    if ncol != len(columns):
        raise LabkitError(
            f"{path}: line {linenos[0]}: wrong column count {ncol} (expected {len(columns)} for a {_KIND_WORDS[kind]})"
        )
    sample_time = None
    where = [f"line {n}" for n in linenos]
    if kind != "profile":
        if header is None:  # rig files: time in ms
            step_ms = _check_time(path, data[:, 0], where, "ms")
            data[:, 0] = data[:, 0] / 1000.0
            sample_time = round(step_ms / 1000.0, 12)
        else:
            sample_time = round(_check_time(path, data[:, 0], where, "s"), 12)
    _READ[key] = (kind, data.copy(), sample_time, name)
    while len(_READ) > _READ_KEPT:
        del _READ[next(iter(_READ))]  # the oldest
    return LabFile(path=path, kind=kind, table=data, sample_time_s=sample_time, matrix_name=name)


def read_step_test(path: str | os.PathLike) -> LabFile:
    """Read an open-loop step test (``ROT445.M``: 5 columns, ``TEST`` matrix).

    Parameters
    ----------
    path : str or path-like
        The step test the plant is fitted to: the rig's ``ROTnnn.M`` (time in ms) or a .CSV
        with the header :data:`STEP_COLUMNS` (time in s).

    Returns
    -------
    LabFile
        ``kind == "step"``, columns :data:`STEP_COLUMNS`, ``sample_time_s`` read from its time column.

    Raises
    ------
    LabkitError
        The file is not a step test (another column count or header), or its time column is not
        evenly spaced.
    """
    return read_lab_file(path, "step")


def read_run(path: str | os.PathLike) -> LabFile:
    """Read a closed-loop run (``A_MORRIS.M``: 7 columns, ``RUN`` matrix).

    Parameters
    ----------
    path : str or path-like
        A Part A or Part B run as the rig saved it (``A_xxx.M``, ``B_xxx.M``; time in ms), or a
        .CSV with the header :data:`RUN_COLUMNS` (time in s).

    Returns
    -------
    LabFile
        ``kind == "run"``: the loop's set-point, motor and output positions, error, speed and
        drive, columns :data:`RUN_COLUMNS`.

    Raises
    ------
    LabkitError
        The file is not a run (another column count or header), or its time column is not
        evenly spaced.
    """
    return read_lab_file(path, "run")


def read_profile(path: str | os.PathLike) -> LabFile:
    """Read a set-point profile (``INPUT.TXT``: one value in counts per line).

    Parameters
    ----------
    path : str or path-like
        The profile the rig plays as its set-point, one value a line (``INPUT.TXT``), as a one-column
        matrix (.M) or a .CSV headed ``setpoint_counts``; it holds no time column.

    Returns
    -------
    LabFile
        ``kind == "profile"``, column ``setpoint_counts``; ``sample_time_s`` is None (the rig
        plays one value a sample).

    Raises
    ------
    LabkitError
        The file has more than one column, or a value that is not a number.
    """
    return read_lab_file(path, "profile")


# ----------------------------------------------------------------------------- writing


def _frame(path: Path, df: pd.DataFrame | LabFile, columns: tuple[str, ...]) -> np.ndarray:
    if isinstance(df, LabFile):
        df = df.data
    missing = [c for c in columns if c not in df.columns]
    extra = [c for c in df.columns if c not in columns]
    if missing or extra:
        raise LabkitError(f"{path}: cannot write: columns {list(df.columns)} (expected {list(columns)})")
    try:
        values = df.loc[:, list(columns)].to_numpy(dtype=float)
    except (TypeError, ValueError) as exc:
        raise LabkitError(f"{path}: cannot write non-numeric values ({exc})") from None
    if values.shape[0] == 0:
        raise LabkitError(f"{path}: cannot write an empty table")
    if not np.isfinite(values).all():
        row, col = np.argwhere(~np.isfinite(values))[0]
        raise LabkitError(f"{path}: cannot write NaN/Inf (row {row}, column {columns[col]})")
    return values


def _fixed_width(path: Path, values: np.ndarray, formats, columns) -> list[str]:
    for col, (fmt, _) in enumerate(formats):
        if fmt.endswith("d"):
            whole = np.round(values[:, col])
            bad = np.flatnonzero(np.abs(values[:, col] - whole) > 1e-6)
            if bad.size:
                r = bad[0]
                raise LabkitError(
                    f"{path}: cannot write row {r}, column {columns[col]}: {float(values[r, col])!r} "
                    "is not a whole number (the course's format stores whole units)"
                )
    # Each row at once, with one format for the row; the field by field writing below for the rows that
    # need its care: a value that does not fit its field, or a small negative number that would print as -0.0.
    line_format = "".join(fmt for fmt, _ in formats)
    width = sum(w for _, w in formats)
    starts = np.cumsum([0] + [w for _, w in formats])[1:-1].tolist()  # where the fields after the first begin
    cells = [np.round(values[:, col]).astype(np.int64).tolist() if fmt.endswith("d") else (values[:, col] + 0.0).tolist()
             for col, (fmt, _) in enumerate(formats)]
    near_zero = np.zeros(len(values), dtype=bool)
    for col, (fmt, _) in enumerate(formats):
        if fmt.endswith("f"):
            near_zero |= (values[:, col] < 0.0) & (values[:, col] > -1.0)
    lines = []
    for r, row in enumerate(zip(*cells)):
        line = line_format % row
        if near_zero[r] or len(line) != width or any(line[i] != " " for i in starts):
            line = _fixed_width_row(path, r, values[r], formats, columns)
        lines.append(line)
    return lines


def _fixed_width_row(path: Path, r: int, row: np.ndarray, formats, columns) -> str:
    """Row ``r`` field by field: no "-0.0", and a value too wide for its field refused by name."""
    fields = []
    for col, ((fmt, width), v) in enumerate(zip(formats, row)):
        field = fmt % (int(round(v)) if fmt.endswith("d") else float(v) + 0.0)
        if fmt.endswith("f") and field.lstrip().startswith("-") and float(field) == 0.0:
            field = fmt % 0.0  # no "-0.0" in the file
        if len(field) > width or (col > 0 and len(field) == width and not field.startswith(" ")):
            raise LabkitError(
                f"{path}: cannot write row {r}, column {columns[col]}: {float(v)!r} does not fit the course's "
                f"{width}-character field"
            )
        fields.append(field)
    return "".join(fields)


def atomic_write(path: str | os.PathLike, data: bytes) -> None:
    """Write ``data`` to ``path`` through a temporary file and a rename.

    A crash or a full disk leaves the old file (or none), never half a file.

    Parameters
    ----------
    path : str or path-like
        The file to write; its folder must exist.
    data : bytes
        The whole content.

    Raises
    ------
    LabkitError
        When the folder does not exist.
    """
    path = Path(path)
    folder = path.parent
    if not folder.is_dir():
        raise LabkitError(f"{path}: cannot write: folder {folder} does not exist")
    import tempfile

    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.chmod(tmp, 0o644)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def _csv_text(values: np.ndarray, columns: tuple[str, ...]) -> str:
    rows = [",".join(columns)]
    rows += [",".join(repr(float(v) + 0.0) for v in row) for row in values]
    return "\n".join(rows) + "\n"


def _write_table(path, df, kind: str, formats, txt_newline: str = "\r\n") -> None:
    path = Path(path)
    columns = _COLUMNS[kind]
    values = _frame(path, df, columns)
    if kind != "profile":
        _check_time(path, values[:, 0], [f"cannot write row {r}" for r in range(len(values))], "s")
    if path.suffix.lower() == ".csv":
        text = _csv_text(values, columns)
    else:
        if kind != "profile":
            values = values.copy()
            values[:, 0] = values[:, 0] * 1000.0  # the rig's files hold time in ms
        lines = _fixed_width(path, values, formats, columns)
        if path.suffix.lower() == ".txt":
            text = "".join(line + txt_newline for line in lines)
        else:
            name = _MATRIX_NAMES.get(kind, "PROFILE")
            text = f"{name} = [\n" + "".join(line + "\n" for line in lines) + "];\n"
    atomic_write(path, text.encode("ascii"))


def write_step_test(path: str | os.PathLike, df: pd.DataFrame | LabFile) -> None:
    """Write a step test in the course's format (matrix ``TEST``, time in ms).

    Parameters
    ----------
    path : str or path-like
        Target file. ``.M``: the course's fixed-width layout (columns 7, 9, 16.3f,
        5, 6 characters, LF endings); ``.TXT``: the same rows without the matrix
        wrapper, CRLF endings; ``.CSV``: header row, time in s.
    df : pandas.DataFrame or LabFile
        Columns :data:`STEP_COLUMNS`. Time must be whole ms; counts, PWM and flag
        whole numbers; the speed is written with 3 decimals.

    Raises
    ------
    LabkitError
        Wrong columns, NaN/Inf, values that are not whole or do not fit, a bad time
        column or a missing folder.

    Notes
    -----
    The file is written to a temporary file in the same folder and renamed over the
    target, so a reader never sees half a file. Same input, same bytes.
    """
    _write_table(path, df, "step", _STEP_FORMAT)


def write_run(path: str | os.PathLike, df: pd.DataFrame | LabFile) -> None:
    """Write a closed-loop run in the course's format (matrix ``RUN``, time in ms).

    Parameters
    ----------
    path : str or path-like
        Target file. ``.M``: the course's fixed-width layout (columns 7, 7, 9, 7,
        9, 14.1f, 5 characters, LF endings); ``.TXT``: the same rows without the
        matrix wrapper, CRLF endings; ``.CSV``: header row, time in s.
    df : pandas.DataFrame or LabFile
        Columns :data:`RUN_COLUMNS`. Time must be whole ms; counts and PWM whole
        numbers; the speed is written with 1 decimal.

    Raises
    ------
    LabkitError
        As :func:`write_step_test`.
    """
    _write_table(path, df, "run", _RUN_FORMAT)


def write_profile(path: str | os.PathLike, values, newline: str = "\r\n") -> None:
    """Write a set-point profile like ``INPUT.TXT``: one whole count per line.

    Parameters
    ----------
    path : str or path-like
        Target file. ``.TXT``: right-aligned in 6 characters, CRLF endings;
        ``.M``: matrix ``PROFILE``; ``.CSV``: header ``setpoint_counts``.
    values : array-like, pandas.Series, pandas.DataFrame or LabFile
        The set points in counts (whole numbers).
    newline : str
        Line ending of a ``.TXT`` file: ``"\r\n"`` as the course's files, or ``"\n"``
        (the reader takes both).

    Raises
    ------
    LabkitError
        Empty, non-finite, not whole, or not one-dimensional values.
    """
    import pandas as pd

    path = Path(path)
    if isinstance(values, (pd.DataFrame, LabFile)):
        df = values
    else:
        arr = np.asarray(values, dtype=float)
        if arr.ndim != 1:
            raise LabkitError(f"{path}: cannot write a profile of shape {arr.shape} (expected one value per sample)")
        df = pd.DataFrame({PROFILE_COLUMNS[0]: arr})
    if newline not in ("\r\n", "\n"):
        raise LabkitError(f"{path}: newline must be CRLF or LF, got {newline!r}")
    _write_table(path, df, "profile", _PROFILE_FORMAT, txt_newline=newline)
