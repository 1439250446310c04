"""The rig software's law estimated from a logged run alone (:func:`identify_run`).

Only the rounded, clipped PWM is logged, so the estimate works with the rounding
bound of the law (:mod:`labkit.law`) and checks itself by replaying the run.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.errors import LabkitError
from labkit.law import RigController, run_arrays, verify_run
from labkit.units import PWM_LIMIT, PWM_PER_VOLT, RAD_PER_COUNT

__all__ = ["COEFFICIENTS", "CoefficientDifference", "Identification", "identify_run", "law_difference"]

#: Largest one-step residual the rounding alone can cause, in PWM units:
#: |δ(k)| + a1|δ(k−1)| + a2|δ(k−2)| ≤ 0.5·(1 + a1 + a2) = 1 with |δ| ≤ 0.5.
_ROUNDING_BOUND_PWM = 1.0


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
    bread = np.linalg.inv(J.T @ J)  # LinAlgError when the fit does not determine the law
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
    from scipy.optimize import least_squares  # here: importing labkit.identify costs no scipy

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

    try:
        keep = np.ones(k_all.size, dtype=bool)
        refits = max(1, int(max_iter))
        for refit in range(refits):
            if np.count_nonzero(keep) < 20:
                raise LabkitError(
                    f"{name}: fewer than 20 samples agree with the law within rounding; cannot identify it"
                )
            # two-stage least squares: d replaced by its projection on the instruments
            coef, *_ = np.linalg.lstsq(Z_all[keep], d_all[keep], rcond=None)
            Xh = X_all[keep].copy()
            Xh[:, 0] = Z_all[keep] @ coef
            y = y_all[keep]
            sol = least_squares(
                lambda th: model(th, Xh) - y, theta, jac=lambda th: jac(th, Xh), method="lm", x_scale="jac"
            )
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
    except np.linalg.LinAlgError:  # e.g. the kept samples leave one coefficient without data
        raise LabkitError(
            f"{name}: the samples that agree with the law within rounding do not determine it"
            " (singular least-squares problem); cannot identify the law from this run"
        ) from None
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


#: The law's numbers :func:`law_difference` compares (a1 = 1 − a2 is not compared apart from a2).
COEFFICIENTS = ("a2", "c0", "c1", "two_K")
#: How many standard errors apart an identified number must be from the design's to be "off".
OFF_STDERRS = 3.0


@dataclass(frozen=True)
class CoefficientDifference:
    """One number of the law identified from a run, against the design's.

    Attributes
    ----------
    name : str
        ``"a2"``, ``"c0"``, ``"c1"`` or ``"two_K"`` (:data:`COEFFICIENTS`).
    design : float
        The design's value (a2 dimensionless, c0 and c1 in V per rad/s, 2K in 1/s).
    identified : float
        The value identified from the run, same unit.
    stderr : float
        Its standard error (:attr:`Identification.stderr`), same unit.
    off : bool
        The identified value is more than :data:`OFF_STDERRS` standard errors from the
        design's and differs from it by more than the verdict's tolerance
        (:data:`labkit.verdict.TOLERANCE`): the run's law has another value there.
    """

    name: str
    design: float
    identified: float
    stderr: float
    off: bool

    @property
    def rel_diff(self) -> float:
        """(identified − design)/|design|, a fraction (0.01 = 1 % larger)."""
        return (self.identified - self.design) / abs(self.design)

    @property
    def rel_stderr(self) -> float:
        """The standard error over |design|, a fraction."""
        return self.stderr / abs(self.design)

    @property
    def stderrs(self) -> float:
        """(identified − design)/stderr: how many standard errors apart (inf for a zero standard error)."""
        diff = self.identified - self.design
        return math.copysign(math.inf, diff) if self.stderr == 0.0 else diff / self.stderr


def law_difference(identified: Identification, design: RigController) -> tuple[CoefficientDifference, ...]:
    """The law identified from a run set against a design's, number by number: which of them is off.

    The verdict (:func:`labkit.verdict.judge_run`) fits only a common scale of c0 and c1
    and one of 2K; a design with another plant or time constant differs in the
    controller's zero and in a2 too, which those two corrections cannot say. This
    compares each number of the law with its standard error.

    Parameters
    ----------
    identified : Identification
        The law identified from the run (:func:`identify_run`).
    design : RigController
        The design's controller.

    Returns
    -------
    tuple of CoefficientDifference
        In the order of :data:`COEFFICIENTS`.
    """
    from labkit.verdict import TOLERANCE

    out = []
    for name in COEFFICIENTS:
        d, i, se = float(getattr(design, name)), float(getattr(identified, name)), float(identified.stderr[name])
        off = abs(i - d) > OFF_STDERRS * se and abs(i - d) > TOLERANCE * abs(d)
        out.append(CoefficientDifference(name, d, i, se, off))
    return tuple(out)
