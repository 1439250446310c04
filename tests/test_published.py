"""labkit.published: the report's numbers as printed, the audit against the chain, its slips, a lab against it.

References: the report's own text (each printed number must stand where PRINTED says), the
numbers in conftest.REPORT (typed independently from the report), closed-form identities and
independent computations (numpy recurrences instead of python-control), the shipped files
and, where present, the course's measured files.
"""

from __future__ import annotations

import math
import os
import re
import shutil
import subprocess
import sys
from decimal import ROUND_HALF_EVEN, Decimal
from importlib import resources
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from labkit import Lab, published
from labkit.config import load_lab
from labkit.design import design_chain
from labkit.errors import LabkitError
from labkit.published import AUDITED_KEYS, CAUSES, INPUTS, PRINTED, Printed

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = Path(str(resources.files("labkit.shipped")))


# ---------------------------------------------------------------- the printed numbers
@pytest.fixture(scope="module")
def report_text() -> str:
    """The report's text (``$LABKIT_REPORT_TEXT`` or ../shared/seed); skips when absent."""
    env = os.environ.get("LABKIT_REPORT_TEXT")
    path = Path(env) if env else ROOT.parent / "shared" / "seed" / "position-control-report.txt"
    if not path.is_file():
        pytest.skip(f"the report's text is not at {path}; set LABKIT_REPORT_TEXT to run this test")
    return path.read_text(encoding="utf-8")


def _equations(text: str) -> dict[str, str]:
    """Each numbered display equation of the report, by its number (tagged inside, or "(n)" after)."""
    out = {}
    for m in re.finditer(r"\$\$(.+?)\$\$\s*(?:\((\d+)\))?", text, flags=re.S):
        tag = re.search(r"\\tag\{(\d+)\}", m.group(1))
        number = tag.group(1) if tag else m.group(2)
        if number:
            out[number] = m.group(1)
    return out


def _section(text: str, n: str) -> str:
    start = re.search(rf"^{n} [A-Z]", text, flags=re.M).start()
    end = re.search(rf"^{int(n) + 1} [A-Z]", text, flags=re.M).start()
    return text[start:end]


def test_every_printed_number_stands_in_the_report_where_it_says(report_text):
    equations = _equations(report_text)
    assert {"2", "5", "12", "18", "19", "20", "21"} <= set(equations)
    for p in PRINTED.values():
        kind, n = p.where.split()
        where = equations[n] if kind == "eq." else _section(report_text, n)
        assert p.text.lstrip("-") in where, f"{p.key}: {p.text} is not in the report's {p.where}"


def test_printed_numbers_agree_with_the_references_typed_apart(report):
    names = {"A": "A", "A_plot": "A_plot", "B": "B", "T": "T", "tau": "tau", "gear": "gear_ratio", "Kv": "Kv",
             "gpz": "Gp_z_gain", "z1": "z1", "a": "a", "g": "gv", "zp": "zp", "b0": "b0", "c0": "c0", "c1": "c1",
             "a1": "a1", "a2": "a2", "k": "k_outer", "K": "K_rlocfind", "kK": "open_loop_gain_K",
             "b_g": "partB_gv", "b_z1": "partB_z1", "b_a": "partB_a"}
    for key, ref in names.items():
        assert PRINTED[key].value == report[ref], key


def test_the_inputs_are_the_printed_ones_and_the_rigs():
    from labkit.rig import REPORT_DESIGN, report_controller

    assert REPORT_DESIGN is INPUTS  # the rig's shipped runs were made with the report's design, not a copy of it
    assert report_controller() == design_chain(**INPUTS).controller()
    assert INPUTS["A"] == float(PRINTED["A"].text) and INPUTS["gear_ratio"] == float(PRINTED["gear"].text)


@pytest.mark.parametrize(("text", "decimals", "significant"),
                         [("0.00003728", 8, 4), ("11670", 0, 5), ("0.24570", 5, 5), ("-24.39024", 5, 7),
                          ("38.4", 1, 3)])
def test_printed_digits_are_counted(text, decimals, significant):
    p = Printed(key="x", text=text, where="eq. 1")
    assert (p.decimals, p.significant) == (decimals, significant)


@given(st.integers(min_value=-10**9, max_value=10**9), st.integers(min_value=0, max_value=8),
       st.floats(min_value=0.0, max_value=0.999))
def test_a_number_agrees_exactly_when_it_rounds_to_the_printed_digits(mantissa, decimals, fraction):
    text = f"{mantissa / 10**decimals:.{decimals}f}"
    p = Printed(key="x", text=text, where="eq. 1")
    step = 10.0 ** -decimals
    for sign in (1.0, -1.0):
        x = p.value + sign * (fraction - 0.5) * step * 0.99  # within half a digit
        assert p.agrees(x)
        rounded = Decimal(repr(x)).quantize(Decimal(1).scaleb(-decimals), rounding=ROUND_HALF_EVEN)
        assert float(rounded) == pytest.approx(p.value, abs=step * 1e-6)
    assert not p.agrees(p.value + 0.51 * step) and not p.agrees(p.value - 0.51 * step)


# ---------------------------------------------------------------- the audit
@pytest.fixture(scope="module")
def audit():
    return published.audit()


def test_the_audit_checks_every_design_number_in_order(audit):
    assert tuple(f.key for f in audit.findings) == AUDITED_KEYS
    assert audit.design.plant.A_counts_per_s_per_V == INPUTS["A"]


def test_the_chain_does_not_reproduce_every_printed_digit(audit):
    """The old chapter claimed it did; Kv, c0, k and K are among the numbers that differ."""
    differing = {f.key for f in audit.differing}
    assert {"Kv", "gpz", "c0", "c1", "k", "K", "kK", "zp_eq18"} == differing
    assert {"z1", "a", "g", "s", "zp", "b0", "a1", "a2", "z1_eq19"} == {f.key for f in audit.agreeing}


def test_agreement_is_rounding_to_the_printed_digits(audit):
    for f in audit.findings:
        q = Decimal(1).scaleb(-f.printed.decimals)
        rounded = Decimal(repr(f.chain)).quantize(q, rounding=ROUND_HALF_EVEN)
        assert (rounded == Decimal(f.printed.text)) == f.agrees, f.key


def test_the_chain_values_are_the_closed_forms(audit):
    T, tau, B, A, N = INPUTS["T"], INPUTS["tau"], INPUTS["B"], INPUTS["A"], INPUTS["gear_ratio"]
    assert audit["Kv"].chain == pytest.approx(A * 2 * math.pi / 8192, rel=1e-15)
    x = T / B
    z1 = (1 - math.exp(-x) - x * math.exp(-x)) / (x - 1 + math.exp(-x))
    b0 = (1 - math.exp(-T / tau)) / (1 + z1)
    assert audit["z1"].chain == pytest.approx(z1, rel=1e-9)
    assert audit["k"].chain == pytest.approx(2 * b0 * T / N, rel=1e-9)
    assert audit["s"].chain == -1 / tau and audit["zp_eq18"].chain == audit["zp"].chain


def test_every_difference_has_a_cause_and_every_route_gives_the_printed_digits(audit):
    for f in audit.differing:
        assert f.cause in CAUSES, f"{f.key}: {f.cause}"
        if f.route is not None:
            assert f.printed.agrees(f.route) and not f.printed.agrees(f.chain), f.key
    assert {f.key for f in audit.differing if f.route is not None} == {"gpz", "c0", "c1", "k", "kK"}
    assert all(f.cause == "" and f.route is None for f in audit.agreeing)


def test_eq4s_Kv_explains_the_gain_of_Gp_z_c0_and_c1(audit):
    A = PRINTED["Kv"].value * 8192 / (2 * math.pi)
    lab = published.report_lab(A=A)
    assert PRINTED["c0"].agrees(lab.inner.c0) and PRINTED["c1"].agrees(lab.inner.c1)
    assert PRINTED["gpz"].agrees(lab.plant.gp_z_gain)
    assert {f.cause for f in audit.differing if f.key in ("gpz", "c0", "c1")} == {"kv"}


def test_report_lab_refuses_unknown_inputs():
    with pytest.raises(LabkitError, match="unknown input 'zeta'"):
        published.report_lab(zeta=0.7)


def test_importing_the_module_computes_nothing():
    code = "import sys, labkit.published; assert 'control' not in sys.modules and 'scipy' not in sys.modules"
    subprocess.run([sys.executable, "-c", code], check=True, cwd=ROOT)


# ---------------------------------------------------------------- the slips
@pytest.fixture(scope="module")
def slips():
    return published.slips()


def test_the_printed_Kv_needs_an_unrounded_A(slips):
    low, high = slips.A_for_printed_Kv
    kv = PRINTED["Kv"]
    assert low < 280000 / 24 < high < INPUTS["A"]
    assert kv.agrees(low * 2 * math.pi / 8192) and kv.agrees(high * 2 * math.pi / 8192)
    assert not kv.agrees((low - 0.01) * 2 * math.pi / 8192) and not kv.agrees((high + 0.01) * 2 * math.pi / 8192)


def test_the_reading_of_B_moves_c0_far_more_than_K(slips):
    c_low, c_high = slips.c0_for_B_range
    assert slips.B_range_s == pytest.approx((0.1425, 0.1435))
    assert c_low < PRINTED["c0"].value < c_high
    K_low, K_high = slips.K_for_B_range
    assert abs(K_high - K_low) / slips.K_break < 1e-5 < (c_high - c_low) / PRINTED["c0"].value
    # with the interpolated crossing of the measured ROT445.M, c0 would be 0.3617 (the notes' figure)
    assert published.report_lab(B=0.14204).inner.c0 == pytest.approx(0.3617, abs=5e-5)


def test_the_24_V_convention_moves_A_and_c0_by_128_over_127_and_not_K(slips, audit):
    assert slips.drive_volts == 127 * 24 / 128
    assert slips.A_at_drive_volts == pytest.approx(INPUTS["A"] * 128 / 127, rel=1e-15)
    assert slips.c0_at_drive_volts / audit.design.inner.c0 == pytest.approx(127 / 128, rel=1e-12)
    assert slips.K_at_drive_volts == audit.design.outer.K_break


def _closed_position_loop_step(k: float, K: float, zp: float, z1: float, n: int = 1500) -> np.ndarray:
    """Step response of K k (z + z1)/((z − 1)(z − zp) + K k (z + z1)), by its difference equation."""
    g = K * k
    y = np.zeros(n + 2)  # two samples of rest before the step
    u = np.r_[0.0, 0.0, np.ones(n)]
    for i in range(2, n + 2):
        y[i] = (1 + zp - g) * y[i - 1] - (zp + g * z1) * y[i - 2] + g * u[i - 1] + g * z1 * u[i - 2]
    return y[2:]


def test_typing_2K_for_K_gives_complex_poles_and_an_overshoot(slips, audit):
    o = audit.design.outer
    zp, z1, k = o.inner.zp, o.inner.plant.z1, o.k_outer
    p, q = slips.double_K_poles
    assert p == q.conjugate() and p.imag != 0.0
    assert (p * q).real == pytest.approx(zp + 2 * slips.K_break * k * z1, rel=1e-12)  # Vieta
    y = _closed_position_loop_step(k, 2 * slips.K_break, zp, z1)
    assert slips.double_K_overshoot == pytest.approx(y.max() - 1.0, rel=1e-6)
    assert slips.double_K_overshoot > 0.01
    assert _closed_position_loop_step(k, slips.K_break, zp, z1).max() - 1.0 < 1e-9  # none at the breakaway
    assert slips.k_without_2 == pytest.approx(audit.design.inner.b0 * INPUTS["T"] / INPUTS["gear_ratio"])


def test_the_printed_K_is_a_click_just_short_of_the_breakaway(slips):
    p, q = slips.printed_K_poles
    assert p.imag == 0.0 and q.imag == 0.0 and min(p.real, q.real) < slips.z_break < max(p.real, q.real)
    assert abs(p.real - q.real) < 0.002 and slips.K_change < 0.0
    assert slips.K_break == pytest.approx(111.40, abs=0.005)


def test_the_part_b_plant_is_no_single_zero_order_hold(slips, report):
    from labkit.plant import velocity_plant, zoh_consistency
    from labkit.published import part_b_plant

    T = INPUTS["T"]
    # the printed plant of eq. 21, and the ZOH check of it that the slips and chapter 7's note both use
    c = part_b_plant()
    assert (c.g, c.z1, c.a, c.T_s) == (report["partB_gv"], report["partB_z1"], report["partB_a"], report["T"])
    assert c == zoh_consistency(report["partB_gv"], report["partB_z1"], report["partB_a"], report["T"])
    assert (slips.b_B_from_pole_s, slips.b_z1_for_pole) == (c.B_s, c.z1_zoh)
    assert velocity_plant(1.0, slips.b_B_from_pole_s, T).z1 == pytest.approx(slips.b_z1_for_pole, abs=1e-12)
    assert math.exp(-T / slips.b_B_from_pole_s) == pytest.approx(PRINTED["b_a"].value, rel=1e-12)
    assert slips.b_z1_for_pole == pytest.approx(0.974, abs=0.001)  # the notes: "≈ −0.974"
    assert not PRINTED["b_z1"].agrees(slips.b_z1_for_pole)
    assert velocity_plant(1.0, slips.b_B_from_zero_s, T).z1 == pytest.approx(PRINTED["b_z1"].value, abs=1e-12)
    assert slips.b_pole_for_z1 == pytest.approx(math.exp(-T / slips.b_B_from_zero_s), rel=1e-12)
    assert not PRINTED["b_a"].agrees(slips.b_pole_for_z1)


def test_rounding_moves_the_coefficients_by_less_than_a_ten_thousandth(slips, audit):
    changes = [abs(PRINTED[k].value / audit[k].chain - 1) for k in ("a1", "a2", "c0", "c1")]
    assert slips.largest_coefficient_change == max(changes) and 0.0 < max(changes) < 1e-4


# ---------------------------------------------------------------- a lab against the report
def _parts(part_a_arm: int = 445, data: Path = SHIPPED, run_a: str = "A_VIRTUAL.M", run_b: str = "B_VIRTUAL.M") -> dict:
    """The [part_a] and [part_b] sections of a lab against the report."""
    return {"part_a": {"run_file": data / run_a, "arm_mm": part_a_arm},
            "part_b": {"run_file": data / run_b, "step_file": SHIPPED / "ROT335.M", "arm_mm": 335}}


REPORT_VALUES = {"sample_time": 0.008, "tau": 0.041, "gear_ratio": 38.4}


def test_the_shipped_lab_is_the_reports_design_on_virtual_data():
    c = published.compare_lab(Lab.load())
    assert c.same and c.differences == () and c.plant == "virtual" and not c.plant_is_reports
    assert set(AUDITED_KEYS) | {"A", "B"} <= set(c.numbers)


def test_a_lab_giving_the_reports_A_and_B_repeats_the_chain(lab_toml, audit):
    lab = Lab.load(lab_toml(design={"A": 11667, "B": 0.143, **REPORT_VALUES}, **_parts()))
    c = published.compare_lab(lab)
    assert c.same and c.plant == "given" and c.plant_is_reports
    for f in audit.findings:
        assert c.numbers[f.key] == f.chain, f.key


def test_another_students_lab_is_not_compared(lab_toml):
    lab = Lab.load(lab_toml(design={"step_file": SHIPPED / "ROT335.M", "sample_time": 0.005, "tau": 0.030,
                                    "gear_ratio": 38.4, "fit": "lsq"}, **_parts(part_a_arm=335)))
    c = published.compare_lab(lab)
    assert not c.same and c.numbers == {}
    assert [(d.key, d.lab, d.report) for d in c.differences] == [("arm", 335.0, 445.0), ("T", 0.005, 0.008),
                                                                  ("tau", 0.030, 0.041)]


def test_the_gear_ratio_and_part_As_arm_count(lab_toml):
    lab = Lab.load(lab_toml(design={"A": 11667, "B": 0.143, **REPORT_VALUES, "gear_ratio": 38.7},
                            **_parts(part_a_arm=335)))
    assert [d.key for d in published.compare_lab(lab).differences] == ["arm", "gear"]
    unknown = published.compare_lab(published.report_lab())
    assert [(d.key, d.lab) for d in unknown.differences] == [("arm", None)] and not unknown.same


@pytest.mark.realdata
def test_a_lab_on_the_measured_step_test_is_compared_as_a_file(lab_toml, real_data_dir):
    lab = Lab.load(lab_toml(design={"step_file": real_data_dir / "ROT445.M", **REPORT_VALUES},
                            **_parts(data=real_data_dir, run_a="A_MORRIS.M", run_b="B_MORRIS.M")))
    c = published.compare_lab(lab)
    assert c.same and c.plant == "file"
    assert c.numbers["B"] == pytest.approx(0.142, abs=0.001)  # the interpolated 63.2 % crossing


# ---------------------------------------------------------------- the report's lab file
def test_the_reports_lab_file_loads_and_gives_the_reports_design(tmp_path, audit):
    shutil.copy(SHIPPED / "ROT335.M", tmp_path / "ROT335.M")
    path = tmp_path / "lab.toml"
    path.write_text(published.lab_toml(), encoding="utf-8")
    config = load_lab(path)
    assert (config.design.A_counts_per_s_per_V, config.design.B_s) == (INPUTS["A"], INPUTS["B"])
    lab = Lab.load(path)
    assert lab.design.inner.c0 == audit.design.inner.c0 and lab.outer.K_break == audit.design.outer.K_break
    assert published.compare_lab(lab).same


def test_the_reports_lab_file_names_any_file(tmp_path):
    shutil.copy(SHIPPED / "ROT335.M", tmp_path / 'B "335"\\.M')
    path = tmp_path / "lab.toml"
    path.write_text(published.lab_toml(run_a='A".M', run_b="B\\x.M", step_b='B "335"\\.M'), encoding="utf-8")
    config = load_lab(path)
    assert (config.part_a.run_file.name, config.part_b.run_file.name) == ('A".M', "B\\x.M")
    assert config.part_b.step_file == (tmp_path / 'B "335"\\.M').resolve()
