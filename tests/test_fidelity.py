"""labkit.rig.fidelity: the calibration's figures, written into the parameter file and read back.

Without the course's files: the shipped table's structure and its own identities, the
file's round trip, and the errors for malformed tables. tests/test_realdata_rig.py
recomputes the shipped figures from the course's files.
"""

from __future__ import annotations

import dataclasses
import math
import re
from pathlib import Path
from types import MappingProxyType

import pytest
from hypothesis import given
from hypothesis import strategies as st

from draws import settings

from labkit import rig
from labkit.cli import main
from labkit.errors import LabkitError

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ROOT / "data" / "rig_params.toml"
NAMES = rig.Switches.names()


@pytest.fixture(scope="module")
def shipped() -> rig.Fidelity:
    return rig.fidelity()


def test_the_shipped_file_holds_the_figures_of_every_measured_file(shipped):
    assert shipped.path == rig.DEFAULT_PARAMS_PATH
    assert set(shipped.step_tests) == {"ROT225.M", "ROT335.M", "ROT445.M"}
    assert {s.arm_mm for s in shipped.step_tests.values()} == {225.0, 335.0, 445.0}
    assert set(shipped.runs) == {"A_MORRIS.M", "B_MORRIS.M"}
    # the calibration fits A_MORRIS.M and holds B_MORRIS.M out (data/README.md)
    assert shipped.runs["A_MORRIS.M"].fitted and not shipped.runs["B_MORRIS.M"].fitted
    assert shipped.runs["A_MORRIS.M"].arm_mm == 445.0 and shipped.runs["B_MORRIS.M"].arm_mm == 335.0
    with pytest.raises(dataclasses.FrozenInstanceError):
        shipped.runs["A_MORRIS.M"].replay_rms_counts = 0.0


def test_the_shipped_parameters_still_load_beside_the_table():
    assert rig.load_params() == rig.load_params(SHIPPED)
    assert "[fidelity]" in SHIPPED.read_text(encoding="utf-8")


@pytest.mark.parametrize("name", ["A_MORRIS.M", "B_MORRIS.M"])
def test_the_shares_follow_from_the_rms_figures_in_the_same_table(shipped, name):
    """share = (linear − alone)/(linear − full): an identity the file must keep to its rounding."""
    r = shipped.runs[name]
    gap = r.linear_rms_counts - r.full_rms_counts
    for n in NAMES:
        # each RMS is rounded to 4 significant figures: up to 0.05 % of ~275 counts each
        slack = 2 * 5e-4 * r.linear_rms_counts / gap
        assert r.share[n] == pytest.approx((r.linear_rms_counts - r.alone_rms_counts[n]) / gap, abs=slack), n
    assert 0.0 < r.full_rms_counts < r.linear_rms_counts
    assert 0.0 <= r.pwm_within_2 <= 1.0


def test_the_figures_are_kept_to_their_significant_figures(shipped):
    from labkit.rig.fidelity import SIGNIFICANT_FIGURES

    values = [v for s in shipped.step_tests.values() for v in (s.drive_pct, s.whole_pct, s.first_50ms_pct)]
    for r in shipped.runs.values():
        values += [r.replay_rms_counts, r.pwm_within_2, r.linear_rms_counts, r.full_rms_counts]
        values += [*r.alone_rms_counts.values(), *r.share.values(), *r.without_rms_counts.values()]
    for v in values:
        assert v == float(f"{v:.{SIGNIFICANT_FIGURES}g}"), v


finite = st.floats(min_value=-1e4, max_value=1e4, allow_nan=False).filter(lambda x: x == 0 or abs(x) > 1e-30)


@st.composite
def fidelities(draw):
    from labkit.rig.fidelity import Fidelity, RunFigures, StepTestFigures

    def switches():
        return MappingProxyType({n: draw(finite) for n in NAMES})

    digest = st.text("0123456789abcdef", min_size=64, max_size=64)
    steps = {f"ROT{a}.M": StepTestFigures(file=f"ROT{a}.M", sha256=draw(digest), arm_mm=float(a), drive_pct=draw(finite),
                                          whole_pct=draw(finite), first_50ms_pct=draw(finite))
             for a in (225, 335, 445)}
    runs = {name: RunFigures(file=name, sha256=draw(digest), arm_mm=arm, fitted=draw(st.booleans()),
                             replay_rms_counts=draw(finite), pwm_within_2=draw(finite), linear_rms_counts=draw(finite),
                             full_rms_counts=draw(finite), alone_rms_counts=switches(), share=switches(),
                             without_rms_counts=switches())
            for name, arm in (("A_MORRIS.M", 445.0), ("B_MORRIS.M", 335.0))}
    return Fidelity(step_tests=MappingProxyType(steps), runs=MappingProxyType(runs))


def _rounded(x: float) -> float:
    from labkit.rig.fidelity import SIGNIFICANT_FIGURES

    return float(f"{x:.{SIGNIFICANT_FIGURES}g}") + 0.0


@settings(deadline=None, max_examples=30)
@given(fid=fidelities())
def test_the_file_reads_back_what_was_written_rounded(tmp_path_factory, fid):
    from labkit.rig.fidelity import params_file_text

    path = tmp_path_factory.mktemp("fid") / "p.toml"
    params = rig.load_params()
    path.write_text(params_file_text(params, fid), encoding="utf-8")
    back = rig.fidelity(path)
    assert rig.load_params(path) == params
    assert back.path == path
    for name, s in fid.step_tests.items():
        b = back.step_tests[name]
        assert b.sha256 == s.sha256
        assert (b.drive_pct, b.whole_pct, b.first_50ms_pct) == tuple(
            _rounded(x) for x in (s.drive_pct, s.whole_pct, s.first_50ms_pct))
    for name, r in fid.runs.items():
        b = back.runs[name]
        assert b.fitted is r.fitted and b.arm_mm == r.arm_mm and b.sha256 == r.sha256
        assert b.replay_rms_counts == _rounded(r.replay_rms_counts)
        for table in ("alone_rms_counts", "share", "without_rms_counts"):
            assert dict(getattr(b, table)) == {n: _rounded(v) for n, v in getattr(r, table).items()}
    text = path.read_text(encoding="utf-8")
    assert "-0.0\n" not in text and not re.search(r"= -0\.0$", text, re.M)
    held = [r.file for r in fid.runs.values() if not r.fitted]
    assert (f"{', '.join(held)} held out for validation" in text) == bool(held)


def _edited(tmp_path: Path, pattern: str, replacement: str) -> Path:
    text = SHIPPED.read_text(encoding="utf-8")
    new = re.sub(pattern, replacement, text, count=1, flags=re.M)
    assert new != text, pattern
    path = tmp_path / "edited.toml"
    path.write_text(new, encoding="utf-8")
    return path


def test_a_parameter_file_without_the_table_is_named(tmp_path):
    text = SHIPPED.read_text(encoding="utf-8")
    path = tmp_path / "old.toml"
    path.write_text(text[: text.index("# What the parameters above reach")], encoding="utf-8")
    rig.load_params(path)  # the parameters alone are a valid file
    with pytest.raises(LabkitError, match=r"old\.toml: no \[fidelity\] table"):
        rig.fidelity(path)


@pytest.mark.parametrize(
    ("pattern", "replacement", "message"),
    [
        (r"^replay_rms_counts = .*$", "", r"expected a number replay_rms_counts"),
        (r"^pwm_within_2 = .*$", 'pwm_within_2 = "most"', r"pwm_within_2 = \.\.\., got 'most'"),
        (r"^fitted = true$", "fitted = 1", r"fitted = true or false"),
        (r"^backlash = (.*)$", r"play = \1", r"alone_rms_counts: expected one figure for each of saturation"),
        (r"^drive_pct = .*$", "drive_pct = nan", r"ROT225\.M: expected a number drive_pct"),
        (r'^sha256 = "([0-9a-f]{60})[0-9a-f]{4}"$', r'sha256 = "\1"', r"ROT225\.M: expected sha256 = "),
    ],
)
def test_a_malformed_figure_is_named(tmp_path, pattern, replacement, message):
    with pytest.raises(LabkitError, match=message):
        rig.fidelity(_edited(tmp_path, pattern, replacement))


def test_a_missing_file_is_named(tmp_path):
    with pytest.raises(LabkitError, match=r"nothere\.toml: rig parameter file not found"):
        rig.fidelity(tmp_path / "nothere.toml")


def test_keeping_the_parameters_and_fitting_at_once_is_refused(capsys):
    assert main(["rig", "calibrate", "--params", str(SHIPPED), "--quick", "--data", "."]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--params" in err[0] and "--quick" in err[0]



def test_find_tells_a_measured_file_by_its_bytes_wherever_it_lies(shipped, tmp_path):
    """Fidelity.find: a file whose bytes the calibration measured is found; any other file is not."""
    mine = tmp_path / "A_MINE.M"
    mine.write_bytes(b"A_MINE = [ 0 0 0 0 0 0 0 ];\n")
    assert shipped.find(mine) is None and shipped.find(tmp_path / "missing.M") is None
    assert shipped.find(ROOT / "data" / "A_VIRTUAL.M") is None  # the model's output is not a measurement
    import hashlib

    named = dataclasses.replace(shipped.runs["B_MORRIS.M"], sha256=hashlib.sha256(mine.read_bytes()).hexdigest())
    fid = dataclasses.replace(shipped, runs=MappingProxyType({**shipped.runs, "B_MORRIS.M": named}))
    copy = tmp_path / "elsewhere.M"
    copy.write_bytes(mine.read_bytes())
    assert fid.find(copy) is named
