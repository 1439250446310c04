"""The motor plant: continuous Gp(s), its ZOH discretisation Gp(z) and the velocity plant Gv(z).

Gp(s) = Kv / (s(1 + Bs)) maps the drive voltage to the motor-shaft angle in
rad, with Kv = A·2π/8192 rad/s per volt (A in counts/s per volt from the step
fit). Its zero-order-hold equivalent at sample time T is worked out by hand
(with x = T/B):

    Gp(z) = Kv·B·(p z + q) / ((z − 1)(z − a)),   a = e^(−x),
    p = x − 1 + e^(−x),   q = 1 − e^(−x) − x·e^(−x),

so the zero sits at z = −z1 with z1 = q/p, which depends on x only, not on A.
The velocity plant, from volts to motor speed in rad/s as the rig measures it
(the position change over one sample divided by T), is

    Gv(z) = Gp(z)·(z − 1)/(T z) = g (z + z1) / (z (z − a)),   g = Kv·p/x.

Both p and q lose all their digits to cancellation when x is small (a short
sample against a slow motor), so for x < 0.5 they come from their power series,
p = Σ (−x)^k/k! and q = Σ (−1)^k (k − 1) x^k/k! over k ≥ 2, divided by x²/2
before use; for larger x the exponentials are used as they stand (with expm1).
Nothing here goes through a numerical c2d or a polynomial division.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from labkit.errors import LabkitError, positive
from labkit.fit import first_order_logged_speed
from labkit.units import RAD_PER_COUNT

__all__ = ["VelocityPlant", "VelocityStep", "ZohCheck", "ZohConsistency", "motor_plant", "zoh_terms",
           "velocity_plant", "velocity_step", "zoh_check", "zoh_consistency"]

#: Below this x = T/B the ZOH terms come from their series (see the module docstring).
_SERIES_BELOW = 0.5
#: Terms of the series: the next one is below 0.5^25/27! ≈ 3e-36 of the first.
_SERIES_TERMS = 25


def motor_plant(A: float, B: float) -> control.TransferFunction:
    """Continuous plant Gp(s) = A·2π/8192 / (s(1 + Bs)), rad at the motor shaft per volt.

    Parameters
    ----------
    A : float
        Speed gain, counts/s per volt (> 0).
    B : float
        Time constant, s (> 0).

    Returns
    -------
    control.TransferFunction
        Gp(s).
    """
    A = positive("A", A)
    B = positive("B", B)
    return control.tf([A * RAD_PER_COUNT], [B, 1.0, 0.0])


def _zoh_zero_and_gain(x: float) -> tuple[float, float]:
    """The ZOH zero z1 and the relative gain g/Kv of Kv/(s(1 + Bs)) for x = T/B.

    Parameters
    ----------
    x : float
        Sample time over time constant, T/B (> 0; ``inf`` is the limit of a very slow sample).

    Returns
    -------
    z1 : float
        The zero of Gp(z) and Gv(z) is at z = −z1; 0 < z1 < 1, z1 → 1 as x → 0.
    gain : float
        g/Kv = p/x, dimensionless; → x/2 as x → 0 and → 1 as x → ∞.
    """
    if x < _SERIES_BELOW:
        # P = 2p/x², Q = 2q/x²: sums over j = k − 2 of 2(−x)^j/(j + 2)! and of (j + 1) times that
        P = Q = 0.0
        term = 1.0  # 2(−x)^j/(j + 2)!
        for j in range(_SERIES_TERMS):
            P += term
            Q += (j + 1) * term
            term *= -x / (j + 3)
        return Q / P, 0.5 * x * P
    e = math.exp(-x)
    xe = x * e if e > 0.0 else 0.0  # x·e^(−x) → 0 (and x = inf must not give inf·0)
    q = -math.expm1(-x) - xe
    p_over_x = 1.0 + math.expm1(-x) / x
    return q / (x * p_over_x), p_over_x


def zoh_terms(T_over_B: float) -> tuple[float, float]:
    """The ZOH zero z1 and the relative gain g/Kv of the plant for x = T/B: what depends on x alone.

    Gv(z) = g (z + z1)/(z (z − a)) with g = Kv·(g/Kv); :func:`velocity_plant` and the
    inverse of the design chain (:mod:`labkit.ran_design`) both use this one function.

    Parameters
    ----------
    T_over_B : float
        Sample time over time constant (> 0).

    Returns
    -------
    (z1, gain) : tuple of float
        The zero sits at z = −z1 (0 < z1 < 1); gain = g/Kv = p/x, dimensionless.
    """
    return _zoh_zero_and_gain(positive("T/B", T_over_B))


@dataclass(frozen=True)
class VelocityPlant:
    """The discretised motor plant and its velocity form.

    Attributes
    ----------
    A_counts_per_s_per_V : float
        Speed gain from the fit, counts/s per volt.
    B_s : float
        Time constant, s.
    T_s : float
        Sample time, s.
    Kv_rad_per_s_per_V : float
        A·2π/8192, rad/s per volt.
    gv : float
        Gain g of Gv(z) = g(z + z1)/(z(z − a)), rad/s per volt.
    z1 : float
        The ZOH zero sits at z = −z1 (dimensionless).
    a : float
        The plant's non-integrator pole, a = e^(−T/B) (dimensionless).
    Gp_s : control.TransferFunction
        Gp(s), rad per volt.
    Gp_z : control.TransferFunction
        ZOH Gp(z) = g·T (z + z1)/((z − 1)(z − a)), rad per volt, from the closed form.
    Gv_z : control.TransferFunction
        Gv(z) = g (z + z1)/(z (z − a)), rad/s per volt.
    """

    A_counts_per_s_per_V: float
    B_s: float
    T_s: float
    Kv_rad_per_s_per_V: float
    gv: float
    z1: float
    a: float
    Gp_s: control.TransferFunction
    Gp_z: control.TransferFunction
    Gv_z: control.TransferFunction

    @property
    def gp_z_gain(self) -> float:
        """Leading numerator coefficient of Gp(z) = g·T, rad per volt."""
        return self.gv * self.T_s


def velocity_plant(A: float, B: float, T: float) -> VelocityPlant:
    """Discretise Gp(s) with a zero-order hold at T and form Gv(z) = g(z + z1)/(z(z − a)).

    Parameters
    ----------
    A : float
        Speed gain, counts/s per volt.
    B : float
        Time constant, s.
    T : float
        Sample time, s.

    Returns
    -------
    VelocityPlant
        Gp(s), Gp(z), Gv(z) and the numbers g, z1, a.

    Raises
    ------
    LabkitError
        A, B or T not positive and finite; T/B so small that the pole e^(−T/B)
        is 1 or the zero −z1 is −1 in floating point; a gain that overflows.
    """
    A = positive("A", A)
    B = positive("B", B)
    T = positive("sample time T", T)
    x = T / B
    a = math.exp(-x)
    z1, gain = _zoh_zero_and_gain(x)
    if a == 1.0 or z1 == 1.0:
        raise LabkitError(
            f"plant B={B:g} s, T={T:g} s: T/B = {x:.3g} is so small that in floating point the pole e^(-T/B) "
            "is at 1 or the zero at -1; the sample time must be a fair fraction of the time constant"
        )
    kv = A * RAD_PER_COUNT
    gv = kv * gain
    gT = gv * T
    if not (math.isfinite(kv) and math.isfinite(gT)):
        raise LabkitError(f"plant A={A:g}, B={B:g}, T={T:g}: the gain overflows (expected a finite Gp(z))")
    return VelocityPlant(
        A_counts_per_s_per_V=A,
        B_s=B,
        T_s=T,
        Kv_rad_per_s_per_V=kv,
        gv=gv,
        z1=z1,
        a=a,
        Gp_s=motor_plant(A, B),
        Gp_z=control.tf([gT, gT * z1], [1.0, -(1.0 + a), a], T),
        Gv_z=control.tf([gv, gv * z1], [1.0, -a, 0.0], T),
    )


# --- chapters 0-2: the closed form checked, and the velocity plant's step


@dataclass(frozen=True)
class ZohCheck:
    """The closed-form Gp(z) of a plant against python-control's numerical ``c2d``.

    Attributes
    ----------
    c2d : control.TransferFunction
        ``control.c2d(Gp(s), T, "zoh")``.
    gain_gap : float
        Relative difference of the leading numerator coefficients (c2d's over the closed form's, minus 1).
    zero_gap : float
        Distance between c2d's zero and the closed form's −z1.
    pole_gap : float
        Largest distance between c2d's poles and the closed form's, 1 and a.
    """

    c2d: control.TransferFunction
    gain_gap: float
    zero_gap: float
    pole_gap: float

    @property
    def largest_gap(self) -> float:
        """The largest of the three gaps (dimensionless)."""
        return max(abs(self.gain_gap), self.zero_gap, self.pole_gap)


def zoh_check(plant: VelocityPlant) -> ZohCheck:
    """Discretise the plant's Gp(s) numerically and measure how far that is from the closed form.

    Parameters
    ----------
    plant : VelocityPlant

    Returns
    -------
    ZohCheck
        The gaps are rounding-sized when T/B is a fair fraction; ``c2d`` loses
        digits (and the gaps grow) as T/B goes to zero, the closed form does not.
    """
    c2d = control.c2d(plant.Gp_s, plant.T_s, "zoh")
    num = np.trim_zeros(np.asarray(c2d.num_array[0, 0], dtype=float), "f")
    den = np.trim_zeros(np.asarray(c2d.den_array[0, 0], dtype=float), "f")
    zeros = np.roots(num)
    poles = np.sort(np.roots(den).real)
    return ZohCheck(
        c2d=c2d,
        gain_gap=float((num[0] / den[0]) / plant.gp_z_gain - 1.0),
        zero_gap=float(np.max(np.abs(zeros + plant.z1))),
        pole_gap=float(np.max(np.abs(poles - np.array([plant.a, 1.0])))),
    )


@dataclass(frozen=True)
class VelocityStep:
    """The velocity plant's response to a held 1 V step, beside the continuous model.

    Attributes
    ----------
    t_s : numpy.ndarray
        Sample instants kT, s.
    gv_rad_per_s : numpy.ndarray
        Gv(z)'s step response at the samples, rad/s.
    mean_rad_per_s : numpy.ndarray
        The continuous model's mean speed over the sample that ends at each instant, rad/s
        (:func:`labkit.fit.first_order_logged_speed`: what the rig's count difference measures).
    t_fine_s : numpy.ndarray
        A fine time grid over the same span, s.
    continuous_rad_per_s : numpy.ndarray
        The continuous model's speed Kv·(1 − e^(−t/B)) on it, rad/s.
    """

    t_s: np.ndarray
    gv_rad_per_s: np.ndarray
    mean_rad_per_s: np.ndarray
    t_fine_s: np.ndarray
    continuous_rad_per_s: np.ndarray

    @property
    def largest_gap_rad_per_s(self) -> float:
        """The largest difference between Gv(z)'s samples and the mean speeds, rad/s."""
        return float(np.max(np.abs(self.gv_rad_per_s - self.mean_rad_per_s)))


def velocity_step(plant: VelocityPlant, seconds: float | None = None) -> VelocityStep:
    """Gv(z)'s response to a held 1 V step, and the continuous model's speed and mean speed.

    Parameters
    ----------
    plant : VelocityPlant
    seconds : float, optional
        Length, s (default five time constants B, at least ten samples).

    Returns
    -------
    VelocityStep
    """
    T, B = plant.T_s, plant.B_s
    span = positive("seconds", seconds) if seconds is not None else 5.0 * B
    n = max(10, int(round(span / T)))
    t = np.arange(n + 1) * T
    gv = np.asarray(control.forced_response(plant.Gv_z, T=t, U=np.ones(t.size)).outputs, dtype=float).reshape(-1)
    mean = first_order_logged_speed(t, plant.A_counts_per_s_per_V, B, T, volts=1.0) * RAD_PER_COUNT
    fine = np.linspace(0.0, t[-1], 400)
    return VelocityStep(t_s=t, gv_rad_per_s=gv, mean_rad_per_s=mean, t_fine_s=fine,
                        continuous_rad_per_s=plant.Kv_rad_per_s_per_V * -np.expm1(-fine / B))


# --- chapter 7: a printed velocity plant checked against the zero-order hold


@dataclass(frozen=True)
class ZohConsistency:
    """What a zero-order hold makes of a printed velocity plant's pole.

    A ZOH velocity plant g(z + z1)/(z(z − a)) has its pole and its zero from the same
    x = T/B: the pole fixes the zero. This compares a printed zero with that one.

    Attributes
    ----------
    a, z1, g : float
        The printed pole, zero (at −z1) and gain (rad/s per volt).
    T_s : float
        The sample time the plant was printed for, s.
    B_s : float
        The time constant the printed pole implies, −T/ln a, s.
    z1_zoh : float
        Where a ZOH plant with that pole has its zero (at −z1_zoh).
    Kv_rad_per_s_per_V : float
        The Kv = A·2π/8192 that the printed gain implies with that pole, rad/s per volt.
    A_counts_per_s_per_V : float
        The same as a speed gain A, counts/s per volt.
    """

    a: float
    z1: float
    g: float
    T_s: float
    B_s: float
    z1_zoh: float
    Kv_rad_per_s_per_V: float
    A_counts_per_s_per_V: float


def zoh_consistency(g: float, z1: float, a: float, T_s: float) -> ZohConsistency:
    """Check a printed velocity plant g(z + z1)/(z(z − a)) against the zero-order hold.

    Parameters
    ----------
    g : float
        Printed gain, rad/s per volt.
    z1 : float
        Printed zero (the zero sits at −z1).
    a : float
        Printed pole, 0 < a < 1.
    T_s : float
        Sample time, s.

    Returns
    -------
    ZohConsistency
        The B the pole implies, the zero a ZOH plant with that pole has, and the A the
        gain implies.

    Raises
    ------
    LabkitError
        A pole outside (0, 1), or a gain or sample time that is not positive.
    """
    if not (isinstance(a, (int, float)) and 0.0 < a < 1.0):
        raise LabkitError(f"pole a={a!r}: a ZOH plant of a first-order motor has its pole between 0 and 1")
    g = positive("g", g)
    T = positive("sample time T", T_s)
    x = -math.log(a)
    z1_zoh, gain = _zoh_zero_and_gain(x)
    kv = g / gain
    return ZohConsistency(a=float(a), z1=float(z1), g=g, T_s=T, B_s=T / x, z1_zoh=z1_zoh, Kv_rad_per_s_per_V=kv,
                    A_counts_per_s_per_V=kv / RAD_PER_COUNT)
