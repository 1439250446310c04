"""Controller design: Ragazzini's direct method for the inner velocity loop and
the root locus of the outer position loop.

Inner loop
    For a desired time constant τ the closed velocity loop should be
    F(z) = b0 (z + z1) / (z (z − zp)) with zp = e^(−T/τ): it keeps the plant's
    zero −z1 (which must not be cancelled), has one sample of delay (the
    plant's own) and F(1) = 1, so b0 = (1 − zp)/(1 + z1). The controller
    Gc = F / (Gv (1 − F)) then simplifies exactly to

        Gc(z) = c0 z (z − a) / ((z − 1)(z + a2)) = (c0 z² + c1 z) / (z² − a1 z − a2)

    with c0 = b0/g, c1 = −c0·a, a2 = b0·z1, a1 = 1 − a2, i.e. the rig's
    difference equation m(k) = a1 m(k−1) + a2 m(k−2) + c0 e(k) + c1 e(k−1).

Outer loop
    With the inner loop closed, the speed reference comes from the position
    error through the rig software's gain 2K, the motor angle is the sum of the
    speeds times T (Tz/(z − 1), whose z cancels F's 1/z) and the output angle is
    the motor angle over the gear ratio. Per unit K the forward path is

        G(z) = k (z + z1) / ((z − 1)(z − zp)),   k = 2·b0·T/gear.

    The closed-loop poles solve (z − 1)(z − zp) + K k (z + z1) = 0. The
    breakaway point, where two real poles meet, is the root between zp and 1 of
    dK/dz = 0, i.e. z² + 2 z1 z − (zp + z1(1 + zp)) = 0, so
    z = −z1 + sqrt((1 + z1)(zp + z1)). Written with d = 1 − zp (from expm1) and
    s = sqrt(1 − d/(1 + z1)) this is z = 1 − d/(1 + s), and the gain there is
    K = d²/(k (1 + z1)(1 + s)²): no difference of nearly equal numbers, so K
    keeps its digits even when zp is within 1e-12 of 1.

The cancelled pole
    Gc's zero at a cancels the plant's pole (:func:`cancellation`). A set-point step does
    not excite that mode at all: the drive per speed request is F/Gv = (b0/g)(z − a)/(z − zp)
    and the speed per request is F, neither with a pole at a. A disturbance at the plant's
    input (a voltage added to the drive) does: the speed per disturbance,
    Gv/(1 + Gc Gv) = Gv (1 − F), keeps the pole a, so it dies away with the plant's own B,
    B/τ times slower than the loop's τ.

The double pole as a time constant
    At the breakaway gain both closed-loop poles sit at zb, read as a time constant
    τc = −T/ln zb. A continuous double pole 1/(1 + τc s)² has the step response
    1 − (1 + t/τc) e^(−t/τc): its 10–90 % rise is :data:`DOUBLE_POLE_RISE_TAUS` ≈ 3.36 τc and it
    enters the ±2 % band for good at :data:`DOUBLE_POLE_SETTLING_TAUS` ≈ 5.83 τc.

Plausibility
    :func:`design_chain` warns (:class:`labkit.errors.LabkitWarning`) about
    designs that compute but make no sense on the rig, most often a unit slip
    (ms typed as s): a sample time not shorter than τ or than B, a τ over
    100 times B, a controller whose one count of speed error per sample already
    asks for more than the ±126-unit clip, and coefficients or a K that typing
    them into the rig (5 and 2 decimals) changes by more than 1 %.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass
from functools import cached_property
from typing import TYPE_CHECKING

import numpy as np

from labkit.errors import LabkitError, LabkitWarning, finite
from labkit.fit import StepFit
from labkit.plant import VelocityPlant, velocity_plant
from labkit.units import RAD_PER_COUNT, RIG_GAIN_FACTOR, TYPED_DECIMALS, VOLT_LIMIT, typed

if TYPE_CHECKING:  # pragma: no cover; python-control is imported when a transfer function is first asked for
    import control

    from labkit.law import RigController

__all__ = [
    "Cancellation",
    "DOUBLE_POLE_RISE_TAUS",
    "DOUBLE_POLE_SETTLING_TAUS",
    "cancellation",
    "double_pole_time",
    "Design",
    "InnerDesign",
    "OuterLoop",
    "closed_loop_poles",
    "design_chain",
    "gain_at",
    "outer_loop",
    "ragazzini",
    "coefficient_gap",
    "step_lag_samples",
]

def double_pole_time(fraction: float) -> float:
    """When the step response 1 − (1 + x) e^(−x) of a double pole reaches ``fraction``, in time constants.

    Parameters
    ----------
    fraction : float
        Between 0 and 1 (0.9 for 90 %).

    Returns
    -------
    float
        x = t/τc, from the lower real branch of Lambert's W: x = −1 − W₋₁(−(1 − fraction)/e).
    """
    from scipy.special import lambertw

    f = finite("fraction", fraction)
    if not 0.0 < f < 1.0:
        raise LabkitError(f"fraction={fraction!r}: expected a number between 0 and 1")
    return float(-1.0 - lambertw(-(1.0 - f) / math.e, -1).real)


@functools.cache
def _double_pole_taus() -> dict[str, float]:
    """The double pole's rise and settling times in its time constants (scipy's Lambert W, on first use)."""
    return {"DOUBLE_POLE_RISE_TAUS": double_pole_time(0.9) - double_pole_time(0.1),
            "DOUBLE_POLE_SETTLING_TAUS": double_pole_time(0.98)}


def __getattr__(name: str) -> float:
    """The module's two constants, computed on first use (scipy is imported only then).

    ``DOUBLE_POLE_RISE_TAUS``: the 10–90 % rise time of a double pole's step response, in its
    time constants (3.358). ``DOUBLE_POLE_SETTLING_TAUS``: when that response enters the ±2 %
    band for good, in its time constants (5.834).
    """
    if name in ("DOUBLE_POLE_RISE_TAUS", "DOUBLE_POLE_SETTLING_TAUS"):
        return _double_pole_taus()[name]
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


# A typed value that differs from the design by more than this fraction draws a warning.
_TYPED_TOLERANCE = 0.01
# A desired τ more than this many times B draws a warning.
_TAU_OVER_B_LIMIT = 100.0


@dataclass(frozen=True)
class InnerDesign:
    """Ragazzini design of the inner velocity loop.

    Attributes
    ----------
    plant : VelocityPlant
        The plant designed for.
    tau_s : float
        Desired closed-loop time constant, s.
    zp : float
        Desired closed-loop pole e^(−T/τ) (dimensionless).
    b0 : float
        Gain of F(z) that makes F(1) = 1 (dimensionless).
    F : control.TransferFunction
        Desired closed velocity loop b0 (z + z1)/(z (z − zp)), (rad/s)/(rad/s).
    Gc : control.TransferFunction
        Controller (c0 z² + c1 z)/(z² − a1 z − a2), volts per rad/s of speed error.
    a1, a2 : float
        Coefficients of m(k−1) and m(k−2) in the difference equation (a1 + a2 = 1).
    c0, c1 : float
        Coefficients of e(k) and e(k−1), volts per rad/s.

    F and Gc are made from the numbers on first use (the numbers need no python-control).
    """

    plant: VelocityPlant
    tau_s: float
    zp: float
    b0: float
    a1: float
    a2: float
    c0: float
    c1: float

    @cached_property
    def F(self) -> control.TransferFunction:  # noqa: D102 - documented in the class's Attributes
        import control

        b0, z1 = self.b0, self.plant.z1
        return control.tf([b0, b0 * z1], [1.0, -self.zp, 0.0], self.plant.T_s)

    @cached_property
    def Gc(self) -> control.TransferFunction:  # noqa: D102
        import control

        return control.tf([self.c0, self.c1, 0.0], [1.0, -self.a1, -self.a2], self.plant.T_s)


@dataclass(frozen=True)
class OuterLoop:
    """Root-locus design of the outer position loop.

    Attributes
    ----------
    inner : InnerDesign
        The inner-loop design it closes around.
    gear_ratio : float
        Motor turns per output turn.
    k_outer : float
        k = 2·b0·T/gear, the forward-path gain per unit K (rad/rad per unit K).
    G : control.TransferFunction
        Forward path per unit K, k (z + z1)/((z − 1)(z − zp)), made on first use.
    z_break : float
        Breakaway point of the real-axis locus between zp and 1.
    K_break : float
        Gain K at the breakaway point, 1/s: the number typed into the rig, which multiplies
        the position error by 2K itself.
    closed_loop_poles : tuple of complex
        Closed-loop poles at ``K_break``: the double real pole at ``z_break``.
    closed_loop_tau_s : float
        Equivalent time constant of that double pole, −T/ln(z_break), s.
    """

    inner: InnerDesign
    gear_ratio: float
    k_outer: float
    z_break: float
    K_break: float
    closed_loop_poles: tuple[complex, ...]
    closed_loop_tau_s: float

    @cached_property
    def G(self) -> control.TransferFunction:  # noqa: D102 - documented in the class's Attributes
        import control

        k, z1, zp = self.k_outer, self.inner.plant.z1, self.inner.zp
        return control.tf([k, k * z1], [1.0, -(1.0 + zp), zp], self.inner.plant.T_s)

    @property
    def double_pole_rise_s(self) -> float:
        """The 10–90 % rise time of a continuous double pole of time constant ``closed_loop_tau_s``, s."""
        return _double_pole_taus()["DOUBLE_POLE_RISE_TAUS"] * self.closed_loop_tau_s

    @property
    def double_pole_settling_s(self) -> float:
        """When that double pole's step response enters the ±2 % band for good, s."""
        return _double_pole_taus()["DOUBLE_POLE_SETTLING_TAUS"] * self.closed_loop_tau_s


@dataclass(frozen=True)
class Cancellation:
    """What becomes of the plant's pole a, which the controller's zero cancels.

    Attributes
    ----------
    pole : float
        The cancelled pole a = e^(−T/B) (dimensionless).
    B_s : float
        Its time constant, the plant's B, s.
    tau_s : float
        The speed loop's time constant τ, s.
    drive_per_request : control.TransferFunction
        Drive per speed request, Gc/(1 + Gc Gv) = F/Gv = (b0/g)(z − a)/(z − zp), V per rad/s:
        its one pole is zp.
    speed_per_request : control.TransferFunction
        Speed per speed request, F(z): no pole at a either.
    speed_per_disturbance : control.TransferFunction
        Speed per volt added to the drive at the plant's input, Gv/(1 + Gc Gv) = Gv (1 − F),
        rad/s per V: its poles are 0 (twice), a and zp.
    disturbance_modes : tuple of float or None
        The speed's response to a held 1 V step of that disturbance is, for k ≥ 2,
        ca·a^k + cp·zp^k with (ca, cp) these two numbers, rad/s per V; it settles at 0 (the
        controller's integrator). None when τ = B (zp = a, a double pole).
    """

    pole: float
    B_s: float
    tau_s: float
    drive_per_request: control.TransferFunction
    speed_per_request: control.TransferFunction
    speed_per_disturbance: control.TransferFunction
    disturbance_modes: tuple[float, float] | None

    @property
    def slower(self) -> float:
        """B/τ: how many times more slowly the cancelled mode dies away than the loop's own response."""
        return self.B_s / self.tau_s


def cancellation(inner: InnerDesign) -> Cancellation:
    """The cancelled plant pole of a Ragazzini design, and the loop's responses it is (not) in.

    Parameters
    ----------
    inner : InnerDesign

    Returns
    -------
    Cancellation
        The transfer functions in closed form (see the module docstring).
    """
    import control

    p, T = inner.plant, inner.plant.T_s
    a, zp, z1, g, b0, a2 = p.a, inner.zp, p.z1, p.gv, inner.b0, inner.a2
    drive = control.tf([b0 / g, -a * b0 / g], [1.0, -zp], T)
    # g (z + z1)(z − 1)(z + a2) / (z² (z − a)(z − zp))
    num = g * np.polymul(np.polymul([1.0, z1], [1.0, -1.0]), [1.0, a2])
    den = np.polymul([1.0, -a], [1.0, -zp])
    disturbance = control.tf(num, np.concatenate([den, [0.0, 0.0]]), T)
    # its step: Y(z) = g (z + z1)(z + a2) / (z (z − a)(z − zp)); the residues of Y(z) z^(k−1) at a and zp
    modes = None
    if abs(a - zp) > 1e-9:  # τ = B makes a double pole: then the modes are a^k and k·a^k
        ca = g * (a + z1) * (a + a2) / (a * a * (a - zp))
        cp = g * (zp + z1) * (zp + a2) / (zp * zp * (zp - a))
        modes = (float(ca), float(cp))
    return Cancellation(pole=a, B_s=p.B_s, tau_s=inner.tau_s, drive_per_request=drive, speed_per_request=inner.F,
                        speed_per_disturbance=disturbance, disturbance_modes=modes)


@dataclass(frozen=True)
class Design:
    """The whole design chain: fit (optional), plant, inner and outer loop.

    Attributes
    ----------
    fit : StepFit or None
        The step fit the plant came from, or ``None`` when A and B were given.
    plant : VelocityPlant
        Gp(s), Gp(z), Gv(z).
    inner : InnerDesign
        Ragazzini velocity-loop design.
    outer : OuterLoop
        Position loop and its breakaway gain.
    """

    fit: StepFit | None
    plant: VelocityPlant
    inner: InnerDesign
    outer: OuterLoop

    def controller(self) -> RigController:
        """The rig software's controller for this design (2K = 2·K_break).

        Returns
        -------
        labkit.law.RigController
            a1, a2, c0, c1 and two_K.
        """
        from labkit.law import RigController

        i = self.inner
        return RigController(a1=i.a1, a2=i.a2, c0=i.c0, c1=i.c1, two_K=RIG_GAIN_FACTOR * self.outer.K_break)


def ragazzini(plant: VelocityPlant, tau_s: float) -> InnerDesign:
    """Design the inner velocity loop by Ragazzini's direct method.

    Parameters
    ----------
    plant : VelocityPlant
        Velocity plant g (z + z1)/(z (z − a)).
    tau_s : float
        Desired closed-loop time constant, s.

    Returns
    -------
    InnerDesign
        F(z), Gc(z) and the difference-equation coefficients.

    Raises
    ------
    LabkitError
        τ ≤ 0 or T ≤ 0; a plant zero on or outside the unit circle (the
        controller would cancel it); a plant pole that the controller would
        cancel on or outside the unit circle; a desired pole e^(−T/τ) that is not
        strictly inside (0, 1) in floating point.
    """
    tau = finite("tau", tau_s)
    T = finite("sample time T", plant.T_s)
    if tau <= 0.0:
        raise LabkitError(f"tau={tau_s!r}: the desired time constant must be positive (s)")
    if T <= 0.0:
        raise LabkitError(f"sample time T={plant.T_s!r}: must be positive (s)")
    z1, a, g = float(plant.z1), float(plant.a), float(plant.gv)
    if not (math.isfinite(z1) and math.isfinite(a) and math.isfinite(g)) or g == 0.0:
        raise LabkitError(f"plant g={g!r}, z1={z1!r}, a={a!r}: expected finite numbers and g != 0")
    if abs(z1) >= 1.0:
        raise LabkitError(
            f"plant zero at z = {-z1:g} is on or outside the unit circle; Ragazzini's method "
            "would cancel it and leave an unstable (or undamped) hidden mode"
        )
    if abs(a) >= 1.0:
        raise LabkitError(
            f"plant pole at z = {a:g} is on or outside the unit circle; the controller would "
            "cancel it with a zero and leave an unstable hidden mode"
        )
    zp = math.exp(-T / tau)
    if not (0.0 < zp < 1.0):
        raise LabkitError(
            f"desired pole zp = exp(-T/tau) = {zp!r} for T={T:g} s, tau={tau:g} s is not inside (0, 1); "
            "choose tau comparable to the sample time"
        )
    b0 = -math.expm1(-T / tau) / (1.0 + z1)  # (1 − zp)/(1 + z1) without cancellation
    a2 = b0 * z1
    a1 = 1.0 - a2
    c0 = b0 / g
    c1 = -c0 * a
    if not math.isfinite(c0):
        raise LabkitError(
            f"plant g={g!r}: the controller gain c0 = b0/g overflows (expected a finite gain; is A or B absurd?)"
        )
    return InnerDesign(plant=plant, tau_s=tau, zp=zp, b0=b0, a1=a1, a2=a2, c0=c0, c1=c1)


def coefficient_gap(tf: control.TransferFunction, reference: control.TransferFunction) -> float:
    """Largest difference between the coefficients of two transfer functions, both made monic.

    Parameters
    ----------
    tf, reference : control.TransferFunction
        SISO, with numerators and denominators of the same orders.

    Returns
    -------
    float
        max |coefficient difference| (dimensionless).

    Raises
    ------
    LabkitError
        When the orders differ (they are then not the same transfer function).
    """
    def monic(g):
        num = np.trim_zeros(np.atleast_1d(np.asarray(g.num_array[0, 0], dtype=float)), "f")
        den = np.trim_zeros(np.atleast_1d(np.asarray(g.den_array[0, 0], dtype=float)), "f")
        return num / den[0], den / den[0]

    (n1, d1), (n2, d2) = monic(tf), monic(reference)
    if n1.shape != n2.shape or d1.shape != d2.shape:
        raise LabkitError(f"the transfer functions differ in order ({n1.size - 1}/{d1.size - 1} and "
                          f"{n2.size - 1}/{d2.size - 1})")
    return float(max(np.max(np.abs(n1 - n2)), np.max(np.abs(d1 - d2))))


def step_lag_samples(inner: InnerDesign) -> float:
    """How many samples F(z)'s step response lags the first-order response it was designed for.

    With Y(z) = F(z)·z/(z − 1) the step response is, for k ≥ 1,

        y(k) = 1 − c·zp^(k−1),   c = (zp + z1)/(1 + z1),

    so its samples lie exactly on the first-order curve 1 − e^(−(t − d·T)/τ) delayed by
    d = 1 − ln c / ln zp samples. The plant's delay of one sample is shortened by what the
    kept zero at −z1 gives in the first sample; for z1 near 1, d is about one half.

    Parameters
    ----------
    inner : InnerDesign

    Returns
    -------
    float
        d, in samples (between 0 and 1 for 0 < zp < 1 and 0 ≤ z1 < 1).
    """
    zp, z1 = inner.zp, inner.plant.z1
    return 1.0 - math.log((zp + z1) / (1.0 + z1)) / math.log(zp)


def _char_poly(outer_k: float, zp: float, z1: float, K: float) -> np.ndarray:
    """(z − 1)(z − zp) + K k (z + z1) as coefficients, highest power first."""
    return np.array([1.0, -(1.0 + zp) + K * outer_k, zp + K * outer_k * z1])


def _sorted_poles(roots: np.ndarray) -> tuple[complex, ...]:
    return tuple(complex(r) for r in sorted(roots, key=lambda r: (-abs(r), -r.real, -r.imag)))


def closed_loop_poles(outer: OuterLoop, K: float) -> tuple[complex, ...]:
    """Closed-loop poles of the position loop for gain K.

    Parameters
    ----------
    outer : OuterLoop
        The outer loop (its k, zp, z1).
    K : float
        The position gain K typed into the rig, 1/s (the rig applies 2K).

    Returns
    -------
    tuple of complex
        Roots of (z − 1)(z − zp) + K k (z + z1), largest magnitude first.
    """
    K = finite("K", K)
    inner = outer.inner
    return _sorted_poles(np.roots(_char_poly(outer.k_outer, inner.zp, inner.plant.z1, K)))


def gain_at(outer: OuterLoop, z: complex) -> float:
    """Gain K that places a closed-loop pole at (or, off the locus, nearest to) z, like rlocfind.

    Parameters
    ----------
    outer : OuterLoop
        The outer loop.
    z : complex
        Chosen point in the z-plane.

    Returns
    -------
    float
        |1/G(z)| with G the forward path per unit K; on the locus this is the
        gain whose closed loop has a pole at z.

    Raises
    ------
    LabkitError
        z at the forward path's zero (no finite gain puts a pole there).
    """
    zc = complex(z)
    if not (math.isfinite(zc.real) and math.isfinite(zc.imag)):
        raise LabkitError(f"z={z!r}: expected a finite point of the z-plane")
    inner = outer.inner
    num = outer.k_outer * (zc + inner.plant.z1)
    den = (zc - 1.0) * (zc - inner.zp)
    if num == 0:
        raise LabkitError(f"z={z!r} is the open-loop zero; no finite gain K places a pole there")
    return float(abs(den / num))


def outer_loop(inner: InnerDesign, gear_ratio: float) -> OuterLoop:
    """Close the position loop and find the breakaway gain in closed form.

    Parameters
    ----------
    inner : InnerDesign
        Ragazzini inner-loop design.
    gear_ratio : float
        Motor turns per output turn (> 0).

    Returns
    -------
    OuterLoop
        Forward path, breakaway point and gain, closed-loop poles and time constant.

    Raises
    ------
    LabkitError
        A gear ratio that is not positive; a zero −z1 that leaves no breakaway
        point between zp and 1; a forward-path gain or K_break outside the
        floating-point range.
    """
    gear = finite("gear_ratio", gear_ratio)
    if gear <= 0.0:
        raise LabkitError(f"gear_ratio={gear_ratio!r}: must be positive")
    T, zp, z1, b0 = inner.plant.T_s, inner.zp, inner.plant.z1, inner.b0
    k = RIG_GAIN_FACTOR * b0 * T / gear
    if not (math.isfinite(k) and k > 0.0):
        raise LabkitError(
            f"outer loop: k = 2·b0·T/gear = {k!r} for T={T:g} s, gear_ratio={gear:g} is outside the "
            "floating-point range (expected a positive finite gain)"
        )
    # dK/dz = 0 has the root z = -z1 + sqrt((1 + z1)(zp + z1)) = 1 - d/(1 + s) between zp and 1
    d = -math.expm1(-T / inner.tau_s)  # 1 - zp
    s_squared = 1.0 - d / (1.0 + z1)  # (zp + z1)/(1 + z1)
    if not s_squared > 0.0:
        raise LabkitError(
            f"no breakaway point between zp={zp:g} and 1 for the zero at {-z1:g} (the zero -z1 must lie left of zp)"
        )
    s = math.sqrt(s_squared)
    z_break = 1.0 - d / (1.0 + s)
    K_break = d * d / (k * (1.0 + z1) * (1.0 + s) ** 2)
    if not (zp < z_break < 1.0):
        raise LabkitError(f"no breakaway point between zp={zp!r} and 1 in floating point (got {z_break!r})")
    if not (math.isfinite(K_break) and K_break > 0.0):
        raise LabkitError(f"outer loop: the breakaway gain K = {K_break!r} is outside the floating-point range")
    return OuterLoop(
        inner=inner,
        gear_ratio=gear,
        k_outer=k,
        z_break=z_break,
        K_break=K_break,
        closed_loop_poles=(complex(z_break), complex(z_break)),
        closed_loop_tau_s=-T / math.log1p(-d / (1.0 + s)),
    )


def _typed_far(value: float, kind: str) -> float | None:
    """``value`` as typed into the rig (:func:`labkit.units.typed`), or None if that keeps it within the tolerance."""
    as_typed = typed(value, kind)
    return None if abs(as_typed - value) <= _TYPED_TOLERANCE * abs(value) else as_typed


def _warn_implausible(design: Design) -> None:
    """Warn (LabkitWarning) about a design that computes but makes no sense on the rig."""
    p, i, o = design.plant, design.inner, design.outer
    T, B, tau = p.T_s, p.B_s, i.tau_s
    hints = []
    if T >= tau:
        hints.append(f"the sample time T = {T:g} s is not shorter than the desired time constant tau = {tau:g} s")
    if T >= B:
        hints.append(f"the sample time T = {T:g} s is not shorter than the plant's time constant B = {B:g} s")
    if tau > _TAU_OVER_B_LIMIT * B:
        hints.append(f"tau = {tau:g} s is {tau / B:.3g} times the plant's time constant B = {B:g} s")
    one_count_volts = abs(i.c0) * RAD_PER_COUNT / T
    if one_count_volts > VOLT_LIMIT:
        hints.append(
            f"c0 = {i.c0:.4g} V per rad/s turns one count of speed change per sample into {one_count_volts:.3g} V, "
            f"beyond the rig's {VOLT_LIMIT:g} V clip"
        )
    for name, value in (("a2", i.a2), ("c0", i.c0), ("c1", i.c1), ("K", o.K_break)):
        as_typed, d = _typed_far(value, name), TYPED_DECIMALS[name]
        if as_typed is not None:
            hints.append(f"{name} = {value:.4g} typed with {d} decimals is {as_typed:.{d}f}"
                         + (f" (2K = {RIG_GAIN_FACTOR * as_typed:.{d}f})" if name == "K" else ""))
    if hints:
        warnings.warn(
            f"implausible design (A={p.A_counts_per_s_per_V:g}, B={B:g} s, T={T:g} s, tau={tau:g} s, "
            f"gear_ratio={o.gear_ratio:g}): " + "; ".join(hints)
            + " (a unit slip? times are in s, A in counts/s per V)",
            LabkitWarning,
            stacklevel=3,
        )


def design_chain(
    *,
    A: float,
    B: float,
    T: float,
    tau: float,
    gear_ratio: float,
    fit: StepFit | None = None,
) -> Design:
    """Run the whole chain: plant, Ragazzini inner loop, outer loop at the breakaway gain.

    All arguments are keywords: T and tau are both times in s and easy to swap.

    Parameters
    ----------
    A, B, T : float
        The plant and the sample time, as for :func:`labkit.plant.velocity_plant`.
    tau : float
        The ``tau_s`` of :func:`ragazzini`.
    gear_ratio : float
        As for :func:`outer_loop`.
    fit : StepFit, optional
        The fit A and B came from, kept in the result for reporting; the chain does not read it.

    Returns
    -------
    Design
        The three stages' results (``plant``, ``inner``, ``outer``) and ``fit``.

    Raises
    ------
    LabkitError
        Any input that is not a positive finite number, or a design that cannot
        be computed in floating point; never another exception.

    Warns
    -----
    LabkitWarning
        A design that computes but is implausible on the rig (see the module
        docstring), most often because a time was typed in ms.
    """
    plant = velocity_plant(A, B, T)
    inner = ragazzini(plant, tau)
    outer = outer_loop(inner, gear_ratio)
    design = Design(fit=fit, plant=plant, inner=inner, outer=outer)
    _warn_implausible(design)
    return design
