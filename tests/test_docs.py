"""The documentation works as written: its Python runs, its commands parse, it builds.

* Every ```` ```python ```` block of README.md and docs/*.md runs, page by page in order in
  one fresh namespace, in a temporary folder that sees the checkout's ``experiments/`` and
  ``examples/`` (as a reader at the repository's root does). A block whose first line is
  ``# not run: <why>`` is exempt, and says so to the reader.
* Every ``slipmj ...`` line of a bash block parses with the real command line's parser,
  and a ``slipmj feasible runs/X`` comes after the ``slipmj run`` that writes ``runs/X``.
* ``mkdocs build --strict`` passes (skipped without MkDocs, except in CI, which installs
  the docs extra).
* The generated reference names every key of the schema; the README stays short.
"""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
PAGES = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
NOT_RUN = "# not run:"
_FENCE = re.compile(r"^```([\w+-]*)[^\n]*\n(.*?)^```\s*$", re.S | re.M)


def blocks(path: Path, language: str) -> list[tuple[int, str]]:
    """(line number, code) of each fenced block of ``language`` in ``path``."""
    text = path.read_text(encoding="utf-8")
    return [
        (text.count("\n", 0, m.start()) + 1, m.group(2))
        for m in _FENCE.finditer(text)
        if m.group(1) == language
    ]


def _runnable(path: Path) -> list[tuple[int, str]]:
    return [
        (line, code)
        for line, code in blocks(path, "python")
        if not code.lstrip().startswith(NOT_RUN)
    ]


RUNNABLE = [p for p in PAGES if _runnable(p)]


def test_the_pages_with_python_include_the_tutorial_and_the_readme():
    names = {p.name for p in RUNNABLE}
    assert {"README.md", "tutorial.md"} <= names, names


@pytest.mark.parametrize("page", RUNNABLE, ids=lambda p: p.name)
def test_python_blocks_run(page, tmp_path, monkeypatch):
    for shared in ("experiments", "examples"):
        (tmp_path / shared).symlink_to(REPO / shared, target_is_directory=True)
    monkeypatch.chdir(tmp_path)
    namespace: dict = {"__name__": "__docs__"}
    for line, code in _runnable(page):
        try:
            exec(compile(code, f"{page.name}:{line}", "exec"), namespace)  # noqa: S102
        except Exception as err:  # name the block, keep the traceback
            raise AssertionError(
                f"{page.relative_to(REPO)}, block at line {line}: {type(err).__name__}: {err}"
            ) from err


def test_unrun_python_blocks_say_why():
    for page in PAGES:
        for line, code in blocks(page, "python"):
            first = code.lstrip().splitlines()[0] if code.strip() else ""
            if first.startswith(NOT_RUN):
                assert len(first) > len(NOT_RUN) + 3, f"{page.name}:{line}: say why not run"


def _commands(page: Path) -> list[tuple[int, list[str]]]:
    """(line, argv after 'slipmj') of each slipmj command line in the page's bash blocks."""
    out = []
    for line, code in blocks(page, "bash"):
        lines = code.splitlines()
        for i, text in enumerate(lines):
            while text.endswith("\\") and i + 1 < len(lines):  # a command over several lines
                i += 1
                text = text[:-1] + " " + lines[i]
            text = text.split(" #", 1)[0].split("|", 1)[0].split("&", 1)[0].strip()
            if text.startswith("slipmj "):
                out.append((line + 1 + i, shlex.split(text)[1:]))
    return out


def test_every_command_line_parses():
    from slipmj.cli import build_parser

    seen = 0
    for page in PAGES:
        for line, argv in _commands(page):
            if any(a.isupper() or a.startswith("runs/<") for a in argv):
                continue  # a placeholder (FILE, ADDRESS, ...), not a command to type
            try:
                build_parser().parse_args(argv)
            except SystemExit as exit_:
                pytest.fail(
                    f"{page.name}:{line}: slipmj {' '.join(argv)} does not parse "
                    f"(exit {exit_.code})"
                )
            seen += 1
    assert seen > 20, "expected the guide's commands to be found"


def _run_folder(argv: list[str]) -> str:
    """Where ``slipmj run`` with ``argv`` writes: ``--out``, else the default folder of
    the file and its overrides (slipmj.experiments.folder_names, as the command does)."""
    from slipmj.cli import build_parser
    from slipmj.experiments import schema
    from slipmj.experiments.folder_names import default_out_dir, variant_of

    args = build_parser().parse_args(argv)
    if args.out:
        return args.out.rstrip("/")
    overrides = list(args.overrides) + ([f"scene={args.scene}"] if args.scene else [])
    exp = schema.load(REPO / args.file, overrides)
    return default_out_dir(exp, variant_of(REPO / args.file, overrides, exp)).as_posix()


def test_feasible_comes_after_the_run_that_writes_its_folder():
    for page in PAGES:
        written: set[str] = set()
        for line, argv in _commands(page):
            if argv[:1] == ["run"] and argv[1:2] and argv[1].endswith(".yaml"):
                written.add(_run_folder(argv))
            if argv[:1] == ["feasible"]:
                assert argv[1].rstrip("/") in written, (
                    f"{page.name}:{line}: slipmj feasible {argv[1]} before a slipmj run "
                    "writes that folder on this page"
                )


def test_readme_is_short_and_keeps_the_two_setup_commands():
    text = (REPO / "README.md").read_text(encoding="utf-8")
    assert len(text.encode()) < 10_000, f"README.md is {len(text.encode())} bytes"
    assert "bash .ci/install && slipmj quickstart\n" in text
    assert "bash .ci/install && python3 -m pytest -q\n" in text


def test_the_reference_names_every_key_of_the_schema():
    sys.path.insert(0, str(REPO / "docs"))
    try:
        import gen_reference
    finally:
        sys.path.remove(str(REPO / "docs"))
    from slipmj import Experiment, Plant

    page = gen_reference.reference_markdown()
    keys = [k for k, f in Experiment.model_fields.items() if not f.exclude]
    keys += list(Plant.__dataclass_fields__)
    for key in keys:
        assert f"| `{key}` |" in page, f"{key} missing from the reference"
    stale = set(gen_reference.NOTES) - gen_reference.schema_paths()
    assert not stale, f"NOTES describe keys the schema no longer has: {sorted(stale)}"


def test_changelog_has_unreleased_and_the_current_version():
    import slipmj

    text = (REPO / "CHANGELOG.md").read_text(encoding="utf-8")
    versions = re.findall(r"^## \[([^\]]+)\]", text, re.M)
    assert versions[0] == "Unreleased"
    assert versions[1] == slipmj.__version__, "the newest release is the package's version"


def test_strict_docs_build(tmp_path):
    try:
        import mkdocs  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            pytest.fail("CI installs the docs extra: mkdocs must be importable")
        pytest.skip("mkdocs is not installed (pip install -e '.[docs]')")
    env = {
        **os.environ,
        "PYTHONPATH": os.pathsep.join([str(REPO), *filter(None, [os.environ.get("PYTHONPATH")])]),
    }
    out = subprocess.run(
        [sys.executable, "-m", "mkdocs", "build", "--strict", "--site-dir", str(tmp_path / "site")],
        cwd=REPO,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert out.returncode == 0, out.stderr[-3000:]
    for page in ("reference", "gripper", "changelog", "tutorial"):
        assert (tmp_path / "site" / page / "index.html").is_file(), page


def test_the_home_page_lists_every_page_of_the_site():
    """docs/index.md's "Where to go" links every page of mkdocs.yml's nav and every page
    of docs/ the nav does not list (the build puts those under "More"), so a reader who
    starts there finds the robust, search, scenes and ladder pages too, and a new page."""
    import yaml

    nav = yaml.safe_load((REPO / "mkdocs.yml").read_text(encoding="utf-8"))["nav"]
    pages = [next(iter(entry.values())) for entry in nav]
    pages += sorted(p.name for p in (REPO / "docs").glob("*.md") if p.name not in pages)
    index = (REPO / "docs" / "index.md").read_text(encoding="utf-8")
    linked = set(re.findall(r"\]\(([\w.-]+\.md)(?:#[\w-]*)?\)", index))
    missing = [p for p in pages if p != "index.md" and p not in linked]
    assert not missing, f"docs/index.md does not link {missing}"


def test_the_layout_page_has_a_row_per_subpackage():
    """docs/layout.md's table names every subpackage of slipmj/ (ladder/ and search/
    were missing)."""
    layout = (REPO / "docs" / "layout.md").read_text(encoding="utf-8")
    packages = sorted(p.name for p in (REPO / "slipmj").iterdir() if (p / "__init__.py").is_file())
    assert "ladder" in packages and "search" in packages
    missing = [p for p in packages if f"| `slipmj/{p}/` |" not in layout]
    assert not missing, f"docs/layout.md has no row for {missing}"
