"""``slipmj simulate`` and ``slipmj bench`` from the command line."""

import json
import subprocess
import sys
from pathlib import Path

import pytest

from slipmj.cli import main
from slipmj.core.plant import Plant
from slipmj.onedim import closed_form, integrator, piecewise_exact


def run_json(capsys, *argv):
    assert main(["simulate", *argv, "--json"]) == 0
    return json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("kind, kp, ki", [("pi", 10, 30), ("mpi", 20, 30), ("pi", 20, 30)])
def test_json_holds_the_closed_form_answer(capsys, kind, kp, ki):
    out = run_json(capsys, "--controller", kind, "--kp", str(kp), "--ki", str(ki))
    ref = closed_form.solve(kind, kp, ki)
    assert out["mnf"] == pytest.approx(ref.mnf[0], rel=1e-12)
    assert out["tsd"] == pytest.approx(ref.tsd[0], rel=1e-12)
    if ref.stopped[0]:
        assert out["stop_time"] == pytest.approx(ref.stop_time[0], rel=1e-12)
    else:
        assert out["stop_time"] is None


OPTIONS = (
    "--controller",
    "mpi",
    "--kp",
    "30",
    "--ki",
    "80",
    "--tau",
    "0.05",
    "--mass",
    "1.2",
    "--mu",
    "0.56",
    "--mu-static",
    "0.8",
    "--v0",
    "2",
    "--noise-psd",
    "1e-5",
    "--noise-dt",
    "0.05",
    "--seed",
    "4",
    "--disturbance",
    "0.5",
    "--duration",
    "4",
    "--lag-start",
    "command",
)
OPTIONS_PLANT = Plant(
    mass=1.2,
    mu=0.56,
    mu_static=0.8,
    v0=2,
    tau=0.05,
    noise_psd=1e-5,
    noise_dt=0.05,
    seed=4,
    disturbance=0.5,
    lag_start="command",
)


def test_options_reach_the_exact_solver(capsys):
    """Lag and noise: auto picks the piecewise-exact solver, with every option passed on."""
    out = run_json(capsys, *OPTIONS)
    ref = piecewise_exact.solve("mpi", 30, 80, OPTIONS_PLANT, 4.0)
    assert out["mnf"] == pytest.approx(ref.mnf[0], rel=1e-12)
    assert out["tsd"] == pytest.approx(ref.tsd[0], rel=1e-12)
    assert out["method"] == "piecewise-exact" and out["plant"]["lag_start"] == "command"


def test_options_reach_the_integrator(capsys):
    out = run_json(capsys, *OPTIONS, "--method", "integrator")
    ref = integrator.simulate("mpi", 30, 80, OPTIONS_PLANT, 4.0)
    assert out["mnf"] == pytest.approx(ref.mnf[0], rel=1e-12)
    assert out["tsd"] == pytest.approx(ref.tsd[0], rel=1e-12)
    assert out["method"].startswith("rk4")


def test_plot_is_written(tmp_path, capsys):
    png = tmp_path / "fig3.png"
    assert (
        main(["simulate", "--controller", "pi", "--kp", "10", "--ki", "30", "--plot", str(png)])
        == 0
    )
    assert png.stat().st_size > 10_000
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert "MNF" in capsys.readouterr().out


@pytest.mark.parametrize(
    "argv, fragment",
    [
        (["--kp", "-3"], "argument --kp: expected a number >= 0"),
        (["--ki", "x"], "argument --ki: expected a number"),
        (["--mass", "-1"], "argument --mass: expected a value > 0 kg"),
        (["--mu", "0"], "argument --mu: expected a value > 0"),
        (["--mu-static", "0.5"], "argument --mu-static: expected a value >= mu"),
        (
            ["--controller", "pid"],
            "argument --controller: expected pi, mpi, path/to/file.py:ClassName",
        ),
        (
            ["--tau", "0.1", "--method", "closed-form"],
            "argument --method: the closed form needs tau = 0",
        ),
        (["--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(capsys, argv, fragment):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err and err.startswith("slipmj simulate: error:")


def test_console_script_runs():
    out = subprocess.run(
        [sys.executable, "-m", "slipmj", "simulate", "--json"],
        capture_output=True,
        text=True,
        check=True,
    ).stdout
    assert json.loads(out)["mnf"] == pytest.approx(20.0)


def test_mujoco_backend_prints_the_same_keys(capsys):
    """--backend mujoco answers with the 1-D keys; at the nominal plant, within 1 %."""
    mj = run_json(
        capsys,
        "--backend",
        "mujoco",
        "--controller",
        "mpi",
        "--kp",
        "20",
        "--ki",
        "30",
        "--duration",
        "1",
    )
    one_d = run_json(capsys, "--controller", "mpi", "--kp", "20", "--ki", "30", "--duration", "1")
    for key in ("mnf", "tsd", "stop_time"):
        assert key in mj
    assert mj["mnf"] == pytest.approx(one_d["mnf"], rel=0.01)
    assert mj["tsd"] == pytest.approx(one_d["tsd"], rel=0.01)
    assert mj["stop_time"] == pytest.approx(one_d["stop_time"], abs=2e-3)
    assert mj["method"] == "mujoco-batch" and mj["mnf_contact"] == pytest.approx(20.0, rel=1e-3)


def test_mujoco_plot_overlays_the_1d_answer(tmp_path, capsys):
    png = tmp_path / "mj.png"
    assert (
        main(
            [
                "simulate",
                "--backend",
                "mujoco",
                "--controller",
                "pi",
                "--kp",
                "10",
                "--ki",
                "30",
                "--duration",
                "1.5",
                "--plot",
                str(png),
            ]
        )
        == 0
    )
    out = capsys.readouterr().out
    assert "1-D reference: MNF 17.19" in out and png.stat().st_size > 10_000


def test_view_needs_mujoco(capsys):
    assert main(["simulate", "--view"]) == 2
    assert "argument --view: needs --backend mujoco" in capsys.readouterr().err


FIG11 = Path(__file__).resolve().parents[2] / "experiments" / "fig11_mpi_actuator_lag.yaml"


def test_lag_start_option_and_experiment_key(capsys, tmp_path):
    from slipmj.experiments import schema as experiment_config
    from slipmj.experiments.plan import RunPlan

    assert main(["simulate", "--kp", "30", "--ki", "300", "--tau", "0.1", "--json"]) == 0
    zero = capsys.readouterr().out
    assert (
        main(
            [
                "simulate",
                "--kp",
                "30",
                "--ki",
                "300",
                "--tau",
                "0.1",
                "--lag-start",
                "command",
                "--json",
            ]
        )
        == 0
    )
    command = capsys.readouterr().out
    assert '"mnf": 58.03' in zero and '"mnf": 30.0' in command
    assert main(["simulate", "--lag-start", "full"]) == 2
    assert "argument --lag-start: invalid choice" in capsys.readouterr().err
    exp = experiment_config.load(FIG11)
    assert [c.plant.lag_start for c in RunPlan.of(exp).cases] == ["zero"] * 3
    exp = experiment_config.load(FIG11, ["plant.lag_start=command"])
    assert exp.plant.lag_start == "command"
    with pytest.raises(experiment_config.ConfigError, match="plant.lag_start: expected one of"):
        experiment_config.load(FIG11, ["plant.lag_start=1"])


def test_gripper_settings_from_the_command_line(capsys):
    """--finger-mass and --contact reach the MuJoCo model: with the coupled solver a 1 g
    finger shortens MPI 20/30's slip (measured -1.8 % at the 1 ms step), the default
    noslip solver gives the exact model's to 0.1 %; on the 1-D model they are refused."""
    exact = closed_form.solve("mpi", 20.0, 30.0, Plant(), 1.0).tsd[0]
    base = [
        "--backend",
        "mujoco",
        "--controller",
        "mpi",
        "--kp",
        "20",
        "--ki",
        "30",
        "--duration",
        "1",
    ]
    noslip = run_json(capsys, *base)
    coupled = run_json(capsys, *base, "--finger-mass", "0.001", "--contact", "coupled")
    assert noslip["gripper"] == {
        "finger_mass": 0.05,
        "contact": "noslip",
        "timestep": 1e-3,
        "scene": "bar",
    }
    assert coupled["gripper"]["finger_mass"] == 0.001 and coupled["gripper"]["contact"] == "coupled"
    assert noslip["tsd"] == pytest.approx(exact, rel=1e-3)
    assert coupled["tsd"] / exact - 1 < -0.005
    assert main(["simulate", "--finger-mass", "0.001"]) == 2
    assert "argument --finger-mass: needs --backend mujoco" in capsys.readouterr().err
    assert main(["simulate", "--scene", "jaws"]) == 2
    assert "argument --scene: needs --backend mujoco" in capsys.readouterr().err


def test_every_gripper_setting_is_an_option_made_from_its_definition(capsys):
    """The gripper options come from the settings' one definition
    (slipmj.gripper.settings.SETTINGS): every setting but the scene (--scene) and the
    step (--dt) is an option, its value reaches GripperSettings, and a bad one names it."""
    from slipmj.cli import build_parser
    from slipmj.cli.options import gripper_from_args
    from slipmj.gripper.settings import SETTINGS, GripperSettings

    parser = build_parser()
    commands = parser._subparsers._group_actions[0].choices
    for command in ("simulate", "render", "crossval"):  # the commands that run MuJoCo
        flags = {f for action in commands[command]._actions for f in action.option_strings}
        step = {"simulate": "--dt"}.get(command, "--timestep")  # simulate's step is --dt
        for name in set(SETTINGS) - {"timestep"}:
            assert "--" + name.replace("_", "-") in flags, (command, name)
        assert step in flags, command
    given = {
        "finger_mass": 0.02,
        "contact": "soft",
        "slip_sensor": "tactile",
        "control_period": 0.002,
        "com_offset": 0.01,
        "finger_stiffness": 2e4,
        "pad_stiffness": 3e4,
        "pad_damping": 5.0,
    }
    argv = ["simulate", "--backend", "mujoco"]
    for name, value in given.items():
        argv += ["--" + name.replace("_", "-"), str(value)]
    args = parser.parse_args(argv)
    args.prog = "slipmj simulate"
    assert gripper_from_args(args) == GripperSettings(**given)
    for argv, fragment in (
        (["--finger-mass", "0"], "argument --finger-mass: expected a value > 0 kg, got 0.0"),
        (["--pad-stiffness", "1e4"], "argument --pad-stiffness: expected only with contact soft"),
    ):
        assert main(["simulate", "--backend", "mujoco", *argv]) == 2
        err = capsys.readouterr().err
        assert err.count("\n") == 1 and fragment in err, err


def test_a_mujoco_plot_names_its_scene_contact_mode_and_step(tmp_path, capsys):
    """simulate --plot with MuJoCo says which MuJoCo ran, in its title and caption."""
    from PIL import Image

    from slipmj.cli import main

    plot = tmp_path / "jaws.png"
    argv = ["simulate", "--backend", "mujoco", "--scene", "jaws", "--duration", "0.3"]
    assert main([*argv, "--dt", "0.0005", "--plot", str(plot)]) == 0
    with Image.open(plot) as image:
        title, caption = image.text["Title"], image.text["Description"]
    said = "MuJoCo scene jaws, contact mode noslip, timestep 0.0005 s"
    assert said in title and said in caption, (title, caption)
