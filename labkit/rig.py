"""The virtual rig: a nonlinear physical model of the position-control rig.

The model is what makes the files in ``data/`` (the course's own measured files may
not be shipped) and what measures, switch by switch, how much each non-ideality
adds to the gap between the report's linear simulation and the experiment.

Public functions (the command line in :mod:`labkit.cli` calls the first two)
-----------------------------------------------------------------------------
``make_data(out_dir=None, params=None) -> list[Path]``
    Write ROT225/335/445.M, A_VIRTUAL.M, B_VIRTUAL.M, INPUT.TXT and, when the folder
    has none, lab.toml.
``replay(run, arm_mm, controller=None, *, params=None, switches=FULL, dt_s=0.001) -> Replay``
    Run a logged run's set points on the model (controller None: identified from
    the run with :func:`labkit.controllaw.identify_run`); ``Replay.rms_counts``,
    ``Replay.pwm_match_within_2``.
``gap_shares(run, arm_mm, controller=None, *, params=None, dt_s=0.001) -> GapShares``
    Each non-ideality switched on alone: its share of the simulation–experiment gap.
``simulate_step_test(params, arm_mm, *, switches=FULL, dt_s=0.0005, seed=None) -> StepSim``
``simulate_run(params, arm_mm, setpoint_counts, controller, *, T_s=0.008, switches=FULL,
dt_s=0.001, seed=None) -> RunSim``
``simulate_runs_batch(params, arm_mm, setpoint_counts, controllers, *, T_s=0.008,
switches=FULL, dt_s=0.001) -> BatchRuns``
    The batched simulator: every argument but the set points may be a sequence,
    one entry per member of the batch. Physics, encoders and law run in one
    numba-compiled kernel (``cache=True``), one loop over the members, so a single
    run and a batch go through the same code.
``step_fidelity(measured, simulated) -> StepFidelity``
``load_params(path=None) -> RigParams``, ``save_params(params, path, comment="")``
``python -m labkit.rig calibrate [--data DIR] [--out FILE]`` refits data/rig_params.toml
(see :mod:`labkit.rig_calibrate`).

The model
---------
Everything is simulated with a fixed physics step (default 1 ms for closed-loop runs,
0.5 ms for the 2 ms step tests) under the rig software's law, which runs once per
control period T:

* PWM amplifier: ``V = 24 * pwm / 128`` volts on the armature.
* DC motor (armature resistance R, back-EMF constant ke = torque constant kt, motor
  inertia J_m, viscous b_m and Coulomb friction): ``J_m dω_m/dt = kt (V − ke ω_m)/R −
  b_m ω_m − T_cm sgn ω_m − τ_s``. The armature inductance is neglected.
* Gear train: backlash (total play ``backlash_motor_rad`` at the motor shaft) in
  series with a compliant shaft (stiffness k, damping c, at the motor shaft); the
  shaft torque τ_s only pushes, never pulls, across the play.
* Arm and output shaft, inertia ``J_arm(L) = J_hub + m_tip L² + ρ L³/3`` (a hub, a
  sliding mass at radius L and a rod of linear density ρ and length L), with viscous
  and Coulomb friction, seen at the motor through the gear ratio N.
* Encoders: 8192 counts/rev on the motor and on the output shaft; the counts are
  whole numbers and the motor speed is the change of counts over one sample.
* The drive reversal of the step tests: the files log −127 after 1 s, but the motor
  coasts to rest much as if the armature were shorted; the model applies a small
  fitted braking voltage (``reversal_volts`` − ``reversal_braking``·ke·ω) until the
  motor stops, then 0 V.
* Encoder slip: the closed-loop files' motor count loses ``encoder_slip_counts`` once
  per motor turn (their count ratio reads ≈ 37.8 for a 38.4 gear, and the logged speed
  dips once per turn); step tests are simulated without it (their files show none).

Each integration step treats the shaft spring-damper implicitly (so a rigid shaft,
the "compliance off" case, is as stable as a soft one) and the Coulomb friction as a
speed decrement that cannot reverse the motion (so sticking is exact).

Non-idealities and their switches (:class:`Switches`): saturation (the ±126 clip),
backlash, compliance, friction, quantisation (integer counts and PWM), computation
delay (``computation_delay_s`` between reading the encoders and applying the PWM),
coefficient rounding (the controller's coefficients rounded to 5 decimals and K
to 2, as typed into the rig) and encoder slip (the report's "encoder error").
With all switches off the model reduces to the report's first-order plant,
A = 8192/(2π ke), B = R (J_m + J_arm/N²)/(kt ke) (:meth:`RigParams.first_order`),
and the closed loop to the report's linear diagram (tests check both).
"""

from __future__ import annotations

import math
import sys
import tomllib
import warnings
from dataclasses import dataclass, fields, replace
from importlib import resources
from pathlib import Path
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Mapping, Sequence

import numpy as np
import pandas as pd
from numba import njit

from labkit.units import COUNTS_PER_REV, PWM_PER_VOLT, RAD_PER_COUNT, VOLT_LIMIT
from labkit.errors import LabkitError
from labkit.io import atomic_write

if TYPE_CHECKING:  # pragma: no cover
    from labkit.controllaw import RigController
    from labkit.io import LabFile

__all__ = [
    "ARM_RANGE_MM",
    "COUNTS_PER_REV",
    "FULL",
    "IDEAL",
    "BatchRuns",
    "GapShares",
    "Replay",
    "RigParams",
    "RigWarning",
    "RunSim",
    "StepFidelity",
    "StepSim",
    "Switches",
    "arm_inertia_kg_m2",
    "course_profile",
    "estimate_slip_phase",
    "gap_shares",
    "law_step_arrays",
    "load_params",
    "make_data",
    "replay",
    "report_controller",
    "round_controller",
    "save_params",
    "simulate_run",
    "simulate_runs_batch",
    "simulate_step_test",
    "simulate_step_tests_batch",
    "step_fidelity",
]

# COUNTS_PER_REV, RAD_PER_COUNT, PWM_PER_VOLT and VOLT_LIMIT (the ±126-unit clip in
# volts) are the rig software's, imported from labkit.controllaw, not redefined here.
#: Amplifier supply, V (±128 PWM units = ±24 V).
SUPPLY_VOLTS = 128.0 / PWM_PER_VOLT
#: Volts per PWM unit (24/128 = 0.1875, exact in binary).
VOLTS_PER_PWM = 1.0 / PWM_PER_VOLT
ARM_RANGE_MM = (225.0, 445.0)

#: Step tests: +127 for 1 s, then −127 logged (a small braking voltage applied), 720 rows at 2 ms.
STEP_T_S = 0.002
STEP_ROWS = 720
STEP_PWM = 127
STEP_DRIVE_S = 1.0
STEP_FLAG = 18
#: Closed-loop runs: the course's profile, 2000 rows at 8 ms.
RUN_T_S = 0.008
RUN_ROWS = 2000
PROFILE_LEVELS = (3072, 1024, 2048, 2560, 0)
PROFILE_HOLD = 400

#: The shipped rig parameters (package data ``labkit.shipped``).
DEFAULT_PARAMS_PATH = Path(str(resources.files("labkit.shipped") / "rig_params.toml"))
DATA_SEED = 20240607
#: The report's design (A = 11667, B = 0.143, T = 8 ms, tau = 41 ms, gear 38.4).
REPORT_DESIGN = dict(A=11667.0, B=0.143, T=0.008, tau=0.041, gear_ratio=38.4)

#: Stiffness multiplier that stands for a rigid shaft (compliance switched off).
_RIGID_FACTOR = 1.0e4


_SIGNED = ("step_initial_play_fraction", "run_initial_play_fraction", "reversal_volts")


class RigWarning(UserWarning):
    """The virtual rig is used outside what it was calibrated for (e.g. arm length)."""


# ----------------------------------------------------------------------------- parameters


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
        it depends on where the run started, so :func:`replay` estimates it from
        the logged run.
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
        if not -SUPPLY_VOLTS <= self.reversal_volts <= SUPPLY_VOLTS:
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


def _check_arm(arm_mm: Any) -> float:
    try:
        arm = float(arm_mm)
    except (TypeError, ValueError):
        raise LabkitError(f"arm length: expected a number of mm, got {arm_mm!r}") from None
    if not math.isfinite(arm) or arm <= 0:
        raise LabkitError(f"arm length: expected a positive number of mm, got {arm_mm!r}")
    lo, hi = ARM_RANGE_MM
    if not lo <= arm <= hi:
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


def load_params(path: str | Path | None = None) -> RigParams:
    """Read the rig parameters from a TOML file (table ``[rig]``).

    Parameters
    ----------
    path : str or Path, optional
        Default ``data/rig_params.toml`` of the repository.

    Returns
    -------
    RigParams

    Raises
    ------
    LabkitError
        Missing or unreadable file, unknown or missing keys, impossible values.
    """
    p = Path(path) if path is not None else DEFAULT_PARAMS_PATH
    try:
        doc = tomllib.loads(p.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise LabkitError(f"{p}: rig parameter file not found") from None
    except (OSError, UnicodeDecodeError, tomllib.TOMLDecodeError) as exc:
        raise LabkitError(f"{p}: cannot read the rig parameters: {exc}") from None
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


def save_params(params: RigParams, path: str | Path, comment: str = "") -> None:
    """Write rig parameters as TOML (table ``[rig]``), with a header comment.

    Parameters
    ----------
    params : RigParams
    path : str or Path
    comment : str
        Lines put at the top of the file as ``#`` comments (e.g. the refit command).

    Notes
    -----
    The file is written atomically (:func:`labkit.io.atomic_write`): an interrupted
    write leaves the old file, never half of the new one.
    """
    lines = [f"# {line}".rstrip() for line in comment.splitlines()]
    lines += ["", "[rig]"]
    for name, value in params.as_dict().items():
        lines.append(f"{name} = {value!r}  # {_PARAM_COMMENTS[name]}")
    atomic_write(path, ("\n".join(lines) + "\n").encode("utf-8"))


# ----------------------------------------------------------------------------- switches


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
        Controller coefficients rounded to 5 decimals and K to 2 (off: as given).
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


def round_controller(controller: "RigController") -> "RigController":
    """The controller as typed into the rig: coefficients to 5 decimals, K to 2.

    Parameters
    ----------
    controller : RigController

    Returns
    -------
    RigController
    """
    from labkit.controllaw import RigController

    return RigController(*_rounded(_coeffs(controller)))


# ----------------------------------------------------------------------------- batch kernel


def _as_seq(x: Any) -> list:
    return list(x) if isinstance(x, (list, tuple)) else [x]


def _broadcast(*seqs: list) -> list[list]:
    n = max(len(s) for s in seqs)
    out = []
    for s in seqs:
        if len(s) not in (1, n):
            raise LabkitError(f"batch arguments disagree in length: {len(s)} vs {n}")
        out.append(s * n if len(s) == 1 else s)
    return out


def _coefficients(
    params: list[RigParams], arms: list[float], switches: list[Switches], h: float, play: str = "run"
) -> dict:
    """Per-member arrays of the integration coefficients."""
    rows = []
    for p, arm, sw in zip(params, arms, switches):
        R, ke = p.armature_resistance_ohm, p.emf_constant_V_s_per_rad
        kt = ke
        N = p.gear_ratio
        Jm = p.motor_inertia_kg_m2
        Ja = arm_inertia_kg_m2(p, arm) / N**2  # seen at the motor shaft
        bm = p.motor_viscous_N_m_s_per_rad if sw.friction else 0.0
        ba = p.arm_viscous_N_m_s_per_rad / N**2 if sw.friction else 0.0
        tcm = p.motor_coulomb_N_m if sw.friction else 0.0
        tca = p.arm_coulomb_N_m / N if sw.friction else 0.0
        if Ja <= 0:
            # No arm inertia: give it a tiny one so the equations stay regular.
            Ja = 1e-6 * Jm
        k, c = p.shaft_stiffness_N_m_per_rad, p.shaft_damping_N_m_s_per_rad
        Jr = Jm * Ja / (Jm + Ja)
        if not sw.compliance:
            k = max(k, 1.0) * _RIGID_FACTOR
            c = 2.0 * math.sqrt(k * Jr)
        elif k <= 0:
            raise LabkitError("rig parameter shaft_stiffness_N_m_per_rad: must be > 0 with compliance on")
        beta = 0.5 * p.backlash_motor_rad if sw.backlash else 0.0
        rows.append(
            (
                kt / (R * Jm),  # pv: rad/s² per V
                (kt * ke / R + bm) / Jm,  # dm: 1/s
                tcm / Jm * h,  # fm: rad/s per step
                1.0 / Jm,
                1.0 / Ja,
                ba / Ja,
                tca / Ja * h,
                k,
                c,
                beta,
                COUNTS_PER_REV / (2 * math.pi),
                COUNTS_PER_REV / (2 * math.pi * N),
                p.computation_delay_s if sw.delay else 0.0,
                getattr(p, f"{play}_initial_play_fraction") * beta,
            )
        )
    a = np.array(rows, dtype=float).T
    names = ("pv", "dm", "fm", "im", "ia", "da", "fa", "k", "c", "beta", "s_m", "s_o", "delay", "x0")
    co = dict(zip(names, a))
    mu = co["im"] + co["ia"]
    co["hmuk"] = h * mu * co["k"]
    co["denc"] = 1.0 + h * mu * (co["c"] + h * co["k"])
    return co


def _substep_weights(delay: np.ndarray, nsub: int, h: float) -> np.ndarray | None:
    """Share of each physics substep that already sees the new drive, (nsub, B)."""
    if not np.any(delay > 0):
        return None
    j = np.arange(nsub)[:, None]
    return np.clip(((j + 1) * h - delay[None, :]) / h, 0.0, 1.0)


_KERNEL_ROWS = ("pv", "dm", "fm", "im", "ia", "da", "fa", "k", "c", "beta", "hmuk", "denc", "s_m", "s_o")


def _kernel_arrays(co: dict) -> tuple[np.ndarray, np.ndarray]:
    """(state, coefficients) arrays of a batch for the compiled kernel.

    The state rows are the motor angle, motor speed, arm angle and arm speed, all at
    the motor shaft (rad, rad/s); the motor starts at rest at ``x0`` in the play.
    """
    C = np.ascontiguousarray(np.vstack([co[n] for n in _KERNEL_ROWS]), dtype=float)
    S = np.zeros((4, C.shape[1]))
    S[2] = -co["x0"]  # x = thm − tha starts at x0
    return S, C


def _weights_or_empty(W: np.ndarray | None, B: int) -> np.ndarray:
    return np.zeros((0, B)) if W is None else np.ascontiguousarray(W, dtype=float)


# ----------------------------------------------------------------------------- compiled kernel
#
# The physics and the law are written once, as scalar code compiled by numba
# (cache=True: compiled once per machine, then loaded from labkit/__pycache__). The
# batch is a loop over its members inside the compiled code, so one run and a
# thousand runs go through the same lines.


@njit(cache=True, inline="always")
def _substep(thm, wm, tha, wa, pvV, dm, fm, im, ia, da, fa, k, c, beta, hmuk, denc, h):
    """One physics step of one member (angles at the motor shaft, rad; speeds rad/s)."""
    x = thm - tha
    dz = x - min(max(x, -beta), beta)  # compression beyond the play (0 inside it)
    am = pvV - dm * wm
    aa = -da * wa
    # implicit relative velocity update with the spring-damper acting if in contact
    up = (wm - wa + h * (am - aa) - hmuk * dz) / (denc if dz != 0.0 else 1.0)
    ts = k * (dz + h * up) + c * up
    if not ts * dz > 0.0:  # the flanks only push
        ts = 0.0
    wm = wm + h * (am - ts * im)
    wa = wa + h * (aa + ts * ia)
    # Coulomb friction: a speed decrement that cannot reverse the motion
    wm = math.copysign(max(abs(wm) - fm, 0.0), wm)
    wa = math.copysign(max(abs(wa) - fa, 0.0), wa)
    return thm + h * wm, wm, tha + h * wa, wa


@njit(cache=True, inline="always")
def _period(b, S, C, pv_old, pv_new, W, nsub, h):
    """Integrate member ``b`` over one control period of ``nsub`` steps (S: state rows, C: coefficient rows)."""
    thm, wm, tha, wa = S[0, b], S[1, b], S[2, b], S[3, b]
    for j in range(nsub):
        pvV = pv_new if W.shape[0] == 0 else pv_old + (pv_new - pv_old) * W[j, b]
        thm, wm, tha, wa = _substep(
            thm, wm, tha, wa, pvV, C[1, b], C[2, b], C[3, b], C[4, b], C[5, b], C[6, b], C[7, b], C[8, b],
            C[9, b], C[10, b], C[11, b], h,
        )
    S[0, b], S[1, b], S[2, b], S[3, b] = thm, wm, tha, wa


@njit(cache=True)
def _advance_kernel(S, C, V_old, V_new, W, nsub, h):
    """One control period for every member of a batch, in place (the step tests' loop)."""
    for b in range(S.shape[1]):
        _period(b, S, C, C[0, b] * V_old[b], C[0, b] * V_new[b], W, nsub, h)


@njit(cache=True, inline="always")
def _law(err, speed, m1, m2, e1, a1, a2, c0, c1, two_K, quantise, saturate):
    """The rig software's law for one sample: (pwm, m_V, e_rad_s)."""
    # labkit.controllaw.law_step's operations in its order, so both give bit-identical results
    e = err * (two_K * RAD_PER_COUNT) - speed * RAD_PER_COUNT
    m = a1 * m1 + a2 * m2 + c0 * e + c1 * e1
    if saturate:
        m = min(max(m, -VOLT_LIMIT), VOLT_LIMIT)
    raw = m * PWM_PER_VOLT
    pwm = math.copysign(math.floor(abs(raw) + 0.5), raw) if quantise else raw
    return pwm, m, e


@njit(cache=True)
def _law_kernel(err, speed, m1, m2, e1, a1, a2, c0, c1, two_K, quantise, saturate, pwm, m, e):
    for i in range(err.size):
        pwm[i], m[i], e[i] = _law(
            err[i], speed[i], m1[i], m2[i], e1[i], a1[i], a2[i], c0[i], c1[i], two_K[i], quantise[i], saturate[i]
        )


@njit(cache=True)
def _runs_kernel(S, C, L, quant, sat, enc, sp, W, nsub, h, T_s, any_slip, mc_log, oc_log, pwm_log):
    """Closed-loop runs of a batch: per member, per sample read the encoders, apply the law, integrate.

    L: (5, B) law coefficients; enc: (7, B) rows off_m, off_o, base_m, base_o, slip,
    phase, slip0 (the encoder model); the logs are (samples, B).
    """
    n = sp.size
    s_m_row, s_o_row = 12, 13
    for b in range(S.shape[1]):
        tha0 = S[2, b]
        m1 = m2 = e1 = 0.0
        V_old = 0.0
        mc_prev = 0.0
        pv = C[0, b]
        for kk in range(n):
            mraw = S[0, b] * C[s_m_row, b]
            if any_slip:
                mraw = mraw - enc[4, b] * math.floor((mraw - enc[5, b]) / COUNTS_PER_REV) + enc[6, b]
            oraw = (S[2, b] - tha0) * C[s_o_row, b]
            if quant[b]:
                mc = math.floor(mraw + enc[0, b]) - enc[2, b]
                oc = math.floor(oraw + enc[1, b]) - enc[3, b]
            else:
                mc, oc = mraw, oraw
            speed = (mc - mc_prev) / T_s
            mc_prev = mc
            pwm, m, e = _law(sp[kk] - oc, speed, m1, m2, e1, L[0, b], L[1, b], L[2, b], L[3, b], L[4, b], quant[b], sat[b])
            m2, m1, e1 = m1, m, e
            V = pwm * VOLTS_PER_PWM
            mc_log[kk, b] = mc
            oc_log[kk, b] = oc
            pwm_log[kk, b] = pwm
            _period(b, S, C, pv * V_old, pv * V, W, nsub, h)
            V_old = V


def _rounded(c: tuple[float, ...]) -> tuple[float, ...]:
    a1, a2, c0, c1, two_K = c
    return (round(a1, 5), round(a2, 5), round(c0, 5), round(c1, 5), 2.0 * round(two_K / 2.0, 2))


def _law_arrays(controllers: list[tuple[float, ...]], switches: list[Switches]) -> tuple[np.ndarray, ...]:
    rows = [_rounded(c) if sw.coefficient_rounding else c for c, sw in zip(controllers, switches)]
    return tuple(np.array(rows, dtype=float).T)


def law_step_arrays(
    err_counts: np.ndarray,
    speed_counts_per_s: np.ndarray,
    m1: np.ndarray,
    m2: np.ndarray,
    e1: np.ndarray,
    coeffs: tuple[np.ndarray, ...],
    quantise: np.ndarray,
    saturate: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One sample of the rig software's law on arrays (the inlined batch version).

    Parameters
    ----------
    err_counts, speed_counts_per_s : ndarray
        Position error (output counts) and motor speed (counts/s) read this sample.
    m1, m2 : ndarray
        The previous two outputs, V, clipped to ±126 units but not rounded (the
        semantics of :func:`labkit.controllaw.law_step`).
    e1 : ndarray
        The previous velocity error, rad/s.
    coeffs : tuple of ndarray
        a1, a2, c0, c1, two_K.
    quantise, saturate : ndarray of bool
        Round the PWM to whole units / clip it at ±126.

    Returns
    -------
    (pwm, m_V, e_rad_s) : tuple of ndarray
        The drive (PWM units), the clipped output to feed back (V) and e(k).
    """
    args = np.broadcast_arrays(
        *(np.asarray(v, dtype=float) for v in (err_counts, speed_counts_per_s, m1, m2, e1, *coeffs)),
        np.asarray(quantise, dtype=bool), np.asarray(saturate, dtype=bool),
    )
    shape = args[0].shape
    flat = [np.ascontiguousarray(a).ravel() for a in args]
    out = [np.empty(flat[0].size) for _ in range(3)]
    _law_kernel(*flat, *out)  # the same compiled law the simulators run
    pwm, m, e = (o.reshape(shape) for o in out)
    return pwm, m, e


@dataclass(frozen=True)
class BatchRuns:
    """Closed-loop runs of a batch (arrays of shape (samples, members)).

    Attributes
    ----------
    time_s : ndarray
        Sample times k·T, s.
    setpoint_counts : ndarray
        Set point, output counts (samples,).
    motor_counts, output_counts : ndarray
        Encoder readings at each sample, counts.
    motor_speed_counts_per_s : ndarray
        Change of motor counts over one sample / T.
    pwm : ndarray
        The law's output, PWM units.
    """

    time_s: np.ndarray
    setpoint_counts: np.ndarray
    motor_counts: np.ndarray
    output_counts: np.ndarray
    motor_speed_counts_per_s: np.ndarray
    pwm: np.ndarray


def simulate_runs_batch(
    params: RigParams | Sequence[RigParams],
    arm_mm: float | Sequence[float],
    setpoint_counts: Any,
    controllers: "RigController | Sequence[RigController]",
    *,
    T_s: float = RUN_T_S,
    switches: Switches | Sequence[Switches] = FULL,
    dt_s: float = 0.001,
    encoder_offsets: np.ndarray | None = None,
    slip_phase_counts: float | Sequence[float] | None = None,
    warn: bool = True,
) -> BatchRuns:
    """Simulate a batch of closed-loop runs under the rig software's law.

    Parameters
    ----------
    params : RigParams or sequence of RigParams
    arm_mm : float or sequence of float
        Arm length(s), mm.
    setpoint_counts : array_like
        One set point per sample, output counts (shared by the batch).
    controllers : RigController or sequence of RigController
    T_s : float
        Control period, s.
    switches : Switches or sequence of Switches
    dt_s : float
        Physics step, s; T_s must be a whole multiple of it.
    encoder_offsets : ndarray, optional
        (2, B) sub-count phases of the motor and output encoders, in [0, 1)
        (default 0.5: the reading is the nearest whole count).
    slip_phase_counts : float or sequence, optional
        Motor angle of the encoder slip, counts (default the parameters').
    warn : bool
        Warn (RigWarning) about arm lengths outside 225–445 mm.

    Returns
    -------
    BatchRuns
        Arrays of shape (samples, B) with B the longest of the sequences.
    """
    sp = np.asarray(setpoint_counts, dtype=float).ravel()
    if sp.size == 0 or not np.isfinite(sp).all():
        raise LabkitError("set points: expected a non-empty sequence of finite numbers")
    nsub = _substeps(T_s, dt_s)
    h = T_s / nsub
    p_seq, a_seq, c_seq, s_seq = _broadcast(
        _as_params(params), _as_seq(arm_mm), _as_controllers(controllers), _as_seq(switches)
    )
    arms = [_check_arm(a) if warn else float(a) for a in a_seq]
    co = _coefficients(p_seq, arms, s_seq, h)
    coeffs = _law_arrays(c_seq, s_seq)
    quant = np.array([s.quantisation for s in s_seq])
    sat = np.array([s.saturation for s in s_seq])
    B = len(p_seq)
    if encoder_offsets is None:
        off_m = off_o = np.full(B, 0.5)
    else:
        off_m, off_o = _offsets(encoder_offsets, (2, B), f"motor and output encoder × {B} member(s)")
    # counts read: floor(angle·scale + offset) − floor(offset) (zero at the start); continuous if not quantised
    base_m, base_o = np.floor(off_m), np.floor(off_o)
    W = _substep_weights(co["delay"], nsub, h)
    S, C = _kernel_arrays(co)
    slip = np.array([p.encoder_slip_counts if sw.encoder_slip else 0.0 for p, sw in zip(p_seq, s_seq)])
    if slip_phase_counts is None:
        phase = np.array([p.encoder_slip_phase_counts for p in p_seq])
    else:
        phase = np.broadcast_to(np.asarray(slip_phase_counts, dtype=float), (B,)).copy()
    any_slip = bool(np.any(slip > 0))
    slip0 = slip * np.floor(-phase / COUNTS_PER_REV)
    enc = np.ascontiguousarray(np.vstack([off_m, off_o, base_m, base_o, slip, phase, slip0]), dtype=float)
    L = np.ascontiguousarray(np.vstack(coeffs), dtype=float)
    n = sp.size
    mc_log = np.empty((n, B))
    oc_log = np.empty((n, B))
    pwm_log = np.empty((n, B))
    _runs_kernel(
        S, C, L, quant, sat, enc, np.ascontiguousarray(sp), _weights_or_empty(W, B), nsub, h, float(T_s), any_slip,
        mc_log, oc_log, pwm_log,
    )
    speed_log = np.diff(mc_log, axis=0, prepend=np.zeros((1, B))) / T_s
    t = np.arange(n) * T_s
    return BatchRuns(t, sp, mc_log, oc_log, speed_log, pwm_log)


def _offsets(encoder_offsets: Any, shape: tuple[int, ...], what: str) -> np.ndarray:
    """The encoders' sub-count phases as a float array of ``shape``, or LabkitError."""
    try:
        off = np.asarray(encoder_offsets, dtype=float)
    except (TypeError, ValueError):
        raise LabkitError(f"encoder_offsets: expected numbers, shape {shape} ({what})") from None
    if off.shape != shape:
        raise LabkitError(f"encoder_offsets: expected shape {shape} ({what}), got shape {off.shape}")
    if not np.all(np.isfinite(off)):
        raise LabkitError("encoder_offsets: expected finite sub-count phases in [0, 1)")
    return off


def _substeps(T_s: float, dt_s: float) -> int:
    if not (isinstance(T_s, (int, float)) and T_s > 0 and math.isfinite(T_s)):
        raise LabkitError(f"sample time: expected a positive number of s, got {T_s!r}")
    if not (isinstance(dt_s, (int, float)) and dt_s > 0 and math.isfinite(dt_s)):
        raise LabkitError(f"physics step: expected a positive number of s, got {dt_s!r}")
    nsub = round(T_s / dt_s)
    if nsub < 1 or abs(nsub * dt_s - T_s) > 1e-9 * T_s:
        raise LabkitError(f"physics step {dt_s!r} s must divide the sample time {T_s!r} s")
    return nsub


def _as_params(params: Any) -> list[RigParams]:
    seq = list(params) if isinstance(params, (list, tuple)) else [params]
    for p in seq:
        if not isinstance(p, RigParams):
            raise LabkitError(f"rig parameters: expected RigParams, got {type(p).__name__}")
    return seq


def _as_controllers(ctl: Any) -> list[tuple[float, ...]]:
    if isinstance(ctl, (list, tuple)) and ctl and not isinstance(ctl[0], (int, float, np.floating)):
        return [_coeffs(c) for c in ctl]
    return [_coeffs(ctl)]


def _coeffs(ctl: Any) -> tuple[float, ...]:
    """(a1, a2, c0, c1, two_K) of a RigController-like object or a 5-sequence."""
    if all(hasattr(ctl, n) for n in ("a1", "a2", "c0", "c1", "two_K")):
        vals = [ctl.a1, ctl.a2, ctl.c0, ctl.c1, ctl.two_K]
    else:
        try:
            vals = list(ctl)
        except TypeError:
            vals = []
    try:
        out = tuple(float(v) for v in vals)
    except (TypeError, ValueError):
        out = ()
    if len(out) != 5 or not all(math.isfinite(v) for v in out):
        raise LabkitError(f"controller: expected a RigController or five numbers a1,a2,c0,c1,2K, got {ctl!r}")
    return out


def _controller(ctl: Any) -> "RigController":
    from labkit.controllaw import RigController

    if isinstance(ctl, RigController):
        return ctl
    return RigController(*_coeffs(ctl))


# ----------------------------------------------------------------------------- step tests


@dataclass(frozen=True)
class StepSim:
    """A simulated step test in the course's columns.

    Attributes
    ----------
    time_s : ndarray
    motor_counts : ndarray
    motor_speed_counts_per_s : ndarray
        Change of motor counts over one 2 ms sample / T.
    drive_pwm : ndarray
        As logged: +127 for t < 1 s, then −127 (the model brakes gently from 1 s).
    arm_mm : float
    """

    time_s: np.ndarray
    motor_counts: np.ndarray
    motor_speed_counts_per_s: np.ndarray
    drive_pwm: np.ndarray
    arm_mm: float

    def frame(self) -> pd.DataFrame:
        """The run as a DataFrame with :data:`labkit.io.STEP_COLUMNS`."""
        return pd.DataFrame(
            {
                "time_s": self.time_s,
                "motor_counts": self.motor_counts,
                "motor_speed_counts_per_s": self.motor_speed_counts_per_s,
                "drive_pwm": self.drive_pwm,
                "flag": np.full(self.time_s.size, float(STEP_FLAG)),
            }
        )


def simulate_step_tests_batch(
    params: RigParams | Sequence[RigParams],
    arm_mm: float | Sequence[float],
    *,
    switches: Switches | Sequence[Switches] = FULL,
    dt_s: float = 0.0005,
    n_rows: int = STEP_ROWS,
    T_s: float = STEP_T_S,
    drive_s: float = STEP_DRIVE_S,
    encoder_offsets: np.ndarray | None = None,
    warn: bool = True,
) -> np.ndarray:
    """Motor angle in counts at each sample of a batch of step tests, (rows, B).

    Parameters
    ----------
    params, arm_mm, switches
        As in :func:`simulate_runs_batch`.
    dt_s : float
        Physics step, s.
    n_rows, T_s, drive_s : int, float, float
        Rows, sample time (s) and length of the +127 segment (s).
    encoder_offsets : ndarray, optional
        (B,) sub-count encoder phases in [0, 1); None and quantisation on: 0.5.
    warn : bool
        Warn about arm lengths outside 225–445 mm.

    Returns
    -------
    ndarray
        Motor counts (whole numbers where quantisation is on).
    """
    nsub = _substeps(T_s, dt_s)
    h = T_s / nsub
    p_seq, a_seq, s_seq = _broadcast(_as_params(params), _as_seq(arm_mm), _as_seq(switches))
    arms = [_check_arm(a) if warn else float(a) for a in a_seq]
    co = _coefficients(p_seq, arms, s_seq, h, play="step")
    B = len(p_seq)
    quant = np.array([s.quantisation for s in s_seq])
    if encoder_offsets is None:
        off = np.full(B, 0.5)
    else:
        off = _offsets(encoder_offsets, (B,), f"one per member, {B} member(s)")
    # In the step tests the delay is the onset of the drive after the sample instant.
    W = _weights_or_empty(_substep_weights(co["delay"], nsub, h), B)
    S, C = _kernel_arrays(co)
    V_on = np.full(B, STEP_PWM * VOLTS_PER_PWM)
    V_rev = np.array([p.reversal_volts for p in p_seq], dtype=float)
    brake = np.array([p.reversal_braking * p.emf_constant_V_s_per_rad for p in p_seq], dtype=float)
    zero = np.zeros(B)
    stopped = np.zeros(B, dtype=bool)
    n_on = int(round(drive_s / T_s))
    log = np.empty((n_rows, B))
    V_old = zero
    for k in range(n_rows):
        log[k] = S[0] * co["s_m"]
        if k < n_on:
            V = V_on
        else:
            # after the reversal: reversal_volts until the motor first stops, then cut
            stopped |= S[1] <= 0.0
            V = np.where(stopped, 0.0, V_rev - brake * S[1])
        _advance_kernel(S, C, V_old, V, W, nsub, h)
        V_old = V
    q = np.floor(log + off) - np.floor(off)
    return np.where(quant[None, :], q, log)


def simulate_step_test(
    params: RigParams,
    arm_mm: float,
    *,
    switches: Switches = FULL,
    dt_s: float = 0.0005,
    seed: int | None = None,
) -> StepSim:
    """Simulate one step test: +127 for 1 s (then the reversal, logged as −127), 720 rows at 2 ms.

    Parameters
    ----------
    params : RigParams
    arm_mm : float
        Arm length, mm.
    switches : Switches
    dt_s : float
        Physics step, s (must divide 2 ms).
    seed : int, optional
        Seed of the encoder's sub-count phase (None: 0.5, the nearest count).

    Returns
    -------
    StepSim
    """
    off = None if seed is None else np.random.default_rng(seed).uniform(0.0, 1.0, 1)
    counts = simulate_step_tests_batch(params, arm_mm, switches=switches, dt_s=dt_s, encoder_offsets=off)[:, 0]
    t = np.arange(STEP_ROWS) * STEP_T_S
    speed = np.diff(counts, prepend=0.0) / STEP_T_S
    drive = np.where(t < STEP_DRIVE_S - 1e-9, STEP_PWM, -STEP_PWM).astype(float)
    return StepSim(t, counts, speed, drive, float(arm_mm))


@dataclass(frozen=True)
class StepFidelity:
    """Speed RMS of a model against a measured step test, as % of the final speed.

    Attributes
    ----------
    drive_pct : float
        Over the +127 segment (t < 1 s).
    whole_pct : float
        Over the whole file.
    first_50ms_pct : float
        Over t ≤ 50 ms.
    final_speed_counts_per_s : float
        The measured final speed (mean over the last 0.1 s of the +127 segment).
    """

    drive_pct: float
    whole_pct: float
    first_50ms_pct: float
    final_speed_counts_per_s: float


def step_fidelity(time_s: Any, measured_speed: Any, simulated_speed: Any) -> StepFidelity:
    """Compare simulated and measured step-test speeds (the issue's three figures).

    Parameters
    ----------
    time_s : array_like
        Sample times, s.
    measured_speed, simulated_speed : array_like
        Motor speeds, counts/s.

    Returns
    -------
    StepFidelity
    """
    t = np.asarray(time_s, dtype=float)
    y = np.asarray(measured_speed, dtype=float)
    s = np.asarray(simulated_speed, dtype=float)
    if not (t.shape == y.shape == s.shape):
        raise LabkitError("step_fidelity: time, measured and simulated speeds must have the same length")
    drive = t < STEP_DRIVE_S - 1e-9
    final = float(np.mean(y[drive & (t >= STEP_DRIVE_S - 0.1 - 1e-9)]))
    r = s - y

    def pct(mask: np.ndarray) -> float:
        return float(100.0 * np.sqrt(np.mean(r[mask] ** 2)) / final)

    return StepFidelity(pct(drive), pct(np.ones_like(drive)), pct(t <= 0.050 + 1e-9), final)


# ----------------------------------------------------------------------------- closed-loop runs


@dataclass(frozen=True)
class RunSim:
    """One simulated closed-loop run in the course's columns (arrays of samples)."""

    time_s: np.ndarray
    setpoint_counts: np.ndarray
    motor_counts: np.ndarray
    output_counts: np.ndarray
    error_counts: np.ndarray
    motor_speed_counts_per_s: np.ndarray
    pwm: np.ndarray
    arm_mm: float

    def frame(self) -> pd.DataFrame:
        """The run as a DataFrame with :data:`labkit.io.RUN_COLUMNS`."""
        return pd.DataFrame(
            {
                "time_s": self.time_s,
                "setpoint_counts": self.setpoint_counts,
                "motor_counts": self.motor_counts,
                "output_counts": self.output_counts,
                "error_counts": self.error_counts,
                "motor_speed_counts_per_s": self.motor_speed_counts_per_s,
                "pwm": self.pwm,
            }
        )


def simulate_run(
    params: RigParams,
    arm_mm: float,
    setpoint_counts: Any,
    controller: Any,
    *,
    T_s: float = RUN_T_S,
    switches: Switches = FULL,
    dt_s: float = 0.001,
    seed: int | None = None,
    slip_phase_counts: float | None = None,
) -> RunSim:
    """Simulate one closed-loop run of the rig software's law on the virtual rig.

    Parameters
    ----------
    params : RigParams
    arm_mm : float
        Arm length, mm.
    setpoint_counts : array_like
        One set point per sample, output counts.
    controller : RigController or sequence (a1, a2, c0, c1, two_K)
    T_s : float
        Control period, s.
    switches : Switches
    dt_s : float
        Physics step, s (must divide T_s).
    seed : int, optional
        Seed of the encoders' sub-count phases (None: nearest count).
    slip_phase_counts : float, optional
        Motor angle of the encoder slip, counts (default the parameters').

    Returns
    -------
    RunSim
    """
    off = None if seed is None else np.random.default_rng(seed).uniform(0.0, 1.0, (2, 1))
    b = simulate_runs_batch(
        params, arm_mm, setpoint_counts, _coeffs(controller), T_s=T_s, switches=switches, dt_s=dt_s,
        encoder_offsets=off, slip_phase_counts=slip_phase_counts,
    )
    out = b.output_counts[:, 0]
    return RunSim(
        b.time_s, b.setpoint_counts, b.motor_counts[:, 0], out, b.setpoint_counts - out,
        b.motor_speed_counts_per_s[:, 0], b.pwm[:, 0], float(arm_mm),
    )


def course_profile() -> np.ndarray:
    """The course's set-point profile: 3072, 1024, 2048, 2560, 0 counts, 400 samples each.

    Returns
    -------
    ndarray
        2000 set points, output counts.
    """
    return np.repeat(np.array(PROFILE_LEVELS, dtype=float), PROFILE_HOLD)


@dataclass(frozen=True)
class _Logged:
    T: float
    sp: np.ndarray
    out: np.ndarray
    pwm: np.ndarray
    speed: np.ndarray


def _run_arrays(run: Any) -> _Logged:
    """The logged signals of a closed-loop run, validated as labkit.controllaw validates a run.

    Errors name the file (or "run DataFrame"); a step test or profile is refused.
    """
    from labkit.controllaw import run_arrays as law_run_arrays

    name, T, _, speed, pwm = law_run_arrays(run)
    df = run if isinstance(run, pd.DataFrame) else run.data
    missing = [c for c in ("setpoint_counts", "output_counts") if c not in df.columns]
    if missing:
        raise LabkitError(f"{name}: missing column(s) {', '.join(missing)}; the virtual rig replays a run's set points")
    sp, out = (df[c].to_numpy(dtype=float) for c in ("setpoint_counts", "output_counts"))
    for c, v in (("setpoint_counts", sp), ("output_counts", out)):
        if not np.all(np.isfinite(v)):
            raise LabkitError(f"{name}: column {c} holds NaN or Inf")
    return _Logged(float(np.round(T, 9)), sp, out, pwm, speed)


def estimate_slip_phase(
    params: RigParams,
    arm_mm: float,
    run: "LabFile | pd.DataFrame",
    controller: Any,
    *,
    n_phases: int = 64,
    dt_s: float = 0.001,
) -> float:
    """Where in the motor turn a logged run's encoder slip happens (a batched scan).

    Simulates the run at ``n_phases`` evenly spaced slip phases and keeps the one
    whose motor speed (counts/s, the law's input) is closest to the logged one.

    Parameters
    ----------
    params : RigParams
    arm_mm : float
        Arm length, mm.
    run : LabFile or DataFrame
        The logged closed-loop run.
    controller : RigController or (a1, a2, c0, c1, two_K)
    n_phases : int
        Phases tried (one batched simulation).
    dt_s : float
        Physics step, s.

    Returns
    -------
    float
        Slip phase, motor counts in [0, 8192); the parameters' own value when the
        parameters have no slip.
    """
    lg = _run_arrays(run)
    if params.encoder_slip_counts <= 0:
        return float(params.encoder_slip_phase_counts)
    phases = np.arange(n_phases) * (COUNTS_PER_REV / n_phases)
    b = simulate_runs_batch(
        [params] * n_phases, arm_mm, lg.sp, _coeffs(controller), T_s=lg.T, dt_s=dt_s, slip_phase_counts=phases,
        warn=False,
    )
    err = np.sqrt(np.mean((b.motor_speed_counts_per_s - lg.speed[:, None]) ** 2, axis=0))
    return float(phases[int(np.argmin(err))])


@dataclass(frozen=True)
class Replay:
    """A logged run replayed on the virtual rig.

    Attributes
    ----------
    rms_counts : float
        RMS of simulated minus logged output position, output counts.
    pwm_match_within_2 : float
        Fraction of samples whose simulated PWM is within ±2 units of the logged PWM.
    arm_mm : float
    controller : RigController
        The controller used (identified from the run when none was given).
    T_s : float
        Control period, s.
    slip_phase_counts : float
        Encoder-slip phase estimated from the run (:func:`estimate_slip_phase`), counts.
    simulated : RunSim
    """

    rms_counts: float
    pwm_match_within_2: float
    arm_mm: float
    controller: Any
    T_s: float
    slip_phase_counts: float
    simulated: RunSim


def replay(
    run: "LabFile | pd.DataFrame",
    arm_mm: float,
    controller: Any = None,
    *,
    params: RigParams | None = None,
    switches: Switches = FULL,
    dt_s: float = 0.001,
) -> Replay:
    """Replay a logged run's set points on the virtual rig and compare.

    Parameters
    ----------
    run : LabFile or DataFrame
        A closed-loop run (:func:`labkit.io.read_run`).
    arm_mm : float
        Arm length of the run, mm (outside 225–445 mm: RigWarning).
    controller : RigController or (a1, a2, c0, c1, two_K), optional
        None: identified from the run itself (:func:`labkit.controllaw.identify_run`).
    params : RigParams, optional
        Default: data/rig_params.toml.
    switches : Switches
    dt_s : float
        Physics step, s.

    Returns
    -------
    Replay
    """
    lg = _run_arrays(run)
    if controller is None:
        from labkit.controllaw import RigController, identify_run

        ident = identify_run(run)
        controller = RigController(ident.a1, ident.a2, ident.c0, ident.c1, ident.two_K)
    controller = _controller(controller)
    p = params if params is not None else load_params()
    arm = _check_arm(arm_mm)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RigWarning)  # warned once above
        phase = estimate_slip_phase(p, arm, run, controller, dt_s=dt_s) if switches.encoder_slip else 0.0
        sim = simulate_run(
            p, arm, lg.sp, controller, T_s=lg.T, switches=switches, dt_s=dt_s, slip_phase_counts=phase
        )
    rms = float(np.sqrt(np.mean((sim.output_counts - lg.out) ** 2)))
    match = float(np.mean(np.abs(sim.pwm - lg.pwm) <= 2.0 + 1e-9))
    return Replay(rms, match, arm, controller, lg.T, phase, sim)


@dataclass(frozen=True)
class GapShares:
    """Each non-ideality switched on alone, against a measured run.

    Attributes
    ----------
    names : tuple of str
        The switches (:meth:`Switches.names`).
    linear_rms_counts : float
        Output RMS against the measured run with every non-ideality off (the
        report's linear model), output counts.
    full_rms_counts : float
        The same with all of them on.
    alone_rms_counts : Mapping[str, float]
        With only that one on.
    share : Mapping[str, float]
        (linear − alone)/(linear − full): the share of the gap that one closes alone
        (the shares need not add up to 1: the effects interact).
    without_rms_counts : Mapping[str, float]
        The full model with only that one off (how much the full model needs it).
    full_output_counts : numpy.ndarray
        The full model's output position per sample, output counts (read-only).
    """

    names: tuple[str, ...]
    linear_rms_counts: float
    full_rms_counts: float
    alone_rms_counts: Mapping[str, float]
    share: Mapping[str, float]
    without_rms_counts: Mapping[str, float]
    full_output_counts: np.ndarray


def gap_shares(
    run: "LabFile | pd.DataFrame",
    arm_mm: float,
    controller: Any = None,
    *,
    params: RigParams | None = None,
    dt_s: float = 0.001,
    slip_phase_counts: float | None = None,
    warn: bool = True,
) -> GapShares:
    """Measure each non-ideality's share of the gap between linear model and experiment.

    One batched simulation of 2 + 2·8 runs (all off, all on, each alone, each left
    out); about half a second for a 2000-sample run.

    Parameters
    ----------
    run : LabFile or DataFrame
        The measured closed-loop run.
    arm_mm : float
        Its arm length, mm.
    controller : RigController or (a1, a2, c0, c1, two_K), optional
        The controller as designed (unrounded; default the report's design computed by
        :func:`labkit.design.design_chain`).
    params : RigParams, optional
        Default data/rig_params.toml.
    dt_s : float
        Physics step, s.
    slip_phase_counts : float, optional
        Encoder-slip phase of the run, counts (default the parameters'; see
        :func:`estimate_slip_phase`, which costs about a second more).
    warn : bool
        Warn (:class:`RigWarning`) for an arm outside the calibrated lengths.

    Returns
    -------
    GapShares
    """
    lg = _run_arrays(run)
    ctl = _coeffs(controller) if controller is not None else _coeffs(report_controller())
    p = params if params is not None else load_params()
    names = Switches.names()
    sws = [IDEAL, FULL] + [Switches.only(n) for n in names] + [replace(FULL, **{n: False}) for n in names]
    b = simulate_runs_batch(
        p, arm_mm, lg.sp, ctl, T_s=lg.T, switches=sws, dt_s=dt_s, slip_phase_counts=slip_phase_counts, warn=warn
    )
    rms = np.sqrt(np.mean((b.output_counts - lg.out[:, None]) ** 2, axis=0))
    lin, full = float(rms[0]), float(rms[1])
    k = len(names)
    alone = {n: float(r) for n, r in zip(names, rms[2 : 2 + k])}
    without = {n: float(r) for n, r in zip(names, rms[2 + k :])}
    gap = lin - full
    share = {n: (lin - alone[n]) / gap if gap != 0 else float("nan") for n in names}
    full_out = np.array(b.output_counts[:, 1], dtype=float)
    full_out.setflags(write=False)
    return GapShares(names, lin, full, MappingProxyType(alone), MappingProxyType(share), MappingProxyType(without),
                     full_out)


def report_controller() -> "RigController":
    """The report's design as a RigController, unrounded.

    Computed by :func:`labkit.design.design_chain` from A = 11667, B = 0.143, T = 8 ms,
    τ = 41 ms and gear 38.4 (:data:`REPORT_DESIGN`); :func:`round_controller` gives
    the coefficients as typed into the rig.

    Returns
    -------
    RigController
    """
    from labkit.design import design_chain

    return design_chain(**REPORT_DESIGN).controller()


# ----------------------------------------------------------------------------- shipped data


def make_data(out_dir: str | Path | None = None, params: RigParams | None = None) -> list[Path]:
    """Write the workbook's data files, made by the virtual rig.

    ROT225.M, ROT335.M, ROT445.M (step tests), A_VIRTUAL.M (the report's design on the
    445 mm arm), B_VIRTUAL.M (the same controller on the 335 mm arm), INPUT.TXT (the
    set-point profile) and, only if the folder has none yet, lab.toml (a student's
    edited lab.toml is kept). Seeded encoder phases: the same parameters give
    byte-identical files. Every file is written atomically.

    Parameters
    ----------
    out_dir : str or Path, optional
        Folder to write into (created if missing); default the repository's data/.
    params : RigParams, optional
        Default data/rig_params.toml.

    Returns
    -------
    list of Path
        The files written (lab.toml only when it was absent and so written).
    """
    from labkit.config import SHIPPED_LAB_TOML
    from labkit.io import write_profile, write_run, write_step_test

    out = Path(out_dir) if out_dir is not None else DEFAULT_PARAMS_PATH.parent
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise LabkitError(f"{out}: cannot create the output folder: {exc}") from None
    p = params if params is not None else load_params()
    rng = np.random.default_rng(DATA_SEED)
    written: list[Path] = []
    for arm in (225, 335, 445):
        sim = simulate_step_test(p, arm, seed=int(rng.integers(0, 2**31 - 1)))
        path = out / f"ROT{arm}.M"
        write_step_test(path, sim.frame())
        written.append(path)
    sp = course_profile()
    ctl = report_controller()
    for name, arm in (("A_VIRTUAL.M", 445), ("B_VIRTUAL.M", 335)):
        sim = simulate_run(p, arm, sp, ctl, seed=int(rng.integers(0, 2**31 - 1)))
        path = out / name
        write_run(path, sim.frame())
        written.append(path)
    path = out / "INPUT.TXT"
    # LF endings, where the course's profile file has CRLF: the profile is defined by its five
    # levels, so in the course's own line endings this file would be the course's file byte for
    # byte, and the repository holds no copies of the course's files. The reader takes both.
    write_profile(path, sp, newline="\n")
    written.append(path)
    path = out / "lab.toml"
    if not path.exists():  # never overwrite a student's edited lab description
        atomic_write(path, SHIPPED_LAB_TOML.encode("ascii"))
        written.append(path)
    return written


# ----------------------------------------------------------------------------- command line


def main(argv: list[str] | None = None) -> int:
    """``python -m labkit.rig ...``: the same as ``labkit rig ...`` (see :mod:`labkit.cli`).

    Parameters
    ----------
    argv : list of str, optional

    Returns
    -------
    int
        Exit status (2 for a user's mistake).
    """
    from labkit.cli import main as cli_main

    return cli_main(["rig", *(sys.argv[1:] if argv is None else argv)])


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
