"""Benchmark of ``labkit class-check`` (issue 25): 300 labs, a few dozen distinct ones copied, with 2 jobs.

Makes a class folder of ``--labs`` student folders (default 300) from ``--distinct`` distinct labs
(default 30) made with the shipped step tests and the virtual rig: runs made with the lab's own
design (for several τ), with rival designs (another B), with 2K typed for K, labs before their
session, and broken lab files. Each distinct lab is copied into ``labs / distinct`` folders. Then
runs ``labkit class-check DIR --jobs 2`` as a child process (its output a pipe), and prints::

    wall_s=<wall time of the command>  cpu_s=<CPU time of it and its workers>
    load_average=<1, 5 and 15 min load averages before it ran>  cores=<cores of the machine>
    rows=<rows of class-check.csv>  truth_ok=<rows whose verdicts and ran B are the truth's>
    summary=<the command's one line of output>
    html_rows=<rows Chromium shows offline>  html_summary=<yes if the page shows the summary>

The truth is what the script made each run with: a row agrees when its lab verdict and each
Part's verdict are the truth's and each recorded Part's ran B is the B of the design that made
the run, within 3 standard errors and the verdict's 1.5 %. Exits with status 1 when a row does not
agree, the page does not show every row, or the command fails; the time is reported, not judged.

Run: ``.venv/bin/python benchmarks/bench_class_check.py [--labs 300] [--distinct 30] [--jobs 2]``.
Not a test (the tests check a small class). Chromium: /usr/bin/chromium through Playwright.
"""

from __future__ import annotations

import argparse
import csv
import dataclasses
import os
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "tests"))

from test_class_check import design_of, rival, student_lab  # noqa: E402 - the tests' own class maker

from labkit.tools import handin  # noqa: E402

CHROMIUM = handin.chromium_named()


def make_class(root: Path, n_labs: int, n_distinct: int) -> dict[str, dict]:
    """Write the class folder; return each student's truth (verdict, part verdicts, ran B per Part)."""
    base = design_of()
    made_with = []  # (kind, lab kwargs, truth)
    taus = (0.035, 0.041, 0.045, 0.05)
    for i in range(n_distinct):
        kind = ("made", "made", "rival", "made", "two_K", "before", "rival", "broken")[i % 8]
        tau = taus[i % len(taus)]
        lab = design_of(tau=tau)
        c = lab.controller
        if kind == "made":
            spec = dict(controller_a=c, controller_b=c, tau=tau)
            truth = dict(verdict="made", part_a="made", part_b="made", ran_B_a=base.B, ran_B_b=base.B)
        elif kind == "rival":
            factor = (0.9, 1.1, 1.2)[i % 3]
            other = rival(lab, factor)
            spec = dict(controller_a=other, controller_b=other, tau=tau)
            truth = dict(verdict="not made", part_a="not made", part_b="not made", ran_B_a=factor * base.B,
                         ran_B_b=factor * base.B)
        elif kind == "two_K":
            spec = dict(controller_a=dataclasses.replace(c, two_K=2 * c.two_K), controller_b=c, tau=tau)
            truth = dict(verdict="not made", part_a="not made", part_b="made", ran_B_a=base.B, ran_B_b=base.B)
        elif kind == "before":
            spec = dict(tau=tau)
            truth = dict(verdict="not recorded", part_a="not recorded", part_b="not recorded")
        else:
            spec = dict(tau=tau)
            truth = dict(verdict="error")
        made_with.append((kind, spec, truth))
    truths = {}
    distinct_dir = root.parent / f"{root.name}-distinct"
    for i, (kind, spec, truth) in enumerate(made_with):
        lab_file = student_lab(distinct_dir / f"lab{i:02d}", seed=1000 + 10 * i, **spec)
        if kind == "broken":
            lab_file.write_text(lab_file.read_text().replace("gear_ratio = 38.4", "gear_ratio = -38.4"))
    for k in range(n_labs):
        i = k % n_distinct
        student = f"s{k:03d}"
        shutil.copytree(distinct_dir / f"lab{i:02d}", root / student)
        truths[student] = made_with[i][2]
    shutil.rmtree(distinct_dir)
    return truths


def agrees(row: dict[str, str], truth: dict) -> bool:
    if row["verdict"] != truth["verdict"]:
        return False
    if truth["verdict"] == "error":
        return row["status"] == "error"
    for part in ("part_a", "part_b"):
        if row[f"{part}_verdict"] != truth[part]:
            return False
        B = truth.get(f"ran_B_{part[-1]}")
        if B is not None:
            got, se = float(row[f"{part}_ran_B"]), float(row[f"{part}_ran_B_stderr"])
            if abs(got - B) > 3 * se + 0.015 * B:
                return False
    return True


def page_rows(html_path: Path, summary: str) -> tuple[int, bool]:
    """Rows and summary as Chromium shows the page, offline (every request but the file itself refused)."""
    from playwright.sync_api import sync_playwright

    with sync_playwright() as pw:
        browser = pw.chromium.launch(executable_path=CHROMIUM, args=handin.CHROMIUM_ARGS)
        context = browser.new_context(offline=True)
        page = context.new_page()
        asked = []
        page.on("request", lambda r: asked.append(r.url))
        page.goto(html_path.as_uri())
        rows = page.locator("tbody tr").count()
        shown = summary in page.inner_text("body")
        browser.close()
    if [u for u in asked if not u.startswith("file:")]:
        raise SystemExit(f"the page asked for {asked}")
    return rows, shown


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--labs", type=int, default=300)
    ap.add_argument("--distinct", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp) / "class"
        truths = make_class(root, args.labs, args.distinct)
        load = os.getloadavg()
        cpu = resource.getrusage(resource.RUSAGE_CHILDREN)
        started = time.perf_counter()
        done = subprocess.run([sys.executable, "-m", "labkit.cli", "class-check", str(root), "--jobs", str(args.jobs)],
                              capture_output=True, text=True)
        wall = time.perf_counter() - started
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu_s = after.ru_utime + after.ru_stime - cpu.ru_utime - cpu.ru_stime
        if done.returncode != 0:
            print(done.stderr, file=sys.stderr)
            return 1
        with (root / "class-check.csv").open(newline="", encoding="utf-8") as fh:
            rows = list(csv.DictReader(fh))
        ok = sum(agrees(r, truths[r["student"]]) for r in rows)
        for r in [r for r in rows if not agrees(r, truths[r["student"]])][:3]:
            print("disagrees:", r["student"], truths[r["student"]], {k: v for k, v in r.items() if v and k != "flags"})
        summary = done.stdout.strip()
        html_rows, shown = page_rows(root / "class-check.html", summary)
    print(f"wall_s={wall:.2f}  cpu_s={cpu_s:.2f}")
    print(f"load_average={' '.join(f'{x:.2f}' for x in load)}  cores={os.cpu_count()}")
    print(f"rows={len(rows)}  truth_ok={ok}")
    print(f"summary={summary}")
    print(f"html_rows={html_rows}  html_summary={'yes' if shown else 'no'}")
    good = len(rows) == args.labs == ok == html_rows and shown and done.stdout.count("\n") == 1
    return 0 if good else 1


if __name__ == "__main__":
    sys.exit(main())
