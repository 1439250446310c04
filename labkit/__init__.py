"""labkit: the design chain, control law, virtual rig and book helpers of the
position-control workbook."""

from labkit.errors import LabkitError

__all__ = ["LabkitError"]
__version__ = "0.1.0"
