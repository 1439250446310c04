"""The published report's numbers, exactly as printed: the digits, where they stand, the inputs.

:data:`PRINTED` keeps each number as its printed string, so that the printed digits are
known; :data:`INPUTS` are the report's inputs to the design chain. :mod:`labkit.published`
audits them, and :mod:`labkit.rig` makes the shipped runs with the controller of
:data:`INPUTS`; both import them from here, which imports nothing of labkit's.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

__all__ = ["INPUTS", "PRINTED", "Printed"]


@dataclass(frozen=True)
class Printed:
    """One number as the report prints it.

    Attributes
    ----------
    key : str
        The book's name for it (``"c0"``).
    text : str
        The digits as printed (``"0.36410"``; a minus sign where the report subtracts).
    where : str
        Where the report prints it (``"eq. 12"``, ``"section 4"``).
    """

    key: str
    text: str
    where: str

    @property
    def value(self) -> float:
        """The printed number."""
        return float(self.text)

    @property
    def decimals(self) -> int:
        """Digits printed after the decimal point."""
        return len(self.text.split(".")[1]) if "." in self.text else 0

    @property
    def significant(self) -> int:
        """Significant figures printed (leading zeros do not count, trailing ones do)."""
        return len(self.text.lstrip("+-").replace(".", "").lstrip("0"))

    @property
    def half_step(self) -> float:
        """Half a unit of the last printed digit: how far a value may be from the printed one and round to it."""
        return 0.5 * 10.0 ** -self.decimals

    def agrees(self, x: float) -> bool:
        """True when ``x`` written to the printed digits gives the printed number.

        A value exactly half a digit away counts as agreeing: it rounds to the printed
        number when halves are rounded away from it (the report rounds 3.7275 up).

        Parameters
        ----------
        x : float

        Returns
        -------
        bool
        """
        return abs(float(x) - self.value) <= self.half_step * (1.0 + 1e-9)


def _printed(*rows: tuple[str, str, str]) -> Mapping[str, Printed]:
    return MappingProxyType({key: Printed(key, text, where) for key, text, where in rows})


#: The report's numbers, as printed, by the book's name for each.
PRINTED: Mapping[str, Printed] = _printed(
    # the plant, read off the step test's plot, and the lab's assigned values
    ("A_plot", "11670", "eq. 2"),
    ("A", "11667", "eq. 3"),
    ("B", "0.143", "eq. 2"),
    ("T", "0.008", "section 4"),
    ("tau", "0.041", "section 4"),
    ("gear", "38.4", "section 5"),
    ("arm", "445", "section 6"),
    ("arm_b", "335", "section 7"),
    # the discrete plant
    ("Kv", "8.9482", "eq. 4"),
    ("gpz", "0.0019655702", "eq. 5"),
    ("z1", "0.98153", "eq. 5"),
    ("a", "0.94559", "eq. 5"),
    ("g", "0.24570", "eq. 6"),
    # the speed loop
    ("s", "-24.39024", "section 4"),
    ("zp", "0.82273", "section 4"),
    ("b0", "0.08946", "eq. 9"),
    ("c0", "0.36410", "eq. 12"),
    ("c1", "-0.34429", "eq. 12"),
    ("a1", "0.91219", "eq. 12"),
    ("a2", "0.08781", "eq. 12"),
    ("zp_eq18", "0.822273", "eq. 18"),
    # the position loop
    ("k", "0.00003728", "eq. 19"),
    ("z1_eq19", "0.9815", "eq. 19"),
    ("K", "111.39", "section 4"),
    ("kK", "0.00415262", "eq. 20"),
    # the Part B plant: g (z + z1)/(z (z - a))
    ("b_g", "0.3375", "eq. 21"),
    ("b_z1", "0.9630", "eq. 21"),
    ("b_a", "0.9253", "eq. 21"),
)

#: The report's inputs to the design chain (A in counts/s per volt, B, T and tau in s).
INPUTS: Mapping[str, float] = MappingProxyType({
    "A": PRINTED["A"].value, "B": PRINTED["B"].value, "T": PRINTED["T"].value,
    "tau": PRINTED["tau"].value, "gear_ratio": PRINTED["gear"].value,
})
