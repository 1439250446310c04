"""Was a logged run made with a given design? A verdict from the law and its rounding.

The rig logs the PWM it sent, so the law it ran can be checked sample by sample.
The test asks one question: by how much would the design's law have to be changed
to produce the logged PWM?

How it works
    1. *Pin the law to the log.* For each sample k whose PWM is not saturated, take
       the logged PWM of the two samples before as the law's past outputs and
       compute what the design adds in this sample, its increment

           u(k) = g·(c0·e(k) + c1·e(k−1)),  g = 128/24 PWM units per volt,

       with e the velocity error from the logged position error and speed. The
       one-step residual is r(k) = p(k) − a1·p(k−1) − a2·p(k−2) − u(k). If the run
       was made with this law, r(k) is the rounding of three outputs to whole PWM
       units and no more: |r(k)| ≤ ½(1 + |a1| + |a2|) = 1 unit, exactly. (A past
       output at the ±126 clip counts as exactly ±126: the rig feeds back its
       clipped value.)
    2. *Fit two corrections.* A law whose gain (c0 and c1 together) is larger by a
       fraction x, and whose 2K is larger by a fraction y, adds x·u(k) + y·w(k) to
       the residual, w(k) being the part of u(k) that comes from the position error.
       x and y are fitted by least squares. At rest u and w are zero, so those
       samples do not count; the samples that decide are those where the motor
       moves and the law's increment is tens of units, so that a 2 % stronger
       controller changes the PWM by a unit or more. Samples the fitted law still
       misses by more than the rounding bound are dropped and the fit repeated
       until the kept set stops changing: on a real rig these are the few samples
       where the logged speed jitters by more than the law saw.
    3. *Decide.* The run was made with the design when its sample time is the
       design's, it moves enough that rounding alone leaves x and y uncertain by
       at most a third of the tolerance (so that a law off by the tolerance is
       three standard errors away), and |x| and |y| are within the tolerance,
       1.5 %. A run at rest, or one that moves too little, cannot tell, and the
       answer is then "not made with this design".

Why 1.5 %
    Rounding alone gives x a standard error of about 0.15 % on the course's 16 s
    runs. Real runs made with their design still come out up to about 1 % off
    (A_MORRIS.M: x = −0.97 %, the speed jitter weakens the apparent gain), and the
    book's design from the virtual ROT445.M (c0 2.3 % above the report's) comes out
    2.1–2.4 % off on runs made with the report's controller. 1.5 % sits between
    the two with about 0.5 % (three standard errors) to spare on either side. The
    share of samples reproduced within ±1 PWM unit cannot do this: most samples
    are at rest, where every nearby controller gives the same drive.

What it cannot see
    a1 and a2 alone (a 5 % change of a2 moves x by 0.3 % at most): they change
    the PWM only through p(k−2) − p(k−1), which is small. A design differs from
    another in a2 only together with c0, which the test does see.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.law import RigController, run_arrays
from labkit.errors import LabkitError, positive
from labkit.units import PWM_LIMIT, PWM_PER_VOLT, RAD_PER_COUNT

__all__ = ["TOLERANCE", "Evidence", "Verdict", "evidence", "judge_run"]

#: Largest relative difference of the law's gain and of 2K that still counts as "this design".
TOLERANCE = 0.015
#: A run tells only if rounding alone leaves the fitted corrections uncertain by at most this.
_MAX_STDERR = TOLERANCE / 3.0
#: Relative difference of two sample times that still counts as equal.
_SAME_T = 1e-6
_MAX_REFITS = 50


@dataclass(frozen=True)
class Verdict:
    """Whether a logged run was made with a design, why, and the figures used.

    Attributes
    ----------
    made_with_design : bool
        True when the run's law is the design's within the test's tolerance.
    reasons : tuple of str
        Plain sentences, one per check, saying what was found.
    run_T_s, design_T_s : float
        Sample times of the run and of the design, s.
    gain_error : float
        Fitted x: how much stronger (positive) or weaker the law that made the run
        is than the design's in c0 and c1 together, as a fraction (0.01 = 1 %).
        NaN when the run does not move.
    two_K_error : float
        Fitted y: the same for 2K, fraction. NaN when the run does not move.
    gain_error_stderr, two_K_error_stderr : float
        Standard errors of x and y from rounding alone, fractions (inf when the run
        does not move).
    tolerance : float
        Largest |x| and |y| accepted, fraction.
    n_unsaturated : int
        Samples (from the third on) whose PWM is below the ±126 clip.
    n_used : int
        Of those, the samples the fitted law explains within the rounding bound.
    """

    made_with_design: bool
    reasons: tuple[str, ...]
    run_T_s: float
    design_T_s: float
    gain_error: float
    two_K_error: float
    gain_error_stderr: float
    two_K_error_stderr: float
    tolerance: float
    n_unsaturated: int
    n_used: int


def _ms(seconds: float) -> str:
    return f"{1e3 * seconds:.4g} ms"


def _limit(fraction: float) -> str:
    return f"{100.0 * fraction:g} %"


def _pct(fraction: float) -> str:
    return f"{100.0 * abs(fraction):.2f} %" if math.isfinite(fraction) else "more than 100 %"


def _pinned(controller: RigController, err: np.ndarray, spd: np.ndarray, p: np.ndarray):
    """Residual r, increment u and its position-error part w, on the unsaturated samples from k = 2."""
    c = controller
    g = RAD_PER_COUNT * PWM_PER_VOLT
    e = c.two_K * err - spd
    k = np.arange(2, p.size)
    k = k[np.abs(p[k]) < PWM_LIMIT]
    u = g * (c.c0 * e[k] + c.c1 * e[k - 1])
    w = g * c.two_K * (c.c0 * err[k] + c.c1 * err[k - 1])
    r = p[k] - c.a1 * p[k - 1] - c.a2 * p[k - 2] - u
    return r, np.column_stack([u, w])


def _fit(r: np.ndarray, X: np.ndarray, bound: float) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares (x, y), dropping samples beyond the rounding bound until the kept set is stable."""
    keep = np.ones(r.size, dtype=bool)
    for _ in range(_MAX_REFITS):
        coef, *_ = np.linalg.lstsq(X[keep], r[keep], rcond=None)
        new_keep = np.abs(r - X @ coef) <= bound
        if np.array_equal(new_keep, keep) or np.count_nonzero(new_keep) < 2:
            return coef, keep
        keep = new_keep
    coef, *_ = np.linalg.lstsq(X[keep], r[keep], rcond=None)  # not settled: the fit of the last kept set
    return coef, keep


@dataclass(frozen=True)
class Evidence:
    """What the verdict's fit sees: on each unsaturated sample, the design's increment and what the log leaves over.

    Attributes
    ----------
    T_s : float
        The run's sample time, s.
    increment_pwm : numpy.ndarray
        u(k): what the design's law adds in sample k, PWM units (see the module docstring).
    position_pwm : numpy.ndarray
        w(k): the part of u(k) that comes from the position error, PWM units.
    residual_pwm : numpy.ndarray
        r(k): the logged PWM minus what the design's law gives with the log's two past
        outputs, PWM units. A run made with the design leaves only rounding, within ±1.
    kept : numpy.ndarray of bool
        The samples the fitted law explains within the rounding bound (the fit's set).
    gain_error, two_K_error : float
        The fitted corrections x and y, fractions (r ≈ x·u + y·w on the kept samples);
        NaN when the run cannot tell them apart (it does not move, or u and w are not
        independent).
    """

    T_s: float
    increment_pwm: np.ndarray
    position_pwm: np.ndarray
    residual_pwm: np.ndarray
    kept: np.ndarray
    gain_error: float
    two_K_error: float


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
        The arrays :func:`judge_run` fits, read-only, and its fitted x and y.

    Raises
    ------
    LabkitError
        Not a run, a malformed run, or not a controller.
    """
    if not isinstance(controller, RigController):
        raise LabkitError(f"controller: expected a RigController, got {type(controller).__name__}")
    _, T, err, spd, p = run_arrays(run)
    c = controller
    r, X = _pinned(c, err, spd, p)
    x = y = math.nan
    keep = np.zeros(r.size, dtype=bool)
    if r.size >= 2 and np.any(X) and np.linalg.matrix_rank(X) == 2:
        coef, keep = _fit(r, X, 0.5 * (1.0 + abs(c.a1) + abs(c.a2)))
        x, y = (float(v) for v in coef)
    arrays = [np.array(a) for a in (X[:, 0], X[:, 1], r, keep)]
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
    r, X = ev.residual_pwm, np.column_stack([ev.increment_pwm, ev.position_pwm])
    rounding_sd = math.sqrt((1.0 + c.a1**2 + c.a2**2) / 12.0)  # three independent roundings
    x = y = math.nan
    se_x = se_y = math.inf
    n_used = 0
    if r.size < 2 or not np.any(X):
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
        gram = X[keep].T @ X[keep]
        if np.linalg.matrix_rank(gram) == 2:
            se_x, se_y = (float(v) for v in rounding_sd * np.sqrt(np.diag(np.linalg.inv(gram))))
        if max(se_x, se_y) > _MAX_STDERR:
            reasons.append(
                f"The run moves too little to tell: rounding alone leaves the law's gain uncertain by "
                f"±{_pct(se_x)} and its 2K by ±{_pct(se_y)}; the test needs ±{_limit(_MAX_STDERR)} or less."
            )
        else:
            for value, what in ((x, "gain (c0 and c1)"), (y, "position gain 2K")):
                side = "stronger" if value > 0 else "weaker"
                verdict = "within" if abs(value) <= TOLERANCE else "more than"
                reasons.append(
                    f"The law that made the run is {_pct(value)} {side} than the design's in its {what}, "
                    f"{verdict} the {_limit(TOLERANCE)} the test allows."
                )
            dropped = r.size - n_used
            if dropped:
                reasons.append(
                    f"{dropped} of {r.size} unsaturated samples differ from that law by more than rounding "
                    "allows and were left out (a real rig's logged speed jitters a little)."
                )
    tells = max(se_x, se_y) <= _MAX_STDERR
    made = bool(same_T and tells and abs(x) <= TOLERANCE and abs(y) <= TOLERANCE)
    return Verdict(
        made_with_design=made,
        reasons=tuple(reasons),
        run_T_s=run_T,
        design_T_s=design_T,
        gain_error=x,
        two_K_error=y,
        gain_error_stderr=se_x,
        two_K_error_stderr=se_y,
        tolerance=TOLERANCE,
        n_unsaturated=int(r.size),
        n_used=n_used,
    )
