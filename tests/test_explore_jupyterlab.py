"""Chapter 10's explorer in the project's JupyterLab: after Run All, moving τ redraws it and K follows.

The notebook runs in the project's own JupyterLab (tests/browser.py), with its ipywidgets extension;
the τ slider is moved with the keyboard, as a student moves it. Once the figure has been redrawn, K
and the slider's text must be those of the lab pipeline (``lab.with_values(tau=...)``, computed here)
for the τ the slider shows.

Skips with a reason when Chromium is missing, unless ``CI`` or ``LABKIT_BOOK_CHECK`` is set.
"""

from __future__ import annotations

import re
import warnings

import pytest

from browser import ROOT, chromium, jupyterlab

pytestmark = [pytest.mark.book, pytest.mark.xdist_group("jupyterlab")]

NOTEBOOK = ROOT / "book" / "10_explore.ipynb"

#: Open the notebook in the JupyterLab app, wait for its kernel, and Run All.
_RUN_ALL_JS = """
async (path) => {
  const app = window.jupyterapp;
  const widget = await app.commands.execute('docmanager:open', {path});
  await widget.context.sessionContext.ready;
  await widget.context.sessionContext.session.kernel.info;
  await app.commands.execute('notebook:run-all-cells');
}
"""

#: The explorer's state in the notebook: the sliders' texts, the readouts, the figure's frame layer.
_STATE_JS = """
() => {
  const root = document.querySelector('.jp-OutputArea .labkit-explorer');
  const readouts = {};
  root.querySelectorAll('[data-readout]').forEach(e => { readouts[e.dataset.readout] = e.innerText; });
  return {
    values: Array.from(root.querySelectorAll('.labkit-explorer-value')).map(e => e.innerText),
    readouts: readouts,
    layer: root.querySelector('.labkit-explorer-layer').innerHTML,
  };
}
"""


def _K_text(tau_s: float) -> str:
    from labkit import display
    from labkit.errors import LabkitWarning
    from labkit.lab import Lab

    with warnings.catch_warnings():
        warnings.simplefilter("ignore", LabkitWarning)
        return f"K = {display.number(Lab.load().with_values(tau=tau_s).outer.K_break, 'K')}"


def test_moving_tau_in_jupyterlab_redraws_and_K_follows(tmp_path):
    from labkit import display
    from labkit.lab import Lab

    lab = Lab.load()
    with chromium() as browser, jupyterlab([NOTEBOOK], tmp_path, env={"LABKIT_CONFIG": ""}) as url:
        page = browser.new_page(viewport={"width": 1280, "height": 1600})
        page.goto(f"{url}/lab?reset", wait_until="domcontentloaded")
        page.wait_for_function("() => window.jupyterapp && window.jupyterapp.commands.hasCommand('docmanager:open')",
                               timeout=60_000)
        page.evaluate("async () => { await window.jupyterapp.restored; }")
        page.evaluate(_RUN_ALL_JS, f"book/{NOTEBOOK.name}")
        explorer = page.locator(".jp-OutputArea .labkit-explorer")
        explorer.locator('[data-readout="K"]').wait_for(timeout=240_000)
        first = page.evaluate(_STATE_JS)
        assert first["values"][:2] == [f"τ = {display.number(lab.tau_s, 'tau')}", f"T = {display.number(lab.T_s, 'T')}"]
        assert first["readouts"]["K"] == _K_text(lab.tau_s)
        explorer.locator(".noUi-handle").first.focus()
        page.keyboard.press("ArrowLeft")
        page.wait_for_function("(before) => { const k = document.querySelector("
                               "'.jp-OutputArea .labkit-explorer [data-readout=\"K\"]'); return k.innerText !== before; }",
                               arg=first["readouts"]["K"], timeout=30_000)
        moved = page.evaluate(_STATE_JS)
        tau = float(re.fullmatch(r"τ = ([\d.]+) ms", moved["values"][0]).group(1)) / 1000
        assert tau < lab.tau_s and moved["values"][1] == first["values"][1]
        assert moved["layer"] != first["layer"], "the figure was not redrawn"
        assert moved["readouts"]["K"] == _K_text(tau)
