"""The book's notebooks are committed clean, and their text holds no hand-typed results.

- no outputs, no execution counts;
- every chapter in _toc.yml exists, and every notebook in book/ is a chapter;
- no markdown cell holds a design number typed by hand: every decimal with three or
  more significant figures or three or more decimal places (and every integer of five or
  more digits) must come from a glue role;
- glue is never taken from another page (``other.ipynb::key``: equations and figures
  would silently not render), and every glued key is glued by the page itself;
- every glued figure has a name and a caption and is referenced from the text.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"


def toc_files() -> list[str]:
    """Chapter paths named in _toc.yml (read as text: no YAML dependency needed)."""
    text = (ROOT / "_toc.yml").read_text(encoding="utf-8")
    return re.findall(r"^\s*(?:-\s*)?(?:root|file):\s*(\S+)\s*$", text, flags=re.M)


NOTEBOOKS = sorted(BOOK.glob("*.ipynb"))


def load(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def markdown_cells(nb: dict) -> list[str]:
    return ["".join(c["source"]) if isinstance(c["source"], list) else c["source"] for c in nb["cells"] if c["cell_type"] == "markdown"]


def code_cells(nb: dict) -> list[str]:
    return ["".join(c["source"]) if isinstance(c["source"], list) else c["source"] for c in nb["cells"] if c["cell_type"] == "code"]


# ------------------------------------------------------------ hand-typed numbers
_GLUE_ROLE = re.compile(r"\{glue(?::[a-z]+)?\}`[^`]*`")
_REF_ROLE = re.compile(r"\{(?:numref|ref|eq|doc|download|term|prf:ref|exercise|solution)\}`[^`]*`")
_GLUE_DIRECTIVE = re.compile(r"^\s*(`{3,}|:{3,})\{glue(?::[a-z]+)?\}.*$", re.M)
_DIRECTIVE_OPTION = re.compile(r"^\s*:(?:name|label|width|height|figwidth|align|format|class|label|nowrap)\s*:.*$", re.M)
_DECIMAL = re.compile(r"(?<![\w.])(\d+\.\d+|\.\d+)(?:[eE][+-]?\d+)?(?!\w)(?!\.\d)")
_BIG_INT = re.compile(r"(?<![\w.,])\d{5,}(?![\w.])")


def significant_figures(number: str) -> int:
    """Significant figures of a decimal written out: leading zeros do not count, trailing ones do."""
    mantissa = re.split(r"[eE]", number)[0]
    return len(mantissa.replace(".", "").lstrip("0"))


def hand_typed_numbers(markdown: str) -> list[str]:
    """Numbers in a markdown cell that look like design results typed by hand."""
    text = _GLUE_ROLE.sub(" ", markdown)
    text = _REF_ROLE.sub(" ", text)
    text = _GLUE_DIRECTIVE.sub(" ", text)
    text = _DIRECTIVE_OPTION.sub(" ", text)
    found = [
        m.group(0)
        for m in _DECIMAL.finditer(text)
        if significant_figures(m.group(1)) >= 3 or len(m.group(1).split(".")[1]) >= 3
    ]
    found += _BIG_INT.findall(text)
    return found


@pytest.mark.parametrize(
    ("markdown", "expected"),
    [
        ("The gain is K = 111.39.", ["111.39"]),
        ("The pole $z_p = 0.82273$ sits inside.", ["0.82273"]),
        ("A is 11670 counts/s/V", ["11670"]),
        ("a gear of 38.4", ["38.4"]),
        ("The gain is {glue:text}`K:.2f`.", []),
        ("```{glue:math} eq_gc\n:label: eq-gc\n```", []),
        ("half a second, 0.5 s, 24 V, 8192 counts, 2.5 ms, 445 mm", []),
        ("see {numref}`fig-step-1.25`", []),
        ("a leading-zero 0.041 s time constant, T = 0.008 s", ["0.041", "0.008"]),
        ("a 2.5 ms step and 0.25 of it", []),
    ],
)
def test_the_hand_typed_number_detector(markdown, expected):
    assert hand_typed_numbers(markdown) == expected


def test_there_are_notebooks():
    assert NOTEBOOKS, "no notebooks in book/"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_outputs_and_no_execution_counts(path):
    nb = load(path)
    for i, cell in enumerate(nb["cells"]):
        if cell["cell_type"] != "code":
            continue
        assert cell.get("outputs") == [], f"{path.name}: cell {i} has outputs"
        assert cell.get("execution_count") is None, f"{path.name}: cell {i} has an execution count"
    assert nb["metadata"].get("kernelspec", {}).get("name") == "python3", f"{path.name}: kernel is not python3"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_no_design_number_typed_by_hand(path):
    for i, md in enumerate(markdown_cells(load(path))):
        found = hand_typed_numbers(md)
        assert not found, f"{path.name}: markdown cell {i} types {found} by hand; glue them from the computation"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_glue_comes_from_the_same_page(path):
    nb = load(path)
    code = "\n".join(code_cells(nb))
    for i, md in enumerate(markdown_cells(nb)):
        keys = [m.group(1) for m in re.finditer(r"\{glue(?::[a-z]+)?\}`([^`:]+(?:::[^`:]+)?)[^`]*`", md)]
        keys += re.findall(r"^\s*(?:`{3,}|:{3,})\{glue(?::[a-z]+)?\}\s+(\S+)\s*$", md, flags=re.M)
        for key in keys:
            assert "::" not in key, f"{path.name}: cell {i} glues {key!r} from another page"
            assert re.search(r"""["']""" + re.escape(key) + r"""["']""", code), (
                f"{path.name}: cell {i} uses glue key {key!r} that no code cell of this page glues"
            )


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_figure_is_named_captioned_and_referenced(path):
    mds = markdown_cells(load(path))
    text = "\n".join(mds)
    for block in re.finditer(r"^(`{3,}|:{3,})\{glue:figure\}\s+(\S+)\s*\n(.*?)^\1\s*$", text, flags=re.M | re.S):
        key, body = block.group(2), block.group(3)
        name = re.search(r"^\s*:name:\s*(\S+)\s*$", body, flags=re.M)
        assert name, f"{path.name}: figure {key!r} has no :name:"
        caption = [ln for ln in body.splitlines() if ln.strip() and not ln.strip().startswith(":")]
        assert caption, f"{path.name}: figure {key!r} has no caption"
        assert f"{{numref}}`{name.group(1)}`" in text or re.search(r"\{numref\}`[^`]*<" + re.escape(name.group(1)) + ">`", text), (
            f"{path.name}: figure {name.group(1)!r} is never referenced from the text"
        )


def test_toc_and_book_folder_agree():
    files = toc_files()
    assert files, "_toc.yml names no chapters"
    for f in files:
        assert (ROOT / f"{f}.ipynb").is_file() or (ROOT / f).is_file(), f"_toc.yml names {f}, which does not exist"
    named = {Path(f).stem for f in files}
    for nb in NOTEBOOKS:
        assert nb.stem in named, f"{nb.name} is not in _toc.yml (only_build_toc_files would skip it)"
