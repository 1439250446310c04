"""Headless Chromium for the checks of the built pages and of the notebooks in JupyterLab.

Playwright for Python drives the system Chromium (``/usr/bin/chromium``, or
``$LABKIT_CHROMIUM``) through ``executable_path``: no browser is downloaded. A check that
needs Chromium, or a built book, skips with a reason when it is missing, unless ``CI`` or
``LABKIT_BOOK_CHECK`` is set: then the absence is a failure.

:func:`jupyterlab` starts the project's own JupyterLab (the one in this environment, with
jupyterlab-myst) on a copy of the chapters in a temporary folder, with its settings,
workspaces and runtime files there too, so that a check never writes into the repository
or into the user's Jupyter configuration. Its kernels are the book build's warm kernels
(book/_ext/warm_kernels.py: forked from a parent that imported the chapters' packages once;
tests/test_warm_kernels.py shows them the kernels a cold start gives), which saves a second and
more of CPU a chapter; a launch the fork server is not like gets a cold kernel, as ``make lab``'s.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import shutil
import socket
import subprocess
import sys
import threading
import time
import urllib.request
from collections.abc import Callable, Iterator
from pathlib import Path

import pytest

from labkit.tools import handin, preflight

ROOT = Path(__file__).resolve().parents[1]
CHROMIUM = handin.chromium_named()
DEMANDED = bool(os.environ.get("CI") or os.environ.get("LABKIT_BOOK_CHECK"))


def notebook(path: Path, *sources: str) -> Path:
    """A chapter of a heading and one code cell per source, unexecuted, written to ``path`` (for the build's tests)."""
    cells = [{"cell_type": "markdown", "metadata": {}, "source": "# A chapter"}]
    cells += [{"cell_type": "code", "metadata": {}, "source": s, "outputs": [], "execution_count": None}
              for s in sources]
    path.write_text(json.dumps({"cells": cells, "metadata": {}, "nbformat": 4, "nbformat_minor": 5}),
                    encoding="utf-8")
    return path


def need(ok: bool, why: str) -> None:
    """Skip (or, when the checks are demanded, fail) with ``why`` unless ``ok``."""
    if not ok:
        if DEMANDED:
            pytest.fail(why)
        pytest.skip(why)


def toc_pages() -> list[str]:
    """The book's pages in reading order (docnames, e.g. ``book/03_ragazzini``: :func:`labkit.tools.preflight.toc_pages`)."""
    return preflight.toc_pages(ROOT)


@contextlib.contextmanager
def chromium() -> Iterator[object]:
    """A headless Chromium browser (Playwright ``Browser``)."""
    need(Path(CHROMIUM).is_file() or bool(shutil.which(CHROMIUM)),
         f"Chromium not found at {CHROMIUM}; install it with `apt-get install -y chromium`")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:  # pragma: no cover - playwright is a test dependency
        need(False, "playwright is not installed (pip install -e '.[test]')")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=str(shutil.which(CHROMIUM) or CHROMIUM), args=handin.CHROMIUM_ARGS)
        try:
            yield browser
        finally:
            browser.close()


#: What a page looks like once its scripts ran: images, typeset formulas, visible text.
_REPORT_JS = """
() => {
  const root = document.querySelector(%s) || document.body;
  const imgs = Array.from(root.querySelectorAll('img'));
  return {
    images: imgs.length,
    broken: imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src')),
    mjx: root.querySelectorAll('mjx-container').length,
    mathjax: !!(window.MathJax && window.MathJax.version),
    text: root.innerText,
  };
}
"""


def page_report(page: object, root: str = "main") -> dict:
    """Images, broken images, typeset formulas and text under the ``root`` selector of a loaded page."""
    return page.evaluate(_REPORT_JS % json.dumps(root))


def goto_typeset(page: object, path: Path) -> None:
    """Load a built page into the tab ``page`` and wait until MathJax has typeset it."""
    page.goto(path.as_uri(), wait_until="load")
    page.evaluate("() => (window.MathJax && MathJax.startup && MathJax.startup.promise) || null")


def open_pages(browser: object, paths: list[Path]) -> list[dict]:
    """Open built pages one after another in one tab, wait for MathJax to typeset each, and report on its main
    content (:func:`page_report`). One tab for all: a new tab for each page costs Chromium twice the CPU
    (a renderer started and MathJax compiled again each time)."""
    page = browser.new_page(viewport={"width": 1200, "height": 1600})
    try:
        reports = []
        for path in paths:
            goto_typeset(page, path)
            page.wait_for_timeout(200)
            reports.append(page_report(page, "main"))
        return reports
    finally:
        page.close()


#: The most words of text chapters 6 and 7 show on their built page (issue 21: the most important first).
PART_CHAPTER_WORDS = 1600


def page_words(source: str) -> int:
    """The words of a built page's text without its code cells (their source and their outputs).

    The page's article, each code cell taken out whole but for the captions of the figures it holds
    (a Markdown cell's caption, placed there by book/_ext/cell_figures.py); a formula counts as one
    word, and a word is anything with a letter or a digit in it.
    """
    from bs4 import BeautifulSoup

    article = BeautifulSoup(source, "html.parser").select_one("article")
    for element in article.select("script, style, .headerlink"):
        element.decompose()
    for formula in article.select("span.math, div.math"):
        formula.replace_with(" formula ")
    captions = []
    for cell in article.select("div.cell"):
        captions += [c.get_text(" ") for c in cell.select("figcaption")]
        cell.decompose()
    text = " ".join([article.get_text(" "), *captions])
    return sum(1 for w in text.split() if re.search(r"[^\W_]", w))


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


#: JupyterLab settings for the checks: no autosave (nothing is written back), no news popup,
#: and every cell in the page (no windowing, which leaves cells out of view out of the DOM).
_SETTINGS = {
    "@jupyterlab/notebook-extension:tracker": {"windowingMode": "none"},
    "@jupyterlab/docmanager-extension:plugin": {"autosave": False},
    "@jupyterlab/apputils-extension:notification": {"fetchNews": "false", "checkForUpdates": False},
}


#: JupyterLab's main with the book's warm kernels (book/_ext/warm_kernels.py): each notebook's kernel forked
#: from a parent that imported the chapters' packages once, as the book's build starts them (a kernel the fork
#: server is not like starts cold, as JupyterLab's own would).
_WARM_JUPYTERLAB = (
    "import importlib.util as u, sys; "
    f"s = u.spec_from_file_location('warm_kernels', {str(ROOT / 'book' / '_ext' / 'warm_kernels.py')!r}); "
    "m = u.module_from_spec(s); sys.modules[s.name] = m; s.loader.exec_module(m); "
    "from jupyterlab.labapp import main; sys.argv[0] = 'jupyter-lab'; "
    "import atexit; w = m.WarmKernels(); w.__enter__(); atexit.register(w.__exit__, None, None, None); "
    "sys.exit(main())"
)


@contextlib.contextmanager
def jupyterlab(notebooks: list[Path], workdir: Path, env: dict[str, str] | None = None,
               warm: bool = True) -> Iterator[str]:
    """Serve copies of ``notebooks`` with the project's JupyterLab; yield its base URL.

    Parameters
    ----------
    notebooks : list of Path
        The chapters, copied into ``workdir/book`` (so their folder is called ``book`` as
        in the repository, and the originals are never touched).
    workdir : Path
        A temporary folder for the copies and for every file JupyterLab writes.
    env : dict, optional
        Extra environment of the server and so of its kernels (``LABKIT_CONFIG``).
    warm : bool
        Kernels forked from the fork server (:data:`_WARM_JUPYTERLAB`), else started as ``make lab``
        starts them.
    """
    book = workdir / "book"
    book.mkdir(parents=True, exist_ok=True)
    for nb in notebooks:
        shutil.copy2(nb, book / nb.name)
    settings = workdir / "settings"
    settings.mkdir(exist_ok=True)
    (settings / "overrides.json").write_text(json.dumps(_SETTINGS), encoding="utf-8")
    port = _free_port()
    environ = dict(os.environ)
    environ.update({
        "JUPYTER_CONFIG_DIR": str(workdir / "config"),
        "JUPYTER_RUNTIME_DIR": str(workdir / "runtime"),
        "JUPYTERLAB_SETTINGS_DIR": str(workdir / "user-settings"),
        "JUPYTERLAB_WORKSPACES_DIR": str(workdir / "workspaces"),
        "IPYTHONDIR": str(workdir / "ipython"),
        "MPLCONFIGDIR": str(workdir / "mpl"),
    })
    environ.update(env or {})
    cmd = [
        sys.executable, *(["-c", _WARM_JUPYTERLAB] if warm else ["-m", "jupyterlab"]), "--no-browser", f"--port={port}",
        "--ip=127.0.0.1",
        "--IdentityProvider.token=", "--ServerApp.password=", "--ServerApp.disable_check_xsrf=True",
        f"--ServerApp.root_dir={workdir}", f"--LabApp.app_settings_dir={settings}",
        "--LabServerApp.app_settings_dir=" + str(settings), "--LabApp.expose_app_in_browser=True",
        *(["--KernelProvisionerFactory.default_provisioner_name=labkit-warm-kernel"] if warm else []),
    ]
    if os.geteuid() == 0:
        cmd.append("--allow-root")
    log = (workdir / "jupyterlab.log").open("w")
    proc = subprocess.Popen(cmd, env=environ, stdout=log, stderr=subprocess.STDOUT, cwd=workdir)
    url = f"http://127.0.0.1:{port}"
    try:
        deadline = time.monotonic() + 60
        while True:
            try:
                with urllib.request.urlopen(f"{url}/api/status", timeout=2):
                    break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    log.flush()
                    raise RuntimeError(f"JupyterLab did not start: {(workdir / 'jupyterlab.log').read_text()[-800:]}")
                time.sleep(0.2)
        yield url
    finally:
        proc.terminate()
        try:
            proc.wait(timeout=20)
        except subprocess.TimeoutExpired:  # a loaded machine: the server has not stopped yet
            proc.kill()
            proc.wait()  # reaped, or its Popen warns (an error here) that it is still running
        log.close()


#: The rendered notebook: text, typeset formulas, output images, and what must not be there.
_NOTEBOOK_JS = """
() => {
  const notebook = window.jupyterapp.shell.currentWidget.content;
  const nb = notebook.node;
  // the elements the reader sees: none in a cell that a marker of labkit.display.only hides (by its
  // style, or by its marker: jupyterlab-myst renders the notebook's expressions again, cell by cell,
  // for a while after Run All, and a hidden cell shows for a moment each time its style is replaced)
  const all = sel => Array.from(nb.querySelectorAll(sel)).filter(e => {
    const cell = e.closest('.jp-Cell');
    return !cell || (getComputedStyle(cell).display !== 'none' && !cell.querySelector('.labkit-only-hidden'));
  });
  const cells = Array.from(nb.querySelectorAll('.jp-CodeCell'));
  const models = notebook.widgets.filter(w => w.model.type === 'code').map(w => w.model);
  // what the reader sees: rendered Markdown and the outputs (not the code cells' source)
  const shown = all(
    '.jp-MarkdownCell .jp-InputArea > .myst, .jp-MarkdownCell .jp-RenderedMarkdown, .jp-OutputArea');
  return {
    text: shown.map(e => e.innerText).join('\\n'),
    // formulas: jupyterlab-myst typesets Markdown with KaTeX, JupyterLab typesets outputs with MathJax
    formulas: all('.katex').length + all('mjx-container').length,
    images: all('.jp-OutputArea-output img').length,
    loaded: all('.jp-OutputArea-output img').filter(i => i.complete && i.naturalWidth > 0).length,
    errors: Array.from(nb.querySelectorAll(
      '.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.stderr"], ' +
      '.jp-OutputArea-output[data-mime-type="application/vnd.jupyter.error"], .myst-RenderedExpressionError'
    )).map(e => e.innerText.slice(0, 300)),
    // figures: jupyterlab-myst's numbered figure directives of the Markdown cells, each with its
    // number ("Figure 2.1:"), its caption without the formulas, and whether the code cell right
    // above it shows a loaded image (the figure's image is that cell's output); jupyterlab-myst
    // renders a numbered table directive as a <figure> too, which the book does not: not counted
    figures: all('.jp-MarkdownCell figure').filter(f => !f.querySelector('table')).map(f => {
      const all = Array.from(nb.querySelectorAll('.jp-Cell'));
      const above = all[all.indexOf(f.closest('.jp-Cell')) - 1];
      const img = above && above.classList.contains('jp-CodeCell') ? above.querySelector('.jp-OutputArea-output img') : null;
      const caption = f.querySelector('figcaption');
      const label = caption && caption.querySelector('a[href="#' + f.id + '"]');
      const words = caption ? caption.cloneNode(true) : null;
      if (words) { words.querySelectorAll('.katex').forEach(k => k.remove()); const l = words.querySelector('a[href="#' + f.id + '"]'); if (l) l.remove(); }
      return {id: f.id, label: label ? label.innerText : '', caption: words ? words.textContent : '',
              image: !!(img && img.complete && img.naturalWidth > 0)};
    }),
    // cross-references jupyterlab-myst resolved ([target, text]), and those it could not (a warning sign)
    references: all('.jp-MarkdownCell a.hover-link[href^="#"]')
      .map(a => [a.getAttribute('href').slice(1), a.innerText]),
    unresolved: all('.jp-MarkdownCell [title="Cross Reference Not Found"]')
      .map(e => e.innerText.slice(0, 80)),
    // each code cell: collapsed (its source behind a placeholder) or not, and its first line
    code: cells.map(c => {
      const placeholder = c.querySelector('.jp-Cell-inputWrapper .jp-InputPlaceholder');
      const lines = placeholder ? [placeholder.innerText] : Array.from(c.querySelectorAll('.jp-InputArea .cm-line')).map(l => l.textContent);
      return {collapsed: !!placeholder, first: (lines.find(l => l.trim()) || '').trim()};
    }),
    // inline expressions of the Markdown whose output is not rendered yet (an HTML one waits until the
    // notebook is trusted, which Run All makes it: until then a marker that hides its cell does not)
    pending: nb.querySelectorAll('.jp-MarkdownCell .not-prose.inline-block:empty').length,
    // read from the cells' models: a collapsed cell shows no prompt
    running: models.filter(m => m.executionState === 'running').length,
    unrun: models.filter(m => m.executionCount === null).length,
  };
}
"""


#: What Run All still waits for, read from the cells' models (cheap: no layout), polled until nothing runs or
#: waits (or a cell failed); then :data:`_NOTEBOOK_JS` reads the page until it has settled.
_BUSY_JS = """
() => {
  const notebook = window.jupyterapp.shell.currentWidget.content;
  const models = notebook.widgets.filter(w => w.model.type === 'code').map(w => w.model);
  const failed = models.some(m => Array.from({length: m.outputs.length}, (_, i) => m.outputs.get(i))
    .some(o => o.type === 'error'));
  return !failed && (models.some(m => m.executionState === 'running') || models.some(m => m.executionCount === null));
}
"""


#: What must agree in five looks in a row for a notebook to have settled (:func:`run_all`).
_SETTLED = ("text", "formulas", "images", "loaded", "figures")


#: No animation or transition on the JupyterLab page: its spinners and the editor's blinking cursor repaint
#: the page many times a second for as long as it is open (in headless Chromium a fifth of a core, idle),
#: and nothing the checks read depends on them.
_STILL = "*, *::before, *::after { animation: none !important; transition: none !important; }"


#: Open a notebook in the running JupyterLab app and wait until its kernel is up.
_OPEN_JS = """
async (path) => {
  const app = window.jupyterapp;
  const widget = await app.commands.execute('docmanager:open', {path});
  await widget.context.ready;
  await widget.context.sessionContext.ready;
  await widget.context.sessionContext.session.kernel.info;
  return true;
}
"""

#: Ask the server to shut the current notebook's kernel down, and close the notebook (no dialog:
#: nothing was saved). The shutdown is not waited for: the next chapter has its own kernel.
_CLOSE_JS = """
() => {
  const widget = window.jupyterapp.shell.currentWidget;
  widget.context.sessionContext.shutdown().catch(() => {});
  widget.dispose();
}
"""


def _start_session(url: str, path: str) -> threading.Thread:
    """Start, in the background, the server's session (and kernel) for the notebook at ``path``.

    JupyterLab, opening that notebook later, joins the session the server already has for its
    path instead of starting a kernel then: so the next chapter's kernel starts while one runs.
    """
    body = json.dumps({"path": path, "type": "notebook", "name": path.rsplit("/", 1)[-1],
                       "kernel": {"name": "python3"}}).encode()
    request = urllib.request.Request(f"{url}/api/sessions", data=body, method="POST",
                                     headers={"Content-Type": "application/json"})

    def start() -> None:
        try:
            with urllib.request.urlopen(request, timeout=60) as reply:
                reply.read()
        except OSError:  # then JupyterLab starts the kernel itself when it opens the notebook
            pass

    thread = threading.Thread(target=start, daemon=True)
    thread.start()
    return thread


#: How long a notebook that has settled but is not ``ready`` yet is looked at again before it is reported as it
#: is (jupyterlab-myst may render the Markdown, and Chromium decode an image, well after the cells have run
#: and the text has stopped changing: on a fresh clone, seconds after).
READY_GRACE_S = 20.0


def run_all(browser: object, url: str, notebooks: list[str], timeout_s: float = 300.0,
            ready: Callable[[str, dict], bool] | None = None) -> dict[str, dict]:
    """Open each ``book/<notebook>`` in JupyterLab, Run All Cells, and report what it then shows.

    One JupyterLab page (its app loaded once, exposed to the page as ``window.jupyterapp``)
    opens the notebooks one after another, each with its own kernel, shut down when done; the
    next notebook's kernel is started on the server while one runs.
    The menu's Run ▸ Run All Cells is the command ``notebook:run-all-cells``.
    A notebook is reported once nothing runs, every inline expression is shown, and five looks in a
    row (a second) agree on its text, formulas, images and figures; with ``ready`` (the notebook's name
    and that report → whether it shows all it should: its page's checks), also not before it is ready,
    or :data:`READY_GRACE_S` after it first settled.

    Returns
    -------
    dict
        Notebook name → ``text`` (rendered Markdown and outputs, as the reader sees them),
        ``formulas`` (typeset formulas), ``images`` (output images), ``loaded`` (those decoded),
        ``errors`` (error and stderr outputs, failed ``{eval}``), ``figures`` (each numbered figure:
        ``id``, ``label`` "Figure 2.1:", ``caption`` without its formulas, ``image``: the cell above
        shows one), ``references`` (resolved cross-references: target, text), ``unresolved`` (those
        shown with a warning sign), ``code`` (each code cell: ``collapsed``, ``first`` line) and
        ``seconds`` (from opening to the last look).
    """
    reports: dict[str, dict] = {}
    page = browser.new_page(viewport={"width": 1280, "height": 1600})
    try:
        page.goto(f"{url}/lab?reset", wait_until="domcontentloaded")
        page.wait_for_function("() => window.jupyterapp && window.jupyterapp.commands.hasCommand('docmanager:open')"
                               " && window.jupyterapp.commands.hasCommand('notebook:run-all-cells')", timeout=60_000)
        page.evaluate("async () => { await window.jupyterapp.restored; }")
        page.add_style_tag(content=_STILL)
        starting = _start_session(url, f"book/{notebooks[0]}") if notebooks else None
        for i, name in enumerate(notebooks):
            started = time.monotonic()
            deadline = started + timeout_s
            starting.join(timeout_s)
            page.evaluate(_OPEN_JS, f"book/{name}")
            if i + 1 < len(notebooks):
                starting = _start_session(url, f"book/{notebooks[i + 1]}")
            page.evaluate("() => window.jupyterapp.commands.execute('notebook:run-all-cells')")
            while page.evaluate(_BUSY_JS):  # the cells run: nothing on the page is final yet
                if time.monotonic() > deadline:
                    raise AssertionError(f"{name}: Run All did not finish in {timeout_s:.0f} s")
                page.wait_for_timeout(200)
            last, alike, waiting_since = None, 0, None
            while True:
                if time.monotonic() > deadline:
                    raise AssertionError(f"{name}: Run All did not finish in {timeout_s:.0f} s")
                page.wait_for_timeout(200)
                report = page.evaluate(_NOTEBOOK_JS)
                # not done while a cell runs or waits, unless one failed (Run All stops there), nor while
                # an expression of the Markdown is still to show
                if report["running"] or (report["unrun"] and not report["errors"]) or report["pending"]:
                    continue
                # Markdown renders (and its math is typeset) once the cells above it have run, an image
                # shows once decoded: done when five looks in a row agree
                same = last is not None and all(last[k] == report[k] for k in _SETTLED)
                last, alike = report, (alike + 1 if same else 0)
                if alike < 4:   # a second: the Markdown after the last cell, and the markers' styles, have settled
                    continue
                if ready is None or ready(name, report):
                    break
                waiting_since = waiting_since or time.monotonic()
                if time.monotonic() - waiting_since > READY_GRACE_S:
                    break   # reported as it is: the checks say what it lacks
            report["seconds"] = time.monotonic() - started
            reports[name] = report
            page.evaluate(_CLOSE_JS)
    finally:
        page.close()
    return reports
