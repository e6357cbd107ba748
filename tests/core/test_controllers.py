"""The controller objects in discrete time, as MuJoCo and hardware use them."""

import numpy as np
import pytest

from slipmj.core.controllers import PIController


def test_pi_step_integrates_with_the_trapezoidal_rule():
    """v(t) = t sampled at dt: h = t^2 / 2 exactly (trapezoid is exact for linear v)."""
    c = PIController([2.0, 5.0], [3.0, 7.0])
    c.reset(0.0)
    dt = 0.01
    for k in range(1, 101):
        f = c.step(k * dt, dt)
    t = 1.0
    np.testing.assert_allclose(c.integral, t**2 / 2, rtol=1e-12)
    np.testing.assert_allclose(f, c.ki * t**2 / 2 + c.kp * t, rtol=1e-12)


def test_mpi_is_the_running_maximum_of_pi():
    """For any measured velocity sequence, MPI = max(0, running max of PI's raw output)."""
    rng = np.random.default_rng(0)
    v = rng.normal(0.2, 1.0, size=500)
    kp, ki, dt = np.array([10.0, 60.0]), np.array([30.0, 400.0]), 1e-3
    pi = PIController(kp, ki)
    mpi = PIController(kp, ki, monotonic=True)
    raw, out_pi, out_mpi = [], [pi.reset(v[0])], [mpi.reset(v[0])]
    raw.append(pi.law(pi.integral, v[0]))
    for x in v[1:]:
        out_pi.append(pi.step(x, dt))
        out_mpi.append(mpi.step(x, dt))
        raw.append(pi.law(pi.integral, x))
    raw, out_pi, out_mpi = map(np.array, (raw, out_pi, out_mpi))
    np.testing.assert_allclose(out_pi, np.maximum(raw, 0))
    np.testing.assert_allclose(out_mpi, np.maximum(np.maximum.accumulate(raw, axis=0), 0))
    assert np.all(np.diff(out_mpi, axis=0) >= 0)


def test_first_command_is_the_proportional_term():
    c = PIController.of("mpi", [10.0, 20.0], [30.0, 30.0])
    np.testing.assert_allclose(c.reset(1.0), [10.0, 20.0])


@pytest.mark.parametrize("kp, ki", [(-1.0, 1.0), (1.0, -2.0), (np.nan, 1.0)])
def test_rejects_bad_gains(kp, ki):
    with pytest.raises(ValueError, match="gains"):
        PIController(kp, ki)
