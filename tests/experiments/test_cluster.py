"""Sweeps on a Dask cluster started by hand: the same files as a serial run, a lost worker
loses only its chunk, resume and progress still work. Skipped without dask.distributed.

The cluster is what a user starts: ``dask scheduler`` and ``dask worker ADDRESS`` in their
own processes, on this machine's loopback.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest
from helpers import small_grid

pytest.importorskip("distributed")

from slipmj import allocator  # noqa: E402
from slipmj.cli import main  # noqa: E402
from slipmj.experiments import schema  # noqa: E402
from slipmj.experiments.pool import DaskPool  # noqa: E402
from slipmj.experiments.runner import run_experiment  # noqa: E402

REPO = Path(__file__).resolve().parents[2]
FIG08 = REPO / "experiments" / "fig08_mpi_pareto.yaml"
SMALL = small_grid(6, 7, "chunk_size=5")

#: A user's PI that ends its own worker process the first time it runs, where the marker
#: file named by SLIPMJ_TEST_DIE_ONCE does not exist yet (only the workers have that
#: variable: the serial run in the test process never dies).
DYING_PI = """
import os
import sys

sys.path.insert(0, {examples!r})
from user_pi import UserPI


class DyingPI(UserPI):
    def reset(self, velocity):
        marker = os.environ.get("SLIPMJ_TEST_DIE_ONCE")
        if marker and not os.path.exists(marker):
            open(marker, "w").close()
            os._exit(1)  # the worker process dies in the middle of a chunk
        return super().reset(velocity)
"""


def _dask(*args, env=None, cwd=None):
    return subprocess.Popen(
        [sys.executable, "-m", "distributed.cli." + args[0], *args[1:]],
        env={**os.environ, **(env or {})},
        cwd=cwd,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )


@pytest.fixture(scope="module")
def cluster(tmp_path_factory):
    """A scheduler and two single-threaded workers, started as a user would."""
    root = tmp_path_factory.mktemp("cluster")
    info = root / "scheduler.json"
    marker = root / "died"
    procs = [
        _dask(
            "dask_scheduler",
            "--scheduler-file",
            str(info),
            "--port",
            "0",
            "--no-dashboard",
            "--host",
            "127.0.0.1",
        )
    ]
    try:
        for _ in range(300):
            if info.exists() and info.read_text().strip():
                break
            time.sleep(0.1)
        address = json.loads(info.read_text())["address"]
        procs.append(
            _dask(
                "dask_worker",
                address,
                "--nworkers",
                "2",
                "--nthreads",
                "1",
                "--no-dashboard",
                "--host",
                "127.0.0.1",
                env={"SLIPMJ_TEST_DIE_ONCE": str(marker)},
                cwd=str(REPO),
            )
        )
        pool = DaskPool(address=address)
        for _ in range(300):
            if len(pool.client.scheduler_info()["workers"]) == 2:
                break
            time.sleep(0.1)
        pool.close()
        yield address, marker, root
    finally:
        for p in reversed(procs):
            p.kill()
        for p in procs:
            p.wait(timeout=30)


def _run(out, *extra):
    args = ["run", str(FIG08), "--out", str(out), "--quiet", "--no-figures"]
    return main([*args, *sum((["--set", s] for s in SMALL), []), *extra])


def test_a_sweep_on_the_cluster_writes_the_serial_run_s_files(cluster, tmp_path, capsys):
    address, _, _ = cluster
    assert _run(tmp_path / "serial") == 0
    assert _run(tmp_path / "dask", "--scheduler", address) == 0
    for name in ("results.csv", "pareto.csv", "config.yaml"):
        assert (tmp_path / "dask" / name).read_bytes() == (tmp_path / "serial" / name).read_bytes()
    assert "18 chunk(s) computed" in capsys.readouterr().out  # 2 controllers x 42/5


def test_a_dying_worker_loses_only_its_chunk(cluster, tmp_path):
    address, marker, root = cluster
    ctl = root / "dying_pi.py"
    ctl.write_text(textwrap.dedent(DYING_PI.format(examples=str(REPO / "examples"))))
    # 0.2 s runs: a user's class is stepped every 1e-4 s; how long a chunk computes does
    # not matter to what is lost when its worker dies
    exp = schema.load(
        FIG08, [*SMALL, f"controller='{ctl}:DyingPI'", "sweep.kp.num=2", "duration=0.2"]
    )
    serial = run_experiment(exp, tmp_path / "serial", figures=False)
    pool = DaskPool(address=address)
    try:
        seen = []
        done = run_experiment(
            exp,
            tmp_path / "dask",
            figures=False,
            pool=pool,
            progress=lambda d, t: seen.append((d, t)),
        )
    finally:
        pool.close()
    assert marker.exists(), "no worker died: the test tested nothing"
    assert done.computed == serial.computed == 3
    assert (tmp_path / "dask" / "results.csv").read_bytes() == (
        tmp_path / "serial" / "results.csv"
    ).read_bytes()
    assert seen[-1] == (14, 14) and len(seen) == 3  # progress per finished chunk


def test_an_interrupted_cluster_run_resumes(cluster, tmp_path):
    address, _, _ = cluster
    exp = schema.load(FIG08, SMALL)
    pool = DaskPool(address=address)
    try:
        stop = []

        def interrupt(chunk, computed):
            stop.append(chunk)
            if len(stop) == 5:
                raise KeyboardInterrupt

        with pytest.raises(KeyboardInterrupt):
            run_experiment(exp, tmp_path / "run", figures=False, pool=pool, on_chunk=interrupt)
        again = run_experiment(exp, tmp_path / "run", figures=False, pool=pool)
    finally:
        pool.close()
    assert again.reused >= 5 and again.reused + again.computed == 18


def test_without_a_scheduler_the_error_is_one_line():
    from slipmj.errors import UnavailableError

    with pytest.raises(
        UnavailableError, match="cannot reach the Dask scheduler at tcp://127.0.0.1:9"
    ):
        DaskPool(address="tcp://127.0.0.1:9", timeout=2)


def _thresholds():
    return os.environ.get("MALLOC_TRIM_THRESHOLD_"), os.environ.get("MALLOC_MMAP_THRESHOLD_")


def test_local_workers_start_with_slipmj_s_allocator_thresholds(monkeypatch):
    """Dask starts local workers with MALLOC_TRIM_THRESHOLD_=65536, under which the
    piecewise-exact fold took 1.4-1.7x its CPU outside Dask (page faults on every freed
    temporary); DaskPool's local workers start with slipmj.allocator's thresholds
    instead, and a value the user sets in the environment still reaches them."""
    for key in allocator.ENVIRON:
        monkeypatch.delenv(key, raising=False)
    keep = str(allocator.KEEP_BYTES)
    pool = DaskPool(workers=1)
    try:
        assert [v for _, v in pool.run(_thresholds, [()])] == [(keep, keep)]
    finally:
        pool.close()
    monkeypatch.setenv("MALLOC_TRIM_THRESHOLD_", "1048576")
    pool = DaskPool(workers=1)
    try:
        assert [v for _, v in pool.run(_thresholds, [()])] == [("1048576", keep)]
    finally:
        pool.close()


def test_a_local_cluster_that_does_not_start_is_one_line_naming_it(monkeypatch):
    """A local cluster's failure (here a stand-in for Dask's "Nanny failed to start") is
    named as one: there is no scheduler address to blame."""
    import dask.distributed

    def refuse(**kwargs):
        raise OSError("Nanny failed\nto start.")

    monkeypatch.setattr(dask.distributed, "LocalCluster", refuse)
    from slipmj.errors import UnavailableError

    with pytest.raises(UnavailableError) as err:
        DaskPool(workers=2)
    assert str(err.value) == (
        "cannot start a local Dask cluster of 2 worker(s): Nanny failed to start."
    )
