"""The experiment-file reference, generated from the schema; and the MkDocs hooks that build it.

``python3 docs/gen_reference.py`` prints the reference page (Markdown). ``mkdocs build``
runs the same code as a hook (``hooks:`` in mkdocs.yml), so the page is never stored and
never stale:

* :func:`on_files` adds three generated pages: ``reference.md`` (this module's
  :func:`reference_markdown`), ``gripper.md`` (``slipmj/models/gripper/README.md``, the
  model's own README, kept beside the MJCF it derives) and ``changelog.md``
  (``CHANGELOG.md``);
* :func:`on_config` appends every page of docs/ that the nav does not list under "More",
  so a new page shows up without editing mkdocs.yml (list it there to place it).

The reference reads only pydantic's public API of the top-level model
(``Experiment.model_json_schema()`` and ``model_fields``): each key's type, bounds, default
and description, nested models in their own sections, enums as their values. A field's own
description (``Field(description=...)``) or its model's docstring wins; :data:`NOTES` holds
the words for fields that have none yet, and how a key may be written in a file where YAML
accepts shorthand forms the JSON schema does not show. A test (tests/test_docs.py) checks
that every key of :data:`NOTES` is a field of the schema.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

#: Words for keys without a description in the schema, by dotted path ("" = a model's
#: section). The schema's own description is shown first when it has one.
NOTES: dict[str, str] = {
    "name": "Names the run: the default run folder is `runs/<name>_<backend>`. Letters, "
    "digits, `_`, `-` and `.`.",
    "description": "Free text, shown in the report.",
    "kind": "`sweep`: MNF and TSD of every gain pair (fronts, Pareto-optimal gains); "
    "`time_response`: a few gain pairs (at most 20) with their time series.",
    "backend": "The model that simulates: the exact 1-D model or the MuJoCo gripper.",
    "controller": "`pi`, `mpi`, or a user's class `path/to/file.py:ClassName` / "
    "`package.module:ClassName`; one name or a list of them, each at most "
    "once. The first is the figure's main controller.",
    "params": "Keyword arguments of a user's controller class (refused with `pi` and "
    "`mpi` alone), e.g. `{monotonic: true}`.",
    "plant": "A mapping of plant fields; each left out keeps its nominal value (section "
    "below). Every value is checked against the field's unit and range.",
    "duration": "Length of every run, s.",
    "sweep": "The gain grid: every K_P with every K_I (K_P-major).",
    "sweep.kp": "K_P values, N s/m: `{start, stop, num}`, `{values: [...]}`, a list or a "
    "single number.",
    "sweep.ki": "K_I values, N/m, in the same forms as `kp`.",
    "sweep.kp.start": "First gain (N s/m for K_P, N/m for K_I).",
    "sweep.kp.stop": "Last gain, included; at least `start`.",
    "sweep.kp.num": "Number of gains; 1 only when `stop` equals `start`.",
    "sweep.kp.values": "The gains, in the order given.",
    "vary": "Optional: one front per value of one key. Written `{plant.v0: [1, 2, 3]}` or "
    "`{plant.v0: {values: [1, 2, 3], labels: [slow, medium, fast]}}`. The key is a "
    "numeric plant field (`plant.v0`, `plant.tau`, `plant.mass`, `plant.noise_dt`, "
    "`plant.seed`, ...), `plant.friction` with law names, or `plant.friction_scale`, "
    "which multiplies both `mu` and `mu_static`.",
    "bounds": "Optional: the feasible rectangle of the paper's Sec. V, read by the "
    "`feasible` figure and by `slipmj feasible`.",
    "bounds.max_force": "Largest normal force the gripper may apply, N.",
    "bounds.max_slip": "Slip the body can afford (its length), m.",
    "ladder": "Only with `vary: {rung: [...]}` (the realism ladder, docs/ladder.md): the "
    "claims table's reference rung and the solver-sensitivity check.",
    "ladder.reference": "The rung every other is compared with, one of `vary.rung`.",
    "ladder.solver_check": "Also run every rung with the tighter solver (10x the "
    "iterations, tolerance 1e-12 on the main solver and noslip, 10x the noslip passes, half "
    "the step): claims.md then lists as findings only what holds under both. Refused beside "
    "`dt`.",
    "figures": "Which figures to draw. `sweep`: `pareto`, `gains_vs_objectives`, `fronts`, "
    "`feasible` (needs `bounds`); `time_response`: `time_response`. Default: "
    "`pareto` and `gains_vs_objectives`, or `fronts` with `vary`, plus "
    "`feasible` with `bounds`.",
    "method": "How the 1-D model is solved: `auto` picks the closed form where it applies "
    "(no lag, no noise, Coulomb friction), else the piecewise-exact solver; "
    "`integrator` is the RK4 check. Ignored by MuJoCo.",
    "dt": "Integration step of the 1-D integrator, or MuJoCo's timestep, s; null = the "
    "default (the exact solvers take no step).",
    "chunk_size": "Gain pairs computed and stored together; an interrupted run redoes at "
    "most one chunk.",
    "snapshots": "Only in a `time_response`: MuJoCo pictures of each gain pair (start, peak "
    "force, stop, end). `true` asks for the defaults below, `false` or null "
    "for none.",
    "snapshots.width": "Picture width, pixels.",
    "snapshots.height": "Picture height, pixels.",
    "snapshots.cameras": "Camera names of the scene; empty: every camera.",
    "snapshots.series": "Also each picture beside the run's time series.",
    "scene": "MuJoCo only: a shipped scene's short name (`slipmj scenes` lists them) or a "
    "scene description `.yaml` / its MJCF `.xml`, a path relative to the experiment file; "
    "null: the bar.",
    "gripper": "MuJoCo only: the gripper's own settings (section below).",
}
#: Words that open a section, where its model's docstring speaks to Python readers.
SECTION_NOTES = {
    "gripper": "MuJoCo only: the gripper's own settings; each left out keeps its default. "
    "Every setting is described once, in `slipmj.gripper.settings`: this table, the "
    "`slipmj simulate` options and the realism ladder's rungs are made from it. The scene "
    "is the file's own `scene:` key; `control_period` must be a whole number of timesteps.",
}

#: Sections of nested models, in the order they are shown: (dotted path, title).
_SECTIONS = (
    ("sweep", "sweep"),
    ("sweep.kp", "sweep.kp and sweep.ki"),
    ("vary", "vary"),
    ("bounds", "bounds"),
    ("ladder", "ladder"),
    ("snapshots", "snapshots"),
    ("plant", "plant"),
    ("gripper", "gripper"),
)
#: Sections whose fields carry their own description (a Quantity, slipmj.core.quantity).
_DESCRIBED = ("plant", "gripper")


def _schema_model():
    if str(ROOT) not in sys.path:  # building from a checkout documents that checkout
        sys.path.insert(0, str(ROOT))
    from slipmj import Experiment  # the public name of the top-level model

    return Experiment


def _resolve(node: dict, defs: dict) -> tuple[str | None, dict]:
    """(definition name, its schema) of a ``$ref`` node; (None, node) otherwise."""
    ref = node.get("$ref")
    if ref is None:
        return None, node
    name = ref.rsplit("/", 1)[1]
    return name, defs[name]


def _bounds(node: dict) -> str:
    parts = []
    for key, op in (
        ("minimum", ">="),
        ("exclusiveMinimum", ">"),
        ("maximum", "<="),
        ("exclusiveMaximum", "<"),
    ):
        if key in node:
            parts.append(f"{op} {node[key]:g}")
    if node.get("minItems"):
        parts.append(f"at least {node['minItems']} item(s)")
    return ", ".join(parts)


def _type(node: dict, defs: dict) -> str:
    """A short type: ``number > 0``, ``one of `1d`, `mujoco```, ``list of string``, ..."""
    name, target = _resolve(node, defs)
    if "enum" in target:
        return "one of " + ", ".join(f"`{v}`" for v in target["enum"])
    if name is not None:
        return "mapping (below)" if target.get("type") == "object" else name
    for union in ("anyOf", "oneOf"):
        if union in node:
            options = [o for o in node[union] if o.get("type") != "null"]
            text = " or ".join(dict.fromkeys(_type(o, defs) for o in options))
            nullable = len(options) < len(node[union])
            return text + (" or null" if nullable else "")
    kind = node.get("type", "any")
    if kind == "array":
        items = node.get("items", {})
        text = f"list of {_type(items, defs)}" if items else "list"
    elif kind == "object":
        text = "mapping"
    else:
        text = {
            "number": "number",
            "integer": "integer",
            "string": "string",
            "boolean": "true/false",
        }.get(kind, kind)
    bounds = _bounds(node)
    return (
        f"{text} {bounds}".strip()
        if bounds and kind != "array"
        else (f"{text}, {bounds}" if bounds else text)
    )


def _default(node: dict, required: bool, field=None) -> str:
    if required:
        return "**required**"
    if "default" in node:
        value = node["default"]
    elif field is not None and field.default_factory is not None:
        value = field.get_default(call_default_factory=True)
    else:
        return ""
    if isinstance(value, dict):
        return "(below)"
    return f"`{json.dumps(value)}`"


def _quantity(prefix: str, field: str):
    """The field's own description (its Quantity: slipmj.core.plant's for ``plant``,
    slipmj.gripper.settings' for ``gripper``), or None."""
    try:
        from slipmj.core.plant import Plant
        from slipmj.core.quantity import quantities
        from slipmj.gripper.settings import GripperSettings

        return quantities({"plant": Plant, "gripper": GripperSettings}[prefix]).get(field)
    except (ImportError, KeyError):
        return None


def _quantity_help(prefix: str, field: str) -> str:
    q = _quantity(prefix, field)
    if q is None:
        return ""
    none = f"; null: {q.none}" if q.none else ""
    return q.help + (f" ({q.unit})" if q.unit else "") + none


def _quantity_type(prefix: str, field: str, fallback: str) -> str:
    """``number > 0`` or ``one of ...`` from the field's range, which the dataclass's JSON
    schema does not carry."""
    q = _quantity(prefix, field)
    if q is None:
        return fallback
    if q.choices:
        return "one of " + ", ".join(f"`{c}`" for c in q.choices) + (" or null" if q.none else "")
    return q.kind


def _vary_section() -> str:
    """The keys ``vary`` may hold and what each one's values are (the schema's own list)."""
    from slipmj.core.plant import quantity
    from slipmj.experiments.schema.models import RUNG_KEY, VARY_KEYS
    from slipmj.ladder.rungs import BY_NAME

    rows = [
        "One key, its values given as a list (`{plant.v0: [1, 2]}`, a single value meaning a "
        "list of one) or as `{values: [...], labels: [...]}`: the values distinct, and one "
        "label per value, distinct (default: the field's symbol, value and unit). Each value "
        "must make a valid plant with the file's `plant`.",
        "",
        "| key | values |",
        "|---|---|",
    ]
    for key in VARY_KEYS:
        if key == RUNG_KEY:
            what = "rungs of the realism ladder (MuJoCo only): " + ", ".join(
                f"`{n}`" for n in BY_NAME
            )
        elif key == "plant.friction_scale":
            what = "numbers: factors on both `mu` and `mu_static`"
        else:
            q = quantity(key.split(".", 1)[1])
            if q.choices:
                what = "names: " + ", ".join(f"`{c}`" for c in q.choices)
            else:
                what = ("integers" if q.integer else "numbers") + (f" ({q.unit})" if q.unit else "")
        rows.append(f"| `{key}` | {what} |")
    return "\n".join(rows)


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _table(schema: dict, defs: dict, prefix: str, model_fields=None) -> list[str]:
    """One row per property of ``schema``; ``prefix`` is the dotted path of its owner."""
    rows = ["| key | type | default | description |", "|---|---|---|---|"]
    required = set(schema.get("required", ()))
    for key, node in schema.get("properties", {}).items():
        field = model_fields.get(key) if model_fields is not None else None
        if field is not None and field.exclude:  # not a key of the file (e.g. source)
            continue
        if prefix == "gripper" and key == "scene":  # the file's own top-level scene:
            continue
        path = f"{prefix}.{key}" if prefix else key
        _, target = _resolve(node, defs)
        words = [node.get("description") or ""]
        if prefix in _DESCRIBED:
            words.append(_quantity_help(prefix, key))
        words.append(NOTES.get(path, ""))
        if not any(words) and target is not node:
            words.append(target.get("description", ""))
        kind = _type(node, defs)
        if prefix in _DESCRIBED:
            kind = _quantity_type(prefix, key, kind)
        default = _default(node, key in required, field)
        rows.append(
            f"| `{key}` | {_cell(kind)} | {default} | {_cell(' '.join(w for w in words if w))} |"
        )
    return rows


def _section_schema(path: str, top: dict, defs: dict) -> dict:
    """The object schema at dotted ``path`` (the first object of a union)."""
    node = top
    for part in path.split("."):
        node = node["properties"][part]
        for union in ("anyOf", "oneOf"):
            if union in node:
                node = next(o for o in node[union] if o.get("type") != "null")
        node = _resolve(node, defs)[1]
    return node


def schema_paths() -> set[str]:
    """Every dotted key path of the schema (nested models and unions walked); the test
    checks :data:`NOTES` against it."""
    top = _schema_model().model_json_schema()
    defs = top.get("$defs", {})
    out: set[str] = set()

    def walk(node: dict, prefix: str) -> None:
        node = _resolve(node, defs)[1]
        for union in ("anyOf", "oneOf"):
            for option in node.get(union, ()):
                walk(option, prefix)
        for key, sub in node.get("properties", {}).items():
            path = f"{prefix}.{key}" if prefix else key
            out.add(path)
            walk(sub, path)

    walk(top, "")
    return out


def reference_markdown() -> str:
    """The reference page, from ``Experiment.model_json_schema()`` and ``model_fields``."""
    model = _schema_model()
    top = model.model_json_schema()
    defs = top.get("$defs", {})
    lines = [
        "# Experiment-file reference",
        "",
        "<!-- Generated by docs/gen_reference.py from the schema; edit the schema or the "
        "generator, not this page. -->",
        "Every key an experiment file (YAML) may hold, generated from the schema "
        f"(`slipmj.{model.__name__}`) when the docs are built. [Experiment files](experiments.md) "
        "says how to write and run one. A key not listed here is an error, and so is a value "
        "of the wrong type or outside its range: one line naming the file and the key's "
        "dotted path. `--set KEY=VALUE` (`slipmj run`) sets any key by that path and is "
        "checked the same way.",
        "",
        "## Top-level keys",
        "",
        *_table(top, defs, "", model.model_fields),
    ]
    for path, title in _SECTIONS:
        try:
            schema = _section_schema(path, top, defs)
        except (KeyError, StopIteration):
            continue  # the schema no longer has this section
        lines += ["", f"## {title}", ""]
        if path == "vary":  # a mapping of one key: what each key takes
            lines += [_vary_section(), ""]
            continue
        if path == "sweep.kp":  # a union: each form of the axis
            lines += [
                "A mapping `{start, stop, num}` (`num` values evenly spaced from "
                "`start` to `stop`, both included), or `{values: [...]}`; a plain list "
                "or number means `{values: ...}`.",
                "",
            ]
            node = top
            for part in path.split("."):
                node = _resolve(node["properties"][part], defs)[1]
            for option in node.get("oneOf", node.get("anyOf", [node])):
                name, sub = _resolve(option, defs)
                lines += [
                    f"**{name}**: {_cell(sub.get('description', ''))}",
                    "",
                    *_table(sub, defs, path),
                    "",
                ]
            continue
        if path in SECTION_NOTES:
            lines += [SECTION_NOTES[path], ""]
        elif NOTES.get(path):
            lines += [NOTES[path], ""]
        elif schema.get("description"):
            lines += [_cell(schema["description"]), ""]
        if path == "plant":
            lines += [
                "The defaults are the paper's nominal values (g = 9.81 m/s^2 is "
                "slipmj's choice; the paper gives none); `mu_static >= mu`.",
                "",
            ]
        lines += _table(schema, defs, path)
    return "\n".join(lines) + "\n"


# -- MkDocs hooks (mkdocs.yml: hooks: [docs/gen_reference.py]) ----------------------------

#: Generated pages: docs path -> (title in "More" if unlisted, how to make its text).
_GENERATED = {
    "reference.md": reference_markdown,
    "gripper.md": lambda: (ROOT / "slipmj" / "models" / "gripper" / "README.md").read_text(
        encoding="utf-8"
    ),
    "changelog.md": lambda: (ROOT / "CHANGELOG.md").read_text(encoding="utf-8"),
}


def _listed(nav) -> set[str]:
    out: set[str] = set()
    for item in nav or ():
        if isinstance(item, str):
            out.add(item)
        elif isinstance(item, dict):
            for value in item.values():
                out |= _listed(value) if isinstance(value, list) else {value}
    return out


def on_config(config):
    """Pages of docs/ the nav leaves out are appended under "More", by file name."""
    nav = config.get("nav")
    if nav is None:
        return config
    listed = _listed(nav)
    docs = Path(config["docs_dir"])
    extra = sorted(p.relative_to(docs).as_posix() for p in docs.rglob("*.md"))
    extra = [p for p in extra if p not in listed and p not in _GENERATED]
    if extra:
        nav.append({"More": extra})
    return config


def on_files(files, config):
    from mkdocs.structure.files import File

    for src, make in _GENERATED.items():
        files.append(File.generated(config, src, content=make()))
    return files


if __name__ == "__main__":
    sys.stdout.write(reference_markdown())
