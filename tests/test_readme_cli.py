"""Every command-line example of the README works when copied into a shell from another folder.

The ```sh block of the README's section "The command line" is read line by line and each line
is run with ``bash -c`` in a fresh temporary folder (not the repository), with the project's
environment on PATH, as after ``source .venv/bin/activate``. Its first line, ``labkit rig
make-data --out mylab``, must write everything the later lines read. The two ``calibrate`` lines
read the course's measured files (``$LABKIT_REAL_DATA``): they have their own test, which skips
without them (and fails in CI, where the variable is set); it runs the refit with ``--quick`` (the
same command and files, fewer iterations: the whole refit takes a minute).
"""

from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("readme")]

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"


def readme_commands() -> list[str]:
    """The lines of the ```sh block in the README's section "The command line", comments kept."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## The command line"):]
    section = section[:section.index("\n## ", 3)]
    (block,) = re.findall(r"```sh\n(.*?)```", section, flags=re.S)
    return [line for line in block.splitlines() if line.strip()]


def _shell(line: str, cwd: Path, env: dict[str, str]) -> subprocess.CompletedProcess:
    return subprocess.run(["bash", "-c", line], cwd=cwd, env=env, capture_output=True, text=True, timeout=900)


@pytest.fixture(scope="module")
def folder(tmp_path_factory) -> tuple[Path, dict[str, str]]:
    """A folder of the reader's own, after the README's first line ran there; and the shell's environment."""
    work = tmp_path_factory.mktemp("reader")
    env = {k: v for k, v in os.environ.items() if k not in ("LABKIT_CONFIG", "PYTHONPATH")}
    env["PATH"] = f"{Path(sys.executable).parent}{os.pathsep}{env.get('PATH', '')}"
    env["XDG_CACHE_HOME"] = str(work.parent / "cache")  # numba's cache: not the user's
    first = readme_commands()[0]
    assert first.startswith("labkit rig make-data --out mylab"), first
    run = _shell(first, work, env)
    assert run.returncode == 0, run.stderr
    return work, env


def test_the_readme_says_how_to_run_the_command():
    text = README.read_text(encoding="utf-8")
    section = text[text.index("## The command line"):]
    assert ".venv/bin/labkit" in section and "source .venv/bin/activate" in section


def test_make_data_writes_what_the_other_examples_read(folder):
    work, _ = folder
    read = set()
    for line in readme_commands()[1:]:
        read |= set(re.findall(r"mylab/([\w.]+)", line))
    assert read >= {"ROT445.M", "lab.toml", "A_VIRTUAL.M", "B_VIRTUAL.M", "rig_params.toml"}
    missing = sorted(name for name in read if not (work / "mylab" / name).is_file())
    assert not missing, f"make-data did not write {missing}"


def test_every_example_runs_from_another_folder(folder):
    work, env = folder
    lines = [line for line in readme_commands()[1:] if "calibrate" not in line]
    assert len(lines) >= 9
    for line in lines:
        run = _shell(line, work, env)
        assert run.returncode == 0, f"{line}\n{run.stderr}"
        assert run.stdout.strip(), f"{line}: printed nothing"
        assert "Traceback" not in run.stderr, line
    assert not (ROOT / "mylab").exists()  # nothing written into the repository


def test_the_calibrate_examples_run(folder, real_data_dir):
    work, env = folder
    env = dict(env, LABKIT_REAL_DATA=str(real_data_dir))
    lines = [line for line in readme_commands() if "calibrate" in line]
    assert len(lines) == 2
    for line in lines:
        (work / "my_params.toml").unlink(missing_ok=True)
        if "--params" not in line:  # the refit as a smoke test: fewer iterations (the whole refit takes a minute)
            line = line.replace(" --out ", " --quick --out ", 1)
        run = _shell(line, work, env)
        assert run.returncode == 0, f"{line}\n{run.stderr}"
        assert (work / "my_params.toml").is_file(), line
