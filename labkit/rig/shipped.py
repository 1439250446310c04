"""Which of the virtual rig's shipped files a file is, and the arm of a shipped run.

Light on purpose (no numpy, no rig model): the lab's checks ask it for every run file.
:mod:`labkit.rig.data` makes the files; this only recognises them.
"""

from __future__ import annotations

from pathlib import Path
from types import MappingProxyType

__all__ = ["SHIPPED_FILES", "SHIPPED_RUN_ARMS_MM", "is_virtual", "shipped_file", "shipped_run_arm_mm"]

#: The shipped closed-loop runs and the arm the virtual rig made each on, mm.
SHIPPED_RUN_ARMS_MM = MappingProxyType({"A_VIRTUAL.M": 445.0, "B_VIRTUAL.M": 335.0})

#: The files :func:`make_data` writes for the lab (besides lab.toml).
SHIPPED_FILES = ("ROT225.M", "ROT335.M", "ROT445.M", "A_VIRTUAL.M", "B_VIRTUAL.M", "INPUT.TXT")


def is_virtual(path: str | Path) -> bool:
    """True when ``path`` holds one of the virtual rig's shipped files, byte for byte.

    A shipped file copied elsewhere still counts; a real measurement, or a file made by the
    virtual rig with other parameters, does not.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    bool
    """
    return shipped_file(path) is not None


# --- chapter 7: which shipped file a file is, and the arm of a shipped run


def shipped_file(path: str | Path) -> str | None:
    """The name of the shipped virtual-rig file that ``path`` holds byte for byte, or None.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    str or None
        One of :data:`SHIPPED_FILES` (a copy elsewhere counts), or None for any other file.
    """
    from labkit.config import SHIPPED_DIR

    p = Path(path)
    if not p.is_file():
        return None
    size = p.stat().st_size
    for name in SHIPPED_FILES:
        ref = SHIPPED_DIR / name
        if ref.is_file() and ref.stat().st_size == size and ref.read_bytes() == p.read_bytes():
            return name
    return None


def shipped_run_arm_mm(path: str | Path) -> float | None:
    """The arm the virtual rig made a shipped run on, mm; None when ``path`` is not a shipped run.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    float or None
    """
    return SHIPPED_RUN_ARMS_MM.get(shipped_file(path) or "")
