"""The rig software's control law, checked against logged runs and estimated from them.

The law (one sample k, what the rig program computes)
    velocity error, rad/s at the motor shaft::

        e(k) = (2π/8192) · (2K · position_error_counts(k) − motor_speed_counts_per_s(k))

    controller output, volts::

        m(k) = a1·m(k−1) + a2·m(k−2) + c0·e(k) + c1·e(k−1)

    drive, whole PWM units (±128 units = ±24 V)::

        pwm(k) = clip(round(m(k)·128/24), −126, +126)

    The past outputs m(k−1), m(k−2) are the controller's own values *clipped to
    ±126 units in volts* (±23.625 V) but **not rounded** to whole PWM units.

What the logged runs say about the details (A_MORRIS.M, B_MORRIS.M)
    * Clipped volts, not the rounded PWM converted back. Replaying the law with
      past outputs kept as unrounded volts, pinned to the logged PWM's rounding
      cell, gives the logged PWM exactly on 91 % (A) and 90 % (B) of the samples;
      feeding back the logged PWM·24/128 instead gives only 79 % and 82 %. The
      one-step residual of the rounded-feedback predictor spreads over ±1 unit,
      as the rounding of three outputs does, not over ±0.5 as it would if the
      rig fed back rounded values. Feeding back unclipped values (wind-up) is
      ruled out: it misses by up to 250 units. Clipping the fed-back volts at
      ±24 V (128 units) rather than ±126 units is worse right after saturation.
    * Rounding: half away from zero (C's and MATLAB's ``round``). The data
      cannot tell it from numpy's round-half-even: no exact tie occurs, and
      both give bit-identical replays of the two runs. Truncation, floor and
      ceil are clearly worse: in the rounded-feedback predictor they reproduce
      64–70 % of the unsaturated samples exactly, rounding 78 % (A) and 82 % (B).
    * The factor 2 in 2K is the rig software's: with 2K = 2·111.39 the report's
      coefficients reproduce ≥ 98 % of A_MORRIS and 99.8 % of B_MORRIS within
      ±1 unit; with K alone the replay misses by tens of units.

For the virtual rig: :func:`law_step`
    ``state = LawState.zeros(batch)`` then, once per sample::

        pwm, state = law_step(state, position_error_counts, speed_counts_per_s, controller)

    ``position_error_counts`` and ``speed_counts_per_s`` are float arrays of
    shape ``(batch,)`` (or scalars, broadcast); ``pwm`` is a new float array of
    whole PWM units, shape ``(batch,)``. The state arrays are updated **in
    place** (the returned state is the same object), so a simulation loop
    allocates only a few temporaries per step. :func:`replay_law` uses the same
    arithmetic (:func:`_law_output`), so the rig and the checks run one law.

Replaying a logged run (:func:`replay_law`, :func:`verify_run`)
    The law is an integrator (a1 + a2 = 1): run open loop on the logged signals
    alone, the tiny differences between the coefficients printed in a report
    and those the rig held accumulate to a unit or two. A replay therefore
    anchors the past outputs on the log: ``feedback="reconstructed"`` (default)
    keeps each past output as the law's unrounded volts moved into the interval
    of volts that round to the logged PWM (and clipped at ±126 units), which is
    the rig's internal state as closely as the log allows;
    ``feedback="logged"`` feeds back the logged PWM·24/128 (the simpler
    one-step check of the notes); ``feedback="free"`` runs the law on its own
    outputs.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import least_squares

from labkit.errors import LabkitError, finite
from labkit.units import COUNTS_PER_REV, PWM_LIMIT, PWM_PER_VOLT, RAD_PER_COUNT, VOLT_LIMIT

__all__ = [
    "COUNTS_PER_REV",
    "PWM_LIMIT",
    "PWM_PER_VOLT",
    "RAD_PER_COUNT",
    "Identification",
    "LawState",
    "RigController",
    "Verification",
    "identify_run",
    "law_step",
    "pwm_from_volts",
    "replay_law",
    "round_half_away",
    "velocity_error_rad_s",
    "run_arrays",
    "verify_run",
]


#: Largest one-step residual the rounding alone can cause, in PWM units:
#: |δ(k)| + a1|δ(k−1)| + a2|δ(k−2)| ≤ 0.5·(1 + a1 + a2) = 1 with |δ| ≤ 0.5.
_ROUNDING_BOUND_PWM = 1.0

_RUN_NEEDS = ("error_counts", "motor_speed_counts_per_s", "pwm")
_FEEDBACKS = ("reconstructed", "logged", "free")


# ----------------------------------------------------------------------------- the controller


@dataclass(frozen=True)
class RigController:
    """The five numbers typed into the rig software.

    Attributes
    ----------
    a1, a2 : float
        Coefficients of m(k−1), m(k−2) (dimensionless; an integrating design has a1 + a2 = 1).
    c0, c1 : float
        Coefficients of e(k), e(k−1), volts per rad/s.
    two_K : float
        The position gain as the rig applies it, 2K, (rad/s of motor speed) per rad of
        output-shaft position error. Must be positive.
    """

    a1: float
    a2: float
    c0: float
    c1: float
    two_K: float

    def __post_init__(self) -> None:
        for name in ("a1", "a2", "c0", "c1", "two_K"):
            object.__setattr__(self, name, finite(f"controller {name}", getattr(self, name)))
        if self.two_K <= 0.0:
            raise LabkitError(f"controller two_K={self.two_K!r}: the position gain 2K must be positive")
        if self.c0 == 0.0 and self.c1 == 0.0:
            raise LabkitError("controller c0 = c1 = 0: the law would never react to the error")

    @property
    def K(self) -> float:
        """The report's gain K = two_K/2."""
        return self.two_K / 2.0


# ----------------------------------------------------------------------------- elementary pieces


def velocity_error_rad_s(position_error_counts: Any, motor_speed_counts_per_s: Any, two_K: float) -> Any:
    """Velocity error the law acts on, e = (2π/8192)(2K·error − speed), rad/s.

    Parameters
    ----------
    position_error_counts : float or array
        Set point minus output position, output-shaft counts.
    motor_speed_counts_per_s : float or array
        Motor speed, motor-shaft counts/s.
    two_K : float
        The rig's position gain 2K.

    Returns
    -------
    float or numpy.ndarray
        e in rad/s (motor shaft), same shape as the broadcast inputs.
    """
    err = np.asarray(position_error_counts, dtype=float)
    spd = np.asarray(motor_speed_counts_per_s, dtype=float)
    # Same operation order as law_step, so replay and rig give bit-identical e.
    return err * (float(two_K) * RAD_PER_COUNT) - spd * RAD_PER_COUNT


def round_half_away(x: Any) -> Any:
    """Round to the nearest whole number, halves away from zero (C's/MATLAB's ``round``).

    Parameters
    ----------
    x : float or array
        Values.

    Returns
    -------
    numpy.ndarray or numpy.float64
        Whole numbers as floats.
    """
    a = np.asarray(x, dtype=float)
    return np.copysign(np.floor(np.abs(a) + 0.5), a)


def pwm_from_volts(m_volts: Any) -> Any:
    """Drive command in PWM units: round(m·128/24) clipped to ±126 (vectorised).

    Parameters
    ----------
    m_volts : float or array
        Controller output, volts.

    Returns
    -------
    numpy.ndarray or numpy.float64
        Whole PWM units (as floats) in [−126, 126].
    """
    return np.clip(round_half_away(np.asarray(m_volts, dtype=float) * PWM_PER_VOLT), -PWM_LIMIT, PWM_LIMIT)


# ----------------------------------------------------------------------------- per-sample law


@dataclass(slots=True)
class LawState:
    """Memory of the law for a batch of rigs (mutable; updated in place by :func:`law_step`).

    Attributes
    ----------
    m1_volts : numpy.ndarray
        m(k−1), volts, clipped to ±23.625 V, shape (batch,).
    m2_volts : numpy.ndarray
        m(k−2), volts, clipped, shape (batch,).
    e1_rad_s : numpy.ndarray
        e(k−1), rad/s, shape (batch,).
    """

    m1_volts: np.ndarray
    m2_volts: np.ndarray
    e1_rad_s: np.ndarray

    @classmethod
    def zeros(cls, batch: int = 1) -> LawState:
        """A state at rest (all past outputs and errors zero) for ``batch`` rigs.

        Parameters
        ----------
        batch : int
            Number of rigs simulated side by side (≥ 1).

        Returns
        -------
        LawState
            Zeroed float arrays of shape (batch,).
        """
        n = int(batch)
        if n < 1:
            raise LabkitError(f"LawState batch={batch!r}: expected a positive whole number")
        return cls(np.zeros(n), np.zeros(n), np.zeros(n))

    @property
    def batch(self) -> int:
        """Number of rigs in the batch."""
        return int(self.m1_volts.shape[0])


def _law_output(controller: RigController, m1: Any, m2: Any, e: Any, e1: Any) -> Any:
    """Unclipped m(k) in volts from the two past clipped outputs and the errors."""
    c = controller
    return c.a1 * m1 + c.a2 * m2 + c.c0 * e + c.c1 * e1


def law_step(
    state: LawState,
    position_error_counts: Any,
    speed_counts_per_s: Any,
    controller: RigController,
) -> tuple[np.ndarray, LawState]:
    """One sample of the rig software's law for a batch of rigs.

    Parameters
    ----------
    state : LawState
        Past outputs and error; **updated in place** (m(k−2) ← m(k−1),
        m(k−1) ← clipped m(k), e(k−1) ← e(k)).
    position_error_counts : float or array of shape (batch,)
        Set point minus output position at this sample, output-shaft counts.
    speed_counts_per_s : float or array of shape (batch,)
        Motor speed at this sample, motor-shaft counts/s.
    controller : RigController
        Coefficients and 2K.

    Returns
    -------
    pwm : numpy.ndarray
        Drive for this sample, whole PWM units in [−126, 126], shape (batch,).
    state : LawState
        The same object as ``state``, now holding this sample.
    """
    e = np.multiply(position_error_counts, controller.two_K * RAD_PER_COUNT)
    e -= np.multiply(speed_counts_per_s, RAD_PER_COUNT)
    m = _law_output(controller, state.m1_volts, state.m2_volts, e, state.e1_rad_s)
    np.clip(m, -VOLT_LIMIT, VOLT_LIMIT, out=m)
    state.m2_volts[...] = state.m1_volts
    state.m1_volts[...] = m
    state.e1_rad_s[...] = e
    m *= PWM_PER_VOLT
    return round_half_away(m), state


# ----------------------------------------------------------------------------- runs


def run_arrays(run: Any, T_s: float | None = None) -> tuple[str, float, np.ndarray, np.ndarray, np.ndarray]:
    """The signals the law needs from a closed-loop run, checked.

    Parameters
    ----------
    run : LabFile or pandas.DataFrame
        A run read with :func:`labkit.io.read_run`, or a frame with its columns.
    T_s : float, optional
        Sample time, s (default: the file's, or from ``time_s``).

    Returns
    -------
    tuple
        (name for messages, T in s, position error in counts, motor speed in counts/s,
        logged PWM).

    Raises
    ------
    LabkitError
        Not a run, missing columns, too few samples, no sample time.
    """
    if isinstance(run, pd.DataFrame):
        name, df, T = "run DataFrame", run, T_s
    elif hasattr(run, "data") and isinstance(getattr(run, "data"), pd.DataFrame):
        name = str(getattr(run, "path", "run"))
        kind = getattr(run, "kind", "run")
        if kind != "run":
            raise LabkitError(f"{name}: a closed-loop run (7 columns) is needed, got a {kind!r} file")
        df, T = run.data, (T_s if T_s is not None else run.sample_time_s)
    else:
        raise LabkitError(f"expected a run (LabFile from read_run or a DataFrame), got {type(run).__name__}")
    missing = [c for c in _RUN_NEEDS if c not in df.columns]
    if missing:
        raise LabkitError(f"{name}: missing column(s) {', '.join(missing)}; a run needs {', '.join(_RUN_NEEDS)}")
    if len(df) < 3:
        raise LabkitError(f"{name}: {len(df)} samples; a run needs at least 3")
    if T is None:
        if "time_s" not in df.columns:
            raise LabkitError(f"{name}: no sample time given and no time_s column")
        t = df["time_s"].to_numpy(dtype=float)
        T = float(np.median(np.diff(t)))
    T = float(T)
    if not (math.isfinite(T) and T > 0.0):
        raise LabkitError(f"{name}: sample time {T!r} s is not positive")
    cols = [df[c].to_numpy(dtype=float) for c in _RUN_NEEDS]
    for c, v in zip(_RUN_NEEDS, cols):
        if not np.all(np.isfinite(v)):
            raise LabkitError(f"{name}: column {c} holds NaN or Inf")
    return name, T, cols[0], cols[1], cols[2]


def _replay(controller: RigController, err: np.ndarray, spd: np.ndarray, logged: np.ndarray, feedback: str) -> np.ndarray:
    if feedback not in _FEEDBACKS:
        raise LabkitError(f"feedback={feedback!r}: expected one of {', '.join(_FEEDBACKS)}")
    e = velocity_error_rad_s(err, spd, controller.two_K)
    out = np.empty_like(e)
    lo = (logged - 0.5) / PWM_PER_VOLT
    hi = (logged + 0.5) / PWM_PER_VOLT
    m1 = m2 = e1 = 0.0
    for k in range(e.shape[0]):
        m = _law_output(controller, m1, m2, e[k], e1)
        mc = min(max(m, -VOLT_LIMIT), VOLT_LIMIT)
        out[k] = mc
        if feedback == "reconstructed":
            mc = min(max(mc, lo[k]), hi[k])
        elif feedback == "logged":
            mc = logged[k] / PWM_PER_VOLT
        m2, m1, e1 = m1, mc, e[k]
    return pwm_from_volts(out)


def replay_law(run: Any, controller: RigController, feedback: str = "reconstructed") -> np.ndarray:
    """The PWM the law gives on a run's logged error and speed.

    Parameters
    ----------
    run : LabFile or pandas.DataFrame
        A closed-loop run (columns ``error_counts``, ``motor_speed_counts_per_s``, ``pwm``).
    controller : RigController
        The law's coefficients and 2K.
    feedback : {"reconstructed", "logged", "free"}
        What the law takes as its past outputs (see the module docstring):
        its own clipped volts kept within the logged PWM's rounding cell
        (default), the logged PWM converted to volts, or its own outputs only.

    Returns
    -------
    numpy.ndarray
        Whole PWM units, one per sample.
    """
    if not isinstance(controller, RigController):
        raise LabkitError(f"controller: expected a RigController, got {type(controller).__name__}")
    _, _, err, spd, logged = run_arrays(run)
    return _replay(controller, err, spd, logged, feedback)


@dataclass(frozen=True)
class Verification:
    """How well a controller reproduces a run's logged PWM.

    Attributes
    ----------
    T_s : float
        Sample time of the run, s.
    match_within_1_pwm : float
        Fraction (0–1) of samples where the replayed PWM is within ±1 unit of the log.
    max_abs_pwm_error : float
        Largest |replayed − logged|, PWM units.
    n_samples : int
        Samples compared.
    match_exact : float
        Fraction (0–1) of samples replayed exactly.
    feedback : str
        The replay's feedback mode.
    """

    T_s: float
    match_within_1_pwm: float
    max_abs_pwm_error: float
    n_samples: int
    match_exact: float
    feedback: str


def verify_run(run: Any, controller: RigController, feedback: str = "reconstructed") -> Verification:
    """Check a logged run against a controller: the ±1-unit match of the replayed PWM.

    Parameters
    ----------
    run : LabFile or pandas.DataFrame
        A closed-loop run.
    controller : RigController
        The design to check (e.g. ``Design.controller()``).
    feedback : {"reconstructed", "logged", "free"}
        Replay mode, see :func:`replay_law`.

    Returns
    -------
    Verification
        Match fractions and the largest difference.
    """
    if not isinstance(controller, RigController):
        raise LabkitError(f"controller: expected a RigController, got {type(controller).__name__}")
    _, T, err, spd, logged = run_arrays(run)
    d = np.abs(_replay(controller, err, spd, logged, feedback) - logged)
    return Verification(
        T_s=T,
        match_within_1_pwm=float(np.mean(d <= 1.0)),
        max_abs_pwm_error=float(d.max()),
        n_samples=int(d.size),
        match_exact=float(np.mean(d == 0.0)),
        feedback=feedback,
    )


# ----------------------------------------------------------------------------- identification


@dataclass(frozen=True)
class Identification:
    """The law estimated from a logged run alone.

    Attributes
    ----------
    T_s : float
        Sample time, s.
    a1, a2 : float
        Output coefficients (a1 = 1 − a2 imposed).
    c0, c1 : float
        Error coefficients, volts per rad/s.
    two_K : float
        The rig's position gain 2K, (rad/s)/rad.
    K : float
        two_K/2.
    stderr : dict
        Standard errors of ``a1``, ``a2``, ``c0``, ``c1``, ``two_K``, ``K`` (same units),
        from the (two-stage) least-squares Jacobian with a Newey–West (2-lag) covariance, since
        the rounding makes neighbouring residuals correlated.
    match_within_1_pwm : float
        Fraction of the run's samples the estimated law reproduces within ±1 unit
        (replay as in :func:`verify_run`).
    n_used : int
        Samples in the final fit.
    n_rejected : int
        Unsaturated samples dropped because their residual exceeded what rounding can cause (1 unit).
    residual_rms_pwm : float
        RMS one-step residual of the used samples, PWM units.
    """

    T_s: float
    a1: float
    a2: float
    c0: float
    c1: float
    two_K: float
    K: float
    stderr: Mapping[str, float]
    match_within_1_pwm: float
    n_used: int
    n_rejected: int
    residual_rms_pwm: float

    def controller(self) -> RigController:
        """The estimate as a :class:`RigController`."""
        return RigController(a1=self.a1, a2=self.a2, c0=self.c0, c1=self.c1, two_K=self.two_K)


def _hac_cov(J: np.ndarray, r: np.ndarray, k: np.ndarray, n_total: int, lags: int = 2) -> np.ndarray:
    """Newey–West sandwich covariance of least-squares parameters; k are the sample indices."""
    s = np.zeros((n_total, J.shape[1]))
    s[k] = J * r[:, None]
    meat = s.T @ s
    for lag in range(1, lags + 1):
        w = 1.0 - lag / (lags + 1.0)
        g = s[lag:].T @ s[:-lag]
        meat += w * (g + g.T)
    bread = np.linalg.inv(J.T @ J)
    return bread @ meat @ bread


def identify_run(run: Any, max_iter: int = 20) -> Identification:
    """Estimate a1, a2, c0, c1 and 2K from a logged run alone.

    Only the rounded, clipped PWM is logged. On samples where it and its two
    predecessors are below ±126 the law (with a1 = 1 − a2) reads, in PWM units,

        p(k) − p(k−1) = a2·(p(k−2) − p(k−1))
                        + g·[c0·(2K·err(k) − spd(k)) + c1·(2K·err(k−1) − spd(k−1))] + r(k),

    g = (2π/8192)·128/24, where r(k) comes from rounding three outputs and so
    stays within ±1 unit. In the products c0·2K, c1·2K, c0, c1 a linear
    regression has four coefficients for three unknowns; the estimate is the
    constrained least-squares fit in (a2, c0, c1, 2K) directly (scipy
    ``least_squares``, started from the unconstrained linear fit), so no ratio of
    estimates is formed. The regressor p(k−2) − p(k−1) carries the rounding
    errors that are also in r(k), so it enters through two-stage least squares
    with instruments p(k−3) − p(k−4) and the logged signals. Samples whose residual exceeds the ±1 bound (the rig's
    timing jitter in the speed) are dropped and the fit repeated until the set
    of samples stops changing.

    Parameters
    ----------
    run : LabFile or pandas.DataFrame
        A closed-loop run.
    max_iter : int
        Most refits of the rejection loop.

    Returns
    -------
    Identification
        Estimates, standard errors, samples used and the ±1-unit match of the estimate.

    Raises
    ------
    LabkitError
        Too few unsaturated samples, or a run that does not excite the law
        (e.g. the rig at rest throughout).
    """
    name, T, err, spd, p = run_arrays(run)
    n = p.size
    k_all = np.arange(4, n)
    free = (np.abs(p[k_all]) < PWM_LIMIT) & (np.abs(p[k_all - 1]) < PWM_LIMIT) & (np.abs(p[k_all - 2]) < PWM_LIMIT)
    k_all = k_all[free]
    if k_all.size < 20:
        raise LabkitError(f"{name}: only {k_all.size} samples with the PWM and its two predecessors unsaturated; need 20")
    g = RAD_PER_COUNT * PWM_PER_VOLT
    y_all = p[k_all] - p[k_all - 1]
    d_all = p[k_all - 2] - p[k_all - 1]
    E_all = np.column_stack([err[k_all], spd[k_all], err[k_all - 1], spd[k_all - 1]])
    X_all = np.column_stack([d_all, E_all])
    # Instruments for d: its rounding errors δ(k−1), δ(k−2) also sit in the residual,
    # which biases a plain fit (a2 upwards). p(k−3) − p(k−4) and the logged signals
    # do not contain them.
    Z_all = np.column_stack([p[k_all - 3] - p[k_all - 4], E_all, err[k_all - 2], spd[k_all - 2]])

    # Unconstrained linear fit: y = b0 d + b1 err + b2 spd + b3 err1 + b4 spd1.
    if np.linalg.matrix_rank(X_all) < 5 or np.linalg.matrix_rank(Z_all) < 7:
        raise LabkitError(f"{name}: the run does not excite the law (error, speed and PWM too uniform to identify it)")
    beta, *_ = np.linalg.lstsq(X_all, y_all, rcond=None)
    c0 = -beta[2] / g
    c1 = -beta[4] / g
    den = beta[2] + beta[4]
    two_K = -(beta[1] + beta[3]) / den if den != 0.0 else 1.0
    theta = np.array([beta[0], c0, c1, two_K if (math.isfinite(two_K) and two_K > 0) else 1.0])

    def model(th: np.ndarray, X: np.ndarray) -> np.ndarray:
        a2, c0_, c1_, tk = th
        return a2 * X[:, 0] + g * (c0_ * (tk * X[:, 1] - X[:, 2]) + c1_ * (tk * X[:, 3] - X[:, 4]))

    def jac(th: np.ndarray, X: np.ndarray) -> np.ndarray:
        a2, c0_, c1_, tk = th
        return np.column_stack([
            X[:, 0],
            g * (tk * X[:, 1] - X[:, 2]),
            g * (tk * X[:, 3] - X[:, 4]),
            g * (c0_ * X[:, 1] + c1_ * X[:, 3]),
        ])

    keep = np.ones(k_all.size, dtype=bool)
    refits = max(1, int(max_iter))
    for refit in range(refits):
        if np.count_nonzero(keep) < 20:
            raise LabkitError(f"{name}: fewer than 20 samples agree with the law within rounding; cannot identify it")
        # two-stage least squares: d replaced by its projection on the instruments
        coef, *_ = np.linalg.lstsq(Z_all[keep], d_all[keep], rcond=None)
        Xh = X_all[keep].copy()
        Xh[:, 0] = Z_all[keep] @ coef
        y = y_all[keep]
        sol = least_squares(lambda th: model(th, Xh) - y, theta, jac=lambda th: jac(th, Xh), method="lm", x_scale="jac")
        theta = sol.x
        new_keep = np.abs(y_all - model(theta, X_all)) <= _ROUNDING_BOUND_PWM
        if np.array_equal(new_keep, keep) or refit == refits - 1:
            break  # the statistics below use the samples of this last fit
        keep = new_keep
    y, k_used = y_all[keep], k_all[keep]
    r = y - model(theta, X_all[keep])
    J = jac(theta, Xh)
    dof = max(1, y.size - 4)
    cov = _hac_cov(J, r, k_used, n) * (y.size / dof)
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    a2, c0, c1, two_K = (float(v) for v in theta)
    if not (two_K > 0.0 and math.isfinite(two_K)):
        raise LabkitError(f"{name}: the estimated 2K = {two_K!r} is not positive; the run does not determine the law")
    ctrl = RigController(a1=1.0 - a2, a2=a2, c0=c0, c1=c1, two_K=two_K)
    v = verify_run(run, ctrl)
    stderr = {
        "a1": float(se[0]),
        "a2": float(se[0]),
        "c0": float(se[1]),
        "c1": float(se[2]),
        "two_K": float(se[3]),
        "K": float(se[3] / 2.0),
    }
    return Identification(
        T_s=T,
        a1=1.0 - a2,
        a2=a2,
        c0=c0,
        c1=c1,
        two_K=two_K,
        K=two_K / 2.0,
        stderr=stderr,
        match_within_1_pwm=v.match_within_1_pwm,
        n_used=int(y.size),
        n_rejected=int(k_all.size - y.size),
        residual_rms_pwm=float(np.sqrt(np.mean(r**2))),
    )
