"""The ``labkit`` command line: numbers, and one-line errors with exit status 2."""

from __future__ import annotations

import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from labkit.cli import main

ROOT = Path(__file__).resolve().parents[1]
REPORT_DESIGN = ["--sample-time", "0.008", "--tau", "0.041", "--gear-ratio", "38.4"]


def run_json(capsys, *argv: str) -> dict:
    assert main([*argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


def run_error(capsys, *argv: str) -> str:
    status = main(list(argv))
    captured = capsys.readouterr()
    assert status == 2
    lines = captured.err.strip().splitlines()
    assert len(lines) == 1, captured.err
    assert "Traceback" not in captured.err
    return lines[0]


def independent_design(A: float, B: float, T: float, tau: float, gear: float) -> dict[str, float]:
    """The whole chain in closed form, written out here without labkit or python-control.

    ZOH of Kv/(s(1+Bs)): Kv[(T - B + B e)z + (B - (T + B)e)] / ((z - 1)(z - e)), e = exp(-T/B).
    Ragazzini: b0 = (1 - zp)/(1 + z1); Gc = (b0/gv) z(z - a)/(z^2 - (zp + b0)z - b0 z1).
    Breakaway of (z - 1)(z - zp)/(z + z1): z^2 + 2 z1 z - (1 + zp) z1 - zp = 0.
    """
    Kv = A * 2 * math.pi / 8192
    e = math.exp(-T / B)
    n1, n0 = Kv * (T - B + B * e), Kv * (B - (T + B) * e)
    z1, gv, a = n0 / n1, n1 / T, e
    zp = math.exp(-T / tau)
    b0 = (1 - zp) / (1 + z1)
    k = 2 * b0 * T / gear
    zb = -z1 + math.sqrt(z1 * z1 + (1 + zp) * z1 + zp)
    K = (1 - zb) * (zb - zp) / (k * (zb + z1))
    # the double pole of the closed loop sits at zb: time constant -T/ln(zb)
    return {
        "Kv": Kv, "a": a, "z1": z1, "gv": gv, "zp": zp, "b0": b0,
        "a1": zp + b0, "a2": b0 * z1, "c0": b0 / gv, "c1": -b0 * a / gv,
        "k_outer": k, "K": K, "z_break": zb, "closed_loop_tau": -T / math.log(zb),
    }


def sig4(x: float, y: float) -> bool:
    """Equal to 4 significant figures: within one unit of the 4th figure of the report's value.

    One unit, not half: the report rounds its intermediate values (k comes from the rounded b0).
    """
    unit = 10.0 ** (math.floor(math.log10(abs(y))) - 3)
    return abs(x - y) <= unit


def test_design_with_the_reports_plant_gives_the_reports_numbers(capsys, report) -> None:
    out = run_json(capsys, "design", "--A", "11667", "--B", "0.143", *REPORT_DESIGN)
    for key in ("zp", "b0", "gv", "a", "z1", "k_outer", "z_break"):
        assert sig4(out[key], report[{"k_outer": "k_outer", "z_break": "z_break"}.get(key, key)]), key
    assert out["gc_num"] == pytest.approx([report["c0"], report["c1"]], abs=5e-5)
    assert out["gc_den"] == pytest.approx([1.0, -report["a1"], -report["a2"]], abs=5e-5)
    assert round(out["K"], 2) == report["K_break"]
    assert round(out["z_break"], 5) == report["z_break"]
    assert out["closed_loop_tau"] == pytest.approx(0.084, abs=0.001)
    assert {"A", "B", "Kv", "T", "tau", "gear_ratio"} <= set(out)


@pytest.mark.parametrize(
    ("A", "B", "T", "tau", "gear"),
    [
        (11667, 0.143, 0.008, 0.041, 38.4),
        (11686, 0.1039, 0.005, 0.030, 38.4),
        (11713, 0.0818, 0.010, 0.060, 50.0),
        (9000, 0.25, 0.002, 0.015, 19.2),
        (14000, 0.06, 0.020, 0.150, 60.0),
    ],
)
def test_another_students_parameters_match_an_independent_calculation(capsys, A, B, T, tau, gear) -> None:
    out = run_json(capsys, "design", "--A", str(A), "--B", str(B), "--sample-time", str(T),
                   "--tau", str(tau), "--gear-ratio", str(gear))
    want = independent_design(A, B, T, tau, gear)
    for key, value in want.items():
        assert out[key] == pytest.approx(value, rel=1e-6, abs=1e-12), key
    assert out["gc_num"] == pytest.approx([want["c0"], want["c1"]], rel=1e-6)
    assert out["gc_den"] == pytest.approx([1.0, -want["a1"], -want["a2"]], rel=1e-6)


def test_human_summary_names_the_difference_equation(capsys) -> None:
    assert main(["design", "--A", "11667", "--B", "0.143", *REPORT_DESIGN]) == 0
    text = capsys.readouterr().out
    line = re.search(r"m\(k\) = (\S+) m\(k-1\) \+ (\S+) m\(k-2\) \+ (\S+) e\(k\) - (\S+) e\(k-1\)", text)
    assert line is not None, text
    got = [float(g) for g in line.groups()]
    assert got == pytest.approx([0.91219, 0.08781, 0.36410, 0.34429], abs=2e-5)
    assert "K = 111.40" in text


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["design", "--A", "11667", "--B", "0.143", "--tau", "0.041", "--gear-ratio", "38.4"], "--sample-time"),
        (["design", "--A", "11667", *REPORT_DESIGN], "--A and --B go together"),
        (["design", *REPORT_DESIGN], "no plant"),
        (["design", "--A", "-3", "--B", "0.143", *REPORT_DESIGN], "--A='-3': expected a positive number"),
        (["design", "--A", "11667", "--B", "0.143", "--sample-time", "abc", "--tau", "1", "--gear-ratio", "2"],
         "--sample-time='abc': expected a positive number"),
        (["design", "--A", "11667", "--B", "0.143", "--sample-time", "0.008", "--tau", "1e-6",
          "--gear-ratio", "38.4"], "desired pole"),
        (["design", "nope/ROT999.M", *REPORT_DESIGN], "ROT999.M"),
        (["design", "--config", "nope/lab.toml"], "lab.toml"),
        (["design", "--fit", "eyeball", *REPORT_DESIGN], "--fit"),
        (["identify", "nope/A_X.M"], "A_X.M"),
        (["rig", "replay", "nope/A_X.M"], "--arm"),
        (["rig", "replay", "x.M", "--arm", "445", "--controller", "1,2,3"], "five numbers"),
        (["frobnicate"], "frobnicate"),
    ],
)
def test_mistakes_give_one_line_and_status_2(capsys, argv, match) -> None:
    line = run_error(capsys, *argv)
    assert match in line
    assert line.startswith("labkit")


def test_a_malformed_step_file_is_named(capsys, tmp_path) -> None:
    bad = tmp_path / "ROTBAD.M"
    bad.write_text("TEST = [\n 0 0 0 127 18\n 2 15 7500 127\n];\n")
    line = run_error(capsys, "design", str(bad), *REPORT_DESIGN)
    assert "ROTBAD.M" in line


def test_the_console_script_exits_2_without_a_traceback(tmp_path) -> None:
    exe = shutil.which("labkit", path=str(Path(sys.executable).parent)) or shutil.which("labkit")
    if exe is None:
        pytest.skip("the labkit console script is not installed in this environment")
    bad = tmp_path / "EMPTY.M"
    bad.write_text("")
    proc = subprocess.run([exe, "design", str(bad), *REPORT_DESIGN], capture_output=True, text=True,
                          env={**os.environ, "PYTHONWARNINGS": ""})
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert len(proc.stderr.strip().splitlines()) == 1 and "EMPTY.M" in proc.stderr
    assert "Traceback" not in proc.stderr


def test_rig_commands_refuse_impossible_parameters(capsys, tmp_path) -> None:
    params = (ROOT / "data" / "rig_params.toml").read_text()
    assert "\nbacklash_motor_rad = " in params
    bad = tmp_path / "bad_params.toml"
    bad.write_text(re.sub(r"\nbacklash_motor_rad = [^\s#]+", "\nbacklash_motor_rad = -0.5", params))
    line = run_error(capsys, "rig", "replay", str(ROOT / "data" / "A_VIRTUAL.M"), "--arm", "445",
                     "--params", str(bad))
    assert "bad_params.toml" in line and "backlash" in line
    out = tmp_path / "out"
    line = run_error(capsys, "rig", "make-data", "--out", str(out), "--params", str(bad))
    assert "bad_params.toml" in line
    assert not out.exists() or not any(out.iterdir())  # nothing half-written
    assert "--runs" in run_error(capsys, "rig", "calibrate", "--runs", "C")


def test_rig_replay_warns_in_one_line_outside_the_calibrated_arms(capsys) -> None:
    status = main(["rig", "replay", str(ROOT / "data" / "A_VIRTUAL.M"), "--arm", "600", "--json"])
    captured = capsys.readouterr()
    assert status == 0
    assert captured.err.strip().startswith("labkit: warning:") and "extrapolates" in captured.err
    assert len(captured.err.strip().splitlines()) == 1
    assert json.loads(captured.out)["rms_counts"] > 0
