"""Shared fixtures: where the course's measured files are, and the report's numbers."""

from __future__ import annotations

import os
from pathlib import Path

import pytest

# Figures are drawn off-screen, in every test and in the processes they start (set before matplotlib loads).
os.environ.setdefault("MPLBACKEND", "Agg")
# One OpenBLAS thread per process, in every test and in the processes they start (set before numpy loads:
# no plugin imports it before this file). The suite runs one worker per core, and the matrices of its fits
# are small (a few thousand rows by a few columns): a second thread per worker only spins, waiting for a
# core the other worker holds: it made identify_run's least squares and SVDs about three times as costly in
# CPU, and make check about a fifth more.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

ROOT = Path(__file__).resolve().parents[1]

# The fast suite draws fewer examples of the property tests that name no number (tests/draws.py).
from draws import QUICK, drawn  # noqa: E402
from hypothesis import settings  # noqa: E402

if QUICK:
    settings.register_profile("quick", max_examples=drawn(settings.default.max_examples))
    settings.load_profile("quick")

DEFAULT_REAL_DATA = ROOT.parent / "shared" / "rig-data"

# The report's published numbers (figures only), used as independent test references.
REPORT = {
    "A": 11667.0,  # counts/s/V, eq. 3 (eq. 2 rounds it to 11670)
    "A_plot": 11670.0,
    "B": 0.143,  # s
    "Kv": 8.9482,  # rad/s/V, eq. 4
    "T": 0.008,
    "tau": 0.041,
    "gear_ratio": 38.4,
    "Gp_z_gain": 0.0019655702,
    "z1": 0.98153,
    "a": 0.94559,
    "gv": 0.24570,
    "zp": 0.82273,
    "b0": 0.08946,
    "c0": 0.36410,
    "c1": -0.34429,
    "a1": 0.91219,
    "a2": 0.08781,
    "k_outer": 0.00003728,
    "K_rlocfind": 111.39,
    "K_break": 111.40,
    "z_break": 0.90929,
    "open_loop_gain_K": 0.00415262,  # eq. 20: k_outer * K
    "partB_gv": 0.3375,
    "partB_z1": 0.9630,
    "partB_a": 0.9253,
}


#: make test's longest groups of tests (pytest-xdist's --dist loadgroup), first: each worker starts on one
#: of them while the other takes the rest, instead of the longest starting last (the student's lab builds the
#: whole book and runs every chapter in JupyterLab; the shipped lab's JupyterLab run comes next).
FIRST_GROUPS = ("student", "jupyterlab")


def pytest_collection_modifyitems(config, items) -> None:
    """Put the tests of FIRST_GROUPS first, in that order (the others keep their order)."""
    def rank(item) -> int:
        marker = item.get_closest_marker("xdist_group")
        name = (marker.args[0] if marker.args else marker.kwargs.get("name")) if marker else None
        return FIRST_GROUPS.index(name) if name in FIRST_GROUPS else len(FIRST_GROUPS)

    items.sort(key=rank)


@pytest.fixture(scope="session")
def configured_lab(shipped_lab):
    """``Lab.load()``, once per session: a pure object, each of whose results is computed on first use, so
    that the test files which read the configured lab share its fits, simulations and sweeps. When the
    configured lab is the shipped one ($LABKIT_CONFIG unset, as in make check), it is :func:`shipped_lab`
    itself: a Lab is its lab file's contents alone, so the two would compute the same results twice."""
    from labkit.config import DEFAULT_LAB, config_path
    from labkit.lab import Lab

    if config_path().resolve() == DEFAULT_LAB.resolve():
        return shipped_lab
    return Lab.load()


@pytest.fixture(scope="session")
def shipped_lab():
    """``Lab.load(DEFAULT_LAB)``, the shipped lab, once per session (as :func:`configured_lab`)."""
    from labkit.config import DEFAULT_LAB
    from labkit.lab import Lab

    return Lab.load(DEFAULT_LAB)


@pytest.fixture
def lab_toml(tmp_path):
    """``lab_toml(**sections) -> Path``: a lab file written by :func:`labkit.config.lab_text` from its sections
    (``design={"A": 11667, ...}, part_a={"run_file": DATA / "A_VIRTUAL.M", "arm_mm": 445}``), as the test's
    ``tmp_path / "lab.toml"``, or ``path=`` (its folders made). Tests of a malformed file write its text."""
    from labkit.config import lab_text

    def write(path: Path | None = None, **sections) -> Path:
        path = tmp_path / "lab.toml" if path is None else Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(lab_text(**sections), encoding="utf-8")
        return path

    return write


@pytest.fixture
def shipped_sections():
    """``shipped_sections(**changes) -> dict``: the shipped lab's sections (data/lab.toml as read), the files they
    name made absolute, with the keys of each section in ``changes`` changed (a value None leaves the key out):
    ``lab_toml(**shipped_sections(part_a={"run_file": "A_MINE.M"}))`` is the shipped lab with another run."""
    import tomllib

    from labkit.keys import declared

    data = ROOT / "data"
    doc = tomllib.loads((data / "lab.toml").read_text(encoding="utf-8"))
    shipped = {section: {key: data / value if declared(section, key).kind == "file" else value
                         for key, value in keys.items()}
               for section, keys in doc.items()}

    def sections(**changes: dict) -> dict[str, dict[str, object]]:
        return {**shipped, **{name: {**shipped.get(name, {}), **keys} for name, keys in changes.items()}}

    return sections


@pytest.fixture(scope="session")
def given_335(tmp_path_factory) -> Path:
    """A lab giving A and B as read off ROT335.M (graphical), with the shipped runs: Part A on the 445 mm arm
    (with its step test), Part B on the 335 mm arm. The chapters executed for it are executed once
    (tests/test_lab_stages_chapters.py, tests/test_chapters_design.py)."""
    from labkit.config import lab_text
    from labkit.fit import fit_step
    from labkit.io import read_step_test

    data = ROOT / "data"
    f = fit_step(read_step_test(data / "ROT335.M"), method="graphical")
    path = tmp_path_factory.mktemp("given") / "lab.toml"
    path.write_text(lab_text(
        design={"A": round(f.A_counts_per_s_per_V), "B": round(f.B_s, 4), "sample_time": 0.008, "tau": 0.041,
                "gear_ratio": 38.4},
        part_a={"run_file": data / "A_VIRTUAL.M", "step_file": data / "ROT445.M", "arm_mm": 445},
        part_b={"run_file": data / "B_VIRTUAL.M", "step_file": data / "ROT335.M", "arm_mm": 335}), encoding="utf-8")
    return path


@pytest.fixture(scope="session")
def report() -> dict[str, float]:
    """The report's numbers (a copy, so a test cannot change them for another)."""
    return dict(REPORT)


@pytest.fixture(scope="session")
def real_data_dir() -> Path:
    """Folder of the course's measured files.

    Skips with a reason when it is absent, unless ``LABKIT_REAL_DATA`` is set
    (as CI does): then a missing folder is a failure.
    """
    env = os.environ.get("LABKIT_REAL_DATA")
    path = Path(env) if env else DEFAULT_REAL_DATA
    if not (path / "ROT445.M").is_file():
        if env:
            pytest.fail(f"LABKIT_REAL_DATA={env} but the course's files (ROT445.M, ...) are not there")
        pytest.skip(f"the course's measured files are not at {path}; set LABKIT_REAL_DATA to run these tests")
    return path
