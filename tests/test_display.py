"""labkit.display: one format per quantity, equations from the design's own numbers, tables, figures."""

from __future__ import annotations

import re

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from labkit import display


def test_figure_is_one_png_and_closes_the_figure():
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    ax.plot([0, 1], [0, 1])
    shown = display.figure(fig)
    assert shown._repr_png_().startswith(b"\x89PNG")
    assert not plt.fignum_exists(fig.number)
    fig2, ax2 = plt.subplots()
    ax2.plot([0, 1], [0, 1])
    assert display.figure(fig2).png == shown.png  # the same figure gives the same bytes


# --- chapters 0-2: the lab's files, the rig's scales, the step fit and the discretisation
from pathlib import Path  # noqa: E402

from labkit.config import DEFAULT_LAB  # noqa: E402
from labkit.lab import Lab  # noqa: E402

DATA = DEFAULT_LAB.parent


@pytest.fixture(scope="module")
def shipped():
    return Lab.load(DEFAULT_LAB)


def _write_lab(folder: Path, design: str, run_a: str = "A_VIRTUAL.M", step_b: str = "ROT335.M") -> Lab:
    path = folder / "lab.toml"
    path.write_text(f"[design]\n{design}\nsample_time = 0.008\ntau = 0.041\ngear_ratio = 38.4\n"
                    f'[part_a]\nrun_file = "{DATA / run_a}"\narm_mm = 445\n'
                    f'[part_b]\nrun_file = "{DATA / "B_VIRTUAL.M"}"\nstep_file = "{DATA / step_b}"\narm_mm = 335\n',
                    encoding="utf-8")
    return Lab.load(path)




# ---------------------------------------------------------------- chapter 7: Part B
from pathlib import Path  # noqa: E402

from labkit import Lab  # noqa: E402

_ROOT = Path(__file__).resolve().parents[1]
_DATA = _ROOT / "data"


def _lab(tmp_path_factory, design: str, part_b: str, name: str) -> Lab:
    path = tmp_path_factory.mktemp(name) / "lab.toml"
    path.write_text(f"""[design]
{design}
sample_time = 0.008
tau = 0.041
gear_ratio = 38.4
[part_a]
run_file = "{_DATA}/A_VIRTUAL.M"
arm_mm = 445
[part_b]
run_file = "{_DATA}/B_VIRTUAL.M"
{part_b}
""", encoding="utf-8")
    return Lab.load(path)


@pytest.fixture(scope="module")
def shipped_b():
    return Lab.load().part_b


@pytest.fixture(scope="module")
def short_b(tmp_path_factory):
    """Part B on the 225 mm arm's step test, least-squares fits."""
    return _lab(tmp_path_factory, f'step_file = "{_DATA}/ROT445.M"\nfit = "lsq"',
                f'step_file = "{_DATA}/ROT225.M"\narm_mm = 225', "short").part_b


from labkit import Lab as _Lab  # noqa: E402


def test_listing_fences_are_longer_than_any_run_of_backticks():
    shown = display.listing("a ```` b", "toml")._repr_markdown_()
    assert shown.startswith("`````toml\n") and shown.endswith("\n`````")


