"""The controller value (slipmj.core.controllers.Controller): equality and hash by value,
frozen params, and the two experiment runs that used to crash on them."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
import pytest

from slipmj.cli import main
from slipmj.core.controllers import MPI, PI, Controller, FrozenParams, PIController
from slipmj.core.plant import Plant
from slipmj.errors import InputError
from slipmj.experiments import schema
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.tables import read_table
from slipmj.onedim import closed_form

REPO = Path(__file__).resolve().parents[2]
FIG08 = REPO / "experiments" / "fig08_mpi_pareto.yaml"
USER_PI = f"{REPO / 'examples' / 'user_pi.py'}:UserPI"


def test_equal_names_and_params_are_one_value():
    a = Controller("ctl.py:C", {"w": [1, 2], "opt": {"x": 1.5, "y": [True]}})
    b = Controller("ctl.py:C", {"opt": {"y": (True,), "x": 1.5}, "w": np.array([1, 2])})
    assert a == b and hash(a) == hash(b) and len({a, b}) == 1
    assert {a: "found"}[b] == "found"
    assert a != Controller("ctl.py:C", {"w": [2, 1], "opt": {"x": 1.5, "y": [True]}})
    # what the constructor gets back: plain lists and dicts, as YAML wrote them
    assert a.params.thaw() == {"w": [1, 2], "opt": {"x": 1.5, "y": [True]}}
    assert type(a.params.thaw()["w"]) is list
    assert a.label == "C" and a.name == str(a) == "ctl.py:C" and not a.builtin


def test_the_built_in_laws_are_constants():
    assert Controller("pi") == PI and Controller.of("mpi") == MPI and PI != MPI
    assert Controller.of(MPI) is MPI
    assert (PI.label, MPI.label, MPI.monotonic, PI.monotonic) == ("PI", "MPI", True, False)
    assert PIController.of("mpi", 1.0, 1.0).controller == MPI


@pytest.mark.parametrize(
    "name, params, words",
    [
        ("lqr", {}, "expected pi, mpi, path/to/file.py:ClassName"),
        ("pi", {"x": 1}, "pi takes no params"),
        ("ctl.py:C", {"f": object()}, "params.f: expected numbers, strings, booleans, lists"),
        ("ctl.py:C", {"w": [1, {"deep": {1, 2}}]}, "params.w[1].deep: expected numbers"),
    ],
)
def test_bad_controllers_say_what_is_wrong(name, params, words):
    with pytest.raises(InputError, match=words.replace("[", r"\[").replace("]", r"\]")):
        Controller(name, params)


def test_frozen_params_cannot_change():
    p = FrozenParams({"w": [1]})
    with pytest.raises(TypeError):
        p["w"] = 2  # type: ignore[index]
    assert p == {"w": (1,)} and p != {"w": (2,)}


def test_an_experiment_s_controllers_are_equal_on_every_call():
    exp = schema.load(FIG08, [f"controller=[mpi, '{USER_PI}']", "params={monotonic: true}"])
    assert RunPlan.of(exp).controllers == RunPlan.of(exp).controllers
    assert RunPlan.of(exp).controllers == (MPI, Controller(USER_PI, {"monotonic": True}))


def _run(tmp_path, *overrides, figures: bool = True) -> list[dict]:
    out = tmp_path / "run"
    argv = [
        "run",
        str(FIG08),
        "--out",
        str(out),
        "--quiet",
        *([] if figures else ["--no-figures"]),
        "--set",
        "sweep.kp=[10, 20]",
        "--set",
        "sweep.ki=[30, 140]",
    ]
    for o in overrides:
        argv += ["--set", o]
    assert main(argv) == 0
    return read_table(out / "results.csv")


def test_a_user_class_with_params_runs_an_experiment_with_its_figures(tmp_path):
    """This once ended in StopIteration in figures/experiment.py (the figure looked
    its controller up by identity among values built anew on every call). The user's
    MPI is the built-in law sampled every 1e-4 s: within 5e-4 of the closed form."""
    rows = _run(tmp_path, f"controller={USER_PI}", "params={monotonic: true}", "duration=0.4")
    assert (tmp_path / "run" / "figures" / "pareto.png").is_file()
    kp, ki = np.array([r["kp"] for r in rows]), np.array([r["ki"] for r in rows])
    exact = closed_form.solve(MPI, kp, ki, Plant(), 0.4)
    np.testing.assert_allclose([r["tsd"] for r in rows], exact.tsd, rtol=5e-4)
    np.testing.assert_allclose([r["mnf"] for r in rows], exact.mnf, rtol=5e-4)
    assert {r["controller"] for r in rows} == {USER_PI}


def test_list_params_reach_the_class_as_lists(tmp_path):
    """``params={w: [1, 2]}`` ended in TypeError (unhashable list) once every
    chunk was computed. This class holds a constant force F = 10 (w[0] + w[1]) = 30 N,
    so the body stops after v0 / a with a = mu F / m - g (Coulomb): TSD = v0^2 / (2 a)."""
    ctl = tmp_path / "constant.py"
    ctl.write_text(
        textwrap.dedent("""
        import numpy as np
        class Constant:
            def __init__(self, kp, ki, w):
                if not isinstance(w, list):
                    raise TypeError(f"w: expected a list, got {type(w).__name__}")
                self.force = np.full(len(kp), 10.0 * (w[0] + w[1]))
            def reset(self, velocity):
                return self.force
            def step(self, velocity, dt):
                return self.force
        """)
    )
    rows = _run(
        tmp_path, f"controller={ctl}:Constant", "params={w: [1, 2]}", "duration=0.2", figures=False
    )
    plant = Plant()
    a = plant.mu * 30.0 / plant.mass - plant.gravity  # (m/s^2)
    for r in rows:
        assert r["mnf"] == pytest.approx(30.0, rel=1e-12)
        assert r["tsd"] == pytest.approx(plant.v0**2 / (2 * a), rel=2e-3)
        assert r["stop_time"] == pytest.approx(plant.v0 / a, abs=2e-4)


def test_a_controller_from_another_process_is_the_same_key():
    """Chunks travel to a pool's worker processes pickled, each with its own string-hash
    seed: a hash computed in one process must not come back stale in another."""
    import os
    import pickle
    import subprocess
    import sys

    code = (
        "import pickle, sys; from slipmj.core.controllers import Controller; "
        "sys.stdout.buffer.write(pickle.dumps(Controller('ctl.py:C', {'w': [1, 2], "
        "'opt': {'mode': 'fast'}})))"
    )
    env = {
        **os.environ,
        "PYTHONHASHSEED": "12345",
        "PYTHONPATH": os.pathsep.join([str(REPO), os.environ.get("PYTHONPATH", "")]),
    }
    theirs = pickle.loads(
        subprocess.run(
            [sys.executable, "-c", code], env=env, check=True, capture_output=True
        ).stdout
    )
    ours = Controller("ctl.py:C", {"opt": {"mode": "fast"}, "w": [1, 2]})
    assert {ours: "found"}[theirs] == "found" and hash(theirs) == hash(ours)
