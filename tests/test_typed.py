"""As typed into the rig (labkit.units.typed): one rule, the same digits in the checklist, the display,
the command line and the virtual rig.

A person typing a number with d decimals rounds the number as it is written, halves away from zero:
0.123455 is typed 0.12346 (its binary value lies just below the half, so round() gives 0.12345).
The values here end in 5 at the first dropped decimal, built as decimal strings: the typed digits are
then known without rounding anything (the kept digits, the last one raised by one).
"""

from __future__ import annotations

import re
from decimal import Decimal
from types import SimpleNamespace

import pytest
from hypothesis import given
from hypothesis import strategies as st

from labkit import display
from labkit.checklist import TypedNumber
from labkit.cli import _K_text, _law_text
from labkit.display.numbers import MINUS
from labkit.law import RigController
from labkit.rig import round_controller
from labkit.units import RIG_GAIN_FACTOR, TYPED_DECIMALS, typed

COEFFICIENTS = ("a1", "a2", "c0", "c1")


@st.composite
def halves(draw, kind: str | None = None):
    """(kind, the value as a decimal string ending in 5 one place past the typed decimals, the typed digits)."""
    kind = kind or draw(st.sampled_from(sorted(TYPED_DECIMALS)))
    d = TYPED_DECIMALS[kind]
    # from 10^-3 (coefficients) and 10^-2 (K) on the display writes fixed decimals, below it powers of
    # ten; at most 11 figures, so that the float's shortest form is the string itself
    coefficient = kind in COEFFICIENTS
    n = draw(st.integers(min_value=100, max_value=10**9) if coefficient else st.integers(min_value=1, max_value=10**8))
    sign = draw(st.sampled_from(("", "-"))) if coefficient else ""  # K is positive
    written = Decimal(f"{sign}{n}5").scaleb(-(d + 1))
    expected = Decimal(f"{sign}{n + 1}").scaleb(-d)  # the half raised away from zero
    return kind, str(written), f"{expected:.{d}f}"


def _plain(text: str) -> str:
    return text.replace(MINUS, "-")


def _cli_numbers(line: str) -> list[str]:
    """The signed coefficients of the command line's difference equation (``m(k) = 0.91218 m(k-1) - 0.35263 e(k-1)``)."""
    return ["".join(t) for t in re.findall(r"(-?) ?(\d+\.\d+) [me]\(k", _plain(line).split("=", 1)[1])]


def _checklist(**values: float) -> tuple[TypedNumber, ...]:
    """The checklist's five typed numbers for these values (0.5 for the others)."""
    return tuple(TypedNumber(name=n, value=values.get(n, 0.5)) for n in TYPED_DECIMALS)


@given(halves())
def test_typed_raises_a_half_away_from_zero(case):
    kind, written, expected = case
    x = float(written)
    assert Decimal(repr(x)) == Decimal(written)  # the number as written is the half
    assert f"{typed(x, kind):.{TYPED_DECIMALS[kind]}f}" == expected
    assert typed(typed(x, kind), kind) == typed(x, kind) == float(expected)  # what is typed is typed again unchanged


@given(halves())
def test_the_checklist_and_the_display_write_the_digits_typed(case):
    kind, written, expected = case
    x = float(written)
    numbers = _checklist(**{kind: x})
    (number,) = (t for t in numbers if t.name == kind)
    assert f"{number.typed:.{number.decimals}f}" == expected  # the checklist's number
    assert _plain(getattr(display.typed_numbers(SimpleNamespace(typed=numbers)), kind).bare) == expected  # chapter 11
    assert _plain(display.number(x, kind).bare) == expected  # the book's format of the kind


@given(st.data())
def test_the_command_line_prints_the_digits_typed(data):
    cases = [data.draw(halves(kind=k)) for k in TYPED_DECIMALS]
    values = [float(written) for _, written, _ in cases]
    assert _cli_numbers(_law_text(*values[:4])) == [expected for _, _, expected in cases[:4]]
    K_typed = cases[4][2]
    assert _K_text(values[4]).startswith(f"Type K = {K_typed} into the rig")
    assert _K_text(values[4]).endswith(f"2K = {2 * Decimal(K_typed)}).")  # the rig doubles the K typed


@given(st.data())
def test_the_virtual_rig_runs_the_digits_typed(data):
    cases = [data.draw(halves(kind=k)) for k in TYPED_DECIMALS]
    a1, a2, c0, c1, K = (float(written) for _, written, _ in cases)
    held = round_controller(RigController(a1=a1, a2=a2, c0=c0, c1=c1, two_K=RIG_GAIN_FACTOR * K))
    for name, (_, _, expected) in zip(COEFFICIENTS, cases):
        assert getattr(held, name) == float(expected), name
    assert held.two_K == RIG_GAIN_FACTOR * float(cases[4][2])  # 2K formed from the K typed


@pytest.mark.parametrize(("x", "kind", "expected"), [(0.123455, "c0", "0.12346"), (-0.123455, "c1", "-0.12346"),
                                                     (111.395, "K", "111.40")])
def test_a_number_is_typed_as_a_person_rounds_it(x, kind, expected):
    # the binary values lie just below the halves: round() gives 0.12345, -0.12345 and 111.39
    assert abs(round(x, TYPED_DECIMALS[kind])) < abs(float(expected))
    assert Decimal(repr(typed(x, kind))) == Decimal(expected)
    (number,) = (t for t in _checklist(**{kind: x}) if t.name == kind)
    assert f"{number.typed:.{number.decimals}f}" == expected
    assert _plain(display.number(x, kind).bare) == expected
    given = {"a1": 0.5, "a2": 0.5, "c0": 0.5, "c1": -0.4, "two_K": 2.0}
    given.update({"two_K": RIG_GAIN_FACTOR * x} if kind == "K" else {kind: x})
    held = round_controller(RigController(**given))
    assert (held.two_K / RIG_GAIN_FACTOR if kind == "K" else getattr(held, kind)) == float(expected)


def test_the_decimals_are_the_rigs():
    # the rig takes the coefficients with five decimals and K with two (the report types 0.36410 and 111.39)
    assert dict(TYPED_DECIMALS) == {"a1": 5, "a2": 5, "c0": 5, "c1": 5, "K": 2}
    assert typed(float("inf"), "K") == float("inf") and str(typed(-0.000004, "c0")) == "0.0"  # no negative zero
