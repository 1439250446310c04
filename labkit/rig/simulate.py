"""Simulating the virtual rig: the switches of its non-idealities, step tests and closed-loop runs.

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
coefficient rounding (the controller's coefficients and K as typed into the rig,
:func:`labkit.units.typed`) and encoder slip (the report's "encoder error").
With all switches off the model reduces to the report's first-order plant,
A = 8192/(2π ke), B = R (J_m + J_arm/N²)/(kt ke) (:meth:`RigParams.first_order`),
and the closed loop to the report's linear diagram (tests check both).

The batched simulators (:func:`simulate_runs_batch`, :func:`simulate_step_tests_batch`)
take a sequence for any argument but the set points, one entry per member; the
single-run functions call them with one member, so both go through the same kernel
(:mod:`labkit.rig.kernel`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Sequence

import numpy as np
import pandas as pd

from labkit.errors import LabkitError
from labkit.law import RigController
from labkit.rig.kernel import advance_kernel, integration_coefficients, kernel_arrays, runs_kernel, substep_weights
from labkit.rig.params import FULL, IDEAL, RigParams, Switches, check_arm
from labkit.units import COUNTS_PER_REV, RIG_GAIN_FACTOR, VOLTS_PER_PWM, typed

#: Step tests: +127 for 1 s, then −127 logged (a small braking voltage applied), 720 rows at 2 ms.
STEP_T_S = 0.002
STEP_ROWS = 720
STEP_PWM = 127
STEP_DRIVE_S = 1.0
STEP_FLAG = 18
#: Closed-loop runs: the course's control period, s.
RUN_T_S = 0.008


def round_controller(controller: RigController) -> RigController:
    """The controller as typed into the rig (:func:`labkit.units.typed`): a1, a2, c0, c1 and K, the rig forming 2K.

    Parameters
    ----------
    controller : RigController

    Returns
    -------
    RigController
    """
    return RigController(*_as_typed(_coeffs(controller)))


# ----------------------------------------------------------------------------- batches of closed-loop runs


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


def _as_typed(c: tuple[float, ...]) -> tuple[float, ...]:
    """(a1, a2, c0, c1, 2K) of a controller as the rig holds them: the five numbers typed, 2K formed from the K typed."""
    a1, a2, c0, c1, two_K = c
    return (typed(a1, "a1"), typed(a2, "a2"), typed(c0, "c0"), typed(c1, "c1"),
            RIG_GAIN_FACTOR * typed(two_K / RIG_GAIN_FACTOR, "K"))


def _law_arrays(controllers: list[tuple[float, ...]], switches: list[Switches]) -> tuple[np.ndarray, ...]:
    rows = [_as_typed(c) if sw.coefficient_rounding else c for c, sw in zip(controllers, switches)]
    return tuple(np.array(rows, dtype=float).T)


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
    controllers: RigController | Sequence[RigController],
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
    arms = [check_arm(a, warn) for a in a_seq]
    co = integration_coefficients(p_seq, arms, s_seq, h)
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
    W = substep_weights(co["delay"], nsub, h)
    S, C = kernel_arrays(co)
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
    runs_kernel(
        S, C, L, quant, sat, enc, np.ascontiguousarray(sp), W, nsub, h, float(T_s), any_slip, mc_log, oc_log, pwm_log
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


def as_controller(ctl: Any) -> RigController:
    """A RigController from a RigController or five numbers (a1, a2, c0, c1, 2K).

    Parameters
    ----------
    ctl : RigController or sequence of five numbers

    Returns
    -------
    RigController
    """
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
    arms = [check_arm(a, warn) for a in a_seq]
    co = integration_coefficients(p_seq, arms, s_seq, h, play="step")
    B = len(p_seq)
    quant = np.array([s.quantisation for s in s_seq])
    if encoder_offsets is None:
        off = np.full(B, 0.5)
    else:
        off = _offsets(encoder_offsets, (B,), f"one per member, {B} member(s)")
    # In the step tests the delay is the onset of the drive after the sample instant.
    W = substep_weights(co["delay"], nsub, h)
    S, C = kernel_arrays(co)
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
        advance_kernel(S, C, V_old, V, W, nsub, h)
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


# ----------------------------------------------------------------------------- one closed-loop run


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
    warn: bool = True,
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
    warn : bool
        Warn about an arm length outside 225–445 mm.

    Returns
    -------
    RunSim
    """
    off = None if seed is None else np.random.default_rng(seed).uniform(0.0, 1.0, (2, 1))
    b = simulate_runs_batch(
        params, arm_mm, setpoint_counts, _coeffs(controller), T_s=T_s, switches=switches, dt_s=dt_s,
        encoder_offsets=off, slip_phase_counts=slip_phase_counts, warn=warn,
    )
    out = b.output_counts[:, 0]
    return RunSim(
        b.time_s, b.setpoint_counts, b.motor_counts[:, 0], out, b.setpoint_counts - out,
        b.motor_speed_counts_per_s[:, 0], b.pwm[:, 0], float(arm_mm),
    )

