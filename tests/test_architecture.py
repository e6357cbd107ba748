"""The layers of slipmj, read from its own source: imports point only downward.

Every ``import`` and ``from ... import`` in every module counts, function-local ones
included. The layers, bottom to top (README, "Layout")::

    errors, atomic,       stdlib only (safe_input: and PyYAML; allocator: ctypes)
    safe_input, allocator
    core                  NumPy: plant, controllers, noise, results, Pareto, feasible
    onedim                the exact 1-D model
    gripper, figures      MuJoCo / matplotlib, on core (gripper may use onedim)
    ladder                the realism ladder's rungs, claims, bench (on gripper, core)
    simulation            the one entry point to both models
    search                multi-objective search of gains, evaluated through simulation
    experiments           schema, store, runner
    analysis              crossval, report, bench
    cli                   the command line
    slipmj (__init__)     the public API
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "slipmj"

LAYERS = {
    "slipmj.errors": 0,
    "slipmj.atomic": 0,
    "slipmj.safe_input": 0,
    "slipmj.allocator": 0,
    "slipmj.core": 1,
    "slipmj.onedim": 2,
    "slipmj.gripper": 3,
    "slipmj.figures": 3,
    "slipmj.ladder": 3,
    "slipmj.simulation": 4,
    "slipmj.search": 4,
    "slipmj.experiments": 5,
    "slipmj.analysis": 6,
    "slipmj.cli": 7,
    "slipmj.__main__": 7,
    "slipmj": 8,
}


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _modules() -> dict[str, Path]:
    return {_module_name(p): p for p in sorted(PACKAGE.rglob("*.py"))}


def _imports(name: str, path: Path, known: set[str]) -> set[str]:
    """slipmj modules that ``name`` imports anywhere in its file."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            targets = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                base = ".".join(
                    package.split(".")[: len(package.split(".")) - node.level + 1]
                    + ([base] if base else [])
                )
            # "from slipmj.x import y": y may be a module of its own
            targets = [
                f"{base}.{a.name}" if f"{base}.{a.name}" in known else base for a in node.names
            ]
        else:
            continue
        for t in targets:
            while t and t not in known:  # "slipmj.core.plant.Plant" -> "slipmj.core.plant"
                t = t.rpartition(".")[0]
            if t and t.startswith("slipmj") and t != name:
                found.add(t)
    return found


def _layer(module: str) -> int:
    best = max((k for k in LAYERS if module == k or module.startswith(k + ".")), key=len)
    return LAYERS[best]


@pytest.fixture(scope="module")
def graph() -> dict[str, set[str]]:
    modules = _modules()
    known = set(modules)
    return {name: _imports(name, path, known) for name, path in modules.items()}


def test_every_module_has_a_layer(graph):
    for name in graph:
        assert any(name == k or name.startswith(k + ".") for k in LAYERS), name


def test_imports_point_only_downward(graph):
    upward = [(a, b) for a, deps in graph.items() for b in deps if _layer(b) > _layer(a)]
    assert not upward, f"imports that point up a layer: {upward}"


def test_nothing_outside_the_command_line_imports_it(graph):
    users = [
        (a, b)
        for a, deps in graph.items()
        for b in deps
        if b.startswith("slipmj.cli") and not a.startswith(("slipmj.cli", "slipmj.__main__"))
    ]
    assert not users, users


def test_the_import_graph_has_no_cycle(graph):
    state: dict[str, int] = {}  # 1 = on the current path, 2 = done

    def visit(node, path):
        state[node] = 1
        for nxt in sorted(graph[node]):
            if state.get(nxt) == 1:
                raise AssertionError("import cycle: " + " -> ".join(path + [node, nxt]))
            if nxt not in state:
                visit(nxt, path + [node])
        state[node] = 2

    for node in sorted(graph):
        if node not in state:
            visit(node, [])


def test_core_needs_nothing_but_numpy():
    for path in sorted((PACKAGE / "core").glob("*.py")):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in ast.walk(tree):
            names = (
                [a.name for a in node.names]
                if isinstance(node, ast.Import)
                else [node.module or ""]
                if isinstance(node, ast.ImportFrom) and not node.level
                else []
            )
            for n in names:
                top = n.split(".")[0]
                assert top in {"slipmj", "numpy", "__future__"} or top in sys.stdlib_module_names, (
                    f"{path.name} imports {n}"
                )


def test_importing_slipmj_has_no_side_effects():
    """No MuJoCo, no matplotlib (and so no backend choice) at ``import slipmj``."""
    code = (
        "import sys, slipmj, slipmj.cli; "
        "print(sorted({m.split('.')[0] for m in sys.modules} & {'mujoco', 'matplotlib'}))"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout
    source = "\n".join(p.read_text(encoding="utf-8") for p in PACKAGE.rglob("*.py"))
    assert "matplotlib.use(" not in source and "os.umask(" not in source


def test_public_api_is_explicit():
    import slipmj

    assert "simulate" in slipmj.__all__ and "load_experiment" in slipmj.__all__
    for name in slipmj.__all__:
        assert hasattr(slipmj, name), name


def test_the_layout_page_shows_every_package_and_module():
    """docs/layout.md's table names every subpackage and every module of slipmj, so that a
    reader finds each (a new one must be added there)."""
    text = (PACKAGE.parent / "docs" / "layout.md").read_text(encoding="utf-8")
    table = text.split("## Where each concept")[0]
    for path in sorted(PACKAGE.rglob("*.py")):
        rel = path.relative_to(PACKAGE)
        if rel.name in ("__init__.py", "__main__.py") or "__pycache__" in rel.parts:
            continue
        if len(rel.parts) == 1:
            assert f"`slipmj/{rel.name}`" in table, rel
        else:
            assert f"`slipmj/{rel.parts[0]}/`" in table, rel.parts[0]
            # a module by its name (``schema/``'s by the subpackage's)
            name = rel.parts[1] if len(rel.parts) > 2 else rel.stem
            assert f"`{name}`" in table or f"`{name}/`" in table, rel
