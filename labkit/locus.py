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
    with radius r = √((1 + z1)(zp + z1)). It meets the real axis at the breakaway point
    zb = −z1 + r (between zp and 1, where the design puts its double pole) and at the
    re-entry point −z1 − r, left of the zero. From there one pole runs right into the
    zero and the other left, towards −∞.

Stability
    For z² + a1 z + a0 with a1 = K k − (1 + zp) and a0 = zp + K k z1, both roots lie
    inside the unit circle exactly when |a0| < 1, 1 + a1 + a0 > 0 and 1 − a1 + a0 > 0
    (Jury). The second holds for every K > 0; the others give

        K < (1 − zp)/(k z1)            (the complex pair reaches |z| = 1)
        K < 2 (1 + zp)/(k (1 − z1))    (a real pole reaches z = −1)

    and the loop is stable below the smaller of the two.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from labkit.design import OuterLoop
from labkit.errors import finite

__all__ = ["RootLocus", "root_locus"]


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
    K_limit : float
        The largest stable gain K, 1/s: above it a pole is outside the unit circle.
    z_limit : complex
        Where the locus leaves the unit circle at ``K_limit`` (the pole with the
        non-negative imaginary part; −1 when a real pole leaves first).
    """

    k: float
    poles: tuple[float, float]
    zero: float
    radius: float
    z_break: float
    K_break: float
    z_reentry: float
    K_reentry: float
    K_limit: float
    z_limit: complex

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
                     z_reentry=z_reentry, K_reentry=K_reentry, K_limit=K_limit, z_limit=z_limit)
