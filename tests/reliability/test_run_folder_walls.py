"""Run-folder walls: slipmj writes only into an empty folder or one of its own runs, never
through a link, reads only names inside the folder, never blocks on a FIFO in it, and
stores a config that reruns from any folder."""

from __future__ import annotations

import hashlib
import json
import os
import shutil
import time
from pathlib import Path

import pytest

from slipmj.cli import main
from slipmj.experiments import runner, schema
from tests.helpers import run_slipmj

SMALL = (
    "name: small\ncontroller: [pi, mpi]\nduration: 2\n"
    "sweep: {kp: [10, 20], ki: [30, 60]}\nbounds: {max_force: 40, max_slip: 0.05}\n"
)
SEARCH = (
    "name: s\ncontroller: pi\nduration: 2\n"
    "sweep: {kp: {start: 10, stop: 100, num: 10}, ki: {start: 10, stop: 500, num: 10},"
    " method: search, budget: 20, baseline: none}\n"
)


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    base = tmp_path_factory.mktemp("walls")
    (base / "exp.yaml").write_text(SMALL)
    out = base / "run"
    assert main(["run", str(base / "exp.yaml"), "--out", str(out), "--quiet", "--no-figures"]) == 0
    return out


def run(exp: Path, out: Path, capsys, *extra) -> tuple[int, str]:
    status = main(["run", str(exp), "--out", str(out), "--quiet", "--no-figures", *extra])
    return status, capsys.readouterr().err


def error_line(err: str) -> str:
    lines = err.strip().splitlines()
    assert len(lines) == 1 and ": error: " in lines[0] and "unexpected" not in lines[0], err
    return lines[0]


@pytest.mark.parametrize("as_link", [False, True])
def test_a_users_non_empty_folder_is_never_written(tmp_path, capsys, as_link):
    """--out X, X a folder of the user's (or a link to one) holding a config.yaml and a
    results.csv of their own: refused before anything is written; their files intact."""
    exp = tmp_path / "exp.yaml"
    exp.write_text(SMALL)
    mine = tmp_path / "mine"
    mine.mkdir()
    (mine / "config.yaml").write_text("my own config\n")
    (mine / "results.csv").write_text("my,own\n1,2\n")
    out = mine
    if as_link:
        out = tmp_path / "link"
        out.symlink_to(mine)
    status, err = run(exp, out, capsys)
    assert status == 2
    assert "not empty (config.yaml, results.csv) and not made by slipmj" in error_line(err)
    assert sorted(p.name for p in mine.iterdir()) == ["config.yaml", "results.csv"]
    assert (mine / "config.yaml").read_text() == "my own config\n"


def test_an_empty_folder_and_slipmj_s_own_are_written(tmp_path, capsys, finished):
    exp = tmp_path / "exp.yaml"
    exp.write_text(SMALL)
    (tmp_path / "empty").mkdir()
    assert run(exp, tmp_path / "empty", capsys)[0] == 0
    again = tmp_path / "again"
    shutil.copytree(finished, again)
    assert run(exp, again, capsys)[0] == 0


def test_a_linked_search_folder_is_refused_and_nothing_is_written_outside(tmp_path, capsys):
    exp = tmp_path / "exp.yaml"
    exp.write_text(SEARCH)
    out = tmp_path / "run"
    assert run(exp, out, capsys)[0] == 0
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    shutil.rmtree(out / "search")
    (out / "search").symlink_to(elsewhere)
    status, err = run(exp, out, capsys)
    assert status == 2 and "search: a symbolic link inside a run folder" in error_line(err)
    assert list(elsewhere.iterdir()) == []


def test_a_deeply_nested_search_state_is_a_damaged_file_not_a_crash(tmp_path, capsys):
    exp = tmp_path / "exp.yaml"
    exp.write_text(SEARCH)
    out = tmp_path / "run"
    assert run(exp, out, capsys)[0] == 0
    (state,) = (out / "search").iterdir()
    state.write_text("[" * 100_000 + "]" * 100_000)
    status, err = run(exp, out, capsys)
    assert status == 0 and "nested too deeply" in err and "unexpected" not in err, err


def _seal(folder: Path, name: str, data: bytes) -> None:
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["files"][name] = {"bytes": len(data), "sha256": hashlib.sha256(data).hexdigest()}
    (folder / "manifest.json").write_text(json.dumps(manifest))


@pytest.mark.parametrize("name", ["figures/../../secret.png", "/etc/secret.png", "a/b/c.png"])
def test_a_manifest_name_outside_the_folder_is_refused_by_readers(tmp_path, capsys, finished, name):
    folder = tmp_path / "run"
    shutil.copytree(finished, folder)
    secret = b"\x89PNG secret"
    (tmp_path / "secret.png").write_bytes(secret)
    _seal(folder, name, secret)
    page = tmp_path / "page.html"
    assert main(["report", str(folder), "--out", str(page)]) == 2
    assert f"lists {name!r}: expected" in error_line(capsys.readouterr().err)
    assert not page.exists()
    assert main(["feasible", str(folder), "--max-force", "40", "--max-slip", "0.1"]) == 2
    assert "manifest.json: lists" in error_line(capsys.readouterr().err)


def test_a_fifo_lock_never_blocks_a_reader(tmp_path, finished):
    """An unfinished folder whose .lock is a FIFO: feasible and report answer at once."""
    folder = tmp_path / "run"
    shutil.copytree(finished, folder)
    (folder / "manifest.json").unlink()
    (folder / ".lock").unlink()
    os.mkfifo(folder / ".lock")
    for args in (
        ["feasible", folder, "--max-force", "40", "--max-slip", "0.1"],
        ["report", folder, "--out", tmp_path / "page.html"],
    ):
        done = run_slipmj(*args, timeout=60)
        assert done.returncode == 2, done.stderr
        assert "stopped before it finished" in error_line(done.stderr)


@pytest.mark.parametrize("name", ["results.csv", "pareto.csv", "manifest.json", "run.json"])
def test_a_fifo_among_a_finished_folder_s_files_never_blocks(tmp_path, capsys, finished, name):
    """A FIFO in place of a table, the manifest or run.json: the reader that needs it
    (report reads run.json, feasible the rest) says so in one line, at once."""
    folder = tmp_path / "run"
    shutil.copytree(finished, folder)
    (folder / name).unlink()
    os.mkfifo(folder / name)
    if name == "run.json":
        args = ["report", str(folder), "--out", str(tmp_path / "page.html")]
    else:
        args = ["feasible", str(folder), "--max-force", "40", "--max-slip", "0.1"]
    t0 = time.monotonic()
    assert main(args) == 2
    assert time.monotonic() - t0 < 30
    line = error_line(capsys.readouterr().err)
    assert any(w in line for w in ("a FIFO (named pipe)", "no manifest.json", "no pareto")), line


def test_a_huge_sparse_table_is_refused_by_its_size_unread(tmp_path, capsys, finished):
    """A results.csv grown to 2 GB (sparse): refused by its size against the manifest's,
    at once; it was read and hashed whole before (20 s)."""
    folder = tmp_path / "run"
    shutil.copytree(finished, folder)
    wrote = (folder / "results.csv").stat().st_size
    with open(folder / "results.csv", "r+b") as f:
        f.truncate(2 << 30)
    assert main(["feasible", str(folder), "--max-force", "40", "--max-slip", "0.1"]) == 2
    line = error_line(capsys.readouterr().err)
    want = f"(2,147,483,648 bytes, where the run wrote {wrote:,})"
    assert f"results.csv: changed since the run wrote it {want}" in line


def test_the_stored_config_reruns_from_any_folder(tmp_path):
    """A run with a relative user scene and a relative controller file: its config.yaml
    names them by absolute paths, so `slipmj run RUN/config.yaml` from elsewhere works
    and reuses every chunk."""
    here = tmp_path / "project"
    scene = here / "scenes"
    scene.mkdir(parents=True)
    from slipmj.gripper import scene as sc

    bar = Path(str(sc.MODELS)) / "gripper"
    for name in ("scene.xml", "gripper.xml"):
        shutil.copy(bar / name, scene / name)
    (scene / "scene.yaml").write_text(
        (bar / "scene.yaml").read_text().replace("name: bar", "name: mine")
    )
    shutil.copy(Path(__file__).resolve().parents[2] / "examples" / "user_pi.py", here / "ctl.py")
    (here / "exp.yaml").write_text(
        "name: rel\nbackend: mujoco\ncontroller: [mpi, ctl.py:UserPI]\nduration: 0.05\n"
        "sweep: {kp: [20], ki: [30]}\nscene: scenes/scene.yaml\n"
    )
    first = run_slipmj("run", "exp.yaml", "--out", "out", "--no-figures", cwd=here)
    assert first.returncode == 0, first.stderr
    config = (here / "out" / "config.yaml").read_text()
    assert f"scene: {scene / 'scene.yaml'}" in config and f"{here / 'ctl.py'}:UserPI" in config
    again = run_slipmj("run", here / "out" / "config.yaml", "--out", here / "out",
                       "--no-figures", cwd=tmp_path)  # fmt: skip
    assert again.returncode == 0, again.stderr
    assert "0 chunk(s) computed" in again.stdout and "2 reused" in again.stdout, again.stdout


def test_a_fifo_in_place_of_a_chunk_is_named_and_computed_again(tmp_path, finished):
    """A FIFO where a chunk file should be: the rerun says so in one warning naming its
    path (it was computed again silently) and replaces it with the chunk, never blocking
    on it."""
    folder = tmp_path / "run"
    shutil.copytree(finished, folder)
    (folder / "manifest.json").unlink()  # an unfinished run: it resumes
    part = sorted((folder / "parts").glob("*.npz"))[0]
    part.unlink()
    os.mkfifo(part)
    exp = tmp_path / "exp.yaml"
    exp.write_text(SMALL)
    t0 = time.monotonic()
    with pytest.warns(UserWarning) as caught:
        outcome = runner.run_experiment(schema.load(exp), folder, figures=False)
    assert time.monotonic() - t0 < 30 and outcome.computed == 1
    lines = [str(w.message) for w in caught if str(part) in str(w.message)]
    why = "a FIFO (named pipe), not a regular file; computing it again"
    assert len(lines) == 1 and why in lines[0], lines
    assert "\n" not in lines[0] and part.is_file() and not part.is_symlink()
