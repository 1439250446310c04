"""The chapters for labs at other stages and of other shapes, executed as nbmake and the book do.

Three labs of a student's own, made from the shipped files:

- *before the session*: the runs are named but not recorded yet. Chapters 6 and 7 must run
  clean, name each missing run and its arm, give the five numbers to type into the rig, and
  show the design's prediction (a figure and the step measures of the linear simulation and
  the virtual rig);
- *a plant read off another arm*: A and B as read off the 335 mm arm's step test, with Part A
  run on the 445 mm arm. Chapters 1 and 6 must say which arm the design plant belongs to;
- *another controller*: a design at other T and τ whose Part B run was made with the shipped design
  (at its 8 ms) and whose Part A run is not recorded. Chapter 7 must say that its plants are
  discretised at the run's T, which run is missing, and which controller each comparison runs.

Each chapter is executed with nbclient (as nbmake runs it) under ``LABKIT_CONFIG``, and its
Markdown is read with every ``{eval}`` replaced by the value the kernel holds, as the book and
JupyterLab render it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path

import pytest

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("stages")]

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"
EVAL = re.compile(r"\{eval\}`([^`]*)`")
#: What the probe writes for a marker of labkit.display.only that shows its cell, and one that hides it.
SHOWN, HIDDEN = "<shown>", "<hidden>"


#: Each chapter executed for a lab, once per session (test_chapters_design executes chapter 1 for given_335 too).
_EXECUTED: dict[tuple[str, str, str], tuple[str, list[dict]]] = {}


def execute(chapter: str, lab: Path, monkeypatch) -> tuple[str, list[dict]]:
    """(the chapter's Markdown with its {eval}s rendered, each code cell's metadata and outputs).

    A chapter is executed once per lab file (its path and its text) in a session; the callers only read what
    it gives.
    """
    key = (chapter, str(lab), lab.read_text(encoding="utf-8"))
    if key not in _EXECUTED:
        _EXECUTED[key] = _execute(chapter, lab, monkeypatch)
    return _EXECUTED[key]


def _execute(chapter: str, lab: Path, monkeypatch) -> tuple[str, list[dict]]:
    import nbclient
    import nbformat

    monkeypatch.setenv("LABKIT_CONFIG", str(lab))
    nb = nbformat.read(ROOT / "book" / f"{chapter}.ipynb", as_version=4)
    names = sorted({n for c in nb.cells if c.cell_type == "markdown" for n in EVAL.findall(c.source)})
    # a marker of labkit.display.only shows nothing, and hides its cell when it says so
    probe = ("import json as _json\nprint(_json.dumps({_n: (lambda _v: (SHOWN if _v.show else HIDDEN) if type(_v).__name__ "
             "== 'Marker' else _v._repr_markdown_() if hasattr(_v, '_repr_markdown_') else str(_v))(eval(_n)) "
             f"for _n in {names!r}}}))").replace("SHOWN", repr(SHOWN)).replace("HIDDEN", repr(HIDDEN))
    nb.cells.append(nbformat.v4.new_code_cell(probe))
    nbclient.NotebookClient(nb, timeout=600, allow_errors=True,
                            resources={"metadata": {"path": str(ROOT / "book")}}).execute()
    errors = [f"{o.ename}: {o.evalue}" for c in nb.cells for o in c.get("outputs", []) if o.output_type == "error"]
    assert not errors, f"{chapter}: {errors}"
    values = json.loads(nb.cells[-1].outputs[0]["text"])
    shown = [c for c in nb.cells if c.cell_type == "markdown" and not (
        EVAL.match(c.source.lstrip()) and values[EVAL.match(c.source.lstrip()).group(1)] == HIDDEN)]
    for c in shown:   # a value the page shows (a hidden cell's are not shown)
        for name in EVAL.findall(c.source):
            value = values[name]
            assert value == SHOWN or value.strip() and value.strip() not in ("None", "nan"), \
                f"{chapter}: {{eval}}`{name}` shows {value!r}"
    text = "\n\n".join(EVAL.sub(lambda m: "" if values[m.group(1)] == SHOWN else values[m.group(1)], c.source)
                         for c in shown)
    cells = nb.cells[:-1]
    return text, [{"metadata": c.metadata, "outputs": c.outputs, "figure": _figure_name(cells, i)}
                  for i, c in enumerate(cells) if c.cell_type == "code"]


_FIGURE = re.compile(r"\A\s*(`{3,}|:{3,})\{figure\}\s*\n\s*:name:\s*(\S+)")


def _figure_name(cells: list, i: int) -> str | None:
    """The figure a code cell draws: the name of the caption-only figure directive in the Markdown cell below it."""
    below = cells[i + 1] if i + 1 < len(cells) else None
    match = _FIGURE.match(below.source) if below is not None and below.cell_type == "markdown" else None
    return match.group(2) if match else None


def output_text(cells: list[dict]) -> str:
    out = []
    for c in cells:
        for o in c["outputs"]:
            data = o.get("data", {})
            out.append(data.get("text/markdown") or data.get("text/latex") or o.get("text", ""))
    return "\n".join(out)


def figure_outputs(cells: list[dict], name: str) -> list[dict]:
    (cell,) = [c for c in cells if c["figure"] == name]
    return cell["outputs"]


@pytest.fixture(scope="module")
def before(tmp_path_factory) -> Path:
    from labkit.config import lab_text

    folder = tmp_path_factory.mktemp("before")
    path = folder / "lab.toml"
    path.write_text(lab_text(
        design={"step_file": DATA / "ROT445.M", "sample_time": 0.005, "tau": 0.035, "gear_ratio": 38.4},
        part_a={"run_file": "A_MINE.M", "arm_mm": 445},
        part_b={"run_file": "B_MINE.M", "step_file": DATA / "ROT335.M", "arm_mm": 335}),
        encoding="utf-8")  # lab_text: the lab_toml fixture is the test's, not the module's
    return path


@pytest.mark.parametrize(("chapter", "part", "figure"), [("06_part_a", "part_a", "fig-overlay"),
                                                         ("07_part_b", "part_b", "fig-overlay-b")])
def test_before_the_session_the_part_chapters_show_the_prediction(before, monkeypatch, chapter, part, figure):
    from labkit import display
    from labkit.lab import Lab

    lab = Lab.load(before)
    p = getattr(lab, part)
    assert not p.recorded
    text, cells = execute(chapter, before, monkeypatch)
    shown = text + "\n" + output_text(cells)
    assert not re.search(r"\b(Traceback|Error)\b", shown)
    # the missing run, on its arm: named, and not found
    assert p.config.run_file.name in text and "no such file is found" in " ".join(text.split())
    # no verdict on a run that is not there, and no sentence for a recorded run
    assert not re.search(r"[Tt]he run was (not )?made with this design|For this run", text)
    assert str(display.number(p.arm_mm, "arm")) in text
    # what to type into the rig: the five numbers, in the book's formats (K, not 2K)
    r = lab.rig_inputs
    typed = [display.number(x, kind).bare for x, kind in ((r.a1, "a1"), (r.a2, "a2"), (r.c0, "c0"), (r.c1, "c1"),
                                                          (r.K, "K"))]
    tables = output_text(cells)
    assert all(t in shown for t in typed), typed  # a sentence or a table: chapter 5's table is not printed again
    # the prediction: its figure, and the step measures of the linear simulation and the virtual rig
    assert any("image/png" in o.get("data", {}) for o in figure_outputs(cells, figure))
    steps = p.prediction.steps
    rise = display.time_cell(steps.virtual[0].rise_time_s)
    assert "prediction" in tables and f"| {rise.bare} |" in tables
    assert len(steps.linear) == len(steps.virtual) == 5


def _sentences(text: str) -> list[str]:
    return [s for s in re.split(r"(?<=[.:;])\s+", " ".join(text.split())) if s]


@pytest.mark.parametrize("chapter", ["01_curve_fit", "06_part_a"])
def test_a_plant_read_off_another_arm_is_said_to_belong_to_it(given_335, monkeypatch, chapter):
    text, _ = execute(chapter, given_335, monkeypatch)
    sentences = _sentences(text)
    design = [s for s in sentences if "design" in s and "335 mm arm" in s]
    assert design, f"{chapter}: no sentence gives the design's arm, 335 mm"
    assert any("445 mm" in s and "Part A" in s for s in sentences), f"{chapter}: Part A's other arm is not named"
    assert not any("design plant" in s and "445 mm" in s and "335" not in s for s in sentences)


@pytest.fixture(scope="module")
def other_controller(tmp_path_factory) -> Path:
    """A design at T = 10 ms and τ = 60 ms whose Part B run is the shipped one (logged at 8 ms, with the
    shipped design's law), and whose Part A run is not recorded yet."""
    from labkit.config import lab_text

    path = tmp_path_factory.mktemp("other") / "lab.toml"
    path.write_text(lab_text(
        design={"step_file": DATA / "ROT445.M", "sample_time": 0.010, "tau": 0.060, "gear_ratio": 38.4},
        part_a={"run_file": "A_MINE.M", "arm_mm": 445},
        part_b={"run_file": DATA / "B_VIRTUAL.M", "step_file": DATA / "ROT335.M", "arm_mm": 335}),
        encoding="utf-8")
    return path


def test_a_part_b_run_of_another_law_and_rate_is_simulated_at_its_own_and_said_so(other_controller, monkeypatch):
    """Chapter 7 discretises Part B's plants at the run's T and says that it is not the design's; the arm
    comparison says which run is missing, and that its predictions run the design while the loops after
    them run the law identified from the run."""
    from labkit import display
    from labkit.lab import Lab

    lab = Lab.load(other_controller)
    b = lab.part_b
    assert b.recorded and not lab.part_a.recorded and b.controller != lab.controller
    run_T, design_T = (str(display.number(t, "T")) for t in (b.T_s, lab.T_s))
    assert run_T != design_T
    text, _ = execute("07_part_b", other_controller, monkeypatch)
    sentences = _sentences(text)
    assert any("B_VIRTUAL.M was logged at " + run_T in s and design_T in s and "discretised" in s for s in sentences)
    assert any(s.startswith("Part A's run is not recorded, so the table sets the virtual rig's predictions")
               for s in sentences)
    assert not re.search(r"[Uu]ntil both runs", text)
    assert re.search(r"predictions above run this design's controller[^.]*identified from B_VIRTUAL\.M", " ".join(text.split()))
