"""The ``labkit`` command line: numbers, and one-line errors with exit status 2."""

from __future__ import annotations

import importlib.metadata
import json
import math
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

import labkit
from labkit.cli import main
from labkit.units import TYPED_COEFFICIENT_DECIMALS

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
REPORT_DESIGN = ["--sample-time", "0.008", "--tau", "0.041", "--gear-ratio", "38.4"]
REPORT_PLANT = ["--A", "11667", "--B", "0.143"]
# the command line as a child process (no console script needed), for exit statuses and pipes
LABKIT = [sys.executable, "-m", "labkit.cli"]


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


def test_an_absurd_plant_is_printed_in_short_lines(capsys) -> None:
    """A = 1e300 designs (with a warning); its numbers are written as powers of ten, not 300 digits."""
    assert main(["design", "--A", "1e300", "--B", "0.143", *REPORT_DESIGN]) == 0
    out = capsys.readouterr().out
    assert "A = 1.000 × 10³⁰⁰ counts/s/V" in out
    assert max(len(line) for line in out.splitlines()) < 150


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
    # written as they are typed into the rig: 5 decimals, as the report prints them (eq. 14)
    assert all(re.fullmatch(r"\d\.\d{5}", g) for g in line.groups()), line.group(0)
    a1, a2, c0, c1 = line.groups()
    assert (a1, a2) == ("0.91219", "0.08781")
    # the report's c0 and c1 come from its rounded b0: one unit of the 5th decimal apart
    assert [float(c0), float(c1)] == pytest.approx([0.36410, 0.34429], abs=1.01e-5)
    assert "K = 111.40" in text and "2K = 222.80" in text


def test_the_text_has_the_reports_printed_digits(capsys, report) -> None:
    """The report's design printed in the book's formats: its own digits where it printed them right."""
    assert main(["design", *REPORT_PLANT, *REPORT_DESIGN]) == 0
    text = capsys.readouterr().out
    for piece in ("A = 11667 counts/s/V", "zp = 0.82273", "b0 = 0.08946", "(z + 0.98153)", "(z - 0.94559)",
                  "Gv(z) = 0.24570 ", "(z - 0.82273)", "z = 0.90929", "K = 111.40", "T = 8 ms", "tau = 41 ms",
                  "gear 38.4", "Kv = 8.9485 rad/s/V"):  # 8.9485 = 11667·2π/8192 (the report's 8.9482 is a slip)
        assert piece in text, piece
    k = re.search(r"G\(z\) = (\S+ × 10\S+) K", text)
    assert k is not None, text  # a small gain as a power of ten, as in the book
    # the report's 0.00003728 is 2·b0·T/38.4 from its rounded b0 = 0.08946 (3.7275e-5, rounded up): one unit
    # of the 4th figure from the unrounded 3.72747e-5
    assert parse_number(k.group(1))[0] == pytest.approx(report["k_outer"], abs=1.01e-8)
    tau_cl = re.search(r"closed-loop time constant (\d+\.\d) ms", text)
    assert tau_cl is not None and float(tau_cl.group(1)) == pytest.approx(84, abs=0.5), text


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
    exe = shutil.which("labkit", path=str(Path(sys.executable).parent))
    assert exe is not None, f"no labkit console script beside {sys.executable}: is the project installed?"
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


# ----------------------------------------------------------------------------- where the plant comes from


@pytest.mark.parametrize(
    ("argv", "match"),
    [
        (["design", str(DATA / "ROT445.M"), *REPORT_PLANT, *REPORT_DESIGN], "STEPFILE and --A/--B both give the plant"),
        (["design", "--fit", "lsq", *REPORT_PLANT, *REPORT_DESIGN], "--fit 'lsq' cannot be used with --A and --B"),
        (["design", str(DATA / "ROT445.M"), "--fit", "lsq", *REPORT_PLANT, *REPORT_DESIGN], "both give the plant"),
        (["verify-run", str(DATA / "A_VIRTUAL.M"), "--step-file", str(DATA / "ROT445.M"), *REPORT_PLANT,
          *REPORT_DESIGN], "--step-file and --A/--B both give the plant"),
    ],
)
def test_a_plant_given_twice_is_refused(capsys, argv, match) -> None:
    """A step file beside --A/--B used to be ignored without a word."""
    assert match in run_error(capsys, *argv)


def test_a_lab_with_A_and_B_and_no_runs_yet_designs_from_them(capsys, lab_toml) -> None:
    lab = lab_toml(design={"A": 11667, "B": 0.143, "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
                   part_a={"run_file": "A_NOT_YET.M", "arm_mm": 445},
                   part_b={"run_file": "B_NOT_YET.M", "step_file": DATA / "ROT335.M", "arm_mm": 335})
    from_lab = run_json(capsys, "design", "--config", str(lab))
    explicit = run_json(capsys, "design", *REPORT_PLANT, *REPORT_DESIGN)
    assert from_lab == explicit and "fit" not in from_lab
    assert from_lab["c0"] == pytest.approx(0.36410, abs=5e-5)
    # a step test on the command line overrides the lab's plant and is fitted
    fitted = run_json(capsys, "design", str(DATA / "ROT445.M"), "--config", str(lab))
    assert fitted["fit"] == "graphical" and fitted["A"] != from_lab["A"]
    # ... but --fit alone has nothing to fit
    assert "gives the plant as A and B" in run_error(capsys, "design", "--config", str(lab), "--fit", "lsq")


def test_the_shipped_lab_designs_before_its_runs_exist(capsys, tmp_path) -> None:
    lab = tmp_path / "lab.toml"
    for name in ("lab.toml", "ROT445.M", "ROT335.M"):
        shutil.copy(DATA / name, tmp_path / name)
    assert not (tmp_path / "A_VIRTUAL.M").exists()
    out = run_json(capsys, "design", "--config", str(lab))
    assert out == run_json(capsys, "design", str(DATA / "ROT445.M"), *REPORT_DESIGN)
    # options on the command line override the lab file's
    assert run_json(capsys, "design", "--config", str(lab), "--tau", "0.03")["tau"] == 0.03


# ----------------------------------------------------------------------------- pipes, commands, version


def test_a_closed_pipe_ends_quietly(monkeypatch) -> None:
    """The reader is gone before anything is written: status 141, nothing on stderr (in process, on a real pipe)."""
    import io

    read_end, write_end = os.pipe()
    os.close(read_end)
    stdout = open(write_end, "w", encoding="utf-8")  # noqa: SIM115 - closed below, after main left it quiet
    stderr = io.StringIO()
    monkeypatch.setattr(sys, "stdout", stdout)
    monkeypatch.setattr(sys, "stderr", stderr)
    try:
        status = main(["identify", str(DATA / "A_VIRTUAL.M"), "--json"])
    finally:
        monkeypatch.undo()
        stdout.close()  # its file now points at the null device: the last flush writes nothing anywhere
    assert (status, stderr.getvalue()) == (141, "")


def test_piped_into_head_nothing_is_said() -> None:
    """The command as a child process (the smoke test of identify): its reader leaves after 10 bytes."""
    producer = subprocess.Popen([*LABKIT, "identify", str(DATA / "A_VIRTUAL.M"), "--json"],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    head = subprocess.run(["head", "-c", "10"], stdin=producer.stdout, capture_output=True, timeout=120)
    producer.stdout.close()
    err = producer.stderr.read()
    producer.stderr.close()
    assert producer.wait(timeout=120) in (0, 141)  # 0 when everything fitted in the pipe before head left
    assert err == b"" and head.stdout == b'{\n  "T": 0'


def test_no_command_lists_the_commands(capsys) -> None:
    line = run_error(capsys)
    named = re.search(r"the commands are (.*?) \(", line)
    assert named is not None, line
    commands = named.group(1).split(", ")
    assert commands == ["design", "verify-run", "identify", "rig", "class-check"]
    for command in commands:  # each is a real command: its help is printed, status 0
        assert main([command, "--help"]) == 0
        assert capsys.readouterr().out.startswith(f"usage: labkit {command}")


def test_version(capsys) -> None:
    assert main(["--version"]) == 0
    out = capsys.readouterr().out
    assert out == f"labkit {labkit.__version__}\n"
    assert labkit.__version__ == importlib.metadata.version("labkit")


# ----------------------------------------------------------------------------- how numbers are printed


_SUPERSCRIPT_DIGITS = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")
NUMBER = r"\d[\d.]*(?: × 10[⁻⁰¹²³⁴⁵⁶⁷⁸⁹]+)?"


def parse_number(text: str) -> tuple[float, float]:
    """A printed magnitude (``0.08781`` or ``1.006 × 10⁻⁵``) and half a unit of its last digit."""
    mantissa, _, power = text.partition(" × 10")
    exponent = int(power.translate(_SUPERSCRIPT_DIGITS)) if power else 0
    decimals = len(mantissa.split(".")[1]) if "." in mantissa else 0
    return float(mantissa) * 10.0**exponent, 0.5 * 10.0 ** (exponent - decimals)


def printed_numbers(line: str) -> list[tuple[float, float, str]]:
    """The numbers of a printed difference equation: (value with its sign, half a unit, as written)."""
    tokens = re.findall(rf"([+-]?) ?({NUMBER}) (?:m|e)\(k", line)
    out = []
    for sign, written in tokens:
        value, half_unit = parse_number(written)
        out.append((-value if sign == "-" else value, half_unit, written))
    return out


@settings(max_examples=40, deadline=None)
@given(st.floats(1e3, 1e7), st.floats(0.02, 0.5), st.floats(0.001, 0.02), st.floats(1.0, 20.0),
       st.floats(5.0, 100.0))
def test_coefficients_print_as_they_are_typed_into_the_rig(A, B, T, tau_periods, gear) -> None:
    """Five decimals (the rig's), or a power of ten with 4 figures where 5 decimals would lose them."""
    argv = ["design", "--A", repr(A), "--B", repr(B), "--sample-time", repr(T), "--tau", repr(tau_periods * T),
            "--gear-ratio", repr(gear)]
    import contextlib
    import io

    text, raw = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(text), contextlib.redirect_stderr(io.StringIO()):
        assert main(argv) == 0
    with contextlib.redirect_stdout(raw), contextlib.redirect_stderr(io.StringIO()):
        assert main([*argv, "--json"]) == 0
    want = json.loads(raw.getvalue())
    line = next(ln for ln in text.getvalue().splitlines() if ln.strip().startswith("m(k) ="))
    got = printed_numbers(line)
    assert len(got) == 4, line
    for (value, half_unit, written), w in zip(got, (want["a1"], want["a2"], want["c0"], want["c1"])):
        assert abs(value - w) <= half_unit * (1 + 1e-9), (written, w)  # rounded, not truncated
        if abs(w) >= 1e-3:
            assert re.fullmatch(rf"\d+\.\d{{{TYPED_COEFFICIENT_DECIMALS}}}", written), written
        else:  # 5 decimals would keep at most 2 figures: a power of ten keeps 4
            assert re.fullmatch(r"\d\.\d{3} × 10⁻[¹²³⁴⁵⁶⁷⁸⁹⁰]+", written), written
    assert not re.search(r"-0(?![.\d]*[1-9])", text.getvalue()), text.getvalue()  # no negative zero


def test_tiny_coefficients_keep_their_figures(capsys) -> None:
    """A fast plant makes c0 and c1 small: fixed decimals printed c1 = -0.00010 (two figures)."""
    assert main(["design", "--A", "1e7", "--B", "0.02", "--sample-time", "0.02", "--tau", "0.4",
                 "--gear-ratio", "38.4"]) == 0
    text = capsys.readouterr().out
    want = independent_design(1e7, 0.02, 0.02, 0.4, 38.4)
    line = next(ln for ln in text.splitlines() if ln.strip().startswith("m(k) ="))
    (_, _, c0), (_, _, c1) = printed_numbers(line)[2:]
    assert "- " + c1 + " e(k-1)" in line  # c1 is negative
    superscript = str.maketrans("-0123456789", "⁻⁰¹²³⁴⁵⁶⁷⁸⁹")
    for written, value in ((c0, want["c0"]), (c1, want["c1"])):  # 4 figures, the closed form's
        mantissa, exponent = f"{abs(value):.3e}".split("e")
        assert written == f"{mantissa} × 10" + str(int(exponent)).translate(superscript)


def test_an_implausible_design_warns_instead_of_printing_zero(capsys) -> None:
    assert main(["design", *REPORT_PLANT, "--sample-time", "0.008", "--tau", "1e9", "--gear-ratio", "38.4"]) == 0
    captured = capsys.readouterr()
    assert not re.search(r"(?<![\d.])-?0\.00(?!\d)", captured.out), captured.out  # no bare 0.00
    two_K = 2 * independent_design(11667, 0.143, 0.008, 1e9, 38.4)["K"]
    printed = re.search(rf"2K = ({NUMBER})\)", captured.out)
    assert printed is not None, captured.out
    value, half_unit = parse_number(printed.group(1))
    assert "× 10⁻" in printed.group(1) and abs(value - two_K) <= half_unit, (printed.group(1), two_K)
    lines = captured.err.strip().splitlines()
    # one line: the design's own plausibility warning (labkit.design), naming tau and the typed K
    assert len(lines) == 1 and lines[0].startswith("labkit: warning: implausible design"), lines
    assert "tau = 1e+09 s" in lines[0] and "K = " in lines[0] and "typed with 2 decimals is 0.00" in lines[0]
    # the report's design is plausible: no warning
    assert main(["design", *REPORT_PLANT, *REPORT_DESIGN]) == 0
    assert capsys.readouterr().err == ""


# ----------------------------------------------------------------------------- verify-run and the verdict


def test_verify_run_says_whether_the_run_was_made_with_the_design(capsys) -> None:
    """data/README.md: the shipped runs were made with the shipped lab's design, not with the report's plant (c0 2.3 % away)."""
    run = str(DATA / "A_VIRTUAL.M")
    assert main(["verify-run", run, "--config", str(DATA / "lab.toml")]) == 0
    made = capsys.readouterr().out
    assert f"{run}: The run was made with this design." in made
    assert "no number of it differs from this design's beyond its error" in made
    assert main(["verify-run", run, *REPORT_PLANT, *REPORT_DESIGN]) == 0
    not_made = capsys.readouterr().out
    assert f"{run}: The run was not made with this design." in not_made
    assert re.search(r"- c0: the run's law has .*: off\.", not_made), not_made
    out = run_json(capsys, "verify-run", run, *REPORT_PLANT, *REPORT_DESIGN)
    assert out["made_with_design"] is False and out["off"] == ["c0", "c1"]
    codes = [r["code"] for r in out["reasons"]]
    assert codes == ["sample_time", "coefficient", "coefficient", "coefficient", "coefficient", "shape"]
    c0 = out["reasons"][2]
    assert c0["name"] == "c0" and c0["off"] is True and c0["identified"] / c0["design"] - 1 > out["tolerance"]
    assert run_json(capsys, "verify-run", run, "--config", str(DATA / "lab.toml"))["made_with_design"] is True


def test_verify_run_and_identify_report_the_design_the_rig_ran(capsys) -> None:
    """ran_design: keys A, B, tau, sample_time, K and their stderr; the shipped run's is the shipped lab's design."""
    from labkit.lab import Lab

    run = str(DATA / "B_VIRTUAL.M")
    lab = Lab.load(DATA / "lab.toml")
    for out in (run_json(capsys, "identify", run), run_json(capsys, "verify-run", run, "--config", str(DATA / "lab.toml"))):
        ran = out["ran_design"]
        assert set(ran) == {"A", "B", "tau", "sample_time", "K", "stderr"}
        assert set(ran["stderr"]) == {"A", "B", "tau", "sample_time", "K"} and ran["stderr"]["sample_time"] == 0
        for key, value in lab.design_numbers.items():
            assert abs(ran[key] - value) <= max(4 * ran["stderr"][key], 1e-9), key
    assert out["ran_design_differs"] == []
    out = run_json(capsys, "verify-run", run, *REPORT_PLANT, "--sample-time", "0.008", "--tau", "0.030",
                   "--gear-ratio", "38.4")  # another tau than the run's 41 ms
    assert "tau" in out["ran_design_differs"]
    assert main(["identify", run]) == 0
    last = capsys.readouterr().out.splitlines()[-1]
    assert last.startswith("  It is the design for A = ") and "B = " in last and "tau = " in last and "K = " in last


def test_verify_run_compares_the_sample_times(capsys) -> None:
    out = run_json(capsys, "verify-run", str(DATA / "A_VIRTUAL.M"), *REPORT_PLANT,
                   "--sample-time", "0.005", "--tau", "0.041", "--gear-ratio", "38.4")
    assert out["made_with_design"] is False
    assert out["reasons"][0] == {"code": "sample_time", "run_T_s": 0.008, "design_T_s": 0.005, "same": False}
    assert "sample_time" in out["ran_design_differs"]
    assert main(["verify-run", str(DATA / "A_VIRTUAL.M"), *REPORT_PLANT, "--sample-time", "0.005", "--tau", "0.041",
                 "--gear-ratio", "38.4"]) == 0
    assert "  - The run's sample time is 8 ms, the design's 5 ms." in capsys.readouterr().out


def test_verify_run_of_a_run_at_rest_cannot_say_yes(capsys, tmp_path) -> None:
    """Three all-zero rows used to be reported as a 100 % match."""
    rest = tmp_path / "A_REST.M"
    rest.write_text("RUN = [\n0 0 0 0 0 0 0\n8 0 0 0 0 0 0\n16 0 0 0 0 0 0\n];\n")
    out = run_json(capsys, "verify-run", str(rest), *REPORT_PLANT, *REPORT_DESIGN)
    assert out["match_within_1_pwm"] == 1.0  # the share alone would say yes
    assert out["made_with_design"] is False and out["tells"] is False
    assert out["reasons"][1] == {"code": "not_identified", "cause": "few_samples"}
    assert out["ran_design"] is None and out["ran_design_cause"] == "not_identified"
    assert main(["verify-run", str(rest), *REPORT_PLANT, *REPORT_DESIGN]) == 0
    assert "The run determines no law" in capsys.readouterr().out


def readme_commands() -> list[list[str]]:
    """The ``labkit`` examples of the README's command-line section (its rig lines are the rig's own)."""
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    section = text.split("## The command line", 1)[1].split("\n## ", 1)[0]
    block = section.split("```sh", 1)[1].split("```", 1)[0]
    lines = [ln.split("#", 1)[0].split() for ln in block.splitlines()]
    return [ln[1:] for ln in lines if ln and ln[0] == "labkit" and ln[1] != "rig"]


def test_the_readmes_examples_run(capsys, monkeypatch, tmp_path) -> None:
    """In process, from a folder whose mylab/ holds the shipped files (tests/test_readme_cli.py makes it with make-data)."""
    (tmp_path / "mylab").symlink_to(DATA, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    commands = readme_commands()
    assert len(commands) >= 8
    for argv in commands:
        assert main(argv) == 0, argv
        captured = capsys.readouterr()
        assert captured.out and captured.err == "", argv


# ----------------------------------------------------------------------------- the book's lab, the book's numbers


def lab_with_A_and_B(lab_toml) -> Path:
    """The shipped lab with the plant given as the report's A and B instead of a fit (runs: the shipped ones)."""
    return lab_toml(design={"A": 11667, "B": 0.143, "sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4},
                    part_a={"run_file": DATA / "A_VIRTUAL.M", "arm_mm": 445},
                    part_b={"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / "ROT335.M", "arm_mm": 335})


@pytest.mark.parametrize(
    ("argv", "changes"),
    [
        ([], {}),
        (["--tau", "0.03", "--sample-time", "0.005", "--fit", "lsq"], {"tau": 0.03, "T": 0.005, "fit": "lsq"}),
        ([str(DATA / "ROT335.M")], {"step_file": DATA / "ROT335.M"}),
        (REPORT_PLANT, {"A": 11667.0, "B": 0.143}),
    ],
)
def test_design_gives_the_books_numbers(capsys, argv, changes) -> None:
    """The command line and the book compute one lab the same way and write its numbers alike."""
    from labkit import display
    from labkit.lab import Lab

    lab = Lab.load(DATA / "lab.toml", **changes)
    out = run_json(capsys, "design", "--config", str(DATA / "lab.toml"), *argv)
    book = {"A": lab.A, "B": lab.B, "T": lab.T_s, "tau": lab.tau_s, "gear_ratio": lab.gear_ratio,
            "zp": lab.inner.zp, "b0": lab.inner.b0, "a1": lab.rig_inputs.a1, "a2": lab.rig_inputs.a2,
            "c0": lab.rig_inputs.c0, "c1": lab.rig_inputs.c1, "K": lab.rig_inputs.K, "z_break": lab.outer.z_break}
    assert {key: out[key] for key in book} == book  # exactly, not approximately
    assert ("fit" in out) is (lab.fit is not None)
    assert main(["design", "--config", str(DATA / "lab.toml"), *argv]) == 0
    text = capsys.readouterr().out
    v = display.values(lab)
    for name in ("A", "B", "Kv", "T", "tau", "gear", "a", "z1", "g", "zp", "b0", "a1", "a2", "c0", "c1", "k", "K",
                 "two_K", "zb", "cl_tau"):
        assert getattr(v, name).magnitude.bare in text, name  # signs are written as "+ x" / "- x"
    assert f"Type K = {v.K.bare} into the rig" in text and f"2K = {v.two_K.bare})" in text


@pytest.mark.parametrize("part", ["a", "b"])
@pytest.mark.parametrize("plant", ["fitted", "A and B"])
def test_verify_run_gives_the_books_verdict(capsys, lab_toml, plant, part) -> None:
    """The verdict on a Part's run is the one the book shows for that Part (Lab.part_x.verdict)."""
    from labkit.lab import Lab

    lab_file = DATA / "lab.toml" if plant == "fitted" else lab_with_A_and_B(lab_toml)
    the_part = getattr(Lab.load(lab_file), f"part_{part}")
    book, run = the_part.verdict, str(the_part.config.run_file)
    out = run_json(capsys, "verify-run", run, "--config", str(lab_file))
    assert out["made_with_design"] is book.made_with_design
    assert [r["code"] for r in out["reasons"]] == [r.code for r in book.reasons]
    assert out["off"] == list(book.off) and out["ran_design_differs"] == list(the_part.ran_design_differs)
    # data/README.md: both shipped runs were made with the shipped lab's design (the graphical fit of ROT445.M)
    assert book.made_with_design is (plant == "fitted")
    assert main(["verify-run", run, "--config", str(lab_file)]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert lines[0] == f"{run}: The run {'was' if book.made_with_design else 'was not'} made with this design."
    assert len(lines) == 1 + len(book.reasons) + 2 and all(line.startswith("  - ") for line in lines[1:-2])


def test_verify_run_counts_the_samples_it_reproduces(capsys) -> None:
    """A share is written as a count, so that 1997 of 2000 never reads as "100 %"."""
    run = str(DATA / "A_VIRTUAL.M")
    out = run_json(capsys, "verify-run", run, *REPORT_PLANT, *REPORT_DESIGN)
    assert main(["verify-run", run, *REPORT_PLANT, *REPORT_DESIGN]) == 0
    counted = re.search(r"within ±1 unit on (\d+) of (\d+) samples", capsys.readouterr().out)
    assert counted is not None
    assert int(counted.group(2)) == out["n_samples"] == 2000  # data/README.md: 2000 rows
    assert int(counted.group(1)) / 2000 == out["match_within_1_pwm"]


def run_on_an_encoding(monkeypatch, encoding: str, *argv: str) -> str:
    """Run the command line with stdout in ``encoding`` (as a console or a redirected file would be)."""
    import io

    raw = io.BytesIO()
    out = io.TextIOWrapper(raw, encoding=encoding, newline="\n")
    monkeypatch.setattr(sys, "stdout", out)
    monkeypatch.setattr(sys, "stderr", io.TextIOWrapper(io.BytesIO(), encoding=encoding))
    assert main(list(argv)) == 0
    out.flush()
    return raw.getvalue().decode(encoding)


@pytest.mark.parametrize(("encoding", "times", "plus_minus"), [("ascii", "x", "+/-"), ("cp1252", "×", "±")])
def test_a_terminal_without_the_books_characters_gets_them_spelled_out(monkeypatch, encoding, times,
                                                                        plus_minus) -> None:
    """× 10⁻⁵ and ± stopped the command with a UnicodeEncodeError on an ASCII or cp1252 output."""
    text = run_on_an_encoding(monkeypatch, encoding, "design", *REPORT_PLANT, "--sample-time", "0.008",
                              "--tau", "1e9", "--gear-ratio", "38.4")
    two_K = 2 * independent_design(11667, 0.143, 0.008, 1e9, 38.4)["K"]  # 9.6e-9: exponent ⁻⁹
    mantissa = f"{two_K:.3e}".split("e")[0]
    assert f"2K = {mantissa} {times} 10^-9)" in text, text
    assert f"{times} 10^-12 m(k-2)" in text, text  # cp1252 has ¹ and ², not ⁻: the whole exponent spelled out
    text = run_on_an_encoding(monkeypatch, encoding, "verify-run", str(DATA / "A_VIRTUAL.M"), *REPORT_PLANT,
                              *REPORT_DESIGN)
    assert f"within {plus_minus}1 unit" in text, text


def test_the_formats_need_neither_ipython_nor_matplotlib() -> None:
    """labkit.display (and the command line that uses it) imports without IPython and matplotlib; design,
    verify-run and identify import neither python-control, numba, matplotlib, pandas nor scipy (the closed forms,
    the graphical reading, the law's replay and its identification, whose fit is labkit.identify's own, need none
    of them: importing them would be most of the command's time). One fresh interpreter, which refuses IPython
    and matplotlib, runs the commands as the README shows them and lists the heavy libraries they imported."""
    script = (
        "import contextlib, io, sys, importlib.abc\n"
        "class Block(importlib.abc.MetaPathFinder):\n"
        "    def find_spec(self, name, path, target=None):\n"
        "        if name.split('.')[0] in ('IPython', 'matplotlib'):\n"
        "            raise ImportError('blocked ' + name)\n"
        "sys.meta_path.insert(0, Block())\n"
        "import labkit.cli, labkit.display as d\n"
        "print(d.number(3.72747e-5, 'k'), d.number(111.3989, 'K'), d.number(0.0878061, 'a2'))\n"
        "heavy = ('control', 'numba', 'matplotlib', 'pandas', 'scipy', 'IPython')\n"
        "for argv in sys.argv[1:]:\n"
        "    with contextlib.redirect_stdout(io.StringIO()):\n"
        "        status = labkit.cli.main(argv.split('|'))\n"
        "    print(status, argv.split('|')[0], *sorted(m for m in heavy if m in sys.modules))\n"
    )
    commands = [["design", "--config", str(DATA / "lab.toml")],
                ["verify-run", str(DATA / "A_VIRTUAL.M"), "--config", str(DATA / "lab.toml")],
                ["verify-run", str(DATA / "A_VIRTUAL.M"), *REPORT_PLANT, *REPORT_DESIGN, "--json"],
                ["identify", str(DATA / "A_VIRTUAL.M"), "--json"],
                ["identify", str(DATA / "B_VIRTUAL.M")]]
    proc = subprocess.run([sys.executable, "-c", script, *("|".join(c) for c in commands)], capture_output=True,
                          timeout=120, env={**os.environ, "PYTHONIOENCODING": "utf-8"})
    assert proc.returncode == 0, proc.stderr
    formats, *imported = proc.stdout.decode("utf-8").splitlines()
    # the book's formats: k as a power of ten, K to 5 figures, a2 to the rig's 5 decimals (the report's)
    assert formats == "3.727 × 10⁻⁵ s 111.40 1/s 0.08781"
    assert imported == ["0 design", "0 verify-run", "0 verify-run", "0 identify", "0 identify"], imported


def test_the_small_commands_start_numpy_without_blas_threads() -> None:
    """design, verify-run and identify have OpenBLAS start on one thread (labkit.cli._one_blas_thread), unless the
    user set OPENBLAS_NUM_THREADS; other commands leave it as it is."""
    script = ("import os, sys\nfrom labkit import cli\nstatus = cli.main(sys.argv[1:])\n"
              "print(status, os.environ.get('OPENBLAS_NUM_THREADS'), 'numpy' in sys.modules)")
    env = {k: v for k, v in os.environ.items() if k != "OPENBLAS_NUM_THREADS"}

    def run(*argv: str, **extra: str) -> str:
        proc = subprocess.run([sys.executable, "-c", script, *argv], capture_output=True, text=True, timeout=120,
                              env={**env, **extra})
        return proc.stdout.splitlines()[-1]

    assert run("identify", str(DATA / "A_VIRTUAL.M")) == "0 1 True"
    assert run("identify", str(DATA / "A_VIRTUAL.M"), OPENBLAS_NUM_THREADS="2") == "0 2 True"
    assert run("rig", "replay", str(DATA / "nonexistent.M"), "--arm", "445").startswith("2 None ")


@pytest.mark.parametrize("command", [["design"], ["verify-run"], ["identify"], ["rig", "make-data"], ["rig", "replay"],
                                     ["rig", "calibrate"]])
def test_each_commands_help_says_what_it_prints_and_its_exit_status(capsys, command) -> None:
    assert main([*command, "--help"]) == 0
    text = " ".join(capsys.readouterr().out.split())
    assert re.search(r"\b[Pp]rints\b", text), command
    assert "Exit status: 0 on success; 2 for a mistake" in text, command
    if command[0] in ("design", "verify-run"):  # the one-plant-source rule
        assert "The plant comes from exactly one place" in text and "--A and --B" in text and "--config" in text

