"""How long the command line takes to answer, against Python starting with numpy (issue 23, item 4).

Runs ``labkit design --config data/lab.toml``, ``labkit verify-run data/A_VIRTUAL.M --config
data/lab.toml`` and ``labkit identify data/A_VIRTUAL.M`` (the console script, as a user types
them) in turn with ``python -c "import numpy"`` in the same environment: A B A B ..., so that
each command is set against the start-up measured beside it while the machine's speed drifts.
Each run is a whole process; its CPU is the operating system's account of it (user + system,
``resource.getrusage(RUSAGE_CHILDREN)``).

Run from the project folder with the project environment::

    .venv/bin/python benchmarks/bench_cli.py [--repeat N]

Prints, for ``numpy`` and each command: ``<name>_wall_s=`` and ``<name>_cpu_s=`` (median and
minimum of the runs), and for each command ``<name>_ratio=``: the median, over the pairs, of the
command's wall time over the numpy start-up's beside it. Also ``load_before=`` and
``load_after=``, the 1-minute load average around the run (figures measured under load are not
the project's).

The three commands have numpy's OpenBLAS start on one thread (``labkit.cli._one_blas_thread``)
unless ``OPENBLAS_NUM_THREADS`` is set, where ``python -c "import numpy"`` starts its threads;
``numpy_one_thread_wall_s=`` and ``numpy_one_thread_cpu_s=`` are that start-up with
``OPENBLAS_NUM_THREADS=1``, measured after the others, for what of a command's time that saves.

labkit's modules are compiled first (``python -m compileall labkit``, as ``make check`` and
``make venv`` do and as pip does for an installed package): an editable install imports them from
their source, and where the environment sets ``PYTHONDONTWRITEBYTECODE`` Python would otherwise
compile them afresh in every process, while numpy's come compiled from pip.
"""

from __future__ import annotations

import argparse
import os
import resource
import statistics
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
LABKIT = str(Path(sys.executable).parent / "labkit")
NUMPY = [sys.executable, "-c", "import numpy"]
COMMANDS = {
    "design": [LABKIT, "design", "--config", "data/lab.toml"],
    "verify_run": [LABKIT, "verify-run", "data/A_VIRTUAL.M", "--config", "data/lab.toml"],
    "identify": [LABKIT, "identify", "data/A_VIRTUAL.M"],
}


def _run(cmd: list[str], env: dict[str, str]) -> tuple[float, float]:
    """(wall, CPU) seconds of one run of ``cmd``, a whole process."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, env=env, check=True, stdout=subprocess.DEVNULL)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def measure(repeat: int, env: dict[str, str]) -> None:
    """Print the figures of ``repeat`` pairs of each command with the numpy start-up."""
    for cmd in (NUMPY, *COMMANDS.values()):  # warm-up: the disk's cache
        _run(cmd, env)
    numpy_runs: list[tuple[float, float]] = []
    for name, cmd in COMMANDS.items():
        runs, ratios = [], []
        for _ in range(repeat):
            base = _run(NUMPY, env)
            run = _run(cmd, env)
            numpy_runs.append(base)
            runs.append(run)
            ratios.append(run[0] / base[0])
        _print(name, runs)
        print(f"{name}_ratio={statistics.median(ratios):.2f}")
    _print("numpy", numpy_runs)
    one = {**env, "OPENBLAS_NUM_THREADS": "1"}
    _print("numpy_one_thread", [_run(NUMPY, one) for _ in range(repeat)])


def _print(name: str, runs: list[tuple[float, float]]) -> None:
    walls, cpus = [w for w, _ in runs], [c for _, c in runs]
    print(f"{name}_wall_s={statistics.median(walls):.3f} (min {min(walls):.3f})")
    print(f"{name}_cpu_s={statistics.median(cpus):.3f} (min {min(cpus):.3f})")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=7, help="pairs of runs per command (default 7)")
    args = parser.parse_args(argv)
    subprocess.run([sys.executable, "-m", "compileall", "-q", "labkit"], cwd=ROOT, check=True)
    print(f"load_before={os.getloadavg()[0]:.2f}")
    measure(args.repeat, dict(os.environ))
    print(f"load_after={os.getloadavg()[0]:.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
