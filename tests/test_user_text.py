"""What users read names features, never our tracker's bookkeeping.

A user has no access to the project's issue tracker, so "issue 20's goal" or "(issue 19,
docs/ladder.md)" in a figure title, a help text, a docstring, a docs page or the
CHANGELOG tells them nothing. This scans every text file users see (the package, its
models, the experiment files, the docs, README and CHANGELOG) for such references.
"""

from __future__ import annotations

import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
#: What users read: the package (docstrings, help texts, figure text), the shipped
#: models (``models/`` links to ``slipmj/models``), experiment files and the docs.
PLACES = (
    "slipmj",
    "experiments",
    "docs",
    "README.md",
    "CHANGELOG.md",
    "mkdocs.yml",
    "pyproject.toml",
)
SUFFIXES = {".py", ".md", ".yaml", ".yml", ".xml", ".toml", ".txt", ".cfg"}
#: "issue 19", "issues 8 and 10", "issue #3", "the issue's offsets", "(#24)", "round 3 (".
TRACKER = re.compile(
    r"\bissues?\s*#?\d+|\bthe issue'?s\b|\(#\d+\)|\bround \d+(?![.\d])",
    re.IGNORECASE,
)


def _texts():
    for place in PLACES:
        path = ROOT / place
        files = [path] if path.is_file() else sorted(path.rglob("*"))
        for f in files:
            if f.is_file() and f.suffix in SUFFIXES and "__pycache__" not in f.parts:
                yield f


def test_the_scan_sees_the_files_users_read():
    seen = {f.relative_to(ROOT).as_posix() for f in _texts()}
    for must in (
        "slipmj/cli/bench.py",
        "CHANGELOG.md",
        "docs/ladder.md",
        "experiments/ladder/ladder.yaml",
    ):
        assert must in seen, must
    assert any(s.startswith("slipmj/models/") and s.endswith(".xml") for s in seen)


@pytest.mark.parametrize(
    "text",
    [
        "(issue 19, docs/ladder.md)",
        "issue 20's goal",
        "issues 8 and 10",
        "the issue's offsets",
        "Reliability round 3",
        "fixed (#24)",
    ],  # fmt: skip
)
def test_the_pattern_catches_tracker_references(text):
    assert TRACKER.search(text)


@pytest.mark.parametrize("text", ["a known issue with EGL", "round 3.2 to 3", "#999 grey"])
def test_the_pattern_leaves_ordinary_words(text):
    assert not TRACKER.search(text)


def test_no_tracker_references_in_what_users_read():
    found = []
    for f in _texts():
        for n, line in enumerate(f.read_text(encoding="utf-8", errors="replace").splitlines(), 1):
            if TRACKER.search(line):
                found.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()[:100]}")
    assert not found, "name the feature, not the issue:\n" + "\n".join(found)
