"""Run folders are slipmj's alone. A link inside one is refused and
never followed (nothing outside the folder is written); a command does not write into a
folder another command made; a run that stops midway leaves a folder readers refuse."""

from __future__ import annotations

import json
import shutil
from pathlib import Path

import pytest

from slipmj.cli import main

SMALL = (
    "name: small\ncontroller: [pi, mpi]\nduration: 2\n"
    "sweep: {kp: [10, 20], ki: [30, 60]}\nbounds: {max_force: 40, max_slip: 0.05}\n"
)


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("own")
    (base / "exp.yaml").write_text(SMALL)
    out = base / "run"
    assert main(["run", str(base / "exp.yaml"), "--out", str(out), "--quiet", "--no-figures"]) == 0
    return out


@pytest.fixture
def folder(finished, tmp_path) -> Path:
    copy = tmp_path / "run"
    shutil.copytree(finished, copy, symlinks=True)
    shutil.copy(finished.parent / "exp.yaml", tmp_path / "exp.yaml")
    return copy


def rerun(folder: Path, capsys, *extra) -> tuple[int, str]:
    status = main(
        [
            "run",
            str(folder.parent / "exp.yaml"),
            "--out",
            str(folder),
            "--quiet",
            "--no-figures",
            *extra,
        ]
    )
    return status, capsys.readouterr().err


def one_line(err: str) -> str:
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.mark.parametrize(
    "name",
    [".lock", "results.csv", "pareto.csv", "config.yaml", "manifest.json", "run.json", "parts"],
)
def test_a_link_inside_the_folder_is_refused_and_its_target_untouched(
    folder, tmp_path, capsys, name
):
    victim = tmp_path / "victim"
    if name == "parts":
        victim.mkdir()
        (victim / "keep").write_text("mine")
        shutil.rmtree(folder / name)
    else:
        victim.write_text("mine\n")
        (folder / name).unlink(missing_ok=True)
    (folder / name).symlink_to(victim)
    status, err = rerun(folder, capsys)
    assert status == 2, err
    assert f"{folder / name}: a symbolic link inside a run folder" in one_line(err)
    if name == "parts":
        assert [p.name for p in victim.iterdir()] == ["keep"]
    else:
        assert victim.read_text() == "mine\n"  # no pid, no table written through it


def test_a_linked_part_is_refused(folder, tmp_path, capsys):
    part = next((folder / "parts").glob("*.npz"))
    outside = tmp_path / "outside.npz"
    part.rename(outside)
    part.symlink_to(outside)
    before = outside.read_bytes()
    status, err = rerun(folder, capsys)
    assert status == 2 and f"{part}: a symbolic link inside a run folder" in one_line(err)
    assert outside.read_bytes() == before


@pytest.mark.parametrize("name", ["pareto.csv", "manifest.json", "config.yaml"])
def test_readers_do_not_follow_a_link_either(folder, tmp_path, capsys, name):
    outside = tmp_path / name
    shutil.copy(folder / name, outside)
    (folder / name).unlink()
    (folder / name).symlink_to(outside)
    status = main(["feasible", str(folder)])
    err = capsys.readouterr().err
    assert status == 2 and "symbolic link" in one_line(err), err


def test_crossval_does_not_write_into_a_sweep_s_folder(folder, capsys):
    pytest.importorskip("mujoco")
    before = {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()}
    status = main(
        ["crossval", "--out", str(folder), "--kp", "10", "--ki", "30", "--duration", "0.05"]
    )
    err = capsys.readouterr().err
    assert status == 2, err
    assert (
        f"{folder}: made by slipmj run; slipmj crossval writes only into its own "
        "folders" in one_line(err)
    )
    assert {p.name: p.read_bytes() for p in folder.iterdir() if p.is_file()} == before


def test_a_sweep_of_an_older_slipmj_is_still_known_as_a_run_s(folder, capsys):
    # Before .slipmj existed, the manifest (listing results.csv) says whose folder it is.
    (folder / ".slipmj").unlink()
    manifest = json.loads((folder / "manifest.json").read_text())
    del manifest["command"]
    (folder / "manifest.json").write_text(json.dumps(manifest))
    status = main(
        ["crossval", "--out", str(folder), "--kp", "10", "--ki", "30", "--duration", "0.05"]
    )
    assert status == 2 and "made by slipmj run" in capsys.readouterr().err
    status, err = rerun(folder, capsys)
    assert status == 0, err  # and slipmj run itself may write there


def test_the_manifest_names_the_command(folder):
    assert json.loads((folder / "manifest.json").read_text())["command"] == "run"
    assert json.loads((folder / ".slipmj").read_text()) == {"command": "run"}


def test_a_run_that_fails_while_writing_leaves_a_folder_readers_refuse(folder, capsys, monkeypatch):
    from slipmj.experiments import tables

    def broken(*args, **kwargs):
        raise OSError(28, "No space left on device")

    # A rerun with other settings: its chunks are new, then writing pareto.csv fails,
    # after results.csv was replaced. Nothing may read as the old run (half-valid).
    monkeypatch.setattr(tables, "pareto_table", broken)
    status, err = rerun(folder, capsys, "--set", "duration=1")
    assert status == 2 and "No space left on device" in err
    monkeypatch.undo()
    status = main(["feasible", str(folder)])
    err = capsys.readouterr().err
    assert status == 2, err
    assert (
        f"{folder}: no manifest.json: the slipmj command that writes it stopped before "
        "it finished" in one_line(err)
    )
    status, err = rerun(folder, capsys)
    assert status == 0 and main(["feasible", str(folder)]) == 0  # a rerun mends it


def test_a_run_stopped_during_its_chunks_is_refused_by_readers(tmp_path, capsys):
    exp = tmp_path / "exp.yaml"
    bad = tmp_path / "bad.py"
    bad.write_text(
        "import numpy as np\n\nclass Bad:\n    def __init__(self, kp, ki):\n"
        "        self.kp = np.asarray(kp)\n    def reset(self, v):\n"
        "        return self.kp * v\n    def step(self, v, dt):\n"
        "        raise RuntimeError('stop')\n"
    )
    exp.write_text(
        f"name: x\ncontroller: {bad}:Bad\nduration: 0.01\nsweep: {{kp: [10], ki: [30]}}\n"
    )
    out = tmp_path / "run"
    assert main(["run", str(exp), "--out", str(out), "--quiet"]) == 2
    capsys.readouterr()
    assert main(["feasible", str(out), "--max-force", "40", "--max-slip", "0.1"]) == 2
    assert "stopped before it finished" in one_line(capsys.readouterr().err)
