"""The root locus of the position loop, in closed form.

Per unit K the position loop's forward path is G(z) = k (z + z1)/((z − 1)(z − zp))
(:func:`labkit.design.outer_loop`), so the closed-loop poles are the roots of

    (z − 1)(z − zp) + K k (z + z1) = 0,   K ≥ 0.

Two open-loop poles (1 and zp) and one zero (−z1), all real, with −z1 < zp < 1: the
whole locus is known exactly, with no sweep over K.

The real axis
    A real point is on the locus when an odd number of open-loop poles and zeros lie to
    its right: the segment [zp, 1], and everything left of the zero, (−∞, −z1].

The circle
    For z off the real axis, K = −(z − 1)(z − zp)/(k (z + z1)) is real only where
    |z + z1|² = (1 + z1)(zp + z1): the complex branches run on the circle about the zero
    with radius R = √((1 + z1)(zp + z1)). It meets the real axis at the breakaway point
    zb = −z1 + R (between zp and 1, where the design puts its double pole) and at the
    re-entry point −z1 − R, left of the zero. From there one pole runs right into the
    zero and the other left, towards −∞.

Stability
    For z² + α1 z + α0 with α1 = K k − (1 + zp) and α0 = zp + K k z1, both roots lie
    inside the unit circle exactly when |α0| < 1, 1 + α1 + α0 > 0 and 1 − α1 + α0 > 0
    (Jury). The second holds for every K > 0; the others give

        K < (1 − zp)/(k z1)            (the complex pair reaches |z| = 1)
        K < 2 (1 + zp)/(k (1 − z1))    (a real pole reaches z = −1)

    and the loop is stable below the smaller of the two. That is the linear loop's limit: the
    rig's drive is clipped at ±126 PWM units and its gears have play, which the root locus
    does not know.

A gain's closed loop
    :meth:`RootLocus.closed_loop` gives, for any K, the two poles, their damping ratio and
    time constants, and the overshoot of the closed loop's step response (the zero at −z1
    included), simulated sample by sample.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from labkit.design import OuterLoop
from labkit.errors import finite

__all__ = ["ClosedLoop", "RootLocus", "root_locus"]


@dataclass(frozen=True)
class ClosedLoop:
    """The position loop closed with one gain K: its poles and what its step response does.

    Attributes
    ----------
    K : float
        The gain typed into the rig, 1/s (the rig applies 2K; the 2 is in the locus's k).
    poles : tuple of complex
        The two closed-loop poles, the one with the larger real part (or the upper one) first.
    T_s : float
        The sample time, s.
    complex_pair : bool
        True when the poles are a complex pair (they do not lie on the real axis).
    damping : float or None
        The damping ratio ζ of the poles read as s = ln(z)/T: −Re s/|s| for a pair, and
        −(s1 + s2)/(2√(s1 s2)) for two real poles between 0 and 1 (1 for a double pole, above
        1 for two apart); None for a pole on or left of 0.
    time_constants_s : tuple of float
        −T/ln|z| of each pole, s (a pair's are equal); inf for a pole on the unit circle.
    overshoot_pct : float or None
        The largest excursion of the closed loop's step response K G/(1 + K G) beyond 1, % of
        the step (0 if none); None when the loop is unstable.
    pair_overshoot_pct : float
        The overshoot of a continuous pair of damping ζ alone, 100·e^(−πζ/√(1 − ζ²)) (0 for
        real poles): what the poles say without the zero.
    """

    K: float
    poles: tuple[complex, complex]
    T_s: float
    complex_pair: bool
    damping: float | None
    time_constants_s: tuple[float, float]
    overshoot_pct: float | None
    pair_overshoot_pct: float

    @property
    def stable(self) -> bool:
        """Both poles strictly inside the unit circle."""
        return max(abs(p) for p in self.poles) < 1.0


@dataclass(frozen=True)
class RootLocus:
    """The position loop's root locus over K ≥ 0 (all points in the z-plane, dimensionless).

    Attributes
    ----------
    k : float
        Forward-path gain per unit K, s (K k is dimensionless).
    poles : tuple of float
        The open-loop poles, 1 and zp (where the locus starts, K = 0).
    zero : float
        The open-loop zero, −z1 (where one branch ends, K → ∞).
    radius : float
        Radius of the circle about the zero that the complex branches run on.
    z_break, K_break : float
        The breakaway point −z1 + radius, and the gain K (1/s) that puts both poles there.
    z_reentry, K_reentry : float
        The re-entry point −z1 − radius, and the gain K (1/s) at which the pair meets
        the real axis there.
    K_pair_limit : float
        The gain at which the complex pair reaches the unit circle, (1 − zp)/(k z1), 1/s.
    K_real_limit : float
        The gain at which a real pole reaches z = −1, 2(1 + zp)/(k(1 − z1)), 1/s.
    K_limit : float
        The largest stable gain K of the linear loop, the smaller of the two, 1/s: above it a
        pole is outside the unit circle.
    z_limit : complex
        Where the locus leaves the unit circle at ``K_limit`` (the pole with the
        non-negative imaginary part; −1 when a real pole leaves first).
    T_s : float
        The sample time, s.
    closed_loop_tau_s : float
        The closed position loop's time constant at ``K_break``, s
        (:attr:`labkit.design.OuterLoop.closed_loop_tau_s`).
    """

    k: float
    poles: tuple[float, float]
    zero: float
    radius: float
    z_break: float
    K_break: float
    z_reentry: float
    K_reentry: float
    K_pair_limit: float
    K_real_limit: float
    K_limit: float
    z_limit: complex
    T_s: float
    closed_loop_tau_s: float

    @property
    def real_axis(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """The locus's parts on the real axis, (left, right) each: [zp, 1] and (−∞, −z1]."""
        return (min(self.poles), max(self.poles)), (-math.inf, self.zero)

    def circle(self, n: int = 721) -> np.ndarray:
        """Points of the circle the complex branches run on, counter-clockwise from the breakaway point.

        Parameters
        ----------
        n : int
            Number of points (the first and last are both the breakaway point).

        Returns
        -------
        numpy.ndarray of complex
        """
        theta = np.linspace(0.0, 2.0 * np.pi, int(n))
        return self.zero + self.radius * np.exp(1j * theta)

    def closed_loop_poles(self, K: float) -> tuple[complex, complex]:
        """The two closed-loop poles at gain K (1/s), the one with the larger real part first.

        Parameters
        ----------
        K : float
            The position gain the student types (K ≥ 0).

        Returns
        -------
        tuple of complex
        """
        K = finite("K", K)
        zp = self.poles[1]
        roots = np.roots([1.0, K * self.k - (1.0 + zp), zp + K * self.k * (-self.zero)])
        a, b = sorted((complex(r) for r in roots), key=lambda r: (-r.real, -r.imag))
        return a, b

    def closed_loop(self, K: float) -> ClosedLoop:
        """The closed loop at gain K (1/s): its poles, damping, time constants and step overshoot.

        Parameters
        ----------
        K : float
            The gain typed into the rig (K ≥ 0).

        Returns
        -------
        ClosedLoop
        """
        from scipy.signal import lfilter

        K = finite("K", K)
        T, zp, z1 = self.T_s, self.poles[1], -self.zero
        alpha1, alpha0 = K * self.k - (1.0 + zp), zp + K * self.k * z1
        disc = alpha1 * alpha1 - 4.0 * alpha0
        # a double pole (the breakaway gain) is real: rounding may leave disc a hair below 0
        pair = disc < -1e-12 * max(1.0, alpha1 * alpha1)
        root = 1j * math.sqrt(-disc) if pair else math.sqrt(max(disc, 0.0))
        p1, p2 = complex((-alpha1 + root) / 2.0), complex((-alpha1 - root) / 2.0)
        taus = tuple(-T / math.log(abs(p)) if 0.0 < abs(p) < 1.0 else (math.inf if abs(p) >= 1.0 else 0.0)
                     for p in (p1, p2))
        damping = None
        if pair and abs(p1) > 0.0:
            s = complex(math.log(abs(p1)), abs(math.atan2(p1.imag, p1.real))) / T
            damping = -s.real / abs(s)
        elif not pair and min(p1.real, p2.real) > 0.0 and max(p1.real, p2.real) < 1.0:
            s1, s2 = math.log(p1.real) / T, math.log(p2.real) / T
            damping = -(s1 + s2) / (2.0 * math.sqrt(s1 * s2))
        pair_os = 100.0 * math.exp(-math.pi * damping / math.sqrt(1.0 - damping**2)) if pair and damping else 0.0
        overshoot = None
        if max(abs(p1), abs(p2)) < 1.0:
            n = int(min(200_000, max(50, math.ceil(30.0 * max(taus) / T))))
            Kk = K * self.k
            y = lfilter([0.0, Kk, Kk * z1], [1.0, Kk - (1.0 + zp), zp + Kk * z1], np.ones(n))
            overshoot = max(0.0, 100.0 * (float(np.max(y)) - 1.0))
        return ClosedLoop(K=K, poles=(p1, p2), T_s=T, complex_pair=pair, damping=damping, time_constants_s=taus,
                          overshoot_pct=overshoot, pair_overshoot_pct=pair_os)


def root_locus(outer: OuterLoop) -> RootLocus:
    """The root locus of a position loop (see the module docstring for the closed forms).

    Parameters
    ----------
    outer : labkit.design.OuterLoop

    Returns
    -------
    RootLocus
    """
    k, zp, z1 = outer.k_outer, outer.inner.zp, outer.inner.plant.z1
    r = math.sqrt((1.0 + z1) * (zp + z1))
    z_reentry = -z1 - r
    # K at z = -z1 - r: -(z - 1)(z - zp)/(k (z + z1)) = (1 + z1 + r)(zp + z1 + r)/(k r), every factor positive
    K_reentry = (1.0 + z1 + r) * (zp + z1 + r) / (k * r)
    K_pair = -math.expm1(-outer.inner.plant.T_s / outer.inner.tau_s) / (k * z1) if z1 > 0.0 else math.inf
    K_minus_one = 2.0 * (1.0 + zp) / (k * (1.0 - z1))
    if K_pair <= K_minus_one:
        # the complex pair on |z| = 1: real part -a1/2 with a1 = K k - (1 + zp)
        x = ((1.0 + zp) - K_pair * k) / 2.0
        z_limit = complex(x, math.sqrt(max(1.0 - x * x, 0.0)))
        K_limit = K_pair
    else:
        z_limit, K_limit = complex(-1.0, 0.0), K_minus_one
    return RootLocus(k=k, poles=(1.0, zp), zero=-z1, radius=r, z_break=outer.z_break, K_break=outer.K_break,
                     z_reentry=z_reentry, K_reentry=K_reentry, K_pair_limit=K_pair, K_real_limit=K_minus_one,
                     K_limit=K_limit, z_limit=z_limit, T_s=outer.inner.plant.T_s,
                     closed_loop_tau_s=outer.closed_loop_tau_s)
