"""``slipmj simulate`` and ``slipmj bench`` from the command line."""

import json
import subprocess
import sys

import pytest

from slipmj import closed_form, integrator
from slipmj.cli import main
from slipmj.plant import Plant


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


def test_options_reach_the_integrator(capsys):
    out = run_json(capsys, "--controller", "mpi", "--kp", "30", "--ki", "80", "--tau", "0.05",
                   "--mass", "1.2", "--mu", "0.56", "--mu-static", "0.8", "--v0", "2",
                   "--noise-psd", "1e-5", "--noise-dt", "0.05", "--seed", "4",
                   "--disturbance", "0.5", "--duration", "4")
    plant = Plant(mass=1.2, mu=0.56, mu_static=0.8, v0=2, tau=0.05, noise_psd=1e-5,
                  noise_dt=0.05, seed=4, disturbance=0.5)
    ref = integrator.simulate("mpi", 30, 80, plant, 4.0)
    assert out["mnf"] == pytest.approx(ref.mnf[0], rel=1e-12)
    assert out["tsd"] == pytest.approx(ref.tsd[0], rel=1e-12)
    assert out["method"].startswith("rk4")


def test_plot_is_written(tmp_path, capsys):
    png = tmp_path / "fig3.png"
    assert main(["simulate", "--controller", "pi", "--kp", "10", "--ki", "30",
                 "--plot", str(png)]) == 0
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
        (["--controller", "pid"], "argument --controller: invalid choice"),
        (["--tau", "0.1", "--method", "closed-form"], "argument --method: the closed form needs tau = 0"),
        (["--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_arguments_give_one_line_and_exit_2(capsys, argv, fragment):
    assert main(["simulate", *argv]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and fragment in err and err.startswith("slipmj simulate: error:")


def test_console_script_runs():
    out = subprocess.run([sys.executable, "-m", "slipmj", "simulate", "--json"],
                         capture_output=True, text=True, check=True).stdout
    assert json.loads(out)["mnf"] == pytest.approx(20.0)
