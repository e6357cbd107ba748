"""Text that breaks tables. Names and labels with control characters
are refused (one line naming the key and the character); every other label is written
so that the reader reads it back exactly."""

from __future__ import annotations

import pytest

from slipmj.cli import main
from slipmj.experiments.store import PARETO, RESULTS, RunFolder

BASE = "name: lab\ncontroller: pi\nduration: 1\nsweep: {kp: [10, 20], ki: [30]}\n"


def run(tmp_path, capsys, text: str, *extra) -> tuple[int, str]:
    f = tmp_path / "e.yaml"
    f.write_text(text, encoding="utf-8")
    status = main(
        ["run", str(f), "--out", str(tmp_path / "run"), "--quiet", "--no-figures", *extra]
    )
    return status, capsys.readouterr().err


@pytest.mark.parametrize(
    "char", ["\r", "\n", "\x00", "\x1b", "\x7f", "\x85", "\u2028", "\u2029", "\t"]
)
def test_a_label_with_a_control_character_is_refused(tmp_path, capsys, char):
    labels = f'["plain", "a{char.encode("unicode_escape").decode()}b"]'  # YAML escapes
    text = BASE + f"vary: {{plant.v0: {{values: [1, 2], labels: {labels}}}}}\n"
    status, err = run(tmp_path, capsys, text)
    assert status == 2 and err.count("\n") == 1, err
    assert (
        f"vary.plant.v0.labels[1]: expected a label without control characters, got "
        f"U+{ord(char):04X}" in err
    )
    assert not (tmp_path / "run" / PARETO).exists()


def test_a_label_set_on_the_command_line_is_checked_alike(tmp_path, capsys):
    status, err = run(
        tmp_path, capsys, BASE, "--set", 'vary.plant.v0={values: [1, 2], labels: ["x", "y\\rz"]}'
    )
    assert (
        status == 2
        and "labels[1]: expected a label without control characters, got U+000D" in err
        and "(set with --set)" in err
    ), err


def test_a_controller_name_with_a_control_character_is_refused(tmp_path, capsys):
    text = BASE.replace("controller: pi", 'controller: "user\\r.py:Pi"')
    status, err = run(tmp_path, capsys, text)
    assert status == 2 and err.count("\n") == 1, err
    assert "controller: expected a name without control characters, got U+000D" in err


LABELS = [
    'comma, and "quotes"',
    " spaced ",
    "ünïcødé ∞ 🙂",
    "=1+1",
    "1.5",
    "semi;colon",
    "back\\slash",
]


def test_every_other_label_reads_back_exactly(tmp_path, capsys):
    import json

    values = list(range(1, len(LABELS) + 1))
    labels = json.dumps(LABELS, ensure_ascii=False)  # JSON is YAML
    text = BASE + f"vary: {{plant.v0: {{values: {json.dumps(values)}, labels: {labels}}}}}\n"
    status, err = run(tmp_path, capsys, text)
    assert status == 0, err
    folder = RunFolder(tmp_path / "run")
    for name in (RESULTS, PARETO):
        got = {r["label"] for r in folder.read_table(name)}
        assert got == set(LABELS), (name, got)
    status = main(
        [
            "feasible",
            str(tmp_path / "run"),
            "--max-force",
            "40",
            "--max-slip",
            "1",
            "--label",
            LABELS[0],
            "--json",
        ]
    )
    out = capsys.readouterr().out
    assert status == 0 and json.loads(out)["fronts"][0]["label"] == LABELS[0]
