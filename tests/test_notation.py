"""One symbol per meaning, book-wide: the symbols of ISSUE 15's notation table, checked in every chapter's Markdown.

| meaning | symbol |
|---|---|
| encoder counts per revolution (8192) | C |
| gear ratio (38.4) | N |
| plant gain of Gv(z) | g |
| PWM units per volt (128/24) | k_pwm |
| the ZOH's numerator terms | n1, n0 (z1 = n0/n1) |
| Jury's test polynomial | z² + α1 z + α0 |
| chapter 3's (zp + z1)/(1 + z1) | γ |
| the locus circle's radius | R |
| PWM command | p(k) |
| the outer loop's gain per unit K, 2 b0 T/N (k is the sample index) | κ |
| 1 − zp and √(1 − (1 − zp)/(1 + z1)) in chapter 10 (d is a disturbance, s the Laplace variable) | h, ρ |

Each rule is a pattern that writes the old symbol for one of these meanings; none may appear in a
chapter's Markdown. Chapters that another work package is still converting are expected to fail
for the rules they still break (:data:`NOT_YET`, strict: once a chapter passes, take it out).
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

BOOK = Path(__file__).resolve().parents[1] / "book"
NOTEBOOKS = sorted(BOOK.glob("*.ipynb"))

#: rule → (what it catches, pattern over a chapter's Markdown)
RULES = {
    "N is the gear ratio, not counts": (r"\$N\$\s*=\s*\{eval\}`scale\.counts_per_rev`|2\\pi\s*/\s*N\b|\\frac\{2\\pi(?: A)?\}\{N\}"),
    "C is counts per revolution": (r"counts per revolution[^.]*\$(?!C\$)[A-Za-z]\$"),
    "g is the plant gain, not PWM per volt": (r"\$g\s*=\s*128\s*/\s*24\$|\bg\b\s*=\s*128/24"),
    "Jury's polynomial is z² + α1 z + α0": (r"(?<![A-Za-z])a_0\b|z\^2 \+ a_1 z"),
    "γ, not c, is (zp + z1)/(1 + z1)": (r"\$c\s*=\s*\(z_p"),
    "the ZOH terms are n1, n0": (r"\bp\s*=\s*x\s*-\s*1\s*\+|\bq\s*=\s*1\s*-\s*e\^\{-x\}|z_1\s*=\s*q/p"),
    "R is the locus circle's radius": (r"\|z \+ z_1\| = r\b|\br = \\sqrt\{\(1 \+ z_1\)"),
    "p(k) is the PWM command": (r"\\text\{PWM\}\(k\)"),
    "κ, not k, is the outer loop's gain per unit K": (r"\$k\s*=\s*\\?\{?(?:\\frac\{)?2\s*\\?,?\s*b_0|K\\?,?\s*k\b(?!_)|\bk\\,K\b"),
    "h and ρ, not d and s, in the breakaway point's closed form": (r"\$d = 1 - z_p\$|\$s = \\sqrt"),
}

#: (chapter, rule) pairs still broken by chapters another work package is converting.
NOT_YET: set[tuple[str, str]] = set()


def markdown(path: Path) -> str:
    nb = json.loads(path.read_text(encoding="utf-8"))
    return "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")


def _cases() -> list:
    mark = pytest.mark.xfail(strict=True, raises=AssertionError, reason="being converted by another work package")
    return [pytest.param(p, rule, id=f"{p.stem}-{rule}", marks=[mark] if (p.stem, rule) in NOT_YET else [])
            for p in NOTEBOOKS for rule in RULES]


@pytest.mark.parametrize(("text", "rule"), [
    ("one count is $2\\pi/N$ rad, with $N$ = {eval}`scale.counts_per_rev`", "N is the gear ratio, not counts"),
    ("a whole number of PWM units, $p(k)$, with $g = 128/24$ units per volt", "g is the plant gain, not PWM per volt"),
    ("A second-order polynomial $z^2 + a_1 z + a_0$ has", "Jury's polynomial is z² + α1 z + α0"),
    ("with $c = (z_p + z_1)/(1 + z_1)$ the response", "γ, not c, is (zp + z1)/(1 + z1)"),
    ("a = e^{-x}, \\qquad p = x - 1 + e^{-x}", "the ZOH terms are n1, n0"),
    ("|z + z_1| = r, \\qquad r = \\sqrt{(1 + z_1)\\,(z_p + z_1)}", "R is the locus circle's radius"),
    ("\\text{PWM}(k) = \\operatorname{clip}", "p(k) is the PWM command"),
    ("with $k = 2 b_0 T/N$ the gain", "κ, not k, is the outer loop's gain per unit K"),
    ("Write $d = 1 - z_p$ and $s = \\sqrt{1 - d/(1 + z_1)}$", "h and ρ, not d and s, in the breakaway point's closed form"),
])
def test_each_rule_catches_the_old_symbol(text, rule):
    assert re.search(RULES[rule], text)
    others = [r for r in RULES if r != rule and re.search(RULES[r], text)]
    assert not others, others


@pytest.mark.parametrize(("path", "rule"), _cases())
def test_one_symbol_per_meaning(path, rule):
    found = [m.group(0) for m in re.finditer(RULES[rule], markdown(path))]
    assert not found, f"{path.name}: {rule}: {found[:3]}"


def test_the_introduction_defines_the_symbols():
    intro = markdown(BOOK / "00_intro.ipynb")
    for symbol in ("$C$", "$N$", "$k_{\\mathrm{pwm}}$", "$T$", "$\\Delta t$", "$\\tau$", "$g$", "$K$",
                   "$\\varepsilon$", "$m$, $p$", "$r$, $y$"):
        assert f"| {symbol}" in intro, symbol


def test_the_reading_list_names_every_chapter_in_order():
    """Item N of the introduction's list is chapter N, for every chapter of _toc.yml."""
    from test_notebooks_clean import chapter_numbers

    chapters = sorted(chapter_numbers(), key=chapter_numbers().get)   # the numbered chapters, in order
    items = re.findall(r"^(\d+)\. \{doc\}`Chapter (\d+) <([^>]+)>`", markdown(BOOK / "00_intro.ipynb"), re.M)
    assert [(int(n), int(c), target) for n, c, target in items] == [(i, i, t) for i, t in enumerate(chapters, 1)]
