"""Two runs of different settings never share a run folder unless the user names it.

``slipmj run FILE --set KEY=VALUE`` writes its own ``runs/<name>_<backend>_<variant>``
(the grid run's results stay as they were, byte for byte); a default folder that holds a
run of other settings (the file edited since) is refused in one line before anything is
computed; ``--out`` names a folder the user means to replace.
"""

from __future__ import annotations

import pytest

from slipmj.cli import main
from slipmj.experiments.folder_names import MAX_VARIANT, first_difference, variant

SMALL = """\
name: tiny
backend: 1d
controller: [mpi]
duration: 2.0
sweep:
  kp: {start: 10, stop: 30, num: 3}
  ki: {start: 10, stop: 50, num: 3}
"""


@pytest.mark.parametrize(
    "overrides, expected",
    [
        (["sweep.method=search"], "method-search"),
        (["plant.lag_start=command"], "lag_start-command"),
        (["sweep.kp.num=10", "sweep.ki.num=10"], "kp.num-10_ki.num-10"),
        (["backend=mujoco", "scene=jaws"], "scene-jaws"),
        (["vary.plant.v0=[1, 5]"], "plant.v0-1-5"),
        (["backend=mujoco"], ""),
    ],
)
def test_a_variant_is_the_overrides_in_short(overrides, expected):
    assert variant(overrides) == expected


def test_a_long_variant_is_cut_and_keeps_two_sets_apart():
    a = variant([f"plant.seed={i}" for i in range(20)])
    b = variant([f"plant.seed={i}" for i in range(19)] + ["plant.seed=99"])
    assert len(a) <= MAX_VARIANT and len(b) <= MAX_VARIANT
    assert a != b


def test_first_difference_names_the_key_and_both_values():
    there = "sweep:\n  kp: {num: 3}\nplant: {tau: 0.0}\n"
    here = "sweep:\n  kp: {num: 3}\n  method: search\nplant: {tau: 0.05}\n"
    assert first_difference(there, here) == "sweep.method: search here, not set there"
    assert first_difference(there, there) == ""


@pytest.fixture
def tiny(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "tiny.yaml").write_text(SMALL, encoding="utf-8")
    return tmp_path


def _files(folder):
    return {
        p.relative_to(folder).as_posix(): p.read_bytes()
        for p in sorted(folder.rglob("*"))
        if p.is_file() and p.name != ".lock"
    }


def test_a_run_with_other_settings_gets_its_own_folder(tiny, capsys):
    assert main(["run", "tiny.yaml", "--quiet", "--no-figures"]) == 0
    grid = tiny / "runs" / "tiny_1d"
    before = _files(grid)
    assert main(["run", "tiny.yaml", "--quiet", "--no-figures", "--set", "plant.tau=0.05"]) == 0
    lagged = tiny / "runs" / "tiny_1d_tau-0.05"
    assert "tau: 0.05" in (lagged / "config.yaml").read_text(encoding="utf-8")
    assert _files(grid) == before, "the first run's folder was changed"
    # an override that changes nothing but the backend (or nothing) keeps the file's folder
    assert main(["run", "tiny.yaml", "--quiet", "--no-figures", "--set", "backend=1d"]) == 0
    assert sorted(p.name for p in (tiny / "runs").iterdir()) == ["tiny_1d", "tiny_1d_tau-0.05"]
    assert "-> runs/tiny_1d\n" in capsys.readouterr().out


def test_an_edited_file_is_refused_in_one_line_and_out_replaces(tiny, capsys):
    assert main(["run", "tiny.yaml", "--quiet", "--no-figures"]) == 0
    grid = tiny / "runs" / "tiny_1d"
    before = _files(grid)
    capsys.readouterr()
    (tiny / "tiny.yaml").write_text(SMALL.replace("duration: 2.0", "duration: 3.0"))
    assert main(["run", "tiny.yaml", "--quiet", "--no-figures"]) == 2
    out, err = capsys.readouterr()
    assert out == "" and err.count("\n") == 1, err
    why = "runs/tiny_1d: holds a finished run of other settings (duration: 2.0 there, 3.0 here)"
    assert why in err
    assert "--out runs/tiny_1d" in err
    assert _files(grid) == before
    # named by the user: replaced
    assert main(["run", "tiny.yaml", "--quiet", "--no-figures", "--out", "runs/tiny_1d"]) == 0
    assert "duration: 3.0" in (grid / "config.yaml").read_text(encoding="utf-8")
