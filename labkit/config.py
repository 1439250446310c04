"""A student's lab in one file: ``data/lab.toml``.

The file has three sections. ``[design]`` holds the assigned sample time, time
constant and gear ratio, and the plant: either ``step_file``, the step test to fit
(with ``fit``, ``"graphical"`` by default, or ``"lsq"``), or the plant's ``A``
(counts/s per volt) and ``B`` (s) given directly, as the report did after reading
them off its plot. With ``A`` and ``B`` a ``step_file`` may still be named (the
book plots it), but ``fit`` may not. Two keys are optional: ``arm_mm``, the arm the
design is made for (else :class:`labkit.lab.Lab` works it out: see
:attr:`labkit.lab.Lab.design_arm`), and ``setpoint_file``, the set-point profile the
lab's runs follow, one value per sample as the rig software reads it (default: the
shipped ``INPUT.TXT``, :data:`SHIPPED_PROFILE`). ``[part_a]`` and ``[part_b]`` name the
closed-loop run of each part and its arm length; ``step_file`` there is the step
test of that part's arm (optional in ``[part_a]``, where it defaults to the
design's).

Every section's keys are declared once, in :mod:`labkit.keys` (:data:`DESIGN_KEYS` is
its ``[design]`` keys): the lab file, ``Lab.load(...)`` and ``lab.with_values(...)`` take
the same names (``T`` is another name for ``sample_time``) and check them the same way
(:func:`change_design`).

An optional ``[student]`` section names who hands the report in, for the title page
of the hand-in (``make pdf``): ``name``, ``student_number``, ``group``, ``bench`` and
``date``, each a string (``date`` may also be a TOML date, ``2026-05-14``); what it
leaves out is left off the title page.

The run files may be missing: a lab is designed before it is run. A ``run_file`` may be
left out of ``[part_a]`` and ``[part_b]`` (the run is not recorded yet), or name a file that
is not there yet; the path is kept, :class:`labkit.lab.Lab` warns about a named file that is
not there (:attr:`labkit.lab.Part.state` ``"file missing"``), and
:meth:`PartConfig.existing_run_file` names the file and its key when something needs the run.
Every other named file must exist.

Paths are relative to the folder of the file, or absolute. The environment
variable ``LABKIT_CONFIG`` points to another file. The shipped file
(:data:`SHIPPED_LAB_TOML`, written by :func:`labkit.rig.make_data`) shows the keys.
"""

from __future__ import annotations

import dataclasses
import datetime
import importlib.util
import os
import math
import tomllib
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType

from labkit.errors import LabkitError, positive
from labkit.keys import DESIGN_KEYS, FIT_METHODS, PART_KEYS, SECTIONS, STUDENT_KEYS, LabKey, key_text

__all__ = ["DESIGN_KEYS", "DEFAULT_LAB", "SHIPPED_LAB_TOML", "SHIPPED_PROFILE", "DesignConfig", "LabConfig", "PartConfig", "StudentConfig", "change_design", "config_path", "design_key", "lab_text", "load_lab"]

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

#: The folder of the shipped files, the package data ``labkit.shipped`` (``data/`` in the project), found by
#: the import system (importlib.resources would import zipfile and tempfile for it, a tenth of the command
#: line's start-up); resolved, as the lab file's paths are, so that the book names both alike.
SHIPPED_DIR = Path(importlib.util.find_spec("labkit.shipped").submodule_search_locations[0]).resolve()
#: The shipped lab file (virtual-rig data, package data ``labkit.shipped``), used when nothing else is named.
DEFAULT_LAB = SHIPPED_DIR / "lab.toml"
#: The shipped set-point profile (the course's INPUT.TXT levels), the default ``[design] setpoint_file``.
SHIPPED_PROFILE = SHIPPED_DIR / "INPUT.TXT"


_BY_NAME = {name: k for k in DESIGN_KEYS for name in (k.key, *k.aliases)}


def design_key(name: str) -> LabKey:
    """The [design] key called ``name`` (its lab.toml name or an alias such as ``T``).

    Parameters
    ----------
    name : str

    Returns
    -------
    labkit.keys.LabKey

    Raises
    ------
    LabkitError
        An unknown name; the message lists the known ones.
    """
    try:
        return _BY_NAME[name]
    except KeyError:
        raise LabkitError(f"unknown value {name!r}; expected one of {', '.join(_BY_NAME)}") from None


#: The [part_a]/[part_b] keys and the type each value must have (their checks: :func:`_value`).
_PART_KEYS = {k.key: float if k.kind == "number" else str for k in PART_KEYS}
#: The optional [student] section's keys, in the order the title page lists them.
_STUDENT_KEYS = tuple(k.key for k in STUDENT_KEYS)
#: The keys each required section must give.
_REQUIRED = {section: {k.key for k in keys if section in k.required_in}
             for section, keys in SECTIONS.items() if section != "student"}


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
    arm_mm : float or None
        The arm the design is made for, mm, when the file says (None: see
        :attr:`labkit.lab.Lab.design_arm`).
    setpoint_file : Path or None
        The set-point profile the lab's runs follow (absolute); None: the shipped
        :data:`SHIPPED_PROFILE`.
    """

    step_file: Path | None
    sample_time_s: float
    tau_s: float
    gear_ratio: float
    fit: str = "graphical"
    A_counts_per_s_per_V: float | None = None
    B_s: float | None = None
    arm_mm: float | None = None
    setpoint_file: Path | None = None


@dataclass(frozen=True)
class PartConfig:
    """A Part A or Part B section.

    Attributes
    ----------
    run_file : Path or None
        Logged closed-loop run (absolute); None when the section names none (the run is
        not recorded yet). It may not exist yet: read it through :meth:`existing_run_file`.
    step_file : Path or None
        Step test of this part's arm (None: the design's step test).
    arm_mm : float
        Arm length, mm.
    section : str
        ``"part_a"`` or ``"part_b"``, for messages.
    lab_path : Path
        The lab file the section came from, for messages.
    """

    run_file: Path | None
    step_file: Path | None
    arm_mm: float
    section: str
    lab_path: Path

    @property
    def run_named(self) -> bool:
        """The section names a run file (it may not exist yet)."""
        return self.run_file is not None

    @property
    def run_exists(self) -> bool:
        """The section names a run file and it is there."""
        return self.run_file is not None and self.run_file.is_file()

    def existing_run_file(self) -> Path:
        """The run file, checked to exist.

        Returns
        -------
        Path

        Raises
        ------
        LabkitError
            The run has not been recorded yet: the message names the file and the
            lab file's key (or says the section names none).
        """
        if self.run_file is None:
            raise LabkitError(f"{self.lab_path}: [{self.section}] names no run_file; record the run and name it there")
        if not self.run_file.is_file():
            raise LabkitError(
                f"{self.lab_path}: {key_text(self.section, 'run_file')}: no such file ({self.run_file});"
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
    text : str or None
        The file's text as it was read (None for a lab given by its values alone); not compared: two
        lab files that differ only in their comments or spacing are one lab.
    """

    path: Path
    design: DesignConfig
    part_a: PartConfig
    part_b: PartConfig
    student: StudentConfig = StudentConfig()
    text: str | None = field(default=None, compare=False, repr=False)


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
    where = f"{file}: {key_text(section, key)}"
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
        raise LabkitError(f"{file}: {key_text(section, key)} = {name!r}: no such file ({path})")
    return path


def _section(file: Path, doc: dict, section: str) -> dict[str, object]:
    table = doc.get(section)
    if not isinstance(table, dict):
        raise LabkitError(f"{file}: missing section [{section}]")
    allowed = {k.key: k for k in DESIGN_KEYS} if section == "design" else _PART_KEYS
    unknown = sorted(set(table) - set(allowed))
    if unknown:
        raise LabkitError(
            f"{file}: [{section}] unknown key {unknown[0]!r}; expected one of {', '.join(sorted(allowed))}"
        )
    missing = sorted(_REQUIRED[section] - set(table))
    if missing:
        raise LabkitError(f"{file}: [{section}] missing key {missing[0]!r}")
    if section == "design":
        return dict(table)  # checked by _design, as values changed in code are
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


def _design_value(k: LabKey, raw: object, where: str, folder: Path, eq: str = " = ") -> object:
    """One [design] value checked as its key's kind says; ``where`` names it in the message."""
    if k.kind == "number":
        if isinstance(raw, bool) or not isinstance(raw, (int, float)):
            raise LabkitError(f"{where}: expected a number, got {raw!r}")
        return positive(where, raw)
    if not isinstance(raw, (str, os.PathLike)) or not str(raw).strip():
        raise LabkitError(f"{where}: expected a non-empty string, got {raw!r}")
    if k.kind == "fit":
        if raw not in FIT_METHODS:
            raise LabkitError(f"{where}{eq}{raw!r}: expected one of {', '.join(FIT_METHODS)}")
        return raw
    path = Path(raw).expanduser()
    path = (path if path.is_absolute() else folder / path).resolve()
    if not path.is_file():
        raise LabkitError(f"{where}{eq}{str(raw)!r}: no such file ({path})")
    return path


#: The lab file's [design] key that holds each field of :class:`DesignConfig` (as :mod:`labkit.keys` declares it).
_KEY_OF_FIELD = MappingProxyType({k.field: k.key for k in DESIGN_KEYS})


@dataclass(frozen=True)
class PlantKeys:
    """How a source of design values names the plant's, in the messages of :func:`check_plant_source`.

    The defaults are the lab file's: the [design] keys that hold the plant's fields of
    :class:`DesignConfig`, as :mod:`labkit.keys` declares them.

    Attributes
    ----------
    A, B, step_file, fit : str
        The names of the plant gain, its time constant, the step test to fit and the fit
        (the lab file's keys; the command line's options).
    assign : str
        What stands between a name and its value (``" = "`` in the lab file, ``" "`` on the command line).
    missing : str
        The words for a plant that is not given (``"missing key 'step_file'"``).
    """

    A: str = _KEY_OF_FIELD["A_counts_per_s_per_V"]
    B: str = _KEY_OF_FIELD["B_s"]
    step_file: str = _KEY_OF_FIELD["step_file"]
    fit: str = _KEY_OF_FIELD["fit"]
    assign: str = " = "
    missing: str = f"missing key {_KEY_OF_FIELD['step_file']!r}"


def check_plant_source(where: str, *, A: object, B: object, step_file: object, fit: str | None,
                       keys: PlantKeys = PlantKeys(), required: bool = True, step_file_beside_plant: bool = True) -> None:
    """The rule that the plant comes from one source: A and B given together, or a step test to fit.

    The lab file and values changed in code (:func:`change_design`) are checked by it, and the
    command line's options (with their names in ``keys``).

    Parameters
    ----------
    where : str
        What the message starts with (``"lab.toml: [design] "``).
    A, B, step_file : object or None
        The values given (None: not given).
    fit : str or None
        The fit asked for (None: not asked for).
    keys : PlantKeys
        How the source names them (the lab file's keys by default).
    required : bool
        A source that gives no plant at all is a mistake (False: the plant comes from elsewhere).
    step_file_beside_plant : bool
        A step test may be named beside a given A and B (the lab file's design sets them against it).

    Raises
    ------
    LabkitError
        A without B (or B without A), a fit asked for with A and B given, a step test beside
        them where none may be, or (``required``) no plant at all.
    """
    A_and_B = f"{keys.A} and {keys.B}"
    if (A is None) != (B is None):
        raise LabkitError(f"{where}{A_and_B} go together: give both (the plant, as read off a step test),"
                          f" or neither and a {keys.step_file} to fit")
    if A is not None and step_file is not None and not step_file_beside_plant:
        raise LabkitError(f"{where}{keys.step_file} and {keys.A}/{keys.B} both give the plant: give a step test to"
                          f" fit, or {A_and_B}")
    if A is not None and fit is not None:
        raise LabkitError(f"{where}{keys.fit}{keys.assign}{fit!r} cannot be used with {A_and_B}: the plant is given,"
                          f" nothing is fitted; remove {keys.fit} (or {A_and_B})")
    if required and A is None and step_file is None:
        raise LabkitError(f"{where}{keys.missing} (or give the plant as {A_and_B})")


__all__ += ["PlantKeys", "check_plant_source"]


def _checked_design(d: DesignConfig, where: str, fit_given: bool) -> DesignConfig:
    """The checks across [design]'s keys, the same for the file and for values changed in code."""
    check_plant_source(where, A=d.A_counts_per_s_per_V, B=d.B_s, step_file=d.step_file, fit=d.fit if fit_given else None)
    return d


def _design(file: Path, d: dict[str, object]) -> DesignConfig:
    values = {k.field: _design_value(k, d[k.key], f"{file}: {key_text('design', k.key)}", file.parent)
              for k in DESIGN_KEYS if k.key in d}
    return _checked_design(DesignConfig(**{"step_file": None, **values}), f"{file}: [design] ", "fit" in d)


def change_design(design: DesignConfig, changes: dict[str, object], where: str = "Lab.load") -> DesignConfig:
    """The design section with values changed in code, checked as lab.toml's values are.

    Parameters
    ----------
    design : DesignConfig
        The values to start from (a lab file's).
    changes : dict
        [design] keys (:data:`DESIGN_KEYS`, or an alias such as ``T``) and their new
        values; a relative path is taken from the working folder.
    where : str
        What made the change, for messages (``"Lab.load"``, ``"with_values"``).

    Returns
    -------
    DesignConfig

    Raises
    ------
    LabkitError
        An unknown name, a name given twice (``T`` and ``sample_time``), an impossible
        value, or a design that the lab file's checks refuse.
    """
    new: dict[str, object] = {}
    named: dict[str, str] = {}
    for name, raw in changes.items():
        try:
            k = design_key(name)
        except LabkitError as exc:
            raise LabkitError(f"{where}: {exc}") from None
        if k.field in new:
            raise LabkitError(f"{where}: {named[k.field]} and {name} are one value; give it once")
        named[k.field] = name
        new[k.field] = _design_value(k, raw, f"{where}: {name}", Path.cwd(), eq="=")
    fit_given = "fit" in new
    return _checked_design(dataclasses.replace(design, **new), f"{where}: ", fit_given)


def _toml_string(text: str) -> str:
    """``text`` as a TOML basic string (quotes, backslashes and control characters escaped)."""
    escaped = {'"': '\\"', "\\": "\\\\", "\b": "\\b", "\t": "\\t", "\n": "\\n", "\f": "\\f", "\r": "\\r"}
    return '"' + "".join(escaped.get(c, f"\\u{ord(c):04X}" if ord(c) < 0x20 or ord(c) == 0x7F else c)
                         for c in text) + '"'


def _toml_value(where: str, value: object) -> str:
    if isinstance(value, bool):
        raise LabkitError(f"{where}: expected a number, a string, a path or a date, got {value!r}")
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        return repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
    if isinstance(value, (str, os.PathLike)):
        return _toml_string(os.fspath(value))
    if isinstance(value, datetime.date) and not isinstance(value, datetime.datetime):
        return value.isoformat()
    raise LabkitError(f"{where}: expected a number, a string, a path or a date, got {value!r}")


def lab_text(*, comment: str = "", **sections: Mapping[str, object] | None) -> str:
    """The text of a lab file with the given sections: the one writer of lab files.

    Parameters
    ----------
    comment : str, optional
        A comment written first (each of its lines as a ``#`` line).
    **sections : mapping of str to value, or None
        ``design``, ``part_a``, ``part_b``, ``student`` (:data:`labkit.keys.SECTIONS`): each its
        keys (their lab.toml names, not aliases) and values, written in the declaration's order, with
        the key's unit as a comment. A number is written exactly (an int as it is, a float as its
        ``repr``), a string or a path as a quoted TOML string, a date as a TOML date; a value None
        leaves its key out, a section None or not given leaves it out (an empty mapping writes the
        section's header alone). The values are not checked: :func:`load_lab` checks them.

    Returns
    -------
    str

    Raises
    ------
    LabkitError
        An unknown section or key (the message names it and lists the known ones), or a value
        of another type (a bool, a list ...).
    """
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    for section in sections:
        if section not in SECTIONS:
            raise LabkitError(f"lab_text: unknown section [{section}]; expected one of {', '.join(SECTIONS)}")
    for section, declared in SECTIONS.items():
        values = sections.get(section)
        if values is None:
            continue
        by_key = {k.key: k for k in declared}
        unknown = [key for key in values if key not in by_key]
        if unknown:
            raise LabkitError(f"lab_text: [{section}] unknown key {unknown[0]!r}; expected one of {', '.join(by_key)}")
        if lines:
            lines.append("")
        lines.append(f"[{section}]")
        for k in declared:
            if values.get(k.key) is not None:
                text = _toml_value(f"lab_text: {key_text(section, k.key)}", values[k.key])
                unit = f"  # {k.unit}" if k.unit and isinstance(values[k.key], (int, float)) else ""
                lines.append(f"{k.key} = {text}{unit}")
    return "\n".join(lines) + "\n"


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
        text = file.read_text(encoding="utf-8")
        doc = tomllib.loads(text)
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exc:
        raise LabkitError(f"{file}: not a valid TOML file ({exc})") from None
    unknown = sorted(set(doc) - set(SECTIONS))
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
                run_file=_path(file, p["run_file"]) if "run_file" in p else None,
                step_file=_file(file, section, "step_file", p["step_file"]) if "step_file" in p else None,
                arm_mm=p["arm_mm"],
                section=section,
                lab_path=file,
            )
        )
    return LabConfig(path=file, design=design, part_a=parts[0], part_b=parts[1], student=_student(file, doc),
                     text=text)
