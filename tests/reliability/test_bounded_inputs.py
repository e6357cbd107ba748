"""Class 1 of issue 22: inputs that never end or explode. Each ends in one line and exit
status 2 before any work (and before memory or time run out), or is read correctly."""

from __future__ import annotations

import os
import textwrap
from pathlib import Path

import pytest
import yaml
from helpers import EXPERIMENTS, error_line

from slipmj import safe_input
from slipmj.cli import main
from slipmj.errors import ConfigError
from slipmj.experiments.schema import models as schema

FIG08 = EXPERIMENTS / "fig08_mpi_pareto.yaml"
SMALL = textwrap.dedent("""\
    name: small
    controller: pi
    sweep: {kp: [10, 20], ki: [30]}
""")


def run(capsys, *argv) -> tuple[int, str]:
    status = main(["run", *map(str, argv)])
    return status, error_line(capsys)


# -- only regular files, of a bounded size ------------------------------------------------


@pytest.mark.parametrize(
    ("make", "kind"),
    [
        (lambda tmp: Path("/dev/zero"), "a character device"),
        (lambda tmp: tmp, "a directory"),
        (lambda tmp: (os.mkfifo(tmp / "fifo"), tmp / "fifo")[1], "a FIFO"),
    ],
)
def test_only_regular_files_are_read(tmp_path, capsys, make, kind):
    # A FIFO without a writer would block open() and /dev/zero would be read for ever:
    # both must be refused at once, by what they are.
    path = make(tmp_path)
    status, err = run(capsys, path, "--out", tmp_path / "out")
    assert status == 2
    assert f"{path}: {kind}" in err and "only regular files" in err, err


def test_a_file_past_the_size_cap_is_refused_unread(tmp_path, capsys):
    big = tmp_path / "big.yaml"
    big.write_text(SMALL + "# " + "x" * safe_input.MAX_FILE_BYTES + "\n")
    status, err = run(capsys, big, "--out", tmp_path / "out")
    assert status == 2 and f"{big.stat().st_size:,} bytes" in err, err
    assert f"{safe_input.MAX_FILE_BYTES:,}" in err


def test_a_file_that_says_size_0_is_still_read_with_a_bound(tmp_path):
    # /proc files report st_size 0; the bound must hold on what is actually read.
    with pytest.raises(safe_input.NotRegularFile, match="more than the 10 bytes"):
        safe_input.read_file("/proc/self/status", limit=10)
    assert safe_input.read_file("/proc/self/status", limit=1 << 20).startswith(b"Name:")


def test_a_link_is_refused_where_links_are_not_followed(tmp_path):
    target = tmp_path / "target"
    target.write_text("x")
    (tmp_path / "link").symlink_to(target)
    assert safe_input.read_file(tmp_path / "link") == b"x"  # followed by default
    with pytest.raises(safe_input.NotRegularFile, match="a symbolic link"):
        safe_input.read_file(tmp_path / "link", follow_links=False)


# -- YAML that explodes --------------------------------------------------------------------


def _bomb(levels: int, width: int = 10) -> str:
    """A "billion laughs": ``width ** levels`` leaves from ``levels * width`` aliases."""
    lines = [f"  l0: &l0 [{', '.join(['x'] * width)}]"]
    for i in range(1, levels):
        lines.append(f"  l{i}: &l{i} [{', '.join([f'*l{i - 1}'] * width)}]")
    return "\n".join(lines) + "\n"


def test_an_alias_bomb_in_params_is_refused_before_it_expands(tmp_path, capsys):
    f = tmp_path / "bomb.yaml"
    f.write_text(
        f"name: bomb\ncontroller: {EXPERIMENTS.parent}/examples/user_pi.py:UserPI\n"
        f"sweep: {{kp: [10], ki: [30]}}\nparams:\n{_bomb(9)}"
    )
    status, err = run(capsys, f, "--out", tmp_path / "out")
    assert status == 2 and "aliases expand to more than" in err, err


def test_aliases_within_the_budget_are_read_as_yaml_says():
    # 3 aliases of a 4-node mapping plus merge keys: a hand-written file's use of them.
    text = textwrap.dedent("""\
        base: &base {mass: 1.0, mu: 0.7}
        a: *base
        b: {<<: *base, mu: 0.5}
        c: [*base]
    """)
    got = safe_input.load_yaml(text)
    assert got == yaml.safe_load(text)
    assert got["b"] == {"mass": 1.0, "mu": 0.5}  # a merge key may be overridden


def test_the_alias_budget_counts_expanded_nodes():
    # Each alias of a list of n scalars costs n + 1 nodes: the budget is exact.
    n = 99
    uses = safe_input.MAX_ALIAS_NODES // (n + 1)
    head = f"a: &a [{', '.join(['1'] * n)}]\n"
    ok = head + f"b: [{', '.join(['*a'] * uses)}]\n"
    assert len(safe_input.load_yaml(ok)["b"]) == uses
    with pytest.raises(ConfigError, match="aliases expand"):
        safe_input.load_yaml(head + f"b: [{', '.join(['*a'] * (uses + 1))}]\n")


@pytest.mark.parametrize("style", ["flow", "block"])
def test_deep_nesting_is_one_line_not_a_recursion_error(tmp_path, capsys, style):
    depth = 5000 if style == "flow" else 300
    body = (
        "x: " + "[" * depth + "]" * depth + "\n"
        if style == "flow"
        else "".join(" " * i + f"k{i}:\n" for i in range(depth)) + " " * depth + "1\n"
    )
    f = tmp_path / "deep.yaml"
    f.write_text("name: deep\n" + body)
    status, err = run(capsys, f, "--out", tmp_path / "out")
    assert status == 2 and f"nested more than {safe_input.MAX_DEPTH} levels" in err, err


def test_nesting_up_to_the_limit_is_read():
    depth = safe_input.MAX_DEPTH
    got = safe_input.load_yaml("[" * depth + "1" + "]" * depth)
    for _ in range(depth):
        got = got[0]
    assert got == 1


@pytest.mark.parametrize(
    ("text", "key", "line"),
    [
        ("name: a\nname: b\ncontroller: pi\nsweep: {kp: [10], ki: [30]}\n", "'name'", 2),
        ("name: a\ncontroller: pi\nsweep: {kp: [10], ki: [30], kp: [20]}\n", "'kp'", 3),
        (
            "name: a\ncontroller: pi\nsweep: {kp: [10], ki: [30]}\nplant:\n  mass: 1\n  mass: 2\n",
            "'mass'",
            6,
        ),
    ],
)
def test_a_duplicate_key_is_refused_not_taken_silently(tmp_path, capsys, text, key, line):
    f = tmp_path / "dup.yaml"
    f.write_text(text)
    status, err = run(capsys, f, "--out", tmp_path / "out")
    assert status == 2 and f"line {line}, column" in err and f"duplicate key {key}" in err, err


# -- integers past every limit ---------------------------------------------------------------


@pytest.mark.parametrize(
    "value", ["99999999999999999999999999", "9223372036854775808", "-9223372036854775809"]
)
@pytest.mark.parametrize("key", ["sweep.kp.num", "sweep.ki.num", "chunk_size", "plant.seed"])
def test_integers_past_64_bits_are_refused(tmp_path, capsys, no_grid, key, value):
    status, err = run(capsys, FIG08, "--set", f"{key}={value}", "--out", tmp_path / "o")
    assert status == 2 and f"{key}: --set: integer {value} is out of range" in err, err


def test_integers_past_64_bits_in_a_file_name_the_line(tmp_path, capsys):
    f = tmp_path / "big.yaml"
    f.write_text(SMALL + "chunk_size: 123456789012345678901234567890\n")
    status, err = run(capsys, f, "--out", tmp_path / "out")
    assert status == 2 and "line 4, column 13: integer 1234" in err, err


@pytest.fixture
def no_grid(monkeypatch):
    """Fails the test if a gain axis is made: the refusal must come first."""

    def refuse(*args, **kwargs):
        raise AssertionError("a gain axis was made before the refusal")

    monkeypatch.setattr(schema.GainRange, "values", property(refuse))


@pytest.mark.parametrize("value", [10_000_000_000, schema.MAX_AXIS_GAINS + 1, 2**63 - 1])
def test_a_gain_axis_past_its_limit_is_refused_before_it_is_made(tmp_path, capsys, no_grid, value):
    status, err = run(capsys, FIG08, "--set", f"sweep.ki.num={value}", "--out", tmp_path / "o")
    assert status == 2, err
    assert f"sweep.ki.num: expected at most {schema.MAX_AXIS_GAINS:,}, got {value}" in err


def test_a_grid_within_the_axis_limit_gets_the_estimate_s_refusal(tmp_path, capsys):
    status = main(
        [
            "run",
            str(FIG08),
            "--set",
            f"sweep.kp.num={schema.MAX_AXIS_GAINS}",
            "--out",
            str(tmp_path / "o"),
        ]
    )
    err = error_line(capsys)
    n = schema.MAX_AXIS_GAINS * 491 * 2
    assert status == 2 and f"= {n:,} simulations" in err and "--force runs it" in err, err


def test_an_alias_bomb_in_a_param_option_is_refused(capsys):
    value = (
        "["
        + ", ".join(
            f"&l{i} [" + ", ".join([f"*l{i - 1}" if i else "1"] * 10) + "]" for i in range(8)
        )
        + "]"
    )
    status = main(
        [
            "simulate",
            "--controller",
            f"{EXPERIMENTS.parent}/examples/user_pi.py:UserPI",
            "--param",
            f"x={value}",
        ]
    )
    err = error_line(capsys, "simulate")
    assert status == 2 and "--param: x: " in err and "aliases expand" in err, err


def test_every_reader_takes_yaml_1_2_floats():
    """``1e-5`` is a number in an experiment file, a ``--param`` and a scene description
    alike (PyYAML's YAML 1.1 reads it as a string); Python's float() is the reference."""
    from argparse import Namespace

    from slipmj.cli.options import controller_from_args

    text = "{a: 1e-5, b: -2E3, c: .5, d: 10, e: 1e5x}"
    want = {"a": float("1e-5"), "b": float("-2E3"), "c": 0.5, "d": 10, "e": "1e5x"}
    got = yaml.load(text, Loader=safe_input.BoundedLoader)  # noqa: S506 - a SafeLoader
    assert got == want and type(got["d"]) is int, got
    user = f"{EXPERIMENTS.parent}/examples/user_pi.py:UserPI"
    args = Namespace(prog="slipmj simulate", controller=user, params=["w=1e-5"])
    assert controller_from_args(args).params["w"] == float("1e-5")


@pytest.mark.parametrize("workers", ["9223372036854775808", "100000"])
def test_more_local_workers_than_the_machine_can_hold_are_refused(tmp_path, capsys, workers):
    pytest.importorskip("distributed")
    status, err = run(capsys, FIG08, "--workers", workers, "--out", tmp_path / "o")
    assert status == 2 and "workers: expected a number from 1 to" in err, err


@pytest.mark.parametrize(
    ("text", "words"),
    [
        (None, "a character device, expected a YAML scene description"),
        ("name: a\nname: b\n", "line 2, column 1: duplicate key 'name'"),
        (_bomb(8), "aliases expand to more than"),
    ],
)
def test_a_scene_description_is_read_with_the_same_bounds(tmp_path, capsys, text, words):
    pytest.importorskip("mujoco")
    path = Path("/dev/zero") if text is None else tmp_path / "scene.yaml"
    if text is not None:
        path.write_text(text if not text.startswith("  ") else "x:\n" + text)
    status = main(["scenes", str(path)])
    err = error_line(capsys, "scenes")
    assert status == 2 and f"{path}: " in err and words in err, err
