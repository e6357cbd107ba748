"""A user's controller cannot break slipmj's own output. What it
prints goes to stderr (stdout stays valid ``--json``); ``sys.exit``, ``SystemExit`` and
exceptions in its file, ``__init__``, ``reset`` or ``step`` end in one line naming the
class, the method and the exception, exit status 2; ``--debug`` / ``SLIPMJ_DEBUG=1`` add
the traceback. In the 1-D model, in MuJoCo and in a sweep."""

from __future__ import annotations

import json
import math
import textwrap
from pathlib import Path

import pytest

from slipmj.cli import main
from slipmj.core.plant import Plant

BAD = textwrap.dedent('''
    import sys

    import numpy as np

    {top}


    class Bad:
        """PI with K_I = 0 (force K_P v), misbehaving in ``where`` as ``what`` says."""

        def __init__(self, kp, ki, where="", what=""):
            self.kp = np.asarray(kp, dtype=float)
            self.where, self.what = where, what
            self._act("__init__")

        def _act(self, here):
            if here != self.where:
                return
            if self.what == "exit":
                sys.exit(0)
            if self.what == "systemexit":
                raise SystemExit(0)
            if self.what == "exit3":
                sys.exit(3)
            if self.what == "raise":
                raise ValueError("boom\\nsecond line")
            if self.what == "chdir":  # slipmj's relative paths must keep their folder
                import os
                os.makedirs("elsewhere", exist_ok=True)
                os.chdir("elsewhere")
            if self.what == "print":
                print("NOISE from", here)
                sys.stdout.write("more NOISE\\n")

        def reset(self, velocity):
            self._act("reset")
            return self.kp * velocity

        def step(self, velocity, dt):
            self._act("step")
            return self.kp * velocity
''')


@pytest.fixture
def bad(tmp_path):
    def make(top: str = "") -> str:
        path = tmp_path / "bad.py"
        path.write_text(BAD.format(top=top))
        return f"{path}:Bad"

    return make


def simulate(capsys, name, *extra, backend="1d"):
    status = main(
        [
            "simulate",
            "--backend",
            backend,
            "--duration",
            "0.02",
            "--kp",
            "10",
            "--ki",
            "0",
            "--controller",
            name,
            "--json",
            *extra,
        ]
    )
    out, err = capsys.readouterr()
    return status, out, err


def one_error_line(err: str, command: str = "simulate") -> str:
    lines = [ln for ln in err.splitlines() if ln.startswith(f"slipmj {command}: ")]
    assert len(lines) == 1 and "Traceback" not in err, err
    assert lines[0].startswith(f"slipmj {command}: error: "), err
    return lines[0]


@pytest.mark.parametrize("backend", ["1d", "mujoco"])
@pytest.mark.parametrize("where", ["__init__", "reset", "step"])
def test_what_a_controller_prints_goes_to_stderr(bad, capsys, backend, where):
    status, out, err = simulate(
        capsys, bad(), "--param", f"where={where}", "--param", "what=print", backend=backend
    )
    assert status == 0, err
    result = json.loads(out)  # stdout is the JSON document and nothing else
    assert "NOISE" not in out and f"NOISE from {where}" in err and "more NOISE" in err
    if backend == "1d":  # the result is still right: f = K_P v, so by hand (see below)
        assert result["mnf"] == pytest.approx(mnf_of_kp_law(10.0, 0.02), rel=1e-3)


def mnf_of_kp_law(kp: float, duration: float) -> float:
    """MNF (N) of f = K_P v on the nominal plant: m dv/dt = m g - mu K_P v while it slips
    (here mu K_P v0 = 7 N < m g, so it speeds up), v -> v_inf = m g / (mu K_P)
    exponentially with rate mu K_P / m; the force peaks at the end."""
    p = Plant()
    v_inf = p.mass * p.gravity / (p.mu * kp)
    v_end = v_inf + (p.v0 - v_inf) * math.exp(-p.mu * kp * duration / p.mass)
    return kp * v_end


def test_printing_at_import_goes_to_stderr(bad, capsys):
    status, out, err = simulate(capsys, bad(top='print("NOISE at import")'))
    assert status == 0 and "NOISE at import" in err
    json.loads(out)


@pytest.mark.parametrize("backend", ["1d", "mujoco"])
@pytest.mark.parametrize("where", ["__init__", "reset", "step"])
@pytest.mark.parametrize(
    ("what", "words"),
    [
        ("exit", "called sys.exit(0)"),
        ("systemexit", "called sys.exit(0)"),
        ("exit3", "called sys.exit(3)"),
        ("raise", "raised ValueError: boom second line"),
    ],
)
def test_exits_and_exceptions_are_one_line_naming_class_and_method(
    bad, capsys, backend, where, what, words
):
    name = bad()
    status, out, err = simulate(
        capsys, name, "--param", f"where={where}", "--param", f"what={what}", backend=backend
    )
    line = one_error_line(err)
    assert status == 2 and out == "", (out, err)
    assert f"controller: {name}: {where} {words}" in line, line


@pytest.mark.parametrize(
    ("top", "words"),
    [
        ("sys.exit(0)", "cannot be loaded (it calls sys.exit(0))"),
        ("raise SystemExit(0)", "cannot be loaded (it calls sys.exit(0))"),
        ("raise RuntimeError('at import')", "cannot be loaded (RuntimeError: at import)"),
        ("import no_such_module_slipmj", "cannot be loaded (ModuleNotFoundError: No module named"),
    ],
)
def test_a_file_that_exits_or_raises_at_import_is_one_line(bad, capsys, top, words):
    name = bad(top=top)
    status, out, err = simulate(capsys, name)
    line = one_error_line(err)
    assert status == 2 and out == "" and words in line, line


def test_in_a_sweep_the_error_names_the_class_and_method(bad, tmp_path, capsys):
    name = bad()
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        f"name: bad\ncontroller: {name}\nparams: {{where: step, what: raise}}\n"
        "duration: 0.02\nsweep: {kp: [10, 20], ki: [0]}\n"
    )
    status = main(["run", str(exp), "--out", str(tmp_path / "run"), "--quiet"])
    out, err = capsys.readouterr()
    line = one_error_line(err, "run")
    assert status == 2 and f"controller: {name}: step raised ValueError: boom" in line


@pytest.mark.parametrize("how", ["flag", "flag after the command", "environment"])
def test_debug_shows_the_traceback_then_the_line(bad, capsys, monkeypatch, how):
    name = bad()
    argv = [
        "simulate",
        "--duration",
        "0.02",
        "--controller",
        name,
        "--param",
        "where=step",
        "--param",
        "what=raise",
    ]
    if how == "flag":
        argv = ["--debug", *argv]
    elif how == "flag after the command":
        argv = [*argv, "--debug"]
    else:
        monkeypatch.setenv("SLIPMJ_DEBUG", "1")
    status = main(argv)
    err = capsys.readouterr().err
    assert status == 2 and "Traceback (most recent call last)" in err
    assert 'raise ValueError("boom' in err  # the user's own line, in the traceback
    assert err.rstrip().splitlines()[-1].startswith("slipmj simulate: error: controller: ")


def test_without_debug_there_is_no_traceback(bad, capsys, monkeypatch):
    monkeypatch.setenv("SLIPMJ_DEBUG", "0")
    status, out, err = simulate(capsys, bad(), "--param", "where=reset", "--param", "what=raise")
    assert status == 2 and "Traceback" not in err and err.count("\n") == 1


def test_an_unforeseen_error_is_one_line(monkeypatch, capsys):
    # The last guard of the command line: a bug below slipmj's own checks is one line
    # naming the exception, not a traceback.
    from slipmj.cli import simulate as cli_simulate

    def broken(args):
        raise KeyError("deep inside")

    monkeypatch.setattr(cli_simulate, "run", broken)  # build_parser() picks it up
    status = main(["simulate"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1 and "Traceback" not in err
    assert "unexpected error: KeyError: 'deep inside'" in err, err


@pytest.mark.parametrize("where", ["__init__", "reset", "step"])
def test_a_controller_that_changes_the_working_folder_moves_no_output(
    bad, tmp_path, capsys, monkeypatch, where
):
    """A controller that calls os.chdir: the run folder given as a relative --out is
    written where the user meant, nothing appears in the folder it changed to, and the
    working folder is slipmj's again after each call."""
    monkeypatch.chdir(tmp_path)
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        f"name: c\ncontroller: ['{bad()}']\nparams: {{where: {where}, what: chdir}}\n"
        "duration: 0.02\nsweep: {kp: [10, 20], ki: [0]}\n"
    )
    assert main(["run", "exp.yaml", "--out", "run", "--quiet", "--no-figures"]) == 0, (
        capsys.readouterr().err
    )
    assert (tmp_path / "run" / "manifest.json").is_file()
    assert (tmp_path / "elsewhere").is_dir() and not any((tmp_path / "elsewhere").iterdir())
    assert Path.cwd() == tmp_path
    status, _, err = simulate(capsys, bad(), "--param", f"where={where}", "--param", "what=chdir",
                              "--plot", "v.png")  # fmt: skip
    assert status == 0 and (tmp_path / "v.png").is_file(), err
    assert not (tmp_path / "elsewhere" / "v.png").exists()
