"""A lab's files: the set points it is simulated with, the data files it names, and what it changes in code.

:class:`Setpoints` is :attr:`labkit.lab.Lab.setpoints`; :func:`lab_files` lists the data files a
lab names and what each holds, :func:`file_origins` which are the virtual rig's, and
:func:`changed_in_code` the design values a lab changes from its lab file's.
:func:`project_folder` (:attr:`labkit.lab.Lab.project_folder`) is the folder the book names files
from, which the display is given (it does not look at the disk itself).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from labkit.config import DESIGN_KEYS, SHIPPED_PROFILE, LabConfig, load_lab
from labkit.io import read_profile
from labkit.keys import key_text
from labkit.rig import is_virtual
from labkit.rig.params import DEFAULT_PARAMS_PATH

if TYPE_CHECKING:  # the facade imports this module: its class is named here for annotations only
    from labkit.lab.core import Lab

__all__ = ["DIGEST_PREFIX", "FileOrigins", "NamedFile", "ReportFile", "Setpoints", "changed_in_code", "file_origins",
           "file_sha256", "input_files", "lab_files", "project_folder", "report_files"]

#: The file that marks the book's project folder (the book's table of contents).
TOC_FILE = "_toc.yml"


def project_folder(start: str | os.PathLike | None = None) -> Path | None:
    """The book's project folder: the nearest folder at or above ``start`` that holds ``_toc.yml``.

    A chapter runs in ``book/``, the command line and ``make`` in the project's own folder: from
    either, this is the folder the book and its commands name files from.

    Parameters
    ----------
    start : path-like, optional
        Where to look from; None for the working folder.

    Returns
    -------
    Path or None
        The folder, resolved; None when no folder at or above ``start`` holds ``_toc.yml``
        (the book then names files by their absolute paths).
    """
    here = Path.cwd().resolve() if start is None else Path(start).resolve()
    return next((f for f in (here, *here.parents) if (f / TOC_FILE).is_file()), None)


def read_only(a: np.ndarray) -> np.ndarray:
    """``a`` itself, made read-only (a lab's arrays are shared by every chapter that asks for them)."""
    a.setflags(write=False)
    return a


@dataclass(frozen=True, eq=False)
class Setpoints:
    """A set-point sequence, one value per sample: the rig steps through it one value per sample.

    Attributes
    ----------
    counts : numpy.ndarray
        Set point per sample, output counts.
    path : Path
        The profile file it came from.
    shipped : bool
        True when it is the shipped profile (the lab file names no ``setpoint_file``).
    """

    counts: Any
    path: Path
    shipped: bool


@dataclass(frozen=True)
class NamedFile:
    """One data file a lab names, and what it holds.

    Attributes
    ----------
    role : str
        What the lab uses it for (``"design step test"``, ``"Part A run"`` ...).
    key : str
        Where the lab file names it (``"[part_a] run_file"``).
    path : Path
        The file (absolute).
    exists : bool
        False for a run not recorded yet.
    kind : str or None
        ``"step"``, ``"run"`` or ``"profile"`` (None when the file does not exist).
    rows : int or None
        Number of samples (None when the file does not exist).
    sample_time_s : float or None
        Its sample time, s (None when the file does not exist, and for a profile, which has none).
    virtual : bool
        True when it is one of the virtual rig's shipped files (:func:`labkit.rig.is_virtual`).
    """

    role: str
    key: str
    path: Path
    exists: bool
    kind: str | None
    rows: int | None
    sample_time_s: float | None
    virtual: bool


def _named(role: str, key: str, path: Path, read) -> NamedFile:
    if not path.is_file():
        return NamedFile(role=role, key=key, path=path, exists=False, kind=None, rows=None, sample_time_s=None,
                         virtual=False)
    f = read()
    T = None if f.sample_time_s is None else float(f.sample_time_s)
    return NamedFile(role=role, key=key, path=path, exists=True, kind=f.kind, rows=len(f.data), sample_time_s=T,
                     virtual=is_virtual(path))


def lab_files(lab: Lab) -> tuple[NamedFile, ...]:
    """The data files a lab names, in the order of its lab file (each read once, through the lab).

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    tuple of NamedFile
        The design's step test (when there is one), its set-point profile (when the lab
        file names one: else the shipped profile is used), then each Part's run (when the
        lab file names one) and its own step test (when it names one). A lab given by its
        values alone has none.

    Raises
    ------
    LabkitError
        A named file that exists but is not a valid step test or run.
    """
    def read(section: str, key: str):
        if section == "design":
            return lab.step if key == "step_file" else read_profile(lab.config.design.setpoint_file)
        part = getattr(lab, section)
        return part.run if key == "run_file" else part.step

    return tuple(_named(role, key_text(section, key), path, lambda s=section, k=key: read(s, k))
                 for role, section, key, path in _named_in(lab.config))


def _named_in(config: LabConfig) -> tuple[tuple[str, str, str, Path], ...]:
    """(role, section, key, path) of each data file the lab file names, in its order: the design's step test
    and set-point profile, then each Part's run and step test (a lab file may name no run yet)."""
    d = config.design
    out = [(role, "design", key, path) for role, key, path in (("design step test", "step_file", d.step_file),
                                                              ("set-point profile", "setpoint_file", d.setpoint_file))]
    for part, name in ((config.part_a, "A"), (config.part_b, "B")):
        if part is not None:
            out += [(f"Part {name} {what}", part.section, key, path)
                    for what, key, path in (("run", "run_file", part.run_file), ("step test", "step_file", part.step_file))]
    return tuple(entry for entry in out if entry[3] is not None)


@dataclass(frozen=True)
class FileOrigins:
    """Where the data files a lab names come from (:func:`file_origins`), each by its role (``"Part A run"``).

    Attributes
    ----------
    virtual : tuple of str
        Files that are the virtual rig's shipped files (a model's output, not measurements).
    other : tuple of str
        Files that exist and are not (a rig's, or made some other way).
    missing : tuple of str
        Files named but not there yet (runs not recorded).
    """

    virtual: tuple[str, ...]
    other: tuple[str, ...]
    missing: tuple[str, ...]

    @property
    def named(self) -> int:
        """How many files the lab names."""
        return len(self.virtual) + len(self.other) + len(self.missing)


def file_origins(lab: Lab) -> FileOrigins:
    """Which of a lab's files (:func:`lab_files`) are the virtual rig's, which are others and which are missing.

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    FileOrigins
    """
    files = lab_files(lab)
    return FileOrigins(virtual=tuple(f.role for f in files if f.exists and f.virtual),
                       other=tuple(f.role for f in files if f.exists and not f.virtual),
                       missing=tuple(f.role for f in files if not f.exists))


def changed_in_code(lab: Lab) -> dict[str, Any]:
    """The design values of ``lab`` that differ from its lab file's, by their lab.toml keys.

    ``Lab.load(tau=0.03)`` or ``lab.with_values(...)`` change values in code; this says
    which, so that a page can show the file and what was changed beside it.

    Parameters
    ----------
    lab : Lab

    Returns
    -------
    dict
        lab.toml key (``"tau"``, ``"sample_time"``, ``"A"`` ...) → the value used (s for
        times, a Path for ``step_file``); empty for a lab given by values alone.
    """
    if lab.config.path is None:
        return {}
    on_file = load_lab(lab.config.path).design
    used = lab.config.design
    return {k.key: getattr(used, k.field) for k in DESIGN_KEYS if getattr(used, k.field) != getattr(on_file, k.field)}


# --- the files a report is made from

#: How many hex digits of a file's SHA-256 the report prints.
DIGEST_PREFIX = 12


def input_files(config: LabConfig) -> tuple[tuple[str, Path], ...]:
    """Every file a lab's pages are computed from, by role, whether it exists or not: the one list of them
    (the hand-in's table of files, :func:`report_files`, and the build's record of its inputs use it).

    Parameters
    ----------
    config : labkit.config.LabConfig

    Returns
    -------
    tuple of (str, Path)
        The lab file (when the lab has one), then the files it names in its order (the design's step
        test and set-point profile, each Part's run and step test; the roles of :func:`lab_files`),
        the shipped set-point profile when it names none, and the virtual rig's parameters, whose
        simulations the pages show.
    """
    out = [] if config.path is None else [("lab file", Path(config.path))]
    out += [(role, path) for role, _, _, path in _named_in(config)]
    if config.design.setpoint_file is None:
        out.append(("set-point profile", SHIPPED_PROFILE))
    out.append(("virtual rig parameters", DEFAULT_PARAMS_PATH))
    return tuple(out)


def file_sha256(path: str | os.PathLike) -> str:
    """The SHA-256 digest of a file's bytes, as 64 hex digits.

    Parameters
    ----------
    path : path-like

    Returns
    -------
    str
    """
    import hashlib  # here: the command line's design and verify-run hash no file (OpenSSL's start-up)

    digest = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            digest.update(block)
    return digest.hexdigest()


@dataclass(frozen=True)
class ReportFile:
    """A file a report is computed from.

    Attributes
    ----------
    role : str
        What the report uses it for: ``"lab file"``, a role of :func:`labkit.lab.lab_files`
        (``"design step test"``, ``"Part A run"`` ...), ``"set-point profile"`` (the shipped one when
        the lab file names none) or ``"virtual rig parameters"``.
    path : Path
        The file (absolute).
    size_bytes : int
    sha256 : str
        Its SHA-256 digest, 64 hex digits.
    """

    role: str
    path: Path
    size_bytes: int
    sha256: str

    @property
    def digest_prefix(self) -> str:
        """The first :data:`DIGEST_PREFIX` hex digits of the digest, as the report prints them."""
        return self.sha256[:DIGEST_PREFIX]


def _report_file(role: str, path: Path) -> ReportFile:
    path = Path(path).resolve()
    return ReportFile(role=role, path=path, size_bytes=path.stat().st_size, sha256=file_sha256(path))


def report_files(lab: Any) -> tuple[ReportFile, ...]:
    """Every file a lab's report is computed from, that exists, with its size and digest.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    tuple of ReportFile
        :func:`input_files` that exist (a run not recorded yet is no input). A lab given by its
        values alone has only the shipped set-point profile and the virtual rig's parameters.
    """
    return tuple(_report_file(role, path) for role, path in input_files(lab.config) if path.is_file())
