"""The lab's files (chapter 0), the rig's scales, and the lab file and its commands (chapter 9)."""

from __future__ import annotations

import shlex
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import MappingProxyType
from typing import Any

from labkit import units
from labkit.display.numbers import Number, Text, number
from labkit.display.tables import Block, Table, listing, table
from labkit.errors import LabkitError
from labkit.keys import DESIGN_KEYS

__all__ = [
    "path",
    "Scales",
    "scales",
    "files_table",
    "lab_file",
    "changed_values",
    "commands",
    "LINE_CHARACTERS",
]


def path(p: Any, root: Path | None) -> Text:
    """A file as the book names it: relative to the project folder when it is inside it, else as it is.

    Parameters
    ----------
    p : path-like
        The file, absolute and resolved as the lab gives its files (``lab.config.path``,
        ``part.config.run_file``).
    root : Path or None
        The project folder, resolved (:attr:`labkit.lab.Lab.project_folder`); None outside a
        book: every file is named by its absolute path.

    Returns
    -------
    Text
        ``data/lab.toml``, or ``/tmp/lab.toml`` for a file outside ``root``.
    """
    full = Path(p)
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


def files_table(files: Sequence[Any], root: Path | None) -> Table:
    """The data files a lab names: role, file, kind, rows, sample time, virtual?

    Parameters
    ----------
    files : sequence of labkit.lab.NamedFile
        The lab's files (:func:`labkit.lab.lab_files`).
    root : Path or None
        The project folder the files are named from, as for :func:`path`.

    Returns
    -------
    Table
        Sample times in ms (a step test's Δt, a run's T; none for a profile); "virtual?"
        says whether the file is one of the virtual rig's shipped files. A run not recorded
        yet has the kind "to record" and dashes.
    """
    rows = []
    for f in files:
        if not f.exists:
            rows.append((f.role, path(f.path, root), "to record", None, None, None))
            continue
        T = None if f.sample_time_s is None else number(f.sample_time_s, "T")
        rows.append((f.role, path(f.path, root), _KIND_NAMES.get(f.kind, f.kind), f.rows, T, "yes" if f.virtual else "no"))
    return table(("role", "file", "kind", "rows", "sampling (ms)", "virtual?"), rows)


#: The [design] keys by name: each says its format kind and its command-line option (labkit.keys).
_DESIGN_KEYS = MappingProxyType({k.key: k for k in DESIGN_KEYS})


def changed_values(changes: Mapping[str, Any]) -> Text:
    """The design values changed in code, as ``tau = 30 ms; fit = lsq``.

    Parameters
    ----------
    changes : mapping
        lab.toml key → the value used (:func:`labkit.lab.changed_in_code`), written in
        the key's format kind (:data:`labkit.keys.DESIGN_KEYS`).

    Returns
    -------
    Text
        Empty when the lab file is used as it is.
    """
    def written(key: str, value: Any) -> str:
        k = _DESIGN_KEYS.get(key)
        if k is not None and k.format:
            return f"{key} = {number(value, k.format)}"
        return f"{key} = {getattr(value, 'name', value)}"

    return Text("; ".join(written(k, v) for k, v in changes.items()))


def lab_file(text: str | None) -> Block:
    """The lab file a lab was loaded from, as it reads (a TOML listing).

    Parameters
    ----------
    text : str or None
        The file's text as it was read (``lab.config.text``; None for a lab given by its values alone).

    Returns
    -------
    Block

    Raises
    ------
    LabkitError
        A lab given by its values alone, which has no lab file.
    """
    if text is None:
        raise LabkitError("a lab given by its values alone (Lab.from_values) has no lab file to show")
    return listing(text, "toml")


#: Command lines longer than this are continued on the next line (with a backslash), one option a line:
#: a listing in the book's monospace font fits about 70 characters on a printed A4 page.
LINE_CHARACTERS = 68


def commands(config: Any, changes: Mapping[str, Any], plant_given: bool, root: Path | None) -> Block:
    """The command lines that give this lab's design and check its runs, with its own paths.

    Paths are written as :func:`path` writes them (from the project folder ``root``, where the
    commands are run, when they are inside it). Values changed in code become options,
    which override the lab file's (each key's option: :data:`labkit.keys.DESIGN_KEYS`). A line longer than :data:`LINE_CHARACTERS` is continued
    with a backslash, one option a line.

    Parameters
    ----------
    config : labkit.config.LabConfig
        The lab's lab file as read (``lab.config``), with the values changed in code.
    changes : mapping
        lab.toml key → the value used, for the values changed in code
        (:func:`labkit.lab.changed_in_code`).
    plant_given : bool
        The lab gives its plant as A and B (``lab.plant_given``): a step test changed in
        code is then not fitted, and not named on the command line.
    root : Path or None
        The project folder (:attr:`labkit.lab.Lab.project_folder`), as for :func:`path`.

    Returns
    -------
    Block
        ``labkit design --config ...`` and ``labkit verify-run RUN --config ...`` for each
        Part, as a listing.
    """
    if config.path is None:
        raise LabkitError("a lab given by its values alone (Lab.from_values) has no lab file for --config")
    options = [("--config", str(path(config.path, root)))]
    for key, value in changes.items():
        k = _DESIGN_KEYS.get(key)
        if k is not None and k.option:
            options.append((k.option, format(value, ".10g") if isinstance(value, float) else str(value)))
    step = changes.get("step_file") if not plant_given else None
    step_words = [str(path(step, root))] if step else []
    lines = [(["labkit", "design", *step_words], options)]
    for part in (config.part_a, config.part_b):
        if part.run_file is None:  # no run named yet: nothing to verify
            continue
        lines.append((["labkit", "verify-run", str(path(part.run_file, root))],
                      ([("--step-file", step_words[0])] if step else []) + options))

    def command(words: list[str], pairs: list[tuple[str, str]]) -> str:
        pieces = [shlex.join(words)] + [shlex.join(pair) for pair in pairs]
        one = " ".join(pieces)
        return one if len(one) <= LINE_CHARACTERS else " \\\n    ".join(pieces)

    return listing("\n".join(command(words, pairs) for words, pairs in lines), "console")
