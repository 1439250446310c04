"""The command line on the course's measured files (skipped where they are absent)."""

from __future__ import annotations

import json
from pathlib import Path

import pytest

from labkit.cli import main

DATA = Path(__file__).resolve().parents[1] / "data"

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
    assert out["made_with_design"] is True, out["reasons"]
    assert main(["verify-run", str(real_data_dir / run), *REPORT_PLANT, *REPORT_DESIGN]) == 0
    assert "The run was made with this design." in capsys.readouterr().out


@pytest.mark.parametrize("run", ["A_MORRIS.M", "B_MORRIS.M"])
def test_verify_run_against_the_fit_of_the_virtual_step_test(capsys, real_data_dir, run) -> None:
    """The shipped lab's design (graphical fit of the virtual ROT445.M) is 2.3 % off in c0."""
    out = run_json(capsys, "verify-run", str(real_data_dir / run), "--config", str(DATA / "lab.toml"))
    assert out["made_with_design"] is False


def test_verify_run_needs_the_factor_two(capsys, real_data_dir) -> None:
    """A design whose gain is half the rig's (K where the rig ran 2K) must fail the check.

    Halving the gear ratio doubles k = 2 b0 T / gear and so halves the breakaway K.
    """
    out = run_json(capsys, "verify-run", str(real_data_dir / "A_MORRIS.M"), *REPORT_PLANT,
                   "--sample-time", "0.008", "--tau", "0.041", "--gear-ratio", "19.2")
    assert out["match_within_1_pwm"] < 0.9
    assert out["max_abs_pwm_error"] > 10
    assert out["made_with_design"] is False and "two_K" in out["off"]
    two_K = next(r for r in out["reasons"] if r["code"] == "coefficient" and r["name"] == "two_K")
    assert two_K["identified"] / two_K["design"] - 1 == pytest.approx(1.0, abs=0.05)  # the rig ran twice this gain
    assert out["ran_design_differs"] == ["K"]  # the design it ran: this one's, with K doubled


@pytest.mark.parametrize("run", ["A_MORRIS.M", "B_MORRIS.M"])
def test_identify_recovers_what_the_rig_ran(capsys, real_data_dir, report, run) -> None:
    out = run_json(capsys, "identify", str(real_data_dir / run))
    assert out["two_K"] == pytest.approx(TWO_K_RAN, rel=0.02)
    assert out["a2"] == pytest.approx(report["a2"], abs=0.003)  # the report's 0.08781
    assert out["c0"] == pytest.approx(report["c0"], rel=0.012)  # 1.0 % low on A_MORRIS (rig-facts)
    assert out["match_within_1_pwm"] >= 0.95


@pytest.mark.parametrize("part", ["a", "b"])
def test_verify_run_of_a_course_run_is_the_books_verdict(capsys, lab_toml, real_data_dir, part) -> None:
    """A lab file (outside the repository) naming the course's runs, with the report's design."""
    from labkit.lab import Lab

    lab_file = lab_toml(design={"A": 11667, "B": 0.143, "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
                        part_a={"run_file": real_data_dir / "A_MORRIS.M", "arm_mm": 445},
                        part_b={"run_file": real_data_dir / "B_MORRIS.M", "step_file": real_data_dir / "ROT335.M",
                                "arm_mm": 335})
    the_part = getattr(Lab.load(lab_file), f"part_{part}")
    out = run_json(capsys, "verify-run", str(the_part.config.run_file), "--config", str(lab_file))
    assert out["made_with_design"] is the_part.verdict.made_with_design is True  # rig-facts: the report's design
    assert [r["code"] for r in out["reasons"]] == [r.code for r in the_part.verdict.reasons]
    # the design the rig ran is the report's (A = 11667, B = 0.143, T = 8 ms, tau = 41 ms, K = 111.40)
    assert out["ran_design_differs"] == [] and the_part.ran_design_differs == ()
    ran = out["ran_design"]
    for key, value in (("A", 11667), ("B", 0.143), ("tau", 0.041), ("sample_time", 0.008), ("K", 111.40)):
        assert abs(ran[key] - value) <= max(3 * ran["stderr"][key], 1e-9), key
