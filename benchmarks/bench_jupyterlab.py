"""Where a JupyterLab check's CPU goes (issue 23): the shipped lab's chapters, Run All, as make test runs them.

Serves the chapters with the project's JupyterLab and runs them in one Chromium page, one after
another, as ``tests/test_jupyterlab.py`` does (``tests/browser.py``'s ``jupyterlab`` and
``run_all``: warm kernels, the same settling rule), and prints the CPU of each kind of process
that run started:

- ``renderer``: Chromium's renderers (the JupyterLab page: jupyterlab-myst rendering the
  Markdown and its math, JupyterLab's outputs, layout and paint);
- ``chromium``: Chromium's other processes (browser, GPU, network, ...);
- ``server``: the JupyterLab server (its Python and the ``node`` it asks for its configuration);
- ``fork_server`` and ``kernels``: the warm kernels' parent (which imports the stack once) and
  the chapters' kernels forked from it;
- ``driver``: Playwright's driver; ``benchmark``: this process (Playwright's client, the looks).

Each process's CPU (user + system) is read from ``/proc`` every 0.1 s while it runs, so the
last tenth of a second of a process that ends between two reads is not counted; ``total_cpu_s``
is their sum. ``main_thread_s`` is the renderer's main thread's busy time on the page (Chromium's
``TaskDuration``, through the DevTools protocol), ``seconds`` each chapter's time from opening to
its last look, and ``yardstick_before_s``/``yardstick_after_s`` the machine's speed
(``python -c "import numpy"``, the median of 10: it varies by a factor of two and more from hour
to hour here).

Run from the project folder with the project environment::

    .venv/bin/python benchmarks/bench_jupyterlab.py [CHAPTER ...]

(default: every chapter of ``_toc.yml``). Not a test; the time is reported, not judged.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import threading
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path[:0] = [str(ROOT / "benchmarks"), str(ROOT / "tests")]

from bench_suite import _load, _yardstick  # noqa: E402 - the suite benchmark's load and yardstick
from browser import chromium, jupyterlab, run_all, toc_pages  # noqa: E402 - as make test runs them

KINDS = ("renderer", "chromium", "server", "fork_server", "kernels", "driver", "benchmark")
TICK = os.sysconf("SC_CLK_TCK")


def _processes() -> dict[int, tuple[int, str, float]]:
    """Every process: pid → (parent's pid, command line, CPU s so far)."""
    out = {}
    for name in os.listdir("/proc"):
        if not name.isdigit():
            continue
        try:
            with open(f"/proc/{name}/stat") as f:
                fields = f.read().rsplit(")", 1)[1].split()
            with open(f"/proc/{name}/cmdline", "rb") as f:
                cmd = f.read().replace(b"\0", b" ").decode(errors="replace")
        except OSError:  # ended meanwhile
            continue
        out[int(name)] = (int(fields[1]), cmd, (int(fields[11]) + int(fields[12])) / TICK)
    return out


def _kind(pid: int, procs: dict[int, tuple[int, str, float]]) -> str | None:
    """The kind of a process this one started (None for any other process)."""
    lineage, p = [], pid
    while p in procs and p != os.getpid() and len(lineage) < 40:
        lineage.append(p)
        p = procs[p][0]
    if p != os.getpid():
        return None
    if not lineage:
        return "benchmark"
    cmd = procs[pid][1]
    if "chromium" in cmd or "chrome" in cmd:
        return "renderer" if "--type=renderer" in cmd else "chromium"
    if "playwright" in cmd:
        return "driver"
    if any("_labkit_warm_kernels" in procs[q][1] for q in lineage[1:]) or "ipykernel" in cmd:
        return "kernels"   # forked from the fork server (a fork keeps its parent's command line), or cold
    return "fork_server" if "_labkit_warm_kernels" in cmd else "server"


class Sampler(threading.Thread):
    """Reads the CPU of this process's descendants every 0.1 s; ``cpu()`` → kind → s."""

    def __init__(self) -> None:
        super().__init__(daemon=True)
        self.seen: dict[int, tuple[str, float]] = {}
        self.done = threading.Event()

    def sample(self) -> None:
        procs = _processes()
        for pid, (_, _, cpu) in procs.items():
            kind = self.seen[pid][0] if pid in self.seen else _kind(pid, procs)
            if kind is not None:
                self.seen[pid] = (kind, cpu)

    def run(self) -> None:
        while not self.done.wait(0.1):
            self.sample()

    def cpu(self) -> dict[str, float]:
        self.done.set()
        self.join()
        self.sample()
        out = dict.fromkeys(KINDS, 0.0)
        for kind, cpu in self.seen.values():
            out[kind] += cpu
        return out


class _Timed:
    """A Playwright browser whose pages report their main thread's busy time when closed."""

    def __init__(self, browser: object) -> None:
        self.browser, self.main_thread_s = browser, 0.0

    def new_page(self, **options):
        page = self.browser.new_page(**options)
        cdp = page.context.new_cdp_session(page)
        cdp.send("Performance.enable")
        close = page.close

        def closing(**kw):
            metrics = {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}
            self.main_thread_s += metrics["TaskDuration"]
            close(**kw)

        page.close = closing
        return page


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("chapters", nargs="*", help="chapters by name (default: every chapter of _toc.yml)")
    args = parser.parse_args(argv)
    chapters = args.chapters or [page.rsplit("/", 1)[-1] for page in toc_pages()]
    print(f"load_before={_load()}")
    print(f"yardstick_before_s={_yardstick()} (python -c 'import numpy', the median of 10)")
    sampler = Sampler()
    sampler.start()
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as folder, \
            jupyterlab([ROOT / "book" / f"{name}.ipynb" for name in chapters], Path(folder)) as url, \
            chromium() as browser:
        timed = _Timed(browser)
        reports = run_all(timed, url, [f"{name}.ipynb" for name in chapters])
    wall = time.perf_counter() - t0
    cpu = sampler.cpu()
    print(f"chapters={len(chapters)} wall_s={wall:.1f}")
    for kind in KINDS:
        print(f"{kind}_cpu_s={cpu[kind]:.1f}")
    print(f"total_cpu_s={sum(cpu.values()):.1f} (read from /proc every 0.1 s)")
    print(f"main_thread_s={timed.main_thread_s:.1f} (the page's renderer main thread, Chromium's TaskDuration)")
    print("seconds=" + " ".join(f"{name.removesuffix('.ipynb')}:{r['seconds']:.1f}" for name, r in reports.items()))
    print(f"load_after={_load()}")
    print(f"yardstick_after_s={_yardstick()}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
