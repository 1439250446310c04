"""Benchmark of the virtual rig's batched simulator (issue 3, item 5).

Times 1,000 closed-loop runs of the course's 16 s profile at a 1 ms physics step
(one batched call, parameters varied around data/rig_params.toml), one run alone
through the same simulator, and that one run written as a discrete-time
``control.nlsys`` simulated by python-control's ``input_output_response``. Prints::

    batch_1000_s=<seconds for the 1,000 runs>
    ratio_vs_python_control=<python-control one run / our one run alone: the true single-run speed-up>
    ratio_per_run_in_batch=<python-control one run / (batch seconds / 1,000): the per-run share of the batch>
    single_run_s=<one run alone through the simulator>
    python_control_run_s=<one run through python-control>
    max_abs_diff_counts=<python-control's output against ours, same run>

Each timing, python-control's included, is the best of ``--repeat`` calls (the
machine is shared); the simulator's compiled kernel is loaded (or compiled) before
timing starts. The two implementations must agree exactly: the script exits with
status 1 and a message if ``max_abs_diff_counts`` is not 0.

Run: ``.venv/bin/python benchmarks/bench_rig.py [--runs 1000]``. Not a test.
"""

from __future__ import annotations

import argparse
import math
import sys
import time
from dataclasses import replace

import numpy as np

from labkit import rig
from labkit.rig.kernel import integration_coefficients
from labkit.rig.simulate import RUN_T_S
from labkit.units import COUNTS_PER_REV, PWM_PER_VOLT, RAD_PER_COUNT, VOLT_LIMIT


def _sweep(params: rig.RigParams, n: int, seed: int = 0) -> list[rig.RigParams]:
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(n):
        f = rng.uniform(0.8, 1.2, 4)
        out.append(
            replace(
                params,
                backlash_motor_rad=params.backlash_motor_rad * f[0],
                motor_coulomb_N_m=params.motor_coulomb_N_m * f[1],
                arm_coulomb_N_m=params.arm_coulomb_N_m * f[2],
                shaft_stiffness_N_m_per_rad=params.shaft_stiffness_N_m_per_rad * f[3],
            )
        )
    return out


def python_control_run(params: rig.RigParams, arm_mm: float, setpoint: np.ndarray, controller, dt: float = 0.001):
    """The same model as a discrete-time control.nlsys, simulated by input_output_response.

    Same integration step, law, quantisation, saturation and encoder slip as
    :func:`labkit.rig.simulate_runs_batch` (full switches, zero computation delay).
    The law is :func:`labkit.law.law_sample`'s arithmetic written out per sample.
    """
    import control

    T = RUN_T_S
    nsub = round(T / dt)
    # The model's per-step integration coefficients, as the kernel gets them.
    co = {k: float(v[0]) for k, v in integration_coefficients([params], [arm_mm], [rig.FULL], dt).items()}
    typed = rig.round_controller(controller)  # as typed into the rig (coefficient rounding on)
    a1, a2, c0, c1, two_K = typed.a1, typed.a2, typed.c0, typed.c1, typed.two_K
    slip, phase = params.encoder_slip_counts, params.encoder_slip_phase_counts
    slip0 = slip * math.floor(-phase / COUNTS_PER_REV)
    tha0 = -co["x0"]

    def read(thm, tha):
        raw = thm * co["s_m"]
        raw = raw - slip * math.floor((raw - phase) / COUNTS_PER_REV) + slip0
        mc = math.floor(raw + 0.5)
        oc = math.floor((tha - tha0) * co["s_o"] + 0.5)
        return mc, oc

    # state: thm, wm, tha, wa, m1, m2, e1, mc_prev, V, k, pwm
    def update(t, x, u, p):
        thm, wm, tha, wa, m1, m2, e1, mcp, V, k, pwm = x
        if round(k) % nsub == 0:
            mc, oc = read(thm, tha)
            speed = (mc - mcp) / T
            e = (u[0] - oc) * (two_K * RAD_PER_COUNT) - speed * RAD_PER_COUNT
            m = a1 * m1 + a2 * m2 + c0 * e + c1 * e1
            m = min(max(m, -VOLT_LIMIT), VOLT_LIMIT)
            raw = m * PWM_PER_VOLT
            pwm = math.copysign(math.floor(abs(raw) + 0.5), raw)
            m2, m1, e1, mcp, V = m1, m, e, mc, pwm / PWM_PER_VOLT
        h = dt
        x_ = thm - tha
        dz = x_ - min(max(x_, -co["beta"]), co["beta"])
        am = co["pv"] * V - co["dm"] * wm
        aa = -co["da"] * wa
        up = (wm - wa + h * (am - aa) - co["hmuk"] * dz) / (co["denc"] if dz != 0.0 else 1.0)
        ts = co["k"] * (dz + h * up) + co["c"] * up
        ts = ts if ts * dz > 0.0 else 0.0
        wm = wm + h * (am - ts * co["im"])
        wa = wa + h * (aa + ts * co["ia"])
        wm = math.copysign(max(abs(wm) - co["fm"], 0.0), wm)
        wa = math.copysign(max(abs(wa) - co["fa"], 0.0), wa)
        thm, tha = thm + h * wm, tha + h * wa
        return [thm, wm, tha, wa, m1, m2, e1, mcp, V, k + 1, pwm]

    def output(t, x, u, p):
        _, oc = read(x[0], x[2])
        return [oc, x[10]]

    sys = control.nlsys(update, output, inputs=1, outputs=2, states=11, dt=dt, name="virtual_rig")
    n = setpoint.size * nsub
    t = np.arange(n) * dt
    u = np.repeat(np.asarray(setpoint, float), nsub)
    x0 = [0.0, 0.0, tha0, 0.0, 0, 0, 0, 0, 0, 0, 0]
    resp = control.input_output_response(sys, t, u, x0)
    return resp.outputs[0][::nsub], resp.outputs[1][::nsub]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=1000)
    ap.add_argument("--repeat", type=int, default=3, help="timing repeats (the best is printed)")
    args = ap.parse_args()
    params = rig.load_params()
    sp = rig.course_profile()
    ctl = rig.report_controller()
    members = _sweep(params, args.runs)
    rig.simulate_runs_batch(members[:8], 445, sp[:50], ctl)  # warm-up: load the compiled kernel
    one_sw = replace(rig.FULL, delay=False)  # python_control_run has no computation delay
    batch_s = _best(lambda: rig.simulate_runs_batch(members, 445, sp, ctl, dt_s=0.001), args.repeat)
    b = rig.simulate_runs_batch(members, 445, sp, ctl, dt_s=0.001)
    single_s = _best(lambda: rig.simulate_runs_batch(params, 445, sp, ctl, dt_s=0.001, switches=one_sw), args.repeat)
    one = rig.simulate_runs_batch(params, 445, sp, ctl, dt_s=0.001, switches=one_sw)
    pc_s = _best(lambda: python_control_run(params, 445, sp, ctl), args.repeat)
    out_pc, pwm_pc = python_control_run(params, 445, sp, ctl)
    diff = float(np.max(np.abs(out_pc - one.output_counts[:, 0])))
    # the nlsys's PWM output is its state before the sample's update: the previous sample's drive
    pwm_diff = float(np.max(np.abs(pwm_pc[1:] - one.pwm[:-1, 0])))
    if b.output_counts.shape != (sp.size, args.runs):
        sys.exit(f"bench_rig: the batch gave shape {b.output_counts.shape}, expected {(sp.size, args.runs)}")
    per_run = batch_s / args.runs
    print(f"batch_{args.runs}_s={batch_s:.3f}")
    print(f"ratio_vs_python_control={pc_s / single_s:.0f}")
    print(f"ratio_per_run_in_batch={pc_s / per_run:.0f}")
    print(f"single_run_s={single_s:.5f}")
    print(f"python_control_run_s={pc_s:.3f}")
    print(f"max_abs_diff_counts={diff:g}")
    if diff != 0 or pwm_diff != 0:
        sys.exit(
            f"bench_rig: python-control and labkit.rig disagree (output by {diff:g} counts, PWM by"
            f" {pwm_diff:g} units); the two implementations of the model must agree exactly"
        )


def _best(fn, repeat: int) -> float:
    """Best wall time of ``repeat`` calls of ``fn``, s."""
    best = math.inf
    for _ in range(max(1, repeat)):
        t0 = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - t0)
    return best


if __name__ == "__main__":
    main()
