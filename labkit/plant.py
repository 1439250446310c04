"""The motor plant: continuous Gp(s), its ZOH discretisation Gp(z) and the velocity plant Gv(z).

Gp(s) = Kv / (s(1 + Bs)) maps the drive voltage to the motor-shaft angle in
rad, with Kv = A·2π/8192 rad/s per volt (A in counts/s per volt from the step
fit). Its zero-order-hold equivalent at sample time T has one pole at z = 1 (the
integrator), one at z = a = e^(−T/B) and one zero at z = −z1. The velocity
plant, from volts to motor speed in rad/s as the rig measures it (the position
change over one sample divided by T), is

    Gv(z) = Gp(z)·(z − 1)/(T z) = g (z + z1) / (z (z − a)).

The pole/zero pair at z = 1 is cancelled exactly by polynomial division (the
remainder is checked to be negligible), not left to a numerical tolerance.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import control
import numpy as np

from labkit.errors import LabkitError, positive
from labkit.units import COUNTS_PER_REV

__all__ = ["COUNTS_PER_REV", "VelocityPlant", "motor_plant", "velocity_plant"]


_REL_TOL = 1e-9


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
    kv = A * 2.0 * math.pi / COUNTS_PER_REV
    return control.tf([kv], [B, 1.0, 0.0])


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
        ZOH Gp(z) from control.c2d, rad per volt.
    Gv_z : control.TransferFunction
        Gv(z), rad/s per volt, with the z = 1 pole/zero pair cancelled.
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


def _coeffs(poly: np.ndarray) -> np.ndarray:
    """Drop leading coefficients that are zero relative to the largest one."""
    p = np.atleast_1d(np.asarray(poly, dtype=float))
    scale = float(np.max(np.abs(p))) if p.size else 0.0
    i = 0
    while i < p.size - 1 and abs(p[i]) <= 1e-14 * scale:
        i += 1
    return p[i:]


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
        A, B or T not positive and finite, or a discretisation without its
        integrator pole at z = 1.
    """
    A = positive("A", A)
    B = positive("B", B)
    T = positive("sample time T", T)
    gp_s = motor_plant(A, B)
    gp_z = control.c2d(gp_s, T, "zoh")
    num = _coeffs(gp_z.num[0][0])
    den = _coeffs(gp_z.den[0][0])
    num, den = num / den[0], den / den[0]
    if num.size != 2 or den.size != 3:
        raise LabkitError(
            f"plant A={A:g}, B={B:g}, T={T:g}: ZOH gave numerator order {num.size - 1} and "
            f"denominator order {den.size - 1}, expected 1 and 2"
        )
    # Divide the denominator by (z - 1): den = (z - 1)(z - a) + remainder.
    quotient, remainder = np.polydiv(den, np.array([1.0, -1.0]))
    if abs(float(remainder[-1])) > _REL_TOL * float(np.max(np.abs(den))):
        raise LabkitError(
            f"plant A={A:g}, B={B:g}, T={T:g}: the discretised plant has no pole at z = 1 "
            f"(remainder {float(remainder[-1]):.3g}); cannot form the velocity plant"
        )
    a = -float(quotient[1]) / float(quotient[0])
    g_times_T = float(num[0])
    z1 = float(num[1]) / g_times_T
    gv = g_times_T / T
    gv_z = control.tf([gv, gv * z1], [1.0, -a, 0.0], T)
    return VelocityPlant(
        A_counts_per_s_per_V=A,
        B_s=B,
        T_s=T,
        Kv_rad_per_s_per_V=A * 2.0 * math.pi / COUNTS_PER_REV,
        gv=gv,
        z1=z1,
        a=a,
        Gp_s=gp_s,
        Gp_z=gp_z,
        Gv_z=gv_z,
    )
