"""The virtual rig's compiled kernel: the physics, the encoders and the law in one numba loop.

The physics is scalar code compiled by numba (:func:`labkit.numba_cache.cached_njit`:
compiled once per machine and cached in a per-user folder). A batch is a loop over its
members inside the compiled code, so one run and a thousand runs go through the same
lines. The closed-loop kernel calls the rig software's law,
:func:`labkit.law.law_sample`, the same compiled function that replays logged runs.

The Python side of this module turns parameters and switches into the kernel's rows
of coefficients (:func:`integration_coefficients`, :func:`kernel_arrays`).
"""

from __future__ import annotations

import math

import numpy as np

from labkit.errors import LabkitError
from labkit.law import compiled
from labkit.numba_cache import cached_njit
from labkit.rig.params import RigParams, Switches, arm_inertia_kg_m2
from labkit.units import COUNTS_PER_REV, VOLTS_PER_PWM

#: The rig software's law for one sample, compiled (:func:`labkit.law.compiled`): the kernel's loop calls it.
law_sample = compiled().law_sample

#: Stiffness multiplier that stands for a rigid shaft (compliance switched off).
_RIGID_FACTOR = 1.0e4
#: The coefficient rows of the kernel, in order (the rows of :func:`kernel_arrays`' C).
_KERNEL_ROWS = ("pv", "dm", "fm", "im", "ia", "da", "fa", "k", "c", "beta", "hmuk", "denc", "s_m", "s_o")


def integration_coefficients(
    params: list[RigParams], arms: list[float], switches: list[Switches], h: float, play: str = "run"
) -> dict[str, np.ndarray]:
    """Per-member arrays of the integration coefficients of a batch.

    Parameters
    ----------
    params : list of RigParams
    arms : list of float
        Arm lengths, mm.
    switches : list of Switches
    h : float
        Physics step, s.
    play : {"run", "step"}
        Where in the play the motor starts: the parameters' ``run_`` or ``step_initial_play_fraction``.

    Returns
    -------
    dict of str to ndarray
        One array of shape (B,) per coefficient (rates in 1/s, torques per inertia, the
        encoders' counts per rad ``s_m``, ``s_o``, the delay in s and the start ``x0`` in the play, rad).
    """
    rows = []
    for p, arm, sw in zip(params, arms, switches):
        R, ke = p.armature_resistance_ohm, p.emf_constant_V_s_per_rad
        kt = ke
        N = p.gear_ratio
        Jm = p.motor_inertia_kg_m2
        Ja = arm_inertia_kg_m2(p, arm) / N**2  # seen at the motor shaft
        bm = p.motor_viscous_N_m_s_per_rad if sw.friction else 0.0
        ba = p.arm_viscous_N_m_s_per_rad / N**2 if sw.friction else 0.0
        tcm = p.motor_coulomb_N_m if sw.friction else 0.0
        tca = p.arm_coulomb_N_m / N if sw.friction else 0.0
        if Ja <= 0:
            # No arm inertia: give it a tiny one so the equations stay regular.
            Ja = 1e-6 * Jm
        k, c = p.shaft_stiffness_N_m_per_rad, p.shaft_damping_N_m_s_per_rad
        Jr = Jm * Ja / (Jm + Ja)
        if not sw.compliance:
            k = max(k, 1.0) * _RIGID_FACTOR
            c = 2.0 * math.sqrt(k * Jr)
        elif k <= 0:
            raise LabkitError("rig parameter shaft_stiffness_N_m_per_rad: must be > 0 with compliance on")
        beta = 0.5 * p.backlash_motor_rad if sw.backlash else 0.0
        rows.append(
            (
                kt / (R * Jm),  # pv: rad/s² per V
                (kt * ke / R + bm) / Jm,  # dm: 1/s
                tcm / Jm * h,  # fm: rad/s per step
                1.0 / Jm,
                1.0 / Ja,
                ba / Ja,
                tca / Ja * h,
                k,
                c,
                beta,
                COUNTS_PER_REV / (2 * math.pi),
                COUNTS_PER_REV / (2 * math.pi * N),
                p.computation_delay_s if sw.delay else 0.0,
                getattr(p, f"{play}_initial_play_fraction") * beta,
            )
        )
    a = np.array(rows, dtype=float).T
    names = ("pv", "dm", "fm", "im", "ia", "da", "fa", "k", "c", "beta", "s_m", "s_o", "delay", "x0")
    co = dict(zip(names, a))
    mu = co["im"] + co["ia"]
    co["hmuk"] = h * mu * co["k"]
    co["denc"] = 1.0 + h * mu * (co["c"] + h * co["k"])
    return co


def substep_weights(delay_s: np.ndarray, nsub: int, h: float) -> np.ndarray:
    """Share of each physics step that already sees the new drive, (nsub, B); (0, B) without delay.

    Parameters
    ----------
    delay_s : ndarray
        Computation delay of each member, s (B,).
    nsub : int
        Physics steps per control period.
    h : float
        Physics step, s.

    Returns
    -------
    ndarray
        Weights in [0, 1]; an empty (0, B) array tells the kernel that no member has a delay.
    """
    if not np.any(delay_s > 0):
        return np.zeros((0, delay_s.size))
    j = np.arange(nsub)[:, None]
    return np.ascontiguousarray(np.clip(((j + 1) * h - delay_s[None, :]) / h, 0.0, 1.0), dtype=float)


def kernel_arrays(co: dict[str, np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    """(state, coefficients) arrays of a batch for the compiled kernel.

    Parameters
    ----------
    co : dict
        :func:`integration_coefficients`.

    Returns
    -------
    (S, C) : tuple of ndarray
        S (4, B): motor angle, motor speed, arm angle and arm speed, all at the motor
        shaft (rad, rad/s), at rest with the motor at ``x0`` in the play; C: the rows
        named in ``_KERNEL_ROWS``.
    """
    C = np.ascontiguousarray(np.vstack([co[n] for n in _KERNEL_ROWS]), dtype=float)
    S = np.zeros((4, C.shape[1]))
    S[2] = -co["x0"]  # x = thm − tha starts at x0
    return S, C


# ----------------------------------------------------------------------------- compiled kernel


@cached_njit(inline="always")
def _substep(thm, wm, tha, wa, pvV, dm, fm, im, ia, da, fa, k, c, beta, hmuk, denc, h):
    """One physics step of one member (angles at the motor shaft, rad; speeds rad/s)."""
    x = thm - tha
    dz = x - min(max(x, -beta), beta)  # compression beyond the play (0 inside it)
    am = pvV - dm * wm
    aa = -da * wa
    # implicit relative velocity update with the spring-damper acting if in contact
    up = (wm - wa + h * (am - aa) - hmuk * dz) / (denc if dz != 0.0 else 1.0)
    ts = k * (dz + h * up) + c * up
    if not ts * dz > 0.0:  # the flanks only push
        ts = 0.0
    wm = wm + h * (am - ts * im)
    wa = wa + h * (aa + ts * ia)
    # Coulomb friction: a speed decrement that cannot reverse the motion
    wm = math.copysign(max(abs(wm) - fm, 0.0), wm)
    wa = math.copysign(max(abs(wa) - fa, 0.0), wa)
    return thm + h * wm, wm, tha + h * wa, wa


@cached_njit(inline="always")
def _period(b, S, C, pv_old, pv_new, W, nsub, h):
    """Integrate member ``b`` over one control period of ``nsub`` steps (S: state rows, C: coefficient rows)."""
    thm, wm, tha, wa = S[0, b], S[1, b], S[2, b], S[3, b]
    for j in range(nsub):
        pvV = pv_new if W.shape[0] == 0 else pv_old + (pv_new - pv_old) * W[j, b]
        thm, wm, tha, wa = _substep(
            thm, wm, tha, wa, pvV, C[1, b], C[2, b], C[3, b], C[4, b], C[5, b], C[6, b], C[7, b], C[8, b],
            C[9, b], C[10, b], C[11, b], h,
        )
    S[0, b], S[1, b], S[2, b], S[3, b] = thm, wm, tha, wa


@cached_njit
def advance_kernel(S, C, V_old, V_new, W, nsub, h):
    """One control period for every member of a batch, in place (the step tests' loop).

    Parameters
    ----------
    S, C : ndarray
        :func:`kernel_arrays`; S is updated in place.
    V_old, V_new : ndarray
        Armature volts of each member before and after this period's drive change (B,).
    W : ndarray
        :func:`substep_weights`.
    nsub : int
        Physics steps per period.
    h : float
        Physics step, s.
    """
    for b in range(S.shape[1]):
        _period(b, S, C, C[0, b] * V_old[b], C[0, b] * V_new[b], W, nsub, h)


@cached_njit
def runs_kernel(S, C, L, quant, sat, enc, sp, W, nsub, h, T_s, any_slip, mc_log, oc_log, pwm_log):
    """Closed-loop runs of a batch: per member, per sample read the encoders, apply the law, integrate.

    Parameters
    ----------
    S, C : ndarray
        :func:`kernel_arrays`; S is updated in place.
    L : ndarray
        (5, B) law coefficients a1, a2, c0, c1, two_K.
    quant, sat : ndarray of bool
        Quantisation and saturation of each member (B,).
    enc : ndarray
        (7, B) encoder model: rows off_m, off_o, base_m, base_o, slip, phase, slip0 (counts).
    sp : ndarray
        Set points, output counts (samples,).
    W : ndarray
        :func:`substep_weights`.
    nsub : int
        Physics steps per control period.
    h, T_s : float
        Physics step and control period, s.
    any_slip : bool
        Whether any member has encoder slip.
    mc_log, oc_log, pwm_log : ndarray
        (samples, B), filled with the motor and output counts and the PWM.
    """
    n = sp.size
    s_m_row, s_o_row = 12, 13
    for b in range(S.shape[1]):
        tha0 = S[2, b]
        m1 = m2 = e1 = 0.0
        V_old = 0.0
        mc_prev = 0.0
        pv = C[0, b]
        for kk in range(n):
            mraw = S[0, b] * C[s_m_row, b]
            if any_slip:
                mraw = mraw - enc[4, b] * math.floor((mraw - enc[5, b]) / COUNTS_PER_REV) + enc[6, b]
            oraw = (S[2, b] - tha0) * C[s_o_row, b]
            if quant[b]:
                mc = math.floor(mraw + enc[0, b]) - enc[2, b]
                oc = math.floor(oraw + enc[1, b]) - enc[3, b]
            else:
                mc, oc = mraw, oraw
            speed = (mc - mc_prev) / T_s
            mc_prev = mc
            pwm, m, e = law_sample(
                sp[kk] - oc, speed, m1, m2, e1, L[0, b], L[1, b], L[2, b], L[3, b], L[4, b], quant[b], sat[b]
            )
            m2, m1, e1 = m1, m, e
            V = pwm * VOLTS_PER_PWM
            mc_log[kk, b] = mc
            oc_log[kk, b] = oc
            pwm_log[kk, b] = pwm
            _period(b, S, C, pv * V_old, pv * V, W, nsub, h)
            V_old = V

