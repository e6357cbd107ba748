"""examples/adaptive_mpi.py: the controller that needs no mu, against closed forms."""

from pathlib import Path

import numpy as np
import pytest

import slipmj
from slipmj.core.plant import Plant
from slipmj.core.user_controllers import load_class

SPEC = f"{Path(__file__).resolve().parents[2] / 'examples' / 'adaptive_mpi.py'}:AdaptiveMPI"


def test_estimate_converges_to_mu_over_m_under_a_held_force():
    # A body sliding under a held force F decelerates at k F - g, exactly: feed the
    # controller that velocity and its own command. With K_I = 0 MPI holds K_P v0 from
    # t = 0; K_P is chosen so that it is 1.2 m g / mu, and the body slides for 0.5 s.
    AdaptiveMPI = load_class(SPEC)
    k_true = np.array([0.5 / 1.2, 0.7, 0.9 / 0.8])  # mu/m, 1/kg
    c = AdaptiveMPI(kp=1.2 * 9.81 / k_true, ki=np.zeros(3))
    dt, v = 1e-3, np.full(3, 1.0)
    force = c.reset(v)
    for _ in range(100):  # 0.1 s: 20 filter time constants
        v = v + (9.81 - k_true * force) * dt
        force = c.step(v, dt)
    np.testing.assert_allclose(c.k_hat, k_true, rtol=1e-8)


def test_on_the_design_plant_it_is_mpi():
    # k_hat stays at k_design = mu/m = 0.7: the closed-form MPI, to the 1 ms sampling.
    # 1 s runs: the three stop by 0.24 s (closed form), and MPI holds its force after.
    kp, ki = np.array([20.0, 30.0, 10.0]), np.array([30.0, 140.0, 300.0])
    a = slipmj.simulate("1d", SPEC, kp, ki, Plant(), 1.0, dt=1e-4)
    exact = slipmj.simulate("1d", "mpi", kp, ki, Plant(), 1.0)
    assert np.all(exact.stop_time < 0.25) and np.all(np.isfinite(a.stop_time))
    np.testing.assert_allclose(a.mnf, exact.mnf, rtol=2e-3)
    np.testing.assert_allclose(a.tsd, exact.tsd, rtol=2e-3)


def test_less_friction_means_more_integral_action():
    # On mu = 0.5 the adaptive law integrates harder than fixed MPI: less slip.
    plant = Plant(mu=0.5)
    a = slipmj.simulate("1d", SPEC, [20.0], [150.0], plant, 2.0, dt=1e-3)
    fixed = slipmj.simulate("1d", "mpi", [20.0], [150.0], plant, 2.0)
    assert a.tsd[0] < 0.9 * fixed.tsd[0]
    assert a.mnf[0] > fixed.mnf[0]


@pytest.mark.parametrize("bad", [{"k_design": 0.0}, {"t_est": -1.0}])
def test_bad_settings_are_refused(bad):
    with pytest.raises(ValueError):
        load_class(SPEC)(kp=[1.0], ki=[1.0], **bad)
