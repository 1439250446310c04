"""Calibration of the virtual rig against the course's measured files.

``labkit rig calibrate --data DIR [--out FILE] [--quick]`` refits the rig's
parameters (the shipped ones are data/rig_params.toml); it writes only the file
``--out`` names, and without it prints the parameter file. The file also holds the
figures the parameters reach on the course's files (:mod:`labkit.rig.fidelity`).
What is fitted:

* the three step tests ROT225/335/445.M (motor speed over the whole file, the first
  50 ms weighted up, so the backlash transient and the coast-down after the drive
  reversal both count), and
* the closed-loop run A_MORRIS.M (445 mm arm, output position and, lightly, PWM),
  replayed with the controller identified from the run itself.

B_MORRIS.M (335 mm arm) is **not** used: it is the held-out check of the model.

Stage 1 is scipy.optimize.least_squares (trust-region reflective, bounds) on scaled
parameters; its simulations are continuous (no quantisation) so the residuals are
smooth, and the finite-difference Jacobian is one batched simulation of all perturbed
parameter sets (a few seconds on one core). An optional stage 2 (``--evolve N``) is a
seeded scipy.optimize.differential_evolution whose whole population is one batched
simulation, on the issue's figures themselves (full, quantised model; ~0.2 s per
generation).
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares

from labkit.course import step_test_name
from labkit.errors import LabkitError
from labkit.identify import identify_run
from labkit.io import LabFile, read_run, read_step_test
from labkit.rig.params import FULL, RigParams
from labkit.rig.replay import estimate_slip_phase
from labkit.rig.simulate import RUN_T_S, STEP_ROWS, STEP_T_S, simulate_runs_batch, simulate_step_tests_batch

__all__ = [
    "DE_ITERATIONS",
    "FIT_NAMES",
    "Measurements",
    "calibrate",
    "load_measurements",
]

ARMS = (225, 335, 445)
#: Fitted parameters, with a typical magnitude (the scale of the search) and bounds.
FIT_SPEC: dict[str, tuple[float, float, float]] = {
    "emf_constant_V_s_per_rad": (0.1, 0.02, 1.0),
    "motor_inertia_kg_m2": (4e-5, 1e-6, 1e-2),
    # The logged runs hold still at ±1 PWM unit and creep at ±2 (A_MORRIS.M, samples
    # 640-720): the motor's Coulomb friction is worth 1.75-2.1 PWM units, i.e. with
    # kt/R ≈ 0.013 N·m/V and 24/128 V per unit, 0.0042-0.005 N·m.
    "motor_coulomb_N_m": (0.0045, 0.0042, 0.005),
    "backlash_motor_rad": (1.0, 0.0, 5.0),
    "shaft_stiffness_N_m_per_rad": (1.0, 0.01, 100.0),
    "shaft_damping_N_m_s_per_rad": (0.001, 0.0, 0.1),
    "arm_hub_inertia_kg_m2": (0.05, 0.0, 5.0),
    "arm_tip_mass_kg": (0.1, 0.0, 50.0),
    "arm_rod_density_kg_per_m": (3.0, 0.0, 100.0),
    "arm_viscous_N_m_s_per_rad": (0.002, 0.0, 1.0),
    "arm_coulomb_N_m": (0.05, 0.0, 5.0),
    "computation_delay_s": (0.0005, 0.0, 0.002),
    "step_initial_play_fraction": (1.0, -1.0, 1.0),
    "run_initial_play_fraction": (1.0, -1.0, 1.0),
    "reversal_volts": (1.0, -5.0, 0.0),
    "gear_ratio": (38.0, 37.0, 39.5),
    "encoder_slip_counts": (128.0, 0.0, 400.0),
    "reversal_braking": (0.5, 0.0, 3.0),
}
FIT_NAMES = tuple(FIT_SPEC)
#: Not fitted: R sets the scale (only ratios are identifiable); viscous friction of the
#: motor cannot be told from its electrical damping.
FIXED = {"armature_resistance_ohm": 8.0, "motor_viscous_N_m_s_per_rad": 0.0}
#: Weights: step residual in % of final speed, closed-loop in units of these.
FIRST_50MS_WEIGHT = 3.0
STEP_WEIGHT = 2.0
RUN_COUNTS_SCALE = 4.0
RUN_PWM_SCALE = 10.0
RUN_MOTOR_SCALE = 200.0
RUN_SPEED_SCALE = 20000.0
LOSS = "soft_l1"
DE_ITERATIONS = 60
#: Stage 2 scores each candidate by the median over itself and copies with every
#: parameter moved by this relative amount: the closed-loop figures jump by counts for
#: changes of a fraction of a percent (friction and rounding), so a lucky point is no use.
ROBUST_COPIES = 4
ROBUST_JITTER = 0.002
DE_SEED = 3
STEP_DT_S = 0.0005
RUN_DT_S = 0.001


@dataclass(frozen=True)
class RunData:
    """One measured closed-loop run used by the fit.

    Attributes
    ----------
    name : str
        File name.
    arm_mm : float
        Arm length, mm.
    run : LabFile
        The run as :func:`labkit.io.read_run` read it (what :func:`labkit.rig.estimate_slip_phase` scans).
    setpoint, output, pwm, motor, speed : ndarray
        Its logged set point, output counts, PWM, motor counts and motor speed, as the fit compares them.
    controller : tuple
        (a1, a2, c0, c1, two_K) identified from the run itself.
    """

    name: str
    arm_mm: float
    run: LabFile
    setpoint: np.ndarray
    output: np.ndarray
    pwm: np.ndarray
    motor: np.ndarray
    speed: np.ndarray
    controller: tuple


@dataclass(frozen=True)
class Measurements:
    """The measured data the fit uses (arrays, not stored anywhere).

    Attributes
    ----------
    t_step_s : ndarray
        Step-test sample times, s (720,).
    step_speed : ndarray
        Measured motor speeds, counts/s, (720, 3) for ARMS.
    final_speed : ndarray
        Final speed of each +127 segment, counts/s (3,).
    runs : tuple of RunData
        The closed-loop runs fitted (default A_MORRIS.M only).
    """

    t_step_s: np.ndarray
    step_speed: np.ndarray
    final_speed: np.ndarray
    runs: tuple


RUN_FILES = {"A": ("A_MORRIS.M", 445.0), "B": ("B_MORRIS.M", 335.0)}


def load_measurements(data_dir: str | Path, runs: tuple[str, ...] = ("A",)) -> Measurements:
    """Read ROT225/335/445.M and the closed-loop runs from the course's folder.

    Parameters
    ----------
    data_dir : str or Path
    runs : tuple of str
        Which runs to fit: "A" (A_MORRIS.M, 445 mm) and/or "B" (B_MORRIS.M, 335 mm).

    Returns
    -------
    Measurements
    """
    d = Path(data_dir)
    if not (d / "ROT445.M").is_file():
        raise LabkitError(f"{d}: the course's measured files (ROT445.M, ...) are not there")
    steps = [_step_test(d / step_test_name(a)) for a in ARMS]
    t = steps[0]["time_s"].to_numpy(float)
    Y = np.column_stack([s["motor_speed_counts_per_s"].to_numpy(float) for s in steps])
    last = (t >= 0.9 - 1e-9) & (t < 1.0 - 1e-9)
    final = Y[last].mean(axis=0)
    out = []
    for key in runs:
        if key not in RUN_FILES:
            raise LabkitError(f"calibration runs: expected 'A' and/or 'B', got {key!r}")
        name, arm = RUN_FILES[key]
        run = read_run(d / name)
        if abs(run.sample_time_s - RUN_T_S) > 1e-9:
            raise LabkitError(
                f"{d / name}: sample time {run.sample_time_s:g} s; the calibration simulates the course's"
                f" runs at {RUN_T_S:g} s"
            )
        ident = identify_run(run)
        df = run.data
        out.append(
            RunData(
                name, arm, run, df["setpoint_counts"].to_numpy(float), df["output_counts"].to_numpy(float),
                df["pwm"].to_numpy(float), df["motor_counts"].to_numpy(float),
                df["motor_speed_counts_per_s"].to_numpy(float),
                (ident.a1, ident.a2, ident.c0, ident.c1, ident.two_K),
            )
        )
    return Measurements(t, Y, final, tuple(out))


def _step_test(path: Path):
    """A step test's data, checked to have the layout the calibration simulates (720 rows at 2 ms)."""
    f = read_step_test(path)
    if len(f.data) != STEP_ROWS or abs(f.sample_time_s - STEP_T_S) > 1e-9:
        raise LabkitError(
            f"{path}: {len(f.data)} rows at {1000 * f.sample_time_s:g} ms; the calibration needs the"
            f" course's step-test layout, {STEP_ROWS} rows at {1000 * STEP_T_S:g} ms, in all three files"
        )
    return f.data


def _params_of(x: np.ndarray, base: RigParams) -> RigParams:
    scales = np.array([FIT_SPEC[n][0] for n in FIT_NAMES])
    values = {n: float(v) for n, v in zip(FIT_NAMES, np.asarray(x) * scales)}
    return replace(base, **values)


def _x_of(p: RigParams) -> np.ndarray:
    return np.array([getattr(p, n) / FIT_SPEC[n][0] for n in FIT_NAMES])


def _bounds() -> tuple[np.ndarray, np.ndarray]:
    lo = np.array([FIT_SPEC[n][1] / FIT_SPEC[n][0] for n in FIT_NAMES])
    hi = np.array([FIT_SPEC[n][2] / FIT_SPEC[n][0] for n in FIT_NAMES])
    return np.minimum(lo, hi), np.maximum(lo, hi)


def residuals_batch(X: np.ndarray, meas: Measurements, base: RigParams, phases: tuple[float, ...]) -> np.ndarray:
    """Residual vectors of a batch of scaled parameter vectors, (P, n_residuals).

    Parameters
    ----------
    X : ndarray
        (P, len(FIT_NAMES)) scaled parameters.
    meas : Measurements
    base : RigParams
        Values of the parameters that are not fitted.
    phases : tuple of float
        Encoder-slip phase of each run, counts.

    Returns
    -------
    ndarray
    """
    P = X.shape[0]
    params = [_params_of(x, base) for x in X]
    sw = replace(FULL, quantisation=False)
    counts = simulate_step_tests_batch(
        [p for p in params for _ in ARMS], [a for _ in params for a in ARMS], switches=sw, dt_s=STEP_DT_S, warn=False
    )
    speed = np.diff(counts, axis=0, prepend=np.zeros((1, counts.shape[1]))) / STEP_T_S
    Y = np.tile(meas.step_speed, (1, P))
    F = np.tile(meas.final_speed, P)
    w = np.where(meas.t_step_s <= 0.050 + 1e-9, FIRST_50MS_WEIGHT, 1.0)[:, None]
    r_step = (STEP_WEIGHT * 100.0 * (speed - Y) / F * w).T.reshape(P, -1)
    parts = [r_step]
    for run, phase in zip(meas.runs, phases):
        b = simulate_runs_batch(
            params, run.arm_mm, run.setpoint, run.controller, switches=sw, dt_s=RUN_DT_S, warn=False,
            slip_phase_counts=phase,
        )
        parts.append(((b.output_counts - run.output[:, None]) / RUN_COUNTS_SCALE).T)
        parts.append(((b.pwm - run.pwm[:, None]) / RUN_PWM_SCALE).T)
        parts.append(((b.motor_counts - run.motor[:, None]) / RUN_MOTOR_SCALE).T)
        parts.append(((b.motor_speed_counts_per_s - run.speed[:, None]) / RUN_SPEED_SCALE).T)
    return np.hstack(parts)


def _scan_phases(params: RigParams, meas: Measurements) -> tuple[float, ...]:
    """The slip phase of each run for these parameters (batched scans)."""
    return tuple(
        estimate_slip_phase(params, r.arm_mm, r.run, r.controller, n_phases=64, dt_s=RUN_DT_S) for r in meas.runs
    )


def calibrate(
    data_dir: str | Path,
    *,
    start: RigParams | None = None,
    max_nfev: int = 40,
    quick: bool = False,
    verbose: bool = True,
    runs: tuple[str, ...] = ("A",),
    de_iterations: int = DE_ITERATIONS,
) -> tuple[RigParams, dict[str, Any]]:
    """Fit the rig parameters to the course's step tests and A_MORRIS.M.

    Stage 1: least_squares on smooth residuals of continuous simulations (step-test
    speeds; the run's output position, PWM, motor counts and speed), starting from
    ``start``. Optional stage 2 (``de_iterations > 0``): differential_evolution,
    seeded and vectorised over the batched simulator, on the issue's own figures with
    the full quantised model, in a box of ±40 % around stage 1: it minimises the worst
    closed-loop figure (output RMS / 6 counts, PWM mismatch / 10 %) while keeping every
    step-test figure within 90 % of its limit. In our trials it moved the PWM match by
    about a percent at the cost of the held-out run, so it is off by default.

    Parameters
    ----------
    data_dir : str or Path
        Folder of the course's files.
    start : RigParams, optional
        Starting point (default: the documented defaults of :class:`RigParams`, so the
        command gives the shipped parameters of data/rig_params.toml again).
    max_nfev : int
        Iterations of least_squares (each one batched simulation of the Jacobian).
    quick : bool
        A few iterations only (a smoke test of the command).
    verbose : bool
        Print progress.
    runs : tuple of str
        Closed-loop runs to fit: ("A",) (default, B_MORRIS.M held out) or ("A", "B").
    de_iterations : int
        Generations of the second stage (0: least squares only).

    Returns
    -------
    (RigParams, dict)
        The fitted parameters and a summary of the fit (``cost``, ``seconds``, ``nfev``);
        :func:`labkit.rig.fidelity.measure_fidelity` gives their figures.
    """
    meas = load_measurements(data_dir, runs)
    if start is None:
        start = RigParams()
    base = replace(start, **FIXED)
    phases = _scan_phases(base, meas)
    lo, hi = _bounds()
    x0 = np.clip(_x_of(base), lo, hi)
    eps = 1e-3

    def fun(x: np.ndarray) -> np.ndarray:
        return residuals_batch(x[None, :], meas, base, phases)[0]

    def jac(x: np.ndarray) -> np.ndarray:
        steps = np.where(x + eps <= hi, eps, -eps)
        X = np.vstack([x] + [x + np.eye(x.size)[i] * steps[i] for i in range(x.size)])
        R = residuals_batch(X, meas, base, phases)
        return ((R[1:] - R[0]) / steps[:, None]).T

    t0 = time.perf_counter()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        res = least_squares(
            fun, x0, jac=jac, bounds=(lo, hi), max_nfev=3 if quick else max_nfev, verbose=2 if verbose else 0,
            x_scale="jac", loss=LOSS, f_scale=1.0,
        )
    fitted = _params_of(res.x, base)
    if de_iterations > 0:
        fitted = _evolve(fitted, meas, _scan_phases(fitted, meas), 2 if quick else de_iterations, verbose)
    a_meas = meas if meas.runs and meas.runs[0].name == "A_MORRIS.M" else load_measurements(data_dir, ("A",))
    fitted = replace(fitted, encoder_slip_phase_counts=_scan_phases(fitted, a_meas)[0])
    summary = {"cost": float(res.cost), "seconds": time.perf_counter() - t0, "nfev": int(res.nfev)}
    return fitted, summary


def _figures_batch(params: list[RigParams], meas: Measurements, phases: tuple[float, ...]) -> np.ndarray:
    """Each member's figures as ratios to their limits, (P, 15 + 2·runs).

    Step tests (3 arms each): the issue's three speed-RMS figures, the speed at 16 ms
    (±8 %) and the time the coast-down comes to rest (±80 ms). Each run: output RMS
    / 6 counts, PWM mismatch / 10 %.
    """
    P = len(params)
    t = meas.t_step_s
    counts = simulate_step_tests_batch(
        [p for p in params for _ in ARMS], [a for _ in params for a in ARMS], dt_s=STEP_DT_S, warn=False
    )
    speed = np.diff(counts, axis=0, prepend=np.zeros((1, counts.shape[1]))) / STEP_T_S
    r = 100.0 * (speed - np.tile(meas.step_speed, (1, P))) / np.tile(meas.final_speed, P)
    drive, first = t < 1.0 - 1e-9, t <= 0.050 + 1e-9
    Y = np.tile(meas.step_speed, (1, P))
    after = (t > 1.0)[:, None]
    stop_sim = t[np.argmax(after & (speed <= 0.0), axis=0)]
    stop_meas = t[np.argmax(after & (Y <= 0.0), axis=0)]
    cols = [
        np.sqrt(np.mean(r[drive] ** 2, axis=0)).reshape(P, 3) / 0.75,
        np.sqrt(np.mean(r**2, axis=0)).reshape(P, 3) / 3.0,
        np.sqrt(np.mean(r[first] ** 2, axis=0)).reshape(P, 3) / 2.0,
        # the backlash transient: the speed at 16 ms within 8 %
        (np.abs(speed[8] - Y[8]) / (0.08 * Y[8])).reshape(P, 3),
        # the coast-down: at rest within 80 ms of the measured time
        (np.abs(stop_sim - stop_meas) / 0.08).reshape(P, 3),
    ]
    for run, phase in zip(meas.runs, phases):
        b = simulate_runs_batch(
            params, run.arm_mm, run.setpoint, run.controller, dt_s=RUN_DT_S, warn=False, slip_phase_counts=phase
        )
        rms = np.sqrt(np.mean((b.output_counts - run.output[:, None]) ** 2, axis=0))
        miss = 1.0 - np.mean(np.abs(b.pwm - run.pwm[:, None]) <= 2, axis=0)
        cols += [rms[:, None] / 6.0, miss[:, None] / 0.10]
    return np.hstack(cols)


def _evolve(start: RigParams, meas: Measurements, phases: tuple[float, ...], iterations: int, verbose: bool) -> RigParams:
    """Stage 2 of :func:`calibrate` (differential evolution on the figures)."""
    from scipy.optimize import differential_evolution

    names = list(FIT_NAMES)
    x0 = np.array([getattr(start, n) for n in names])
    bounds = []
    for n, v in zip(names, x0):
        lo, hi = FIT_SPEC[n][1], FIT_SPEC[n][2]
        if n in ("step_initial_play_fraction", "run_initial_play_fraction", "reversal_volts", "computation_delay_s"):
            bounds.append((lo, hi))
        else:
            bounds.append((max(lo, 0.6 * v), min(hi, 1.4 * v + 1e-9)))
    x0 = np.clip(x0, [b[0] for b in bounds], [b[1] for b in bounds])

    rng = np.random.default_rng(DE_SEED)
    jitter = 1.0 + ROBUST_JITTER * rng.standard_normal((ROBUST_COPIES, len(names)))
    jitter[0] = 1.0
    signed = np.array([n in ("step_initial_play_fraction", "run_initial_play_fraction", "reversal_volts") for n in names])
    jitter[:, signed] = 1.0

    def cost(X: np.ndarray) -> np.ndarray:
        X = X.T  # (P, n)
        members = []
        for x in X:
            for j in jitter:  # each candidate and a few copies a hair away from it
                try:
                    members.append(replace(start, **{n: float(v) for n, v in zip(names, x * j)}))
                except LabkitError:
                    members.append(start)
        R = _figures_batch(members, meas, phases).reshape(X.shape[0], ROBUST_COPIES, -1)
        R = np.median(R, axis=1)  # the typical figure near the candidate, not a lucky one
        step, closed = R[:, :15], R[:, 15:]
        return closed.max(axis=1) + 0.2 * R.mean(axis=1) + 10.0 * np.maximum(step - 0.9, 0.0).sum(axis=1)

    res = differential_evolution(
        cost, bounds, maxiter=iterations, popsize=6, vectorized=True, updating="deferred", seed=DE_SEED, x0=x0,
        polish=False, tol=0.0, disp=verbose,
    )
    return replace(start, **{n: float(v) for n, v in zip(names, res.x)})
