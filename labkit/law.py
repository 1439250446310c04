"""The rig software's control law, written once: the virtual rig and the run checks share it.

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
      cannot tell it from numpy's round-half-even: no exact tie occurs in the
      two runs. Truncation, floor and ceil are clearly worse: in the
      rounded-feedback predictor they reproduce 64–70 % of the unsaturated
      samples exactly, rounding 78 % (A) and 82 % (B).
    * The factor 2 in 2K is the rig software's: with 2K = 2·111.39 the report's
      coefficients reproduce ≥ 98 % of A_MORRIS and 99.8 % of B_MORRIS within
      ±1 unit; with K alone the replay misses by tens of units.

One law
    :func:`law_sample` is the law for one sample, written once in Python that numba
    compiles (:func:`compiled`: the same source, compiled on first use). The virtual
    rig's kernel (:mod:`labkit.rig.kernel`) calls the compiled one inside its
    simulation loop, and :func:`replay_law` and :func:`verify_run` run it in a loop over
    a logged run: compiled when the process has numba already (the rig, the book),
    plain Python otherwise (a command-line check, which would spend longer importing
    numba than replaying a run: :func:`plain`, the same source on Python floats, with
    math's functions and the builtins for numpy's, several times quicker than numpy's
    functions called on one float at a time); they give the same floats (IEEE arithmetic
    in the same order: numba compiles without fast-math). The elementwise helpers
    (:func:`velocity_error_rad_s`, :func:`round_half_away`, :func:`pwm_from_volts`) run
    the same pieces on numpy arrays.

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

import functools
import math
import sys
import types
from dataclasses import dataclass
from typing import Any

import numpy as np

from labkit.errors import LabkitError, finite
from labkit.io import LabFile, is_frame, table_columns
from labkit.units import PWM_PER_VOLT, RAD_PER_COUNT, VOLT_LIMIT

__all__ = [
    "RigController",
    "Verification",
    "compiled",
    "law_sample",
    "pwm_from_volts",
    "replay_law",
    "round_half_away",
    "run_arrays",
    "velocity_error_rad_s",
    "verify_run",
]

_RUN_NEEDS = ("error_counts", "motor_speed_counts_per_s", "pwm")
#: Replay modes, in the order of the compiled loop's ``mode`` argument.
_FEEDBACKS = ("reconstructed", "logged", "free")


# ----------------------------------------------------------------------------- the controller


@dataclass(frozen=True)
class RigController:
    """The rig software's controller: its four coefficients and the gain 2K it applies.

    The student types a1, a2, c0, c1 and K; the rig program doubles K itself (2K below).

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


# ----------------------------------------------------------------------------- the law's pieces
#
# Each works on floats and, elementwise, on float arrays; the public helpers below call
# them on arrays, the law calls them on the floats of one sample. compiled() gives them
# compiled by numba, with these options (in this order: a piece is compiled before its callers).

_COMPILED = (("_velocity_error", {"inline": "always"}), ("_round_half_away", {"inline": "always"}),
             ("_clip_volts", {"inline": "always"}), ("_pwm_from_volts", {"inline": "always"}),
             ("law_sample", {"inline": "always"}), ("_replay_loop", {}))


def _velocity_error(err, speed, two_K):
    return err * (two_K * RAD_PER_COUNT) - speed * RAD_PER_COUNT


def _round_half_away(x):
    return np.copysign(np.floor(np.abs(x) + 0.5), x)


def _clip_volts(m):
    return np.minimum(np.maximum(m, -VOLT_LIMIT), VOLT_LIMIT)


def _pwm_from_volts(m):
    return _round_half_away(_clip_volts(m) * PWM_PER_VOLT)


def law_sample(err, speed, m1, m2, e1, a1, a2, c0, c1, two_K, quantise, saturate):
    """The rig software's law for one sample (plain Python; ``compiled().law_sample`` in numba code).

    Parameters
    ----------
    err : float
        Position error, set point minus output, output counts.
    speed : float
        Motor speed, counts/s.
    m1, m2 : float
        The two previous outputs, V, as this function returned them (clipped, unrounded).
    e1 : float
        The previous velocity error, rad/s.
    a1, a2, c0, c1, two_K : float
        The controller (:class:`RigController`).
    quantise : bool
        Round the drive to whole PWM units (False: the virtual rig's continuous model).
    saturate : bool
        Clip the output at ±126 units (False: the virtual rig without saturation).

    Returns
    -------
    (pwm, m, e) : tuple of float
        The drive in PWM units, the output m(k) in V to feed back, and e(k) in rad/s.
    """
    e = _velocity_error(err, speed, two_K)
    m = a1 * m1 + a2 * m2 + c0 * e + c1 * e1
    if saturate:
        m = _clip_volts(m)
    raw = m * PWM_PER_VOLT
    pwm = _round_half_away(raw) if quantise else raw
    return pwm, m, e


def _replay_loop(err, speed, logged, a1, a2, c0, c1, two_K, mode):
    """The law over a logged run; mode 0 reconstructed, 1 logged, 2 free feedback."""
    out = np.empty(len(err))  # (len: plain() passes lists)
    m1 = m2 = e1 = 0.0
    for k in range(len(err)):
        pwm, m, e = law_sample(err[k], speed[k], m1, m2, e1, a1, a2, c0, c1, two_K, True, True)
        out[k] = pwm
        if mode == 0:  # keep the law's volts, moved into the logged PWM's rounding cell
            m = min(max(m, (logged[k] - 0.5) / PWM_PER_VOLT), (logged[k] + 0.5) / PWM_PER_VOLT)
        elif mode == 1:
            m = logged[k] / PWM_PER_VOLT
        m2, m1, e1 = m1, m, e
    return out


@functools.cache
def compiled() -> types.SimpleNamespace:
    """The law's pieces compiled by numba (:func:`labkit.numba_cache.cached_njit`), on first use.

    Returns
    -------
    types.SimpleNamespace
        ``law_sample`` (which :mod:`labkit.rig.kernel` calls in its loop) and the pieces it
        calls, by the names of this module. Each is this module's function, its globals
        pointing at the compiled pieces.
    """
    from labkit.numba_cache import cached_njit

    space = dict(globals())
    for name, options in _COMPILED:
        space[name] = cached_njit(_rebound(name, space), **options)
    return _pieces(space)


def load_compiled() -> None:
    """Load the compiled law into this process now rather than at its first replay.

    Numba's first load of compiled code in a process (from its cache, else compiling) starts LLVM:
    about 0.2 s. A process that forks workers which replay runs (the book's warm kernels) calls this
    once, so that each worker starts with the law loaded.
    """
    one = np.zeros(1)
    compiled().replay_loop(one, one, one, 0.0, 0.0, 0.0, 0.0, 1.0, 2)


#: The numpy functions the law's pieces call, as :func:`plain` gives them: math's and the builtins, which on a Python
#: float give the very floats numpy's give (min and max keep a NaN first argument, as np.minimum and np.maximum do;
#: math.floor refuses inf and NaN, which :func:`_replay` leaves to the loop with numpy's functions).
_FLOAT_MATH = types.SimpleNamespace(abs=abs, copysign=math.copysign, floor=math.floor, minimum=min, maximum=max,
                                    empty=np.empty)


@functools.cache
def plain() -> types.SimpleNamespace:
    """The law's pieces for Python floats (lists, not arrays, for ``replay_loop``'s signals), without numba.

    Each is this module's function, its ``np`` the math of :data:`_FLOAT_MATH`: numpy's functions called on one float
    at a time, and numpy's floats, made a plain replay four to eight times slower (30 ms for a run of 2000 samples).

    Returns
    -------
    types.SimpleNamespace
        By the names of :func:`compiled`.
    """
    space = {**globals(), "np": _FLOAT_MATH}
    for name, _ in _COMPILED:
        space[name] = _rebound(name, space)
    return _pieces(space)


def _rebound(name: str, space: dict[str, Any]) -> Any:
    """This module's function ``name`` with the globals ``space`` (where its callees are the pieces put there)."""
    f = globals()[name]
    g = types.FunctionType(f.__code__, space, f.__name__, f.__defaults__, f.__closure__)
    g.__qualname__, g.__module__, g.__doc__ = f.__qualname__, f.__module__, f.__doc__
    return g


def _pieces(space: dict[str, Any]) -> types.SimpleNamespace:
    """The pieces of :data:`_COMPILED` in ``space``, by their names without the underscore."""
    return types.SimpleNamespace(**{name.lstrip("_"): space[name] for name, _ in _COMPILED})


def _elementwise(fn: Any, *values: Any) -> Any:
    """An elementwise piece of the law on broadcast float arrays; the input's shape (a scalar for scalars)."""
    arrays = [np.asarray(v, dtype=float) for v in values]
    shape = np.broadcast_shapes(*(a.shape for a in arrays))
    flat = [np.ascontiguousarray(np.broadcast_to(a, shape)).ravel() for a in arrays]
    return fn(*flat).reshape(shape)[()]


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
        e in rad/s (motor shaft), shape of the broadcast inputs.
    """
    return _elementwise(_velocity_error, position_error_counts, motor_speed_counts_per_s, float(two_K))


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
    return _elementwise(_round_half_away, x)


def pwm_from_volts(m_volts: Any) -> Any:
    """Drive command in PWM units: m clipped to ±126 units' volts, then round(m·128/24).

    Parameters
    ----------
    m_volts : float or array
        Controller output, volts.

    Returns
    -------
    numpy.ndarray or numpy.float64
        Whole PWM units (as floats) in [−126, 126].
    """
    return _elementwise(_pwm_from_volts, m_volts)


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
    if is_frame(run):
        name, table, T = "run DataFrame", table_columns(run), T_s
    elif isinstance(run, LabFile) or is_frame(getattr(run, "data", None)):
        name = str(getattr(run, "path", "run"))
        kind = getattr(run, "kind", "run")
        if kind != "run":
            raise LabkitError(f"{name}: a closed-loop run (7 columns) is needed, got a {kind!r} file")
        table = table_columns(run if isinstance(run, LabFile) else run.data)
        T = T_s if T_s is not None else run.sample_time_s
    else:
        raise LabkitError(f"expected a run (LabFile from read_run or a DataFrame), got {type(run).__name__}")
    columns, column, n_rows = table
    missing = [c for c in _RUN_NEEDS if c not in columns]
    if missing:
        raise LabkitError(f"{name}: missing column(s) {', '.join(missing)}; a run needs {', '.join(_RUN_NEEDS)}")
    if n_rows < 3:
        raise LabkitError(f"{name}: {n_rows} samples; a run needs at least 3")
    if T is None:
        if "time_s" not in columns:
            raise LabkitError(f"{name}: no sample time given and no time_s column")
        t = column("time_s")
        T = float(np.median(np.diff(t)))
    T = float(T)
    if not (math.isfinite(T) and T > 0.0):
        raise LabkitError(f"{name}: sample time {T!r} s is not positive")
    cols = [column(c) for c in _RUN_NEEDS]
    for c, v in zip(_RUN_NEEDS, cols):
        if not np.all(np.isfinite(v)):
            raise LabkitError(f"{name}: column {c} holds NaN or Inf")
    return name, T, cols[0], cols[1], cols[2]


def _replay(controller: Any, run: Any, feedback: str) -> tuple[float, np.ndarray, np.ndarray]:
    """(T, replayed PWM, logged PWM) of a run, the arguments checked."""
    if not isinstance(controller, RigController):
        raise LabkitError(f"controller: expected a RigController, got {type(controller).__name__}")
    if feedback not in _FEEDBACKS:
        raise LabkitError(f"feedback={feedback!r}: expected one of {', '.join(_FEEDBACKS)}")
    _, T, err, spd, logged = run_arrays(run)
    c = controller
    args = (c.a1, c.a2, c.c0, c.c1, c.two_K, _FEEDBACKS.index(feedback))
    if "numba" in sys.modules:  # the same floats either way (module docstring)
        pwm = compiled().replay_loop(err, spd, logged, *args)
    else:
        try:
            pwm = plain().replay_loop(err.tolist(), spd.tolist(), logged.tolist(), *args)
        except (ValueError, OverflowError):  # math.floor of inf or NaN (an absurd controller): numpy's floor
            pwm = _replay_loop(err, spd, logged, *args)
    return T, pwm, logged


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
    return _replay(controller, run, feedback)[1]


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
    T, pwm, logged = _replay(controller, run, feedback)
    d = np.abs(pwm - logged)
    return Verification(
        T_s=T,
        match_within_1_pwm=float(np.mean(d <= 1.0)),
        max_abs_pwm_error=float(d.max()),
        n_samples=int(d.size),
        match_exact=float(np.mean(d == 0.0)),
        feedback=feedback,
    )
