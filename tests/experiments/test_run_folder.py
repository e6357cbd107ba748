"""Run folders as careless users and unlucky machines treat them: damaged, cut, copied-in
and foreign files, two writers, read-only folders. Each case ends in one clear line or a
correct result, never in a silently wrong table.

Every run here is the 1-D closed form on a 4 x 5 grid (a fraction of a second).
"""

from __future__ import annotations

import json
import os
import shutil
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from helpers import EXPERIMENTS, make_read_only, make_writable, run_slipmj, set_options, small_grid

from slipmj.cli import main
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.store import RunFolder
from slipmj.experiments.tables import read_table

FIG08 = str(EXPERIMENTS / "fig08_mpi_pareto.yaml")  # MPI and PI
#: 20 gain pairs in chunks of 7: 3 chunks per controller, the last one short.
SMALL = [*set_options(small_grid(4, 5, "chunk_size=7", duration=None)), "--quiet", "--no-figures"]


def run(out, *extra) -> int:
    return main(["run", FIG08, "--out", str(out), *SMALL, *extra])


def one_error_line(err: str) -> str:
    assert err.count("\n") == 1 and "Traceback" not in err, err
    return err


@pytest.fixture(scope="module")
def finished(tmp_path_factory) -> Path:
    """A finished run folder; tests copy it before they damage anything."""
    out = tmp_path_factory.mktemp("runs") / "fig08"
    assert run(out) == 0
    return out


@pytest.fixture
def folder(finished, tmp_path) -> Path:
    copy = tmp_path / "fig08"
    shutil.copytree(finished, copy)
    return copy


def feasible(folder, capsys, *extra):
    status = main(["feasible", str(folder), "--max-force", "40", "--max-slip", "0.1", *extra])
    return status, capsys.readouterr()


# -- chunks -------------------------------------------------------------------------------


def parts(folder: Path) -> list[Path]:
    return sorted((folder / "parts").glob("*.npz"))


@pytest.mark.parametrize("damage", ["truncated", "another chunk", "edited", "NaN"])
def test_a_stored_chunk_that_does_not_verify_is_computed_again(folder, finished, capsys, damage):
    from slipmj.experiments.store import part_digest

    victim, other = parts(folder)[0], parts(folder)[1]
    if damage == "truncated":
        victim.write_bytes(victim.read_bytes()[:300])
        why = "cannot be read, truncated or damaged (BadZipFile)"
    elif damage == "another chunk":  # a valid file of another chunk under this name
        shutil.copyfile(other, victim)
        why = "holds another chunk (its inputs' hash differs from its name)"
    elif damage == "edited":  # a plausible hand edit, the key kept: TSD 5 % more
        with np.load(victim) as data:
            arrays = dict(data)
        arrays["tsd"] = arrays["tsd"] * 1.05
        np.savez(victim, **arrays)
        why = "changed since slipmj wrote it (its content differs from its digest)"
    else:  # NaN written by slipmj itself (its digest matches): the sense check finds it
        with np.load(victim) as data:
            arrays = dict(data)
        arrays["mnf"][2] = np.nan
        del arrays["part_sha256"]
        np.savez(victim, **arrays, part_sha256=np.array(part_digest(arrays)))
        why = "holds NaN or infinite mnf for runs that did not diverge"
    capsys.readouterr()
    assert run(folder) == 0
    out, err = capsys.readouterr()
    assert f"{victim}: {why}; computing it again" in err and err.count("\n") == 1, err
    assert (
        "1 chunk(s) computed (1 of them replacing stored chunks that did not verify), "
        "5 reused" in out
    ), out
    info = json.loads((folder / "run.json").read_text())
    assert info["rejected_chunks"] == 1 and info["rejected"][0].startswith(
        f"parts/{victim.name}: {why}"
    )
    # The tables are those of the untouched run, byte for byte.
    for name in ("results.csv", "pareto.csv"):
        assert (folder / name).read_bytes() == (finished / name).read_bytes(), name
    assert run(folder) == 0, "the replaced chunk verifies now"
    assert "0 chunk(s) computed, 6 reused" in capsys.readouterr().out


# -- readers: damaged, cut, missing, foreign files -----------------------------------------


def cut_before_pi(path: Path) -> None:
    """pareto.csv cut at the row boundary where the PI front starts."""
    lines = path.read_text().splitlines(keepends=True)
    first_pi = next(i for i, line in enumerate(lines) if ",pi," in line)
    path.write_text("".join(lines[:first_pi]))


#: case -> (file, how it is damaged, words of the error line). Both readers name the file.
DAMAGES = {
    "pareto.csv cut at a row boundary": ("pareto.csv", cut_before_pi, "cut: "),
    "pareto.csv with garbage": (
        "pareto.csv",
        lambda p: p.write_bytes(p.read_bytes().replace(b",mpi,", b",m\xffi,", 1)),
        "changed since the run wrote it",
    ),
    "config.yaml of another run": (
        "config.yaml",
        lambda p: p.write_text(p.read_text().replace("mass: 1.0", "mass: 2.0")),
        "changed since the run wrote it",
    ),
    "config.yaml not UTF-8": (
        "config.yaml",
        lambda p: p.write_bytes(b"\xff" + p.read_bytes()[1:]),
        "changed since the run wrote it",
    ),
    "config.yaml deleted": (
        "config.yaml",
        lambda p: p.unlink(),
        "missing (listed in manifest.json)",
    ),
    "run.json cut": ("run.json", lambda p: p.write_text(p.read_text()[:40]), "cut: "),
    "manifest.json damaged": (
        "manifest.json",
        lambda p: p.write_text('{"format": 1, "fi'),
        "not valid JSON",
    ),
}


def test_a_chunk_that_would_unpack_past_the_bound_is_not_unpacked(folder, capsys, monkeypatch):
    """A chunk of a few kB that unpacks to more than slipmj reads back (a zip of zeros):
    judged from the zip's directory, computed again, never unpacked."""
    from slipmj.experiments import store

    victim = parts(folder)[0]
    np.savez_compressed(victim, mnf=np.zeros(1 << 18))  # 2 MiB of zeros in about 2 kB
    assert victim.stat().st_size < 1 << 14
    monkeypatch.setattr(store, "MAX_RUN_FILE_BYTES", 1 << 20)
    monkeypatch.setattr(np, "load", lambda *a, **k: pytest.fail("unpacked"), raising=True)
    arrays, why = RunFolder(folder).load_part(victim.stem)
    assert arrays is None and why.startswith("would unpack to 2,097,"), why
    assert why.endswith("bytes, more than the 1,048,576 slipmj reads back")


@pytest.mark.parametrize("case", DAMAGES, ids=list(DAMAGES))
def test_damaged_files_are_named_by_feasible_and_report(folder, capsys, case):
    name, damage, words = DAMAGES[case]
    damage(folder / name)
    page = folder.parent / "page.html"
    commands = [["report", str(folder), "--out", str(page)]]
    if name != "run.json":  # feasible does not read run.json
        commands.append(["feasible", str(folder), "--max-force", "40", "--max-slip", "0.1"])
    for command in commands:
        assert main(command) == 2, command
        out, err = capsys.readouterr()
        assert out == "" and err.startswith(f"slipmj {command[0]}: error: {folder / name}: "), err
        assert words in one_error_line(err), err
    assert not page.exists()


def test_a_deleted_pareto_csv(folder, capsys):
    (folder / "pareto.csv").unlink()
    status, got = feasible(folder, capsys)
    assert status == 2 and f"{folder}: no pareto.csv (not a finished slipmj run folder)" in got.err
    assert main(["report", str(folder), "--out", str(folder.parent / "page.html")]) == 2
    assert f"{folder / 'pareto.csv'}: missing (listed in manifest.json)" in capsys.readouterr().err


def test_a_folder_without_manifest_is_refused_by_both_readers(folder, capsys):
    """A folder of an older slipmj, or made by hand (no manifest): refused, not warned
    about (a hand-made folder with MNF -5 N was listed as feasible)."""
    (folder / "manifest.json").unlink()
    (folder / ".slipmj").unlink()  # as an older slipmj left it
    status, got = feasible(folder, capsys)
    assert status == 2 and one_error_line(got.err), got
    assert f"{folder}: no manifest.json: not a finished slipmj run folder" in got.err
    assert main(["report", str(folder), "--out", str(folder.parent / "page.html")]) == 2
    assert "no manifest.json" in capsys.readouterr().err


def test_an_interrupted_rerun_with_other_settings_leaves_the_old_run_readable(
    folder, finished, capsys, monkeypatch
):
    from slipmj.experiments import chunks

    real = chunks.compute
    calls = []

    def interrupted(*args, **kwargs):
        calls.append(1)
        if len(calls) == 2:
            raise KeyboardInterrupt
        return real(*args, **kwargs)

    monkeypatch.setattr(chunks, "compute", interrupted)
    assert run(folder, "--set", "plant.mass=1.5") == 130
    # The folder still holds the first run, whole: its config, its tables.
    assert (folder / "config.yaml").read_bytes() == (finished / "config.yaml").read_bytes()
    status, got = feasible(folder, capsys)
    assert status == 0 and "PI" in got.out and "MPI" in got.out
    # Had the rerun died while writing its files, the config would not match its tables:
    # readers refuse that mix.
    (folder / "config.yaml").write_text(
        (folder / "config.yaml").read_text().replace("mass: 1.0", "mass: 1.5")
    )
    status, got = feasible(folder, capsys)
    assert status == 2 and "config.yaml: changed since the run wrote it" in got.err


def test_report_reads_only_what_the_run_wrote(folder, capsys):
    """A figure dropped into figures/ by hand is not shown as the run's."""
    assert (
        main(["run", FIG08, "--out", str(folder), *SMALL[:-1], "--set", "figures=[pareto]"]) == 0
    )  # draws figures/pareto.png
    png = (folder / "figures" / "pareto.png").read_bytes()
    (folder / "figures" / "stranger.png").write_bytes(png)
    page = folder.parent / "page.html"
    capsys.readouterr()
    assert main(["report", str(folder), "--out", str(page)]) == 0
    html = page.read_text()
    assert "pareto.png" in html and "stranger.png" not in html
    (folder / "figures" / "pareto.png").write_bytes(png[:1000])
    assert main(["report", str(folder), "--out", str(page)]) == 2
    assert f"{folder / 'figures' / 'pareto.png'}: cut: 1,000 of" in capsys.readouterr().err


def test_damaged_crossval_json_is_named(tmp_path, capsys):
    out = tmp_path / "cv"
    folder = RunFolder(out)
    folder.write_config("name: crossval\nbackend: mujoco vs 1d\n")
    folder.write_table("crossval.json", '{"rows": [')
    folder.write_manifest(["config.yaml", "crossval.json"])
    assert main(["report", str(out), "--out", str(tmp_path / "r.html")]) == 2
    err = one_error_line(capsys.readouterr().err)
    assert f"{out / 'crossval.json'}: not valid JSON" in err


def test_a_file_given_as_run_folder(tmp_path, capsys):
    path = tmp_path / "results.csv"
    path.write_text("x\n")
    for command in (
        ["feasible", str(path), "--max-force", "1", "--max-slip", "1"],
        ["report", str(path), "--out", str(tmp_path / "r.html")],
    ):
        assert main(command) == 2
        err = one_error_line(capsys.readouterr().err)
        assert f"{path}: is a file, expected a run folder" in err, err


# -- writers: one at a time -------------------------------------------------------------


def test_a_second_writer_refuses_or_waits(folder, capsys):
    with RunFolder(folder).lock():  # another run, writing this folder now
        assert run(folder) == 2
        err = one_error_line(capsys.readouterr().err)
        assert f"{folder}: in use by another slipmj run (pid " in err and "--wait" in err
        status, got = feasible(folder, capsys)
        assert status == 0, "readers read the last finished run meanwhile"
    holder = RunFolder(folder).lock()
    holder.__enter__()
    release = threading.Timer(1.0, holder.__exit__, (None, None, None))
    release.start()
    t0 = time.monotonic()
    assert run(folder, "--wait") == 0
    assert time.monotonic() - t0 >= 0.9, "it waited for the other writer"
    release.join()


def test_a_reader_during_the_final_writes_is_told_a_run_is_writing(folder, capsys):
    (folder / "config.yaml").write_text("name: half-written\n")
    with RunFolder(folder).lock():
        status, got = feasible(folder, capsys)
    assert status == 2 and f"{folder}: a slipmj run (pid " in got.err
    assert "is writing it now" in got.err


# -- places that cannot be written -----------------------------------------------------------


def test_out_that_is_a_fifo_is_named_so(tmp_path, capsys):
    path = tmp_path / "pipe"
    os.mkfifo(path)
    assert run(path) == 2
    err = one_error_line(capsys.readouterr().err)
    assert err == f"slipmj run: error: {path}: is a FIFO (named pipe), expected a folder\n"


def test_out_that_is_a_file(tmp_path, capsys):
    path = tmp_path / "taken"
    path.write_text("not a folder")
    assert run(path) == 2
    err = one_error_line(capsys.readouterr().err)
    assert err == f"slipmj run: error: {path}: is a file, expected a folder\n"
    assert path.read_text() == "not a folder"


def test_a_full_disk_is_refused_before_the_run(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(RunFolder, "free_bytes", lambda self: 1000.0)
    assert run(tmp_path / "out") == 2
    err = one_error_line(capsys.readouterr().err)
    assert "would write about" in err and "more than the 1000 B free on its disk" in err
    assert not (tmp_path / "out").exists()


def test_a_disk_that_fills_during_the_writes_names_the_file(tmp_path, capsys, monkeypatch):
    import errno
    import os

    real = os.replace

    def full(src, dst):
        if str(dst).endswith("results.csv"):
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(src, dst)

    monkeypatch.setattr(os, "replace", full)
    assert run(tmp_path / "out") == 2
    err = one_error_line(capsys.readouterr().err)
    assert err == (
        f"slipmj run: error: {tmp_path / 'out' / 'results.csv'}: cannot write "
        "(No space left on device)\n"
    )
    assert not list((tmp_path / "out").glob(".tmp-*")), "no temporary file left behind"


def test_read_only_run_folder(folder, tmp_path):
    """Reading a read-only run folder works; writing into it fails before any work."""
    make_read_only(folder)
    try:
        done = run_slipmj(
            "feasible", folder, "--max-force", "40", "--max-slip", "0.1", as_plain_user=True
        )
        assert done.returncode == 0 and "Pareto-optimal gain pair(s)" in done.stdout, done
        assert done.stderr == ""
        done = run_slipmj("report", folder, as_plain_user=True)  # default: into the folder
        assert done.returncode == 2 and done.stdout == ""
        assert done.stderr == (
            f"slipmj report: error: {folder}: cannot write here "
            "(Permission denied); write the page elsewhere with "
            "--out FILE.html\n"
        ), done.stderr
        done = run_slipmj("report", folder, "--out", tmp_path / "page.html", as_plain_user=True)
        assert done.returncode == 0 and (tmp_path / "page.html").stat().st_size > 1000, done
        done = run_slipmj(
            "run",
            FIG08,
            "--out",
            folder,
            *SMALL[:-2],
            "--set",
            "plant.mass=1.5",
            as_plain_user=True,
        )
        assert done.returncode == 2, done
        assert (
            done.stderr == f"slipmj run: error: {folder}: cannot write here (Permission denied)\n"
        ), done.stderr
    finally:
        make_writable(folder)


def test_closed_pipe_ends_quietly(finished, tmp_path):
    """``slipmj feasible ... | head -1``: the first line, then silence, status 0 or 141."""
    import subprocess

    from helpers import slipmj_env

    cmd = f"python3 -m slipmj feasible {finished} --max-force 40 --max-slip 0.1 --limit 0"
    for reader, statuses in (("head -1", {0, 141}), ("true", {141})):
        # "true" exits before slipmj writes: the write must meet a closed pipe.
        done = subprocess.run(
            ["bash", "-c", f"{cmd} 2>{tmp_path}/err | {reader}; echo ${{PIPESTATUS[0]}}"],
            capture_output=True,
            text=True,
            env=slipmj_env(),
            timeout=120,
        )
        lines = done.stdout.splitlines()
        assert int(lines[-1]) in statuses, (reader, done.stdout)
        assert (tmp_path / "err").read_text() == "", (reader, (tmp_path / "err").read_text())
        if reader == "head -1":
            assert lines[0].startswith("MPI: ") and len(lines) == 2


def test_the_table_reader_names_a_missing_column(tmp_path):
    from slipmj.errors import DamagedFileError

    path = tmp_path / "pareto.csv"
    path.write_text("case,label,controller,kp,ki,mnf\n0,,pi,10,10,1\n")
    with pytest.raises(DamagedFileError, match=r"line 1: missing column\(s\) tsd"):
        read_table(path)


def test_a_mujoco_chunk_belongs_to_its_model_and_step(monkeypatch):
    """A stored MuJoCo result is reused only for the model files and the time step that
    made it: another scene (its digest) or another step gives other chunk keys; the 1-D
    model's keys do not depend on them."""
    from slipmj import simulation
    from slipmj.core.choices import Backend
    from slipmj.experiments import chunks, schema

    exp = schema.load(FIG08).replace(backend=Backend.MUJOCO)
    keys = [c.key for c in chunks.plan(RunPlan.of(exp))]
    assert keys == [c.key for c in chunks.plan(RunPlan.of(exp))]
    assert set(keys).isdisjoint(c.key for c in chunks.plan(RunPlan.of(exp.replace(dt=5e-4))))
    one_d = [c.key for c in chunks.plan(RunPlan.of(exp.replace(backend=Backend.ONE_D)))]
    monkeypatch.setattr(simulation, "mujoco_model_digest", lambda *_: "another scene")
    assert set(keys).isdisjoint(c.key for c in chunks.plan(RunPlan.of(exp)))
    assert one_d == [c.key for c in chunks.plan(RunPlan.of(exp.replace(backend=Backend.ONE_D)))]
