"""How long `make book` takes: from clean against its floor, and again with nothing changed.

The floor: the number of chapters times one cold kernel start that imports numpy, scipy.signal,
python-control, matplotlib.pyplot and pandas, plus 2 s of Sphinx: what executing the chapters
one after another in fresh kernels costs before any of them computes anything. The build executes
every chapter inline while Sphinx reads it, twice the cores of chapters at a time, in kernels forked from a
parent that imported those packages once (book/_ext/build.py, book/_ext/warm_kernels.py), so it
can stay well under that floor although each chapter also computes its own results.

Run from the project folder with the project environment (the book is left built in
``_build/html``)::

    .venv/bin/python benchmarks/bench_book.py [--repeat N] [--cold-numba] [--cold-build]

Prints, all measured in this one run:

- ``chapters=``, ``kernel_floor_s=`` (one cold kernel with the imports, best of the repeats),
  ``floor_s=`` (chapters x kernel + 2 s);
- ``build_s=``: a clean build as ``make book`` runs it (``_build`` removed first; best of the
  repeats) and ``ratio=`` = build / floor;
- with ``--cold-build``, ``cold_build_s=`` and ``cold_ratio=``: the same build with cold kernels
  (``build.py --cold-kernels``), the build the warm kernels replace;
- ``chapter_build_s=``: the build after one chapter's file changed (its bytes; the chapter
  itself is restored afterwards): that chapter read again, every page written;
- ``second_make_book_s=``: ``make book`` again with nothing changed (the lab's check, then the
  build finding nothing to do; best of the repeats).

Also ``load_before=`` and ``load_after=``, the machine's 1-minute load average around the run
(figures measured under load are not the project's). With ``--cold-numba`` the virtual rig's
compiled-kernel cache (labkit.numba_cache.cache_dir) is removed before every clean build, as on
a fresh machine.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

from jupyter_client.manager import start_new_kernel

ROOT = Path(__file__).resolve().parents[1]
IMPORTS = "import numpy, scipy.signal, control, matplotlib.pyplot, pandas"
SPHINX_S = 2.0
#: The build as ``make book`` runs it (its chapters read twice the cores at a time, build.py's default).
BUILD = [sys.executable, str(ROOT / "book" / "_ext" / "build.py"), ".", "--builder", "html", "-n", "-W", "--keep-going"]
#: The chapter whose file the chapter build changes (a byte at the end of its JSON).
CHAPTER = ROOT / "book" / "03_ragazzini.ipynb"


def chapters() -> int:
    """The number of notebooks listed in _toc.yml."""
    text = (ROOT / "_toc.yml").read_text(encoding="utf-8")
    return len(re.findall(r"^\s*(?:-\s*)?(?:root|file):\s*\S+\s*$", text, flags=re.M))


def cold_kernel_s() -> float:
    """Seconds to start a kernel and run the imports in it."""
    t0 = time.perf_counter()
    # the kernel's own log is not the benchmark's output (ipykernel 7 warns at every start that its TCP
    # transport is not encrypted); an import that fails is reported from the reply below
    km, kc = start_new_kernel(kernel_name="python3", cwd=str(ROOT / "book"), stderr=subprocess.DEVNULL)
    try:
        reply = kc.execute_interactive(IMPORTS, timeout=120)
        if reply["content"]["status"] != "ok":
            raise SystemExit(f"the imports failed in a kernel: {reply['content']}")
        return time.perf_counter() - t0
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def _run(cmd: list[str]) -> float:
    t0 = time.perf_counter()
    subprocess.run(cmd, cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def build_s(cold_numba: bool, cold_kernels: bool = False) -> float:
    """Seconds for a clean build as `make book` runs it (nothing built before it)."""
    if cold_numba:
        from labkit.numba_cache import cache_dir

        shutil.rmtree(cache_dir(), ignore_errors=True)
    shutil.rmtree(ROOT / "_build", ignore_errors=True)
    return _run(BUILD[:2] + (["--cold-kernels"] if cold_kernels else []) + BUILD[2:])


def chapter_build_s() -> float:
    """Seconds for the build after one chapter's file changed (restored afterwards, and rebuilt)."""
    saved = CHAPTER.read_bytes()
    try:
        CHAPTER.write_bytes(saved + b"\n")
        return _run(BUILD)
    finally:
        CHAPTER.write_bytes(saved)
        _run(BUILD)


def second_make_book_s() -> float:
    """Seconds for `make book` when the book is built and nothing changed."""
    env = {k: v for k, v in os.environ.items() if k not in ("MAKEFLAGS", "MFLAGS", "MAKELEVEL")}
    t0 = time.perf_counter()
    subprocess.run(["make", "book"], cwd=ROOT, check=True, stdout=subprocess.DEVNULL, env=env)
    return time.perf_counter() - t0


def load() -> str:
    return Path("/proc/loadavg").read_text().split()[0] if Path("/proc/loadavg").is_file() else "?"


def main() -> None:
    """Measure and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--cold-numba", action="store_true")
    ap.add_argument("--cold-build", action="store_true", help="also time a clean build with cold kernels")
    args = ap.parse_args()
    print(f"load_before={load()}", flush=True)
    n = chapters()
    kernel = min(cold_kernel_s() for _ in range(args.repeat))
    floor = n * kernel + SPHINX_S
    print(f"chapters={n}")
    print(f"kernel_floor_s={kernel:.2f}")
    print(f"floor_s={floor:.1f}", flush=True)
    if args.cold_build:
        cold = min(build_s(args.cold_numba, cold_kernels=True) for _ in range(args.repeat))
        print(f"cold_build_s={cold:.1f}")
        print(f"cold_ratio={cold / floor:.2f}", flush=True)
    build = min(build_s(args.cold_numba) for _ in range(args.repeat))
    print(f"build_s={build:.1f}")
    print(f"ratio={build / floor:.2f}", flush=True)
    print(f"chapter_build_s={chapter_build_s():.1f}", flush=True)
    print(f"second_make_book_s={min(second_make_book_s() for _ in range(args.repeat)):.1f}")
    print(f"load_after={load()}")


if __name__ == "__main__":
    main()
