"""The rig software's law and its identification against the course's logged runs (A_MORRIS.M, B_MORRIS.M)."""

from __future__ import annotations

import numpy as np
import pytest

from labkit.design import design_chain
from labkit.identify import identify_run
from labkit.io import read_run
from labkit.law import RigController, law_sample, replay_law, round_half_away, verify_run
from labkit.metrics import segment_metrics
from labkit.plant import velocity_plant
from labkit.sim import simulate_linear

pytestmark = pytest.mark.realdata

RIG_TWO_K = 2 * 111.39


@pytest.fixture(scope="module")
def runs(real_data_dir):
    return {name: read_run(real_data_dir / f"{name}_MORRIS.M") for name in ("A", "B")}


@pytest.fixture(scope="module")
def report_law(report):
    return RigController(a1=report["a1"], a2=report["a2"], c0=report["c0"], c1=report["c1"],
                         two_K=2 * report["K_rlocfind"])


def test_report_design_reproduces_logged_pwm(runs, report_law):
    a = verify_run(runs["A"], report_law)
    b = verify_run(runs["B"], report_law)
    assert a.n_samples == b.n_samples == 2000
    assert a.T_s == pytest.approx(0.008) and b.T_s == pytest.approx(0.008)
    assert a.match_within_1_pwm >= 0.98
    assert b.match_within_1_pwm >= 0.995
    assert a.max_abs_pwm_error <= 3 and b.max_abs_pwm_error <= 3
    # the simpler check of the notes (logged PWM fed back) gives the notes' figures
    assert verify_run(runs["A"], report_law, feedback="logged").match_within_1_pwm == pytest.approx(0.98, abs=0.005)
    assert verify_run(runs["B"], report_law, feedback="logged").match_within_1_pwm == pytest.approx(0.998, abs=0.002)


def test_chain_design_reproduces_logged_pwm(runs, report):
    ctrl = design_chain(A=report["A"], B=report["B"], T=report["T"], tau=report["tau"],
                        gear_ratio=report["gear_ratio"]).controller()
    for run in runs.values():
        assert verify_run(run, ctrl).match_within_1_pwm >= 0.98


def test_K_instead_of_2K_misses(runs, report_law):
    wrong = RigController(a1=report_law.a1, a2=report_law.a2, c0=report_law.c0, c1=report_law.c1, two_K=report_law.K)
    for run in runs.values():
        v = verify_run(run, wrong)
        assert v.max_abs_pwm_error >= 30
        assert v.match_within_1_pwm < 0.92


def test_first_rows_by_hand(runs, report_law):
    # row 0: error 3072, speed 0 -> m = c0 e far beyond 24 V -> +126;
    # row 1: 0.91219*23.625 + c0 e(1) + c1 e(0) -> 117 (logged 117)
    got = replay_law(runs["A"], report_law)[:2]
    np.testing.assert_array_equal(got, [126.0, 117.0])
    np.testing.assert_array_equal(runs["A"].data["pwm"].to_numpy()[:2], [126.0, 117.0])


def test_rig_feeds_back_unrounded_clipped_volts(runs, report_law):
    """Keeping the law's own unrounded volts as its memory reproduces the log more often
    than feeding back the rounded PWM; without the log's anchor the integrator drifts."""
    for run in runs.values():
        recon = verify_run(run, report_law, feedback="reconstructed")
        rounded = verify_run(run, report_law, feedback="logged")
        free = verify_run(run, report_law, feedback="free")
        assert recon.match_exact > rounded.match_exact + 0.05
        assert recon.match_exact > 0.88
        assert free.match_exact < 0.2


def test_rounding_ties_do_not_occur(runs, report_law):
    """The data cannot tell rounding half away from zero from numpy's half to even: no
    unrounded drive of either replay lies exactly on a half. The law is stepped here in
    Python, sample by sample, and must give the compiled replay's PWM bit for bit."""
    c = report_law
    for run in runs.values():
        d = run.data
        err, spd, logged = (d[k].to_numpy(float) for k in ("error_counts", "motor_speed_counts_per_s", "pwm"))
        m1 = m2 = e1 = 0.0
        raw, pwm = [], []
        for k in range(err.size):
            p, m, e = law_sample(err[k], spd[k], m1, m2, e1, c.a1, c.a2, c.c0, c.c1, c.two_K, True, True)
            raw.append(m * 128 / 24)
            pwm.append(p)
            m = min(max(m, (logged[k] - 0.5) / (128 / 24)), (logged[k] + 0.5) / (128 / 24))
            m2, m1, e1 = m1, m, e
        raw = np.array(raw)
        assert not np.any(np.abs(raw) % 1.0 == 0.5)
        np.testing.assert_array_equal(np.round(raw), round_half_away(raw))
        np.testing.assert_array_equal(np.array(pwm), replay_law(run, c))


@pytest.mark.parametrize("name", ["A", "B"])
def test_identify_recovers_the_rig_law(runs, report, name):
    ident = identify_run(runs[name])
    assert ident.T_s == pytest.approx(0.008)
    assert ident.a1 + ident.a2 == pytest.approx(1.0, abs=1e-12)
    assert ident.two_K == pytest.approx(RIG_TWO_K, rel=0.02)
    assert abs(ident.two_K - RIG_TWO_K) < 3 * ident.stderr["two_K"]
    assert 0 < ident.stderr["two_K"] < 0.03 * RIG_TWO_K
    assert ident.c0 == pytest.approx(report["c0"], rel=0.02)
    assert ident.c1 == pytest.approx(report["c1"], rel=0.02)
    assert ident.a2 == pytest.approx(report["a2"], abs=0.006)
    assert ident.match_within_1_pwm >= 0.98
    assert ident.n_used > 1500


@pytest.mark.parametrize("refits", [1, 2])
def test_identify_with_few_refits_still_reports_consistent_statistics(runs, refits):
    """Stopping the outlier refits early must not mix the samples of two fits (it once crashed)."""
    ident = identify_run(runs["A"], max_iter=refits)
    assert ident.n_used > 1500 and ident.n_rejected >= 0
    assert ident.two_K == pytest.approx(RIG_TWO_K, rel=0.05)
    assert 0 < ident.stderr["two_K"] < 0.05 * RIG_TWO_K


def test_measured_response_slower_than_linear_simulation(runs, report):
    """The report's Part A finding: the rig is slower than the linear model, and both settle."""
    d = design_chain(A=report["A"], B=report["B"], T=report["T"], tau=report["tau"], gear_ratio=report["gear_ratio"])
    plants = {"A": None, "B": velocity_plant(11686.0, 0.1039, report["T"])}
    for name, run in runs.items():
        df = run.data
        sim = simulate_linear(d.inner, 2 * d.outer.K_break, report["gear_ratio"], run, plant=plants[name])
        simulated = segment_metrics(sim.time_s, sim.setpoint_counts, sim.output_counts, initial=0.0)
        measured = segment_metrics(df["time_s"], df["setpoint_counts"], df["output_counts"], initial=0.0)
        assert len(simulated) == len(measured) == 5
        assert measured[0].rise_time_s > 1.5 * simulated[0].rise_time_s  # the 3072-count step saturates
        for s, m in zip(simulated, measured):
            assert m.rise_time_s > 1.1 * s.rise_time_s
            assert abs(m.steady_state_error_counts) <= 2
            assert abs(s.steady_state_error_counts) < 1e-3
