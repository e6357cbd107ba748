"""A user's controller is arbitrary code inside slipmj's process; what slipmj promises
holds anyway (slipmj.cli.supervise): exit status 0 only for a finished command, one JSON
document on stdout with --json, a finished folder or an error. Signals sent to the
command reach the work; killing it frees its run folder. Every case runs `slipmj` as a
user's shell would (a child process with a timeout)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from slipmj.cli import supervise
from tests.helpers import run_slipmj, slipmj_env

pytestmark = pytest.mark.skipif(not supervise.available(), reason="supervision is Linux's")

PLUGIN = textwrap.dedent('''
    import os, sys, time
    import numpy as np

    if os.environ.get("PLUGIN_AT_IMPORT") == "exit0":
        os._exit(0)


    class Bad:
        """K_P v, misbehaving at its fifth step as ``what`` says."""

        def __init__(self, kp, ki, what="", ready=""):
            self.kp, self.what, self.ready, self.n = np.asarray(kp, float), what, ready, 0
            if what == "exit0-init":
                os._exit(0)

        def reset(self, velocity):
            return self.kp * velocity

        def step(self, velocity, dt):
            self.n += 1
            if self.n == 5:
                if self.what == "exit0":
                    os._exit(0)
                if self.what == "exit3":
                    os._exit(3)
                if self.what == "fd1":
                    os.write(1, b"NOISE written to descriptor 1\\n")
                if self.what == "crash":
                    import ctypes
                    ctypes.string_at(0)
                if self.what == "sleep":
                    open(self.ready, "w").close()
                    # work that runs Python between short waits, as a controller's does: a
                    # signal that the kernel hands to another of the process's threads
                    # (MuJoCo's, a pool's) is acted on by the main thread only between
                    # bytecodes, so one 60 s sleep could hide it for 60 s
                    for _ in range(600):
                        time.sleep(0.1)
            return self.kp * velocity
''')


@pytest.fixture
def plugin(tmp_path) -> str:
    path = tmp_path / "bad.py"
    path.write_text(PLUGIN)
    return f"{path}:Bad"


def simulate(plugin, what, *extra, **kw):
    return run_slipmj(
        "simulate", "--controller", plugin, "--param", f"what={what}", "--duration", "0.05",
        *extra, timeout=120, **kw,
    )  # fmt: skip


def one_error_line(done, *words):
    lines = done.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("slipmj simulate: error: "), done.stderr
    for w in words:
        assert w in lines[0], lines[0]
    assert "Traceback" not in done.stderr


@pytest.mark.parametrize("what, code", [("exit0", 0), ("exit0-init", 0), ("exit3", 3)])
def test_a_plugin_ending_the_process_is_an_error_never_success(plugin, what, code):
    done = simulate(plugin, what, "--json")
    assert done.returncode == 2 and done.stdout == "", (done.returncode, done.stdout)
    one_error_line(done, f"exit status {code} before it finished")


def test_a_plugin_ending_the_process_at_import_is_an_error(plugin):
    done = subprocess.run(
        [sys.executable, "-m", "slipmj", "simulate", "--controller", plugin, "--duration", "0.05"],
        env=slipmj_env(PLUGIN_AT_IMPORT="exit0"), capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    one_error_line(done, "exit status 0 before it finished")


def test_a_crash_in_a_plugin_is_one_line(plugin):
    done = simulate(plugin, "crash")
    assert done.returncode == 2
    one_error_line(done, "killed by SIGSEGV before it finished")


def test_bytes_written_to_descriptor_1_do_not_break_json(plugin):
    done = simulate(plugin, "fd1", "--json", "--backend", "mujoco")
    assert done.returncode == 0, done.stderr
    result = json.loads(done.stdout)  # the one document, whole
    assert result["kp"] == 20.0 and "NOISE" not in done.stdout
    assert "NOISE written to descriptor 1" in done.stderr


def test_a_run_a_plugin_ends_leaves_an_unfinished_folder_and_exit_2(plugin, tmp_path):
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        f"name: p\ncontroller: ['{plugin}']\nparams: {{what: exit0}}\nduration: 0.05\n"
        "sweep: {kp: [10, 20], ki: [30]}\n"
    )
    done = run_slipmj("run", exp, "--out", tmp_path / "run", timeout=120)
    assert done.returncode == 2, done.stderr
    assert "before it finished" in done.stderr
    assert not (tmp_path / "run" / "manifest.json").exists()
    feasible = run_slipmj("feasible", tmp_path / "run", "--max-force", "40", "--max-slip", "1")
    assert feasible.returncode == 2 and "stopped before it finished" in feasible.stderr


def _default_sigint() -> None:
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _started(plugin, tmp_path, *args):
    """``slipmj run`` of a sweep whose controller sleeps at its fifth step, once it has
    got there (the work is under way)."""
    ready = tmp_path / "ready"
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        f"name: p\ncontroller: ['{plugin}']\nparams: {{what: sleep, ready: '{ready}'}}\n"
        "duration: 0.05\nsweep: {kp: [10], ki: [30]}\n"
    )
    # started as from a terminal, SIGINT at its default: a process started with SIGINT
    # ignored (nohup, a non-interactive shell's background job, a test worker whose
    # parent ignores it) keeps it ignored, as POSIX has it, and Python then never raises
    # KeyboardInterrupt: the forwarding under test would have nothing to deliver to
    proc = subprocess.Popen(
        [sys.executable, "-m", "slipmj", "run", str(exp), "--out", str(tmp_path / "run"), *args],
        env=slipmj_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
        preexec_fn=_default_sigint,
    )  # fmt: skip
    deadline = time.monotonic() + 120
    while not ready.exists():
        assert proc.poll() is None and time.monotonic() < deadline, proc.communicate()
        time.sleep(0.1)
    return proc


def _gone(pid: int, seconds: float = 10.0) -> bool:
    deadline = time.monotonic() + seconds
    while time.monotonic() < deadline:
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return True
        time.sleep(0.1)
    return False


def test_signals_sent_to_the_command_reach_the_work(plugin, tmp_path):
    proc = _started(plugin, tmp_path)
    worker = int((tmp_path / "run" / ".lock").read_text())  # the child holds the lock
    assert worker != proc.pid
    proc.send_signal(signal.SIGINT)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 130 and err.strip() == "slipmj: interrupted", err
    assert _gone(worker)


def test_killing_the_command_kills_the_work_and_frees_the_folder(plugin, tmp_path):
    proc = _started(plugin, tmp_path)
    worker = int((tmp_path / "run" / ".lock").read_text())
    proc.kill()
    proc.communicate(timeout=60)
    assert _gone(worker), "the supervised child outlived its parent"
    proc = _started(plugin, tmp_path)  # the lock is free again
    proc.send_signal(signal.SIGTERM)
    proc.communicate(timeout=60)
    assert proc.returncode == -signal.SIGTERM


@pytest.mark.parametrize(
    "args, words",
    [
        (["simulate", "--bogus"], "unrecognized arguments: --bogus"),
        ([], "the following arguments are required"),
    ],
)
def test_a_usage_error_is_its_own_line_under_the_supervisor(args, words):
    """A usage error ends the supervised command through argparse's sys.exit(2): its
    line alone, not also one about a command cut short (--help: below)."""
    done = run_slipmj(*args, timeout=60)
    assert done.returncode == 2 and words in done.stderr, done.stderr
    assert len(done.stderr.strip().splitlines()) == 1 and "before it finished" not in done.stderr


def test_python_callers_are_not_supervised(capsys):
    """``main([...])`` from Python runs in the caller's process (no fork)."""
    from slipmj.cli import main

    pid = os.getpid()
    assert main(["simulate", "--duration", "0.05", "--json"]) == 0
    assert os.getpid() == pid and json.loads(capsys.readouterr().out)["kp"] == 20.0


@pytest.mark.parametrize("words", [["--help"], ["quickstart", "--help"]])
def test_help_is_success_under_the_supervisor(words):
    """argparse ends ``--help`` with SystemExit(0) before any command runs: the
    supervised child reports that status, so the parent exits 0 with the help alone."""
    done = subprocess.run(
        [sys.executable, "-m", "slipmj", *words],
        env=slipmj_env(), capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: slipmj") and done.stderr == "", done.stderr


def test_a_usage_error_is_exit_2_with_argparse_line_alone():
    done = subprocess.run(
        [sys.executable, "-m", "slipmj", "simulate", "--no-such-flag"],
        env=slipmj_env(), capture_output=True, text=True, timeout=120,
    )  # fmt: skip
    assert done.returncode == 2, done.stderr
    assert "unrecognized arguments: --no-such-flag" in done.stderr
    assert "before it finished" not in done.stderr, done.stderr
