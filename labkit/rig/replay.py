"""A logged run on the virtual rig: slip phase, replay, each non-ideality's share, fidelity figures.

Every comparison of the model with a closed-loop run models the run the same way:
the run's set points, under a given controller, on the shipped parameters, with the
encoder slip at the phase estimated from the run itself (:func:`estimate_slip_phase`).
So the full model of :func:`gap_shares` is, sample for sample, the simulation of
:func:`replay` for the same controller.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from types import MappingProxyType
from typing import TYPE_CHECKING, Any, Mapping

import numpy as np
import pandas as pd

from labkit.errors import LabkitError
from labkit.identify import identify_run
from labkit.law import RigController, run_arrays
from labkit.rig.params import FULL, IDEAL, RigParams, Switches, check_arm, load_params
from labkit.rig.simulate import STEP_DRIVE_S, RunSim, as_controller, simulate_run, simulate_runs_batch
from labkit.units import COUNTS_PER_REV

if TYPE_CHECKING:  # pragma: no cover
    from labkit.io import LabFile


# ----------------------------------------------------------------------------- step tests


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
class _Logged:
    T: float
    sp: np.ndarray
    out: np.ndarray
    pwm: np.ndarray
    speed: np.ndarray


def _replay_inputs(run: Any, controller: Any, params: RigParams | None) -> tuple[_Logged, tuple, RigParams]:
    """A run's logged signals, the controller as (a1, a2, c0, c1, 2K) and the rig's parameters (default: the
    shipped ones), each checked: what a replay of the run's set points starts from."""
    return _logged(run), as_controller(controller), params if params is not None else load_params()


def _logged(run: Any) -> _Logged:
    """The logged signals of a closed-loop run, checked as :func:`labkit.law.run_arrays` checks a run.

    Errors name the file (or "run DataFrame"); a step test or profile is refused.
    """
    name, T, _, speed, pwm = run_arrays(run)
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

    Simulates the run (full model) at ``n_phases`` evenly spaced slip phases and keeps
    the one whose motor speed (counts/s, the law's input) is closest to the logged one.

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
    lg = _logged(run)
    if params.encoder_slip_counts <= 0:
        return float(params.encoder_slip_phase_counts)
    phases = np.arange(n_phases) * (COUNTS_PER_REV / n_phases)
    b = simulate_runs_batch(
        [params] * n_phases, arm_mm, lg.sp, as_controller(controller), T_s=lg.T, dt_s=dt_s,
        slip_phase_counts=phases, warn=False,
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
        Arm length, mm.
    controller : RigController
        The controller used (identified from the run when none was given).
    T_s : float
        Control period, s.
    slip_phase_counts : float
        Encoder-slip phase estimated from the run (:func:`estimate_slip_phase`), motor counts.
    simulated : RunSim
    """

    rms_counts: float
    pwm_match_within_2: float
    arm_mm: float
    controller: RigController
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
        None: identified from the run itself (:func:`labkit.identify.identify_run`).
    params : RigParams, optional
        Default: the shipped parameters (:func:`labkit.rig.load_params`).
    switches : Switches
    dt_s : float
        Physics step, s.

    Returns
    -------
    Replay
    """
    lg = _logged(run)
    ctl = identify_run(run).controller() if controller is None else as_controller(controller)
    p = params if params is not None else load_params()
    arm = check_arm(arm_mm)
    phase = estimate_slip_phase(p, arm, run, ctl, dt_s=dt_s) if switches.encoder_slip else 0.0
    sim = simulate_run(p, arm, lg.sp, ctl, T_s=lg.T, switches=switches, dt_s=dt_s, slip_phase_counts=phase,
                       warn=False)  # warned once above
    rms = float(np.sqrt(np.mean((sim.output_counts - lg.out) ** 2)))
    match = float(np.mean(np.abs(sim.pwm - lg.pwm) <= 2.0 + 1e-9))
    return Replay(rms, match, arm, ctl, lg.T, phase, sim)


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
    slip_phase_counts : float
        The encoder-slip phase used, motor counts (estimated from the run unless given).
    """

    names: tuple[str, ...]
    linear_rms_counts: float
    full_rms_counts: float
    alone_rms_counts: Mapping[str, float]
    share: Mapping[str, float]
    without_rms_counts: Mapping[str, float]
    full_output_counts: np.ndarray
    slip_phase_counts: float

    @property
    def usable(self) -> bool:
        """True when the full model is closer to the run than the linear one, so that the shares mean something."""
        values = [self.linear_rms_counts, self.full_rms_counts, *self.share.values()]
        return self.linear_rms_counts > self.full_rms_counts and all(np.isfinite(values))

    @property
    def order(self) -> tuple[str, ...]:
        """The switches, largest share first; when the shares mean nothing (:attr:`usable` False), closest alone first."""
        if self.usable:
            return tuple(sorted(self.names, key=lambda n: -self.share[n]))
        return tuple(sorted(self.names, key=lambda n: self.alone_rms_counts[n]))

    @property
    def costs(self) -> tuple[str, ...]:
        """The switches whose absence moves the full model furthest from the run first (:attr:`without_rms_counts`)."""
        return tuple(sorted(self.names, key=lambda n: -self.without_rms_counts[n]))


def gap_shares(
    run: "LabFile | pd.DataFrame",
    arm_mm: float,
    controller: Any,
    *,
    params: RigParams | None = None,
    slip_phase_counts: float | None = None,
    dt_s: float = 0.001,
    warn: bool = True,
) -> GapShares:
    """Measure each non-ideality's share of the gap between linear model and experiment.

    One batched simulation of 2 + 2·8 runs (all off, all on, each alone, each left
    out), after the slip-phase scan of :func:`estimate_slip_phase` (64 runs); together
    well under a second for a 2000-sample run. The full model is the simulation
    :func:`replay` makes of the run with the same controller.

    Parameters
    ----------
    run : LabFile or DataFrame
        The measured closed-loop run.
    arm_mm : float
        Its arm length, mm.
    controller : RigController or (a1, a2, c0, c1, two_K)
        The controller the run was made with, as designed (unrounded: the
        ``coefficient_rounding`` switch rounds it).
    params : RigParams, optional
        Default: the shipped parameters.
    slip_phase_counts : float, optional
        Encoder-slip phase of the run, motor counts (default: estimated from the run,
        as :func:`replay` does).
    dt_s : float
        Physics step, s.
    warn : bool
        Warn (:class:`RigWarning`) for an arm outside the calibrated lengths.

    Returns
    -------
    GapShares
    """
    lg, ctl, p = _replay_inputs(run, controller, params)
    arm = check_arm(arm_mm, warn)
    if slip_phase_counts is None:
        phase = estimate_slip_phase(p, arm, run, ctl, dt_s=dt_s)
    else:
        phase = float(slip_phase_counts)
    names = Switches.names()
    sws = [IDEAL, FULL] + [Switches.only(n) for n in names] + [replace(FULL, **{n: False}) for n in names]
    b = simulate_runs_batch(
        p, arm, lg.sp, ctl, T_s=lg.T, switches=sws, dt_s=dt_s, slip_phase_counts=phase, warn=False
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
    return GapShares(
        names, lin, full, MappingProxyType(alone), MappingProxyType(share), MappingProxyType(without), full_out, phase
    )
