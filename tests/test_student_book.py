"""Another student's lab.toml regenerates the chapters with that student's numbers.

Chapters 3 and 4 are executed (as the book build does) with ``LABKIT_CONFIG``
pointing at a lab file with another step test, sample time, time constant and
gear ratio; what they glue must be that student's design, not the shipped one.
"""

from __future__ import annotations

import math
import re
from pathlib import Path

import nbformat
import pytest
from nbclient import NotebookClient

from labkit.config import load_lab
from labkit.design import design_chain
from labkit.fit import fit_step
from labkit.glue import GLUE_PREFIX
from labkit.io import read_step_test

# executes notebooks or opens the built book: `make test` runs it, `make check` does not
pytestmark = pytest.mark.book

ROOT = Path(__file__).resolve().parents[1]
DATA = ROOT / "data"

STUDENT = """\
[design]
step_file = "{data}/ROT335.M"
sample_time = 0.005
tau = 0.030
gear_ratio = 40.0
fit = "lsq"
[part_a]
run_file = "{data}/A_VIRTUAL.M"
arm_mm = 445
[part_b]
run_file = "{data}/B_VIRTUAL.M"
step_file = "{data}/ROT225.M"
arm_mm = 225
"""


def glued(notebook: Path) -> tuple[dict[str, float], dict[str, str]]:
    """Execute a chapter from the book folder; return its glued numbers and equations (LaTeX)."""
    nb = nbformat.read(notebook, as_version=4)
    client = NotebookClient(nb, timeout=120, kernel_name="python3",
                            resources={"metadata": {"path": str(notebook.parent)}})
    client.execute()
    numbers: dict[str, float] = {}
    latex: dict[str, str] = {}
    for cell in nb.cells:
        for output in cell.get("outputs", []):
            name = output.get("metadata", {}).get("scrapbook", {}).get("name")
            data = output.get("data", {})
            if not name:
                continue
            if GLUE_PREFIX + "text/latex" in data:
                latex[name] = data[GLUE_PREFIX + "text/latex"]
            else:
                try:
                    numbers[name] = float(data.get(GLUE_PREFIX + "text/plain", ""))
                except ValueError:
                    pass
    return numbers, latex


def latex_numbers(tex: str) -> list[float]:
    """The decimal numbers of an equation, with their signs."""
    return [float(m.replace(" ", "")) for m in re.findall(r"[-+]?\s*\d+\.\d+", tex)]


@pytest.fixture(scope="module")
def student(tmp_path_factory) -> Path:
    lab = tmp_path_factory.mktemp("student") / "lab.toml"
    lab.write_text(STUDENT.format(data=DATA.as_posix()))
    return lab


def test_the_student_design_is_really_another_design(student) -> None:
    shipped, other = load_lab(DATA / "lab.toml").design, load_lab(student).design
    assert (other.sample_time_s, other.tau_s, other.gear_ratio) != (
        shipped.sample_time_s, shipped.tau_s, shipped.gear_ratio)


@pytest.mark.parametrize("chapter", ["03_ragazzini", "04_root_locus"])
def test_chapters_show_the_students_numbers(student, monkeypatch, chapter) -> None:
    monkeypatch.setenv("LABKIT_CONFIG", str(student))
    cfg = load_lab(student).design
    fit = fit_step(read_step_test(cfg.step_file), method=cfg.fit)
    want = design_chain(A=fit.A_counts_per_s_per_V, B=fit.B_s, T=cfg.sample_time_s, tau=cfg.tau_s,
                        gear_ratio=cfg.gear_ratio, fit=fit)
    shipped_cfg = load_lab(DATA / "lab.toml").design
    shipped_fit = fit_step(read_step_test(shipped_cfg.step_file), method=shipped_cfg.fit)
    shipped = design_chain(A=shipped_fit.A_counts_per_s_per_V, B=shipped_fit.B_s, T=shipped_cfg.sample_time_s,
                           tau=shipped_cfg.tau_s, gear_ratio=shipped_cfg.gear_ratio)

    got, tex = glued(ROOT / "book" / f"{chapter}.ipynb")
    if chapter == "03_ragazzini":
        i = want.inner
        assert got["T_ms"] == pytest.approx(1e3 * cfg.sample_time_s)
        assert got["tau_ms"] == pytest.approx(1e3 * cfg.tau_s)
        assert latex_numbers(tex["eq_zp"])[-1] == pytest.approx(i.zp, rel=1e-4)
        # m(k) = a1 m(k-1) + a2 m(k-2) + c0 e(k) + c1 e(k-1), as typed into the rig
        assert latex_numbers(tex["eq_diff"]) == pytest.approx([i.a1, i.a2, i.c0, i.c1], rel=1e-4)
        assert not math.isclose(i.c0, shipped.inner.c0, rel_tol=1e-3)
    else:
        assert got["K"] == pytest.approx(want.outer.K_break, rel=1e-9)
        assert got["z_break"] == pytest.approx(want.outer.z_break, rel=1e-9)
        assert got["k_outer"] == pytest.approx(want.outer.k_outer, rel=1e-9)
        assert got["gear"] == pytest.approx(cfg.gear_ratio)
        assert not math.isclose(got["K"], shipped.outer.K_break, rel_tol=1e-3)
