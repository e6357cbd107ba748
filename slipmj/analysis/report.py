"""One self-contained HTML page for one or more run folders (``slipmj report``).

Images are embedded as base64 PNG, so the page can be mailed or archived alone.
Runs of the same experiment (same ``name``) on different backends are shown side by
side, 1-D first, then MuJoCo. Per run the page shows every figure in ``figures/``,
the Pareto summary, the feasible gains if the config has bounds, the PNG snapshots in
``snapshots/`` (optional), a cross-validation table from ``crossval.json`` (optional)
and the resolved config.

``crossval.json`` may hold a list of flat objects (one table row each), an object
with such a list under ``rows``, or a flat object (shown as key/value rows).
"""

from __future__ import annotations

import base64
import html
import json
from dataclasses import dataclass, field
from pathlib import Path

from slipmj.core.feasible import analyse_fronts, describe
from slipmj.errors import DamagedFileError, RunFolderError
from slipmj.experiments.store import CONFIG, PARETO, RunFolder

_BACKEND_ORDER = {"1d": 0, "mujoco": 1}
_BACKEND_NAME = {"1d": "1-D model", "mujoco": "MuJoCo"}


@dataclass
class RunInfo:
    path: Path
    config: dict
    config_text: str
    run: dict = field(default_factory=dict)
    figures: list = field(default_factory=list)  # Paths
    snapshots: list = field(default_factory=list)  # Paths
    crossval: object = None
    crossval_name: str = ""
    fronts: list = field(default_factory=list)  # summaries per group
    pareto: list = field(default_factory=list)  # rows of pareto.csv

    @property
    def name(self) -> str:
        return str(self.config.get("name", self.path.name))

    @property
    def backend(self) -> str:
        return str(self.config.get("backend", "?"))


def collect(run_dir) -> RunInfo:
    """Everything the report shows about one run folder.

    Every file is read through the folder's manifest (:meth:`RunFolder.read_bytes`), so
    a damaged file, or one another run left there, is an error that names it.
    """
    folder = RunFolder(run_dir)
    folder.require_folder()
    path = folder.path
    if not folder.expects(CONFIG):
        raise RunFolderError(f"{path}: no {CONFIG} (not a slipmj run folder)")
    info = RunInfo(path, folder.config(), folder.config_text())
    info.run = folder.run_info()
    info.figures = folder.figures()
    info.snapshots = folder.snapshots()
    listed = folder.listed("crossval") if folder.manifest() is not None else None
    names = listed if listed is not None else sorted(p.name for p in path.glob("crossval*.json"))
    for name in [n for n in names if n.endswith(".json")][:1]:
        data = folder.read_bytes(name)
        try:
            info.crossval = json.loads(data.decode("utf-8"))
        except ValueError as err:  # UnicodeDecodeError is a ValueError too
            raise DamagedFileError(path / name, f"not valid JSON ({err})") from None
        info.crossval_name = name
    if folder.expects(PARETO):
        info.pareto = folder.read_table(PARETO)
        info.fronts = _front_summary(info.pareto)
    return info


def _front_summary(pareto_rows: list[dict]) -> list[dict]:
    groups: dict = {}
    for r in pareto_rows:
        groups.setdefault((r["case"], r["label"], r["controller"]), []).append(r)
    out = []
    for (_case, label, ctrl), rows in groups.items():
        mnf = [r["mnf"] for r in rows]
        tsd = [r["tsd"] for r in rows]
        out.append(
            {
                "controller": ctrl.upper(),
                "variation": label or "nominal",
                "points": len(rows),
                "MNF range (N)": f"{min(mnf):.4g} .. {max(mnf):.4g}",
                "TSD range (m)": f"{min(tsd):.4g} .. {max(tsd):.4g}",
            }
        )
    return out


def _img(path: Path, alt: str) -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def _table(rows: list[dict]) -> str:
    if not rows:
        return "<p><em>empty</em></p>"
    keys = list(dict.fromkeys(k for r in rows for k in r))
    head = "".join(f"<th>{html.escape(str(k))}</th>" for k in keys)
    body = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_cell(r.get(k)))}</td>" for k in keys) + "</tr>"
        for r in rows
    )
    return f"<table><tr>{head}</tr>{body}</table>"


def _cell(v) -> str:
    if v is None:
        return ""
    if isinstance(v, float):
        return f"{v:.6g}"
    if isinstance(v, (dict, list)):
        return json.dumps(v)
    return str(v)


def _crossval_html(data) -> str:
    if isinstance(data, dict) and isinstance(data.get("rows"), list):
        extra = {k: v for k, v in data.items() if k != "rows"}
        return (
            _table([{"key": k, "value": v} for k, v in extra.items()]) if extra else ""
        ) + _crossval_html(data["rows"])
    if isinstance(data, list) and all(isinstance(r, dict) for r in data):
        return _table(data)
    if isinstance(data, dict):
        return _table([{"key": k, "value": v} for k, v in data.items()])
    return f"<pre>{html.escape(json.dumps(data, indent=2))}</pre>"


def _feasible_html(info: RunInfo) -> str:
    bounds = info.config.get("bounds")
    if not bounds or not info.pareto:
        return ""
    try:
        if not isinstance(bounds, dict):
            raise TypeError
        max_force, max_slip = float(bounds["max_force"]), float(bounds["max_slip"])
        if not (max_force > 0 and max_slip > 0):
            raise ValueError
    except (KeyError, TypeError, ValueError):
        raise DamagedFileError(
            info.path / CONFIG, "bounds: expected max_force and max_slip numbers"
        ) from None
    parts = []
    for g, f in analyse_fronts(info.pareto, max_force=max_force, max_slip=max_slip):
        title = g["controller"].upper() + (f" ({g['label']})" if g["label"] else "")
        parts.append(describe(f, title, limit=10))
    return "<h4>Feasible gains</h4><pre>" + html.escape("\n\n".join(parts)) + "</pre>"


def _run_column(info: RunInfo) -> str:
    run = info.run
    meta = (
        f"<p><code>{html.escape(str(info.path))}</code> &mdash; "
        f"{run.get('pairs', '?')} simulations in {run.get('chunks', '?')} chunks, "
        f"last run {run.get('seconds', '?')} s "
        f"({run.get('computed_chunks', '?')} computed, {run.get('reused_chunks', '?')} "
        f"reused), finished {html.escape(str(run.get('finished', '?')))}</p>"
    )
    out = [meta]
    if info.fronts:
        out.append("<h4>Pareto fronts</h4>" + _table(info.fronts))
    out.append(_feasible_html(info))
    if info.crossval is not None:
        out.append(
            f"<h4>Cross-validation ({html.escape(info.crossval_name)})</h4>"
            + _crossval_html(info.crossval)
        )
    if info.snapshots:
        out.append(
            "<h4>Snapshots</h4>"
            + "".join(
                f"<figure>{_img(p, p.name)}<figcaption>{html.escape(p.name)}</figcaption></figure>"
                for p in info.snapshots
            )
        )
    out.append(
        "<details><summary>config.yaml</summary><pre>"
        + html.escape(info.config_text)
        + "</pre></details>"
    )
    return "".join(out)


_CSS = """
body{font-family:sans-serif;margin:1.5em;max-width:1800px}
h2{border-bottom:1px solid #999;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;
font-size:90%;text-align:right}th{background:#eee}
.row{display:flex;gap:1em;align-items:flex-start}.col{flex:1;min-width:0}
img{max-width:100%;height:auto}figure{margin:.5em 0}pre{background:#f6f6f6;padding:.5em;
overflow-x:auto;font-size:85%}
"""


@dataclass(frozen=True)
class Lead:
    """A section at the top of the page, before the runs: a heading, a paragraph and
    images ``[(path, caption)]`` (what ``slipmj quickstart`` shows first)."""

    title: str
    text: str = ""
    images: tuple = ()

    def html(self) -> str:
        figs = "".join(
            f"<figure>{_img(Path(p), c)}<figcaption>{html.escape(c)}</figcaption></figure>"
            for p, c in self.images
        )
        return f"<h2>{html.escape(self.title)}</h2><p>{html.escape(self.text)}</p>{figs}"


def build_html(run_dirs, *, lead=()) -> str:
    """The report page for ``run_dirs`` (paths of run folders), after ``lead`` sections."""
    infos = [collect(d) for d in run_dirs]
    by_name: dict[str, list[RunInfo]] = {}
    for info in infos:
        by_name.setdefault(info.name, []).append(info)
    sections = []
    toc = []
    for name in sorted(by_name):
        runs = sorted(by_name[name], key=lambda r: (_BACKEND_ORDER.get(r.backend, 9), str(r.path)))
        anchor = html.escape(name)
        desc = html.escape(str(runs[0].config.get("description", "")))
        toc.append(
            f'<li><a href="#{anchor}">{anchor}</a> &mdash; {desc} '
            f"({', '.join(_BACKEND_NAME.get(r.backend, r.backend) for r in runs)})</li>"
        )
        header = "".join(
            f'<div class="col"><h3>{_BACKEND_NAME.get(r.backend, r.backend)}</h3></div>'
            for r in runs
        )
        fig_names = list(dict.fromkeys(p.name for r in runs for p in r.figures))
        rows = []
        for fig in fig_names:
            cells = []
            for r in runs:
                match = [p for p in r.figures if p.name == fig]
                cells.append(
                    f'<div class="col"><figure>{_img(match[0], fig)}<figcaption>'
                    f"{html.escape(fig)}</figcaption></figure></div>"
                    if match
                    else '<div class="col"><p><em>not drawn</em></p></div>'
                )
            rows.append(f'<div class="row">{"".join(cells)}</div>')
        details = "".join(f'<div class="col">{_run_column(r)}</div>' for r in runs)
        sections.append(
            f'<h2 id="{anchor}">{anchor}</h2><p>{desc}</p>'
            f'<div class="row">{header}</div>{"".join(rows)}'
            f'<div class="row">{details}</div>'
        )
    return (
        "<!DOCTYPE html><html><head><meta charset='utf-8'><title>slipmj report</title>"
        f"<style>{_CSS}</style></head><body><h1>slipmj report</h1>"
        f"{''.join(section.html() for section in lead)}"
        f"<ul>{''.join(toc)}</ul>{''.join(sections)}</body></html>"
    )


def find_runs(root="runs") -> list[Path]:
    """Run folders (holding config.yaml) directly under ``root``."""
    root = Path(root)
    return sorted(p.parent for p in root.glob("*/config.yaml")) if root.is_dir() else []
