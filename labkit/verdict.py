"""Was a logged run made with a given design? A verdict from the law identified from the run.

The rig logs the PWM it sent, so the law it ran can be read back from the log
(:func:`labkit.identify.identify_run`: a2, c0, c1 and 2K with their full covariance) and set
against the design's, number by number.

How it works
    1. *The sample time.* The run file's sample time against the design's (the law at
       another T is another law, whatever its coefficients).
    2. *Identify the law.* a2, c0, c1 and 2K with their covariance, from the samples the law
       explains within its rounding (:mod:`labkit.identify`). A run at rest, or one too
       uniform to determine the law, has none: the verdict says why
       (:class:`NotIdentified`, its cause a code).
    3. *Each number against the design's.* A number is off when it is more than three
       standard errors from the design's *and* differs from it by more than the
       tolerance, 1.5 % (:func:`labkit.identify.is_off`, :class:`labkit.identify.CoefficientDifference`).
       Where three standard errors exceed the tolerance (a2 on most runs, 2K on many), a run
       made with the design is found off in that number by chance once in about 230 to 370 runs:
       the identification is not biased by the rounding (its two-stage fit), it is the
       three standard errors' own rate, 1 in 370 for normal estimates, and the estimates' tails
       are somewhat heavier (2K of one synthetic law beyond three standard errors in 87 of 20,000
       runs, beyond four in 3; tests/test_verdict.py).
    4. *Decide.* Made with the design when the sample time is the design's, the run moves
       enough to tell (c0 and c1 known to a third of the tolerance, a2 and 2K to a third of
       10 %: :class:`TooLittleMotion` otherwise), and no number is off. A number off tells on
       its own, however poorly the others are known. The law's shape, its
       zero −c1/c0 and a2, is set against the design's beside it (:class:`ShapeCheck`): a
       fact for the page, which the four numbers decide.

The reasons (:attr:`Verdict.reasons`) are facts with their numbers, not sentences: one
frozen dataclass per kind, each with a ``code`` (``"sample_time"``, ``"not_identified"``,
``"moves_too_little"``, ``"coefficient"``, ``"shape"``). The command line and the book word them.

Why 1.5 %
    Real runs made with their design still come out up to about 1 % off (A_MORRIS.M: c0
    −1.0 %, five standard errors: the rig is not exactly the law), and the book's design from
    the virtual ROT445.M has a c0 2.3 % above the report's. 1.5 % sits between the two. The
    price: a design whose plant gain A is less than 1.5 % off (or B about as much) passes as
    well (:func:`plant_tolerance`). The share of samples reproduced within ±1 PWM unit
    cannot do even this: most samples are at rest, where every nearby controller gives the
    same drive.

What it cannot see
    a2 to better than about 6 %: a2 changes the PWM only through p(k−2) − p(k−1), which is
    small, and its standard error is about 2 %. 2K trades with the zero −c1/c0 (their
    correlation is about 0.98), so it is known to 0.6–0.8 % on the virtual runs and on
    B_MORRIS.M and to 1.75 % on A_MORRIS.M: a 2K off by less than 2–5 % is not seen. Holding
    the zero at the design's would pin 2K to about 0.25 %, but only by borrowing the design's
    zero: a zero one standard error off (0.1 %, about as far as the graphical and the
    least-squares reading of one step test are apart) moves that 2K by a standard error of
    its own, 0.6–1.75 %, so a run made with exactly the design's 2K would come out "off"
    beside a design from the other reading. The verdict holds no number at the design's. A
    design with another τ differs in a2 by far more than 6 %, and in c0 too; another B or A
    moves c0 (c0 grows about as B does, and as 1/A), which is known to 0.2 %.

The design's own law on the run (:func:`evidence`)
    For a figure of what the test sees: for each unsaturated sample k, the design's
    increment u(k) = k_pwm·(c0·e(k) + c1·e(k−1)), k_pwm = 128/24, its part w(k) from the
    position error, and the one-step residual d(k) = p(k) − a1·p(k−1) − a2·p(k−2) − u(k).
    A run made with the law leaves only the rounding of three outputs, |d(k)| ≤ 1 unit.
    A law stronger by δc in c0 and c1 and by δK in 2K adds δc·u(k) + δK·w(k), fitted by
    least squares with the samples beyond the rounding bound dropped; the covariance from
    rounding alone is :func:`rounding_covariance`. That fit assumes the design's zero and
    a2, so the verdict does not use it.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, ClassVar

import numpy as np

from labkit.errors import LabkitError, positive
from labkit.identify import OFF_STDERRS, TOLERANCE, CoefficientDifference, is_off
from labkit.law import RigController, run_arrays
from labkit.units import PWM_LIMIT, PWM_PER_VOLT, RAD_PER_COUNT

if TYPE_CHECKING:  # pragma: no cover
    from labkit.identify import Identification

__all__ = ["TOLERANCE", "MAX_STDERR", "MAX_STDERR_LOOSE", "REASON_CODES", "Evidence", "NotIdentified", "PlantTolerance", "Separation",
           "SampleTimeCheck", "ShapeCheck", "TooLittleMotion", "Verdict", "evidence", "judge_law",
           "judge_run", "plant_tolerance", "rounding_covariance", "separation"]

# TOLERANCE, the largest relative difference of an identified number from the design's that still counts as
# "this design", is labkit.identify's, where the rule for "off" is written (imported above).
#: A run tells only if c0 and c1 are known to this relative standard error: a third of the tolerance.
MAX_STDERR = TOLERANCE / 3.0
#: ... and a2 and 2K to this one, a third of 10 % (a run pins them less well: see the module docstring).
MAX_STDERR_LOOSE = 0.10 / 3.0
_MAX_STDERR_OF = {"a2": MAX_STDERR_LOOSE, "c0": MAX_STDERR, "c1": MAX_STDERR, "two_K": MAX_STDERR_LOOSE}
#: Relative difference of two sample times that still counts as equal.
_SAME_T = 1e-6
_MAX_REFITS = 50
#: Variance of one rounding to a whole PWM unit (uniform over ±½), PWM units².
_ROUNDING_VAR = 1.0 / 12.0
#: The kinds of reason a verdict gives (:attr:`Verdict.reasons`), by their ``code``.
REASON_CODES = ("sample_time", "not_identified", "moves_too_little", "coefficient", "shape")


# ----------------------------------------------------------------------------- the reasons


@dataclass(frozen=True)
class SampleTimeCheck:
    """The run's sample time against the design's.

    Attributes
    ----------
    run_T_s, design_T_s : float
        The two sample times, s.
    """

    code: ClassVar[str] = "sample_time"

    run_T_s: float
    design_T_s: float

    @property
    def same(self) -> bool:
        """The two are equal (to a millionth)."""
        return math.isclose(self.run_T_s, self.design_T_s, rel_tol=_SAME_T)


@dataclass(frozen=True)
class NotIdentified:
    """The run does not determine a law.

    Attributes
    ----------
    cause : str
        :attr:`labkit.identify.NotIdentifiable.cause`: ``"few_samples"``, ``"not_excited"``,
        ``"disagree"``, ``"singular"`` or ``"gain_not_positive"``.
    """

    code: ClassVar[str] = "not_identified"

    cause: str


@dataclass(frozen=True)
class TooLittleMotion:
    """The run moves too little to tell: one number is known less well than the test needs.

    Attributes
    ----------
    name : str
        ``"c0"`` (as identified) or ``"two_K"`` (at the design's shape).
    rel_stderr : float
        Its relative standard error, fraction.
    limit : float
        The most the test allows, :data:`MAX_STDERR` or :data:`MAX_STDERR_LOOSE`, fraction.
    """

    code: ClassVar[str] = "moves_too_little"

    name: str
    rel_stderr: float
    limit: float


@dataclass(frozen=True)
class ShapeCheck:
    """The law's shape, its zero −c1/c0 and a2, against the design's.

    Attributes
    ----------
    zero_design, zero_identified, zero_stderr : float
        The design's zero (its plant pole e^(−T/B)), the run's, and its standard error.
    a2_design, a2_identified, a2_stderr : float
        The same for a2.
    """

    code: ClassVar[str] = "shape"

    zero_design: float
    zero_identified: float
    zero_stderr: float
    a2_design: float
    a2_identified: float
    a2_stderr: float

    @property
    def zero_stderrs(self) -> float:
        """(identified − design)/stderr of the zero."""
        return _stderrs(self.zero_identified - self.zero_design, self.zero_stderr)

    @property
    def a2_stderrs(self) -> float:
        """(identified − design)/stderr of a2."""
        return _stderrs(self.a2_identified - self.a2_design, self.a2_stderr)

    @property
    def matches(self) -> bool:
        """Both within three standard errors (:data:`labkit.identify.OFF_STDERRS`) of the design's."""
        return abs(self.zero_stderrs) <= OFF_STDERRS and abs(self.a2_stderrs) <= OFF_STDERRS


def _stderrs(diff: float, se: float) -> float:
    return math.copysign(math.inf, diff) if se == 0.0 else diff / se


# ----------------------------------------------------------------------------- the verdict


@dataclass(frozen=True)
class Verdict:
    """Whether a logged run was made with a design, why, and the figures used.

    Attributes
    ----------
    made_with_design : bool
        The sample time is the design's, the run tells, and no number is off.
    reasons : tuple
        The facts that decide, in order, each a frozen dataclass with a ``code``
        (:data:`REASON_CODES`): :class:`SampleTimeCheck`; :class:`NotIdentified`, or, when the
        run cannot tell, :class:`TooLittleMotion` for each number known too poorly; a
        :class:`labkit.identify.CoefficientDifference` for a2, c0, c1 and 2K; the
        :class:`ShapeCheck`.
    run_T_s, design_T_s : float
        Sample times of the run and of the design, s.
    tells : bool
        The run determines a law, and either a number is off or every number is known
        well enough to say it is not: c0 and c1 to :data:`MAX_STDERR` or better, a2 and 2K
        to :data:`MAX_STDERR_LOOSE`.
    tolerance : float
        :data:`TOLERANCE`, fraction.
    identification : Identification or None
        The law identified from the run (None: the run does not determine one).
    differences : tuple of CoefficientDifference
        a2, c0, c1 and 2K as identified, against the design's (empty without a law).
    shape : ShapeCheck or None
        The zero and a2 against the design's (None without a law): a fact beside the
        verdict, which the numbers decide.
    """

    made_with_design: bool
    reasons: tuple[Any, ...]
    run_T_s: float
    design_T_s: float
    tells: bool
    tolerance: float
    identification: Identification | None
    differences: tuple[CoefficientDifference, ...]
    shape: ShapeCheck | None

    @property
    def same_T(self) -> bool:
        """The run's sample time is the design's."""
        return math.isclose(self.run_T_s, self.design_T_s, rel_tol=_SAME_T)

    @property
    def not_identified(self) -> str | None:
        """Why the run determines no law (:attr:`NotIdentified.cause`), None when it does."""
        return next((r.cause for r in self.reasons if isinstance(r, NotIdentified)), None)

    @property
    def shape_matches(self) -> bool:
        """The run's zero and a2 are the design's within their errors (False without a law)."""
        return self.shape is not None and self.shape.matches

    @property
    def off(self) -> tuple[str, ...]:
        """The names of the numbers that are off (of :data:`labkit.identify.COEFFICIENTS`)."""
        return tuple(d.name for d in self.differences if d.off)

    def difference(self, name: str) -> CoefficientDifference | None:
        """One number's comparison by its name (``"a2"``, ``"c0"``, ``"c1"``, ``"two_K"``); None without a law."""
        return next((d for d in self.differences if d.name == name), None)

    @property
    def n_used(self) -> int:
        """Samples the identification used (0 without a law)."""
        return 0 if self.identification is None else self.identification.n_used

    @property
    def n_dropped(self) -> int:
        """Unsaturated samples the identification left out, beyond what rounding can cause (0 without a law)."""
        return 0 if self.identification is None else self.identification.n_rejected

    @property
    def n_unsaturated(self) -> int:
        """Samples the identification could use: :attr:`n_used` + :attr:`n_dropped`."""
        return self.n_used + self.n_dropped

    @property
    def n_dropped_reversing(self) -> int:
        """Of the samples left out, those where the drive reverses (:attr:`labkit.identify.Identification.n_rejected_reversing`)."""
        return 0 if self.identification is None else self.identification.n_rejected_reversing

    @property
    def dropped_nearer_zero_pwm(self) -> float:
        """How much nearer zero the logged PWM is than the law's on the samples left out, PWM units (NaN: none)."""
        return math.nan if self.identification is None else self.identification.rejected_nearer_zero_pwm


def _design_T(controller: Any, sample_time_s: Any) -> float:
    """The design's sample time, s, once the design's two arguments to a verdict are checked."""
    if not isinstance(controller, RigController):
        raise LabkitError(f"controller: expected a RigController, got {type(controller).__name__}")
    return positive("sample_time_s", sample_time_s)


def judge_law(identification: Identification | Exception | None, controller: RigController, *,
              sample_time_s: float, run_T_s: float) -> Verdict:
    """The verdict on a run from its identified law (:func:`judge_run` identifies it first).

    Parameters
    ----------
    identification : Identification, or the NotIdentifiable error (or None) of a run without one
    controller, sample_time_s
        As for :func:`judge_run`.
    run_T_s : float
        The run's sample time, s, set against ``sample_time_s``.

    Returns
    -------
    Verdict
        Without a law (``identification`` not an Identification): ``tells`` False, no
        differences, the cause in ``reasons``.

    Raises
    ------
    LabkitError
        Not a controller, or a sample time of the design or the run that is not positive.
    """
    from labkit.identify import Identification, law_difference

    design_T = _design_T(controller, sample_time_s)
    run_T = positive("run_T_s", run_T_s)
    T_check = SampleTimeCheck(run_T_s=run_T, design_T_s=design_T)
    reasons: list[Any] = [T_check]
    if not isinstance(identification, Identification):
        reasons.append(NotIdentified(cause=getattr(identification, "cause", "not_excited")))
        return Verdict(made_with_design=False, reasons=tuple(reasons), run_T_s=run_T, design_T_s=design_T,
                       tells=False, tolerance=TOLERANCE, identification=None, differences=(), shape=None)
    i, c = identification, controller
    differences = law_difference(i, c)
    shape = ShapeCheck(zero_design=-c.c1 / c.c0, zero_identified=i.zero, zero_stderr=i.zero_stderr,
                       a2_design=c.a2, a2_identified=i.a2, a2_stderr=float(i.stderr["a2"]))
    off = any(d.off for d in differences)
    slack = [TooLittleMotion(name=d.name, rel_stderr=d.rel_stderr, limit=_MAX_STDERR_OF[d.name])
             for d in differences if not d.rel_stderr <= _MAX_STDERR_OF[d.name]]
    tells = off or not slack  # a number off tells, however poorly the others are known
    if not tells:
        reasons += slack
    reasons += differences
    reasons.append(shape)
    made = bool(T_check.same and tells and not off)
    return Verdict(made_with_design=made, reasons=tuple(reasons), run_T_s=run_T, design_T_s=design_T, tells=tells,
                   tolerance=TOLERANCE, identification=i, differences=differences, shape=shape)


def judge_run(run: Any, controller: RigController, *, sample_time_s: float) -> Verdict:
    """Decide whether a logged run was made with a design's controller (see the module docstring).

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

    Raises
    ------
    LabkitError
        Not a run, a malformed run, not a controller, or an impossible sample time.
    """
    from labkit.identify import NotIdentifiable, identify_run

    _design_T(controller, sample_time_s)  # before the identification: a wrong argument fails at once
    _, run_T, *_ = run_arrays(run)
    try:
        ident: Any = identify_run(run)
    except NotIdentifiable as exc:
        ident = exc
    return judge_law(ident, controller, sample_time_s=sample_time_s, run_T_s=run_T)


# ----------------------------------------------------------------------------- the design's own law on a run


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



# ----------------------------------------------------------------------------- what the tolerance separates


@dataclass(frozen=True)
class Separation:
    """How far the verdict sets another design's law from a run made with this one.

    Attributes
    ----------
    c0_rel_diff, two_K_rel_diff : float
        The other design's c0 and 2K against this one's, (other − this)/this, fractions.
    verdict : Verdict
        The run made with this design, judged against the other design.
    """

    c0_rel_diff: float
    two_K_rel_diff: float
    verdict: Verdict

    @property
    def stderrs(self) -> float:
        """The largest |identified − other| in standard errors over the numbers the verdict judges: how plainly it sees the difference."""
        v = self.verdict
        return max((abs(d.stderrs) for d in v.differences), default=math.nan)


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
