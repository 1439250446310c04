"""How close the virtual rig comes to the course's measured files: the calibration's figures.

The course's own files may not be shipped, so the book cannot recompute, while it is
built, how well the model follows the real rig. The calibration does it instead:
``labkit rig calibrate`` measures the figures of the parameters it writes
(:func:`measure_fidelity`) and writes them beside those parameters, as the table
``[fidelity]`` of the parameter file (:func:`params_file_text`). :func:`fidelity`
reads them back as a :class:`Fidelity`, so a page that quotes the real rig takes its
figures from the shipped file, never from typing.

The figures, for the shipped parameters in data/rig_params.toml:

* each measured step test: the motor-speed RMS of the full model over the +127
  segment, over the whole file and over the first 50 ms, % of the final speed
  (:func:`labkit.rig.step_fidelity`);
* each measured closed-loop run: the replay's output RMS and PWM match, with the
  controller identified from the run (:func:`labkit.rig.replay`), and the share of
  the linear model's gap that each non-ideality closes alone, with the report's
  design (:func:`labkit.rig.gap_shares`, :func:`labkit.rig.report_controller`).

They are kept to :data:`SIGNIFICANT_FIGURES` significant figures: the model's figures
move in later digits between machines, and the file must not.
"""

from __future__ import annotations

import hashlib
import math
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

import numpy as np

from labkit.course import step_test_name
from labkit.errors import LabkitError
from labkit.rig.params import FULL, RigParams, Switches, params_text, read_params_file

__all__ = [
    "SIGNIFICANT_FIGURES",
    "Fidelity",
    "RunFigures",
    "StepTestFigures",
    "fidelity",
    "fidelity_text",
    "measure_fidelity",
    "params_file_text",
]

#: Significant figures the parameter file keeps of each figure.
SIGNIFICANT_FIGURES = 4


@dataclass(frozen=True)
class StepTestFigures:
    """The full model against one measured step test.

    Attributes
    ----------
    file : str
        The measured file (``"ROT445.M"``).
    sha256 : str
        The SHA-256 of the file's bytes (it tells the file again wherever it lies).
    arm_mm : float
        Its arm length, mm.
    drive_pct, whole_pct, first_50ms_pct : float
        Motor-speed RMS of model minus measurement over the +127 segment, the whole
        file and the first 50 ms, % of the final speed.
    """

    file: str
    sha256: str
    arm_mm: float
    drive_pct: float
    whole_pct: float
    first_50ms_pct: float


@dataclass(frozen=True)
class RunFigures:
    """The virtual rig against one measured closed-loop run.

    Attributes
    ----------
    file : str
        The measured file (``"A_MORRIS.M"``).
    sha256 : str
        The SHA-256 of the file's bytes.
    arm_mm : float
        Its arm length, mm.
    fitted : bool
        True when the calibration fitted this run; False when it was held out (a
        validation of the model).
    replay_rms_counts : float
        Output RMS of the full model against the run, output counts, with the
        controller identified from the run (:func:`labkit.rig.replay`).
    pwm_within_2 : float
        Fraction of samples whose PWM that replay gives within ±2 units of the log.
    linear_rms_counts : float
        Output RMS of the linear model (every non-ideality off) against the run,
        with the report's design, output counts.
    full_rms_counts : float
        The same with every non-ideality on.
    alone_rms_counts : Mapping[str, float]
        The same with only that non-ideality on (keys: :meth:`Switches.names`).
    share : Mapping[str, float]
        The fraction of the gap, linear minus full, that each closes alone
        (negative: alone it moves the model further from the run).
    without_rms_counts : Mapping[str, float]
        The full model with only that one off, output counts.
    """

    file: str
    sha256: str
    arm_mm: float
    fitted: bool
    replay_rms_counts: float
    pwm_within_2: float
    linear_rms_counts: float
    full_rms_counts: float
    alone_rms_counts: Mapping[str, float]
    share: Mapping[str, float]
    without_rms_counts: Mapping[str, float]


@dataclass(frozen=True)
class Fidelity:
    """The calibration's figures of one set of rig parameters on the course's measured files.

    Attributes
    ----------
    step_tests : Mapping[str, StepTestFigures]
        By file name (``"ROT225.M"``, ``"ROT335.M"``, ``"ROT445.M"``).
    runs : Mapping[str, RunFigures]
        By file name (``"A_MORRIS.M"``, ``"B_MORRIS.M"``).
    path : Path or None
        The parameter file the figures were read from (None: just measured).
    """

    step_tests: Mapping[str, StepTestFigures]
    runs: Mapping[str, RunFigures]
    path: Path | None = None

    def find(self, path: str | Path) -> StepTestFigures | RunFigures | None:
        """The figures of the measured file whose bytes ``path`` holds (wherever it lies), else None.

        Parameters
        ----------
        path : str or Path

        Returns
        -------
        StepTestFigures, RunFigures or None
        """
        p = Path(path)
        if not p.is_file():
            return None
        digest = _sha256(p)
        return next((f for f in (*self.step_tests.values(), *self.runs.values()) if f.sha256 == digest), None)


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def measure_fidelity(params: RigParams, data_dir: str | Path, fitted_runs: tuple[str, ...] = ("A",)) -> Fidelity:
    """Measure the figures of ``params`` on the course's files (a few seconds on one core).

    Parameters
    ----------
    params : RigParams
    data_dir : str or Path
        Folder of the course's measured files (ROT225/335/445.M, A_MORRIS.M, B_MORRIS.M).
    fitted_runs : tuple of str
        The runs the calibration fitted, ``"A"`` and/or ``"B"`` (the others are held out).

    Returns
    -------
    Fidelity
        Unrounded figures (:func:`fidelity_text` rounds them for the file).

    Raises
    ------
    LabkitError
        A missing or malformed measured file, or an unknown run.
    """
    # The rig's model and the course's files are imported here, where they are measured: reading the
    # figures (fidelity(), find()), which the lab's checks do for every run file, needs neither numba
    # nor pandas.
    from labkit.io import read_run
    from labkit.rig.calibrate import ARMS, RUN_FILES, STEP_DT_S, load_measurements
    from labkit.rig.data import report_controller
    from labkit.rig.replay import gap_shares, replay, step_fidelity
    from labkit.rig.simulate import STEP_T_S, simulate_step_tests_batch

    unknown = sorted(set(fitted_runs) - set(RUN_FILES))
    if unknown:
        raise LabkitError(f"fitted runs: expected 'A' and/or 'B', got {unknown[0]!r}")
    meas = load_measurements(data_dir, runs=())
    counts = simulate_step_tests_batch([params] * len(ARMS), list(ARMS), switches=FULL, dt_s=STEP_DT_S, warn=False)
    speed = np.diff(counts, axis=0, prepend=np.zeros((1, len(ARMS)))) / STEP_T_S  # as the files log it
    steps = {}
    for i, arm in enumerate(ARMS):
        f = step_fidelity(meas.t_step_s, meas.step_speed[:, i], speed[:, i])
        name = step_test_name(arm)
        steps[name] = StepTestFigures(name, _sha256(Path(data_dir) / name), float(arm), f.drive_pct, f.whole_pct,
                                      f.first_50ms_pct)
    runs = {}
    for key, (name, arm) in RUN_FILES.items():
        run = read_run(Path(data_dir) / name)
        r = replay(run, arm, params=params)
        g = gap_shares(run, arm, report_controller(), params=params)
        runs[name] = RunFigures(
            file=name, sha256=_sha256(Path(data_dir) / name), arm_mm=float(arm), fitted=key in fitted_runs,
            replay_rms_counts=r.rms_counts, pwm_within_2=r.pwm_match_within_2, linear_rms_counts=g.linear_rms_counts,
            full_rms_counts=g.full_rms_counts, alone_rms_counts=g.alone_rms_counts, share=g.share,
            without_rms_counts=g.without_rms_counts,
        )
    return Fidelity(MappingProxyType(steps), MappingProxyType(runs))


# ----------------------------------------------------------------------------- the file


def _rounded(x: float) -> str:
    """``x`` to :data:`SIGNIFICANT_FIGURES` significant figures, as a TOML float."""
    if not math.isfinite(x):
        raise LabkitError(f"fidelity figure {x!r}: expected a finite number")
    return repr(float(f"{x:.{SIGNIFICANT_FIGURES}g}") + 0.0)


_NOTE = """\
What the parameters above reach on the course's measured files, measured by the calibration
(labkit.rig.fidelity() reads this table; @SIG@ significant figures). Step tests: motor-speed RMS
of model minus measurement, % of the final speed. Runs: output RMS in output counts; the
replay runs the controller identified from the run, the gap shares the report's design;
pwm_within_2 and share are fractions (share: of the gap between linear and full model);
sha256 tells each measured file again (labkit.rig.Fidelity.find), it holds none of its data."""


def fidelity_text(fid: Fidelity) -> str:
    """The ``[fidelity]`` table of a parameter file, with a comment saying what it holds.

    Parameters
    ----------
    fid : Fidelity

    Returns
    -------
    str
        TOML text; every figure rounded to :data:`SIGNIFICANT_FIGURES` significant figures.
    """
    lines = [f"# {line}" for line in _NOTE.replace("@SIG@", str(SIGNIFICANT_FIGURES)).splitlines()]
    lines += ["[fidelity]", f"significant_figures = {SIGNIFICANT_FIGURES}"]
    for s in fid.step_tests.values():
        lines += ["", f'[fidelity.step_tests."{s.file}"]', f'sha256 = "{s.sha256}"', f"arm_mm = {_rounded(s.arm_mm)}",
                  f"drive_pct = {_rounded(s.drive_pct)}", f"whole_pct = {_rounded(s.whole_pct)}",
                  f"first_50ms_pct = {_rounded(s.first_50ms_pct)}"]
    for r in fid.runs.values():
        head = f'fidelity.runs."{r.file}"'
        lines += ["", f"[{head}]", f'sha256 = "{r.sha256}"', f"arm_mm = {_rounded(r.arm_mm)}",
                  f"fitted = {'true' if r.fitted else 'false'}"]
        lines += [f"{k} = {_rounded(getattr(r, k))}"
                  for k in ("replay_rms_counts", "pwm_within_2", "linear_rms_counts", "full_rms_counts")]
        for table in ("alone_rms_counts", "share", "without_rms_counts"):
            lines += [f"[{head}.{table}]"] + [f"{n} = {_rounded(v)}" for n, v in getattr(r, table).items()]
    return "\n".join(lines) + "\n"


HEADER = """\
Parameters of the virtual rig (labkit.rig), fitted to the course's measured files, and what
they reach there (the [fidelity] table at the end). Refit (about half a minute on one core):
    labkit rig calibrate --data ../shared/rig-data --out data/rig_params.toml
It starts from the defaults of labkit.rig.RigParams, so it gives these parameters again, to
about eight digits (the last ones vary between machines), and the same figures. To measure
the figures again without refitting (the parameters below stay as they are, byte for byte):
    labkit rig calibrate --data ../shared/rig-data --params data/rig_params.toml --out data/rig_params.toml
@FITTED@
armature_resistance_ohm is assumed (it only sets the scale of torques and inertias)."""


def params_file_text(params: RigParams, fid: Fidelity) -> str:
    """The parameter file of a calibration: header, the ``[rig]`` table and the ``[fidelity]`` table.

    Parameters
    ----------
    params : RigParams
    fid : Fidelity
        The figures of ``params`` (:func:`measure_fidelity`); its runs say which were fitted.

    Returns
    -------
    str
        TOML text, read back by :func:`labkit.rig.load_params` and :func:`fidelity`.
    """
    fitted = [r.file for r in fid.runs.values() if r.fitted]
    held = [r.file for r in fid.runs.values() if not r.fitted]
    note = f"Fitted on ROT225/335/445.M and {' and '.join(fitted)}"
    note += f"; {', '.join(held)} held out for validation." if held else "."
    return params_text(params, HEADER.replace("@FITTED@", note)) + "\n" + fidelity_text(fid)


# ----------------------------------------------------------------------------- reading it back


def _table(doc: Mapping[str, Any], key: str, where: str) -> Mapping[str, Any]:
    value = doc.get(key)
    if not isinstance(value, dict):
        raise LabkitError(f"{where}: expected a table [{key}]")
    return value


def _figure(table: Mapping[str, Any], key: str, where: str) -> float:
    value = table.get(key)
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise LabkitError(f"{where}: expected a number {key} = ..., got {value!r}")
    return float(value)


def _digest(table: Mapping[str, Any], where: str) -> str:
    value = table.get("sha256")
    if not (isinstance(value, str) and len(value) == 64 and all(c in "0123456789abcdef" for c in value)):
        raise LabkitError(f"{where}: expected sha256 = \"<64 hex digits>\", got {value!r}")
    return value


def _switch_figures(table: Mapping[str, Any], key: str, where: str) -> Mapping[str, float]:
    t = _table(table, key, where)
    names = Switches.names()
    if set(t) != set(names):
        raise LabkitError(f"{where}.{key}: expected one figure for each of {', '.join(names)}, got {sorted(t)}")
    return MappingProxyType({n: _figure(t, n, f"{where}.{key}") for n in names})


def fidelity(path: str | Path | None = None) -> Fidelity:
    """The calibration's figures, read from a parameter file's ``[fidelity]`` table.

    Parameters
    ----------
    path : str or Path, optional
        Default: the shipped parameters (:data:`labkit.rig.DEFAULT_PARAMS_PATH`).

    Returns
    -------
    Fidelity

    Raises
    ------
    LabkitError
        A missing or unreadable file, a file without the table (written before the
        calibration wrote figures), or a missing or malformed figure.
    """
    p, doc = read_params_file(path)
    if "fidelity" not in doc:
        raise LabkitError(f"{p}: no [fidelity] table; `labkit rig calibrate --params {p.name} --out ...` writes it")
    top = _table(doc, "fidelity", str(p))
    steps = {}
    for name, t in _table(top, "step_tests", f"{p}: fidelity").items():
        where = f"{p}: fidelity.step_tests.{name}"
        if not isinstance(t, dict):
            raise LabkitError(f"{where}: expected a table")
        steps[name] = StepTestFigures(name, _digest(t, where), *(_figure(t, k, where) for k in (
            "arm_mm", "drive_pct", "whole_pct", "first_50ms_pct")))
    runs = {}
    for name, t in _table(top, "runs", f"{p}: fidelity").items():
        where = f"{p}: fidelity.runs.{name}"
        if not isinstance(t, dict):
            raise LabkitError(f"{where}: expected a table")
        if not isinstance(t.get("fitted"), bool):
            raise LabkitError(f"{where}: expected fitted = true or false, got {t.get('fitted')!r}")
        runs[name] = RunFigures(
            name, _digest(t, where), _figure(t, "arm_mm", where), t["fitted"],
            *(_figure(t, k, where) for k in ("replay_rms_counts", "pwm_within_2", "linear_rms_counts",
                                             "full_rms_counts")),
            *(_switch_figures(t, k, where) for k in ("alone_rms_counts", "share", "without_rms_counts")),
        )
    return Fidelity(MappingProxyType(steps), MappingProxyType(runs), p)
