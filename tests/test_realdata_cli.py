"""The command line on the course's measured files (skipped where they are absent)."""

from __future__ import annotations

import json

import pytest

from labkit.cli import main

pytestmark = pytest.mark.realdata

REPORT_DESIGN = ["--sample-time", "0.008", "--tau", "0.041", "--gear-ratio", "38.4"]
REPORT_PLANT = ["--A", "11667", "--B", "0.143"]
TWO_K_RAN = 2 * 111.39  # what the rig ran in the report's runs


def run_json(capsys, *argv: str) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def test_design_fits_rot445_like_the_report(capsys, real_data_dir) -> None:
    out = run_json(capsys, "design", str(real_data_dir / "ROT445.M"), *REPORT_DESIGN)
    assert out["fit"] == "graphical"
    assert out["A"] == pytest.approx(11670, rel=0.005)
    assert out["B"] == pytest.approx(0.143, rel=0.02)


def test_design_lsq_fit_of_rot445(capsys, real_data_dir) -> None:
    out = run_json(capsys, "design", str(real_data_dir / "ROT445.M"), "--fit", "lsq", *REPORT_DESIGN)
    assert out["A"] == pytest.approx(11643, rel=0.002)
    assert 0.0009 < 0.1452 - out["B"] < 0.0013  # the notes' 0.1452 took each speed at its sample's end
    assert 0 < out["A_stderr"] < 100 and 0 < out["B_stderr"] < 0.005


@pytest.mark.parametrize(("run", "least"), [("A_MORRIS.M", 0.98), ("B_MORRIS.M", 0.99)])
def test_verify_run_of_the_reports_design(capsys, real_data_dir, run, least) -> None:
    out = run_json(capsys, "verify-run", str(real_data_dir / run), *REPORT_PLANT, *REPORT_DESIGN)
    assert out["match_within_1_pwm"] >= least
    assert out["T"] == 0.008


def test_verify_run_needs_the_factor_two(capsys, real_data_dir) -> None:
    """A design whose gain is half the rig's (K where the rig ran 2K) must fail the check.

    Halving the gear ratio doubles k = 2 b0 T / gear and so halves the breakaway K.
    """
    out = run_json(capsys, "verify-run", str(real_data_dir / "A_MORRIS.M"), *REPORT_PLANT,
                   "--sample-time", "0.008", "--tau", "0.041", "--gear-ratio", "19.2")
    assert out["match_within_1_pwm"] < 0.9
    assert out["max_abs_pwm_error"] > 10


@pytest.mark.parametrize("run", ["A_MORRIS.M", "B_MORRIS.M"])
def test_identify_recovers_what_the_rig_ran(capsys, real_data_dir, run) -> None:
    out = run_json(capsys, "identify", str(real_data_dir / run))
    assert out["two_K"] == pytest.approx(TWO_K_RAN, rel=0.02)
    assert out["a1"] + out["a2"] == pytest.approx(1.0, abs=1e-9)
    assert out["match_within_1_pwm"] >= 0.95
