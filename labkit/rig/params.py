"""The virtual rig's parameters: :class:`RigParams`, their TOML file and the shipped default.

The shipped parameters are package data (``labkit.shipped``, the repository's
``data/rig_params.toml``), found where :data:`labkit.config.SHIPPED_DIR` finds the shipped lab, so they
work in an installed package as in a clone. :func:`params_text` gives a parameter file's text,
:func:`save_params` writes it, :func:`load_params` reads and checks it. :class:`Switches` says which of the model's
non-idealities a simulation includes (:data:`FULL`: all, :data:`IDEAL`: none).
"""

from __future__ import annotations

import math
import tomllib
import warnings
from dataclasses import dataclass, fields, replace
from pathlib import Path
from typing import Any

from labkit.config import SHIPPED_DIR
from labkit.errors import LabkitError
from labkit.io import atomic_write
from labkit.units import RAD_PER_COUNT, VOLTS_PER_PWM

#: The arm lengths the parameters were calibrated on, mm (outside: RigWarning).
ARM_RANGE_MM = (225.0, 445.0)
#: The shipped rig parameters (package data ``labkit.shipped``).
DEFAULT_PARAMS_PATH = SHIPPED_DIR / "rig_params.toml"

#: Amplifier supply, V (±128 PWM units).
_SUPPLY_VOLTS = 128 * VOLTS_PER_PWM
#: Parameters that may be negative.
_SIGNED = ("step_initial_play_fraction", "run_initial_play_fraction", "reversal_volts")


class RigWarning(UserWarning):
    """The virtual rig is used outside what it was calibrated for (e.g. arm length)."""


@dataclass(frozen=True)
class RigParams:
    """Physical parameters of the virtual rig (SI units, named in each field).

    The defaults are the calibration's documented starting point (rounded values of
    an earlier fit); the fitted values live in data/rig_params.toml.

    Attributes
    ----------
    armature_resistance_ohm : float
        Armature resistance R, Ω. Not identifiable from speed data alone (it sets the
        scale of torques and inertias); fixed by assumption, not fitted.
    emf_constant_V_s_per_rad : float
        Back-EMF constant ke, V·s/rad (= torque constant kt, N·m/A).
    motor_inertia_kg_m2 : float
        Rotor inertia J_m, kg·m².
    motor_viscous_N_m_s_per_rad : float
        Mechanical viscous friction of the motor, N·m·s/rad.
    motor_coulomb_N_m : float
        Coulomb friction of the motor, N·m.
    gear_ratio : float
        Motor turns per output turn (documented 38.4; the fit lands close to it).
        The closed-loop files' count ratio reads 37.7–38.0 because of the encoder
        slip below.
    backlash_motor_rad : float
        Total play of the gear train, rad at the motor shaft.
    shaft_stiffness_N_m_per_rad : float
        Compliance of gear and shaft, N·m/rad at the motor shaft.
    shaft_damping_N_m_s_per_rad : float
        Damping of that compliance, N·m·s/rad at the motor shaft.
    arm_hub_inertia_kg_m2 : float
        Output-side inertia that does not depend on the arm length, kg·m².
    arm_tip_mass_kg : float
        Mass at radius L (the sliding part of the arm), kg.
    arm_rod_density_kg_per_m : float
        Linear density of a rod of length L, kg/m (inertia ρ L³/3).
    arm_viscous_N_m_s_per_rad : float
        Viscous friction at the output shaft, N·m·s/rad.
    arm_coulomb_N_m : float
        Coulomb friction at the output shaft, N·m.
    computation_delay_s : float
        Delay between sampling the encoders and the new PWM reaching the motor, s
        (used when the ``delay`` switch is on; also the drive onset of step tests).
    step_initial_play_fraction, run_initial_play_fraction : float
        Where in the play the motor starts a step test / a closed-loop run, −1 … 1
        (−1: against the flank behind the direction of the first move, so it crosses
        the whole play first; +1: already against the driving flank).
    reversal_volts : float
        What reaches the armature in a step test after the logged drive reversal
        (logged −127), V, until the motor first stops; then 0 V (the drive is cut).
        0 is a shorted armature; the fit gives a small negative value.
    reversal_braking : float
        Extra braking after a step test's reversal, as a fraction of the back-EMF fed
        to the armature with reversed sign (V = reversal_volts − reversal_braking·ke·ω);
        0: none.
    encoder_slip_counts : float
        Counts the closed-loop program's motor reading loses once per motor turn
        (its runs count 8192 − slip per turn: the logged motor/output ratio is
        38.4·(8192 − slip)/8192 ≈ 37.8 instead of the gear's 38.4). The step-test files
        do not show it, so step tests are simulated without it.
    encoder_slip_phase_counts : float
        Motor angle (counts, 0 … 8192, from the run's start) where the loss happens;
        it depends on where the run started, so :func:`labkit.rig.replay` and
        :func:`labkit.rig.gap_shares` estimate it from the logged run; the shipped
        value (A_MORRIS.M's) is used when simulating without a logged run.
    """

    armature_resistance_ohm: float = 8.0
    emf_constant_V_s_per_rad: float = 0.103
    motor_inertia_kg_m2: float = 4.6e-5
    motor_viscous_N_m_s_per_rad: float = 0.0
    motor_coulomb_N_m: float = 0.0045
    gear_ratio: float = 38.6
    backlash_motor_rad: float = 0.94
    shaft_stiffness_N_m_per_rad: float = 1.18
    shaft_damping_N_m_s_per_rad: float = 0.0011
    arm_hub_inertia_kg_m2: float = 0.080
    arm_tip_mass_kg: float = 0.02
    arm_rod_density_kg_per_m: float = 4.9
    arm_viscous_N_m_s_per_rad: float = 0.118
    arm_coulomb_N_m: float = 0.016
    computation_delay_s: float = 1e-4
    step_initial_play_fraction: float = -0.25
    run_initial_play_fraction: float = 0.69
    reversal_volts: float = -0.47
    encoder_slip_counts: float = 119.0
    encoder_slip_phase_counts: float = 7168.0
    reversal_braking: float = 0.22

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not isinstance(v, (int, float)) or not math.isfinite(v):
                raise LabkitError(f"rig parameter {f.name}: expected a finite number, got {v!r}")
        positive = ("armature_resistance_ohm", "emf_constant_V_s_per_rad", "motor_inertia_kg_m2", "gear_ratio")
        for name in positive:
            if getattr(self, name) <= 0:
                raise LabkitError(f"rig parameter {name}: must be > 0, got {getattr(self, name)!r}")
        for f in fields(self):
            if f.name in positive or f.name in _SIGNED:
                continue
            if getattr(self, f.name) < 0:
                what = "an inertia" if "inertia" in f.name else "a backlash" if "backlash" in f.name else "a value"
                raise LabkitError(
                    f"rig parameter {f.name}: {what} cannot be negative, got {getattr(self, f.name)!r}"
                )
        if not -_SUPPLY_VOLTS <= self.reversal_volts <= _SUPPLY_VOLTS:
            raise LabkitError(f"rig parameter reversal_volts: expected -24 … 24 V, got {self.reversal_volts!r}")
        for name in ("step_initial_play_fraction", "run_initial_play_fraction"):
            if not -1.0 <= getattr(self, name) <= 1.0:
                raise LabkitError(f"rig parameter {name}: expected -1 … 1, got {getattr(self, name)!r}")

    def as_dict(self) -> dict[str, float]:
        """The parameters as a plain dict (name → float)."""
        return {f.name: float(getattr(self, f.name)) for f in fields(self)}

    def first_order(self, arm_mm: float, viscous: bool = True) -> tuple[float, float]:
        """The first-order speed model the parameters reduce to (rigid, no play, no Coulomb friction).

        Parameters
        ----------
        arm_mm : float
            Arm length, mm.
        viscous : bool
            Include the mechanical viscous friction (False: the ``friction`` switch off).

        Returns
        -------
        (A, B) : tuple of float
            A in motor counts/s per volt, B in s (``first_order_speed`` convention).
        """
        kt = ke = self.emf_constant_V_s_per_rad
        R, N = self.armature_resistance_ohm, self.gear_ratio
        total = self.motor_inertia_kg_m2 + arm_inertia_kg_m2(self, arm_mm) / N**2
        damping = kt * ke / R
        if viscous:
            damping += self.motor_viscous_N_m_s_per_rad + self.arm_viscous_N_m_s_per_rad / N**2
        return (kt / R) / damping / RAD_PER_COUNT, total / damping


def arm_inertia_kg_m2(params: RigParams, arm_mm: float) -> float:
    """Output-side inertia of hub and arm for an arm length.

    Parameters
    ----------
    params : RigParams
    arm_mm : float
        Arm length, mm (the course uses 225, 335 and 445).

    Returns
    -------
    float
        ``J_hub + m_tip L² + ρ L³ / 3``, kg·m², L in m.
    """
    L = float(arm_mm) / 1000.0
    return params.arm_hub_inertia_kg_m2 + params.arm_tip_mass_kg * L**2 + params.arm_rod_density_kg_per_m * L**3 / 3


def check_arm(arm_mm: Any, warn: bool = True) -> float:
    """An arm length as a float; LabkitError if it is not a positive number, RigWarning outside the calibration.

    Parameters
    ----------
    arm_mm : float
        Arm length, mm.
    warn : bool
        Warn (:class:`RigWarning`) for an arm outside the calibrated lengths (False: check only).

    Returns
    -------
    float
    """
    try:
        arm = float(arm_mm)
    except (TypeError, ValueError):
        raise LabkitError(f"arm length: expected a number of mm, got {arm_mm!r}") from None
    if not math.isfinite(arm) or arm <= 0:
        raise LabkitError(f"arm length: expected a positive number of mm, got {arm_mm!r}")
    lo, hi = ARM_RANGE_MM
    if warn and not lo <= arm <= hi:
        warnings.warn(
            f"arm length {arm:g} mm is outside the calibrated 225–445 mm: the virtual rig extrapolates",
            RigWarning,
            stacklevel=3,
        )
    return arm


_PARAM_COMMENTS = {
    "armature_resistance_ohm": "ohm, assumed (sets the scale; not fitted)",
    "emf_constant_V_s_per_rad": "V s/rad = N m/A",
    "motor_inertia_kg_m2": "kg m^2",
    "motor_viscous_N_m_s_per_rad": "N m s/rad",
    "motor_coulomb_N_m": "N m",
    "gear_ratio": "motor turns per output turn (the runs' counts read ~37.8: see encoder_slip_counts)",
    "backlash_motor_rad": "total play, rad at the motor shaft",
    "shaft_stiffness_N_m_per_rad": "N m/rad at the motor shaft",
    "shaft_damping_N_m_s_per_rad": "N m s/rad at the motor shaft",
    "arm_hub_inertia_kg_m2": "kg m^2 at the output shaft",
    "arm_tip_mass_kg": "kg at radius L",
    "arm_rod_density_kg_per_m": "kg/m, rod of length L",
    "arm_viscous_N_m_s_per_rad": "N m s/rad at the output shaft",
    "arm_coulomb_N_m": "N m at the output shaft",
    "computation_delay_s": "s",
    "step_initial_play_fraction": "-1 ... 1, where in the play the motor starts a step test",
    "run_initial_play_fraction": "-1 ... 1, where in the play the motor starts a closed-loop run",
    "reversal_volts": "V on the armature after a step test's logged reversal, until the motor stops",
    "encoder_slip_counts": "motor counts the closed-loop reading loses per motor turn",
    "encoder_slip_phase_counts": "motor angle of the loss, counts from the start of A_MORRIS.M",
    "reversal_braking": "extra braking after the reversal, fraction of the back-EMF",
}


def read_params_file(path: str | Path | None = None) -> tuple[Path, dict]:
    """A rig parameter file's path and its TOML, read as text (LabkitError naming the file if it cannot be).

    Used by :func:`load_params` (the ``[rig]`` table) and by :mod:`labkit.rig.fidelity` (its
    ``[fidelity]`` table).

    Parameters
    ----------
    path : str or Path, optional
        A TOML file of rig parameters; None for the shipped one (:data:`DEFAULT_PARAMS_PATH`).

    Returns
    -------
    (Path, dict)
        The file read (``path`` or the default, as a Path) and its whole TOML document, every table
        in it, unchecked.

    Raises
    ------
    LabkitError
        The file is missing, unreadable, not UTF-8 or not valid TOML.
    """
    p = Path(path) if path is not None else DEFAULT_PARAMS_PATH
    try:
        return p, tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LabkitError(f"{p}: rig parameter file not found") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise LabkitError(f"{p}: cannot read the rig parameters: {exc}") from None


def load_params(path: str | Path | None = None) -> RigParams:
    """Read the rig parameters from a TOML file (table ``[rig]``).

    Parameters
    ----------
    path : str or Path, optional
        As for :func:`read_params_file`.

    Returns
    -------
    RigParams
        Every field of the ``[rig]`` table, as a float.

    Raises
    ------
    LabkitError
        What :func:`read_params_file` raises; no ``[rig]`` table, a key of it that is not a field
        of RigParams or a field it lacks, a value that is not a number or is impossible.
    """
    p, doc = read_params_file(path)
    table = doc.get("rig")
    if not isinstance(table, dict):
        raise LabkitError(f"{p}: expected a [rig] table")
    names = {f.name for f in fields(RigParams)}
    unknown = sorted(set(table) - names)
    missing = sorted(names - set(table))
    if unknown or missing:
        raise LabkitError(f"{p}: [rig] has unknown keys {unknown} / lacks keys {missing}")
    try:
        return RigParams(**{k: float(v) for k, v in table.items()})
    except (TypeError, ValueError) as exc:
        raise LabkitError(f"{p}: {exc}") from None
    except LabkitError as exc:
        raise LabkitError(f"{p}: {exc}") from None


def params_text(params: RigParams, comment: str = "") -> str:
    """The text of a parameter file (TOML, table ``[rig]``), each value with its unit.

    Parameters
    ----------
    params : RigParams
    comment : str
        Lines put at the top of the file as ``#`` comments (e.g. the refit command).

    Returns
    -------
    str
        What :func:`load_params` reads back as ``params``.
    """
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines += ["", "[rig]"]
    for name, value in params.as_dict().items():
        lines.append(f"{name} = {value!r}  # {_PARAM_COMMENTS[name]}")
    return "\n".join(lines) + "\n"


def save_params(params: RigParams, path: str | Path, comment: str = "") -> None:
    """Write a parameter file (:func:`params_text`).

    Parameters
    ----------
    params : RigParams
    path : str or Path
    comment : str
        Lines put at the top of the file as ``#`` comments.

    Notes
    -----
    The file is written atomically (:func:`labkit.io.atomic_write`): an interrupted
    write leaves the old file, never half of the new one.
    """
    atomic_write(path, params_text(params, comment).encode("utf-8"))


@dataclass(frozen=True)
class Switches:
    """Which non-idealities the model includes (True: on).

    Attributes
    ----------
    saturation : bool
        The rig software's ±126 PWM clip (off: any PWM, any voltage).
    backlash : bool
        The play of the gear train (off: zero play).
    compliance : bool
        The elastic shaft/gear (off: rigid).
    friction : bool
        Coulomb and mechanical viscous friction (off: only the motor's electrical
        damping remains).
    quantisation : bool
        Whole encoder counts and whole PWM units (off: continuous).
    delay : bool
        The computation delay ``computation_delay_s`` (off: none).
    coefficient_rounding : bool
        The controller as typed into the rig (:func:`labkit.units.typed`; off: as given).
    encoder_slip : bool
        The closed-loop program's motor count losing ``encoder_slip_counts`` once per
        motor turn (the report's "encoder error"; off: a perfect count).
    """

    saturation: bool = True
    backlash: bool = True
    compliance: bool = True
    friction: bool = True
    quantisation: bool = True
    delay: bool = True
    coefficient_rounding: bool = True
    encoder_slip: bool = True

    @classmethod
    def names(cls) -> tuple[str, ...]:
        """Names of the switches, in order."""
        return tuple(f.name for f in fields(cls))

    @classmethod
    def none(cls) -> "Switches":
        """All non-idealities off: the report's linear model."""
        return cls(**{n: False for n in cls.names()})

    @classmethod
    def only(cls, name: str) -> "Switches":
        """Only the non-ideality ``name`` on."""
        if name not in cls.names():
            raise LabkitError(f"unknown switch {name!r}; expected one of {', '.join(cls.names())}")
        return replace(cls.none(), **{name: True})


FULL = Switches()
IDEAL = Switches.none()
