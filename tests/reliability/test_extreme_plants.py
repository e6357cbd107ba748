"""Plants at the edge of what the solvers can answer: refused in one line, never a hang,
a silently wrong answer or an "unexpected error"."""

from __future__ import annotations

import time

import numpy as np
import pytest

from slipmj import simulation
from slipmj.cli import main
from slipmj.cli.simulate import format_summary
from slipmj.core.plant import MIN_TAU, Plant
from slipmj.errors import PlantError


@pytest.mark.parametrize("tau", ["1e-12", "1e-20", "1e-300"])
def test_a_lag_too_short_to_resolve_is_one_line(capsys, tau):
    """T_act = 1e-12 s made the piecewise-exact walk run without end, 1e-20 s gave TSD
    0.80 m (the lag-free plant: 0.12 m), 1e-300 s a NaN that ended in a TypeError."""
    t0 = time.monotonic()
    assert main(["simulate", "--tau", tau]) == 2
    assert time.monotonic() - t0 < 10
    err = capsys.readouterr().err.strip()
    assert err.startswith("slipmj simulate: error: argument --tau: expected 0 (an ideal")
    assert "\n" not in err and f"at least {MIN_TAU:g} s" in err


def test_the_shortest_lag_allowed_answers_as_the_ideal_actuator():
    """At T_act = MIN_TAU the piecewise-exact answer is the lag-free closed form's within
    1e-4 relative (the lag delays the force by about T_act)."""
    lagged = simulation.simulate("1d", "mpi", [20.0, 55.0], [30.0, 80.0], Plant(tau=MIN_TAU))
    ideal = simulation.simulate("1d", "mpi", [20.0, 55.0], [30.0, 80.0], Plant())
    assert lagged.method != ideal.method  # two independent solvers
    assert lagged.mnf == pytest.approx(ideal.mnf, rel=1e-4)
    assert lagged.tsd == pytest.approx(ideal.tsd, rel=1e-4)
    with pytest.raises(PlantError, match="tau"):
        Plant(tau=MIN_TAU / 2)


def test_a_summary_without_a_number_is_printed_not_a_crash():
    summary = {"controller_label": "MPI", "backend": "1d", "method": "piecewise-exact",
               "kp": 20.0, "ki": 30.0, "duration": 10.0, "mnf": 0.0, "tsd": None,
               "stop_time": None, "finite_slip": True}  # fmt: skip
    assert "total slip distance TSD   not a number m" in format_summary(summary)


def test_a_chosen_pair_off_the_grid_is_one_line_before_the_work(capsys, tmp_path):
    """`robust study --chosen` with a pair the grid lacks: one line naming the option
    (it was an "unexpected error: ValueError" after the whole study had run)."""
    exp = tmp_path / "exp.yaml"
    exp.write_text(
        "name: r\ncontroller: [mpi]\nsweep: {kp: [10, 20], ki: [30]}\n"
        "uncertainty:\n  plant.mu: {min: 0.5, max: 0.9, num: 2}\n"
    )
    args = ["robust", "study", str(exp), "--chosen", "1", "1", "--out", str(tmp_path / "r.png")]
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err == "slipmj robust study: error: --chosen: (1, 1) is not a gain pair of the grid"


def test_an_estimate_makes_nothing_the_size_of_the_work(capsys):
    """`bench --nsim 1e11`: refused by its estimate naming --nsim (the estimate itself
    once made an index array of 1e11 and ran out of memory)."""
    assert main(["bench", "--only", "mujoco", "--nsim", "100000000000"]) == 2
    err = capsys.readouterr().err.strip()
    assert "a benchmark of 100,000,000,000 simulation(s)" in err and "(--nsim)" in err
    assert "out of memory" not in err


#: Each bounded plant field past its bound, and the bound the refusal names.
_PAST_BOUNDS = [
    ("mass", "--mass", 1e300, "10000 kg"),
    ("viscous", "--viscous", 1e300, "1e+06 N s/m"),
    ("noise_psd", "--noise-psd", 1e300, "1 (m/s)^2/Hz"),
    ("gravity", "--gravity", 1e300, "1000 m/s^2"),
    ("mu_static", "--mu-static", 1e300, "10"),
    ("v0", "--v0", 1e300, "100 m/s"),
    ("tau", "--tau", 1e300, "100 s"),
    ("disturbance", "--disturbance", -1e300, ">= -1e+06 N"),
]


@pytest.mark.parametrize("key, option, value, bound", _PAST_BOUNDS)
def test_a_plant_past_its_field_s_bound_is_one_line(capsys, key, option, value, bound):
    """--mass 1e300 gave TSD 0 m, --viscous 1e300 a TSD that is not a number, --noise-psd
    1e300 a negative TSD, all with exit 0: each field's bound (slipmj.core.plant, its
    reason beside it) refuses them in one line naming the option and the bound, from the
    command line as from the Plant itself."""
    assert main(["simulate", f"{option}={value!r}"]) == 2  # (a negative value too)
    err = capsys.readouterr().err.strip()
    assert err.startswith(f"slipmj simulate: error: argument {option}: expected a value ")
    assert "\n" not in err and bound in err, err
    with pytest.raises(PlantError, match=key):
        Plant(**{key: value})


def test_a_plant_at_its_bounds_is_answered(capsys):
    """At every bound the plant is made and the 1-D model answers with numbers (the
    heaviest body never stops: its TSD is the slip at the run's end)."""
    from slipmj.core import plant as pl
    from slipmj.core.quantity import quantities

    bounded = {k: q.high for k, q in quantities(Plant).items() if q.high is not None}
    assert bounded["mass"] == pl.MAX_MASS and bounded["noise_psd"] == pl.MAX_NOISE_PSD
    for key, high in bounded.items():
        plant = Plant(**{key: high, **({"mu_static": high} if key == "mu" else {})})
        result = simulation.simulate("1d", "mpi", [20.0], [30.0], plant, 1.0)
        assert np.all(np.isfinite(result.mnf)) and np.all(np.isfinite(result.tsd)), key


def test_a_bound_reaches_an_experiment_file(capsys, tmp_path):
    """The schema's plant block is checked by the same bound: `--set plant.mass=1e300`
    is one line naming the key path."""
    exp = tmp_path / "exp.yaml"
    exp.write_text("name: e\ncontroller: [pi]\nsweep: {kp: [10], ki: [30]}\n")
    assert main(["run", str(exp), "--set", "plant.mass=1e300", "--estimate"]) == 2
    err = capsys.readouterr().err.strip()
    assert "\n" not in err and "plant.mass" in err and "<= 10000 kg" in err, err
