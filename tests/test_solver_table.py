"""One table of solvers (slipmj.simulation.SOLVERS) behind simulate and estimate.

What is estimated is what runs: a user's controller is estimated as the integrator at its
control period, which it runs on, and a solver's estimate is what simulate checks before
running that solver. One plant per simulation in the 1-D model gives each simulation the
numbers it has alone (the closed form and the piecewise-exact solver are exact per pair).
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from slipmj import simulation
from slipmj.core.budget import Estimate
from slipmj.core.controllers import MPI, PI, Controller
from slipmj.core.plant import Plant
from slipmj.errors import InputError, LimitError, NotApplicableError
from slipmj.experiments import chunks, schema
from slipmj.experiments.plan import RunPlan
from slipmj.onedim import piecewise_exact

REPO = Path(__file__).resolve().parents[1]
USER_PI = Controller(f"{REPO / 'examples' / 'user_pi.py'}:UserPI", {"monotonic": True})
FIG08 = REPO / "experiments" / "fig08_mpi_pareto.yaml"
KP = np.array([10.0, 20.0, 55.0, 100.0])
KI = np.array([30.0, 30.0, 140.0, 500.0])


@pytest.mark.parametrize("n", [1, 44_681])
def test_a_user_controllers_estimate_exceeds_the_built_ins(n):
    """A user's class was estimated as the closed form (0.09 s for the paper's
    44,681 pairs); it runs on the integrator every 1e-4 s: 1e5 steps of 10 s."""
    user = simulation.estimate("1d", n, controller=USER_PI)
    built_in = simulation.estimate("1d", n, controller=MPI)
    assert user.seconds > 100 * built_in.seconds
    assert "RK4, dt 0.0001 s" in user.what and "closed form" in built_in.what
    if n > 1:
        assert user.seconds > 500  # measured ~1,000 s on the project's machine


def test_an_experiment_with_a_user_controller_is_estimated_as_it_runs():
    mpi = schema.load(FIG08, ["controller=mpi"])
    user = schema.load(FIG08, [f"controller='{USER_PI.name}'", "params={monotonic: true}"])
    user_s, mpi_s = (chunks.estimate_run(RunPlan.of(e)).seconds for e in (user, mpi))
    assert user_s > 100 * mpi_s


CASES = [  # controller, plant, the solver auto picks, the method its result names
    (MPI, Plant(), "closed-form", "closed-form"),
    (PI, Plant(tau=0.05), "piecewise-exact", piecewise_exact.METHOD),
    (MPI, Plant(viscous=2.0), "integrator", "rk4 dt=0.001s"),
    (USER_PI, Plant(), "integrator", "rk4 dt=0.0001s sampled"),
]


@pytest.mark.parametrize("controller, plant, name, method", CASES)
def test_simulate_runs_the_solver_that_estimate_costs(controller, plant, name, method):
    solver = simulation.choose_solver("1d", "auto", plant, KI, controller)
    assert solver.name == name
    assert simulation.simulate("1d", controller, KP, KI, plant, 0.2).method == method
    est = simulation.estimate("1d", KP.size, plant, 0.2, ki=KI, controller=controller)
    assert est == solver.estimate(KP.size, plant, 0.2, controller, simulation.Options())


def test_simulate_checks_the_estimate_of_the_solver_it_runs(monkeypatch):
    """Make the integrator's estimate huge: only the runs that use it are refused."""
    huge = dataclasses.replace(
        simulation.SOLVERS["integrator"], estimate=lambda *a: Estimate("a huge run", seconds=1e12)
    )
    monkeypatch.setitem(simulation.SOLVERS, "integrator", huge)
    with pytest.raises(LimitError, match="a huge run"):
        simulation.simulate("1d", USER_PI, KP, KI, Plant(), 0.1)
    assert simulation.simulate("1d", MPI, KP, KI, Plant(), 0.1).method == "closed-form"


@pytest.mark.parametrize(
    "controller, plant, method, words",
    [
        (MPI, Plant(tau=0.05), "closed-form", "the closed form needs tau = 0"),
        (USER_PI, Plant(), "piecewise-exact", "covers only the built-in pi and mpi"),
        (PI, Plant(viscous=1.0), "piecewise-exact", "needs Coulomb friction without a viscous"),
    ],
)
def test_a_method_that_does_not_apply_says_why(controller, plant, method, words):
    with pytest.raises(NotApplicableError, match=words):
        simulation.simulate("1d", controller, KP, KI, plant, 0.1, method=method)


def test_one_plant_per_simulation_in_the_1d_model():
    plants = [Plant(), Plant(tau=0.05), Plant(), Plant(mass=1.2)]
    got = simulation.simulate("1d", MPI, KP, KI, plants, 2.0, record=True)
    assert got.method == "closed-form+piecewise-exact"
    for i, p in enumerate(plants):
        alone = simulation.simulate("1d", MPI, KP[i], KI[i], p, 2.0, record=True)
        for key in ("mnf", "tsd", "stop_time", "velocity"):
            np.testing.assert_allclose(
                getattr(got, key)[i], getattr(alone, key)[0], rtol=1e-12, atol=0, err_msg=key
            )
    with pytest.raises(InputError, match="expected one Plant or 4 of them"):
        simulation.simulate("1d", MPI, KP, KI, plants[:3], 2.0)
