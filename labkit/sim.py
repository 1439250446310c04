"""Linear simulation of the report's block diagram of the position loop (python-control).

The diagram, signal by signal (all discrete, sample time T)::

    set point (output counts) ──×2π/8192──► r (rad) ──(+)──► ×2K ──► ω_ref (rad/s)
                                                    ▲ −                   │
                                                    │            (+)◄─────┘
                                                    │             │ − ω
                                                    │             ▼
                                                    │    Gc(z) ──► m (V) ──► Gv(z) ──► ω (rad/s, motor)
                                                    │                                   │
                                                    │    y (rad) ◄── 1/gear ◄── Tz/(z−1) ◄┘  (motor angle, rad)
                                                    └─────────────┘
    output (counts) = y·8192/2π

The gain block is the rig software's 2K (K the root-locus gain of the report,
111.39): per unit K the forward path is then 2·b0·T/gear·(z + z1)/((z − 1)(z − zp))
when Gv is the design's own plant, which is :func:`labkit.design.outer_loop`'s
``G``, so the simulated loop has exactly the poles of ``closed_loop_poles(outer, K)``.
There is no rounding, clipping, backlash or friction here: that is the virtual
rig's business (:mod:`labkit.rig`). Part B keeps Gc and 2K and swaps Gv for
another arm's plant.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from labkit.errors import LabkitError, positive
from labkit.io import LabFile, is_frame, table_columns
from labkit.units import RAD_PER_COUNT

if TYPE_CHECKING:  # python-control is imported by the functions that build transfer functions
    import control

__all__ = ["DIPOLE_FRACTION", "LinearSim", "LoopPoles", "Mode", "loop_poles", "loop_transfer_functions", "simulate_linear"]



@dataclass(frozen=True)
class LinearSim:
    """Response of the linear block diagram to a set-point sequence.

    Attributes
    ----------
    time_s : numpy.ndarray
        k·T, s.
    setpoint_counts : numpy.ndarray
        Set point, output-shaft counts.
    output_counts : numpy.ndarray
        Simulated output-shaft position, counts (not rounded).
    motor_speed_rad_s : numpy.ndarray
        Motor speed ω, rad/s.
    m_volts : numpy.ndarray
        Controller output, volts (no saturation).
    T_s : float
        Sample time, s.
    two_K : float
        Position gain as the rig applies it, (rad/s)/rad.
    gear_ratio : float
        Motor turns per output turn.
    closed_loop : control.TransferFunction
        Set point counts → output counts (not reduced: it keeps the inner
        loop's cancelled pole/zero pairs).
    """

    time_s: np.ndarray
    setpoint_counts: np.ndarray
    output_counts: np.ndarray
    motor_speed_rad_s: np.ndarray
    m_volts: np.ndarray
    T_s: float
    two_K: float
    gear_ratio: float
    closed_loop: control.TransferFunction

    @property
    def motor_speed_counts_per_s(self) -> np.ndarray:
        """Motor speed in counts/s (ω·8192/2π)."""
        return self.motor_speed_rad_s / RAD_PER_COUNT


def _plant_tf(plant: Any, T: float) -> control.TransferFunction:
    import control

    gv = getattr(plant, "Gv_z", plant)
    if not isinstance(gv, control.TransferFunction):
        raise LabkitError(f"plant: expected a VelocityPlant or a discrete control.TransferFunction, got {type(plant).__name__}")
    if not gv.isdtime(strict=True) or not math.isclose(float(gv.dt), T, rel_tol=1e-9):
        raise LabkitError(f"plant: its sample time {gv.dt!r} differs from the controller's T = {T:g} s")
    return gv


def _controller_tf(inner: Any, plant: Any) -> control.TransferFunction:
    import control

    """Gc(z) of an InnerDesign, or of a RigController's coefficients at the plant's sample time."""
    Gc = getattr(inner, "Gc", None)
    if isinstance(Gc, control.TransferFunction):
        return Gc
    if all(hasattr(inner, k) for k in ("a1", "a2", "c0", "c1")):
        if plant is None:
            raise LabkitError("plant: a controller given by its coefficients needs the plant Gv(z) it runs on")
        gv = getattr(plant, "Gv_z", plant)
        if not isinstance(gv, control.TransferFunction) or not gv.isdtime(strict=True):
            raise LabkitError(f"plant: expected a VelocityPlant or a discrete control.TransferFunction, got {type(plant).__name__}")
        return control.tf([inner.c0, inner.c1, 0.0], [1.0, -inner.a1, -inner.a2], float(gv.dt))
    raise LabkitError("inner: expected an InnerDesign (with Gc) or a RigController (a1, a2, c0, c1)")


def loop_transfer_functions(
    inner: Any, two_K: float, gear_ratio: float, plant: Any = None
) -> dict[str, control.TransferFunction]:
    """Transfer functions of the diagram, built with control.series/feedback.

    Parameters
    ----------
    inner : InnerDesign or RigController
        Supplies Gc (``inner.Gc``, or built from the difference equation's a1, a2, c0,
        c1 at the plant's sample time), and, for an InnerDesign with ``plant`` None, Gv.
    two_K : float
        The rig's position gain 2K, (rad/s)/rad.
    gear_ratio : float
        Motor turns per output turn.
    plant : VelocityPlant or control.TransferFunction, optional
        Gv(z) to use instead of the design's (Part B); required with a RigController.

    Returns
    -------
    dict of control.TransferFunction
        ``"inner"`` ω/ω_ref; ``"forward"`` y/e_pos (rad/rad); ``"output"``
        set point counts → output counts; ``"speed"`` set point counts → ω (rad/s);
        ``"m"`` set point counts → m (V).
    """
    two_K = positive("two_K", two_K)
    gear = positive("gear_ratio", gear_ratio)
    Gc = _controller_tf(inner, plant)
    T = float(Gc.dt)
    Gv = _plant_tf(inner.plant if plant is None else plant, T)
    import control

    to_rad = control.tf([RAD_PER_COUNT], [1.0], T)
    to_counts = control.tf([1.0 / RAD_PER_COUNT], [1.0], T)
    gain = control.tf([two_K], [1.0], T)
    integ = control.tf([T, 0.0], [1.0, -1.0], T)
    gear_tf = control.tf([1.0 / gear], [1.0], T)

    inner_cl = control.feedback(control.series(Gc, Gv), 1)
    motor_to_out = control.series(integ, gear_tf)  # ω → y (rad)
    forward = control.series(gain, inner_cl, motor_to_out)
    out = control.series(to_rad, control.feedback(forward, 1), to_counts)
    speed = control.series(to_rad, control.feedback(control.series(gain, inner_cl), motor_to_out))
    vref = control.feedback(gain, control.series(inner_cl, motor_to_out))  # ω_ref / r
    m = control.series(to_rad, vref, control.feedback(Gc, Gv))
    return {"inner": inner_cl, "forward": forward, "output": out, "speed": speed, "m": m}


def _setpoint(setpoint_counts: Any, T_s: float | None) -> tuple[np.ndarray, float | None]:
    f = setpoint_counts
    if isinstance(f, LabFile) or (not is_frame(f) and is_frame(getattr(f, "data", None))):
        columns, column, _ = table_columns(f if isinstance(f, LabFile) else f.data)
        if "setpoint_counts" not in columns:
            raise LabkitError(f"{getattr(f, 'path', 'file')}: no setpoint_counts column (a run or profile is needed)")
        r = column("setpoint_counts")
        T = T_s if T_s is not None else getattr(f, "sample_time_s", None)
        return r, T
    if is_frame(setpoint_counts):
        if "setpoint_counts" not in setpoint_counts.columns:
            raise LabkitError("set point DataFrame: no setpoint_counts column")
        return setpoint_counts["setpoint_counts"].to_numpy(dtype=float), T_s
    try:
        r = np.asarray(setpoint_counts, dtype=float)
    except (TypeError, ValueError) as exc:
        raise LabkitError("setpoint_counts: expected numbers (output-shaft counts)") from exc
    return r, T_s


def simulate_linear(
    inner: Any,
    two_K: float,
    gear_ratio: float,
    setpoint_counts: Any,
    T_s: float | None = None,
    plant: Any = None,
) -> LinearSim:
    """Simulate the report's linear diagram driven by a set-point sequence.

    Parameters
    ----------
    inner : InnerDesign or RigController
        The controller Gc (and, for an InnerDesign, by default the plant Gv it was
        designed for). A RigController (e.g. one identified from a logged run) runs
        its difference equation on ``plant``.
    two_K : float
        The rig's position gain 2K, e.g. ``2 * design.outer.K_break``.
    gear_ratio : float
        Motor turns per output turn (38.4 on the course's rig).
    setpoint_counts : array-like, LabFile or DataFrame
        Set point per sample, output-shaft counts; a run or profile file gives
        its ``setpoint_counts`` column.
    T_s : float, optional
        Sample time, s. Defaults to the controller's; if given (or taken from a
        run) it must agree with it.
    plant : VelocityPlant or control.TransferFunction, optional
        Another arm's velocity plant Gv(z) (Part B); the controller is unchanged.
        Required with a RigController.

    Returns
    -------
    LinearSim
        Output position, motor speed and controller output per sample.
    """
    r, T_given = _setpoint(setpoint_counts, T_s)
    if r.ndim != 1 or r.size < 2:
        raise LabkitError(f"setpoint_counts: expected a 1-D sequence of at least 2 samples, got shape {r.shape}")
    if not np.all(np.isfinite(r)):
        raise LabkitError("setpoint_counts: holds NaN or Inf")
    tfs = loop_transfer_functions(inner, two_K, gear_ratio, plant)
    T = float(tfs["output"].dt)
    if T_given is not None and not math.isclose(float(T_given), T, rel_tol=1e-9):
        raise LabkitError(f"sample time T_s={T_given!r} s differs from the controller's T = {T:g} s")
    t = np.arange(r.size) * T

    import control

    def run(sys: control.TransferFunction) -> np.ndarray:
        y = np.asarray(control.forced_response(sys, T=t, U=r).outputs, dtype=float).reshape(-1)
        y.setflags(write=False)
        return y

    r_ro = r.copy()
    r_ro.setflags(write=False)
    t.setflags(write=False)
    return LinearSim(
        time_s=t,
        setpoint_counts=r_ro,
        output_counts=run(tfs["output"]),
        motor_speed_rad_s=run(tfs["speed"]),
        m_volts=run(tfs["m"]),
        T_s=T,
        two_K=float(two_K),
        gear_ratio=float(gear_ratio),
        closed_loop=tfs["output"],
    )


# --- chapter 7: the poles of the position loop with a controller on another plant

#: Imaginary parts below this (relative to the magnitude) are rounding: the pole is real.
_REAL_TOL = 1e-6


def _tidy(roots: Any) -> tuple[complex, ...]:
    """Roots largest magnitude first, upper pole of a pair first; rounding-level imaginary parts dropped."""
    out = [complex(r.real, 0.0) if abs(r.imag) <= _REAL_TOL * max(abs(r), 1.0) else complex(r) for r in roots]
    return tuple(sorted(out, key=lambda r: (-round(abs(r), 12), -r.imag)))


#: A pole forms a dipole with a zero nearer to it than this fraction of its distance to the nearest
#: other pole (its own complex conjugate aside) and to z = 1: the zero all but cancels its mode.
DIPOLE_FRACTION = 0.25
#: Real poles this close are one pole counted twice (a double root splits by rounding).
_SAME_POLE = 1e-6


@dataclass(frozen=True)
class Mode:
    """One pole of the loop (a complex pair once, a repeated real pole once), and what it does.

    Attributes
    ----------
    pole : complex
        The pole (of a pair, the one with the positive imaginary part).
    multiplicity : int
        2 for a real pole counted twice (the breakaway point of the design), else 1.
    time_constant_s : float
        The time constant of its envelope, −T/ln|z|, s (0 for a pole at the origin).
    damping_ratio : float
        Its damping ratio read in the s-plane (s = ln z / T); 1 for a real pole.
    zero : complex or None
        The closed-loop zero nearest to it (None: the loop has no zero).
    zero_distance : float
        How far that zero is, in the z-plane (inf without one).
    role : str
        ``"dipole"``: a zero lies nearer to it than :data:`DIPOLE_FRACTION` of its distance to the
        nearest other pole and to 1, so the zero all but cancels its mode; ``"fast"``: its time
        constant is under one sample, so it is over within a sample; ``"dominant"``: the slowest
        of the others, which sets how fast the loop settles; ``"other"``: the rest.
    """

    pole: complex
    multiplicity: int
    time_constant_s: float
    damping_ratio: float
    zero: complex | None
    zero_distance: float
    role: str

    @property
    def pair(self) -> bool:
        """A complex pair."""
        return self.pole.imag != 0.0


def _modes(poles: tuple[complex, ...], zeros: tuple[complex, ...], T: float) -> tuple[Mode, ...]:
    found: list[list] = []  # [pole, multiplicity]
    for p in poles:
        if p.imag < 0:
            continue
        same = next((m for m in found if p.imag == 0 and m[0].imag == 0 and abs(m[0] - p) <= _SAME_POLE), None)
        if same is not None:
            same[1] += 1
        else:
            found.append([p, 1])
    rows = []
    for p, mult in found:
        others = [q for q in poles if abs(q - p) > _SAME_POLE and abs(q - p.conjugate()) > _SAME_POLE]
        room = min([abs(q - p) for q in others] + [abs(1.0 - p)])
        tau = 0.0 if abs(p) == 0.0 else -T / math.log(abs(p))
        zeta = 1.0 if p.imag == 0.0 else float(-np.log(complex(p)).real / abs(np.log(complex(p))))
        rows.append({"pole": p, "multiplicity": mult, "time_constant_s": tau, "damping_ratio": zeta, "room": room,
                     "role": "fast" if tau < T else "other"})
    # each zero cancels one pole at most: the closest pole–zero pairs (against the pole's room) first
    free = list(zeros)
    pairs = sorted(((abs(z - r["pole"]) / r["room"] if r["room"] > 0 else math.inf, i, j)
                    for i, r in enumerate(rows) for j, z in enumerate(zeros)), key=lambda x: x[0])
    used_z: set[int] = set()
    for ratio, i, j in pairs:
        r = rows[i]
        if r["role"] == "other" and r["multiplicity"] == 1 and ratio < DIPOLE_FRACTION and j not in used_z:
            r["role"], r["zero_index"] = "dipole", j
            used_z.add(j)
    for r in rows:  # the zero beside each pole: its own dipole's, else the nearest one no dipole has taken
        j = r.get("zero_index")
        if j is None:
            candidates = [z for k, z in enumerate(zeros) if k not in used_z] or free
            zero = min(candidates, key=lambda z: abs(z - r["pole"]), default=None)
        else:
            zero = zeros[j]
        r["zero"], r["zero_distance"] = zero, (math.inf if zero is None else abs(zero - r["pole"]))
    slow = [r for r in rows if r["role"] == "other"]
    if slow:
        max(slow, key=lambda r: r["time_constant_s"])["role"] = "dominant"
    keys = ("pole", "multiplicity", "time_constant_s", "damping_ratio", "zero", "zero_distance", "role")
    return tuple(Mode(*(r[k] for k in keys)) for r in sorted(rows, key=lambda r: -r["time_constant_s"]))


@dataclass(frozen=True)
class LoopPoles:
    """Poles and zeros of the linear position loop (set point → output), common factors cancelled.

    Attributes
    ----------
    poles : tuple of complex
        Closed-loop poles, largest magnitude first (the upper pole of a pair first).
    zeros : tuple of complex
        Closed-loop zeros, in the same order. A pole next to a zero (a dipole) hardly
        shows in the response.
    T_s : float
        Sample time, s.
    """

    poles: tuple[complex, ...]
    zeros: tuple[complex, ...]
    T_s: float

    @property
    def modes(self) -> tuple[Mode, ...]:
        """Each pole once (a pair once, a double pole once), slowest first, with its role (:class:`Mode`)."""
        return _modes(self.poles, self.zeros, self.T_s)

    @property
    def dominant(self) -> Mode | None:
        """The dominant pole: the slowest that is neither in a dipole nor over within a sample (None: no such pole)."""
        return next((m for m in self.modes if m.role == "dominant"), None)

    @property
    def dipoles(self) -> tuple[Mode, ...]:
        """The poles that a zero all but cancels."""
        return tuple(m for m in self.modes if m.role == "dipole")

    def without(self, mode: Mode) -> float:
        """How much the unit-step response changes when a real pole and the zero beside it are taken out, fraction of the step.

        The loop's transfer function is rebuilt from its poles and zeros with unit gain at
        z = 1 (a position loop follows a constant set point exactly), once as it is and once
        without ``mode.pole`` and ``mode.zero``; the result is the largest difference of the
        two step responses. For a dipole it says how little the pair shows.

        Parameters
        ----------
        mode : Mode
            A real pole with a zero (:attr:`Mode.zero`), typically a dipole.

        Returns
        -------
        float
        """
        from scipy.signal import lfilter

        if mode.pair or mode.zero is None:
            raise LabkitError("without: expected a real pole with a zero beside it")

        def step(poles, zeros):
            num, den = np.real(np.poly(zeros)), np.real(np.poly(poles))
            num = np.concatenate([np.zeros(den.size - num.size), num]) * (np.polyval(den, 1.0) / np.polyval(num, 1.0))
            return lfilter(num, den, np.ones(n))

        slowest = max((m.time_constant_s for m in self.modes), default=self.T_s)
        n = int(min(20_000, max(50, math.ceil(10.0 * slowest / self.T_s))))
        poles, zeros = list(self.poles), list(self.zeros)
        poles.pop(int(np.argmin([abs(p - mode.pole) for p in poles])))
        zeros.pop(int(np.argmin([abs(z - mode.zero) for z in zeros])))
        return float(np.max(np.abs(step(self.poles, self.zeros) - step(poles, zeros))))

    def time_constant_s(self, pole: complex) -> float:
        """The time constant of a pole's envelope, −T/ln|z|, s."""
        return -self.T_s / math.log(abs(pole))

    def damping_ratio(self, pole: complex) -> float:
        """A pole's damping ratio read in the s-plane (s = ln z / T); 1 for a real pole."""
        s = np.log(complex(pole)) / self.T_s
        return 1.0 if pole.imag == 0.0 else float(-s.real / abs(s))


def loop_poles(inner: Any, two_K: float, gear_ratio: float, plant: Any = None) -> LoopPoles:
    """Poles and zeros of the linear position loop (:func:`loop_transfer_functions`), common factors cancelled.

    Parameters
    ----------
    inner, two_K, gear_ratio, plant
        As for :func:`loop_transfer_functions`.

    Returns
    -------
    LoopPoles
    """
    tf = loop_transfer_functions(inner, two_K, gear_ratio, plant)["output"]
    import control

    reduced = control.minreal(tf, tol=1e-9, verbose=False)
    return LoopPoles(_tidy(control.poles(reduced)), _tidy(control.zeros(reduced)), float(tf.dt))
