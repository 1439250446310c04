"""The lab file's keys, declared once (labkit.keys): the reader, the command line and the display derive from it."""

from __future__ import annotations

import argparse
import dataclasses

import pytest

from labkit import config, display, keys
from labkit.display.numbers import FORMATS
from labkit.cli import build_parser


def _subparser(name: str) -> argparse.ArgumentParser:
    sub = next(a for a in build_parser()._actions if isinstance(a, argparse._SubParsersAction))
    return sub.choices[name]


@pytest.mark.parametrize(("section", "holder"), [("design", config.DesignConfig), ("part_a", config.PartConfig),
                                                 ("part_b", config.PartConfig), ("student", config.StudentConfig)])
def test_each_key_names_a_field_of_its_sections_dataclass(section, holder):
    fields = {f.name for f in dataclasses.fields(holder)}
    assert {k.field for k in keys.SECTIONS[section]} <= fields, section


def test_each_declared_format_is_one_the_display_knows():
    formats = {k.format for ks in keys.SECTIONS.values() for k in ks if k.format}
    assert formats <= set(FORMATS)


@pytest.mark.parametrize("command", ["design", "verify-run"])
def test_the_design_options_are_the_declared_ones_and_land_under_the_keys_name(command):
    parser = _subparser(command)
    options = {o for a in parser._actions for o in a.option_strings} - {"-h", "--help", "--config", "--json", "--step-file"}
    assert options == {k.option for k in keys.design_option_keys()}
    argv = ["RUN.M"] if command == "verify-run" else []
    for k in keys.design_option_keys():
        value = keys.FIT_METHODS[-1] if k.kind == "fit" else "0.5"
        args = parser.parse_args([*argv, k.option, value])
        assert getattr(args, k.key) == (value if k.kind == "fit" else 0.5), k.key


def test_a_value_changed_in_code_is_written_in_its_keys_format():
    for k in keys.DESIGN_KEYS:
        if k.format:
            assert display.changed_values({k.key: 0.005}) == f"{k.key} = {display.number(0.005, k.format)}"


def test_the_required_keys_are_the_documented_ones_and_refused_by_name_when_missing(lab_toml, shipped_sections):
    from labkit.errors import LabkitError

    # labkit.config's docstring: T, tau and the gear ratio; each Part's arm; Part B's step test (Part A's is the design's)
    required = {s: {k.key for k in keys.SECTIONS[s] if s in k.required_in} for s in ("design", "part_a", "part_b")}
    assert required == {"design": {"sample_time", "tau", "gear_ratio"}, "part_a": {"arm_mm"},
                        "part_b": {"step_file", "arm_mm"}}
    with pytest.raises(LabkitError, match=r"\[design\] missing key 'tau'"):
        config.load_lab(lab_toml(**shipped_sections(design={"tau": None})))


def test_a_declared_key_is_named_with_its_section_and_an_undeclared_one_is_refused():
    assert keys.key_text("part_a", "run_file") == "[part_a] run_file"
    assert [keys.key_text(s, k.key) for s, ks in keys.SECTIONS.items() for k in ks][:1] == ["[design] step_file"]
    with pytest.raises(ValueError, match=r"\[design\] declares no key 'run_file'"):
        keys.key_text("design", "run_file")
    with pytest.raises(ValueError, match="no section"):
        keys.key_text("part_c", "run_file")


def test_the_plant_source_is_named_by_the_declared_design_keys():
    names = config.PlantKeys()
    by_field = {k.field: k.key for k in keys.DESIGN_KEYS}
    assert (names.A, names.B, names.step_file, names.fit) == (
        by_field["A_counts_per_s_per_V"], by_field["B_s"], by_field["step_file"], by_field["fit"])
    assert repr(names.step_file) in names.missing
