"""labkit: the design chain, control law, virtual rig and book helpers of the
position-control workbook."""

from labkit.errors import LabkitError

__all__ = ["Lab", "LabkitError"]
__version__ = "0.1.0"


def __getattr__(name: str):
    """``labkit.Lab``, imported on first use (the command line does not pay for it)."""
    if name == "Lab":
        from labkit.lab import Lab

        return Lab
    raise AttributeError(f"module 'labkit' has no attribute {name!r}")
