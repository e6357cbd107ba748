"""A user's controller and the friction laws beyond Coulomb, in MuJoCo, against the built-in
PI (bit for bit) and the 1-D integrator (the same laws, an independent model)."""

from pathlib import Path

import numpy as np
import pytest

from slipmj import simulate
from slipmj.core.controllers import Controller
from slipmj.core.plant import Plant
from slipmj.gripper import simulate as gripper

USER_PI = f"{Path(__file__).resolve().parents[2] / 'examples' / 'user_pi.py'}:UserPI"
KP = np.array([10.0, 20.0, 55.0, 100.0])
KI = np.array([30.0, 30.0, 140.0, 500.0])


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_a_user_pi_in_mujoco_is_the_built_in_bit_for_bit(kind):
    user = Controller(USER_PI, {"monotonic": kind == "mpi"})
    got = simulate("mujoco", user, KP, KI, duration=1.5)
    # a user's class never ends by the built-in PI's tail bound: step both to the end
    built_in = gripper.simulate(kind, KP, KI, duration=1.5, end_early=False)
    assert got.controller == user
    for key in ("mnf", "tsd", "stop_time"):
        np.testing.assert_array_equal(getattr(got, key), getattr(built_in, key), err_msg=key)


def test_a_user_pi_agrees_between_the_two_models():
    """Both sample the controller every 1e-4 s: the gap is the models' (worst TSD 0.6 %)."""
    mj = simulate("mujoco", USER_PI, KP, KI, duration=1.5, dt=1e-4)
    one_d = simulate("1d", USER_PI, KP, KI, duration=1.5)
    np.testing.assert_allclose(mj.tsd, one_d.tsd, rtol=3e-3)
    np.testing.assert_allclose(mj.mnf, one_d.mnf, rtol=2e-3)


@pytest.mark.parametrize(
    "plant",
    [
        Plant(friction="stribeck", v_stribeck=0.1),
        Plant(friction="stribeck", v_stribeck=0.01, viscous=1.0),
        Plant(viscous=2.0),
    ],
    ids=["stribeck 10 cm/s", "stribeck 1 cm/s + viscous", "viscous"],
)
def test_friction_laws_agree_with_the_1d_integrator(plant):
    """The contacts' coefficient follows the law each step (measured: TSD within 3e-4,
    MNF within 5e-5, stops within 0.1 ms on this grid)."""
    mj = simulate("mujoco", "mpi", KP, KI, plant, 2.0, dt=1e-4)
    one_d = simulate("1d", "mpi", KP, KI, plant, 2.0, dt=1e-4)
    assert one_d.method.startswith("rk4")
    np.testing.assert_allclose(mj.tsd, one_d.tsd, rtol=1e-3)
    np.testing.assert_allclose(mj.mnf, one_d.mnf, rtol=1e-3)
    np.testing.assert_allclose(mj.stop_time, one_d.stop_time, atol=1e-3)
