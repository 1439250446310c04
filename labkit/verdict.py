"""Was a logged run made with a given design? A verdict from the law and its rounding.

The rig logs the PWM it sent, so the law it ran can be checked sample by sample.
The test asks one question: by how much would the design's law have to be changed
to produce the logged PWM?

How it works
    1. *Pin the law to the log.* For each sample k whose PWM p(k) is not saturated,
       take the logged PWM of the two samples before as the law's past outputs and
       compute what the design adds in this sample, its increment

           u(k) = k_pwm·(c0·e(k) + c1·e(k−1)),  k_pwm = 128/24 PWM units per volt,

       with e the velocity error from the logged position error and speed. The
       one-step residual is d(k) = p(k) − a1·p(k−1) − a2·p(k−2) − u(k). If the run
       was made with this law, d(k) is the rounding of three outputs to whole PWM
       units and no more: d(k) = δ(k) − a1·δ(k−1) − a2·δ(k−2), δ the rounding of each
       output, so |d(k)| ≤ ½(1 + |a1| + |a2|) = 1 unit, exactly. (A past output at the
       ±126 clip counts as exactly ±126: the rig feeds back its clipped value.)
    2. *Fit two corrections.* A law whose gain (c0 and c1 together) is larger by a
       fraction δc, and whose 2K is larger by a fraction δK, adds δc·u(k) + δK·w(k) to
       the residual, w(k) being the part of u(k) that comes from the position error.
       δc and δK are fitted by least squares. At rest u and w are zero, so those
       samples do not count; the samples that decide are those where the motor
       moves and the law's increment is tens of units, so that a 2 % stronger
       controller changes the PWM by a unit or more. Samples the fitted law still
       misses by more than the rounding bound are dropped and the fit repeated
       until the kept set stops changing. On the course's measured runs these are
       samples where the drive reverses (:attr:`Evidence.reverses`): there the rig
       logged a drive 1 to 2.5 units nearer zero than the law gives from the logged
       inputs (A_MORRIS.M: 50 samples, 1.7 units on average), which the law as
       written has no term for. The virtual rig's runs have none.
    3. *Decide.* The run was made with the design when its sample time is the
       design's, it moves enough that rounding alone leaves δc and δK uncertain by
       at most a third of the tolerance (so that a law off by the tolerance is
       three standard errors away), and |δc| and |δK| are within the tolerance,
       1.5 %. A run at rest, or one that moves too little, cannot tell, and the
       answer is then "not made with this design".

Standard errors
    From rounding alone, exactly: the δ(k) are taken as independent and uniform over
    ±½ unit (variance 1/12; 0 for an output at the clip, which is fed back exactly),
    and d(k) is their moving sum above, so neighbouring residuals are correlated
    (the sum of the weights 1 − a1 − a2 is 0 for an integrating law). The covariance
    of the fit is the sandwich (XᵀX)⁻¹·XᵀΣX·(XᵀX)⁻¹ with that Σ. Ignoring the
    correlation would double the standard error of δK, whose regressor w(k) is smooth.
    A Monte Carlo over the virtual rig's encoder phases gives the same spread
    (tests/test_verdict.py).

Why 1.5 %
    Rounding alone leaves δc uncertain by about 0.15 % and δK by about 0.1 % on the
    course's 16 s runs. Real runs made with their design still come out up to about
    1 % off (A_MORRIS.M: δc = −0.97 %, far more than rounding explains: the rig is
    not exactly the law), and the book's design from the virtual ROT445.M (c0 2.3 %
    above the report's) comes out 2.1–2.4 % off on runs made with the report's
    controller. 1.5 % sits between the two. The price: a design whose plant gain A
    is less than 1.5 % off (or B about as much) passes as well. The share of samples
    reproduced within ±1 PWM unit cannot do even this: most samples are at rest,
    where every nearby controller gives the same drive.

What it cannot see
    a1 and a2 alone (a 5 % change of a2 moves δc by 0.3 % at most): they change
    the PWM only through p(k−2) − p(k−1), which is small. A design differs from
    another in a2 only together with c0, which the test does see. Which coefficient
    a wrong design has wrong, the law identified from the run says
    (:func:`labkit.identify.law_difference`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.law import RigController, run_arrays
from labkit.errors import LabkitError, positive
from labkit.units import PWM_LIMIT, PWM_PER_VOLT, RAD_PER_COUNT

__all__ = ["TOLERANCE", "MAX_STDERR", "Evidence", "PlantTolerance", "Separation", "Verdict", "evidence", "judge_run",
           "plant_tolerance", "rounding_covariance", "separation"]

#: Largest relative difference of the law's gain (δc) and of 2K (δK) that still counts as "this design".
TOLERANCE = 0.015
#: A run tells only if rounding alone leaves δc and δK uncertain by at most this (a third of the tolerance).
MAX_STDERR = TOLERANCE / 3.0
#: Relative difference of two sample times that still counts as equal.
_SAME_T = 1e-6
_MAX_REFITS = 50
#: Variance of one rounding to a whole PWM unit (uniform over ±½), PWM units².
_ROUNDING_VAR = 1.0 / 12.0


@dataclass(frozen=True)
class Verdict:
    """Whether a logged run was made with a design, why, and the figures used.

    Attributes
    ----------
    made_with_design : bool
        True when the run's law is the design's within the test's tolerance.
    reasons : tuple of str
        Plain sentences, one per check, saying what was found (the command line prints them).
    run_T_s, design_T_s : float
        Sample times of the run and of the design, s.
    tells : bool
        The run moves enough to tell: rounding alone leaves δc and δK uncertain by at
        most :data:`MAX_STDERR`.
    gain_error : float
        Fitted δc: how much stronger (positive) or weaker the law that made the run
        is than the design's in c0 and c1 together, as a fraction (0.01 = 1 %).
        NaN when the run does not move.
    two_K_error : float
        Fitted δK: the same for 2K, fraction. NaN when the run does not move.
    gain_error_stderr, two_K_error_stderr : float
        Standard errors of δc and δK from rounding alone, fractions (inf when the run
        does not move).
    tolerance : float
        Largest |δc| and |δK| accepted, fraction.
    n_unsaturated : int
        Samples (from the third on) whose PWM is below the ±126 clip.
    n_used : int
        Of those, the samples the fitted law explains within the rounding bound.
    n_dropped_reversing : int
        Of the samples left out (``n_unsaturated − n_used``), those where the drive reverses
        (:attr:`Evidence.reverses`).
    dropped_nearer_zero_pwm : float
        On the samples left out, how much nearer zero the logged PWM is than the fitted
        law's, on average, PWM units (negative: further from zero); NaN when none is left out.
    """

    made_with_design: bool
    reasons: tuple[str, ...]
    run_T_s: float
    design_T_s: float
    tells: bool
    gain_error: float
    two_K_error: float
    gain_error_stderr: float
    two_K_error_stderr: float
    tolerance: float
    n_unsaturated: int
    n_used: int
    n_dropped_reversing: int
    dropped_nearer_zero_pwm: float

    @property
    def n_dropped(self) -> int:
        """Unsaturated samples left out of the fit."""
        return self.n_unsaturated - self.n_used

    @property
    def same_T(self) -> bool:
        """The run's sample time is the design's."""
        return math.isclose(self.run_T_s, self.design_T_s, rel_tol=_SAME_T)


def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:.4g} ms"


def _limit(fraction: float) -> str:
    return f"{100.0 * fraction:g} %"


def _pct(fraction: float) -> str:
    return f"{100.0 * abs(fraction):.2f} %" if math.isfinite(fraction) else "more than 100 %"


def _pinned(controller: RigController, err: np.ndarray, spd: np.ndarray, p: np.ndarray):
    """Sample indices k (unsaturated, from k = 2), residual d, and the columns u and w, there."""
    c = controller
    g = RAD_PER_COUNT * PWM_PER_VOLT
    e = c.two_K * err - spd
    k = np.arange(2, p.size)
    k = k[np.abs(p[k]) < PWM_LIMIT]
    u = g * (c.c0 * e[k] + c.c1 * e[k - 1])
    w = g * c.two_K * (c.c0 * err[k] + c.c1 * err[k - 1])
    d = p[k] - c.a1 * p[k - 1] - c.a2 * p[k - 2] - u
    return k, d, np.column_stack([u, w])


def _fit(d: np.ndarray, X: np.ndarray, bound: float) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (δc, δK), dropping samples beyond the rounding bound until the kept set is stable."""
    keep = np.ones(d.size, dtype=bool)
    for _ in range(_MAX_REFITS):
        coef, *_ = np.linalg.lstsq(X[keep], d[keep], rcond=None)
        new_keep = np.abs(d - X @ coef) <= bound
        if np.array_equal(new_keep, keep) or np.count_nonzero(new_keep) < 2:
            return coef, keep
        keep = new_keep
    coef, *_ = np.linalg.lstsq(X[keep], d[keep], rcond=None)  # not settled: the fit of the last kept set
    return coef, keep


def rounding_covariance(X: np.ndarray, k: np.ndarray, p: np.ndarray, a1: float, a2: float) -> np.ndarray:
    """Covariance of the least-squares fit of d(k) on X from rounding alone (2 × 2).

    d(k) = δ(k) − a1·δ(k−1) − a2·δ(k−2) with δ independent, of variance 1/12 (0 where the
    logged PWM is at the clip, which the rig feeds back exactly). With Σ the covariance of
    d over the samples ``k``, the fit's is (XᵀX)⁻¹·XᵀΣX·(XᵀX)⁻¹, and XᵀΣX = ZᵀVZ with
    Z = LᵀX, L the map from δ to d and V the variances of δ.

    Parameters
    ----------
    X : numpy.ndarray
        The fit's columns on the samples ``k``, shape (n, 2).
    k : numpy.ndarray
        The samples' indices in the run (each at least 2).
    p : numpy.ndarray
        The run's logged PWM, every sample.
    a1, a2 : float
        The law's output coefficients.

    Returns
    -------
    numpy.ndarray
        (2, 2), in the units of the fitted coefficients squared.

    Raises
    ------
    numpy.linalg.LinAlgError
        XᵀX singular.
    """
    Z = np.zeros((p.size, X.shape[1]))
    for lag, weight in ((0, 1.0), (1, -a1), (2, -a2)):
        np.add.at(Z, k - lag, weight * X)
    v = np.where(np.abs(p) >= PWM_LIMIT, 0.0, _ROUNDING_VAR)
    bread = np.linalg.inv(X.T @ X)
    return bread @ ((Z * v[:, None]).T @ Z) @ bread


@dataclass(frozen=True)
class Evidence:
    """What the verdict's fit sees: on each unsaturated sample, the design's increment and what the log leaves over.

    Attributes
    ----------
    T_s : float
        The run's sample time, s.
    sample : numpy.ndarray of int
        The index k of each sample in the run.
    increment_pwm : numpy.ndarray
        u(k): what the design's law adds in sample k, PWM units (see the module docstring).
    position_pwm : numpy.ndarray
        w(k): the part of u(k) that comes from the position error, PWM units.
    residual_pwm : numpy.ndarray
        d(k): the logged PWM minus what the design's law gives with the log's two past
        outputs, PWM units. A run made with the design leaves only rounding, within ±1.
    law_pwm : numpy.ndarray
        What the fitted law gives for sample k from the log's two past outputs, PWM units
        (the logged PWM minus what the fit leaves over; the design's law where there is no fit).
    reverses : numpy.ndarray of bool
        The drive reverses at sample k: :attr:`law_pwm` has the other sign than the
        logged PWM of the sample before (or that PWM was 0 and the law's is not).
    kept : numpy.ndarray of bool
        The samples the fitted law explains within the rounding bound (the fit's set).
    gain_error, two_K_error : float
        The fitted corrections δc and δK, fractions (d ≈ δc·u + δK·w on the kept samples);
        NaN when the run cannot tell them apart (it does not move, or u and w are not
        independent).
    """

    T_s: float
    sample: np.ndarray
    increment_pwm: np.ndarray
    position_pwm: np.ndarray
    residual_pwm: np.ndarray
    law_pwm: np.ndarray
    reverses: np.ndarray
    kept: np.ndarray
    gain_error: float
    two_K_error: float

    @property
    def fitted_residual_pwm(self) -> np.ndarray:
        """What the fitted law leaves over, d(k) − δc·u(k) − δK·w(k), PWM units (d(k) where there is no fit)."""
        if not (math.isfinite(self.gain_error) and math.isfinite(self.two_K_error)):
            return self.residual_pwm
        return self.residual_pwm - self.gain_error * self.increment_pwm - self.two_K_error * self.position_pwm


def evidence(run: Any, controller: RigController) -> Evidence:
    """The residuals and increments of a run under a design's law, and the fitted corrections.

    Parameters
    ----------
    run : LabFile or pandas.DataFrame
        A closed-loop run (see :func:`labkit.io.read_run`).
    controller : RigController
        The design's controller.

    Returns
    -------
    Evidence
        The arrays :func:`judge_run` fits, read-only, and its fitted δc and δK.

    Raises
    ------
    LabkitError
        Not a run, a malformed run, or not a controller.
    """
    if not isinstance(controller, RigController):
        raise LabkitError(f"controller: expected a RigController, got {type(controller).__name__}")
    _, T, err, spd, p = run_arrays(run)
    c = controller
    k, d, X = _pinned(c, err, spd, p)
    x = y = math.nan
    keep = np.zeros(d.size, dtype=bool)
    rest = d
    if d.size >= 2 and np.any(X) and np.linalg.matrix_rank(X) == 2:
        coef, keep = _fit(d, X, 0.5 * (1.0 + abs(c.a1) + abs(c.a2)))
        x, y = (float(v) for v in coef)
        rest = d - X @ coef
    law = p[k] - rest
    before = p[k - 1]
    reverses = (np.sign(law) != np.sign(before)) & (law != 0.0)
    arrays = [np.array(a) for a in (k, X[:, 0], X[:, 1], d, law, reverses, keep)]
    for a in arrays:
        a.setflags(write=False)
    return Evidence(T, *arrays, x, y)


def judge_run(run: Any, controller: RigController, *, sample_time_s: float) -> Verdict:
    """Decide whether a logged run was made with a design's controller.

    Parameters
    ----------
    run : LabFile or pandas.DataFrame
        A closed-loop run (see :func:`labkit.io.read_run`).
    controller : RigController
        The design's controller (e.g. ``Design.controller()``).
    sample_time_s : float
        The design's sample time, s.

    Returns
    -------
    Verdict
        The answer, the reasons in plain sentences and the fitted figures (see the
        module docstring for the test).

    Raises
    ------
    LabkitError
        Not a run, a malformed run, not a controller, or an impossible sample time.
    """
    design_T = positive("sample_time_s", sample_time_s)
    ev = evidence(run, controller)
    run_T = ev.T_s
    reasons = []

    same_T = math.isclose(run_T, design_T, rel_tol=_SAME_T)
    if same_T:
        reasons.append(f"The run's sample time is the design's, {_ms(design_T)}.")
    else:
        reasons.append(f"The run's sample time is {_ms(run_T)}, the design's {_ms(design_T)}.")

    c = controller
    d, X = ev.residual_pwm, np.column_stack([ev.increment_pwm, ev.position_pwm])
    x = y = nearer = math.nan
    se_x = se_y = math.inf
    n_used = n_reversing = 0
    if d.size < 2 or not np.any(X):
        reasons.append(
            "The run never moves the law: on every unsaturated sample the design's law adds nothing to its "
            "output, so the log cannot tell one controller from another."
        )
    elif np.linalg.matrix_rank(X) < 2:
        reasons.append(
            "The run cannot tell the law's gain from its 2K (its motor speed or its position error stays "
            "zero), so it cannot tell one controller from another."
        )
    else:
        keep = ev.kept
        n_used = int(np.count_nonzero(keep))
        x, y = ev.gain_error, ev.two_K_error
        if np.linalg.matrix_rank(X[keep]) == 2:
            _, _, _, _, p = run_arrays(run)
            cov = rounding_covariance(X[keep], ev.sample[keep], p, c.a1, c.a2)
            se_x, se_y = (float(v) for v in np.sqrt(np.diag(cov)))
        dropped = ~keep
        n_reversing = int(np.count_nonzero(dropped & ev.reverses))
        if dropped.any():  # the logged PWM is the law's plus what the fit leaves over
            law = ev.law_pwm[dropped]
            nearer = float(np.mean(np.abs(law) - np.abs(law + ev.fitted_residual_pwm[dropped])))
        if max(se_x, se_y) > MAX_STDERR:
            reasons.append(
                f"The run moves too little to tell: rounding alone leaves the law's gain uncertain by "
                f"±{_pct(se_x)} and its 2K by ±{_pct(se_y)}; the test needs ±{_limit(MAX_STDERR)} or less."
            )
        else:
            for value, se, what in ((x, se_x, "gain (c0 and c1 together)"), (y, se_y, "position gain 2K")):
                side = "stronger" if value > 0 else "weaker"
                verdict = "within" if abs(value) <= TOLERANCE else "more than"
                reasons.append(
                    f"The law that made the run is {_pct(value)} ± {_pct(se)} {side} than the design's in its {what}, "
                    f"{verdict} the {_limit(TOLERANCE)} the test allows."
                )
            n_dropped = d.size - n_used
            if n_dropped:
                where = ("at every one of them the drive reverses" if n_reversing == n_dropped else
                         f"at {n_reversing} of them the drive reverses" if n_reversing else
                         "at none of them does the drive reverse")
                reasons.append(
                    f"{n_dropped} of {d.size} unsaturated samples differ from that law by more than rounding "
                    f"allows and were left out: {where}, and the logged PWM there is on average "
                    f"{abs(nearer):.1f} units {'nearer' if nearer >= 0 else 'further from'} zero than the law's."
                )
    tells = max(se_x, se_y) <= MAX_STDERR
    made = bool(same_T and tells and abs(x) <= TOLERANCE and abs(y) <= TOLERANCE)
    return Verdict(
        made_with_design=made,
        reasons=tuple(reasons),
        run_T_s=run_T,
        design_T_s=design_T,
        tells=tells,
        gain_error=x,
        two_K_error=y,
        gain_error_stderr=se_x,
        two_K_error_stderr=se_y,
        tolerance=TOLERANCE,
        n_unsaturated=int(d.size),
        n_used=n_used,
        n_dropped_reversing=n_reversing,
        dropped_nearer_zero_pwm=nearer,
    )


# ----------------------------------------------------------------------------- what the tolerance separates


@dataclass(frozen=True)
class Separation:
    """How far the verdict sets another design's law from a run made with this one.

    Attributes
    ----------
    c0_rel_diff, two_K_rel_diff : float
        The other design's c0 and 2K against this one's, (other − this)/this, fractions.
    verdict : Verdict
        The run made with this design, judged against the other design: its δc and δK
        (with their standard errors) are what the test sees between the two.
    """

    c0_rel_diff: float
    two_K_rel_diff: float
    verdict: Verdict

    @property
    def stderrs(self) -> float:
        """The larger of |δc| and |δK| in their standard errors: how plainly the test sees the difference."""
        v = self.verdict
        return max(abs(v.gain_error) / v.gain_error_stderr, abs(v.two_K_error) / v.two_K_error_stderr)


def separation(run: Any, design: RigController, other: RigController, *, sample_time_s: float) -> Separation:
    """A run made with ``design``, judged against ``other``: what separates the two designs' laws.

    Parameters
    ----------
    run : LabFile or pandas.DataFrame
        A run made with ``design`` (a logged run, or the virtual rig's prediction).
    design, other : RigController
    sample_time_s : float
        The designs' sample time, s.

    Returns
    -------
    Separation
    """
    v = judge_run(run, other, sample_time_s=sample_time_s)
    return Separation(other.c0 / design.c0 - 1.0, other.two_K / design.two_K - 1.0, v)


@dataclass(frozen=True)
class PlantTolerance:
    """How far a design's plant may be off and its law still pass the verdict's tolerance.

    Attributes
    ----------
    A_rel, B_rel : float
        The relative change of A alone, and of B alone, that moves c0 by the tolerance
        (:data:`TOLERANCE`), fractions (positive: the smaller of the two directions).
    """

    A_rel: float
    B_rel: float


def plant_tolerance(A: float, B: float, T: float, tau: float, gear_ratio: float) -> PlantTolerance:
    """The changes of A and of B that the verdict's tolerance lets pass (c0 moved by :data:`TOLERANCE`).

    c0 is inversely proportional to A (Gc = F/(Gv(1 − F)) and Gv's gain is proportional to
    A), and grows about as B does; 2K depends on neither much. So a design from a plant
    whose A or B is off by less than these fractions gives a law the test accepts.

    Parameters
    ----------
    A : float
        Plant gain, counts/s per volt.
    B, T, tau : float
        Plant time constant, sample time and desired speed-loop time constant, s.
    gear_ratio : float

    Returns
    -------
    PlantTolerance
    """
    from labkit.design import design_chain

    def c0(a: float, b: float) -> float:
        return design_chain(A=a, B=b, T=T, tau=tau, gear_ratio=gear_ratio).inner.c0

    base = c0(A, B)
    a_rel = min(1.0 / (1.0 - TOLERANCE) - 1.0, 1.0 - 1.0 / (1.0 + TOLERANCE))  # c0 ∝ 1/A exactly
    step = 0.01
    slope = math.log(c0(A, B * (1.0 + step)) / base) / math.log(1.0 + step)  # d ln c0 / d ln B
    b_rel = math.expm1(math.log1p(TOLERANCE) / abs(slope)) if slope else math.inf
    return PlantTolerance(a_rel, b_rel)
