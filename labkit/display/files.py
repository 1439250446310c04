"""The lab's files (chapter 0), the rig's scales, and the lab file and its commands (chapter 9)."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from labkit.display.numbers import Number, Text, and_list, number
from labkit.display.tables import Block, Table, listing, table

__all__ = [
    "path",
    "Scales",
    "scales",
    "files_table",
    "data_origin",
    "lab_file",
    "commands",
]


def _project_folder() -> Path | None:
    """The book's project folder: the nearest folder at or above the working one that holds _toc.yml."""
    here = Path.cwd().resolve()
    return next((f for f in (here, *here.parents) if (f / "_toc.yml").is_file()), None)


def path(p: Any) -> Text:
    """A file as the book names it: relative to the project folder when it is inside it, else absolute.

    The project folder is the nearest folder at or above the working folder that holds
    ``_toc.yml`` (a chapter runs in ``book/``, so that is the book's own folder).

    Parameters
    ----------
    p : path-like

    Returns
    -------
    Text
        ``data/lab.toml``, or ``/tmp/lab.toml`` for a file elsewhere.
    """
    full = Path(p).expanduser().resolve()
    root = _project_folder()
    if root is not None and full.is_relative_to(root):
        return Text(full.relative_to(root).as_posix())
    return Text(str(full))


@dataclass(frozen=True)
class Scales:
    """The rig's fixed scales (:mod:`labkit.units`), each a :class:`Number`.

    Attributes
    ----------
    counts_per_rev : Number
        Encoder counts per revolution, on the motor shaft and on the output shaft alike.
    pwm_full, volts_full : Number
        Full scale of the amplifier: this many PWM units are this many volts.
    pwm_limit : Number
        Where the rig software clips its output, PWM units.
    step_pwm, step_volts : Number
        The step tests' drive in PWM units, and in volts at the amplifier's scale.
    report_volts : Number
        The volts the report takes that drive to be (full scale).
    drive_gap : Number
        How much larger A is when divided by ``step_volts`` instead of ``report_volts``, %.
    rig_factor : Number
        The rig software multiplies the position error by this times K.
    """

    counts_per_rev: Number
    pwm_full: Number
    volts_full: Number
    pwm_limit: Number
    step_pwm: Number
    step_volts: Number
    report_volts: Number
    drive_gap: Number
    rig_factor: Number


def scales() -> Scales:
    """The rig's fixed scales, written as the book writes them.

    Returns
    -------
    Scales
    """
    from labkit import units

    full_pwm = units.PWM_PER_VOLT * units.REPORT_DRIVE_VOLTS
    return Scales(
        counts_per_rev=number(units.COUNTS_PER_REV, "counts_per_rev"),
        pwm_full=number(full_pwm, "pwm"),
        volts_full=number(full_pwm * units.VOLTS_PER_PWM, "drive_volts"),
        pwm_limit=number(units.PWM_LIMIT, "pwm"),
        step_pwm=number(units.STEP_DRIVE_PWM, "pwm"),
        step_volts=number(units.STEP_DRIVE_VOLTS, "drive_volts"),
        report_volts=number(units.REPORT_DRIVE_VOLTS, "drive_volts"),
        drive_gap=number(100.0 * (units.REPORT_DRIVE_VOLTS / units.STEP_DRIVE_VOLTS - 1.0), "percent"),
        rig_factor=number(units.RIG_GAIN_FACTOR, sig=None, decimals=0),
    )


_KIND_NAMES = {"step": "step test", "run": "closed-loop run"}


def files_table(lab: Any) -> Table:
    """The data files a lab names: role, file, kind, rows, sample time, and whether it is a shipped virtual-rig file.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Table
        A run not recorded yet shows as such, with dashes.
    """
    from labkit.lab import lab_files

    rows = []
    for f in lab_files(lab):
        if not f.exists:
            rows.append((f.role, path(f.path), "not recorded yet", None, None, None))
            continue
        rows.append((f.role, path(f.path), _KIND_NAMES[f.kind], f.rows, number(f.sample_time_s, "T"),
                     "yes" if f.virtual else "no"))
    return table(("role", "file", "kind", "rows", "sample time (ms)", "shipped virtual-rig file"), rows)


def data_origin(lab: Any) -> Text:
    """Which of a lab's files are the virtual rig's shipped files (the model's output), in one or two sentences.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Text
    """
    from labkit.lab import lab_files

    files = lab_files(lab)
    if not files:
        return Text("This lab names no data files.")
    virtual = [f.role for f in files if f.exists and f.virtual]
    other = [f.role for f in files if f.exists and not f.virtual]
    missing = [f.role for f in files if not f.exists]

    def be(items: list[str]) -> str:
        return "is" if len(items) == 1 else "are"

    virtual, other, missing = ([f"the {r}" for r in roles] for roles in (virtual, other, missing))
    if virtual and not other:
        what = "Every file this lab names" + (" that exists" if missing else "")
        out = (f"{what} is one of the virtual rig's shipped files: its step tests and runs are the model's "
               "output, not measurements.")
    elif other and not virtual:
        out = "None of the files this lab names is one of the virtual rig's shipped files."
    elif virtual:
        out = (f"Of the files this lab names, {and_list(virtual)} {be(virtual)} the virtual rig's shipped files "
               f"(the model's output, not measurements); {and_list(other)} {be(other)} not.")
    else:
        out = ""
    if missing:
        late = f"{and_list(missing)} {be(missing)} not recorded yet."
        out += " " + late[0].upper() + late[1:]
    return Text(out.strip())


#: How each design value changed in code is written (its lab.toml key → format kind).
_KEY_KINDS = MappingProxyType({"sample_time": "T", "tau": "tau", "gear_ratio": "gear", "A": "A", "B": "B", "arm_mm": "arm"})


def _changed_words(key: str, value: Any) -> str:
    if key in _KEY_KINDS:
        return f"{key} = {number(value, _KEY_KINDS[key])}"
    return f"{key} = {getattr(value, 'name', value)}"


def lab_file(lab: Any) -> Block:
    """The lab file a lab was loaded from, as it reads, and the values changed in code.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Block
        A TOML listing, followed by a line naming what ``Lab.load(...)`` or
        ``with_values(...)`` changed (nothing when the file is used as it is).
    """
    from labkit.lab import changed_in_code

    if lab.config.path is None:
        return Block("This lab was given by its values alone (`Lab.from_values`): it has no lab file.")
    block = listing(lab.config.path.read_text(encoding="utf-8"), "toml").markdown
    changes = changed_in_code(lab)
    if changes:
        words = "; ".join(_changed_words(k, v) for k, v in changes.items())
        block += f"\n\nChanged in code, not in the file: {words}."
    return Block(block)


#: Command lines longer than this are continued on the next line (with a backslash).
_LINE = 78


#: The command-line option of each design value changed in code.
_OPTIONS = MappingProxyType({"sample_time": "--sample-time", "tau": "--tau", "gear_ratio": "--gear-ratio",
                             "fit": "--fit", "A": "--A", "B": "--B"})


def commands(lab: Any) -> Block:
    """The command lines that give this lab's design and check its runs, with its own paths.

    Values changed in code become options, which override the lab file's.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    Block
        ``labkit design --config ...`` and ``labkit verify-run RUN --config ...`` for each
        Part, as a listing.
    """
    import shlex

    from labkit.lab import changed_in_code

    if lab.config.path is None:
        from labkit.errors import LabkitError

        raise LabkitError("a lab given by its values alone (Lab.from_values) has no lab file for --config")
    changes = changed_in_code(lab)
    options = [("--config", str(lab.config.path))]
    for key, value in changes.items():
        if key in _OPTIONS:
            options.append((_OPTIONS[key], format(value, ".10g") if isinstance(value, float) else str(value)))
    step = changes.get("step_file") if not lab.plant_given else None
    lines = [(["labkit", "design", *([str(step)] if step else [])], options)]
    for part in (lab.config.part_a, lab.config.part_b):
        lines.append((["labkit", "verify-run", str(part.run_file)],
                      ([("--step-file", str(step))] if step else []) + options))

    def command(words: list[str], pairs: list[tuple[str, str]]) -> str:
        pieces = [shlex.join(words)] + [shlex.join(pair) for pair in pairs]
        one = " ".join(pieces)
        return one if len(one) <= _LINE else " \\\n    ".join(pieces)

    return listing("\n".join(command(words, pairs) for words, pairs in lines), "console")

