"""First-order fit of a step test: motor speed y(t) = V·A·(1 − e^(−t/B)).

The course's step tests drive the motor with +127 PWM units and log the motor
speed in counts/s. The speed during that drive segment is fitted with a
first-order response whose gain ``A`` is in counts/s per volt and whose time
constant ``B`` is in seconds.

Volts
    ``A`` follows the report's convention: the +127 drive counts as
    :data:`~labkit.units.REPORT_DRIVE_VOLTS` = 24 V, full scale. At 24/128 V
    per unit it is really :data:`~labkit.units.STEP_DRIVE_VOLTS` = 23.8125 V,
    so the true gain is 24/23.8125 = 1.0079 times larger
    (``fit.A_at(STEP_DRIVE_VOLTS)``). Every :class:`StepFit` records the volts
    it divided by in ``drive_volts``.

When the drive starts, and what the logged speed is
    The rig software reads the encoder at each row's time t_k, logs the row and
    then applies the row's drive, which acts over the following sample. So the
    +127 drive starts at the time t0 of the first +127 row, and the logged
    speed of row k (the count change since the row before, over T) is the mean
    speed over the sample (t_k − T, t_k], not the speed at t_k. The course's
    files show this: the first +127 row logs speed 0 and the next already 15
    counts; at 1 s the first −127 row still logs the full plateau speed and the
    decay shows only from the row after. (The counts of the first rows
    extrapolate back to a start 0.25–0.4 ms after t0: a lag inside the first
    sample, from the amplifier and the motor's inductance, which the model
    leaves out; modelling it would shorten B by about as much, 0.3 ms, a sixth
    of B's standard error.) For the first-order model,
    with t counted from t0 and t ≥ T, the logged speed is

        v̄(t) = V·A·[1 − (B/T)·(1 − e^(−T/B))·e^(−(t − T)/B)]

    (:func:`first_order_logged_speed`). The rows that carry the drive are the
    ones after t0 up to and including the first −127 row, whose sample is the
    drive's last. Taking the logged speed for the speed at t_k instead makes B
    about 1.1 ms too long at T = 2 ms.

Methods
    ``"graphical"`` (default)
        The report's own reading of the plot. The final speed is the mean of
        the speed over the last ``plateau_s`` seconds (0.1 s by default, i.e.
        the last 50 samples at 2 ms) of the +127 rows: the logged speed is
        quantised in steps of 1/(2 ms) = 500 counts/s and ripples by a few
        hundred counts/s, so one sample is not a fair reading, and 0.1 s is long
        enough to average that out while staying on the plateau. ``A`` is that
        speed divided by the drive volts; ``B`` is the time at which the speed
        first reaches 1 − e^(−1) ≈ 63.2 % of the final speed, linearly
        interpolated between the two samples around the crossing.
    ``"lsq"``
        Nonlinear least squares of v̄ to the drive rows, started from the
        graphical estimate.

Standard errors of ``"lsq"``
    The residuals are far from independent: the first 50 ms hold the gearbox
    transient (the motor runs through the backlash, hits the arm, dips and
    recovers), some 30 times larger than the later ripple, and both ring. On
    the course's step tests their autocorrelation is about 0.95 at one sample,
    falls to about 0.1 by 10 ms and then swings between −0.5 and +0.15 with the
    ringing. The errors therefore come from a Newey–West
    (heteroscedasticity and autocorrelation consistent) sandwich,
    (JᵀJ)⁻¹·S·(JᵀJ)⁻¹·n/(n − 2), with S summing the products of the residual-
    weighted Jacobian rows up to a lag of ``hac_lag_s`` with Bartlett weights
    1 − l/(L + 1). The default lag is 10 ms (5 samples at 2 ms): the span over
    which the residuals are positively correlated, and also the usual rule of
    thumb ⌊4·(n/100)^(2/9)⌋ for the 500 samples of a step test. Longer lags add
    the negative lobes of the ringing, which cancel part of the variance and
    shrink the errors; the default does not count on that cancellation. A lag
    of 0 gives White's heteroscedasticity-robust errors. None of this covers
    the bias of fitting a first-order curve to a response that is not first
    order: the errors say how well the data pin down this model, not how good
    the model is.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.errors import LabkitError, finite, positive
from labkit.io import is_frame, table_columns
from labkit.keys import FIT_METHODS  # the fitting methods, declared with the lab file's keys
from labkit.metrics import first_crossing
from labkit.units import REPORT_DRIVE_VOLTS, STEP_DRIVE_PWM, VOLTS_PER_PWM, relative_difference

__all__ = [
    "FIT_METHODS",
    "FitDifference",
    "fit_difference",
    "lsq_differences",
    "ONE_TAU_FRACTION",
    "ModelCurve",
    "StepFit",
    "drive_volts",
    "first_order_logged_speed",
    "first_order_speed",
    "fit_curve",
    "fit_step",
    "model_curve",
]

#: Fraction of the final value reached after one time constant, 1 − e^(−1).
ONE_TAU_FRACTION = 1.0 - math.exp(-1.0)

_MIN_SAMPLES = 10
# Relative tolerances of the least-squares solver (far below any error the data allow).
_LSQ_TOL = 1e-12


@dataclass(frozen=True)
class StepFit:
    """Result of a first-order fit of a step test's drive segment.

    Attributes
    ----------
    A_counts_per_s_per_V : float
        Steady-state speed gain, motor counts/s per volt of drive (volts as in ``drive_volts``).
    B_s : float
        Time constant, s.
    method : str
        ``"graphical"`` or ``"lsq"``.
    A_stderr : float or None
        Standard error of ``A`` (counts/s/V), Newey–West with ``hac_lag_samples``;
        ``None`` for the graphical method.
    B_stderr : float or None
        Standard error of ``B`` (s), likewise.
    residual_rms_counts_per_s : float
        Root-mean-square of measured minus model speed over the rows the method
        reads, counts/s: the +127 rows against y(t) for ``"graphical"``, the drive
        rows against the logged-speed model v̄(t) for ``"lsq"``.
    t0_s : float
        Time of the first +127 row, s: the drive starts there (the model's time origin).
    t_end_s : float
        Time of the last row the method reads, s: the last +127 row for
        ``"graphical"``, the first −127 row (the drive's last sample) for ``"lsq"``.
    drive_volts : float
        Volts the +127 drive was taken to be (24 V, the report's convention, by default).
    sample_time_s : float
        The step test's sample time T, s.
    hac_lag_samples : int or None
        Lag of the Newey–West errors, samples; ``None`` for the graphical method.
    """

    A_counts_per_s_per_V: float
    B_s: float
    method: str
    A_stderr: float | None
    B_stderr: float | None
    residual_rms_counts_per_s: float
    t0_s: float
    t_end_s: float
    drive_volts: float
    sample_time_s: float
    hac_lag_samples: int | None

    def A_at(self, volts: float) -> float:
        """The gain A for another reading of the drive's volts, A·drive_volts/volts.

        Parameters
        ----------
        volts : float
            Volts the +127 drive is taken to be, e.g. ``labkit.units.STEP_DRIVE_VOLTS``.

        Returns
        -------
        float
            Counts/s per volt.
        """
        return self.A_counts_per_s_per_V * self.drive_volts / positive("volts", volts)


def drive_volts(pwm: Any) -> Any:
    """Convert PWM units to volts at the amplifier: ``pwm * 24 / 128``.

    Parameters
    ----------
    pwm : float or array_like
        Drive in PWM units (±128 is ±24 V).

    Returns
    -------
    float or numpy.ndarray
        Drive in volts.
    """
    volts = np.asarray(pwm, dtype=float) * VOLTS_PER_PWM
    return float(volts) if volts.ndim == 0 else volts


def first_order_speed(t_s: Any, A: float, B: float, volts: float = REPORT_DRIVE_VOLTS) -> np.ndarray:
    """Speed of the first-order model, ``volts * A * (1 - exp(-t/B))``, zero for t < 0.

    Parameters
    ----------
    t_s : array_like
        Time since the step, s.
    A : float
        Gain, counts/s per volt.
    B : float
        Time constant, s.
    volts : float, optional
        Step size, V (default 24).

    Returns
    -------
    numpy.ndarray
        Speed, counts/s.
    """
    t = np.asarray(t_s, dtype=float)
    return np.where(t >= 0.0, volts * A * -np.expm1(-np.maximum(t, 0.0) / B), 0.0)


def first_order_logged_speed(
    t_s: Any, A: float, B: float, T_s: Any, volts: float = REPORT_DRIVE_VOLTS
) -> np.ndarray:
    """What the rig logs of the first-order model: its mean speed over the sample (t − T, t].

    Parameters
    ----------
    t_s : array_like
        Time of the logged row since the step, s.
    A : float
        Gain, counts/s per volt.
    B : float
        Time constant, s.
    T_s : float or array_like
        Length of the sample that ends at ``t_s``, s (broadcast against ``t_s``).
    volts : float, optional
        Step size, V (default 24).

    Returns
    -------
    numpy.ndarray
        Speed, counts/s: 0 for t ≤ 0, ``volts·A·(t + B·(e^(−t/B) − 1))/T`` for a
        sample that holds the step, and
        ``volts·A·(1 − (B/T)(1 − e^(−T/B)) e^(−(t − T)/B))`` after it.
    """
    t, T = np.broadcast_arrays(np.asarray(t_s, dtype=float), np.asarray(T_s, dtype=float))
    before = t - T
    after_start = volts * A * (1.0 - (B / T) * -np.expm1(-T / B) * np.exp(-np.maximum(before, 0.0) / B))
    tp = np.maximum(t, 0.0)
    straddling = volts * A * (tp + B * np.expm1(-tp / B)) / T
    return np.where(before >= 0.0, after_start, straddling)


def _logged_speed_jacobian(t: np.ndarray, T: np.ndarray, A: float, B: float, volts: float) -> np.ndarray:
    """d v̄/dA and d v̄/dB for rows whose sample starts at or after the step (t − T ≥ 0)."""
    u = t - T
    E = np.exp(-u / B)
    G = -np.expm1(-T / B)
    h = (B / T) * G * E
    dh_dB = (E / T) * (G * (1.0 + u / B) - (T / B) * np.exp(-T / B))
    return np.column_stack([volts * (1.0 - h), -volts * A * dh_dB])


def _source_name(step: Any) -> str:
    path = getattr(step, "path", None)
    if path is not None:
        return str(path)
    if is_frame(step) and step.attrs.get("path"):
        return str(step.attrs["path"])
    return "<step-test DataFrame>"


def _drive_rows(step: Any) -> tuple[str, np.ndarray, np.ndarray, int, int]:
    """(name, time_s, speed, first, last) with first..last the +127 rows of the first drive segment."""
    name = _source_name(step)
    table = table_columns(step) or table_columns(getattr(step, "data", None))
    if table is None:
        raise LabkitError(f"{name}: expected a step test (LabFile or DataFrame), got {type(step).__name__}")
    columns, column, _ = table
    needed = ("time_s", "motor_speed_counts_per_s", "drive_pwm")
    missing = [c for c in needed if c not in columns]
    if missing:
        raise LabkitError(
            f"{name}: not a step test, columns {missing} are missing (expected {list(needed)})"
        )
    t = column("time_s")
    v = column("motor_speed_counts_per_s")
    pwm = column("drive_pwm")
    on = np.flatnonzero(pwm == STEP_DRIVE_PWM)
    if on.size == 0:
        raise LabkitError(f"{name}: no +{STEP_DRIVE_PWM} PWM drive step found in column drive_pwm")
    first = int(on[0])
    last = first
    while last + 1 < pwm.size and pwm[last + 1] == STEP_DRIVE_PWM:
        last += 1
    if last + 1 - first < _MIN_SAMPLES:
        raise LabkitError(
            f"{name}: the +{STEP_DRIVE_PWM} drive segment has {last + 1 - first} samples, "
            f"at least {_MIN_SAMPLES} are needed for a fit"
        )
    if not (np.all(np.isfinite(t)) and np.all(np.isfinite(v)) and np.all(np.diff(t) > 0)):
        raise LabkitError(f"{name}: time_s must increase and time and speed be finite numbers")
    return name, t, v, first, last


def _median(x: np.ndarray) -> float:
    """``float(np.median(x))`` of finite numbers, the same float, without importing numpy.ma.

    np.median imports numpy.ma (for its check of NaN) the first time, which takes longer than the
    whole graphical reading; the middle value, or the mean of the two middle values, is what it gives.
    """
    s = np.sort(np.asarray(x, dtype=float))
    m = s.size // 2
    return float(s[m]) if s.size % 2 else float((s[m - 1] + s[m]) / 2.0)


def _graphical(name: str, t: np.ndarray, v: np.ndarray, volts: float, plateau_s: float) -> tuple[float, float]:
    tt = t - t[0]
    dt = _median(np.diff(tt))
    n_plateau = max(1, min(tt.size // 2, int(round(plateau_s / dt))))
    plateau = v[-n_plateau:]
    final = float(np.mean(plateau))
    spread = float(np.max(v) - np.min(v))
    if not final > 0.0 or spread <= 0.0 or final < 0.05 * float(np.max(np.abs(v))):
        raise LabkitError(
            f"{name}: the motor speed does not rise to a positive plateau during the "
            f"+{STEP_DRIVE_PWM} drive (final speed {final:g} counts/s); cannot fit a first-order step"
        )
    level = ONE_TAU_FRACTION * final
    t_cross = first_crossing(tt, v, level)
    if t_cross is None or t_cross == tt[0]:
        raise LabkitError(
            f"{name}: the speed never crosses 63.2 % of its final value from below; "
            "cannot read the time constant"
        )
    return final / volts, t_cross


def _newey_west(J: np.ndarray, resid: np.ndarray, lag: int) -> np.ndarray:
    """Newey–West covariance of least-squares parameters, Bartlett weights up to ``lag``."""
    n, k = J.shape
    scores = J * resid[:, None]
    S = scores.T @ scores
    for lag_l in range(1, lag + 1):
        C = scores[lag_l:].T @ scores[:-lag_l]
        S += (1.0 - lag_l / (lag + 1.0)) * (C + C.T)
    H = np.linalg.inv(J.T @ J)
    return H @ S @ H * (n / (n - k))


def _lsq(
    name: str, t: np.ndarray, T: np.ndarray, v: np.ndarray, volts: float, start: tuple[float, float], lag: int
) -> tuple[float, float, float, float]:
    """Fit v̄ to (t, T, v), from ``start`` = (A, B); return A, B and their Newey–West errors."""
    from scipy.optimize import least_squares  # here: the graphical reading (the usual design) needs no scipy

    def resid(p: np.ndarray) -> np.ndarray:
        return first_order_logged_speed(t, p[0], p[1], T, volts) - v

    def jac(p: np.ndarray) -> np.ndarray:
        return _logged_speed_jacobian(t, T, p[0], p[1], volts)

    lower = [0.0, 1e-6 * float(np.min(T))]
    x0 = [max(start[0], 1e-9), max(start[1], 2.0 * lower[1])]
    with np.errstate(over="ignore", under="ignore"):
        sol = least_squares(
            resid, x0, jac=jac, bounds=(lower, [np.inf, np.inf]), x_scale="jac",
            xtol=_LSQ_TOL, ftol=_LSQ_TOL, gtol=_LSQ_TOL,
        )
    A, B = float(sol.x[0]), float(sol.x[1])
    if sol.status <= 0 or not (A > 0.0 and B > lower[1]):
        raise LabkitError(f"{name}: least-squares fit of the drive segment did not converge ({sol.message})")
    cov = _newey_west(jac(sol.x), resid(sol.x), lag)
    var = np.diag(cov)
    if not (np.all(np.isfinite(var)) and np.all(var >= 0.0)):
        raise LabkitError(f"{name}: least-squares fit gave no finite standard errors")
    return A, B, float(math.sqrt(var[0])), float(math.sqrt(var[1]))


def fit_step(
    step: Any,
    method: str = "graphical",
    *,
    volts: float = REPORT_DRIVE_VOLTS,
    plateau_s: float = 0.1,
    hac_lag_s: float = 0.010,
) -> StepFit:
    """Fit ``y = volts·A·(1 − e^(−t/B))`` to the +127 drive segment of a step test.

    Parameters
    ----------
    step : LabFile or pandas.DataFrame
        A step test with columns ``time_s``, ``motor_speed_counts_per_s`` and
        ``drive_pwm`` (a ``LabFile`` from :mod:`labkit.io`, or its ``.data``).
    method : {"graphical", "lsq"}
        Graphical reading (final speed and interpolated 63.2 % crossing) or
        least squares of the logged (sample-mean) speed.
    volts : float, optional
        Volts the +127 drive stands for; 24 V as in the report.
    plateau_s : float, optional
        Length of the end of the segment averaged for the final speed, s
        (graphical method, and the starting point of ``lsq``).
    hac_lag_s : float, optional
        Lag of the Newey–West standard errors of ``lsq``, s (10 ms; 0 for
        White's errors); rounded to whole samples.

    Returns
    -------
    StepFit
        The fitted A (counts/s/V) and B (s), with residual RMS.

    Raises
    ------
    LabkitError
        Unknown method, no +127 drive step, a speed that does not rise, a
        negative lag, or a least-squares fit that does not converge.
    """
    if method not in FIT_METHODS:
        raise LabkitError(f"fit method {method!r} is unknown; expected one of {', '.join(FIT_METHODS)}")
    volts = positive("volts", volts)
    plateau_s = positive("plateau_s", plateau_s)
    lag_s = finite("hac_lag_s", hac_lag_s)
    if lag_s < 0.0:
        raise LabkitError(f"hac_lag_s={hac_lag_s!r}: expected a lag of 0 s or more")
    name, t, v, first, last = _drive_rows(step)
    on = slice(first, last + 1)
    A, B = _graphical(name, t[on], v[on], volts, plateau_s)
    T_median = _median(np.diff(t[on]))
    t0 = float(t[first])
    if method == "graphical":
        tt = t[on] - t0
        resid = v[on] - first_order_speed(tt, A, B, volts)
        return StepFit(
            A_counts_per_s_per_V=float(A), B_s=float(B), method=method, A_stderr=None, B_stderr=None,
            residual_rms_counts_per_s=float(np.sqrt(np.mean(resid**2))), t0_s=t0, t_end_s=float(t[last]),
            drive_volts=float(volts), sample_time_s=T_median, hac_lag_samples=None,
        )
    rows = np.arange(first + 1, min(last + 2, t.size))
    tt = t[rows] - t0
    T_rows = t[rows] - t[rows - 1]
    lag = int(round(lag_s / T_median))
    if lag >= rows.size:
        raise LabkitError(
            f"hac_lag_s={hac_lag_s!r}: a lag of {lag} samples is not shorter than the {rows.size} drive rows"
        )
    A, B, A_se, B_se = _lsq(name, tt, T_rows, v[rows], volts, (A, B), lag)
    resid = v[rows] - first_order_logged_speed(tt, A, B, T_rows, volts)
    return StepFit(
        A_counts_per_s_per_V=A, B_s=B, method=method, A_stderr=A_se, B_stderr=B_se,
        residual_rms_counts_per_s=float(np.sqrt(np.mean(resid**2))), t0_s=t0, t_end_s=float(t[rows[-1]]),
        drive_volts=float(volts), sample_time_s=T_median, hac_lag_samples=lag,
    )


# --- chapters 0-2: the fitted models beside the logged speed


@dataclass(frozen=True)
class ModelCurve:
    """A first-order model beside the logged speed, over the rows it is compared with.

    Attributes
    ----------
    t_s : numpy.ndarray
        Times of the rows, s, on the step test's own clock.
    measured_counts_per_s : numpy.ndarray
        The logged motor speed there, counts/s.
    model_counts_per_s : numpy.ndarray
        The model's speed there, counts/s (as the model is compared with the log).
    t0_s : float
        Time of the first +127 row, s: where the drive starts.
    """

    t_s: np.ndarray
    measured_counts_per_s: np.ndarray
    model_counts_per_s: np.ndarray
    t0_s: float

    @property
    def residual_counts_per_s(self) -> np.ndarray:
        """Logged minus model speed, counts/s."""
        return self.measured_counts_per_s - self.model_counts_per_s

    @property
    def rms_counts_per_s(self) -> float:
        """Root-mean-square of the residual, counts/s."""
        return float(np.sqrt(np.mean(self.residual_counts_per_s**2)))

    def share_before(self, seconds: float) -> float:
        """Fraction of the residual's sum of squares in the first ``seconds`` after the drive starts.

        Parameters
        ----------
        seconds : float
            Length of the early window, s.

        Returns
        -------
        float
            Between 0 and 1 (0 when the model fits every row exactly).
        """
        r2 = self.residual_counts_per_s**2
        total = float(np.sum(r2))
        early = self.t_s - self.t0_s < positive("seconds", seconds)
        return float(np.sum(r2[early])) / total if total > 0.0 else 0.0


def model_curve(step: Any, A: float, B: float, *, logged: bool, volts: float = REPORT_DRIVE_VOLTS) -> ModelCurve:
    """The first-order model of gain ``A`` and time constant ``B`` beside a step test's logged speed.

    Parameters
    ----------
    step : LabFile or pandas.DataFrame
        The step test.
    A : float
        Gain, counts/s per volt.
    B : float
        Time constant, s.
    logged : bool
        True: the model as the rig logs it (its mean speed over each sample,
        :func:`first_order_logged_speed`) over the rows that carry the drive, as the
        ``"lsq"`` fit compares it. False: its speed at the row times
        (:func:`first_order_speed`) over the +127 rows, as the ``"graphical"`` reading does.
    volts : float, optional
        Volts the +127 drive stands for (24 V, the report's convention).

    Returns
    -------
    ModelCurve

    Raises
    ------
    LabkitError
        Not a step test, or no +127 drive segment.
    """
    A, B, volts = positive("A", A), positive("B", B), positive("volts", volts)
    _, t, v, first, last = _drive_rows(step)
    t0 = float(t[first])
    if not logged:
        rows = np.arange(first, last + 1)
        model = first_order_speed(t[rows] - t0, A, B, volts)
    else:
        rows = np.arange(first + 1, min(last + 2, t.size))
        model = first_order_logged_speed(t[rows] - t0, A, B, t[rows] - t[rows - 1], volts)
    return ModelCurve(t_s=t[rows], measured_counts_per_s=v[rows], model_counts_per_s=model, t0_s=t0)


def fit_curve(step: Any, fit: StepFit) -> ModelCurve:
    """A fit's model beside the step test it was fitted to, compared as its method compares it.

    Parameters
    ----------
    step : LabFile or pandas.DataFrame
        The step test.
    fit : StepFit
        Its fit (either method).

    Returns
    -------
    ModelCurve
        Its RMS residual is the fit's ``residual_rms_counts_per_s``.
    """
    return model_curve(step, fit.A_counts_per_s_per_V, fit.B_s, logged=fit.method == "lsq", volts=fit.drive_volts)


# --- chapter 1: another plant's A and B against a least-squares fit


@dataclass(frozen=True)
class FitDifference:
    """A plant's A and B set against a least-squares fit, in that fit's standard errors.

    Attributes
    ----------
    A_counts_per_s_per_V, B_s : float
        The plant's A (counts/s per volt) and B (s): another reading, or values given.
    reference : StepFit
        The least-squares fit they are set against (it has standard errors).
    dA_counts_per_s_per_V, dB_s : float
        The plant's A and B minus the fit's (counts/s per volt, s).
    A_rel, B_rel : float
        The same over the fit's A and B (dimensionless: 0.01 is 1 %).
    A_in_stderr, B_in_stderr : float
        |dA| and |dB| over the fit's standard errors (dimensionless, ≥ 0): under 1, the
        difference is within what the logged rows pin the fit to.
    """

    A_counts_per_s_per_V: float
    B_s: float
    reference: StepFit
    dA_counts_per_s_per_V: float
    dB_s: float
    A_rel: float
    B_rel: float
    A_in_stderr: float
    B_in_stderr: float


def fit_difference(A: float, B: float, reference: StepFit) -> FitDifference:
    """How far A and B lie from a least-squares fit, absolutely, relatively and in its standard errors.

    Parameters
    ----------
    A : float
        Gain, counts/s per volt.
    B : float
        Time constant, s.
    reference : StepFit
        A fit with standard errors (``method="lsq"``).

    Returns
    -------
    FitDifference

    Raises
    ------
    LabkitError
        A reference without standard errors (a graphical reading).
    """
    A, B = positive("A", A), positive("B", B)
    if reference.A_stderr is None or reference.B_stderr is None:
        raise LabkitError(f"fit_difference: the {reference.method} reading has no standard errors; "
                          "set A and B against the least-squares fit")
    dA, dB = A - reference.A_counts_per_s_per_V, B - reference.B_s
    return FitDifference(A_counts_per_s_per_V=A, B_s=B, reference=reference, dA_counts_per_s_per_V=dA, dB_s=dB,
                         A_rel=relative_difference(A, reference.A_counts_per_s_per_V),
                         B_rel=relative_difference(B, reference.B_s),
                         A_in_stderr=abs(dA) / reference.A_stderr, B_in_stderr=abs(dB) / reference.B_stderr)


def lsq_differences(fits: Mapping[str, StepFit],
                    given: tuple[float, float] | None = None) -> dict[str, FitDifference]:
    """How far each plant lies from the least-squares fit (:func:`fit_difference`), by plant.

    Parameters
    ----------
    fits : mapping of str to StepFit
        The readings of a step test by method (may be empty).
    given : (float, float), optional
        A (counts/s per volt) and B (s) of a plant the lab gives, keyed ``"given"``.

    Returns
    -------
    dict of str to FitDifference
        The given plant first, then each reading (the least-squares fit against itself);
        empty without a least-squares fit among ``fits``.
    """
    reference = fits.get("lsq")
    if reference is None:
        return {}
    plants = {"given": given} if given is not None else {}
    plants.update({m: (f.A_counts_per_s_per_V, f.B_s) for m, f in fits.items()})
    return {key: fit_difference(A, B, reference) for key, (A, B) in plants.items()}
