"""Friction beyond Coulomb in the 1-D model: Stribeck and viscous friction on the integrator.

References: the closed form where the law reduces to Coulomb (mu_static = mu), the
exponential of a proportional-only PI with viscous friction, and a plain scalar RK4 loop
(tests/oracles.py) straight from the equations.
"""

import numpy as np
import pytest
from oracles import mpi_with_friction_law

from slipmj import simulate
from slipmj.core.plant import Plant
from slipmj.errors import NotApplicableError, PlantError

KP = np.array([10.0, 20.0, 55.0, 100.0])
KI = np.array([30.0, 30.0, 140.0, 500.0])


def test_stribeck_with_equal_coefficients_is_coulomb():
    plant = Plant(mu=0.7, mu_static=0.7, friction="stribeck", v_stribeck=0.05)
    got = simulate("1d", "mpi", KP, KI, plant, 3.0)
    exact = simulate("1d", "mpi", KP, KI, plant.replace(friction="coulomb"), 3.0)
    assert got.method.startswith("rk4") and exact.method == "closed-form"
    np.testing.assert_allclose(got.tsd, exact.tsd, rtol=1e-4)
    np.testing.assert_allclose(got.mnf, exact.mnf, rtol=1e-4)


@pytest.mark.parametrize("v_stribeck", [0.01, 0.1])
def test_stribeck_mpi_matches_a_plain_rk4_loop(v_stribeck):
    plant = Plant(friction="stribeck", v_stribeck=v_stribeck)
    got = simulate("1d", "mpi", KP[:2], KI[:2], plant, 1.0, dt=1e-4, method="integrator")
    for i in range(2):
        mnf, tsd = mpi_with_friction_law(KP[i], KI[i], plant, 1.0)
        assert got.mnf[i] == pytest.approx(mnf, rel=1e-5)
        assert got.tsd[i] == pytest.approx(tsd, rel=1e-4)


def test_stribeck_holds_more_at_low_speed():
    """Higher friction as the body slows down: it stops earlier, with less slip."""
    coulomb = simulate("1d", "mpi", KP, KI, Plant(), 3.0)
    stribeck = simulate("1d", "mpi", KP, KI, Plant(friction="stribeck", v_stribeck=0.1), 3.0)
    assert np.all(stribeck.tsd < coulomb.tsd) and np.all(stribeck.stop_time < coulomb.stop_time)


def test_viscous_friction_on_a_proportional_controller_is_an_exponential():
    """K_I = 0: m v' = m g - (mu K_P + sigma_2) v, so v -> m g / (mu K_P + sigma_2)."""
    plant = Plant(viscous=3.0)
    kp = np.array([5.0, 20.0])
    r = simulate("1d", "pi", kp, 0.0, plant, 2.0, dt=1e-3)
    a = (plant.mu * kp + plant.viscous) / plant.mass
    v_inf = plant.mass * plant.gravity / (plant.mu * kp + plant.viscous)
    x = v_inf * 2.0 + (plant.v0 - v_inf) * (1 - np.exp(-a * 2.0)) / a
    np.testing.assert_allclose(r.tsd, x, rtol=1e-9)


def test_the_exact_solvers_refuse_other_laws():
    for method in ("closed-form", "piecewise-exact"):
        with pytest.raises(NotApplicableError, match="Coulomb friction"):
            simulate("1d", "mpi", 20.0, 30.0, Plant(friction="stribeck"), 1.0, method=method)
    assert simulate("1d", "mpi", 20.0, 30.0, Plant(viscous=1.0), 1.0).method.startswith("rk4")


def test_friction_parameters_are_checked():
    with pytest.raises(PlantError, match="friction: expected one of coulomb, stribeck"):
        Plant(friction="lugre")
    with pytest.raises(PlantError, match="v_stribeck: expected a value > 0 m/s"):
        Plant(v_stribeck=0.0)
