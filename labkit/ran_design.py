"""The design the rig ran: the design chain inverted, from a law back to the plant and choices it is the design of.

A Ragazzini design (:func:`labkit.design.ragazzini`) of the plant A, B at sample time T for the
time constant τ, with the position gain K, gives the rig's law

    a2 = b0·z1,   a1 = 1 − a2,   c0 = b0/g,   c1 = −c0·a,   2K,

where a = e^(−T/B) is the plant pole, z1 and g/Kv the ZOH zero and gain, which depend on x = T/B
alone (:func:`labkit.plant.zoh_terms`), Kv = A·2π/8192 and b0 = (1 − zp)/(1 + z1) with
zp = e^(−T/τ). Each step can be undone, in this order:

1. the zero: a = −c1/c0, so x = −ln a and B = T/x; then z1 and g/Kv from x;
2. a2: b0 = a2/z1, so 1 − zp = b0·(1 + z1) and τ = −T/ln(zp);
3. c0: g = b0/c0, so A = g/((g/Kv)·2π/8192);
4. T is the run's, K = 2K/2.

So a law (a2, c0, c1, 2K) at a sample time T is the design of exactly one plant and set of
choices, when it is the design of any: :func:`invert` returns it as a :class:`RanDesign`, or says
why there is none as a :class:`NotADesign` (a code, not a number). The standard errors of A, B, τ
and K come from the covariance of the identified law by the delta method (the Jacobian of the
inverse, by central differences); T is the run file's and exact. The gear ratio does not enter the
law, so it cannot be read back: K is the K the rig was given, whichever gear it was meant for.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from labkit.errors import LabkitError, positive
from labkit.identify import TOLERANCE, Difference, Identification, is_off
from labkit.units import RAD_PER_COUNT, RIG_GAIN_FACTOR

if TYPE_CHECKING:  # pragma: no cover
    from labkit.law import RigController

__all__ = ["DESIGN_NUMBERS", "NOT_A_DESIGN", "DesignDifference", "NotADesign", "RanDesign", "design_differences",
           "invert", "ran_design"]

#: The ran design's numbers, by their lab.toml names (the keys of :attr:`RanDesign.stderr` and of the JSON).
DESIGN_NUMBERS = ("A", "B", "tau", "sample_time", "K")
#: The causes a law is not the Ragazzini design of any plant (:attr:`NotADesign.cause`), with the number that shows it.
NOT_A_DESIGN = MappingProxyType({
    "not_identified": "no law: the run does not determine one (NotADesign.value is None)",
    "not_integrating": "a1 + a2 is not 1 (value: a1 + a2)",
    "zero_outside": "the zero −c1/c0 is not inside (0, 1) (value: the zero)",
    "a2_not_positive": "a2 is not positive (value: a2)",
    "pole_outside": "the closed-loop pole 1 − a2·(1 + z1)/z1 is not inside (0, 1) (value: that pole)",
    "c0_not_positive": "c0 is not positive (value: c0)",
})
#: How far a1 + a2 may be from 1 and still be an integrating law: the rig is typed 5 decimals, each within ½·10⁻⁵.
INTEGRATING_TOLERANCE = 1e-5
#: Relative step of the central differences of the delta method.
_STEP = 1e-6


@dataclass(frozen=True)
class RanDesign:
    """The plant and choices a law is the Ragazzini design of (:func:`invert`).

    Attributes
    ----------
    A_counts_per_s_per_V : float
        The plant gain A, counts/s per volt.
    B_s : float
        The plant time constant B, s.
    tau_s : float
        The speed loop's time constant τ, s.
    sample_time_s : float
        The sample time T, s (the run's).
    K_per_s : float
        The position gain K, 1/s (the rig applies 2K).
    stderr : Mapping of str to float
        Standard errors by :data:`DESIGN_NUMBERS` (``"A"``, ``"B"``, ``"tau"``,
        ``"sample_time"``, ``"K"``), in the same units; ``sample_time``'s is 0 (the run
        file's), and all are 0 for a law given without a covariance.
    """

    A_counts_per_s_per_V: float
    B_s: float
    tau_s: float
    sample_time_s: float
    K_per_s: float
    stderr: Mapping[str, float]

    def value(self, key: str) -> float:
        """One number by its name in :data:`DESIGN_NUMBERS`."""
        return float(self.values()[key])

    def values(self) -> Mapping[str, float]:
        """The five numbers by :data:`DESIGN_NUMBERS`, in their units."""
        return MappingProxyType({"A": self.A_counts_per_s_per_V, "B": self.B_s, "tau": self.tau_s,
                                 "sample_time": self.sample_time_s, "K": self.K_per_s})

    def controller(self) -> RigController:
        """The law of this design, computed forward (:func:`labkit.design.ragazzini`): the law it came from, again."""
        from labkit.design import ragazzini
        from labkit.law import RigController
        from labkit.plant import velocity_plant

        i = ragazzini(velocity_plant(self.A_counts_per_s_per_V, self.B_s, self.sample_time_s), self.tau_s)
        return RigController(a1=i.a1, a2=i.a2, c0=i.c0, c1=i.c1, two_K=RIG_GAIN_FACTOR * self.K_per_s)


@dataclass(frozen=True)
class NotADesign:
    """A law that is the Ragazzini design of no plant: why, as a code (:data:`NOT_A_DESIGN`).

    Attributes
    ----------
    cause : str
        A key of :data:`NOT_A_DESIGN`: ``"not_identified"``, ``"not_integrating"``,
        ``"zero_outside"``, ``"a2_not_positive"``, ``"pole_outside"`` or ``"c0_not_positive"``.
    value : float or None
        The number that shows it (see :data:`NOT_A_DESIGN`), None for ``"not_identified"``.
    """

    code: ClassVar[str] = "not_a_design"

    cause: str
    value: float | None


def _inverse(a2: float, c0: float, c1: float, two_K: float, T: float) -> tuple[float, float, float, float] | NotADesign:
    """(A, B, τ, K) of the law, or why it has none (a1 = 1 − a2 assumed)."""
    from labkit.plant import zoh_terms

    if not c0 > 0.0:
        return NotADesign("c0_not_positive", c0)
    a = -c1 / c0
    if not 0.0 < a < 1.0:
        return NotADesign("zero_outside", a)
    if not a2 > 0.0:
        return NotADesign("a2_not_positive", a2)
    x = -math.log(a)
    z1, gain = zoh_terms(x)
    b0 = a2 / z1
    d = b0 * (1.0 + z1)  # 1 − zp
    if not 0.0 < d < 1.0:
        return NotADesign("pole_outside", 1.0 - d)
    tau = -T / math.log1p(-d)
    A = b0 / (c0 * gain * RAD_PER_COUNT)
    return A, T / x, tau, two_K / RIG_GAIN_FACTOR


def invert(law: RigController | Identification, sample_time_s: float | None = None,
           covariance: Any = None) -> RanDesign | NotADesign:
    """The plant and choices whose Ragazzini design a law is (see the module docstring).

    Parameters
    ----------
    law : RigController or Identification
        The law: a controller (typed, or a design's), or the law identified from a run.
    sample_time_s : float, optional
        T, s; default the identification's (required for a controller).
    covariance : array-like, optional
        The covariance of (a2, c0, c1, 2K) (:data:`labkit.identify.COEFFICIENTS` order);
        default the identification's (:meth:`labkit.identify.Identification.covariance_matrix`),
        none for a controller (then every standard error is 0).

    Returns
    -------
    RanDesign or NotADesign

    Raises
    ------
    LabkitError
        No sample time for a controller, or one that is not positive.
    """
    from labkit.identify import Identification

    if isinstance(law, Identification):
        T = positive("sample_time_s", law.T_s if sample_time_s is None else sample_time_s)
        cov = law.covariance_matrix() if covariance is None else np.asarray(covariance, dtype=float)
    else:
        if sample_time_s is None:
            raise LabkitError("invert: a controller needs its sample_time_s (s)")
        T = positive("sample_time_s", sample_time_s)
        cov = None if covariance is None else np.asarray(covariance, dtype=float)
    if abs(law.a1 + law.a2 - 1.0) > INTEGRATING_TOLERANCE:
        return NotADesign("not_integrating", float(law.a1 + law.a2))
    theta = np.array([law.a2, law.c0, law.c1, law.two_K], dtype=float)
    found = _inverse(*theta, T)
    if isinstance(found, NotADesign):
        return found
    stderr = dict.fromkeys(DESIGN_NUMBERS, 0.0)
    if cov is not None:
        J = np.zeros((4, 4))
        for j in range(4):
            h = _STEP * abs(theta[j])
            up, down = theta.copy(), theta.copy()
            up[j] += h
            down[j] -= h
            f_up, f_down = _inverse(*up, T), _inverse(*down, T)
            if isinstance(f_up, NotADesign) or isinstance(f_down, NotADesign):  # at the edge: one-sided
                f_up, f_down, h = (found, f_down, h / 2) if isinstance(f_up, NotADesign) else (f_up, found, h / 2)
            J[:, j] = (np.array(f_up) - np.array(f_down)) / (2.0 * h)
        var = np.einsum("ij,jk,ik->i", J, cov, J)
        se = np.sqrt(np.clip(var, 0.0, None))
        stderr.update({"A": float(se[0]), "B": float(se[1]), "tau": float(se[2]), "K": float(se[3])})
    A, B, tau, K = found
    return RanDesign(A_counts_per_s_per_V=float(A), B_s=float(B), tau_s=float(tau), sample_time_s=T,
                     K_per_s=float(K), stderr=MappingProxyType(stderr))


def ran_design(identification: Identification | None) -> RanDesign | NotADesign:
    """The design a run's identified law is (:func:`invert` with its T and covariance); not identified: a NotADesign.

    Parameters
    ----------
    identification : Identification or None
        None: the run does not determine a law.

    Returns
    -------
    RanDesign or NotADesign
    """
    if identification is None:
        return NotADesign("not_identified", None)
    return invert(identification)


# ----------------------------------------------------------------------------- against the lab file's design


@dataclass(frozen=True)
class DesignDifference(Difference):
    """One number of the design the rig ran, against the lab file's design.

    Attributes
    ----------
    key : str
        One of :data:`DESIGN_NUMBERS`.
    lab : float
        The lab file's design's value (A in counts/s per volt, B, τ and T in s, K in 1/s): the
        :attr:`~labkit.identify.Difference.reference`.
    ran : float
        The ran design's, same unit: the :attr:`~labkit.identify.Difference.value`.
    stderr : float
        Its standard error, same unit (0 for T).
    differs : bool
        Beyond three standard errors and beyond the verdict's tolerance
        (:func:`labkit.identify.is_off`); for T, not the same sample time.
    """

    code: ClassVar[str] = "design_number"

    key: str
    lab: float
    ran: float
    stderr: float
    differs: bool

    @property
    def reference(self) -> float:
        """The lab file's value."""
        return self.lab

    @property
    def value(self) -> float:
        """The ran design's value."""
        return self.ran


def design_differences(ran: RanDesign, lab_values: Mapping[str, float]) -> tuple[DesignDifference, ...]:
    """The ran design against a lab's, number by number (:data:`DESIGN_NUMBERS`).

    Parameters
    ----------
    ran : RanDesign
    lab_values : mapping of str to float
        The lab's design by :data:`DESIGN_NUMBERS` (A, B, tau, sample_time, K).

    Returns
    -------
    tuple of DesignDifference
        In the order of :data:`DESIGN_NUMBERS`.
    """
    out = []
    for key in DESIGN_NUMBERS:
        lab, value, se = float(lab_values[key]), ran.value(key), float(ran.stderr[key])
        differs = (not math.isclose(value, lab, rel_tol=1e-6)) if key == "sample_time" else \
            is_off(value - lab, se, lab, TOLERANCE)
        out.append(DesignDifference(key=key, lab=lab, ran=value, stderr=se, differs=differs))
    return tuple(out)
