"""``labkit class-check DIR``: a whole class's hand-ins, one row per student, with what each rig really ran.

The class folder
    DIR holds one folder per student, as a course's bulk download gives them; the folder's
    name identifies the student (:func:`find_hand_ins`). In it, the student's ``lab.toml`` (at
    the top, or the one ``lab.toml`` further down) and the files it names. Hidden folders
    (``.name``) and the output folder are not students.

Each lab
    is checked by the pipeline the book uses (:class:`labkit.lab.Lab`): the lab file's own
    checks, the design and the five numbers to type, and per Part its state
    (:data:`labkit.lab.PART_STATES`), the design the rig ran (:attr:`labkit.lab.Part.ran_design`)
    and which of its numbers differ from the lab file's, the slips (:func:`labkit.run_slips.run_slips`)
    and the virtual rig's replay RMS (:attr:`labkit.lab.Part.replay_rms_counts`). A broken lab is
    a row with status ``error`` and its one-line message; the batch goes on.

Safe on any hand-in
    Every file is read as text (TOML, and the course's .M files by :mod:`labkit.io`); nothing a
    student sends is executed. Before a lab is read, each file its lab file names must lie in
    the lab file's own folder once resolved (an absolute path, ``..`` or a symbolic link that
    leads out is that row's error: :func:`named_files`), and be a regular file; the lab file
    itself must lie in the student's folder. Each lab runs in a worker process with a time
    limit (``--timeout``): a lab past it is ``error`` with the message ``timeout``, its worker
    is killed and replaced, and the batch goes on.

Fast and repeatable
    Labs are checked by ``--jobs`` worker processes forked once from the parent (after it has
    imported and warmed up the pipeline) and reused. Identical labs (the same lab file and the
    same bytes in every file it names, :attr:`HandIn.key`) are computed once. The outputs hold
    no time or path of the machine: the same class gives the same bytes.

Copied work (:func:`same_runs`)
    Two students' runs are "the same run" when their files are byte-identical, or when they
    replay each other within rounding: the same number of samples at the same sample time,
    the same set point on every sample, and on every sample the output position and the motor
    position within one encoder count (:data:`SAME_RUN_COUNTS`) and the drive within one PWM
    unit (:data:`SAME_RUN_PWM`) of each other. That is what a copy re-saved, re-typed or
    touched up by a count looks like. Two honest runs are not: the encoders' sub-count phase
    differs from one run to the next, and through the rig's friction and gear play two runs of
    one design on one rig drift apart by many counts and PWM units. (On the virtual rig, whose
    only run-to-run noise is that phase, two runs replay each other only when both encoders'
    phases agree within a few thousandths of a count.) Both rows are flagged (``flags``:
    ``part_a: same run as <student>``). Pairs are first sifted by a necessary condition on sums
    over blocks of samples (:func:`_candidate_pairs`), so a class of hundreds of distinct runs
    is compared in well under a second.

The outputs (:data:`COLUMNS`), written into DIR unless ``--out`` names another folder:
``class-check.csv`` (one row per student, sorted by folder name) and ``class-check.html``
(the same rows as a self-contained page, the class's summary on top).
"""

from __future__ import annotations

import csv
import hashlib
import html
import io
import math
import os
import re
import signal
import time
import tomllib
import warnings
from collections import deque
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from labkit.errors import LabkitError
from labkit.keys import DESIGN_KEYS, PART_KEYS, key_text

__all__ = ["COLUMNS", "CSV_NAME", "HTML_NAME", "LAB_VERDICTS", "MAX_FILE_BYTES", "SAME_RUN_COUNTS", "SAME_RUN_PWM",
           "ClassCheck", "HandIn", "Outcome", "RunTrace", "check_class", "check_lab", "csv_text", "find_hand_ins",
           "html_text", "lab_verdict", "named_files", "replay_each_other", "run_trace", "same_runs", "summary_line"]

CSV_NAME = "class-check.csv"
HTML_NAME = "class-check.html"
LAB_FILE = "lab.toml"
#: How deep in a student's folder its lab file is looked for when it is not at the top.
_LAB_FILE_DEPTH = 3
#: The largest file a lab may name, bytes (a run of the course is about 100 kB): a larger one is that row's error.
MAX_FILE_BYTES = 50_000_000
#: Output and motor positions of two runs within this many encoder counts on every sample: the same run.
SAME_RUN_COUNTS = 1
#: Drives of two runs within this many PWM units on every sample: the same run.
SAME_RUN_PWM = 1
#: A lab's verdict (:func:`lab_verdict`), in the summary's order.
LAB_VERDICTS = ("made", "not made", "not recorded", "file missing", "error")
PARTS = ("part_a", "part_b")
#: The ran design's columns (``part_a_ran_B`` ...) and their keys in :data:`labkit.ran_design.DESIGN_NUMBERS`.
_RAN_KEYS = {"A": "A", "B": "B", "tau": "tau", "T": "sample_time", "K": "K"}
_RAN = tuple(_RAN_KEYS)

#: The columns of class-check.csv, in order (the README's instructor section says what each holds).
COLUMNS = (
    "student", "status", "message", "verdict", "name", "student_number", "group",
    "A", "B", "tau", "T", "a1", "a2", "c0", "c1", "K",
    *(f"{p}_{c}" for p in PARTS for c in (
        "arm_mm", "verdict", *(f"ran_{k}" for k in _RAN), *(f"ran_{k}_stderr" for k in _RAN), "differs", "slips",
        "rms_counts")),
    "same_controller", "flags", "warnings",
)
#: Student-typed text columns: a cell that a spreadsheet would read as a formula gets a leading ' (see _cell).
_TEXT_COLUMNS = frozenset({"student", "message", "name", "student_number", "group", "warnings"})

# ----------------------------------------------------------------------------- the class folder


@dataclass(frozen=True)
class HandIn:
    """One student's folder, found before anything in it is computed.

    Attributes
    ----------
    student : str
        The folder's name.
    folder : Path
        The folder (DIR/student).
    lab_file : Path or None
        Its lab file (None: ``problem`` says why there is none).
    problem : str or None
        A one-line error found before the lab is read: no lab file, several, a path outside
        its folder, a named file that is not a regular file...
    key : str or None
        The lab's identity: a hash of the lab file and of each named file's name and bytes
        (absent files count as absent). Two hand-ins with one key give the same row.
    """

    student: str
    folder: Path
    lab_file: Path | None
    problem: str | None = None
    key: str | None = None


def _inside(path: Path, folder: Path) -> bool:
    return path == folder or folder in path.parents


def _file_keys() -> tuple[tuple[str, str], ...]:
    """The lab file's keys that name files: [design]'s file keys, and [part_a]/[part_b]'s."""
    design = tuple(("design", k.key) for k in DESIGN_KEYS if k.kind == "file")
    return design + tuple((s, k.key) for s in PARTS for k in PART_KEYS if k.kind == "file")


def named_files(lab_file: Path) -> tuple[tuple[str, Path], ...]:
    """The files a lab file names, each checked to lie in the lab file's own folder.

    Parameters
    ----------
    lab_file : Path
        The lab file (its TOML is read as text; a malformed one names nothing here, and
        :func:`labkit.config.load_lab` says what is wrong with it). It and each file it names
        may have at most :data:`MAX_FILE_BYTES`.

    Returns
    -------
    tuple of (str, Path)
        ``"[section] key"`` and the resolved path, for each file key the lab file gives.

    Raises
    ------
    LabkitError
        A named file outside the lab file's folder (an absolute path, ``..``, a symbolic
        link that leads out), one that exists but is not a regular file, or a file too large.
    """
    folder = lab_file.parent.resolve()
    if lab_file.stat().st_size > MAX_FILE_BYTES:
        raise LabkitError(f"{LAB_FILE}: larger than {MAX_FILE_BYTES // 1_000_000} MB (expected a lab file)")
    try:
        doc = tomllib.loads(lab_file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError):
        return ()
    found = []
    for section, key in _file_keys():
        table = doc.get(section)
        raw = table.get(key) if isinstance(table, dict) else None
        if not isinstance(raw, str) or not raw.strip():
            continue
        where = f"{LAB_FILE}: {key_text(section, key)} = {raw!r}"
        given = Path(raw)
        if given.is_absolute():
            raise LabkitError(f"{where}: an absolute path (name a file in the folder of {LAB_FILE})")
        if not _inside(Path(os.path.normpath(folder / given)), folder):
            raise LabkitError(f"{where}: a path outside the lab's folder (name a file in the folder of {LAB_FILE})")
        if not _inside((folder / given).resolve(), folder):
            raise LabkitError(f"{where}: a symbolic link out of the lab's folder (hand in the file itself)")
        path = (folder / given).resolve()
        if path.exists() and not path.is_file():
            raise LabkitError(f"{where}: not a regular file")
        if path.is_file() and path.stat().st_size > MAX_FILE_BYTES:
            raise LabkitError(f"{where}: larger than {MAX_FILE_BYTES // 1_000_000} MB (expected a lab data file)")
        found.append((key_text(section, key), path))
    return tuple(found)


def _lab_key(lab_file: Path, files: Iterable[tuple[str, Path]]) -> str:
    h = hashlib.sha256(b"labkit class-check 1\0")
    h.update(lab_file.read_bytes())
    for where, path in files:
        h.update(f"\0{where}\0{path.relative_to(lab_file.parent.resolve())}\0".encode())
        h.update(hashlib.sha256(path.read_bytes()).digest() if path.is_file() else b"absent")
    return h.hexdigest()


def _hand_in(student: str, folder: Path) -> HandIn:
    if folder.is_symlink():
        return HandIn(student, folder, None, "the student's folder is a symbolic link")
    top = folder / LAB_FILE
    if top.is_symlink() or top.is_file():
        candidates = [top]
    else:  # the one lab.toml further down (symbolic links to folders are not followed)
        candidates = []
        for here, dirs, files in os.walk(folder):
            depth = len(Path(here).relative_to(folder).parts)
            dirs[:] = sorted(d for d in dirs if not d.startswith(".")) if depth < _LAB_FILE_DEPTH else []
            if LAB_FILE in files and (Path(here, LAB_FILE).is_file() or Path(here, LAB_FILE).is_symlink()):
                candidates.append(Path(here, LAB_FILE))
        candidates.sort()
    if not candidates:
        return HandIn(student, folder, None, f"no {LAB_FILE} in the folder")
    if len(candidates) > 1:
        names = ", ".join(str(p.relative_to(folder)) for p in candidates[:3])
        return HandIn(student, folder, None, f"several {LAB_FILE} files ({names}): keep one")
    lab_file = candidates[0]
    if lab_file.is_symlink() or not _inside(lab_file.resolve(), folder.resolve()):
        return HandIn(student, folder, lab_file, f"{LAB_FILE} is a symbolic link: hand in the file itself")
    try:
        files = named_files(lab_file)
    except LabkitError as exc:
        return HandIn(student, folder, lab_file, str(exc))
    return HandIn(student, folder, lab_file, None, _lab_key(lab_file, files))


def find_hand_ins(class_dir: str | os.PathLike, *, exclude: Path | None = None) -> tuple[HandIn, ...]:
    """The students' folders of a class folder, sorted by name, each with its lab file found and guarded.

    Parameters
    ----------
    class_dir : path-like
        DIR: one folder per student.
    exclude : Path, optional
        A folder that is not a student's (the output folder, when it lies in DIR).

    Returns
    -------
    tuple of HandIn

    Raises
    ------
    LabkitError
        DIR does not exist or is not a folder.
    """
    root = Path(class_dir)
    if not root.is_dir():
        raise LabkitError(f"{root}: no such folder (expected the class folder, one folder per student)")
    skip = None if exclude is None else exclude.resolve()
    out = []
    for entry in sorted(root.iterdir(), key=lambda p: p.name):
        if entry.name.startswith(".") or not (entry.is_dir() or entry.is_symlink()):
            continue
        if skip is not None and entry.resolve() == skip:
            continue
        if entry.is_symlink() and not entry.is_dir():
            continue
        out.append(_hand_in(entry.name, entry))
    return tuple(out)


# ----------------------------------------------------------------------------- one lab


@dataclass(frozen=True, eq=False)
class RunTrace:
    """A run file as :func:`same_runs` compares it.

    Attributes
    ----------
    digest : str
        SHA-256 of the file's bytes.
    sample_time_s : float
    setpoint, motor, output, pwm : numpy.ndarray
        The logged columns, as whole numbers (int64): set point and positions in counts,
        the drive in PWM units.
    """

    digest: str
    sample_time_s: float
    setpoint: Any
    motor: Any
    output: Any
    pwm: Any


def run_trace(path: Path, run=None) -> RunTrace:
    """The :class:`RunTrace` of a run file (``run``: the file already read by :func:`labkit.io.read_run`)."""
    import numpy as np

    from labkit.io import read_run

    run = read_run(path) if run is None else run
    d = run.data

    def col(name):
        return np.rint(d[name].to_numpy(dtype=float)).astype(np.int64)

    return RunTrace(digest=hashlib.sha256(Path(path).read_bytes()).hexdigest(),
                    sample_time_s=float(run.sample_time_s), setpoint=col("setpoint_counts"),
                    motor=col("motor_counts"), output=col("output_counts"), pwm=col("pwm"))


@dataclass(frozen=True, eq=False)
class Outcome:
    """What checking one lab gives: its row's cells (all but ``student`` and ``flags``) and its runs.

    Attributes
    ----------
    cells : mapping of str to str
        Cells by :data:`COLUMNS` (missing ones are empty).
    runs : mapping of str to RunTrace
        ``"part_a"``/``"part_b"`` → the recorded run (a Part without a run is absent).
    """

    cells: Mapping[str, str]
    runs: Mapping[str, RunTrace] = field(default_factory=dict)


def _one_line(text: str, folder: Path | None) -> str:
    if folder is not None:
        for prefix in {str(folder.resolve()), str(folder)}:
            text = text.replace(prefix + os.sep, "").replace(prefix, ".")
    return re.sub(r"\s+", " ", text).strip()


def _num(x: float | None, fmt: str = ".6g") -> str:
    if x is None or not math.isfinite(float(x)):
        return ""
    return format(float(x) + 0.0, fmt)


def _error(message: str, folder: Path | None, cells: Mapping[str, str] | None = None) -> Outcome:
    return Outcome({**(cells or {}), "status": "error", "message": _one_line(message, folder), "verdict": "error"})


_SLIP_WORDS = {
    "sample_time": lambda v: f"run at T = {_num(1000 * v, '.4g')} ms",
    "other_arm": lambda v: f"run made on the {_num(v, 'g')} mm arm",
    "setpoints": lambda v: "other set points",
    "known_run": lambda v: f"run is {v}",
    "two_K_for_K": lambda v: "2K typed for K",
    "few_digits": lambda v: f"coefficients typed with {v} decimal{'s' * (v != 1)}",
}
_NOT_A_DESIGN_WORDS = "not a design"


def _part_cells(part) -> dict[str, str]:
    from labkit.ran_design import RanDesign
    from labkit.run_slips import run_slips

    p = part.config.section
    cells = {f"{p}_arm_mm": _num(part.arm_mm, "g"), f"{p}_verdict": part.state}
    if not part.recorded:
        return cells
    ran = part.ran_design
    if isinstance(ran, RanDesign):
        for col, key in _RAN_KEYS.items():
            cells[f"{p}_ran_{col}"] = _num(ran.value(key))
            cells[f"{p}_ran_{col}_stderr"] = _num(ran.stderr[key], ".3g")
        cells[f"{p}_differs"] = " ".join("T" if k == "sample_time" else k for k in part.ran_design_differs)
    else:
        cells[f"{p}_differs"] = f"{_NOT_A_DESIGN_WORDS}: {ran.cause}"
    cells[f"{p}_slips"] = "; ".join(_SLIP_WORDS[s.code](s.value) for s in run_slips(part))
    cells[f"{p}_rms_counts"] = _num(part.replay_rms_counts, ".2f")
    return cells


def lab_verdict(states: Iterable[str]) -> str:
    """A lab's verdict from its Parts' states: ``not made`` before ``file missing`` before ``not recorded``, else ``made``."""
    states = tuple(states)
    for verdict in ("not made", "file missing", "not recorded"):
        if verdict in states:
            return verdict
    return "made"


def _lab_cells(lab) -> dict[str, str]:
    from labkit.units import TYPED_DECIMALS, typed

    ri = lab.rig_inputs
    cells = {"A": _num(lab.A), "B": _num(lab.B), "tau": _num(lab.tau_s), "T": _num(lab.T_s),
             **{n: f"{typed(getattr(ri, n), n):.{d}f}" for n, d in TYPED_DECIMALS.items()}}
    parts = (lab.part_a, lab.part_b)
    for part in parts:
        cells.update(_part_cells(part))
    cells["verdict"] = lab_verdict(p.state for p in parts)
    same = lab.same_controller
    cells["same_controller"] = "" if same is None else ("yes" if same.same else "no: " + " ".join(same.differing))
    return cells


def check_lab(lab_file: Path) -> Outcome:
    """Check one lab with the book's pipeline (what a worker runs for each distinct lab).

    Parameters
    ----------
    lab_file : Path
        The lab file, already guarded (:func:`named_files`).

    Returns
    -------
    Outcome
        A broken lab gives an Outcome with status ``error`` and its one-line message: this
        never raises for a student's mistake.
    """
    from labkit.config import load_lab
    from labkit.lab import Lab

    folder = lab_file.parent
    cells: dict[str, str] = {}
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            config = load_lab(lab_file)
            s = config.student
            cells.update({"name": s.name or "", "student_number": s.student_number or "", "group": s.group or ""})
            lab = Lab(config)
            cells.update(_lab_cells(lab))
            checks = [c.message for c in lab.checks if not c.ok]
            runs = {p.config.section: run_trace(p.config.run_file, p.run) for p in (lab.part_a, lab.part_b)
                    if p.recorded}
        except LabkitError as exc:
            return _error(str(exc), folder, cells)
        except Exception as exc:  # noqa: BLE001 - a student's file must never stop the batch
            return _error(f"internal error: {type(exc).__name__}: {exc}", folder, cells)
    # the lab's own checks, and the package's warnings (LabkitWarning, RigWarning); not numpy's arithmetic
    seen = dict.fromkeys([*checks, *(str(w.message) for w in caught if issubclass(w.category, UserWarning))])
    cells.update(status="ok", message="", warnings=" | ".join(_one_line(m, folder) for m in seen))
    return Outcome(cells, runs)


def _run_task(lab_file: Path) -> Outcome:
    """A worker's task: :func:`check_lab` (looked up when called, so that tests may replace it), never raising."""
    try:
        return check_lab(lab_file)
    except Exception as exc:  # noqa: BLE001
        return _error(f"internal error: {type(exc).__name__}: {exc}", lab_file.parent)


# ----------------------------------------------------------------------------- the workers


def _worker_loop(conn) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent ends its workers
    while True:
        try:
            task = conn.recv()
        except (EOFError, OSError):
            return
        if task is None:
            return
        key, lab_file = task
        conn.send((key, _run_task(lab_file)))


class _Worker:
    def __init__(self, ctx):
        self.conn, child = ctx.Pipe()
        self.process = ctx.Process(target=_worker_loop, args=(child,), daemon=True)
        self.process.start()
        child.close()
        self.task: tuple[str, Path] | None = None
        self.deadline = math.inf

    def stop(self, kill: bool = False) -> None:
        if kill:
            self.process.kill()
        else:
            try:
                self.conn.send(None)
            except OSError:
                self.process.kill()
        self.process.join()
        self.conn.close()


def _run_pool(tasks: list[tuple[str, Path]], jobs: int, timeout_s: float):
    """Yield ``(key, Outcome)`` for each task, computed by ``jobs`` forked workers; a task past ``timeout_s`` is killed."""
    import multiprocessing
    from multiprocessing.connection import wait

    ctx = multiprocessing.get_context("fork")
    pending = deque(tasks)
    workers = [_Worker(ctx) for _ in range(max(1, min(jobs, len(tasks))))]
    try:
        while pending or any(w.task for w in workers):
            for w in workers:
                if w.task is None and pending:
                    w.task = pending.popleft()
                    w.conn.send(w.task)
                    w.deadline = time.monotonic() + timeout_s
            busy = [w for w in workers if w.task is not None]
            left = max(0.0, min(w.deadline for w in busy) - time.monotonic())
            ready = wait([w.conn for w in busy], timeout=left)
            now = time.monotonic()
            for i, w in enumerate(workers):
                if w.task is None:
                    continue
                key, lab_file = w.task
                if w.conn in ready:
                    try:
                        _, outcome = w.conn.recv()
                    except (EOFError, OSError):  # the worker died: say how, and replace it
                        w.stop(kill=True)
                        outcome = _error(f"the check stopped (its process ended with status {w.process.exitcode})",
                                         None)
                        workers[i] = _Worker(ctx)
                    else:
                        w.task = None
                    yield key, outcome
                elif now >= w.deadline:
                    w.stop(kill=True)
                    workers[i] = _Worker(ctx)
                    yield key, _error("timeout", None)
    finally:
        for w in workers:
            w.stop(kill=w.task is not None)


def _warm_up() -> None:
    """Import the pipeline and run it once on the shipped lab, so that forked workers start warm."""
    from labkit.config import DEFAULT_LAB
    from labkit.lab import Lab

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            lab = Lab.load(DEFAULT_LAB)
            _lab_cells(lab)
        except Exception:  # noqa: BLE001 - the workers report whatever is wrong, lab by lab
            pass


# ----------------------------------------------------------------------------- copied work


def replay_each_other(a: RunTrace, b: RunTrace) -> bool:
    """Whether two runs are the same run within rounding (see the module docstring).

    Parameters
    ----------
    a, b : RunTrace

    Returns
    -------
    bool
        Byte-identical files; or the same samples, sample time and set points, with output and
        motor positions within :data:`SAME_RUN_COUNTS` counts and drives within
        :data:`SAME_RUN_PWM` units of each other on every sample.
    """
    import numpy as np

    if a.digest == b.digest:
        return True
    if a.setpoint.shape != b.setpoint.shape or not math.isclose(a.sample_time_s, b.sample_time_s, rel_tol=1e-9):
        return False
    return bool(np.array_equal(a.setpoint, b.setpoint)
                and np.max(np.abs(a.output - b.output), initial=0) <= SAME_RUN_COUNTS
                and np.max(np.abs(a.motor - b.motor), initial=0) <= SAME_RUN_COUNTS
                and np.max(np.abs(a.pwm - b.pwm), initial=0) <= SAME_RUN_PWM)


#: Samples per block of :func:`_candidate_pairs`' necessary condition.
_BLOCK = 25


def _candidate_pairs(traces: list[RunTrace]):
    """Pairs (i, j), i < j, of runs of one length that may be the same run: a necessary condition, vectorised.

    Two runs within ``b`` of each other on every sample have block sums (over :data:`_BLOCK`
    samples) within ``_BLOCK·b`` of each other, for the output and motor positions and the drive;
    only pairs that pass are compared sample by sample.
    """
    import numpy as np

    if len(traces) < 2:
        return
    n = traces[0].output.size
    starts = np.arange(0, n, _BLOCK)
    sums = [np.array([np.add.reduceat(getattr(t, name), starts) for t in traces])
            for name in ("output", "motor", "pwm")]
    limits = (_BLOCK * SAME_RUN_COUNTS, _BLOCK * SAME_RUN_COUNTS, _BLOCK * SAME_RUN_PWM)
    for i in range(len(traces) - 1):
        ok = np.ones(len(traces) - i - 1, dtype=bool)
        for block_sums, limit in zip(sums, limits):
            ok &= np.max(np.abs(block_sums[i + 1:] - block_sums[i]), axis=1) <= limit
        for j in np.flatnonzero(ok):
            yield i, i + 1 + int(j)


def same_runs(runs: Mapping[tuple[str, str], RunTrace]) -> dict[tuple[str, str], tuple[tuple[str, str], ...]]:
    """Which runs of a class are the same run (:func:`replay_each_other`), across students and within one.

    Parameters
    ----------
    runs : mapping of (student, part) to RunTrace

    Returns
    -------
    dict
        (student, part) → the other (student, part) whose run is the same, sorted; only runs that have one.
    """
    by_digest: dict[str, list[tuple[str, str]]] = {}
    for who, trace in runs.items():
        by_digest.setdefault(trace.digest, []).append(who)
    unique = {d: runs[whos[0]] for d, whos in by_digest.items()}
    groups: dict[tuple, list[str]] = {}
    for d, t in unique.items():
        groups.setdefault((t.setpoint.shape, round(t.sample_time_s, 9), t.setpoint.tobytes()), []).append(d)
    linked: dict[str, set[str]] = {d: {d} for d in unique}
    for digests in groups.values():
        for i, j in _candidate_pairs([unique[d] for d in digests]):
            if replay_each_other(unique[digests[i]], unique[digests[j]]):
                linked[digests[i]].add(digests[j])
                linked[digests[j]].add(digests[i])
    out = {}
    for who, trace in runs.items():
        others = sorted(o for d in linked[trace.digest] for o in by_digest[d] if o != who)
        if others:
            out[who] = tuple(others)
    return out


def _flags(student: str, copies: Mapping[tuple[str, str], tuple[tuple[str, str], ...]]) -> str:
    found = []
    for part in PARTS:
        others = copies.get((student, part), ())
        names = [o if op == part else (op if o == student else f"{o} ({op})") for o, op in others]
        if names:
            found.append(f"{part}: same run as {', '.join(names)}")
    return "; ".join(found)


# ----------------------------------------------------------------------------- the batch


def summary_line(rows: Iterable[Mapping[str, str]]) -> str:
    """The class's summary: ``300 labs: 271 made, 17 not made, 8 not recorded, 0 file missing, 4 errors; 2 with copied runs``."""
    rows = list(rows)
    counts = {v: sum(r["verdict"] == v for r in rows) for v in LAB_VERDICTS}
    copied = sum(bool(r["flags"]) for r in rows)
    parts = [f"{counts[v]} {v}" for v in LAB_VERDICTS[:-1]] + [f"{counts['error']} error{'s' * (counts['error'] != 1)}"]
    return f"{len(rows)} lab{'s' * (len(rows) != 1)}: {', '.join(parts)}; {copied} with copied runs"


@dataclass(frozen=True)
class ClassCheck:
    """A checked class.

    Attributes
    ----------
    rows : tuple of dict
        One per student, sorted by folder name, each with every column of :data:`COLUMNS` (str).
    summary : str
        :func:`summary_line` of the rows.
    csv_path, html_path : Path
        The files written.
    """

    rows: tuple[dict[str, str], ...]
    summary: str
    csv_path: Path
    html_path: Path


def _row(student: str, outcome: Outcome, flags: str) -> dict[str, str]:
    return {c: {"student": student, "flags": flags}.get(c, outcome.cells.get(c, "")) for c in COLUMNS}


def _read_rows(path: Path) -> list[dict[str, str]]:
    if not path.is_file():
        raise LabkitError(f"--only: {path}: no such file; check the whole class first (without --only)")
    with path.open(newline="", encoding="utf-8") as fh:
        reader = csv.reader(fh)
        header = tuple(next(reader, ()))
        if header != COLUMNS:
            raise LabkitError(f"--only: {path}: not the columns this labkit writes; check the whole class again")
        return [{c: _uncell(v) for c, v in zip(COLUMNS, r)} for r in reader]


def _traces_of(hand_in: HandIn) -> dict[str, RunTrace]:
    """The recorded runs of an ok lab, read again (for --only's copy check)."""
    from labkit.config import load_lab

    try:
        config = load_lab(hand_in.lab_file)
        return {p.section: run_trace(p.run_file) for p in (config.part_a, config.part_b)
                if p.run_file is not None and p.run_file.is_file()}
    except LabkitError:
        return {}


def check_class(class_dir: str | os.PathLike, *, out_dir: str | os.PathLike | None = None, jobs: int | None = None,
                timeout_s: float = 60.0, only: str | None = None,
                progress: Callable[[int], Any] | None = None,
                on_start: Callable[[int], Any] | None = None) -> ClassCheck:
    """Check every lab of a class folder and write class-check.csv and class-check.html.

    Parameters
    ----------
    class_dir : path-like
        DIR: one folder per student.
    out_dir : path-like, optional
        Where to write the outputs (created if missing); default DIR.
    jobs : int, optional
        Worker processes (default: the cores this process may use).
    timeout_s : float
        Time limit of one lab, s.
    only : str, optional
        Check this student again and rewrite that row (and the copy flags) of the existing outputs.
    progress : callable, optional
        Called with the number of students done each time a lab is done.
    on_start : callable, optional
        Called once with the number of students to check, before the first is checked.

    Returns
    -------
    ClassCheck

    Raises
    ------
    LabkitError
        The instructor's mistakes only: no DIR, an impossible option, ``only`` not a student
        of DIR or no earlier outputs to rewrite.
    """
    from labkit.io import atomic_write

    jobs = len(os.sched_getaffinity(0)) if jobs is None else jobs
    if isinstance(jobs, bool) or not isinstance(jobs, int) or jobs < 1:
        raise LabkitError(f"--jobs expects a whole number of processes >= 1, got {jobs!r}")
    if not (isinstance(timeout_s, (int, float)) and math.isfinite(timeout_s) and timeout_s > 0):
        raise LabkitError(f"--timeout expects a positive number of seconds, got {timeout_s!r}")
    root = Path(class_dir)
    out = Path(out_dir) if out_dir is not None else root
    if not root.is_dir():
        raise LabkitError(f"{root}: no such folder (expected the class folder, one folder per student)")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LabkitError(f"{out}: cannot create the output folder: {exc}") from None
    hand_ins = find_hand_ins(root, exclude=out)
    by_name = {h.student: h for h in hand_ins}
    csv_path, html_path = out / CSV_NAME, out / HTML_NAME
    if only is not None:
        if only not in by_name:
            raise LabkitError(f"--only {only!r}: no such student folder in {root}")
        old = {r["student"]: r for r in _read_rows(csv_path)}
        todo = [by_name[only]]
    else:
        old, todo = {}, list(hand_ins)
    outcomes: dict[str, Outcome] = {}
    tasks: dict[str, list[HandIn]] = {}
    for h in todo:
        if h.problem is not None:
            outcomes[h.student] = _error(h.problem, h.folder)
        else:
            tasks.setdefault(h.key, []).append(h)
    if on_start is not None:
        on_start(len(todo))
    done = len(outcomes)
    if progress is not None and done:
        progress(done)
    if tasks:
        if len(tasks) > jobs:  # workers will take several labs each: start them warm
            _warm_up()
        for key, outcome in _run_pool([(k, hs[0].lab_file) for k, hs in tasks.items()], jobs, timeout_s):
            for h in tasks[key]:
                outcomes[h.student] = outcome
            if progress is not None:
                progress(len(tasks[key]))
    runs: dict[tuple[str, str], RunTrace] = {}
    for h in hand_ins:
        if h.student in outcomes:
            traces = outcomes[h.student].runs
        elif old.get(h.student, {}).get("status") == "ok":
            traces = _traces_of(h)
        else:
            traces = {}
        runs.update({(h.student, part): t for part, t in traces.items()})
    copies = same_runs(runs)
    rows = []
    for h in hand_ins:
        if h.student in outcomes:
            rows.append(_row(h.student, outcomes[h.student], _flags(h.student, copies)))
        elif h.student in old:
            rows.append({**old[h.student], "flags": _flags(h.student, copies)})
    summary = summary_line(rows)
    atomic_write(csv_path, csv_text(rows).encode("utf-8"))
    atomic_write(html_path, html_text(rows, summary, root.resolve().name).encode("utf-8"))
    return ClassCheck(rows=tuple(rows), summary=summary, csv_path=csv_path, html_path=html_path)


# ----------------------------------------------------------------------------- the outputs


def _cell(column: str, value: str) -> str:
    """A cell as written: a student's text that a spreadsheet would take for a formula starts with '."""
    if column in _TEXT_COLUMNS and value[:1] in ("=", "+", "-", "@", "'"):
        return "'" + value
    return value


def _uncell(value: str) -> str:
    return value[1:] if value[:1] == "'" else value


def csv_text(rows: Iterable[Mapping[str, str]]) -> str:
    """class-check.csv: the header :data:`COLUMNS`, then one line per row (LF line endings)."""
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(COLUMNS)
    for r in rows:
        w.writerow([_cell(c, r[c]) for c in COLUMNS])
    return buf.getvalue()


def _page_columns():
    cols = [("student", lambda r: r["student"]), ("verdict", lambda r: r["verdict"]), ("name", lambda r: r["name"]),
            ("student number", lambda r: r["student_number"]), ("design B (s)", lambda r: r["B"]),
            ("K typed", lambda r: r["K"])]
    for p in PARTS:
        letter = p[-1].upper()
        cols += [
            (f"Part {letter}", lambda r, p=p: r[f"{p}_verdict"]),
            (f"{letter}: ran B (s)", lambda r, p=p: r[f"{p}_ran_B"] + (f" ± {r[f'{p}_ran_B_stderr']}"
                                                                       if r[f"{p}_ran_B_stderr"] else "")),
            (f"{letter}: differs", lambda r, p=p: r[f"{p}_differs"]),
            (f"{letter}: slips", lambda r, p=p: r[f"{p}_slips"]),
            (f"{letter}: replay RMS (counts)", lambda r, p=p: r[f"{p}_rms_counts"]),
        ]
    cols += [("same controller", lambda r: r["same_controller"]), ("flags", lambda r: r["flags"]),
             ("message", lambda r: r["message"]), ("warnings", lambda r: r["warnings"])]
    return cols


_STYLE = """
body { font-family: sans-serif; margin: 1.5em; }
table { border-collapse: collapse; font-size: 0.85em; }
th, td { border: 1px solid #bbb; padding: 0.2em 0.4em; text-align: left; vertical-align: top; }
th { background: #eee; position: sticky; top: 0; }
tr.v-not-made td { background: #fbdada; }
tr.v-error td { background: #f3d19e; }
tr.v-not-recorded td, tr.v-file-missing td { background: #fdf6d3; }
td.flags { color: #a00; font-weight: bold; }
p.summary { font-size: 1.2em; font-weight: bold; }
"""


def html_text(rows: Iterable[Mapping[str, str]], summary: str, title: str) -> str:
    """class-check.html: one self-contained page (no script, no link out), the summary on top, one row per student."""
    e = html.escape
    cols = _page_columns()
    lines = ["<!DOCTYPE html>", '<html lang="en">', "<head>", '<meta charset="utf-8">',
             f"<title>class-check: {e(title)}</title>", f"<style>{_STYLE}</style>", "</head>", "<body>",
             f"<h1>class-check: {e(title)}</h1>", f'<p class="summary">{e(summary)}</p>', "<table>",
             "<thead><tr>" + "".join(f"<th>{e(h)}</th>" for h, _ in cols) + "</tr></thead>", "<tbody>"]
    for r in rows:
        css = "v-" + r["verdict"].replace(" ", "-")
        cells = "".join(('<td class="flags">' if h == "flags" else "<td>") + f"{e(get(r))}</td>" for h, get in cols)
        lines.append(f'<tr class="{css}">{cells}</tr>')
    lines += ["</tbody>", "</table>", "</body>", "</html>", ""]
    return "\n".join(lines)
