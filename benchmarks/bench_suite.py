"""How long the fast suite takes: `make check`'s wall and CPU, and its collection (issue 23, item 1).

Runs, in this order and in one run:

- ``collect``: ``pytest --collect-only`` of the tests ``make check`` runs, in one process, as
  ``make check`` starts pytest (its environment, without nbmake's plugin);
- ``check``: ``make check`` itself, twice by default (the first may write the bytecode and
  assertion-rewriting caches that later runs read, and compile the rig's kernel into an empty
  numba cache); the figures are those of the last run, the first's are printed too;
- with ``--test``, ``make test`` once (the book build, nbmake and the page checks included).

Each is a whole process tree: its wall time, and its CPU (user + system of every process of the
tree: pytest's two workers and every process a test starts). Where the cgroup-v1 CPU accounting
controller is writable (``/sys/fs/cgroup/cpuacct``, as root on this machine), the command runs in a
cgroup of its own and the CPU is that cgroup's, which counts every process the tree started,
also those no parent waited for (Chromium's helpers, kernels shut down by signal); elsewhere it is
what ``resource.getrusage(RUSAGE_CHILDREN)`` accounts, the processes waited for, which misses
those. Each CPU figure says which (``cgroup`` or ``waited``).

Run from the project folder with the project environment::

    .venv/bin/python benchmarks/bench_suite.py [--checks N] [--test]

Prints ``collect_s=`` (the whole process's wall time, with the count of tests and the time pytest
itself reports for collecting them), ``check_wall_s=`` and
``check_cpu_s=`` (and ``first_check_*``), with ``--test`` ``test_wall_s=`` and
``test_cpu_s=``, each with ``load_before=``/``load_after=`` around the run (figures measured under
load are not the project's) and ``yardstick_before_s=``/``yardstick_after_s=``: how long
``python -c "import numpy"`` takes then (the median of 10), the machine's speed at the time, which on
this machine varies by a factor of two and more from hour to hour with an idle load average. The issue asks for ``make check`` in at most 30 s of wall and 45 s
of CPU, collection in at most 3 s and ``make test`` in at most 4 minutes, on an idle machine.
"""

from __future__ import annotations

import argparse
import os
import re
import resource
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "benchmarks"))

from bench_cli import NUMPY, _run  # noqa: E402 - the CLI benchmark's yardstick, timed as it times it


#: The cgroup-v1 CPU accounting controller, when this process may make cgroups in it.
CPUACCT = Path("/sys/fs/cgroup/cpuacct")


def _cgroup() -> Path | None:
    """A new, empty cpuacct cgroup for one command (None where it cannot be made)."""
    if not os.access(CPUACCT, os.W_OK):
        return None
    group = CPUACCT / f"labkit-bench-{os.getpid()}-{time.monotonic_ns()}"
    try:
        group.mkdir()
    except OSError:
        return None
    return group


def _tree(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, str, str]:
    """(wall s, CPU of the whole process tree as ``"12.3 s (cgroup)"``, output) of ``cmd`` run from the project folder."""
    group = _cgroup()
    join = None if group is None else (lambda: (group / "tasks").write_text(str(os.getpid())))
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    proc = subprocess.run(cmd, cwd=ROOT, env=env, capture_output=True, text=True, preexec_fn=join)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    waited = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    if group is not None:
        used = int((group / "cpuacct.usage").read_text()) / 1e9
        try:
            group.rmdir()
        except OSError:  # a process of the tree still runs (it is then counted up to now)
            pass
        cpu = f"{used:.1f} (cgroup; the processes waited for: {waited:.1f})"
    else:
        cpu = f"{waited:.1f} (waited)"
    if proc.returncode != 0:
        sys.stdout.write(proc.stdout[-3000:] + proc.stderr[-3000:])
        raise SystemExit(f"{' '.join(cmd)} failed with status {proc.returncode}")
    return wall, cpu, proc.stdout + proc.stderr


def _load() -> str:
    return f"{os.getloadavg()[0]:.2f}"


def _yardstick(runs: int = 10) -> str:
    """The machine's speed at the time: the median wall time, s, of bench_cli.py's yardstick
    (``python -c "import numpy"``) over ``runs`` runs."""
    times = sorted(_run(NUMPY, dict(os.environ))[0] for _ in range(runs))
    return f"{times[runs // 2]:.3f}"


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--checks", type=int, default=2, help="runs of make check; the last one's figures (default 2)")
    parser.add_argument("--test", action="store_true", help="also time make test once (the book build included)")
    args = parser.parse_args(argv)
    make = os.environ.get("MAKE", "make")

    # collection, as make check starts pytest (the same environment and options)
    env = {**os.environ, "PYTHONDONTWRITEBYTECODE": ""}
    print(f"load_before={_load()}")
    print(f"yardstick_before_s={_yardstick()} (python -c 'import numpy', the median of 10)")
    wall, _, out = _tree([sys.executable, "-m", "pytest", "--collect-only", "-q", "-p", "no:nbmake", "-m", "not book",
                          "tests"], env)
    collected = re.search(r"(\d+)(?:/\d+)? tests? collected(?: \(\d+ deselected\))? in ([\d.]+)s", out)
    count, inside = (collected.group(1), f"{float(collected.group(2)):.2f}") if collected else ("?", "?")
    print(f"collect_s={wall:.2f} ({count} tests; the whole process, {inside} s of it pytest's own collection)")

    for i in range(args.checks):
        wall, cpu, out = _tree([make, "check"])
        passed = re.search(r"(\d+) passed", out)
        prefix = "check" if i == args.checks - 1 else "first_check" if i == 0 else f"check_{i + 1}"
        print(f"{prefix}_wall_s={wall:.1f}")
        print(f"{prefix}_cpu_s={cpu} ({passed.group(1) if passed else '?'} passed, load {_load()})")

    if args.test:
        wall, cpu, out = _tree([make, "test"])
        passed = re.search(r"(\d+) passed", out)
        print(f"test_wall_s={wall:.1f}")
        print(f"test_cpu_s={cpu} ({passed.group(1) if passed else '?'} passed, load {_load()})")
    print(f"load_after={_load()}")
    print(f"yardstick_after_s={_yardstick()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
