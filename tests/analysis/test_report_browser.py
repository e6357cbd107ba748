"""The report as a page people read: its sections, its numbers, and the page in a real
headless browser.

One module-scoped set of small runs, made as a user makes them (``slipmj run`` into the
default folders of a working folder): the Fig. 8 grid, the same experiment searched
(``--set sweep.method=search``), a robust run, a copy of the grid with a ladder-style
``claims.md`` and a run with MuJoCo snapshots; then one ``slipmj report`` of them all.

* Each set of settings has its own section (the search never shares the grid's, so no
  "not drawn" placeholders); the contents link every section.
* A robust run's feasible gains are the worst-case ones ``slipmj feasible`` lists (the
  same first pair), beside its robust front; its pareto.png draws the robust front of
  robust_pareto.csv.
* In Chromium (Debian's ``chromium``, driven by Playwright with that executable; the test
  skips, saying why, where either is missing): every image decodes, the console stays
  free of errors, nothing is wider than the window (at a desktop and a narrow width),
  and every link of the contents lands on its section.
"""

from __future__ import annotations

import csv
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

from slipmj.cli import main
from slipmj.experiments.store import RunFolder

EXPERIMENTS = Path(__file__).resolve().parents[2] / "experiments"
CHROMIUM = Path("/usr/bin/chromium")
#: How the browser is started: headless, and nothing it would fetch or sync on its own.
CHROMIUM_ARGS = [
    "--headless",
    "--no-sandbox",
    "--disable-gpu",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
]
GRID = ["--set", "sweep.kp.num=6", "--set", "sweep.ki.num=8"]
CLAIMS = """\
| rung | claim / measure | paper | L0 | rung | verdict |
|---|---|---|---|---|---|
| L1 | fig3: PI K_I=30, stops for K_P in | {10} | {10} | {10, 20} | fail |
"""


def _run(*args: str) -> None:
    assert main(["run", *args, "--quiet"]) == 0


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """The run folders (by role) and the report page of them, made in a working folder."""
    work = tmp_path_factory.mktemp("report")
    old = Path.cwd()
    import os

    os.chdir(work)
    try:
        fig08 = str(EXPERIMENTS / "fig08_mpi_pareto.yaml")
        _run(fig08, *GRID)
        folders = {"grid": work / "runs" / "fig08_mpi_pareto_1d_kp.num-6_ki.num-8"}
        try:
            import optuna  # noqa: F401

            _run(fig08, *GRID, "--set", "sweep.method=search", "--set", "sweep.budget=50")
            folders["search"] = next(
                p for p in (work / "runs").iterdir() if "method-search" in p.name
            )
        except ImportError:  # the search extra: its own checks skip
            pass
        _run(str(EXPERIMENTS / "robust_mpi.yaml"), *GRID)
        folders["robust"] = work / "runs" / "robust_mpi_1d_kp.num-6_ki.num-8"
        ladder = work / "runs" / "ladder_like"
        shutil.copytree(folders["grid"], ladder)
        (ladder / "claims.md").write_text(CLAIMS, encoding="utf-8")
        RunFolder(ladder).write_manifest(
            [*(RunFolder(folders["grid"]).manifest() or {}), "claims.md"]
        )
        folders["ladder"] = ladder
        # MuJoCo pictures of one gain pair (none without GL: the page has no strip then)
        _run(
            str(EXPERIMENTS / "fig03_pi_kp.yaml"),
            "--set", "duration=1.0", "--set", "sweep.kp=[10]",
            "--set", "snapshots.width=160", "--set", "snapshots.height=120",
        )  # fmt: skip
        folders["snapshots"] = next(
            p for p in (work / "runs").iterdir() if p.name.startswith("fig03")
        )
        page = work / "report.html"
        assert main(["report", *map(str, folders.values()), "--out", str(page)]) == 0
    finally:
        os.chdir(old)
    for f in folders.values():
        assert f.is_dir(), f
    return folders, page


def _section(page_text: str, anchor: str) -> str:
    start = page_text.index(f'<h2 id="{anchor}">')
    end = page_text.find("<h2 id=", start + 1)
    return page_text[start : end if end > 0 else None]


def test_each_set_of_settings_has_its_own_section(runs):
    folders, page = runs
    if "search" not in folders:
        pytest.skip("the search run needs Optuna (pip install -e '.[search]')")
    text = page.read_text(encoding="utf-8")
    heads = re.findall(r'<h2 id="([^"]+)">(.*?)</h2>', text)
    fig08 = [(a, h) for a, h in heads if h.startswith("fig08_mpi_pareto")]
    assert len(fig08) == 2, heads
    (grid_anchor, grid_head), (search_anchor, search_head) = fig08
    assert grid_head == "fig08_mpi_pareto"
    assert "sweep.method: search" in search_head and "sweep.budget: 50" in search_head, search_head
    grid, search = _section(text, grid_anchor), _section(text, search_anchor)
    assert "search.png" not in grid and "search.png" in search
    assert folders["search"].name in search and folders["search"].name not in grid
    assert "not drawn" not in text
    # the contents link every section, each anchor once
    anchors = [a for a, _ in heads]
    assert len(set(anchors)) == len(anchors)
    assert sorted(re.findall(r'<li><a href="#([^"]+)">', text)) == sorted(anchors)


def test_a_robust_report_lists_the_worst_case_gains_slipmj_feasible_lists(runs, capsys):
    folders, page = runs
    robust = folders["robust"]
    capsys.readouterr()
    assert main(["feasible", str(robust), "--limit", "3"]) == 0
    listed = capsys.readouterr().out.splitlines()
    assert "worst case over 125 plants" in listed[0], listed[0]
    first_pair = listed[2].split()  # K_P, K_I, worst MNF, worst TSD, margin
    text = page.read_text(encoding="utf-8")
    sec = text[text.index(str(robust)) :]
    block = sec[sec.index("<h4>Feasible gains") :]
    block = block[: block.index("</pre>")]
    assert "worst case over the 125 plants" in block
    rows = [line.split() for line in block.splitlines() if re.match(r"^\s+\d", line)]
    assert rows[0][:4] == first_pair[:4], (rows[0], first_pair)
    # the nominal plant's best pair is not the worst case's (what the report once listed)
    nominal = [
        r for r in csv.DictReader((robust / "pareto.csv").open()) if r["controller"] == "mpi"
    ]
    worst = list(csv.DictReader((robust / "robust_pareto.csv").open()))
    assert max(float(r["mnf"]) for r in worst) > max(float(r["mnf"]) for r in nominal)
    # the robust front's own table: its distinct worst cases and their ranges
    assert "<h4>Robust fronts (worst case over the 125 plants" in sec
    pts = np.unique(np.array([[float(r["mnf"]), float(r["tsd"])] for r in worst]).round(9), axis=0)
    assert f"<td>{len(worst)}</td>" in sec
    lo, hi = min(float(r["mnf"]) for r in worst), max(float(r["mnf"]) for r in worst)
    assert f"<td>{lo:.4g} .. {hi:.4g}</td>" in sec
    assert pts.shape[0] >= 1


def test_a_robust_pareto_figure_draws_the_robust_front(tmp_path):
    from slipmj.experiments import schema
    from slipmj.experiments.catalog import view_of
    from slipmj.experiments.runner import run_experiment
    from slipmj.figures import experiment as figures_of

    exp = schema.load(EXPERIMENTS / "robust_mpi.yaml", [g for g in GRID if g != "--set"])
    outcome = run_experiment(exp, tmp_path / "r", figures=False)
    fig = figures_of.build_pareto(view_of(exp), outcome.groups)
    assert fig.get_suptitle().endswith("worst case over 125 plants]"), fig.get_suptitle()
    ax = fig.axes[0]
    front = next(
        line for line in ax.lines if "robust (worst case) Pareto-optimal front" in line.get_label()
    )
    drawn = np.column_stack(front.get_data())  # (TSD, MNF)
    rows = list(csv.DictReader((tmp_path / "r" / "robust_pareto.csv").open()))
    table = np.unique(np.array([[float(r["tsd"]), float(r["mnf"])] for r in rows]), axis=0)
    assert np.allclose(np.unique(drawn, axis=0), table, rtol=1e-9, atol=0)
    assert any("nominal plant's front" in line.get_label() for line in ax.lines)


def test_a_ladder_runs_claims_table_is_in_the_report(runs):
    folders, page = runs
    text = page.read_text(encoding="utf-8")
    sec = text[text.index(str(folders["ladder"])) :]
    assert "<h4>The paper's claims on each rung (claims.md)</h4>" in sec
    head = (
        "<tr><th>rung</th><th>claim / measure</th><th>paper</th><th>L0</th><th>rung</th>"
        "<th>verdict</th></tr>"
    )
    assert head in sec, "every column, the two named rung too"
    assert "<td>{10, 20}</td><td>fail</td>" in sec


# -- the page in a real browser -------------------------------------------------------


@pytest.fixture(scope="module")
def browser():
    if not CHROMIUM.is_file():
        pytest.skip(f"no {CHROMIUM} (Debian's chromium package; .ci/install installs it as root)")
    sync_api = pytest.importorskip("playwright.sync_api", reason="playwright (the test extra)")
    with sync_api.sync_playwright() as p:
        chromium = p.chromium.launch(executable_path=str(CHROMIUM), args=CHROMIUM_ARGS)
        try:
            yield chromium
        finally:
            chromium.close()


@pytest.mark.parametrize("width, height", [(1280, 800), (760, 900)])
def test_the_report_reads_in_a_browser(runs, browser, width, height):
    _, page_path = runs
    page = browser.new_page(viewport={"width": width, "height": height})
    problems: list[str] = []
    page.on(
        "console",
        lambda m: (
            problems.append(f"console {m.type}: {m.text}")
            if m.type in ("error", "warning")
            else None
        ),
    )
    page.on("pageerror", lambda e: problems.append(f"page error: {e}"))
    try:
        page.goto(page_path.as_uri(), wait_until="load")
        images = page.evaluate(
            "[...document.images].map(i => [i.alt, i.complete, i.naturalWidth, i.naturalHeight])"
        )
        assert len(images) >= 8, images
        broken = [alt for alt, done, w, h in images if not (done and w > 0 and h > 0)]
        assert not broken, f"images that did not load: {broken}"
        # nothing wider than the window: the page never scrolls sideways, and no element
        # outside a box that scrolls on its own (tables, code) sticks out of it
        wide = page.evaluate(
            """() => {
            const doc = document.documentElement, W = doc.clientWidth, out = [];
            if (doc.scrollWidth > W) out.push('page ' + doc.scrollWidth);
            for (const el of document.body.querySelectorAll('*')) {
              if (el.closest('.wide, pre, details:not([open])')) continue;
              const r = el.getBoundingClientRect();
              if (r.width > 0 && r.right > W + 1) out.push(el.tagName + ' ' + Math.round(r.right));
            }
            return out.slice(0, 10);
            }"""
        )
        assert not wide, f"wider than the {width} px window: {wide}"
        links = page.evaluate(
            "[...document.querySelectorAll('ul a[href^=\"#\"]')].map(a => a.getAttribute('href'))"
        )
        assert len(links) >= 4, links
        for href in links:
            page.evaluate("window.scrollTo(0, 0)")
            page.click(f'ul a[href="{href}"]')
            top, scrolled, bottom = page.evaluate(
                """h => { const el = document.getElementById(h.slice(1));
                return el ? [el.getBoundingClientRect().top, window.scrollY,
                document.documentElement.scrollHeight - window.innerHeight] : [null, 0, 0]; }""",
                href,
            )
            assert top is not None, f"{href}: no element with that id"
            # the section's heading at the top of the window, or the page scrolled to its end
            assert abs(top) <= 2 or abs(scrolled - bottom) <= 2, (href, top, scrolled, bottom)
        assert not problems, problems
    finally:
        page.close()
