"""The chapters' warm kernels (book/_ext/warm_kernels.py) are the kernels a cold start gives, started sooner.

- A warm kernel and a cold one report the same interpreter state that a chapter can see: ``sys.path``,
  arguments, working folder, environment, threads, the parent it watches, matplotlib's backend and
  the shell's hooks of the inline backend after a figure, the display and exception hooks; the warm
  one has the stack imported already, and each kernel draws its own random seeds.
- A launch the server is not like (another environment) gets a cold kernel, which works.
- An import that warns makes the server refuse to fork: every chapter then starts cold.
- The pages of the book built with warm kernels are those a build with cold kernels gives.
- The server ends with the process that started it, also one killed without a word.
"""

from __future__ import annotations

import importlib.util
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from browser import ROOT, need

pytestmark = pytest.mark.book

EXT = ROOT / "book" / "_ext"


def _load(name: str):
    if str(EXT) not in sys.path:
        sys.path.insert(0, str(EXT))  # as book/_ext/build.py imports them (the provisioner is found by its module name)
    import importlib

    return importlib.import_module(name)


#: What a chapter can see of its kernel, printed as JSON by the notebook's last cell.
PROBE = [
    "import sys\npreloaded = 'control' in sys.modules",
    "import matplotlib.pyplot as plt\nplt.plot([0, 1], [1, 0]);",
    textwrap.dedent("""\
        import json, os, threading, warnings
        import matplotlib, numpy
        from ipykernel.kernelapp import IPKernelApp
        ip = get_ipython()
        print(json.dumps({
            "preloaded": preloaded,
            "path": sys.path, "argv": [sys.argv[0], *sys.argv[3:]], "cwd": os.getcwd(),
            "env": {k: v for k, v in os.environ.items() if k != "JPY_PARENT_PID"},
            "threads": sorted(t.name for t in threading.enumerate()),
            "parent": IPKernelApp.instance().parent_handle,  # the launching process, which it watches
            "backend": matplotlib.get_backend(),
            "post_execute": sorted(f.__qualname__ for f in ip.events.callbacks["post_execute"]),
            "displayhook": type(sys.displayhook).__name__, "excepthook": type(sys.excepthook).__name__,
            "main": sys.modules["__main__"].__name__,
            "filters": sorted({str(f) for f in warnings.filters}),
            "seed": int(numpy.random.randint(1 << 30)), "random": __import__("random").random(),
        }))"""),
]


def probe(folder: Path) -> dict:
    import nbclient
    import nbformat

    nb = nbformat.v4.new_notebook(cells=[nbformat.v4.new_code_cell(s) for s in PROBE])
    nb.metadata["kernelspec"] = {"name": "python3", "display_name": "Python 3", "language": "python"}
    nbclient.NotebookClient(nb, timeout=120, shutdown_kernel="immediate",
                            resources={"metadata": {"path": str(folder)}}).execute()
    assert any("image/png" in o.get("data", {}) for o in nb.cells[1].outputs), "the figure is not shown"
    return json.loads(nb.cells[2].outputs[0]["text"])


def test_a_warm_kernel_is_the_kernel_a_cold_start_gives(tmp_path, monkeypatch):
    warm_kernels = _load("warm_kernels")
    for key, value in warm_kernels.ONE_THREAD.items():
        monkeypatch.setenv(key, value)  # as the build sets them, for its cold kernels too
    monkeypatch.delenv("MPLBACKEND", raising=False)  # as `make book` starts (tests/conftest.py sets Agg)
    cold = probe(tmp_path)
    with warm_kernels.WarmKernels():
        warm = [probe(tmp_path), probe(tmp_path)]
    assert not cold["preloaded"] and all(w["preloaded"] for w in warm), "the kernels did not start warm"
    for key in cold.keys() - {"preloaded", "seed", "random", "filters"}:
        assert warm[0][key] == cold[key], key
        assert warm[1][key] == cold[key], key
    # the imports done before the fork add their own warning filters (the cold kernel's are all there)
    assert set(cold["filters"]) <= set(warm[0]["filters"])
    assert len({cold["seed"], warm[0]["seed"], warm[1]["seed"]}) == 3, "two kernels drew the same NumPy seed"
    assert len({cold["random"], warm[0]["random"], warm[1]["random"]}) == 3


def test_a_launch_unlike_the_server_gets_a_cold_kernel(tmp_path):
    warm_kernels = _load("warm_kernels")
    from jupyter_client import KernelManager

    with warm_kernels.WarmKernels():
        km = KernelManager(kernel_name="python3")
        km.start_kernel(cwd=str(tmp_path), env={**os.environ, "LABKIT_ANOTHER_VARIABLE": "1"})
        try:
            assert type(km.provisioner).__name__ == "WarmProvisioner" and not km.provisioner.warm
            kc = km.client()
            kc.start_channels()
            kc.wait_for_ready(timeout=60)
            reply = kc.execute_interactive("import sys; print('control' in sys.modules)", timeout=60)
            assert reply["content"]["status"] == "ok"
            kc.stop_channels()
        finally:
            km.shutdown_kernel(now=True)


def test_an_import_that_warns_makes_the_server_refuse(tmp_path):
    (tmp_path / "warns_when_imported.py").write_text("import warnings\nwarnings.warn('a notice')\n", encoding="utf-8")
    code = textwrap.dedent(f"""\
        import sys
        sys.path[:0] = [{str(tmp_path)!r}, {str(EXT)!r}]
        import warm_kernels
        warm_kernels.PRELOAD = ("warns_when_imported",)
        server = warm_kernels._Server({str(tmp_path / "s.sock")!r})
        server.preload()
        print(server.refusal)
        """)
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    assert run.stdout.strip() == "an import warned: UserWarning: a notice", run.stdout


def test_the_pages_of_a_warm_build_are_those_of_a_cold_build(tmp_path):
    build = _load("build")
    html = ROOT / "_build" / "html"
    record = build.read_record(html)
    need(record is not None, f"the book is not built ({html}); run `make book` first")
    current = build.build_record(ROOT, Path(record["lab_file"]), record["arguments"])
    need(build.changes(record, current) == [], "the built book is not this tree's; run `make book` first")
    env = {k: v for k, v in os.environ.items() if k != "LABKIT_CONFIG"}
    if record["lab_file"] != str((ROOT / "data" / "lab.toml").resolve()):
        env["LABKIT_CONFIG"] = record["lab_file"]
    run = subprocess.run([sys.executable, str(EXT / "build.py"), "--cold-kernels", "--jobs", "2",
                          *record["arguments"], "--path-output", str(tmp_path)], cwd=ROOT, env=env,
                         stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True, timeout=1200)
    assert run.returncode == 0, run.stdout[-3000:]
    from test_book_cache import page_text

    cold = tmp_path / "_build" / "html"
    names = sorted(p.relative_to(html).as_posix() for p in html.rglob("*.html"))
    assert names == sorted(p.relative_to(cold).as_posix() for p in cold.rglob("*.html"))
    for name in names:
        assert page_text(html / name, whole=True) == page_text(cold / name, whole=True), name
    # the figures too: myst-nb names each output image by its bytes' hash
    assert sorted(p.name for p in (html / "_images").iterdir()) == sorted(p.name for p in (cold / "_images").iterdir())


def test_the_server_ends_when_the_process_that_started_it_is_killed():
    """A starter killed (SIGKILL: no __exit__, no atexit) leaves no fork server behind: it sees its parent gone."""
    import signal
    import time

    code = textwrap.dedent(f"""\
        import sys, time
        sys.path.insert(0, {str(EXT)!r})
        import warm_kernels
        w = warm_kernels.WarmKernels()
        w.__enter__()
        print(w.process.pid, flush=True)
        time.sleep(600)
        """)
    starter = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, text=True)
    server = int(starter.stdout.readline())
    os.kill(starter.pid, signal.SIGKILL)
    starter.wait()
    starter.stdout.close()
    deadline = time.monotonic() + 15  # its imports first (a few seconds), then a look each second
    while time.monotonic() < deadline:
        try:
            os.kill(server, 0)
        except ProcessLookupError:
            return
        with open(f"/proc/{server}/stat") as f:  # a zombie has ended: its parent (init) reaps it
            if f.read().rsplit(")", 1)[1].split()[0] == "Z":
                return
        time.sleep(0.2)
    os.kill(server, signal.SIGKILL)
    raise AssertionError(f"the fork server {server} outlived its killed starter by 15 s")
