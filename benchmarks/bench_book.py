"""How long `make book` takes from clean, against its floor.

The floor: the number of chapters times one cold kernel start that imports numpy, scipy,
python-control, matplotlib and pandas, plus about 2 s of Sphinx. The build executes every
chapter inline while Sphinx reads it, two chapters at a time (book/_ext/build.py), so it can
stay at or under that floor although each chapter also computes its own results.

Run from the project folder with the project environment::

    .venv/bin/python benchmarks/bench_book.py [--repeat N] [--cold-numba]

Prints ``chapters=``, ``kernel_floor_s=`` (one cold kernel with the imports, best of
the repeats), ``floor_s=``, ``build_s=`` (best of the repeats) and ``ratio=``. It
rebuilds the book (left built in ``_build/html``). With ``--cold-numba`` the virtual
rig's compiled-kernel cache (labkit.numba_cache.cache_dir) is removed before every build, as on
a fresh machine.
"""

from __future__ import annotations

import argparse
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


def chapters() -> int:
    """The number of notebooks listed in _toc.yml."""
    text = (ROOT / "_toc.yml").read_text(encoding="utf-8")
    return len(re.findall(r"^\s*(?:-\s*)?(?:root|file):\s*\S+\s*$", text, flags=re.M))


def cold_kernel_s() -> float:
    """Seconds to start a kernel and run the imports in it."""
    t0 = time.perf_counter()
    km, kc = start_new_kernel(kernel_name="python3")
    try:
        reply = kc.execute_interactive(IMPORTS, timeout=120)
        if reply["content"]["status"] != "ok":
            raise SystemExit(f"the imports failed in a kernel: {reply['content']}")
        return time.perf_counter() - t0
    finally:
        kc.stop_channels()
        km.shutdown_kernel(now=True)


def build_s(cold_numba: bool) -> float:
    """Seconds for a clean build as `make book` runs it (build.py builds from clean in _build/next and
    keeps the last good book in _build/html)."""
    if cold_numba:
        from labkit.numba_cache import cache_dir

        shutil.rmtree(cache_dir(), ignore_errors=True)
    t0 = time.perf_counter()
    subprocess.run([sys.executable, str(ROOT / "book" / "_ext" / "build.py"), "--jobs", "2", ".", "--builder", "html",
                    "-n", "-W", "--keep-going"], cwd=ROOT, check=True, stdout=subprocess.DEVNULL)
    return time.perf_counter() - t0


def main() -> None:
    """Measure and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--cold-numba", action="store_true")
    args = ap.parse_args()
    n = chapters()
    kernel = min(cold_kernel_s() for _ in range(args.repeat))
    floor = n * kernel + SPHINX_S
    build = min(build_s(args.cold_numba) for _ in range(args.repeat))
    print(f"chapters={n}")
    print(f"kernel_floor_s={kernel:.2f}")
    print(f"floor_s={floor:.1f}")
    print(f"build_s={build:.1f}")
    print(f"ratio={build / floor:.2f}")


if __name__ == "__main__":
    main()
