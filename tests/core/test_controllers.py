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


def _raw_by_hand(v, kp, ki, dt):
    """The PI output p_k = K_I h_k + K_P v_k with the trapezoidal h_k = h_(k-1) + dt (v_(k-1)
    + v_k) / 2, h_0 = 0, written out in Python floats for one gain pair: the reference."""
    h, out = 0.0, [kp * v[0]]
    for prev, now in zip(v[:-1], v[1:]):
        h += 0.5 * dt * (float(prev) + float(now))
        out.append(ki * h + kp * float(now))
    return np.array(out)


def _outputs(controller, v, dt):
    out = [controller.reset(v[0])]
    out += [controller.step(x, dt) for x in v[1:]]
    return np.array(out)


def test_pi_and_mpi_follow_the_hand_written_recurrence():
    """For a random measured velocity, PI commands max(p_k, 0) and MPI max(0, max_(j<=k)
    p_j), p from the recurrence written out above (not from PIController.law), to 1e-12."""
    rng = np.random.default_rng(0)
    v = rng.normal(0.2, 1.0, size=500)
    kp, ki, dt = np.array([10.0, 60.0]), np.array([30.0, 400.0]), 1e-3
    raw = np.stack([_raw_by_hand(v, p, i, dt) for p, i in zip(kp, ki)], axis=1)
    out_pi = _outputs(PIController(kp, ki), v, dt)
    out_mpi = _outputs(PIController(kp, ki, monotonic=True), v, dt)
    scale = np.abs(raw).max()
    np.testing.assert_allclose(out_pi, np.maximum(raw, 0), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(
        out_mpi, np.maximum(np.maximum.accumulate(raw, axis=0), 0), rtol=0, atol=1e-12 * scale
    )
    assert np.all(np.diff(out_mpi, axis=0) >= 0)
    assert np.any(raw < 0) and np.any(np.diff(raw, axis=0) < 0)  # the clamp and the hold act


def test_pi_on_a_sine_converges_to_the_continuous_law():
    """v = sin(w t): h = (1 - cos w t) / w, so p = K_I (1 - cos w t) / w + K_P sin w t; the
    trapezoidal integral errs by w^2 t dt^2 / 12 in h (second order)."""
    kp, ki, w = np.array([5.0]), np.array([200.0]), 3.0
    errors = []
    for dt in (1e-2, 5e-3):
        t = np.arange(0, 2.0 + dt / 2, dt)
        out = _outputs(PIController(kp, ki), np.sin(w * t), dt)[:, 0]
        exact = np.maximum(ki * (1 - np.cos(w * t)) / w + kp * np.sin(w * t), 0)
        err = np.max(np.abs(out - exact))
        assert err <= ki[0] * w**2 * t[-1] * dt**2 / 12 * 1.01, err
        errors.append(err)
    assert errors[1] == pytest.approx(errors[0] / 4, rel=0.05)


def test_first_command_is_the_proportional_term():
    c = PIController.of("mpi", [10.0, 20.0], [30.0, 30.0])
    np.testing.assert_allclose(c.reset(1.0), [10.0, 20.0])


@pytest.mark.parametrize("kp, ki", [(-1.0, 1.0), (1.0, -2.0), (np.nan, 1.0)])
def test_rejects_bad_gains(kp, ki):
    with pytest.raises(ValueError, match="gains"):
        PIController(kp, ki)
