"""The book's notebooks are committed clean, read in two renderers, and hold no hand-typed results.

- no outputs, no execution counts;
- every chapter in _toc.yml exists, and every notebook in book/ is a chapter;
- no markdown cell holds a design number typed by hand: every decimal with three or
  more significant figures or three or more decimal places (and every integer of five or
  more digits) must come from an ``{eval}`` role;
- nothing that only the book renders: no glue roles or directives (JupyterLab shows them
  raw), and every ``{eval}`` names a value that a code cell above it assigns;
- code cells that teach: at most 25 lines, and no LaTeX written in a notebook (equations
  come from labkit.display);
- every figure is numbered and captioned in both renderers: the code cell that draws it is followed
  by a Markdown cell that opens with a figure directive without an image (its ``:name:`` and its
  caption; ``book/_ext/cell_figures.py`` puts the cell's image into it in the book), and it is
  referenced from the text;
- JupyterLab collapses the code the book hides: ``metadata.jupyter.source_hidden`` is set exactly
  on the cells tagged to hide or remove their source (``outputs_hidden`` likewise for outputs);
- every numbered chapter starts with the front matter that numbers its equations in
  JupyterLab as the book does.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

from labkit.tools.preflight import toc_pages

ROOT = Path(__file__).resolve().parents[1]
BOOK = ROOT / "book"


def toc_files() -> list[str]:
    """Chapter paths named in _toc.yml (:func:`labkit.tools.preflight.toc_pages`)."""
    return toc_pages(ROOT)


def chapter_numbers() -> dict[str, int]:
    """Notebook name (stem) → chapter number, for the chapters of _toc.yml's numbered parts.

    The root page and the pages of a part that is not numbered (the student's report, which
    book/_ext/handin.py numbers on its own) have none.
    """
    import yaml

    toc = yaml.safe_load((ROOT / "_toc.yml").read_text(encoding="utf-8"))
    parts = toc.get("parts") or [{"numbered": (toc.get("defaults") or {}).get("numbered", False),
                                  "chapters": toc.get("chapters", [])}]
    files = [Path(c["file"]).stem for part in parts if part.get("numbered") for c in part.get("chapters", [])]
    return {stem: i for i, stem in enumerate(files, start=1)}


NOTEBOOKS = sorted(BOOK.glob("*.ipynb"))

#: Chapters whose figures are still captioned by cell metadata (``mystnb: figure``, which JupyterLab
#: neither numbers nor captions) and whose hidden code is not collapsed in JupyterLab: another work
#: package edits them now. Their checks of the figures' form, of the collapsed cells and of the
#: figures in JupyterLab (tests/test_jupyterlab.py) are expected to fail (strict: once a chapter is
#: converted they pass, and the test says to take it out of this set).
NOT_YET_CONVERTED: set[str] = set()
NOT_YET_CONVERTED_REASON = "figures captioned by cell metadata and hidden code not collapsed yet (being edited elsewhere)"


def chapters(paths: list[Path]) -> list:
    """``paths`` as test parameters, those of :data:`NOT_YET_CONVERTED` marked as expected to fail."""
    mark = pytest.mark.xfail(strict=True, raises=AssertionError, reason=NOT_YET_CONVERTED_REASON)
    return [pytest.param(p, id=p.name, marks=[mark] if p.stem in NOT_YET_CONVERTED else []) for p in paths]


def load(path: Path) -> dict:
    return json.loads(path.read_text(encoding="utf-8"))


def markdown_cells(nb: dict) -> list[str]:
    return ["".join(c["source"]) if isinstance(c["source"], list) else c["source"] for c in nb["cells"] if c["cell_type"] == "markdown"]


def code_cells(nb: dict) -> list[str]:
    return ["".join(c["source"]) if isinstance(c["source"], list) else c["source"] for c in nb["cells"] if c["cell_type"] == "code"]


# ------------------------------------------------------------ hand-typed numbers
_GLUE_ROLE = re.compile(r"\{(?:glue(?::[a-z]+)?|eval)\}`[^`]*`")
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


def cells(nb: dict) -> list[tuple[str, str, dict]]:
    """(cell type, source, metadata) of every cell, in order."""
    return [(c["cell_type"], "".join(c["source"]) if isinstance(c["source"], list) else c["source"], c.get("metadata", {}))
            for c in nb["cells"]]


def code_lines(source: str) -> int:
    """Lines of a code cell a student reads: not blank, not only a comment."""
    return sum(1 for line in source.splitlines() if line.strip() and not line.strip().startswith("#"))


_EVAL = re.compile(r"\{eval\}`([^`]+)`")
_ASSIGNED = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*(?:\s*,\s*[A-Za-z_][A-Za-z0-9_]*)*)\s*=[^=]", re.M)
_IMPORTED = re.compile(r"^\s*(?:from\s+\S+\s+)?import\s+(.+)$", re.M)
_LATEX_IN_CODE = re.compile(r"\\(?:frac|left|right|begin|end|cdot|times|sqrt|underbrace|text|mathrm|qquad|quad|[,;!])(?![A-Za-z])")


def defined_names(code: str) -> set[str]:
    """Names a code cell binds outside functions and classes (assignments, imports, loops, ``if`` branches)."""
    import ast

    try:
        tree = ast.parse(code)
    except SyntaxError:  # not Python (a cell magic): fall back to the lines that look like assignments
        names = set()
        for m in _ASSIGNED.finditer(code):
            names |= {n.strip() for n in m.group(1).split(",")}
        return names
    names: set[str] = set()

    def visit(nodes) -> None:
        for node in nodes:
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                names.add(node.name)
                continue
            if isinstance(node, (ast.Import, ast.ImportFrom)):
                names.update((a.asname or a.name).split(".")[0] for a in node.names)
                continue
            targets = {ast.Assign: lambda n: n.targets, ast.AnnAssign: lambda n: [n.target],
                       ast.AugAssign: lambda n: [n.target], ast.For: lambda n: [n.target],
                       ast.With: lambda n: [i.optional_vars for i in n.items if i.optional_vars]}
            for kind, get in targets.items():
                if isinstance(node, kind):
                    for t in get(node):
                        names.update(x.id for x in ast.walk(t) if isinstance(x, ast.Name))
            for field in ("body", "orelse", "finalbody", "handlers"):
                visit(getattr(node, field, []))

    visit(tree.body)
    return names


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_nothing_only_the_book_renders(path):
    """No glue (JupyterLab shows it raw), and every {eval} is bound by a code cell above it."""
    known: set[str] = set()
    for i, (kind, source, _) in enumerate(cells(load(path))):
        if kind == "code":
            known |= defined_names(source)
            continue
        assert "{glue" not in source, f"{path.name}: cell {i} uses glue, which JupyterLab cannot show"
        for expr in _EVAL.findall(source):
            assert expr.split(".")[0] in known, f"{path.name}: cell {i} evaluates {expr!r} before any code cell sets it"


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_code_cells_are_short_and_write_no_latex(path):
    for i, (kind, source, _) in enumerate(cells(load(path))):
        if kind != "code":
            continue
        assert code_lines(source) <= 25, f"{path.name}: code cell {i} has {code_lines(source)} lines (at most 25)"
        latex = _LATEX_IN_CODE.findall(source)
        assert not latex, f"{path.name}: code cell {i} writes LaTeX ({latex}); equations come from labkit.display"


#: A figure directive without an image (``{figure}`` and nothing after it on its line), and its body.
_CELL_FIGURE = re.compile(r"^(?P<fence>`{3,}|:{3,})\{figure\}[ \t]*\n(?P<body>.*?)^(?P=fence)[ \t]*$", re.M | re.S)
_OPTION = re.compile(r"^:(?P<key>[\w-]+):[ \t]*(?P<value>.*)$")


def cell_figure(markdown: str) -> tuple[dict[str, str], str] | None:
    """The options and caption of the figure directive without an image that opens ``markdown``, if any."""
    m = _CELL_FIGURE.match(markdown)
    if m is None:
        return None
    lines = m.group("body").splitlines()
    options = {}
    while lines and _OPTION.match(lines[0]):
        o = _OPTION.match(lines.pop(0))
        options[o.group("key")] = o.group("value").strip()
    caption = "\n".join(lines).strip().split("\n\n")[0]
    return options, caption


def figures(nb: dict) -> dict[str, str]:
    """Every figure of a notebook: name → caption (a figure directive below its cell, or cell metadata)."""
    found = {}
    for kind, source, meta in cells(nb):
        figure = meta.get("mystnb", {}).get("figure", {})
        if kind == "code" and figure:
            found[figure.get("name", "")] = figure.get("caption", "")
        parsed = cell_figure(source) if kind == "markdown" else None
        if parsed:
            found[parsed[0].get("name", "")] = parsed[1]
    return found


@pytest.mark.parametrize(("markdown", "expected"), [
    ("```{figure}\n:name: fig-a\n\nThe caption, $x$.\n\nA legend.\n```", ({"name": "fig-a"}, "The caption, $x$.")),
    (":::{figure}\n:name: fig-b\nTwo\nlines.\n:::\nText after.", ({"name": "fig-b"}, "Two\nlines.")),
    ("```{figure} path/to.png\n:name: fig-c\nA file.\n```", None),
    ("Text first.\n```{figure}\n:name: fig-d\nLate.\n```", None),
])
def test_the_figure_directive_reader(markdown, expected):
    assert cell_figure(markdown) == expected


def draws_a_figure(source: str) -> bool:
    return "display.figure(" in source


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_every_figure_is_named_captioned_and_referenced(path):
    nb = load(path)
    text = "\n".join(markdown_cells(nb))
    found = figures(nb)
    assert len(found) == sum(1 for kind, source, _ in cells(nb) if kind == "code" and draws_a_figure(source)), (
        f"{path.name}: not every cell that draws a figure has one name and caption (or a figure has no cell)")
    for name, caption in found.items():
        assert name, f"{path.name}: a figure has no name"
        assert caption.strip(), f"{path.name}: figure {name!r} has no caption"
        assert f"{{numref}}`{name}`" in text, f"{path.name}: figure {name!r} is never referenced"


@pytest.mark.parametrize("path", chapters(NOTEBOOKS))
def test_figures_are_numbered_and_captioned_by_the_markdown_cell_below_them(path):
    """jupyterlab-myst numbers figure directives in Markdown and resolves {numref} to them, not cell outputs."""
    all_cells = cells(load(path))
    for i, (kind, source, meta) in enumerate(all_cells):
        if kind == "code" and draws_a_figure(source):
            assert not meta.get("mystnb", {}).get("figure"), (
                f"{path.name}: cell {i} is captioned by cell metadata, which JupyterLab does not show; "
                f"move its caption into a figure directive in the Markdown cell below it")
            below = all_cells[i + 1] if i + 1 < len(all_cells) else ("none", "", {})
            assert below[0] == "markdown" and cell_figure(below[1]), (
                f"{path.name}: the cell after figure cell {i} must be Markdown opening with a figure "
                f"directive without an image (```{{figure}} / :name: ... / caption / ```)")
        if kind == "markdown" and re.search(r"^(`{3,}|:{3,})\{figure\}[ \t]*$", source, re.M):
            above = all_cells[i - 1] if i > 0 else ("none", "", {})
            assert cell_figure(source) and above[0] == "code" and draws_a_figure(above[1]), (
                f"{path.name}: cell {i} has a figure directive without an image: it must open the cell, "
                f"right below the code cell that draws the figure")


#: The book's tags that hide a code cell's source, or its output (myst-nb), and so JupyterLab collapses them.
HIDES_SOURCE = {"hide-input", "remove-input", "hide-cell", "remove-cell"}
HIDES_OUTPUT = {"hide-output", "remove-output", "hide-cell", "remove-cell"}


@pytest.mark.parametrize("path", chapters(NOTEBOOKS))
def test_jupyterlab_collapses_the_code_the_book_hides(path):
    """A cell whose source (or output) the book hides or removes is collapsed in JupyterLab, and no other."""
    for i, (kind, _, meta) in enumerate(cells(load(path))):
        if kind != "code":
            continue
        tags = set(meta.get("tags", []))
        shown = meta.get("jupyter", {})
        assert bool(shown.get("source_hidden")) == bool(tags & HIDES_SOURCE), (
            f"{path.name}: code cell {i} (tags {sorted(tags)}) needs metadata.jupyter.source_hidden: "
            f"{str(bool(tags & HIDES_SOURCE)).lower()}")
        assert bool(shown.get("outputs_hidden")) == bool(tags & HIDES_OUTPUT), (
            f"{path.name}: code cell {i} (tags {sorted(tags)}) needs metadata.jupyter.outputs_hidden: "
            f"{str(bool(tags & HIDES_OUTPUT)).lower()}")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_numbered_chapters_number_their_equations_in_jupyterlab_as_in_the_book(path):
    number = chapter_numbers().get(path.stem, 0)  # the root page and the report are unnumbered
    first = next(source for kind, source, _ in cells(load(path)) if kind == "markdown")
    front = re.match(r"---\s*\nnumbering:\s*\n\s+enumerator:\s*\"(\d+)\.%s\"\s*\n---\s*\n", first)
    if number == 0:
        assert front is None, f"{path.name}: the page is not a numbered chapter; it needs no front matter"
    else:
        assert front and int(front.group(1)) == number, (
            f"{path.name}: the first cell must start with front matter numbering: enumerator: \"{number}.%s\"")


_DOC = re.compile(r"\{doc\}`([^`]*)`")


@pytest.mark.parametrize("path", NOTEBOOKS, ids=lambda p: p.name)
def test_links_to_chapters_say_which_chapter_in_both_renderers(path):
    """A bare {doc} shows the page's title in the book but its file name in JupyterLab: give the text,
    and let "chapter N" be the chapter's number in _toc.yml."""
    chapters = chapter_numbers()
    # the root page is "the introduction", a chapter "chapter N"; a page outside the numbered parts
    # (the student's report) has no number, so its link says what it is ("your report")
    numbers = {Path(f).stem: chapters.get(Path(f).stem) for f in toc_files()} | {Path(toc_files()[0]).stem: 0}
    for i, md in enumerate(markdown_cells(load(path))):
        for role in _DOC.findall(md):
            m = re.fullmatch(r"(.+?)\s*<([^>]+)>", role)
            assert m, f"{path.name}: cell {i}: {{doc}}`{role}` has no link text; write {{doc}}`chapter N <{role}>`"
            text, target = m.group(1), m.group(2)
            assert target in numbers, f"{path.name}: cell {i}: {{doc}} to {target!r}, which is not in _toc.yml"
            n = re.fullmatch(r"[Cc]hapter (\d+)", text)
            if n:
                assert int(n.group(1)) == numbers[target], f"{path.name}: cell {i}: {text!r} links to {target}"
            elif numbers[target] is not None:
                assert numbers[target] == 0 and text.lower() == "the introduction", (
                    f"{path.name}: cell {i}: link text {text!r} (expected 'chapter {numbers[target]}')")
            else:
                assert not re.search(r"\bchapter\b", text, re.I), (
                    f"{path.name}: cell {i}: {target} is not a numbered chapter; link text {text!r}")


def test_toc_and_book_folder_agree():
    files = toc_files()
    assert files, "_toc.yml names no chapters"
    for f in files:
        assert (ROOT / f"{f}.ipynb").is_file() or (ROOT / f).is_file(), f"_toc.yml names {f}, which does not exist"
    named = {Path(f).stem for f in files}
    for nb in NOTEBOOKS:
        assert nb.stem in named, f"{nb.name} is not in _toc.yml (only_build_toc_files would skip it)"
