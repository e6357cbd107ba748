"""One self-contained HTML page for one or more run folders (``slipmj report``).

Images are embedded as base64 PNG, so the page can be mailed or archived alone.
Runs of the same experiment with the same settings form one section, 1-D first, then
MuJoCo; runs of the same experiment with other settings (a search beside the grid, the
lag started otherwise) each get a section of their own, headed by what differs. Each
figure is shown once per run, one run per row at full width, captioned with the
figure's own title and caption (the PNG's text chunks, written by
:func:`slipmj.figures.canvas.save_figure`). Per run the page then shows the Pareto
summary (gain pairs, distinct points and dropped runs), for a robust run the robust
front (worst case over the set), the feasible gains if the config has bounds (judged as
``slipmj feasible`` judges them: the worst case for a robust run), the realism ladder's
claims table (``claims.md``), the snapshots in ``snapshots/`` in time order as a strip
of thumbnails that open full size when clicked (no script), a cross-validation table
from ``crossval.json`` (optional) and the resolved config. A folder given twice is
shown once.

``crossval.json`` may hold a list of flat objects (one table row each), an object
with such a list under ``rows``, or a flat object (shown as key/value rows).
"""

from __future__ import annotations

import base64
import html
import io
import json
import re
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from slipmj.core.feasible import analyse_fronts, describe
from slipmj.core.pareto import quantize
from slipmj.errors import DamagedFileError, RunFolderError
from slipmj.experiments.robust_tables import ROBUST_PARETO, judged_front
from slipmj.experiments.store import CONFIG, PARETO, RESULTS, RunFolder
from slipmj.ladder.run_tables import CLAIMS_MD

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
    robust_fronts: list = field(default_factory=list)  # summaries of robust_pareto.csv
    judged: list = field(default_factory=list)  # the front feasible gains are judged by
    members: int | None = None  # a robust run's set size (judged is its worst case)
    claims: str = ""  # claims.md of a realism-ladder run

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
        except (ValueError, RecursionError) as err:  # UnicodeDecodeError is a ValueError
            raise DamagedFileError(path / name, f"not valid JSON ({err})") from None
        info.crossval_name = name
    if folder.expects(PARETO):
        info.pareto = folder.read_table(PARETO)
        info.fronts = _front_summary(info.pareto, _dropped(folder, info.config))
        info.judged, info.members = judged_front(folder)
        if folder.expects(ROBUST_PARETO):
            info.robust_fronts = _front_summary(info.judged, worst=True)
    if folder.expects(CLAIMS_MD):
        info.claims = folder.read_bytes(CLAIMS_MD).decode("utf-8", errors="replace")
    return info


def _dropped(folder: RunFolder, config: dict) -> dict | None:
    """Per (case, controller) the runs whose object left the grasp (results.csv's
    ``dropped``, MuJoCo only); None for a run that cannot drop (1-D) or says nothing."""
    if config.get("backend") != "mujoco" or not folder.expects(RESULTS):
        return None
    rows = folder.read_table(RESULTS)
    if not rows or "dropped" not in rows[0]:
        return None
    out: dict = {}
    for r in rows:
        key = (r["case"], r["controller"])
        out[key] = out.get(key, 0) + int(bool(r["dropped"]))
    return out


def _front_summary(
    pareto_rows: list[dict], dropped: dict | None = None, *, worst: bool = False
) -> list[dict]:
    """One row per front: its gain pairs, distinct points and ranges; ``dropped``: the
    group's dropped runs (:func:`_dropped`); ``worst``: the rows are a robust front's
    (MNF and TSD the worst case over the set)."""
    groups: dict = {}
    for r in pareto_rows:
        groups.setdefault((r["case"], r["label"], r["controller"]), []).append(r)
    out = []
    prefix = "worst " if worst else ""
    for (case, label, ctrl), rows in groups.items():
        mnf = [r["mnf"] for r in rows]
        tsd = [r["tsd"] for r in rows]
        # as the figures count them: a tied set of gain pairs is one distinct point
        distinct = len(np.unique(quantize(np.column_stack([mnf, tsd])), axis=0))
        row = {
            "controller": ctrl.upper(),
            "variation": label or "nominal",
            "gain pairs": len(rows),
            "distinct points": distinct,
            f"{prefix}MNF range (N)": f"{min(mnf):.4g} .. {max(mnf):.4g}",
            f"{prefix}TSD range (m)": f"{min(tsd):.4g} .. {max(tsd):.4g}",
        }
        if dropped is not None:
            row["dropped runs (all gains)"] = dropped.get((case, ctrl), 0)
        out.append(row)
    return out


def _img(path: Path, alt: str, cls: str = "") -> str:
    data = base64.b64encode(path.read_bytes()).decode("ascii")
    klass = f' class="{cls}"' if cls else ""
    return f'<img{klass} alt="{html.escape(alt)}" src="data:image/png;base64,{data}">'


def png_text(path: Path) -> dict[str, str]:
    """The text chunks of a PNG (``Title``, ``Description``, ``Time``); {} if none."""
    try:
        from PIL import Image

        with Image.open(io.BytesIO(path.read_bytes())) as image:
            return {str(k): str(v) for k, v in getattr(image, "text", {}).items()}
    except (OSError, ValueError, SyntaxError):  # not a PNG we can read: no caption
        return {}


def figure_caption(path: Path) -> str:
    """What a figure's <figcaption> says: its title and caption, else its file name."""
    text = png_text(path)
    said = ". ".join(t for t in (text.get("Title", ""), text.get("Description", "")) if t)
    return said or path.name


#: Snapshot moments in time order (slipmj.gripper.render.Recording.moments).
_MOMENTS = ("start", "peak_force", "stop", "end")
_SNAPSHOT = re.compile(r"^(?P<run>.*?)(?P<moment>" + "|".join(_MOMENTS) + r")_(?P<rest>.*)$")


def snapshot_order(paths) -> list[Path]:
    """Snapshots grouped by run (gain pair), each run's pictures in time order, each
    picture followed by its version beside the time series. The moments of a file name
    are in time order (the peak force is the first maximum, so it comes no later than
    the stop); a name without one goes last."""

    def key(p: Path):
        m = _SNAPSHOT.match(p.stem)
        if m is None:
            return (p.stem, len(_MOMENTS), "")
        return (m["run"], _MOMENTS.index(m["moment"]), m["rest"])

    return sorted(paths, key=key)


def _snapshots_html(paths) -> str:
    """A strip of thumbnails per run; clicking one shows it full size (a checkbox and
    CSS, so the page needs no script and holds each picture once)."""
    groups: dict[str, list[Path]] = {}
    for p in snapshot_order(paths):
        m = _SNAPSHOT.match(p.stem)
        groups.setdefault(m["run"].rstrip("_") if m else "", []).append(p)
    out = [
        f"<p>{sum(len(v) for v in groups.values())} pictures, in time order per run; "
        "click one to see it full size, again to shrink it.</p>"
    ]
    for run, items in groups.items():
        cells = "".join(
            f'<label class="snap"><input type="checkbox">{_img(p, p.name)}'
            f"<span>{html.escape(png_text(p).get('Title', '') or p.name)} "
            f"<code>{html.escape(p.name)}</code></span></label>"
            for p in items
        )
        out.append(
            (f"<h5>{html.escape(run)}</h5>" if run else "") + f'<div class="strip">{cells}</div>'
        )
    return "".join(out)


def _table(rows: list[dict]) -> str:
    if not rows:
        return "<p><em>empty</em></p>"
    keys = list(dict.fromkeys(k for r in rows for k in r))
    return _grid(keys, [[r.get(k) for k in keys] for r in rows])


def _grid(head: list, body: list[list]) -> str:
    """A table of a header and rows of cells, in a box that scrolls sideways rather
    than making the page wider than the window."""
    top = "".join(f"<th>{html.escape(str(k))}</th>" for k in head)
    rows = "".join(
        "<tr>" + "".join(f"<td>{html.escape(_cell(v))}</td>" for v in row) + "</tr>" for row in body
    )
    return f'<div class="wide"><table><tr>{top}</tr>{rows}</table></div>'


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
    """The feasible gains inside the config's bounds, judged as ``slipmj feasible``
    judges them (:func:`~slipmj.experiments.robust_tables.judged_front`): for a robust
    run the worst case over the set, else the run's plant."""
    bounds = info.config.get("bounds")
    if not bounds or not info.judged:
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
    for g, f in analyse_fronts(info.judged, max_force=max_force, max_slip=max_slip):
        title = g["controller"].upper() + (f" ({g['label']})" if g["label"] else "")
        parts.append(describe(f, title, limit=10, members=info.members))
    head = "Feasible gains" + (
        f" (worst case over the {info.members} plants of the set, as slipmj feasible "
        "judges a robust run)"
        if info.members is not None
        else ""
    )
    return f"<h4>{head}</h4><pre>" + html.escape("\n\n".join(parts)) + "</pre>"


def markdown_html(text: str) -> str:
    """The little Markdown slipmj's tables use (claims.md): ``|`` tables (the ``---``
    row dropped), ``#`` headings, ``-`` lists and paragraphs, escaped."""
    out: list[str] = []
    rows: list[list[str]] = []
    items: list[str] = []

    def flush() -> None:
        if rows:
            out.append(_grid(rows[0], rows[1:]))
            rows.clear()
        if items:
            out.append("<ul>" + "".join(f"<li>{html.escape(i)}</li>" for i in items) + "</ul>")
            items.clear()

    for line in text.splitlines():
        s = line.strip()
        if s.startswith("|"):
            cells = [c.strip() for c in s.strip("|").split("|")]
            if not all(re.fullmatch(r":?-{3,}:?", c) for c in cells):
                rows.append(cells)
            continue
        flush()
        if s.startswith("#"):
            out.append(f"<h5>{html.escape(s.lstrip('#').strip())}</h5>")
        elif s.startswith(("- ", "* ")):
            items.append(s[2:])
        elif s:
            out.append(f"<p>{html.escape(s)}</p>")
    flush()
    return "".join(out)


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
        plant = " (the nominal plant)" if info.robust_fronts else ""
        out.append(f"<h4>Pareto fronts{plant}</h4>" + _table(info.fronts))
        if any("dropped runs (all gains)" in r for r in info.fronts):
            out.append(
                "<p>Dropped runs: gain pairs whose object left the grasp; their TSD is "
                "how far it slid until then, not a finite slip of a held object.</p>"
            )
    if info.robust_fronts:
        out.append(
            f"<h4>Robust fronts (worst case over the {info.members} plants of the set, "
            "robust_pareto.csv)</h4>" + _table(info.robust_fronts)
        )
    out.append(_feasible_html(info))
    if info.claims:
        out.append(
            "<h4>The paper's claims on each rung (claims.md)</h4>" + markdown_html(info.claims)
        )
    if info.crossval is not None:
        out.append(
            f"<h4>Cross-validation ({html.escape(info.crossval_name)})</h4>"
            + _crossval_html(info.crossval)
        )
    if info.snapshots:
        out.append("<h4>Snapshots</h4>" + _snapshots_html(info.snapshots))
    out.append(
        "<details><summary>config.yaml</summary><pre>"
        + html.escape(info.config_text)
        + "</pre></details>"
    )
    return "".join(out)


_CSS = """
body{font-family:sans-serif;margin:1.5em;max-width:1800px;overflow-wrap:anywhere}
h2{border-bottom:1px solid #999;margin-top:2em}
table{border-collapse:collapse;margin:.5em 0}td,th{border:1px solid #ccc;padding:2px 6px;
font-size:90%;text-align:right;overflow-wrap:normal}th{background:#eee}
.wide{max-width:100%;overflow-x:auto}
img{max-width:100%;height:auto}figure{margin:.5em 0 1.5em}pre{background:#f6f6f6;
padding:.5em;overflow-x:auto;font-size:85%;max-width:100%;box-sizing:border-box}
figcaption{font-size:90%;color:#333;max-width:75em}h4.run{margin-bottom:.2em}
.strip{display:flex;flex-wrap:wrap;gap:6px;align-items:flex-start}
.snap{cursor:pointer;width:170px;font-size:75%;color:#444}.snap input{display:none}
.snap img{width:170px;border:1px solid #ccc}
.snap:has(input:checked){width:100%}.snap input:checked+img{width:auto;max-width:100%}
.top{font-size:85%}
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


def _run_names(runs: list[RunInfo]) -> list[str]:
    """What each run of a section is called: its model, and its folder where two runs
    share a model (Fig. 8 once read "1-D model | 1-D model | MuJoCo")."""
    models = [_BACKEND_NAME.get(r.backend, r.backend) for r in runs]
    return [m if models.count(m) == 1 else f"{m} ({r.path.name})" for m, r in zip(models, runs)]


def unique_runs(run_dirs) -> list[Path]:
    """``run_dirs`` without repeats (the same folder, however spelt), in order."""
    seen: dict[Path, Path] = {}
    for d in run_dirs:
        seen.setdefault(Path(d).resolve(), Path(d))
    return list(seen.values())


#: Config keys that may differ between runs shown side by side in one section: the
#: model and the MuJoCo side's own choices (1-D beside MuJoCo of one experiment).
_MODEL_KEYS = ("backend", "scene", "gripper", "dt")
#: Differences named in a section's heading (the rest: "and N more").
_HEADING_DIFFERENCES = 3


def _settings(config: dict, prefix: str = "") -> dict[str, str]:
    """``config`` flattened to ``{dotted.key: value}``, the model's keys left out."""
    out: dict[str, str] = {}
    for k, v in config.items():
        key = f"{prefix}{k}"
        if not prefix and k in _MODEL_KEYS:
            continue
        if isinstance(v, dict):
            out.update(_settings(v, key + "."))
        else:
            out[key] = json.dumps(v, sort_keys=True, default=str)
    return out


#: Settings a heading never names: free text, shown under the heading anyway.
_UNNAMED_IN_HEADING = ("description",)
#: A list longer than this is named in a heading by its count and its ends.
_HEADING_LIST = 4


def _differences(base: dict[str, str], other: dict[str, str]) -> list[str]:
    """``key: value`` for each setting of ``other`` not as in ``base`` (a long list as
    "91 values, 10 .. 100": a heading once spelt out every K_P of a grid)."""
    out = []
    for key in dict.fromkeys([*other, *base]):
        if key in _UNNAMED_IN_HEADING or base.get(key) == other.get(key):
            continue
        value = other.get(key)
        out.append(f"{key}: {_shown(json.loads(value)) if value is not None else 'not set'}")
    return out


def _shown(value) -> str:
    """A setting's value as a heading names it: numbers as ``%g``, long lists by count."""
    if isinstance(value, list):
        if len(value) > _HEADING_LIST:
            return f"{len(value)} values, {_shown(value[0])} .. {_shown(value[-1])}"
        return "[" + ", ".join(_shown(v) for v in value) + "]"
    if isinstance(value, float):
        return f"{value:g}"
    return str(value)


@dataclass(frozen=True)
class Section:
    """One experiment's runs of one set of settings: ``anchor`` (the page's link to
    it), ``title`` (the name, and what differs from the experiment's first section)."""

    anchor: str
    title: str
    description: str
    runs: list


def _anchor(text: str, taken: set[str]) -> str:
    base = re.sub(r"[^A-Za-z0-9_.-]+", "-", text).strip("-") or "run"
    anchor, k = base, 2
    while anchor in taken:
        anchor, k = f"{base}-{k}", k + 1
    taken.add(anchor)
    return anchor


def sections(run_dirs) -> list[Section]:
    """The runs of ``run_dirs`` as sections, sorted by experiment name: one per name and
    set of settings (the model's keys aside), each section's runs 1-D first. Of one
    name, the section of the run with the shortest folder name (the experiment file's
    own, ``runs/<name>_<backend>``) comes first; the others are headed by how they
    differ from it."""
    by_name: dict[str, list[RunInfo]] = {}
    for info in (collect(d) for d in unique_runs(run_dirs)):
        by_name.setdefault(info.name, []).append(info)
    out: list[Section] = []
    taken: set[str] = {"top"}
    for name in sorted(by_name):
        runs = sorted(by_name[name], key=lambda r: (len(r.path.name), str(r.path)))
        variants: dict[str, list[RunInfo]] = {}
        flat: dict[str, dict[str, str]] = {}
        for r in runs:
            s = _settings(r.config)
            key = json.dumps(s, sort_keys=True)
            variants.setdefault(key, []).append(r)
            flat.setdefault(key, s)
        base = next(iter(flat.values()))
        for key, members in variants.items():
            diff = _differences(base, flat[key])
            title = name
            if diff:
                more = len(diff) - _HEADING_DIFFERENCES
                title += " (" + ", ".join(diff[:_HEADING_DIFFERENCES])
                title += f", and {more} more)" if more > 0 else ")"
            members = sorted(members, key=lambda r: (_BACKEND_ORDER.get(r.backend, 9), str(r.path)))
            desc = str(members[0].config.get("description", ""))
            out.append(Section(_anchor(name, taken), title, desc, members))
    return out


def _figure_rows(runs: list[RunInfo], names: list[str]) -> list[str]:
    """Each figure of the section once per run that drew it, one run per row; a run
    whose config asks for a figure it lacks says so (drawn with ``--no-figures``?)."""
    rows = []
    for fig in dict.fromkeys(p.name for r in runs for p in r.figures):
        for r, run_name in zip(runs, names):
            match = [p for p in r.figures if p.name == fig]
            head = f'<h4 class="run">{html.escape(run_name)}: {html.escape(fig)}</h4>'
            if match:
                rows.append(
                    f"{head}<figure>{_img(match[0], fig)}<figcaption>"
                    f"{html.escape(figure_caption(match[0]))}</figcaption></figure>"
                )
            elif Path(fig).stem in (r.config.get("figures") or ()):
                rows.append(f"{head}<p><em>not drawn in this run (its figures/ lacks it)</em></p>")
    return rows


def build_html(run_dirs, *, lead=()) -> str:
    """The report page for ``run_dirs`` (paths of run folders), after ``lead`` sections."""
    parts = []
    toc = []
    for section in sections(run_dirs):
        anchor, title = section.anchor, html.escape(section.title)
        desc = html.escape(section.description)
        names = _run_names(section.runs)
        toc.append(
            f'<li><a href="#{anchor}">{title}</a> &mdash; {desc} '
            f"({', '.join(html.escape(n) for n in names)})</li>"
        )
        rows = _figure_rows(section.runs, names)
        details = "".join(
            f"<h3>{html.escape(n)}</h3>{_run_column(r)}" for r, n in zip(section.runs, names)
        )
        parts.append(
            f'<h2 id="{anchor}">{title}</h2><p>{desc}</p>{"".join(rows)}{details}'
            '<p class="top"><a href="#top">back to top</a></p>'
        )
    return (
        "<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'>"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>"
        "<title>slipmj report</title>"
        f'<style>{_CSS}</style></head><body><h1 id="top">slipmj report</h1>'
        f"{''.join(section.html() for section in lead)}"
        f"<ul>{''.join(toc)}</ul>{''.join(parts)}</body></html>"
    )


def find_runs(root="runs") -> list[Path]:
    """Run folders (holding config.yaml) directly under ``root``."""
    root = Path(root)
    return sorted(p.parent for p in root.glob("*/config.yaml")) if root.is_dir() else []
