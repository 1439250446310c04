"""First-order fit of a step test: motor speed y(t) = V·A·(1 − e^(−t/B)).

The course's step tests drive the motor with +127 PWM units (called 24 V, the
report's convention) and log the motor speed in counts/s. The speed during that
drive segment is fitted with a first-order response whose gain ``A`` is in
counts/s per volt and whose time constant ``B`` is in seconds.

Two methods are offered:

``"graphical"`` (default)
    The report's own reading of the plot. The final speed is the mean of the
    speed over the last ``plateau_s`` seconds (0.1 s by default, i.e. the last
    50 samples at 2 ms) of the drive segment: the logged speed is quantised in steps of 1/(2 ms) = 500 counts/s
    and ripples by a few hundred counts/s, so one sample is not a fair reading,
    and 0.1 s is long enough to average that out while staying on the plateau
    (the motor is within 1 % of its final speed there). ``A`` is that speed
    divided by the drive volts; ``B`` is the time at which the speed first
    reaches 1 − e^(−1) ≈ 63.2 % of the final speed, linearly interpolated
    between the two samples around the crossing.
``"lsq"``
    Nonlinear least squares (:func:`scipy.optimize.curve_fit`) of the model to
    every sample of the segment, started from the graphical estimate, with
    standard errors from the covariance matrix.
"""

from __future__ import annotations

import math
import warnings
from dataclasses import dataclass
from typing import Any

import numpy as np
import pandas as pd
from scipy.optimize import OptimizeWarning, curve_fit

from labkit.errors import LabkitError, positive
from labkit.metrics import first_crossing
from labkit.units import VOLTS_PER_PWM

__all__ = [
    "DRIVE_PWM",
    "NOMINAL_DRIVE_VOLTS",
    "StepFit",
    "drive_volts",
    "first_order_speed",
    "fit_step",
]

#: PWM units of the step tests' positive drive segment.
DRIVE_PWM = 127
#: Volts the report assigns to the +127 drive (it divides the final speed by 24).
NOMINAL_DRIVE_VOLTS = 24.0
#: Fraction of the final value reached after one time constant, 1 − e^(−1).
ONE_TAU_FRACTION = 1.0 - math.exp(-1.0)

#: The fitting methods: the report's reading of the plot, and least squares.
FIT_METHODS = ("graphical", "lsq")
_MIN_SAMPLES = 10


@dataclass(frozen=True)
class StepFit:
    """Result of a first-order fit of a step test's drive segment.

    Attributes
    ----------
    A_counts_per_s_per_V : float
        Steady-state speed gain, motor counts/s per volt of drive.
    B_s : float
        Time constant, s.
    method : str
        ``"graphical"`` or ``"lsq"``.
    A_stderr : float or None
        Standard error of ``A`` (counts/s/V); ``None`` for the graphical method.
    B_stderr : float or None
        Standard error of ``B`` (s); ``None`` for the graphical method.
    residual_rms_counts_per_s : float
        Root-mean-square of measured minus model speed over the segment, counts/s.
    t0_s : float
        Time of the segment's first sample, s (the model's time origin).
    t_end_s : float
        Time of the segment's last sample, s.
    drive_volts : float
        Volts the drive was taken to be (24 V for +127, the report's convention).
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


def first_order_speed(t_s: Any, A: float, B: float, volts: float = NOMINAL_DRIVE_VOLTS) -> np.ndarray:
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


def _source_name(step: Any) -> str:
    path = getattr(step, "path", None)
    if path is not None:
        return str(path)
    if isinstance(step, pd.DataFrame) and step.attrs.get("path"):
        return str(step.attrs["path"])
    return "<step-test DataFrame>"


def _drive_segment(step: Any) -> tuple[str, np.ndarray, np.ndarray]:
    """Return (name, time_s, speed) of the first contiguous +127 drive segment."""
    name = _source_name(step)
    df = step if isinstance(step, pd.DataFrame) else getattr(step, "data", None)
    if not isinstance(df, pd.DataFrame):
        raise LabkitError(f"{name}: expected a step test (LabFile or DataFrame), got {type(step).__name__}")
    needed = ("time_s", "motor_speed_counts_per_s", "drive_pwm")
    missing = [c for c in needed if c not in df.columns]
    if missing:
        raise LabkitError(
            f"{name}: not a step test, columns {missing} are missing (expected {list(needed)})"
        )
    t = df["time_s"].to_numpy(dtype=float)
    v = df["motor_speed_counts_per_s"].to_numpy(dtype=float)
    pwm = df["drive_pwm"].to_numpy(dtype=float)
    on = np.flatnonzero(pwm == DRIVE_PWM)
    if on.size == 0:
        raise LabkitError(f"{name}: no +{DRIVE_PWM} PWM drive step found in column drive_pwm")
    start = int(on[0])
    stop = start
    while stop + 1 < pwm.size and pwm[stop + 1] == DRIVE_PWM:
        stop += 1
    seg = slice(start, stop + 1)
    if stop + 1 - start < _MIN_SAMPLES:
        raise LabkitError(
            f"{name}: the +{DRIVE_PWM} drive segment has {stop + 1 - start} samples, "
            f"at least {_MIN_SAMPLES} are needed for a fit"
        )
    return name, t[seg], v[seg]


def _graphical(name: str, t: np.ndarray, v: np.ndarray, volts: float, plateau_s: float) -> tuple[float, float]:
    tt = t - t[0]
    dt = float(np.median(np.diff(tt)))
    n_plateau = max(1, min(tt.size // 2, int(round(plateau_s / dt))))
    plateau = v[-n_plateau:]
    final = float(np.mean(plateau))
    spread = float(np.max(v) - np.min(v))
    if not final > 0.0 or spread <= 0.0 or final < 0.05 * float(np.max(np.abs(v))):
        raise LabkitError(
            f"{name}: the motor speed does not rise to a positive plateau during the "
            f"+{DRIVE_PWM} drive (final speed {final:g} counts/s); cannot fit a first-order step"
        )
    level = ONE_TAU_FRACTION * final
    t_cross = first_crossing(tt, v, level)
    if t_cross is None or t_cross == tt[0]:
        raise LabkitError(
            f"{name}: the speed never crosses 63.2 % of its final value from below; "
            "cannot read the time constant"
        )
    return final / volts, t_cross


def fit_step(
    step: Any,
    method: str = "graphical",
    *,
    volts: float = NOMINAL_DRIVE_VOLTS,
    plateau_s: float = 0.1,
) -> StepFit:
    """Fit ``y = volts·A·(1 − e^(−t/B))`` to the +127 drive segment of a step test.

    Parameters
    ----------
    step : LabFile or pandas.DataFrame
        A step test with columns ``time_s``, ``motor_speed_counts_per_s`` and
        ``drive_pwm`` (a ``LabFile`` from :mod:`labkit.io`, or its ``.data``).
    method : {"graphical", "lsq"}
        Graphical reading (final speed and interpolated 63.2 % crossing) or
        nonlinear least squares.
    volts : float, optional
        Volts the +127 drive stands for; 24 V as in the report.
    plateau_s : float, optional
        Length of the end of the segment averaged for the final speed, s
        (graphical method, and the starting point of ``lsq``).

    Returns
    -------
    StepFit
        The fitted A (counts/s/V) and B (s), with residual RMS.

    Raises
    ------
    LabkitError
        Unknown method, no +127 drive step, or a speed that does not rise.
    """
    if method not in FIT_METHODS:
        raise LabkitError(f"fit method {method!r} is unknown; expected one of {', '.join(FIT_METHODS)}")
    volts = positive("volts", volts)
    plateau_s = positive("plateau_s", plateau_s)
    name, t, v = _drive_segment(step)
    tt = t - t[0]
    A, B = _graphical(name, t, v, volts, plateau_s)
    A_se: float | None = None
    B_se: float | None = None
    if method == "lsq":

        def model(x: np.ndarray, a: float, b: float) -> np.ndarray:
            return volts * a * -np.expm1(-x / b)

        try:
            with warnings.catch_warnings():
                warnings.simplefilter("error", OptimizeWarning)
                popt, pcov = curve_fit(model, tt, v, p0=[A, B], bounds=([0.0, 1e-9], [np.inf, np.inf]))
        except (RuntimeError, ValueError, OptimizeWarning) as exc:
            raise LabkitError(f"{name}: least-squares fit of the drive segment failed ({exc})") from exc
        if not np.all(np.isfinite(pcov)):
            raise LabkitError(f"{name}: least-squares fit gave no finite standard errors")
        A, B = float(popt[0]), float(popt[1])
        A_se, B_se = (float(s) for s in np.sqrt(np.diag(pcov)))
    resid = v - volts * A * -np.expm1(-tt / B)
    return StepFit(
        A_counts_per_s_per_V=float(A),
        B_s=float(B),
        method=method,
        A_stderr=A_se,
        B_stderr=B_se,
        residual_rms_counts_per_s=float(np.sqrt(np.mean(resid**2))),
        t0_s=float(t[0]),
        t_end_s=float(t[-1]),
        drive_volts=float(volts),
    )
