"""The facts chapters 6 and 7 state, computed in the domain modules: gap shares, the sweep, overshoot, rival designs."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from labkit import Lab, rig
from labkit.metrics import (OVERSHOOT_RESOLUTION_COUNTS, StepMetrics, largest_overshoot, overshoot_counts,
                            seen_overshoot_pct)
from labkit.rig import Switches

DATA = Path(__file__).resolve().parents[1] / "data"
NAMES = Switches.names()


def m(pct, size=512.0, settle=0.5, t=0.0):
    return StepMetrics(rise_time_s=0.1, settling_time_s=settle, overshoot_pct=pct, steady_state_error_counts=0.0,
                       t_step_s=t, setpoint_from_counts=0.0, setpoint_to_counts=size)


def test_an_overshoot_under_half_a_count_is_none():
    assert OVERSHOOT_RESOLUTION_COUNTS == 0.5
    assert seen_overshoot_pct(m(0.05)) == 0.0  # 0.26 counts of a 512-count step
    assert seen_overshoot_pct(m(0.1)) == 0.1   # 0.51 counts
    assert largest_overshoot([m(0.0), m(0.05)]) is None and largest_overshoot([]) is None
    big = m(0.22, 3072.0)                      # 6.8 counts: more counts than the larger percentage below
    assert largest_overshoot([m(0.3), big]) is big


def _gaps(linear, full, alone, without):
    from labkit.rig import GapShares

    alone, without = dict(zip(NAMES, alone)), dict(zip(NAMES, without))
    gap = linear - full
    share = {n: (linear - a) / gap if gap else float("nan") for n, a in alone.items()}
    return GapShares(names=NAMES, linear_rms_counts=linear, full_rms_counts=full, alone_rms_counts=alone,
                     share=share, without_rms_counts=without, full_output_counts=np.zeros(3), slip_phase_counts=0.0)


def test_the_gap_shares_order_and_what_the_full_model_misses_most():
    gs = _gaps(243.3, 59.2, [41.6, 247.0, 244.6, 240.6, 243.3, 243.4, 243.3, 247.5],
               [249.4, 58.7, 59.0, 46.9, 60.1, 59.5, 60.4, 55.8])
    assert gs.usable and gs.order[0] == "saturation" and gs.order[-1] == "encoder_slip"
    assert [gs.share[n] for n in gs.order] == sorted(gs.share.values(), reverse=True)
    assert gs.costs[:3] == ("saturation", "coefficient_rounding", "quantisation")
    none = _gaps(10.0, 12.0, [11.0, 10.5, 12.0, 9.0, 11.0, 11.0, 11.0, 11.0], [12.0] * 8)
    assert not none.usable and none.order[0] == "friction"  # no gap: the one closest to the run alone first


def _sweep(settle, over):
    """A sweep of one amount of play over two arms, from given step measures (settling s or None, overshoot %)."""
    arms = tuple((m(o, 1000.0, s),) for s, o in zip(settle, over))
    n = len(settle)
    return rig.Sweep(arms_mm=tuple(float(225 + 100 * k) for k in range(n)), play_factors=(1.0,),
                     switches=(rig.FULL,), play_output_rad=0.02, slip_phase_counts=0.0, T_s=0.008,
                     time_s=np.zeros(3), setpoint_counts=np.zeros(3), output_counts=np.zeros((3, 1, 1, n)),
                     steps=((arms,),))


def test_the_sweep_names_its_slowest_run_the_ones_that_never_settle_and_its_largest_overshoot():
    s = _sweep((0.8, 0.9), (0.0, 0.04))
    assert s.slowest().arm_mm == 325.0 and s.slowest().settling_s == 0.9
    assert s.unsettled() == () and s.largest_overshoot() is None  # 0.4 counts: under the encoder's half count
    s = _sweep((0.8, None), (0.12, 0.0))
    assert [x.arm_mm for x in s.unsettled()] == [325.0] and s.slowest().arm_mm == 225.0
    member, worst = s.largest_overshoot()
    assert member.arm_mm == 225.0 and worst.overshoot_pct == 0.12
    assert len(s.members()) == s.n_runs == 2


def test_the_shipped_sweep_agrees_with_its_arrays(configured_lab):
    s = configured_lab.part_b.robustness
    assert s.slowest().settling_s == pytest.approx(np.nanmax(s.settling_s[0]))
    member, worst = s.largest_overshoot()
    assert overshoot_counts(worst) == pytest.approx(s.overshoot_counts[0].max())
    assert worst in member.steps


def test_the_rival_designs_are_the_other_readings_of_the_step_test_the_plant_comes_from(lab_toml, configured_lab):
    from labkit.fit import fit_step
    from labkit.lab import rival_designs

    shipped = configured_lab
    rivals = rival_designs(shipped)
    assert list(rivals) == ["lsq"] and rivals["lsq"].plant.B_s == shipped.fits["lsq"].B_s
    # A and B read off ROT335.M: the rivals are both readings of the step test they match
    f = fit_step(shipped.part_b.step, method="graphical")
    given = Lab.load(lab_toml(
        design={"A": f.A_counts_per_s_per_V * 1.01, "B": f.B_s, "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
        part_a={"run_file": DATA / "A_VIRTUAL.M", "arm_mm": 445},
        part_b={"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / "ROT335.M", "arm_mm": 335}))
    assert given.plant_match.matched.path.name == "ROT335.M"
    assert set(rival_designs(given)) == {"graphical", "lsq"}
    # a plant that matches no step test: the report's plant, at this lab's sample time and τ
    alone = Lab.from_values(A=11000.0, B=0.2, sample_time=0.008, tau=0.041, gear_ratio=38.4)
    (report,) = rival_designs(alone).values()
    assert (report.plant.A_counts_per_s_per_V, report.plant.B_s) == (rig.REPORT_DESIGN["A"], rig.REPORT_DESIGN["B"])
    assert rival_designs(Lab.from_values(A=11667, B=0.143, sample_time=0.008, tau=0.041, gear_ratio=38.4)) == {}
