"""The rig software's law estimated from a logged run alone (:func:`identify_run`).

Only the rounded, clipped PWM is logged, so the estimate works with the rounding
bound of the law (:mod:`labkit.law`) and checks itself by replaying the run.

The constrained fit in (a2, c0, c1, 2K) is labkit's own small Levenberg–Marquardt in numpy
(:func:`_levenberg_marquardt`, with Newton's steps near the minimum), not scipy's
``least_squares``: importing ``scipy.optimize`` takes about three times as long as Python's
start-up with numpy, and was most of the time ``labkit identify`` and ``labkit verify-run`` took
to answer, for a fit of four numbers with an analytic Jacobian that starts from the
unconstrained linear solution and is well conditioned. tests/test_identify.py compares it with
scipy's ``least_squares(method="lm", x_scale="jac")``, as identify_run called it before, as the
oracle: on runs of random synthetic laws, of the virtual rig, the shipped runs and, with
``LABKIT_REAL_DATA``, the course's A_MORRIS.M and B_MORRIS.M, scipy's fit started from ours
finds no lower point (the identifications agree within 1e-9 in every estimate and standard
error), and scipy's fit from the same starts keeps the same samples and agrees within what its
own stopping rule leaves (about 1e-7; with its default tolerances, which identify_run used,
up to 1.1e-5 in 2K on data/B_VIRTUAL.M).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from labkit.errors import LabkitError
from labkit.law import RigController, run_arrays, verify_run
from labkit.units import PWM_LIMIT, PWM_PER_VOLT, RAD_PER_COUNT, relative_difference

__all__ = ["COEFFICIENTS", "CoefficientDifference", "Difference", "Identification", "LawComparison",
           "NotIdentifiable", "TOLERANCE", "compare_laws", "identify_run", "is_off", "law_difference"]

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
        from the (two-stage) least-squares Jacobian with a sandwich covariance whose residuals
        are correlated over two samples, as the rounding of three outputs makes them.
    match_within_1_pwm : float
        Fraction of the run's samples the estimated law reproduces within ±1 unit
        (replay as in :func:`verify_run`).
    n_used : int
        Samples in the final fit.
    n_rejected : int
        Unsaturated samples dropped because their residual exceeded what rounding can cause (1 unit).
    residual_rms_pwm : float
        RMS one-step residual of the used samples, PWM units.
    covariance : tuple of tuple of float, or None
        The full covariance of (a2, c0, c1, two_K), in the order of :data:`COEFFICIENTS`
        (units of each pair multiplied), the same estimate the standard errors come from;
        None for an Identification built by hand, whose numbers are then taken as
        uncorrelated (:meth:`covariance_matrix`).
    n_rejected_reversing : int
        Of the samples dropped, those where the estimated law reverses the drive (its output
        has the other sign than the logged PWM of the sample before, or that PWM was 0). On
        the course's measured runs nearly all of them are (A_MORRIS.M: 50 samples).
    rejected_nearer_zero_pwm : float
        On the samples dropped, how much nearer zero the logged PWM is than the estimated
        law's, on average, PWM units (negative: further from zero); NaN when none is dropped.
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
    covariance: tuple[tuple[float, ...], ...] | None = None
    n_rejected_reversing: int = 0
    rejected_nearer_zero_pwm: float = math.nan

    def controller(self) -> RigController:
        """The estimate as a :class:`RigController`."""
        return RigController(a1=self.a1, a2=self.a2, c0=self.c0, c1=self.c1, two_K=self.two_K)

    @property
    def values(self) -> np.ndarray:
        """(a2, c0, c1, two_K) as an array, in the order of :data:`COEFFICIENTS`."""
        return np.array([self.a2, self.c0, self.c1, self.two_K])

    def covariance_matrix(self) -> np.ndarray:
        """The covariance of (a2, c0, c1, two_K) as a 4 × 4 array (diagonal from :attr:`stderr` when not given)."""
        if self.covariance is None:
            return np.diag([float(self.stderr[n]) ** 2 for n in COEFFICIENTS])
        return np.array(self.covariance, dtype=float)

    @property
    def zero(self) -> float:
        """The controller's zero −c1/c0: the plant pole e^(−T/B) a Ragazzini design cancels (dimensionless)."""
        return -self.c1 / self.c0

    @property
    def zero_stderr(self) -> float:
        """The standard error of :attr:`zero`, by the delta method from :meth:`covariance_matrix`."""
        J = np.array([0.0, self.c1 / self.c0**2, -1.0 / self.c0, 0.0])
        return float(np.sqrt(max(0.0, J @ self.covariance_matrix() @ J)))


class NotIdentifiable(LabkitError):
    """A run the law cannot be identified from; :attr:`cause` says why, as a code.

    Attributes
    ----------
    cause : str
        ``"few_samples"`` (fewer than 20 unsaturated samples), ``"not_excited"`` (error,
        speed and PWM too uniform), ``"disagree"`` (fewer than 20 samples agree with any
        law within rounding), ``"singular"`` (the samples kept do not determine the law) or
        ``"gain_not_positive"`` (the estimated 2K is not positive).
    """

    def __init__(self, message: str, cause: str) -> None:
        super().__init__(message)
        self.cause = cause


def _hac_cov(J: np.ndarray, r: np.ndarray, k: np.ndarray, n_total: int, lags: int = 2) -> np.ndarray:
    """Sandwich covariance of least-squares parameters with residuals correlated over ``lags`` samples.

    The residual is a moving sum of three roundings (δ(k) − a1·δ(k−1) − a2·δ(k−2)), so its
    autocovariance ends after two samples: the truncated kernel (weight 1 up to ``lags``)
    is its exact form, where Newey–West's tapering weights (2/3, 1/3) would leave much of the
    negative correlation out and overstate the error of the smooth regressors (2K, the zero)
    about twofold (the spread over virtual runs that differ only in their encoders). Should
    the truncated form not be positive semi-definite, Newey–West's is used. k are the sample indices.
    """
    s = np.zeros((n_total, J.shape[1]))
    s[k] = J * r[:, None]
    gammas = [s[lag:].T @ s[:-lag] for lag in range(1, lags + 1)]
    meat = s.T @ s + sum(g + g.T for g in gammas)
    if np.linalg.eigvalsh(0.5 * (meat + meat.T)).min() < 0.0:
        meat = s.T @ s + sum((1.0 - lag / (lags + 1.0)) * (g + g.T) for lag, g in enumerate(gammas, 1))
    bread = np.linalg.inv(J.T @ J)  # LinAlgError when the fit does not determine the law
    return bread @ meat @ bread


def _levenberg_marquardt(fun: Callable[[np.ndarray], np.ndarray], x0: np.ndarray,
                         jac: Callable[[np.ndarray], np.ndarray],
                         curvature: Callable[[np.ndarray, np.ndarray], np.ndarray] | None = None,
                         max_steps: int = 50) -> np.ndarray:
    """The least-squares minimum of ``fun`` near ``x0``: Newton's steps with Levenberg–Marquardt's damping.

    Each step solves (H + λ·D²)·δ = −Jᵀr, where J is the Jacobian at x, r the residuals, D the
    Jacobian's column norms (scipy's ``x_scale="jac"``; a column of zeros counts as 1) and H the
    Hessian of ½‖r‖²: JᵀJ plus ``curvature(x, r)`` = Σ rᵢ·∇²rᵢ when given, else JᵀJ alone
    (Gauss–Newton). The curvature matters: for the law's bilinear model Gauss–Newton converges
    only linearly, by a factor 0.6 a step on some virtual runs, and stopped by a test on the
    sum of squares it ends about 1e-8 short of the minimum, as scipy's MINPACK does; Newton's
    steps converge quadratically, to the last digits. For p parameters the step is a p × p
    system (Cholesky's factor, in the scaled parameters). The damping λ starts at zero, grows
    tenfold after a step that raises the sum of squares (or when the system is not positive
    definite) and shrinks tenfold after one that does not. Near the minimum the sum changes by
    less than its rounding, so a step that leaves it the same within 1e-13 of itself counts as
    not raising it. The fit stops when a step moves the scaled parameters by less than 1e-14
    of their size, or by less than 1e-12 and not less than half the step before (the
    rounding's floor), when no damping keeps the sum of squares, or after ``max_steps``.

    Parameters
    ----------
    fun : callable
        The residuals at a parameter vector.
    x0 : numpy.ndarray
        The start.
    jac : callable
        The residuals' Jacobian at a parameter vector (rows the residuals).
    curvature : callable, optional
        ``curvature(x, r)``: Σ rᵢ·∇²rᵢ, the p × p second-order part of the Hessian.
    max_steps : int
        Most steps taken.

    Returns
    -------
    numpy.ndarray
        The parameters where the fit stopped.
    """
    x = np.asarray(x0, dtype=float).copy()
    r = fun(x)
    cost = float(r @ r)
    lam, last, newton = 0.0, math.inf, False
    for _ in range(max_steps):
        J = jac(x)
        scale = np.linalg.norm(J, axis=0)
        scale[scale == 0.0] = 1.0
        H = J.T @ J + curvature(x, r) if newton else J.T @ J
        H = H / np.outer(scale, scale)
        grad = (J.T @ r) / scale
        size = float(np.linalg.norm(scale * x)) + 1e-300
        while True:
            try:
                L = np.linalg.cholesky(H + lam * np.eye(x.size))
            except np.linalg.LinAlgError:  # not positive definite: damp more
                lam = 1e-3 if lam == 0.0 else 10.0 * lam
                if lam > 1e10:
                    return x
                continue
            u = -np.linalg.solve(L.T, np.linalg.solve(L, grad))
            trial = x + u / scale
            r_trial = fun(trial)
            cost_trial = float(r_trial @ r_trial)
            moved = float(np.linalg.norm(u)) / size
            if cost_trial <= cost * (1.0 + 1e-13):  # (NaN is not)
                x, r, cost = trial, r_trial, min(cost, cost_trial)
                lam = lam / 10.0 if lam > 1e-10 else 0.0
                if moved <= 1e-14 or (moved <= 1e-12 and moved > 0.5 * last):
                    return x
                last = moved
                newton = curvature is not None and moved <= 1e-3
                break
            if moved <= 1e-14 or lam > 1e10:
                return x  # no step keeps the sum of squares: its minimum, to rounding
            lam = 1e-3 if lam == 0.0 else 10.0 * lam
    return x


#: The fit :func:`identify_run` uses, ``_fit(fun, x0, jac, curvature) -> x``: the tests put scipy's ``least_squares``
#: here to compare the whole identification with it.
_fit = _levenberg_marquardt


def identify_run(run: Any, max_iter: int = 20) -> Identification:
    """Estimate a1, a2, c0, c1 and 2K from a logged run alone.

    Only the rounded, clipped PWM is logged. On samples where it and its two
    predecessors are below ±126 the law (with a1 = 1 − a2) reads, in PWM units,

        p(k) − p(k−1) = a2·(p(k−2) − p(k−1))
                        + g·[c0·(2K·err(k) − spd(k)) + c1·(2K·err(k−1) − spd(k−1))] + r(k),

    g = (2π/8192)·128/24, where r(k) comes from rounding three outputs and so
    stays within ±1 unit. In the products c0·2K, c1·2K, c0, c1 a linear
    regression has four coefficients for three unknowns; the estimate is the
    constrained least-squares fit in (a2, c0, c1, 2K) directly (:func:`_levenberg_marquardt`,
    started from the unconstrained linear fit), so no ratio of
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
        raise NotIdentifiable(f"{name}: only {k_all.size} samples with the PWM and its two predecessors unsaturated;"
                              " need 20", "few_samples")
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
        raise NotIdentifiable(f"{name}: the run does not excite the law (error, speed and PWM too uniform to identify it)",
                              "not_excited")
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

    def curvature(r: np.ndarray, X: np.ndarray) -> np.ndarray:
        """Σ r·∇²(model): the model is bilinear, c0 and c1 each times 2K."""
        S = np.zeros((4, 4))
        S[1, 3] = S[3, 1] = g * (r @ X[:, 1])
        S[2, 3] = S[3, 2] = g * (r @ X[:, 3])
        return S

    try:
        keep = np.ones(k_all.size, dtype=bool)
        refits = max(1, int(max_iter))
        for refit in range(refits):
            if np.count_nonzero(keep) < 20:
                raise NotIdentifiable(
                    f"{name}: fewer than 20 samples agree with the law within rounding; cannot identify it", "disagree"
                )
            # two-stage least squares: d replaced by its projection on the instruments
            coef, *_ = np.linalg.lstsq(Z_all[keep], d_all[keep], rcond=None)
            Xh = X_all[keep].copy()
            Xh[:, 0] = Z_all[keep] @ coef
            y = y_all[keep]
            theta = _fit(lambda th: model(th, Xh) - y, theta, lambda th: jac(th, Xh), lambda th, r: curvature(r, Xh))
            new_keep = np.abs(y_all - model(theta, X_all)) <= _ROUNDING_BOUND_PWM
            if np.array_equal(new_keep, keep) or refit == refits - 1:
                break  # the statistics below use the samples of this last fit
            keep = new_keep
        y, k_used = y_all[keep], k_all[keep]
        r = y - model(theta, X_all[keep])
        J = jac(theta, Xh)
        dof = max(1, y.size - 4)
        cov = _hac_cov(J, r, k_used, n) * (y.size / dof)
        cov = 0.5 * (cov + cov.T)  # symmetric to the last digit
    except np.linalg.LinAlgError:  # e.g. the kept samples leave one coefficient without data
        raise NotIdentifiable(
            f"{name}: the samples that agree with the law within rounding do not determine it"
            " (singular least-squares problem); cannot identify the law from this run", "singular"
        ) from None
    se = np.sqrt(np.clip(np.diag(cov), 0.0, None))
    a2, c0, c1, two_K = (float(v) for v in theta)
    if not (two_K > 0.0 and math.isfinite(two_K)):
        raise NotIdentifiable(f"{name}: the estimated 2K = {two_K!r} is not positive; the run does not determine the law",
                              "gain_not_positive")
    ctrl = RigController(a1=1.0 - a2, a2=a2, c0=c0, c1=c1, two_K=two_K)
    v = verify_run(run, ctrl)
    # the samples left out: where the law's output (the logged PWM less what the fit leaves over) reverses the drive
    out = ~keep
    k_out = k_all[out]
    law_out = p[k_out] - (y_all[out] - model(theta, X_all[out]))
    reversing = int(np.count_nonzero((np.sign(law_out) != np.sign(p[k_out - 1])) & (law_out != 0.0)))
    nearer = float(np.mean(np.abs(law_out) - np.abs(p[k_out]))) if k_out.size else math.nan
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
        covariance=tuple(tuple(float(x) for x in row) for row in cov),
        n_rejected_reversing=reversing,
        rejected_nearer_zero_pwm=nearer,
    )


#: The law's numbers :func:`law_difference` compares (a1 = 1 − a2 is not compared apart from a2).
COEFFICIENTS = ("a2", "c0", "c1", "two_K")
#: How many standard errors apart an identified number must be from the design's to be "off".
OFF_STDERRS = 3.0
#: ... and by how much more than this fraction of the design's value (the verdict's tolerance,
#: :data:`labkit.verdict.TOLERANCE`; the module docstring of :mod:`labkit.verdict` says why 1.5 %).
TOLERANCE = 0.015


def is_off(difference: float, stderr: float, reference: float, tolerance: float) -> bool:
    """The one rule for "off": beyond :data:`OFF_STDERRS` standard errors *and* beyond ``tolerance``·|reference|.

    Parameters
    ----------
    difference : float
        The two values' difference, in their unit.
    stderr : float
        The difference's standard error, same unit.
    reference : float
        The value the tolerance is a fraction of.
    tolerance : float
        Fraction (0.015 = 1.5 %).

    Returns
    -------
    bool
    """
    return abs(difference) > OFF_STDERRS * stderr and abs(difference) > tolerance * abs(reference)


class Difference:
    """A number against its reference, known to a standard error: the arithmetic of a comparison, once.

    The verdict's comparisons are all of this kind: a run's identified law against the design
    (:class:`CoefficientDifference`), the design the rig ran against the lab file's
    (:class:`labkit.ran_design.DesignDifference`). Each is a frozen dataclass that keeps the two
    numbers under its own names (those of its reason, of the command line's JSON and of the
    chapters: the design's and the identified, the lab file's and the ran), says which is the
    :attr:`reference` and which the :attr:`value`, and has a ``stderr`` field, the value's
    standard error in their unit; the fractions and the distance in standard errors are here.
    """

    stderr: float

    @property
    def reference(self) -> float:
        """The number set against, in its unit."""
        raise NotImplementedError  # pragma: no cover

    @property
    def value(self) -> float:
        """The number found, same unit."""
        raise NotImplementedError  # pragma: no cover

    @property
    def rel_diff(self) -> float:
        """(value − reference)/|reference|, a fraction (:func:`labkit.units.relative_difference`)."""
        return relative_difference(self.value, self.reference)

    @property
    def rel_stderr(self) -> float:
        """The standard error over |reference|, a fraction."""
        return self.stderr / abs(self.reference)

    @property
    def stderrs(self) -> float:
        """(value − reference)/stderr: how many standard errors apart (inf for a zero standard error)."""
        diff = self.value - self.reference
        return math.copysign(math.inf, diff) if self.stderr == 0.0 else diff / self.stderr


@dataclass(frozen=True)
class CoefficientDifference(Difference):
    """One number of the law identified from a run, against the design's (a reason of the verdict: ``code``).

    Attributes
    ----------
    name : str
        ``"a2"``, ``"c0"``, ``"c1"`` or ``"two_K"`` (:data:`COEFFICIENTS`).
    design : float
        The design's value (a2 dimensionless, c0 and c1 in V per rad/s, 2K in 1/s): the
        :attr:`~Difference.reference`.
    identified : float
        The value identified from the run, same unit: the :attr:`~Difference.value`.
    stderr : float
        Its standard error (:attr:`Identification.stderr`), same unit.
    off : bool
        The identified value is more than :data:`OFF_STDERRS` standard errors from the
        design's and differs from it by more than the verdict's tolerance
        (:data:`TOLERANCE`): the run's law has another value there.
    """

    code: ClassVar[str] = "coefficient"

    name: str
    design: float
    identified: float
    stderr: float
    off: bool

    @property
    def reference(self) -> float:
        """The design's value."""
        return self.design

    @property
    def value(self) -> float:
        """The identified value."""
        return self.identified


def law_difference(identified: Identification, design: RigController) -> tuple[CoefficientDifference, ...]:
    """The law identified from a run set against a design's, number by number: which of them is off.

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
    out = []
    for name in COEFFICIENTS:
        d, i, se = float(getattr(design, name)), float(getattr(identified, name)), float(identified.stderr[name])
        out.append(CoefficientDifference(name=name, design=d, identified=i, stderr=se, off=is_off(i - d, se, d, TOLERANCE)))
    return tuple(out)


# ----------------------------------------------------------------------------- two runs' laws against each other


@dataclass(frozen=True)
class LawComparison:
    """Two runs' identified laws, number by number: did they run the same controller?

    Attributes
    ----------
    names : tuple of str
        :data:`COEFFICIENTS`.
    first, second : tuple of float
        The two laws' numbers, in that order (a2 dimensionless, c0 and c1 V per rad/s, 2K 1/s).
    stderr : tuple of float
        The standard error of each difference, sqrt(se₁² + se₂²) (the runs are independent).
    differ : tuple of bool
        Each difference off by the verdict's rule (:func:`is_off`, the tolerance a fraction
        of the first law's value).
    """

    names: tuple[str, ...]
    first: tuple[float, ...]
    second: tuple[float, ...]
    stderr: tuple[float, ...]
    differ: tuple[bool, ...]

    @property
    def same(self) -> bool:
        """No number differs: the two runs ran the same controller, as far as they can tell."""
        return not any(self.differ)

    @property
    def differing(self) -> tuple[str, ...]:
        """The names of the numbers that differ."""
        return tuple(n for n, d in zip(self.names, self.differ) if d)

    def rel_diff(self, name: str) -> float:
        """(second − first)/|first| for one number, a fraction (:func:`labkit.units.relative_difference`)."""
        i = self.names.index(name)
        return relative_difference(self.second[i], self.first[i])


def compare_laws(first: Identification, second: Identification) -> LawComparison:
    """Whether two runs ran the same controller: each number of their identified laws, by the verdict's rule.

    Parameters
    ----------
    first, second : Identification

    Returns
    -------
    LawComparison
    """
    a, b = first.values, second.values
    se = np.sqrt([float(first.stderr[n]) ** 2 + float(second.stderr[n]) ** 2 for n in COEFFICIENTS])
    differ = tuple(is_off(float(y - x), float(s), float(x), TOLERANCE) for x, y, s in zip(a, b, se))
    return LawComparison(names=COEFFICIENTS, first=tuple(float(x) for x in a), second=tuple(float(x) for x in b),
                         stderr=tuple(float(s) for s in se), differ=differ)
