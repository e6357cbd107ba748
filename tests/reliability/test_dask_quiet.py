"""A run on local Dask workers speaks as a serial run does: a chunk that fails is one
error line (no worker log lines or tracebacks before it), the terminal's Ctrl-C is one
"interrupted" line (no worker tracebacks after it), and a task whose workers all die is
one error line naming that. Skipped without dask.distributed."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

pytest.importorskip("distributed")

from tests.helpers import run_slipmj, slipmj_env  # noqa: E402

CONTROLLER = """
import os, time
import numpy as np


class C:
    def __init__(self, kp, ki, what="", ready=""):
        self.kp, self.what, self.ready = np.asarray(kp, float), what, ready

    def reset(self, velocity):
        if self.what == "raise":
            raise ValueError("boom")
        if self.what == "exit0":
            os._exit(0)
        if self.what == "sleep":
            open(self.ready, "w").close()
            time.sleep(60)
        return self.kp * velocity

    def step(self, velocity, dt):
        return self.kp * velocity
"""


def _experiment(tmp_path: Path, what: str) -> Path:
    (tmp_path / "c.py").write_text(CONTROLLER)
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        f"name: d\ncontroller: ['{tmp_path / 'c.py'}:C']\n"
        f"params: {{what: {what}, ready: '{tmp_path / 'ready'}'}}\nduration: 0.05\n"
        "sweep: {kp: [10, 20, 30, 40], ki: [30]}\nchunk_size: 1\n"
    )
    return exp


@pytest.mark.parametrize(
    "what, said",
    [
        ("raise", "controller: {c}:C: reset raised ValueError: boom"),
        pytest.param(  # two worker restarts: slower
            "exit0", "every Dask worker that ran it died while running it", marks=pytest.mark.slow
        ),
    ],
)
def test_a_failing_chunk_on_workers_is_one_line(tmp_path, what, said):
    exp = _experiment(tmp_path, what)
    done = run_slipmj("run", exp, "--out", tmp_path / "run", "--workers", "2", timeout=240)
    assert done.returncode == 2
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1, done.stderr
    assert lines[0].startswith("slipmj run: error: ") and "unexpected" not in lines[0]
    assert said.format(c=tmp_path / "c.py") in lines[0], lines[0]


@pytest.mark.slow
def test_ctrl_c_on_workers_is_one_line(tmp_path):
    """SIGINT to the whole process group, as a terminal sends it."""
    exp = _experiment(tmp_path, "sleep")
    proc = subprocess.Popen(
        [sys.executable, "-m", "slipmj", "run", str(exp), "--out", str(tmp_path / "run"),
         "--workers", "2", "--quiet"],
        env=slipmj_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        start_new_session=True,
    )  # fmt: skip
    deadline = time.monotonic() + 180
    while not (tmp_path / "ready").exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.2)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130 and err.strip() == "slipmj: interrupted", err
