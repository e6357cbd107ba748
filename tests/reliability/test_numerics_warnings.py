"""No quiet wrong answers from the numerics. A 1-D step too coarse
for the loop warns (calibrated against the closed form), MuJoCo's too-large step names
--dt, and --method is refused with MuJoCo as --finger-mass is with the 1-D model."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from slipmj.cli import main
from slipmj.core.grids import gain_grid
from slipmj.core.plant import Plant
from slipmj.onedim import closed_form, integrator

EXAMPLES = Path(__file__).resolve().parents[2] / "examples"


def simulate(capsys, *argv):
    status = main(["simulate", "--json", *map(str, argv)])
    return status, *capsys.readouterr()


def test_a_coarse_integrator_step_warns_and_is_indeed_wrong(capsys):
    # The reported case: PI 10/30 at dt 0.5 s. The closed form is the reference.
    status, out, err = simulate(
        capsys, "--controller", "pi", "--kp", 10, "--ki", 30, "--method", "integrator", "--dt", 0.5
    )
    assert status == 0
    exact = float(closed_form.solve("pi", 10.0, 30.0, Plant()).mnf[0])
    import json

    got = json.loads(out)["mnf"]
    assert abs(got / exact - 1) > 0.05  # the answer is wrong ...
    assert err.count("\n") == 1 and "slipmj simulate: warning: " in err  # ... and it says so
    assert "dt = 0.5 s" in err and "--dt" in err and "tens of percent" in err, err


def test_the_default_step_is_quiet_and_right(capsys):
    status, out, err = simulate(
        capsys, "--controller", "pi", "--kp", 10, "--ki", 30, "--method", "integrator"
    )
    import json

    exact = float(closed_form.solve("pi", 10.0, 30.0, Plant()).mnf[0])
    assert status == 0 and err == "" and json.loads(out)["mnf"] == pytest.approx(exact, rel=5e-3)


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_below_the_warning_the_error_is_below_half_a_percent(kind):
    # The calibration, checked: at r = RK4_WARN (the largest step that does not warn)
    # every pair of a grid over the paper's gains is within 0.5 % of the closed form.
    kp, ki = gain_grid(np.linspace(10, 100, 4), np.linspace(10, 500, 4))
    p = Plant(v0=3.0)
    rate = integrator.loop_ratio(kp, ki, p, 1.0)
    for k in range(len(kp)):
        dt = integrator.RK4_WARN / rate[k]
        with warnings.catch_warnings():
            warnings.simplefilter("error")  # at the limit: no warning
            got = integrator.simulate(kind, kp[k], ki[k], p, 10.0, dt=dt * 0.999)
        exact = closed_form.solve(kind, kp[k], ki[k], p, 10.0)
        assert got.mnf[0] == pytest.approx(exact.mnf[0], rel=5e-3), (kp[k], ki[k], dt)
        assert got.tsd[0] == pytest.approx(exact.tsd[0], rel=5e-3), (kp[k], ki[k], dt)


def test_the_warning_s_error_estimate_bounds_the_error():
    # Past the limit, what the warning announces (6 r^2) is at least the error seen.
    kp, ki = np.array([10.0, 50.0, 100.0]), np.array([30.0, 100.0, 500.0])
    p = Plant()
    for dt in (0.005, 0.01):
        r = integrator.loop_ratio(kp, ki, p, dt)
        assert (r > integrator.RK4_WARN).any() and (r < 1).all()
        with pytest.warns(UserWarning, match="expect MNF and TSD errors up to about"):
            got = integrator.simulate("pi", kp, ki, p, 10.0, dt=dt)
        exact = closed_form.solve("pi", kp, ki, p, 10.0)
        err = np.abs(got.mnf / exact.mnf - 1)
        assert (err <= integrator.RK4_ERROR_PER_RATIO2 * r**2 + 1e-4).all(), (err, r)


def test_a_user_s_sampled_controller_warns_at_a_coarse_step(capsys):
    status, out, err = simulate(
        capsys,
        "--controller",
        f"{EXAMPLES}/user_pi.py:UserPI",
        "--kp",
        20,
        "--ki",
        30,
        "--dt",
        0.05,
        "--duration",
        2,
    )
    assert status == 0 and "slipmj simulate: warning: " in err and "dt = 0.05 s" in err, err
    # the warning's estimate (0.4 r) against the closed form
    import json

    r = float(integrator.loop_ratio(20.0, 30.0, Plant(), 0.05)[0])
    exact = float(closed_form.solve("pi", 20.0, 30.0, Plant(), 2.0).tsd[0])
    assert abs(json.loads(out)["tsd"] / exact - 1) <= integrator.SAMPLED_ERROR_PER_RATIO * r


@pytest.mark.parametrize("dt", [0.1, 0.5])
def test_a_mujoco_step_too_large_names_dt(capsys, dt):
    pytest.importorskip("mujoco")
    status, out, err = simulate(capsys, "--backend", "mujoco", "--dt", dt)
    assert status == 2 and out == "" and err.count("\n") == 1, err
    assert f"at timestep {dt:g} s" in err and "--dt" in err, err


@pytest.mark.parametrize("method", ["integrator", "auto", "closed-form"])
def test_method_with_mujoco_is_refused_like_finger_mass_with_1d(capsys, method):
    status, out, err = simulate(capsys, "--backend", "mujoco", "--method", method)
    assert status == 2 and err.strip() == (
        "slipmj simulate: error: argument --method: needs "
        "--backend 1d (MuJoCo has one solver; its step "
        "is --dt)"
    ), err
    status, out, err = simulate(capsys, "--finger-mass", "0.1")
    assert status == 2 and "argument --finger-mass: needs --backend mujoco" in err


def test_method_with_mujoco_in_an_experiment_file_is_refused(tmp_path, capsys):
    f = tmp_path / "e.yaml"
    f.write_text(
        "name: e\nbackend: mujoco\nmethod: integrator\ncontroller: pi\n"
        "sweep: {kp: [10], ki: [30]}\n"
    )
    status = main(["run", str(f), "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err
    assert status == 2 and f"{f}: method: expected only with backend 1d" in err, err
