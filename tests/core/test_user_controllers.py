"""A user's controller class, named by file or module, in the 1-D model and the CLI.

The reference is the built-in PI/MPI solved exactly: a user's controller runs as a
sampled-data loop (stepped every 1e-4 s, its command held over the step), so it differs
from the continuous law by O(dt): measured 5e-5 on MNF, 3e-5 on TSD, 1e-4 s on stop times.
The runs last 1.5 s: every MPI pair and PI 10/30 have stopped by 0.92 s and the other PI
pairs still creep, as in 10 s runs (3 s runs measure the same errors, TSD's 1e-5).
"""

from __future__ import annotations

import json
import textwrap
from pathlib import Path

import numpy as np
import pytest

from slipmj import simulate
from slipmj.cli import main
from slipmj.core.controllers import PI, Controller, SlipController
from slipmj.core.user_controllers import load_class
from slipmj.errors import InputError, SimulationError
from slipmj.experiments import schema
from slipmj.experiments.plan import RunPlan
from slipmj.experiments.tables import read_table

REPO = Path(__file__).resolve().parents[2]
USER_PI = f"{REPO / 'examples' / 'user_pi.py'}:UserPI"
KP = np.array([10.0, 20.0, 55.0, 100.0, 30.0, 80.0])
KI = np.array([30.0, 30.0, 140.0, 500.0, 10.0, 250.0])


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_a_user_pi_reproduces_the_built_in_law(kind):
    user = Controller(USER_PI, {"monotonic": kind == "mpi"})
    got = simulate("1d", user, KP, KI, duration=1.5)
    exact = simulate("1d", kind, KP, KI, duration=1.5)
    assert got.method == "rk4 dt=0.0001s sampled" and exact.method == "closed-form"
    np.testing.assert_allclose(got.mnf, exact.mnf, rtol=5e-4)
    np.testing.assert_allclose(got.tsd, exact.tsd, rtol=5e-4)
    np.testing.assert_array_equal(np.isnan(got.stop_time), np.isnan(exact.stop_time))
    both = np.isfinite(exact.stop_time)
    np.testing.assert_allclose(got.stop_time[both], exact.stop_time[both], atol=2e-4)


def test_the_package_s_own_class_by_module_name_runs_the_same_arithmetic():
    """``slipmj.core.controllers:PIController`` as a user class: bit for bit the example."""
    a = simulate("1d", "slipmj.core.controllers:PIController", KP[:3], KI[:3], duration=1.0)
    b = simulate("1d", USER_PI, KP[:3], KI[:3], duration=1.0)
    for key in ("mnf", "tsd", "stop_time"):
        np.testing.assert_array_equal(getattr(a, key), getattr(b, key))


def test_the_example_follows_the_protocol():
    cls = load_class(USER_PI)
    assert isinstance(cls(kp=np.ones(2), ki=np.ones(2)), SlipController)


def _write(tmp_path, body: str) -> str:
    path = tmp_path / "ctl.py"
    path.write_text(textwrap.dedent(body))
    return str(path)


BAD_CLASSES = {
    "no step": (
        """
        class C:
            def __init__(self, kp, ki): pass
            def reset(self, velocity): return velocity
        """,
        "C has no method step(velocity, dt)",
    ),
    "refuses its arguments": (
        """
        class C:
            def __init__(self): pass
            def reset(self, velocity): return velocity
            def step(self, velocity, dt): return velocity
        """,
        "cannot be built as C(kp=..., ki=..., **params)",
    ),
    "wrong shape": (
        """
        import numpy as np
        class C:
            def __init__(self, kp, ki): self.n = len(kp)
            def reset(self, velocity): return np.zeros(self.n + 1)
            def step(self, velocity, dt): return np.zeros(self.n)
        """,
        "C.reset returned shape (2,), expected (1,)",
    ),
    "syntax error": ("class C(:\n", "cannot be loaded (SyntaxError"),
}


@pytest.mark.parametrize("name", BAD_CLASSES)
def test_a_broken_controller_is_one_line(tmp_path, capsys, name):
    body, words = BAD_CLASSES[name]
    path = _write(tmp_path, body)
    assert main(["simulate", "--controller", f"{path}:C", "--duration", "0.01"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and words in err and "Traceback" not in err, err


def test_missing_file_class_and_bad_names(tmp_path, capsys):
    path = _write(tmp_path, "class D:\n    pass\n")
    for argv, words in (
        (["--controller", "nowhere.py:C"], "nowhere.py: no such file"),
        (["--controller", f"{path}:C"], "has no class 'C'"),
        (["--controller", "no.such.module:C"], "cannot import no.such.module"),
        (["--controller", "pi", "--param", "x=1"], "pi takes no params"),
    ):
        assert main(["simulate", *argv]) == 2
        err = capsys.readouterr().err
        assert words in err and err.count("\n") == 1, err
    with pytest.raises(InputError, match="expected pi, mpi"):
        Controller("lqr")


def test_a_non_finite_command_is_a_simulation_error(tmp_path):
    path = _write(
        tmp_path,
        """
        import numpy as np
        class C:
            def __init__(self, kp, ki): self.kp = kp
            def reset(self, velocity): return self.kp * velocity
            def step(self, velocity, dt): return self.kp * np.nan
        """,
    )
    with pytest.raises(SimulationError, match="returned a non-finite force for 2 of 2"):
        simulate("1d", f"{path}:C", [10.0, 20.0], [30.0, 30.0], duration=0.01)


def test_params_reach_the_constructor(capsys):
    assert (
        main(
            [
                "simulate",
                "--controller",
                USER_PI,
                "--param",
                "monotonic=true",
                "--kp",
                "20",
                "--ki",
                "30",
                "--duration",
                "0.5",  # MPI 20/30 stops at 0.239 s: its whole slip
                "--json",
            ]
        )
        == 0
    )
    out = json.loads(capsys.readouterr().out)
    assert out["params"] == {"monotonic": True}
    assert out["tsd"] == pytest.approx(0.119332, rel=1e-4)  # MPI 20/30 (FACTS.md)


def test_an_experiment_runs_a_user_controller_and_an_edit_recomputes(tmp_path):
    ctl = tmp_path / "my_pi.py"
    ctl.write_text((REPO / "examples" / "user_pi.py").read_text())
    name = f"{ctl}:UserPI"
    overrides = [
        f"controller=[pi, '{name}']",
        "sweep.kp=[10, 20]",
        "sweep.ki=[30]",
        "duration=1",  # PI 10/30 stops at 0.91 s, 20/30 creeps
        "chunk_size=1",
    ]
    out = tmp_path / "run"
    assert (
        main(
            [
                "run",
                str(REPO / "experiments" / "fig05_pi_pareto.yaml"),
                "--out",
                str(out),
                "--quiet",
                "--no-figures",
                *sum((["--set", o] for o in overrides), []),
            ]
        )
        == 0
    )
    rows = read_table(out / "results.csv")
    by = {(r["controller"], r["kp"]): r for r in rows}
    for kp in (10.0, 20.0):
        assert by[(name, kp)]["tsd"] == pytest.approx(by[("pi", kp)]["tsd"], rel=5e-4)
    exp = schema.load(out / "config.yaml")
    assert RunPlan.of(exp).controllers[1] == Controller(name)
    from slipmj.experiments.chunks import plan

    keys = {c.key for c in plan(RunPlan.of(exp))}
    ctl.write_text(ctl.read_text() + "\n# edited\n")
    edited = plan(RunPlan.of(exp))
    assert {c.key for c in edited} & keys == {c.key for c in edited if c.controller == PI}
