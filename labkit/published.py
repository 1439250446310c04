"""The published report's numbers, as printed, and what the design chain makes of them.

The report the book regenerates prints its design with four to ten digits. Those numbers,
exactly as printed, and the report's inputs are :data:`PRINTED` and :data:`INPUTS`
(kept in :mod:`labkit.printed`, which the virtual rig reads too); this module audits them:

- :func:`audit` runs the design chain on the report's inputs and says, number by number,
  whether it gives the printed digits. Where it does not, the finding names the cause and,
  when there is one, the route from the report's own printed numbers that does give them:
  the report worked from rounded numbers, carried a slip forward, or read K with a mouse
  click on the root locus.
- :func:`slips` works out what each slip of the report amounts to (its Kv, the misprinted
  pole, the rounded B, the 24 V convention, the unnamed factor 2 of 2K, the Part B plant).
- :func:`compare_lab` says whether a lab is the report's design (the same arm, sample
  time, time constant and gear ratio), where its plant comes from, and its numbers.

The report is the same for every lab, so :func:`audit` and :func:`slips` depend on nothing
but this module; only :func:`compare_lab` reads a lab. Nothing is computed at import.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from functools import lru_cache
from types import MappingProxyType
from typing import TYPE_CHECKING, Any

from labkit.config import lab_text
from labkit.errors import LabkitError
from labkit.printed import INPUTS, PRINTED, Printed
from labkit.units import RAD_PER_COUNT, REPORT_DRIVE_VOLTS, RIG_GAIN_FACTOR, STEP_DRIVE_VOLTS, relative_difference

if TYPE_CHECKING:  # pragma: no cover
    from labkit.design import Design
    from labkit.lab import Lab
    from labkit.plant import ZohConsistency

__all__ = [
    "AUDITED_KEYS",
    "CAUSES",
    "INPUTS",
    "PRINTED",
    "Audit",
    "Difference",
    "Finding",
    "LabComparison",
    "Printed",
    "Slips",
    "audit",
    "compare_lab",
    "lab_toml",
    "part_b_plant",
    "report_lab",
    "slips",
]


#: The printed design numbers the audit checks (the report's numbered quantities), in the order of its derivation.
AUDITED_KEYS = ("Kv", "gpz", "z1", "a", "g", "s", "zp", "b0", "c0", "c1", "a1", "a2", "zp_eq18", "k", "z1_eq19",
               "K", "kK")

#: Why a printed number differs from the chain on the report's inputs, in plain words.
CAUSES: Mapping[str, str] = MappingProxyType({
    "slip": "does not follow from the report's own A",
    "kv": "worked on from eq. 4's Kv",
    "rounding": "worked from rounded numbers",
    "click": "read off the root locus with a mouse click",
    "typing": "a typing slip",
})

# The cause of each design number that the chain does not reproduce (a test checks that
# these are exactly the numbers that differ, and that each route gives the printed digits).
_CAUSE_OF = MappingProxyType({"Kv": "slip", "gpz": "kv", "c0": "kv", "c1": "kv", "k": "rounding", "kK": "rounding",
                              "K": "click", "zp_eq18": "typing"})


def report_lab(**changes: float) -> Lab:
    """The report's design as a lab of values alone, optionally with inputs changed.

    Parameters
    ----------
    **changes
        ``A``, ``B``, ``T``, ``tau`` or ``gear_ratio`` to use instead of the report's.

    Returns
    -------
    labkit.lab.Lab
    """
    from labkit.lab import Lab

    unknown = sorted(set(changes) - set(INPUTS))
    if unknown:
        raise LabkitError(f"report_lab: unknown input {unknown[0]!r}; expected one of {', '.join(INPUTS)}")
    return Lab.from_values(**{**INPUTS, **changes})


def _design_numbers(design: Design) -> dict[str, float]:
    """The design's value of each printed design number (same names as :data:`PRINTED`)."""
    p, i, o = design.plant, design.inner, design.outer
    return {
        "A": p.A_counts_per_s_per_V, "B": p.B_s, "Kv": p.Kv_rad_per_s_per_V, "gpz": p.gp_z_gain, "z1": p.z1, "a": p.a,
        "g": p.gv, "s": -1.0 / i.tau_s, "zp": i.zp, "b0": i.b0, "c0": i.c0, "c1": i.c1, "a1": i.a1, "a2": i.a2,
        "zp_eq18": i.zp, "k": o.k_outer, "z1_eq19": p.z1, "K": o.K_break, "kK": o.k_outer * o.K_break,
    }


def _A_for_printed_Kv() -> float:
    """The A (counts/s/V) whose Kv = A·2π/8192 is the printed Kv exactly."""
    return PRINTED["Kv"].value / RAD_PER_COUNT


def _routes() -> dict[str, float]:
    """Each differing number worked out from the report's printed numbers, as the report must have."""
    p = {key: q.value for key, q in PRINTED.items()}
    with_kv = _design_numbers(report_lab(A=_A_for_printed_Kv()).design)
    return {
        "gpz": with_kv["gpz"], "c0": with_kv["c0"], "c1": with_kv["c1"],
        "k": RIG_GAIN_FACTOR * p["b0"] * p["T"] / p["gear"],
        "kK": p["k"] * p["K"],
    }


@dataclass(frozen=True)
class Finding:
    """One printed design number against the chain on the report's inputs.

    Attributes
    ----------
    printed : Printed
        The number as the report prints it.
    chain : float
        The design chain's value on the report's inputs (same unit as the printed number).
    agrees : bool
        True when ``chain`` written to the printed digits gives the printed number.
    cause : str
        Empty when it agrees; else a key of :data:`CAUSES` (``"unexplained"`` for a
        difference the module knows no cause of; the tests keep there being none).
    route : float or None
        The number worked out from the report's own printed numbers the way the report
        must have: the gain of Gp(z), c0 and c1 by the chain with eq. 4's Kv, k as
        2·b0·T/gear with the printed b0, k·K as the product of the printed k and K. It
        gives the printed digits. None when no such route exists (a slip, a click, a
        typing slip).
    """

    printed: Printed
    chain: float
    agrees: bool
    cause: str
    route: float | None

    @property
    def key(self) -> str:
        """The number's name (a key of :data:`PRINTED`)."""
        return self.printed.key

    @property
    def relative_difference(self) -> float:
        """(printed − chain)/|chain|, fraction (:func:`labkit.units.relative_difference`)."""
        return relative_difference(self.printed.value, self.chain)


@dataclass(frozen=True)
class Audit:
    """The report's printed design, number by number, against the chain on its inputs.

    Attributes
    ----------
    design : labkit.design.Design
        The chain on :data:`INPUTS`.
    findings : tuple of Finding
        One per key of :data:`AUDITED_KEYS`, in that order.
    """

    design: Design
    findings: tuple[Finding, ...]

    @property
    def inputs(self) -> tuple[Printed, ...]:
        """The report's inputs as printed, A and B (the chain starts from them; nothing to check)."""
        return (PRINTED["A"], PRINTED["B"])

    def __getitem__(self, key: str) -> Finding:
        for f in self.findings:
            if f.key == key:
                return f
        raise KeyError(key)

    @property
    def agreeing(self) -> tuple[Finding, ...]:
        """The findings whose printed digits the chain reproduces."""
        return tuple(f for f in self.findings if f.agrees)

    @property
    def differing(self) -> tuple[Finding, ...]:
        """The findings it does not."""
        return tuple(f for f in self.findings if not f.agrees)

    @property
    def largest_relative_difference(self) -> float:
        """The largest |printed − chain|/|chain| over the differing findings, fraction (0 when none differ)."""
        return max((abs(f.relative_difference) for f in self.differing), default=0.0)

    def with_route(self) -> tuple[Finding, ...]:
        """The differing findings that a route from the report's own printed numbers gives back (:attr:`Finding.route`)."""
        return tuple(f for f in self.differing if f.route is not None)


@lru_cache(maxsize=1)
def audit() -> Audit:
    """Run the chain on the report's inputs and hold each printed design number against it.

    Returns
    -------
    Audit
        The same object on every call (the report does not change).
    """
    design = report_lab().design
    chain = _design_numbers(design)
    routes = _routes()
    findings = []
    for key in AUDITED_KEYS:
        p = PRINTED[key]
        agrees = p.agrees(chain[key])
        cause = "" if agrees else _CAUSE_OF.get(key, "unexplained")
        findings.append(Finding(printed=p, chain=chain[key], agrees=agrees, cause=cause,
                                route=None if agrees else routes.get(key)))
    return Audit(design=design, findings=tuple(findings))


@dataclass(frozen=True)
class Slips:
    """What each slip of the report amounts to, worked out on the report's inputs.

    Attributes
    ----------
    Kv_chain : float
        A·2π/8192 with eq. 3's A, rad/s/V (the report prints another Kv in eq. 4).
    A_for_printed_Kv : tuple of float
        The range of A (counts/s/V) whose Kv rounds to the printed one.
    B_range_s : tuple of float
        The values of B (s) that the printed B stands for (half a last digit either side).
    c0_for_B_range : tuple of float
        c0 (V per rad/s) at the two ends of that range.
    K_for_B_range : tuple of float
        K (1/s) at the two ends.
    drive_volts : float
        What the +127 drive of a step test is at 24/128 V per unit, V.
    A_at_drive_volts : float
        The report's A had it divided by those volts instead of 24 V, counts/s/V.
    c0_at_drive_volts : float
        c0 (V per rad/s) with that A.
    K_at_drive_volts : float
        K (1/s) with that A (the same K: K does not depend on A).
    k_without_2 : float
        b0·T/gear: the position loop's gain per unit K without the rig's factor 2.
    double_K_poles : tuple of complex
        The closed position loop's poles when 2K is typed where K was meant.
    double_K_overshoot : float
        The overshoot of the arm's step response then, fraction.
    K_break : float
        The closed-form gain at the breakaway point, 1/s.
    z_break : float
        The breakaway point.
    printed_K_poles : tuple of complex
        The closed position loop's poles at the printed K.
    b_B_from_pole_s : float
        The B (s) that the Part B pole means for a zero-order hold at T.
    b_z1_for_pole : float
        The hold's zero −z1 that goes with that pole: z1.
    b_pole_for_z1 : float
        The pole that goes with the printed Part B zero.
    b_B_from_zero_s : float
        The B (s) that the printed Part B zero means.
    largest_coefficient_change : float
        The largest |printed/chain − 1| over a1, a2, c0 and c1, fraction.
    K_change : float
        printed K/K_break − 1, fraction.
    c0_chain : float
        c0 of the chain on the report's inputs, V per rad/s.
    """

    Kv_chain: float
    A_for_printed_Kv: tuple[float, float]
    B_range_s: tuple[float, float]
    c0_for_B_range: tuple[float, float]
    K_for_B_range: tuple[float, float]
    drive_volts: float
    A_at_drive_volts: float
    c0_at_drive_volts: float
    K_at_drive_volts: float
    k_without_2: float
    double_K_poles: tuple[complex, complex]
    double_K_overshoot: float
    K_break: float
    z_break: float
    printed_K_poles: tuple[complex, complex]
    b_B_from_pole_s: float
    b_z1_for_pole: float
    b_pole_for_z1: float
    b_B_from_zero_s: float
    largest_coefficient_change: float
    K_change: float
    c0_chain: float

    @property
    def c0_half_spread(self) -> float:
        """Half the range of c0 over :attr:`B_range_s`, over the chain's c0 (fraction): how much the reading of B moves c0."""
        return abs(self.c0_for_B_range[1] - self.c0_for_B_range[0]) / 2.0 / self.c0_chain

    @property
    def K_half_spread(self) -> float:
        """Half the range of K over :attr:`B_range_s`, over the breakaway gain (fraction)."""
        return abs(self.K_for_B_range[1] - self.K_for_B_range[0]) / 2.0 / self.K_break

    @property
    def printed_K_pole_gap(self) -> float:
        """Distance between the two real closed-loop poles at the printed K (0 if they were a pair)."""
        p, q = self.printed_K_poles
        return abs(p - q)

    @property
    def printed_K_poles_real(self) -> bool:
        """True when the printed K leaves both closed-loop poles on the real axis (short of the breakaway)."""
        return all(p.imag == 0.0 for p in self.printed_K_poles)

    @property
    def double_K_damping(self) -> float:
        """Damping ratio ζ of :attr:`double_K_poles` (s = ln(z)/T at the report's T; 1 for real poles)."""
        p = self.double_K_poles[0]
        if p.imag == 0.0:
            return 1.0
        s = complex(math.log(abs(p)), math.atan2(abs(p.imag), p.real)) / INPUTS["T"]
        return -s.real / abs(s)

    @property
    def A_volts_change(self) -> float:
        """How much larger A is when divided by :attr:`drive_volts` instead of 24 V, fraction."""
        return self.A_at_drive_volts / PRINTED["A"].value - 1.0

    @property
    def c0_volts_change(self) -> float:
        """How c0 changes with that A, fraction (c0 goes as 1/A)."""
        return self.c0_at_drive_volts / self.c0_chain - 1.0


@lru_cache(maxsize=1)
def part_b_plant() -> ZohConsistency:
    """The report's printed Part B plant (eq. 21) checked against the zero-order hold.

    Returns
    -------
    labkit.plant.ZohConsistency
        The printed g, z1 and a at the report's T, the B its pole means and the zero
        that goes with that pole (:func:`labkit.plant.zoh_consistency`).
    """
    from labkit.plant import zoh_consistency

    return zoh_consistency(PRINTED["b_g"].value, PRINTED["b_z1"].value, PRINTED["b_a"].value, PRINTED["T"].value)


def _zoh_x_for_zero(z1: float) -> float:
    """The x = T/B whose zero-order hold puts the zero at −z1 (z1 falls from 1 as x grows)."""
    from scipy.optimize import brentq

    from labkit.plant import velocity_plant

    return brentq(lambda x: velocity_plant(1.0, 1.0, x).z1 - z1, 1e-6, 50.0, xtol=1e-15, rtol=1e-15)


def _step_overshoot(outer: Any, K: float) -> float:
    """The overshoot (fraction) of the closed position loop's step response at gain K."""
    import control
    import numpy as np

    T = outer.inner.plant.T_s
    n = int(math.ceil(60.0 * outer.closed_loop_tau_s / T))
    closed = control.feedback(K * outer.G, 1)
    y = np.asarray(control.forced_response(closed, T=np.arange(n) * T, U=np.ones(n)).outputs, dtype=float)
    return max(float(y.max()) - 1.0, 0.0)


@lru_cache(maxsize=1)
def slips() -> Slips:
    """What each of the report's slips amounts to.

    Returns
    -------
    Slips
        The same object on every call.
    """
    from labkit.design import closed_loop_poles

    design = audit().design
    o = design.outer
    p = {key: q.value for key, q in PRINTED.items()}
    kv = PRINTED["Kv"]
    B = PRINTED["B"]
    B_range = (B.value - B.half_step, B.value + B.half_step)
    ends = [report_lab(B=b).design for b in B_range]
    A_true = p["A"] * REPORT_DRIVE_VOLTS / STEP_DRIVE_VOLTS
    at_volts = report_lab(A=A_true).design
    T = p["T"]
    x_zero = _zoh_x_for_zero(p["b_z1"])
    zoh = part_b_plant()
    chain = _design_numbers(design)
    return Slips(
        Kv_chain=design.plant.Kv_rad_per_s_per_V,
        A_for_printed_Kv=((kv.value - kv.half_step) / RAD_PER_COUNT, (kv.value + kv.half_step) / RAD_PER_COUNT),
        B_range_s=B_range,
        c0_for_B_range=tuple(d.inner.c0 for d in ends),
        K_for_B_range=tuple(d.outer.K_break for d in ends),
        drive_volts=STEP_DRIVE_VOLTS,
        A_at_drive_volts=A_true,
        c0_at_drive_volts=at_volts.inner.c0,
        K_at_drive_volts=at_volts.outer.K_break,
        k_without_2=o.k_outer / RIG_GAIN_FACTOR,
        double_K_poles=closed_loop_poles(o, 2.0 * o.K_break),
        double_K_overshoot=_step_overshoot(o, 2.0 * o.K_break),
        K_break=o.K_break,
        z_break=o.z_break,
        printed_K_poles=closed_loop_poles(o, p["K"]),
        b_B_from_pole_s=zoh.B_s,
        b_z1_for_pole=zoh.z1_zoh,
        b_pole_for_z1=math.exp(-x_zero),
        b_B_from_zero_s=T / x_zero,
        largest_coefficient_change=max(abs(p[k] / chain[k] - 1.0) for k in ("a1", "a2", "c0", "c1")),
        K_change=p["K"] / o.K_break - 1.0,
        c0_chain=design.inner.c0,
    )


# ----------------------------------------------------------------------------- a lab against the report


@dataclass(frozen=True)
class Difference:
    """One of the design's inputs, in a lab and in the report (an input in which they differ, when ``same`` is False).

    Attributes
    ----------
    key : str
        ``"arm"`` (mm), ``"T"``, ``"tau"`` (s) or ``"gear"``.
    lab : float or None
        The lab's value (None: not known, e.g. no arm can be told).
    report : float
        The report's.
    same : bool
        True when the lab's value is the report's (to 1 part in 10⁹).
    """

    key: str
    lab: float | None
    report: float
    same: bool = False


@dataclass(frozen=True)
class LabComparison:
    """How a lab stands to the report's design.

    Attributes
    ----------
    same : bool
        True when the lab designs for the report's arm, sample time, time constant and
        gear ratio: only then are its numbers comparable with the printed ones.
    inputs : tuple of Difference
        The four inputs (arm, T, tau, gear), the lab's beside the report's, each with its ``same``.
    plant : str
        Where the lab's A and B come from: ``"given"`` (in its lab file or in code),
        ``"virtual"`` (a fit of one of the virtual rig's shipped step tests) or
        ``"file"`` (a fit of another step test, a measurement if it came from a rig).
    plant_is_reports : bool
        True when the lab gives the report's own A and B.
    numbers : Mapping[str, float]
        The lab's value of each printed design number, and of ``A`` and ``B``; empty
        when the lab is not the report's design.
    """

    same: bool
    inputs: tuple[Difference, ...]
    plant: str
    plant_is_reports: bool
    numbers: Mapping[str, float]

    @property
    def differences(self) -> tuple[Difference, ...]:
        """The inputs in which the lab differs from the report (empty when :attr:`same`)."""
        return tuple(d for d in self.inputs if not d.same)

    @property
    def n_same(self) -> int:
        """How many of the four inputs are the report's."""
        return sum(d.same for d in self.inputs)

    @property
    def case(self) -> str:
        """What the lab's numbers beside the printed ones can show, by where its plant comes from.

        ``"reports"`` (the report's own A and B: the chain on the report's inputs again),
        ``"given"`` (other A and B given), ``"virtual"`` (a fit of a virtual-rig file) or
        ``"file"`` (a fit of another step test).
        """
        return "reports" if self.plant_is_reports else self.plant


def compare_lab(lab: Lab) -> LabComparison:
    """Is ``lab`` the report's design, and what are its numbers beside the printed ones?

    The lab is the report's design when its design arm (:attr:`labkit.lab.Lab.design_arm_mm`),
    sample time, time constant and gear ratio are the report's (445 mm, 8 ms, 41 ms, 38.4).
    Its A and B may differ: they are what the comparison is about.

    Parameters
    ----------
    lab : labkit.lab.Lab

    Returns
    -------
    LabComparison
    """
    arm = lab.design_arm_mm
    checks = (("arm", arm, PRINTED["arm"].value), ("T", lab.T_s, INPUTS["T"]), ("tau", lab.tau_s, INPUTS["tau"]),
              ("gear", lab.gear_ratio, INPUTS["gear_ratio"]))
    inputs = tuple(Difference(key, ours, theirs, ours is not None and math.isclose(ours, theirs, rel_tol=1e-9))
                   for key, ours, theirs in checks)
    plant = "given" if lab.plant_given else ("virtual" if lab.virtual_step else "file")
    same = all(d.same for d in inputs)
    return LabComparison(
        same=same,
        inputs=inputs,
        plant=plant,
        plant_is_reports=lab.plant_given and (lab.A, lab.B) == (INPUTS["A"], INPUTS["B"]),
        numbers=MappingProxyType(_design_numbers(lab.design) if same else {}),
    )


# ----------------------------------------------------------------------------- the report's lab file


def lab_toml(run_a: str = "A_YOURS.M", run_b: str = "B_YOURS.M", step_b: str = "ROT335.M") -> str:
    """A lab file for the report's design, its plant given as A and B (written by :func:`labkit.config.lab_text`).

    Parameters
    ----------
    run_a, run_b : str
        The Part A and Part B runs it names (they need not exist yet).
    step_b : str
        The step test of the Part B arm (it must exist when the file is read).

    Returns
    -------
    str
        The text of the lab file.
    """
    number = {key: int(p.text) if p.decimals == 0 else p.value for key, p in PRINTED.items()}
    return lab_text(
        comment="The report's design, with its plant given as the numbers it read off its plot.",
        design={"A": number["A"], "B": number["B"], "sample_time": number["T"], "tau": number["tau"],
                "gear_ratio": number["gear"]},
        part_a={"run_file": run_a, "arm_mm": number["arm"]},
        part_b={"run_file": run_b, "step_file": step_b, "arm_mm": number["arm_b"]})
