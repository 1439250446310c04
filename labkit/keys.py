"""The lab file's keys, declared once: each with its section, field, unit, format and command-line option.

A lab file (``data/lab.toml``, read by :mod:`labkit.config`) has the sections ``[design]``,
``[part_a]`` and ``[part_b]`` (the same keys, :data:`PART_KEYS`) and the optional
``[student]``. Each key is a :class:`LabKey`; everything that names a key takes it from
here:

- :mod:`labkit.config` reads and checks the file by its keys' kinds and requirements;
- ``Lab.load(...)`` and ``lab.with_values(...)`` take the ``[design]`` keys' names and aliases;
- the command line (:mod:`labkit.cli`) makes its design options (``--sample-time`` ...) from
  the keys that have one, with their metavar and help;
- :mod:`labkit.display` writes a key's value in its format kind, names it by its label, and
  writes a value changed in code back as its option;
- the checklist, the lab's checks and their messages name a key as ``"[part_a] run_file"``
  by :func:`key_text`, which refuses a key that is not declared here.

This module is at the bottom of the package: it imports nothing of labkit, so that the
display, which must not import the lab file's reader, and the command line, which starts
without the design chain, can both read it.
"""

from __future__ import annotations

from dataclasses import dataclass
from types import MappingProxyType

__all__ = ["DESIGN_KEYS", "FIT_METHODS", "LabKey", "PART_KEYS", "SECTIONS", "STUDENT_KEYS", "declared", "design_option_keys",
           "key_text"]

#: The fitting methods of a step test: the report's reading of the plot, and least squares.
FIT_METHODS = ("graphical", "lsq")


@dataclass(frozen=True)
class LabKey:
    """One key of the lab file.

    Attributes
    ----------
    key : str
        Its name in lab.toml (and in ``Lab.load(...)``, ``lab.with_values(...)``).
    field : str
        The attribute of the section's dataclass (:mod:`labkit.config`) that holds it.
    kind : str
        ``"number"`` (positive, finite), ``"fit"`` (one of :data:`FIT_METHODS`), ``"file"``
        (a path) or ``"text"`` (a non-empty string).
    unit : str
        Its unit in the lab file (``"s"``, ``"mm"`` ...; empty for none).
    aliases : tuple of str
        Other names code may use for it (``T`` for ``sample_time``).
    required_in : tuple of str
        The sections that must give it (``("part_b",)`` for a Part's step test).
    format : str
        The format kind its value is written in (a key of :data:`labkit.display.FORMATS`:
        ``"T"`` writes a sample time in ms); empty: written as it is.
    label : str
        How a table names it (Markdown, with the unit the format writes it in:
        ``$T$ (ms)``); empty when no table does.
    symbol : str
        Its symbol in a sentence, plain text (``τ``, ``T``); empty when no sentence names it.
    option : str
        Its option on the command line (``--sample-time``); empty for none.
    metavar, help : str
        The option's placeholder and help, as ``labkit COMMAND --help`` shows them.
    """

    key: str
    field: str
    kind: str
    unit: str = ""
    aliases: tuple[str, ...] = ()
    required_in: tuple[str, ...] = ()
    format: str = ""
    label: str = ""
    symbol: str = ""
    option: str = ""
    metavar: str = ""
    help: str = ""


#: The [design] keys, in the order the command line lists their options.
DESIGN_KEYS: tuple[LabKey, ...] = (
    LabKey("step_file", "step_file", "file"),
    LabKey("sample_time", "sample_time_s", "number", "s", ("T",), ("design",), format="T", label="$T$ (ms)",
           symbol="T", option="--sample-time", metavar="T", help="control period, s"),
    LabKey("tau", "tau_s", "number", "s", required_in=("design",), format="tau", label="$\\tau$ (ms)",
           symbol="τ", option="--tau", metavar="TAU", help="inner-loop time constant, s"),
    LabKey("gear_ratio", "gear_ratio", "number", required_in=("design",), format="gear", label="$N$",
           symbol="N", option="--gear-ratio", metavar="N", help="motor turns per output turn"),
    LabKey("fit", "fit", "fit", option="--fit", help="how to fit the step test (default graphical)"),
    LabKey("A", "A_counts_per_s_per_V", "number", "counts/s per volt", format="A", label="$A$ (counts/s/V)",
           symbol="A", option="--A", metavar="A",
           help="plant gain, counts/s per volt (instead of a step test)"),
    LabKey("B", "B_s", "number", "s", format="B", label="$B$ (s)", symbol="B", option="--B", metavar="B",
           help="plant time constant, s (instead of a step test)"),
    LabKey("arm_mm", "arm_mm", "number", "mm", format="arm", label="arm (mm)"),
    LabKey("setpoint_file", "setpoint_file", "file"),
)

#: The keys of [part_a] and [part_b]: a Part's run, its arm's step test, its arm.
PART_KEYS: tuple[LabKey, ...] = (
    LabKey("run_file", "run_file", "file"),
    LabKey("step_file", "step_file", "file", required_in=("part_b",)),
    LabKey("arm_mm", "arm_mm", "number", "mm", required_in=("part_a", "part_b"), format="arm", label="arm (mm)"),
)

#: The optional [student] section's keys, in the order the hand-in's title page lists them (by their labels).
STUDENT_KEYS: tuple[LabKey, ...] = (
    LabKey("name", "name", "text", label="Name"),
    LabKey("student_number", "student_number", "text", label="Student number"),
    LabKey("group", "group", "text", label="Group"),
    LabKey("bench", "bench", "text", label="Bench"),
    LabKey("date", "date", "text", label="Date"),
)

#: Each section and its keys; [student] is optional, the others are required.
SECTIONS = MappingProxyType({"design": DESIGN_KEYS, "part_a": PART_KEYS, "part_b": PART_KEYS, "student": STUDENT_KEYS})


def design_option_keys() -> tuple[LabKey, ...]:
    """The [design] keys the command line takes as options, in their order."""
    return tuple(k for k in DESIGN_KEYS if k.option)


def declared(section: str, key: str) -> LabKey:
    """The declaration of the key ``key`` of the lab file's section ``section``.

    Parameters
    ----------
    section : str
        ``"design"``, ``"part_a"``, ``"part_b"`` or ``"student"`` (:data:`SECTIONS`).
    key : str
        The key's name in the lab file (not an alias).

    Returns
    -------
    LabKey

    Raises
    ------
    ValueError
        A section or key that is not declared: a slip in the code that names it (a lab file's
        own unknown keys are refused by :mod:`labkit.config`, with a LabkitError).
    """
    keys = SECTIONS.get(section)
    if keys is None:
        raise ValueError(f"no section [{section}] is declared; expected one of {', '.join(SECTIONS)}")
    found = next((k for k in keys if k.key == key), None)
    if found is None:
        raise ValueError(f"[{section}] declares no key {key!r}; expected one of {', '.join(k.key for k in keys)}")
    return found


def key_text(section: str, key: str) -> str:
    """``"[section] key"``: how the checklist, the lab's checks and their messages name a declared key.

    Parameters
    ----------
    section, key : str
        As for :func:`declared`.

    Returns
    -------
    str
        ``"[part_a] run_file"`` for ``("part_a", "run_file")``.

    Raises
    ------
    ValueError
        As :func:`declared`.
    """
    return f"[{section}] {declared(section, key).key}"
