"""Chapter 9 (your own lab) documents every lab.toml key, and its exercises show what they ask about."""

from __future__ import annotations

import json
import re
from pathlib import Path

from labkit import keys
from test_notebooks_clean import figures

NOTEBOOK = Path(__file__).resolve().parents[1] / "book" / "09_your_lab.ipynb"


def _markdown() -> str:
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    return "\n".join("".join(c["source"]) for c in nb["cells"] if c["cell_type"] == "markdown")


def _block(text: str, directive: str, label: str) -> str:
    """The body of ```{exercise} ... :label: label``` or ````{solution} label````."""
    if directive == "exercise":
        m = re.search(r"```\{exercise\}[^\n]*\n:label: " + label + r"\n(.*?)\n```", text, flags=re.S)
    else:
        m = re.search(r"````\{solution\} " + label + r"\n(.*?)\n````", text, flags=re.S)
    assert m, f"no {directive} {label}"
    return m.group(1)


def test_the_keys_table_names_every_key_the_lab_file_takes():
    text = _markdown()
    table = text[text.index("| section | key |"):]
    table = table[:table.index("\n\n")]
    for key in {k.key for k in (*keys.DESIGN_KEYS, *keys.PART_KEYS)}:
        assert f"`{key}`" in table, key
    for section in set(keys.SECTIONS) - {"student"}:  # the sections every lab file has
        assert f"`[{section}]`" in table, section


def test_each_exercise_solution_shows_the_numbers_its_question_names():
    text = _markdown()
    asked = {"ex-tau": ("zp", "c0", "K", "cl_tau"), "ex-T": ("zp", "z1"), "ex-arm": ("c0", "c1", "K")}
    rows = {"ex-tau": ("tau_half", "tau_same", "tau_double"), "ex-T": ("T_half", "T_same", "T_double"),
            "ex-arm": ("v", "on_b")}
    for label, names in asked.items():
        question, solution = _block(text, "exercise", label), _block(text, "solution", label)
        for name in names:
            symbol = {"zp": "z_p", "z1": "z_1", "c0": "c_0", "c1": "c_1", "K": "K", "cl_tau": "time constant"}[name]
            assert symbol in question, (label, symbol)
            for row in rows[label]:
                # a table's cell: the number, or the number without its unit (the column's head has it)
                assert re.search(rf"\{{eval\}}`{row}\.{name}(\.bare)?`", solution), (label, row, name)
        assert ":class: dropdown" in solution


def test_the_pole_zero_caption_names_both_cancellations():
    caption = figures(json.loads(NOTEBOOK.read_text(encoding="utf-8")))["fig-cancel"]
    assert "$z = 0$" in caption and "$z = a$" in caption and "$z = -z_1$" in caption


def _cells() -> list[tuple[str, str]]:
    nb = json.loads(NOTEBOOK.read_text(encoding="utf-8"))
    return [(c["cell_type"], "".join(c["source"])) for c in nb["cells"]]


def test_no_code_line_runs_off_a_printed_page():
    """Every line of a code cell or of a code block in the Markdown fits the width a listing has on A4."""
    from labkit.display.files import LINE_CHARACTERS

    for kind, source in _cells():
        blocks = [source] if kind == "code" else re.findall(r"```[a-z]*\n(.*?)\n```", source, flags=re.S)
        for block in blocks:
            for line in block.splitlines():
                assert len(line) <= LINE_CHARACTERS + 12, line  # a listing fits about 80 characters on A4
