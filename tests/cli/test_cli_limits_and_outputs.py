"""Bad output places, absurd sizes and odd durations, as a careless user types them: each
ends in one line and exit status 2 before any work, or in a correct result."""

from __future__ import annotations

import json

import pytest
from helpers import EXPERIMENTS, error_line

from slipmj import simulation
from slipmj.cli import main
from slipmj.core.plant import Plant
from slipmj.onedim import closed_form, integrator, piecewise_exact

PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture
def no_simulation(monkeypatch):
    """Fails the test if anything is simulated: the error must come before the work."""

    def refuse(*args, **kwargs):
        raise AssertionError("simulated before the error")

    monkeypatch.setattr(simulation, "simulate", refuse)
    from slipmj.gripper import simulate as gripper

    monkeypatch.setattr(gripper, "simulate_variants", refuse)


# -- output places -----------------------------------------------------------------------


def test_plot_without_a_suffix_is_a_png_at_that_name(tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    assert main(["simulate", "--plot", "myplot"]) == 0
    assert "plot written to myplot" in capsys.readouterr().out
    assert (tmp_path / "myplot").read_bytes()[:8] == PNG
    assert [p.name for p in tmp_path.iterdir()] == ["myplot"], "nothing stranded beside it"


def test_plot_suffix_picks_the_format(tmp_path, capsys):
    assert main(["simulate", "--plot", str(tmp_path / "v.pdf")]) == 0
    assert (tmp_path / "v.pdf").read_bytes()[:5] == b"%PDF-"


@pytest.mark.parametrize("kind", ["folder", "file as folder", "unknown suffix"])
def test_plot_that_cannot_be_written_fails_before_the_run(tmp_path, capsys, no_simulation, kind):
    if kind == "folder":
        target, words = tmp_path, f"{tmp_path}: is a folder, expected a file name"
    elif kind == "file as folder":
        (tmp_path / "f").write_text("")
        target = tmp_path / "f" / "p.png"
        words = f"{tmp_path / 'f'}: is a file, expected a folder (to hold p.png)"
    else:
        target, words = tmp_path / "p.docx", "cannot draw a .docx file (expected "
    assert main(["simulate", "--plot", str(target)]) == 2
    assert words in error_line(capsys, "simulate")


@pytest.mark.parametrize(
    "argv",
    [
        ["run", str(EXPERIMENTS / "fig08_mpi_pareto.yaml"), "--quiet", "--out"],
        ["crossval", "--kp", "20", "--ki", "30", "--out"],
        ["render", "--out"],
        ["report", str(EXPERIMENTS), "--out"],
    ],
    ids=["run", "crossval", "render", "report"],
)
def test_out_of_the_wrong_kind(tmp_path, capsys, no_simulation, argv):
    command = argv[0]
    if command == "report":  # a file is expected: give a folder
        target, words = tmp_path, f"{tmp_path}: is a folder, expected a file name"
    else:
        target = tmp_path / "taken"
        target.write_text("mine")
        words = f"{target}: is a file, expected a folder"
    assert main([*argv, str(target)]) == 2
    assert words in error_line(capsys, command)


def test_video_onto_a_folder(tmp_path, capsys, no_simulation):
    (tmp_path / "clip.gif").mkdir()
    assert (
        main(["render", "--out", str(tmp_path / "s"), "--video", str(tmp_path / "clip.gif")]) == 2
    )
    assert f"{tmp_path / 'clip.gif'}: is a folder" in error_line(capsys, "render")


# -- input files -------------------------------------------------------------------------


def test_experiment_file_that_is_not_utf8(tmp_path, capsys):
    path = tmp_path / "fig.yaml"
    path.write_bytes("name: t\ndescription: r\u00e9sum\u00e9\n".encode("latin-1"))
    assert main(["run", str(path), "--out", str(tmp_path / "o")]) == 2
    err = error_line(capsys, "run")
    assert f"{path}: not UTF-8 text (byte 22): expected a YAML experiment file" in err, err
    assert not (tmp_path / "o").exists()


def test_bench_without_simulations(capsys):
    assert main(["bench", "--nsim", "0"]) == 2
    assert "argument --nsim: expected an integer >= 1, got '0'" in error_line(capsys, "bench")


def test_bench_of_too_many_simulations(capsys, monkeypatch):
    from slipmj.analysis import bench

    monkeypatch.setattr(bench, "run", lambda **kw: pytest.fail("benchmarked past the limit"))
    assert main(["bench", "--only", "mujoco", "--nsim", "100000000"]) == 2
    err = error_line(capsys, "bench")
    assert "a benchmark of 100,000,000 simulation(s) x 500 steps" in err and "memory" in err
    assert "timestep 0.001 s over 0.5 s" in err


# -- size and time limits ------------------------------------------------------------------


def test_a_31623_x_31623_grid_is_refused_with_its_estimate(tmp_path, capsys, no_simulation):
    out = tmp_path / "big"
    assert (
        main(
            [
                "run",
                str(EXPERIMENTS / "fig05_pi_pareto.yaml"),
                "--out",
                str(out),
                "--set",
                "sweep.kp.num=31623",
                "--set",
                "sweep.ki.num=31623",
            ]
        )
        == 2
    )
    err = error_line(capsys, "run")
    assert "31623 x 31623 gain pairs = 1,000,014,129 simulations" in err, err
    assert "GiB of memory, more than the limit of" in err and err.endswith(
        "; --force runs it anyway\n"
    ), err
    assert not out.exists()


@pytest.mark.parametrize(
    "argv, words",
    [
        (
            ["--duration", "1e7", "--tau", "0.05", "--method", "integrator"],
            "x 1e+10 steps (1-D RK4, dt 0.001 s over 1e+07 s) would take about",
        ),
        (
            ["--noise-dt", "1e-9", "--noise-psd", "1e-5", "--method", "integrator"],
            "dt 1e-09 s over 10 s) would need about",
        ),
        (
            ["--noise-dt", "1e-9", "--noise-psd", "1e-5"],
            "(1-D piecewise-exact, up to 10,000,000,009 intervals each) would",
        ),
        (["--dt", "1e-12", "--method", "integrator"], "x 1e+13 steps (1-D RK4, dt 1e-12 s"),
        (["--dt", "1e-12", "--backend", "mujoco"], "x 1e+13 steps (MuJoCo, timestep 1e-12 s"),
    ],
    ids=[
        "duration 1e7 with lag, RK4",
        "noise-dt 1e-9, RK4",
        "noise-dt 1e-9, exact",
        "dt 1e-12",
        "mujoco dt 1e-12",
    ],
)
def test_runs_that_cannot_finish_or_fit_are_refused(capsys, argv, words):
    assert main(["simulate", *argv]) == 2
    err = error_line(capsys, "simulate")
    assert words in err and "more than the limit of" in err, err
    assert err.endswith("; --force runs it anyway\n")


def test_a_long_run_with_lag_is_exact_and_quick(capsys):
    """The exact solver takes no steps: 1e7 s with lag is the answer of a 10 s run."""
    assert main(["simulate", "--duration", "1e7", "--tau", "0.05", "--json"]) == 0
    long = json.loads(capsys.readouterr().out)
    assert main(["simulate", "--duration", "10", "--tau", "0.05", "--json"]) == 0
    short = json.loads(capsys.readouterr().out)
    assert long["method"] == "piecewise-exact" and long["stopped"]
    for key in ("mnf", "tsd", "stop_time"):
        assert long[key] == pytest.approx(short[key], rel=1e-12), key


def test_force_lifts_the_limit(monkeypatch, capsys):
    """--force passes the work on (here a stand-in for it, to keep the test short)."""
    from slipmj.cli import simulate as cli_simulate

    seen = {}
    real = cli_simulate.simulation.simulate

    def spy(*args, **kwargs):
        seen.update(kwargs)
        return real(*args[:4], duration=1.0, force=False)

    monkeypatch.setattr(cli_simulate.simulation, "simulate", spy)
    assert main(["simulate", "--duration", "1e7", "--tau", "0.05", "--force", "--json"]) == 0
    assert seen["force"] is True


def test_a_tiny_noise_sample_time_without_noise_is_the_exact_answer(capsys):
    """noise_dt means nothing while noise_psd = 0: no samples are made, the answer is exact."""
    assert (
        main(["simulate", "--noise-dt", "1e-9", "--json", "--tau", "0.05", "--duration", "2"]) == 0
    )
    got = json.loads(capsys.readouterr().out)
    ref = piecewise_exact.solve("mpi", 20, 30, Plant(tau=0.05), 2.0)
    assert got["mnf"] == pytest.approx(ref.mnf[0], rel=1e-12)
    assert got["tsd"] == pytest.approx(ref.tsd[0], rel=1e-12)


# -- durations shorter than a step -------------------------------------------------------------


def test_1d_run_shorter_than_its_step_is_one_short_step(capsys):
    """The integrator's 1 ms step is cut to the 0.1 ms run; a fine-step run agrees."""
    import json

    assert main(["simulate", "--tau", "0.05", "--duration", "1e-4", "--json"]) == 0
    got = json.loads(capsys.readouterr().out)
    fine = integrator.simulate("mpi", 20, 30, Plant(tau=0.05), 1e-4, dt=1e-6)
    assert got["tsd"] == pytest.approx(fine.tsd[0], rel=1e-9)
    assert got["mnf"] == pytest.approx(fine.mnf[0], rel=1e-9)
    assert got["tsd"] == pytest.approx(1e-4 * 1.0, rel=1e-3), "about v0 times the duration"


def test_1d_closed_form_is_exact_for_any_duration(capsys):
    import json

    assert (
        main(["simulate", "--controller", "pi", "--kp", "10", "--duration", "1e-6", "--json"]) == 0
    )
    got = json.loads(capsys.readouterr().out)
    ref = closed_form.solve("pi", 10, 30, Plant(), 1e-6)
    assert got["tsd"] == pytest.approx(ref.tsd[0], rel=1e-12) and got["tsd"] > 0


@pytest.mark.parametrize("argv", [["--duration", "5e-5"], ["--dt", "0.01", "--duration", "0.004"]])
def test_mujoco_run_shorter_than_its_timestep_is_refused(capsys, argv):
    assert main(["simulate", "--backend", "mujoco", *argv]) == 2
    err = error_line(capsys, "simulate")
    assert "duration: expected at least one MuJoCo timestep" in err, err
