"""A student's lab in one file: ``data/lab.toml``.

The file has three sections. ``[design]`` holds the assigned sample time, time
constant and gear ratio, and the plant: either ``step_file``, the step test to fit
(with ``fit``, ``"graphical"`` by default, or ``"lsq"``), or the plant's ``A``
(counts/s per volt) and ``B`` (s) given directly, as the report did after reading
them off its plot. With ``A`` and ``B`` a ``step_file`` may still be named (the
book plots it), but ``fit`` may not. ``[part_a]`` and ``[part_b]`` name the
closed-loop run of each part and its arm length; ``step_file`` there is the step
test of that part's arm (optional in ``[part_a]``, where it defaults to the
design's).

An optional ``[student]`` section names who hands the report in, for the title page
of the hand-in (``make pdf``): ``name``, ``student_number``, ``group``, ``bench`` and
``date``, each a string (``date`` may also be a TOML date, ``2026-05-14``); what it
leaves out is left off the title page.

The run files may be missing: a lab is designed before it is run. The paths are
kept, and :meth:`PartConfig.existing_run_file` names the file and its key when
something needs the run. Every other named file must exist.

Paths are relative to the folder of the file, or absolute. The environment
variable ``LABKIT_CONFIG`` points to another file. The shipped file
(:data:`SHIPPED_LAB_TOML`, written by :func:`labkit.rig.make_data`) shows the keys.
"""

from __future__ import annotations

import datetime
import os
import tomllib
from importlib import resources
from dataclasses import dataclass
from pathlib import Path

from labkit.errors import LabkitError, positive
from labkit.fit import FIT_METHODS

#: The shipped data/lab.toml, pointing at the virtual rig's files.
SHIPPED_LAB_TOML = """\
# The student's lab in one file (see labkit.config). These files were made by the
# virtual rig (labkit.rig.make_data); put your own files here and point the keys at them.
[design]
step_file = "ROT445.M"
sample_time = 0.008   # s
tau = 0.041           # s
gear_ratio = 38.4
fit = "graphical"     # or "lsq"

[part_a]
run_file = "A_VIRTUAL.M"
arm_mm = 445

[part_b]
run_file = "B_VIRTUAL.M"
step_file = "ROT335.M"
arm_mm = 335
"""

#: The shipped lab file (virtual-rig data, package data ``labkit.shipped``), used when nothing else is named.
DEFAULT_LAB = Path(str(resources.files("labkit.shipped") / "lab.toml"))

_DESIGN_KEYS = {
    "step_file": str, "sample_time": float, "tau": float, "gear_ratio": float, "fit": str, "A": float, "B": float,
}
_PART_KEYS = {"run_file": str, "step_file": str, "arm_mm": float}
#: The optional [student] section's keys, in the order the title page lists them.
_STUDENT_KEYS = ("name", "student_number", "group", "bench", "date")
_REQUIRED = {
    "design": {"sample_time", "tau", "gear_ratio"},
    "part_a": {"run_file", "arm_mm"},
    "part_b": {"run_file", "step_file", "arm_mm"},
}


@dataclass(frozen=True)
class DesignConfig:
    """The design section.

    Attributes
    ----------
    step_file : Path or None
        Step test (absolute): the plant is fitted to it unless ``A`` and ``B`` are
        given; None when the file gives ``A`` and ``B`` and names no step test.
    sample_time_s : float
        Control period T, s.
    tau_s : float
        Desired inner-loop time constant, s.
    gear_ratio : float
        Motor turns per output turn.
    fit : str
        ``"graphical"`` or ``"lsq"``: how a step test is fitted.
    A_counts_per_s_per_V : float or None
        Plant gain A given in the file, counts/s per volt (None: fit ``step_file``).
    B_s : float or None
        Plant time constant B given in the file, s (None: fit ``step_file``).
    """

    step_file: Path | None
    sample_time_s: float
    tau_s: float
    gear_ratio: float
    fit: str = "graphical"
    A_counts_per_s_per_V: float | None = None
    B_s: float | None = None


@dataclass(frozen=True)
class PartConfig:
    """A Part A or Part B section.

    Attributes
    ----------
    run_file : Path
        Logged closed-loop run (absolute). It may not exist yet: read it through
        :meth:`existing_run_file`.
    step_file : Path or None
        Step test of this part's arm (None: the design's step test).
    arm_mm : float
        Arm length, mm.
    section : str
        ``"part_a"`` or ``"part_b"``, for messages.
    lab_path : Path
        The lab file the section came from, for messages.
    """

    run_file: Path
    step_file: Path | None
    arm_mm: float
    section: str
    lab_path: Path

    def existing_run_file(self) -> Path:
        """The run file, checked to exist.

        Returns
        -------
        Path

        Raises
        ------
        LabkitError
            The run has not been recorded yet: the message names the file and the
            lab file's key.
        """
        if not self.run_file.is_file():
            raise LabkitError(
                f"{self.lab_path}: [{self.section}] run_file: no such file ({self.run_file});"
                " record the run, or point the key at it"
            )
        return self.run_file


@dataclass(frozen=True)
class StudentConfig:
    """The optional ``[student]`` section: who hands the report in (its title page).

    Attributes
    ----------
    name, student_number, group, bench, date : str or None
        As the lab file writes them; None for a key it leaves out (``date`` as
        ``YYYY-MM-DD`` when given as a TOML date).
    """

    name: str | None = None
    student_number: str | None = None
    group: str | None = None
    bench: str | None = None
    date: str | None = None


@dataclass(frozen=True)
class LabConfig:
    """A whole lab file.

    Attributes
    ----------
    path : Path
        The lab file (absolute).
    design : DesignConfig
    part_a, part_b : PartConfig
    student : StudentConfig
        The ``[student]`` section (every field None without one).
    """

    path: Path
    design: DesignConfig
    part_a: PartConfig
    part_b: PartConfig
    student: StudentConfig = StudentConfig()


def config_path(path: str | os.PathLike | None = None) -> Path:
    """The lab file to use: ``path``, else ``$LABKIT_CONFIG``, else ``data/lab.toml``.

    Parameters
    ----------
    path : path-like, optional
        An explicit lab file.

    Returns
    -------
    Path
    """
    if path is not None:
        return Path(path)
    env = os.environ.get("LABKIT_CONFIG")
    return Path(env) if env else DEFAULT_LAB


def _value(file: Path, section: str, key: str, raw: object, kind: type) -> object:
    where = f"{file}: [{section}] {key}"
    if kind is str:
        if not isinstance(raw, str) or not raw.strip():
            raise LabkitError(f"{where}: expected a non-empty string, got {raw!r}")
        return raw
    if isinstance(raw, bool) or not isinstance(raw, (int, float)):
        raise LabkitError(f"{where}: expected a number, got {raw!r}")
    return positive(where, raw)


def _path(file: Path, name: str) -> Path:
    path = Path(name)
    return (path if path.is_absolute() else file.parent / path).resolve()


def _file(file: Path, section: str, key: str, name: str) -> Path:
    path = _path(file, name)
    if not path.is_file():
        raise LabkitError(f"{file}: [{section}] {key} = {name!r}: no such file ({path})")
    return path


def _section(file: Path, doc: dict, section: str) -> dict[str, object]:
    table = doc.get(section)
    if not isinstance(table, dict):
        raise LabkitError(f"{file}: missing section [{section}]")
    allowed = _DESIGN_KEYS if section == "design" else _PART_KEYS
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise LabkitError(
            f"{file}: [{section}] unknown key {unknown[0]!r}; expected one of {', '.join(sorted(allowed))}"
        )
    missing = sorted(_REQUIRED[section] - set(table))
    if missing:
        raise LabkitError(f"{file}: [{section}] missing key {missing[0]!r}")
    return {key: _value(file, section, key, raw, allowed[key]) for key, raw in table.items()}


def _student(file: Path, doc: dict) -> StudentConfig:
    table = doc.get("student", {})
    if not isinstance(table, dict):
        raise LabkitError(f"{file}: [student] must be a table of {', '.join(_STUDENT_KEYS)}")
    unknown = sorted(set(table) - set(_STUDENT_KEYS))
    if unknown:
        raise LabkitError(f"{file}: [student] unknown key {unknown[0]!r}; expected one of {', '.join(_STUDENT_KEYS)}")
    raw = {k: v.isoformat() if k == "date" and isinstance(v, datetime.date) else v for k, v in table.items()}
    return StudentConfig(**{k: _value(file, "student", k, v, str) for k, v in raw.items()})


def _design(file: Path, d: dict[str, object]) -> DesignConfig:
    given = ("A" in d) + ("B" in d)
    if given == 1:
        raise LabkitError(
            f"{file}: [design] A and B go together: give both (the plant, as read off a step test),"
            " or neither and a step_file to fit"
        )
    if given and "fit" in d:
        raise LabkitError(
            f"{file}: [design] fit = {d['fit']!r} cannot be used with A and B: the plant is given,"
            " nothing is fitted; remove fit (or A and B)"
        )
    if not given and "step_file" not in d:
        raise LabkitError(f"{file}: [design] missing key 'step_file' (or give the plant as A and B)")
    fit = d.get("fit", "graphical")
    if fit not in FIT_METHODS:
        raise LabkitError(f"{file}: [design] fit = {fit!r}; expected one of {', '.join(FIT_METHODS)}")
    return DesignConfig(
        step_file=_file(file, "design", "step_file", d["step_file"]) if "step_file" in d else None,
        sample_time_s=d["sample_time"],
        tau_s=d["tau"],
        gear_ratio=d["gear_ratio"],
        fit=fit,
        A_counts_per_s_per_V=d.get("A"),
        B_s=d.get("B"),
    )


def load_lab(path: str | os.PathLike | None = None) -> LabConfig:
    """Read a lab file (see the module docstring for its keys).

    Parameters
    ----------
    path : path-like, optional
        The lab file; default ``$LABKIT_CONFIG`` or the shipped ``data/lab.toml``.

    Returns
    -------
    LabConfig

    Raises
    ------
    LabkitError
        For a missing or malformed file, unknown or missing keys, bad values, a
        plant given twice or half, or step tests that do not exist.
    """
    file = config_path(path).resolve()
    if not file.is_file():
        raise LabkitError(f"{file}: no such lab file")
    try:
        doc = tomllib.loads(file.read_text(encoding="utf-8"))
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise LabkitError(f"{file}: not a valid TOML file ({exc})") from None
    unknown = sorted(set(doc) - set(_REQUIRED) - {"student"})
    if unknown:
        raise LabkitError(
            f"{file}: unknown section [{unknown[0]}]; expected [design], [part_a], [part_b] (and optionally [student])"
        )
    design = _design(file, _section(file, doc, "design"))
    parts = []
    for section in ("part_a", "part_b"):
        p = _section(file, doc, section)
        parts.append(
            PartConfig(
                run_file=_path(file, p["run_file"]),
                step_file=_file(file, section, "step_file", p["step_file"]) if "step_file" in p else None,
                arm_mm=p["arm_mm"],
                section=section,
                lab_path=file,
            )
        )
    return LabConfig(path=file, design=design, part_a=parts[0], part_b=parts[1], student=_student(file, doc))
