"""Chapter 10's explorer, measured: its frames, the page's weight, a move on the page and in JupyterLab.

- ``frames=``, ``grid=``: how many frames the page holds, and the grid's size (τ × T × fits);
- ``frames_s=``: computing them all through the lab pipeline (best of the repeats), and
  ``render_s=`` writing the static explorer (its figure layers and readouts);
- ``explorer_bytes=``, ``page_bytes=``, ``other_page_bytes=``: the explorer's output in the built page
  (with the widget state the build keeps), the page, and the largest page without an explorer;
- ``switch_ms_median=``, ``switch_ms_max=``: a slider move on the built page in Chromium, from the
  input event until two frames have been painted (every outside request refused);
- ``redraw_s_median=``, ``redraw_s_max=``: a key press on the τ slider in JupyterLab (after Run All)
  until K shows the new design, computed by the kernel through the pipeline.

Run from the project folder with the project environment, after ``make book``::

    .venv/bin/python benchmarks/bench_explore.py [--repeat N] [--moves N] [--no-jupyterlab]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from browser import chromium, jupyterlab  # noqa: E402  (the tests' own Chromium and JupyterLab)

PAGE = ROOT / "_build" / "html" / "book" / "10_explore.html"

_SWITCH_JS = """
async ([index, step]) => {
  const s = document.querySelectorAll('.labkit-explorer input.labkit-explorer-slider')[index];
  const v = Number(s.value), next = (v + step > Number(s.max) || v + step < 0) ? v - step : v + step;
  const t0 = performance.now();
  s.value = String(next);
  s.dispatchEvent(new Event('input'));
  await new Promise(r => requestAnimationFrame(() => requestAnimationFrame(r)));
  return performance.now() - t0;
}
"""


def compute() -> dict[str, float]:
    """The frames' compute and the static explorer's rendering, s."""
    from labkit import explore, plots
    from labkit.lab import Lab
    from labkit.tools.explorer import explorer

    lab = Lab.load()
    ex = explore.exploration(lab)
    ex.frame(ex.grid.lab)  # imports and first calls out of the measurement
    t0 = time.perf_counter()
    frames = ex.frames()
    t1 = time.perf_counter()
    explorer(ex, plots.explorer_figure(ex), frames, live=False)
    t2 = time.perf_counter()
    g = ex.grid
    return {"frames": len(frames), "grid": f"{len(g.tau_s)}x{len(g.T_s)}x{len(g.fits)}", "frames_s": t1 - t0,
            "render_s": t2 - t1}


def page(moves: int) -> dict[str, float]:
    """The built page: its weight and the time a slider move takes to show."""
    inside = PAGE.parents[1].resolve().as_uri() + "/"
    refused = []
    with chromium() as browser:
        p = browser.new_page(viewport={"width": 1200, "height": 1600})
        p.route("**/*", lambda r: r.continue_() if r.request.url.startswith(inside)
                else (refused.append(r.request.url), r.abort()))
        p.goto(PAGE.as_uri(), wait_until="load")
        p.wait_for_selector(".labkit-explorer[data-ready]")
        weight = p.evaluate("""() => {
            const bytes = s => new TextEncoder().encode(s).length;
            const state = document.querySelector('script[type="application/vnd.jupyter.widget-state+json"]');
            return bytes(document.querySelector('.labkit-explorer').outerHTML) + (state ? bytes(state.outerHTML) : 0);
        }""")
        times = [p.evaluate(_SWITCH_JS, [i % 2, 1 + i % 3]) for i in range(moves)]
    if refused:
        raise SystemExit(f"the page asked for {refused[:3]}")
    others = [f.stat().st_size for f in PAGE.parent.glob("*.html") if f != PAGE]
    return {"explorer_bytes": weight, "page_bytes": PAGE.stat().st_size, "other_page_bytes": max(others),
            "switch_ms_median": statistics.median(times), "switch_ms_max": max(times)}


def lab_redraws(moves: int) -> dict[str, float]:
    """Key presses on the τ slider in JupyterLab after Run All, until K shows the new design."""
    with tempfile.TemporaryDirectory() as tmp, chromium() as browser, \
            jupyterlab([ROOT / "book" / PAGE.with_suffix(".ipynb").name], Path(tmp), env={"LABKIT_CONFIG": ""}) as url:
        p = browser.new_page(viewport={"width": 1280, "height": 1600})
        p.goto(f"{url}/lab?reset", wait_until="domcontentloaded")
        p.wait_for_function("() => window.jupyterapp && window.jupyterapp.commands.hasCommand('docmanager:open')",
                            timeout=60_000)
        p.evaluate("async () => { await window.jupyterapp.restored; }")
        p.evaluate("""async (path) => { const app = window.jupyterapp;
            const w = await app.commands.execute('docmanager:open', {path});
            await w.context.sessionContext.ready; await w.context.sessionContext.session.kernel.info;
            await app.commands.execute('notebook:run-all-cells'); }""", "book/10_explore.ipynb")
        K = p.locator('.jp-OutputArea .labkit-explorer [data-readout="K"]')
        K.wait_for(timeout=300_000)
        p.locator(".jp-OutputArea .labkit-explorer .noUi-handle").first.focus()
        times = []
        for i in range(moves):
            before = K.inner_text()
            t0 = time.perf_counter()
            p.keyboard.press("ArrowLeft" if (i // 4) % 2 == 0 else "ArrowRight")
            p.wait_for_function("(b) => document.querySelector('.jp-OutputArea .labkit-explorer "
                                "[data-readout=\"K\"]').innerText !== b", arg=before, timeout=30_000)
            times.append(time.perf_counter() - t0)
    return {"redraw_s_median": statistics.median(times), "redraw_s_max": max(times)}


def main() -> None:
    """Measure and print the figures."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeat", type=int, default=2)
    ap.add_argument("--moves", type=int, default=20)
    ap.add_argument("--no-jupyterlab", action="store_true")
    args = ap.parse_args()
    runs = [compute() for _ in range(args.repeat)]
    out = dict(runs[0], frames_s=min(r["frames_s"] for r in runs), render_s=min(r["render_s"] for r in runs))
    if not PAGE.is_file():
        raise SystemExit(f"{PAGE} is missing: run `make book` first")
    out.update(page(args.moves))
    if not args.no_jupyterlab:
        out.update(lab_redraws(args.moves))
    for key, value in out.items():
        print(f"{key}={value:.3f}" if isinstance(value, float) else f"{key}={value}")


if __name__ == "__main__":
    main()
