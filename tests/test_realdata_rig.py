"""Fidelity of the virtual rig against the course's measured files (issue 3's figures).

Calibration (data/rig_params.toml) used ROT225/335/445.M and A_MORRIS.M; B_MORRIS.M
was held out, so its figures are a validation, not a fit.
"""

from __future__ import annotations

import importlib
import tomllib
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from labkit import rig
from labkit.cli import main
from labkit.errors import LabkitError
from labkit.io import read_run, read_step_test

pytestmark = pytest.mark.realdata

ARMS = (225, 335, 445)


@pytest.fixture(scope="module")
def params():
    return rig.load_params()


@pytest.fixture(scope="module")
def steps(real_data_dir, params):
    out = {}
    for arm in ARMS:
        meas = read_step_test(real_data_dir / f"ROT{arm}.M").data
        sim = rig.simulate_step_test(params, arm)
        out[arm] = (meas, sim)
    return out


@pytest.fixture(scope="module")
def replays(real_data_dir, params):
    return {
        name: rig.replay(read_run(real_data_dir / f"{name}_MORRIS.M"), arm, params=params)
        for name, arm in (("A", 445), ("B", 335))
    }


@pytest.mark.parametrize("arm", ARMS)
def test_step_test_speed_fidelity(steps, arm):
    meas, sim = steps[arm]
    f = rig.step_fidelity(meas["time_s"], meas["motor_speed_counts_per_s"], sim.motor_speed_counts_per_s)
    assert f.drive_pct <= 0.75
    assert f.whole_pct <= 3.0
    assert f.first_50ms_pct <= 2.0


def test_backlash_transient_of_rot445(steps):
    meas, sim = steps[445]
    v = sim.motor_speed_counts_per_s
    # the notes: 99 500 counts/s at 16 ms, 4 500 at 32 ms, then climbing again
    assert v[8] == pytest.approx(99500, rel=0.08)
    assert v[14:18].min() < 20000
    assert v[25] > 80000


def test_drive_reversal_coasts_to_rest_without_reversing(steps):
    for arm in ARMS:
        meas, sim = steps[arm]
        t = sim.time_s
        v = sim.motor_speed_counts_per_s
        assert v.min() >= 0
        stop_sim = t[np.argmax((t > 1.0) & (v == 0))]
        m = meas["motor_speed_counts_per_s"].to_numpy()
        stop_meas = t[np.argmax((t > 1.0) & (m == 0))]
        # measured: at rest 0.25 (225 mm) to 0.42 s (445 mm) after the reversal; the model
        # stops 36-42 ms early (its braking misses the slow tail: see data/README.md)
        assert 0.2 < stop_meas - 1.0 < 0.5 and 0.15 < stop_sim - 1.0 < 0.5, arm
        assert -0.1 < stop_sim - stop_meas <= 0.0, arm


#: Copies of the shipped parameters, each fitted parameter moved by a random 0.2 % (the
#: calibration's robustness jitter), that measure how much the replay figures move by noise.
JITTER_COPIES = 64


@pytest.fixture(scope="module")
def jitter_spread(real_data_dir, params, replays):
    """Per run: the output RMS of the replay for each jittered copy of the parameters (counts)."""
    from labkit.rig.calibrate import FIT_NAMES, ROBUST_JITTER

    rng = np.random.default_rng(2024)
    factors = 1.0 + ROBUST_JITTER * rng.standard_normal((JITTER_COPIES, len(FIT_NAMES)))
    copies = [replace(params, **{n: getattr(params, n) * f for n, f in zip(FIT_NAMES, row)}) for row in factors]
    out = {}
    for name, arm in (("A", 445), ("B", 335)):
        d = read_run(real_data_dir / f"{name}_MORRIS.M").data
        r = replays[name]
        b = rig.simulate_runs_batch(copies, arm, d["setpoint_counts"], r.controller,
                                    slip_phase_counts=r.slip_phase_counts)
        out[name] = np.sqrt(np.mean((b.output_counts - d["output_counts"].to_numpy()[:, None]) ** 2, axis=0))
    return out


@pytest.mark.parametrize("name, arm", [("A", 445), ("B", 335)])
def test_replay_of_the_runs_is_no_worse_than_noise(real_data_dir, params, replays, jitter_spread, name, arm):
    """A bound that noise does not cross and a regression does.

    Moving the fitted parameters by 0.2 % moves a replay by counts (B_MORRIS.M: about
    5.8-7.6 counts, 10th-90th percentile; the shipped point is 5.0), so one replay's RMS
    against a fixed number cannot tell noise from a regression. Instead: the shipped
    parameters are no worse than 90 % of their jittered neighbours, and the neighbours'
    median, which 64 copies pin to a few tenths of a count, is within the issue's
    10 counts for a run not fitted and below 5 % of the linear model's gap (≈ 240-280
    counts). Breaking the model does cross it: without the encoder slip B_MORRIS.M replays
    to 12.8 counts, without friction to 17.6.
    """
    spread = jitter_spread[name]
    g = rig.gap_shares(read_run(real_data_dir / f"{name}_MORRIS.M"), arm, replays[name].controller, params=params)
    assert replays[name].rms_counts <= np.percentile(spread, 90)
    assert np.median(spread) <= min(10.0, 0.05 * g.linear_rms_counts)


def _runs_held_out_of_the_calibration() -> list[str]:
    """The runs ("A", "B") that data/rig_params.toml's [fidelity] table says the calibration did not fit."""
    return [name for name in ("A", "B") if not rig.fidelity().runs[f"{name}_MORRIS.M"].fitted]


def test_runs_not_used_in_calibration_replay_within_10_counts(replays):
    # issue 3's done-when figure for runs the calibration did not fit (B_MORRIS.M);
    # an empty list fails too, since then nothing checks the model out of sample
    held_out = {name: replays[name].rms_counts for name in _runs_held_out_of_the_calibration()}
    assert held_out and max(held_out.values()) <= 10.0, held_out


@pytest.mark.xfail(strict=True, reason="PWM within ±2 units on about 85-87 % of samples, short of the 90 % target (see data/README.md)")
@pytest.mark.parametrize("name", ["A", "B"])
def test_replay_pwm_match_target(replays, name):
    assert replays[name].pwm_match_within_2 >= 0.90


def test_count_ratio_at_the_plateaus_matches_the_logs(real_data_dir, replays):
    for name in ("A", "B"):
        d = read_run(real_data_dir / f"{name}_MORRIS.M").data
        s = replays[name].simulated
        for k in (399, 1199, 1599):  # ends of the 3072, 2048 and 2560 plateaus
            logged = d["motor_counts"].iloc[k] / d["output_counts"].iloc[k]
            assert s.motor_counts[k] / s.output_counts[k] == pytest.approx(logged, rel=0.006)


def test_gap_shares_name_saturation_as_the_largest_single_cause(real_data_dir, params):
    run = read_run(real_data_dir / "A_MORRIS.M")
    g = rig.gap_shares(run, 445, rig.report_controller(), params=params)
    assert g.full_rms_counts < 6.0 < 100.0 < g.linear_rms_counts
    assert max(g.share, key=g.share.get) == "saturation"


# ----------------------------------------------------------------------------- calibration


def test_quick_calibration_writes_nothing_without_out(real_data_dir, capsys, tmp_path, monkeypatch):
    calibration, fidelity = (importlib.import_module(f"labkit.rig.{m}") for m in ("calibrate", "fidelity"))

    # The command is run twice, to print and to write: the second time the fit (1.5 s of CPU) and its figures
    # are not computed again, but given back for the same arguments (the data folder from LABKIT_REAL_DATA,
    # --data's default, and the same options), so that what is tested the second time is what the command
    # writes. (That the figures are the same each time they are measured: the two tests below.)
    def once(compute):
        done = {}

        def computed(*args, **options):
            key = (tuple(str(Path(a).resolve()) if isinstance(a, (str, Path)) else repr(a) for a in args),
                   tuple(sorted((k, repr(v)) for k, v in options.items())))
            if not done:
                done[key] = compute(*args, **options)
            assert key in done, (key, list(done))  # the same computation, asked for the same way
            return done[key]
        return computed

    monkeypatch.setattr(calibration, "calibrate", once(calibration.calibrate))
    monkeypatch.setattr(fidelity, "measure_fidelity", once(fidelity.measure_fidelity))
    shipped = rig.DEFAULT_PARAMS_PATH.read_bytes()
    monkeypatch.chdir(tmp_path)
    assert main(["rig", "calibrate", "--quick", "--data", str(real_data_dir)]) == 0
    printed = capsys.readouterr().out
    assert rig.DEFAULT_PARAMS_PATH.read_bytes() == shipped  # it once overwrote the shipped file
    assert list(tmp_path.iterdir()) == []
    # what it printed is a parameter file, and --out writes the same text
    names = set(rig.RigParams().as_dict())
    assert set(tomllib.loads(printed)["rig"]) == names
    out = tmp_path / "p.toml"
    monkeypatch.setenv("LABKIT_REAL_DATA", str(real_data_dir))  # --data's default
    assert main(["rig", "calibrate", "--quick", "--out", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"wrote {out}"
    assert out.read_text(encoding="utf-8") == printed
    assert set(rig.load_params(out).as_dict()) == names
    assert rig.DEFAULT_PARAMS_PATH.read_bytes() == shipped


def test_a_ragged_stack_of_step_tests_is_named(real_data_dir, tmp_path, capsys):
    from labkit.rig.calibrate import load_measurements

    for name in ("ROT225.M", "ROT445.M", "A_MORRIS.M"):
        (tmp_path / name).write_bytes((real_data_dir / name).read_bytes())
    lines = (real_data_dir / "ROT335.M").read_text().splitlines()
    (tmp_path / "ROT335.M").write_text("\n".join(lines[:-21] + ["];"]) + "\n")  # 700 rows, not 720
    with pytest.raises(LabkitError, match=r"ROT335\.M: 700 rows .* 720 rows"):
        load_measurements(tmp_path)
    assert main(["rig", "calibrate", "--quick", "--data", str(tmp_path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "ROT335.M" in err[0] and "Traceback" not in err[0]


# ----------------------------------------------------------------------------- the figures the book quotes


def test_the_shipped_figures_are_what_the_calibration_measures(real_data_dir):
    """Every figure of data/rig_params.toml's [fidelity] table, recomputed from the course's files."""
    from labkit.rig.fidelity import measure_fidelity

    shipped = rig.fidelity()
    measured = measure_fidelity(rig.load_params(), real_data_dir, fitted_runs=("A",))
    close = {"rel": 6e-4}  # the file keeps 4 significant figures
    for name, s in shipped.step_tests.items():
        m = measured.step_tests[name]
        assert s.sha256 == m.sha256 and shipped.find(real_data_dir / name) == s
        assert (s.drive_pct, s.whole_pct, s.first_50ms_pct) == pytest.approx(
            (m.drive_pct, m.whole_pct, m.first_50ms_pct), **close), name
    for name, r in shipped.runs.items():
        m = measured.runs[name]
        assert r.fitted == m.fitted and r.sha256 == m.sha256
        assert shipped.find(real_data_dir / name) == r
        assert (r.replay_rms_counts, r.pwm_within_2, r.linear_rms_counts, r.full_rms_counts) == pytest.approx(
            (m.replay_rms_counts, m.pwm_within_2, m.linear_rms_counts, m.full_rms_counts), **close), name
        for table in ("alone_rms_counts", "share", "without_rms_counts"):
            assert dict(getattr(r, table)) == pytest.approx(dict(getattr(m, table)), **close), (name, table)
    # and they are the figures of the replay and of gap_shares themselves (not of a copy of them)
    a = shipped.runs["A_MORRIS.M"]
    run = read_run(real_data_dir / "A_MORRIS.M")
    assert a.replay_rms_counts == pytest.approx(rig.replay(run, 445).rms_counts, **close)
    assert a.share["saturation"] == pytest.approx(
        rig.gap_shares(run, 445, rig.report_controller()).share["saturation"], **close)


def test_the_calibration_command_writes_the_shipped_file_again_byte_for_byte(real_data_dir, tmp_path, capsys):
    """The shipped file is the command's output, not an edited one: measuring again gives it back."""
    out = tmp_path / "rig_params.toml"
    assert main(["rig", "calibrate", "--data", str(real_data_dir), "--params", str(rig.DEFAULT_PARAMS_PATH),
                 "--out", str(out)]) == 0
    assert capsys.readouterr().out.splitlines()[-1] == f"wrote {out}"
    assert out.read_bytes() == rig.DEFAULT_PARAMS_PATH.read_bytes()
