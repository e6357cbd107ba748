"""Class 8 of issue 22: the environment. MUJOCO_GL=bogus matters only to commands that
render; an unwritable matplotlib folder prints no raw matplotlib lines; --view without a
display is one slipmj line; a MuJoCo message with newlines is one line."""

from __future__ import annotations

import json

import pytest
from helpers import make_read_only, make_writable, run_slipmj

pytest.importorskip("mujoco")


def slipmj(*args, env: dict, as_plain_user: bool = False, timeout: float = 300):
    """``python -m slipmj ARGS`` in a child with ``env`` added (MuJoCo reads MUJOCO_GL
    once per process, so each case needs its own)."""
    return run_slipmj(*args, env=env, as_plain_user=as_plain_user, timeout=timeout)


def test_a_bogus_mujoco_gl_does_not_stop_a_mujoco_simulation():
    done = slipmj(
        "simulate",
        "--backend",
        "mujoco",
        "--duration",
        "0.05",
        "--json",
        env={"MUJOCO_GL": "bogus"},
    )
    assert done.returncode == 0 and done.stderr == "", done.stderr
    # the same run as with a valid value: MUJOCO_GL only picks the GL library
    ref = slipmj(
        "simulate",
        "--backend",
        "mujoco",
        "--duration",
        "0.05",
        "--json",
        env={"MUJOCO_GL": "disable"},
    )
    assert json.loads(done.stdout)["mnf"] == json.loads(ref.stdout)["mnf"]


def test_a_bogus_mujoco_gl_stops_a_render_in_one_line(tmp_path):
    done = slipmj(
        "render", "--out", tmp_path / "x.png", "--duration", "0.05", env={"MUJOCO_GL": "bogus"}
    )
    assert done.returncode == 2 and done.stdout == "" and done.stderr.count("\n") == 1
    assert done.stderr.startswith(
        "slipmj render: error: MUJOCO_GL='bogus' is not a GL library MuJoCo knows"
    ), done.stderr
    assert not (tmp_path / "x.png").exists()


def test_an_unwritable_matplotlib_folder_gives_no_raw_lines(tmp_path):
    locked = tmp_path / "locked"
    locked.mkdir()
    make_read_only(locked)
    try:
        done = slipmj(
            "simulate",
            "--duration",
            "0.05",
            "--plot",
            tmp_path / "p.png",
            env={"MPLCONFIGDIR": str(locked / "mpl")},
            as_plain_user=True,
        )
    finally:
        make_writable(locked)
    assert done.returncode == 0 and done.stderr == "", done.stderr
    assert (tmp_path / "p.png").read_bytes().startswith(b"\x89PNG")
    assert not (locked / "mpl").exists()


def test_view_without_a_display_is_one_slipmj_line():
    env = {"DISPLAY": "", "WAYLAND_DISPLAY": "", "MUJOCO_GL": "glfw"}
    done = slipmj("simulate", "--backend", "mujoco", "--view", "--duration", "0.05", env=env)
    assert done.returncode == 2 and done.stderr.count("\n") == 1, done.stderr
    assert done.stderr.startswith("slipmj simulate: error: --view needs a display")
    assert "ERROR: could not initialize GLFW" not in done.stderr


def test_a_mujoco_message_with_newlines_is_one_line(tmp_path, monkeypatch, capsys):
    # MuJoCo's XML errors span lines ("XML Error: ...\nElement 'bad', line 1\n"): the
    # real message, raised where the model is loaded, reaches the user as one line.
    import mujoco

    from slipmj import simulation
    from slipmj.cli import main
    from slipmj.errors import ModelError

    def load_bad(*args, **kwargs):
        try:
            mujoco.MjSpec.from_string("<mujoco><bad/></mujoco>")
        except ValueError as err:
            assert "\n" in str(err).strip()  # the premise: MuJoCo's text has a newline
            raise ModelError(f"bad.xml: cannot load the MuJoCo model ({err})") from None

    monkeypatch.setattr(simulation, "simulate", load_bad)
    status = main(["simulate", "--backend", "mujoco", "--duration", "0.05"])
    err = capsys.readouterr().err
    assert status == 2 and err.count("\n") == 1, err
    assert "Schema violation: unrecognized element Element 'bad', line 1" in err, err


def test_warnings_with_newlines_are_one_line(capsys):
    import warnings

    from slipmj.cli import main
    from slipmj.cli import simulate as cli_simulate

    real = cli_simulate.run

    def warns(args):
        warnings.warn("first\nsecond", stacklevel=1)
        return real(args)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(cli_simulate, "run", warns)
        status = main(["simulate", "--duration", "0.05", "--json"])
    err = capsys.readouterr().err
    assert status == 0 and err == "slipmj simulate: warning: first second\n", err
