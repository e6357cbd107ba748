"""The event-exact integrator: convergence, an independent closed form, lag, noise."""

import numpy as np
import pytest

from slipmj.core.noise import BandLimitedWhiteNoise
from slipmj.core.plant import Plant
from slipmj.onedim import integrator


def test_converges_at_fourth_order_with_lag():
    """With lag there is no closed form: the error against a fine step falls ~dt^4.

    Event times are located to round-off, so the stick transition does not spoil the
    order: halving the step must cut the error by at least 2^3.5. (A lag charged at t = 0;
    from zero force see tests/onedim/test_piecewise_exact.py.)

    3 s runs: the slip of every pair is over by then (PI 10/30 stops at 0.78 s, the others
    have slipped all but 1e-8 of their 10 s TSD), and both errors are those of 10 s runs to
    every digit (measured: 2.32e-9 and 1.49e-10, a ratio of 15.5).
    """
    plant = Plant(tau=0.05, lag_start="command")
    kp, ki = np.array([10.0, 40.0, 90.0]), np.array([30.0, 200.0, 450.0])
    ref = integrator.simulate("pi", kp, ki, plant, duration=3.0, dt=2.5e-4)
    errors = []
    for dt in (8e-3, 4e-3):
        if dt * 0.7 * kp.max() > 0.3:  # the coarse step is meant: its warning is the point
            with pytest.warns(UserWarning, match="control loop too fast"):
                r = integrator.simulate("pi", kp, ki, plant, duration=3.0, dt=dt)
        else:
            r = integrator.simulate("pi", kp, ki, plant, duration=3.0, dt=dt)
        errors.append(np.max(np.abs(r.tsd - ref.tsd) / ref.tsd))
    assert errors[1] < errors[0] / 2**3.5, errors
    assert errors[1] < 1e-6, errors


def test_proportional_only_matches_its_exponential():
    """K_I = 0: m v' = m g - mu K_P v, so v -> m g / (mu K_P) with rate a = mu K_P / m."""
    plant = Plant()
    kp = np.array([5.0, 20.0, 80.0])
    r = integrator.simulate("pi", kp, 0.0, plant, duration=3.0)
    a = plant.mu * kp / plant.mass
    v_inf = plant.mass * plant.gravity / (plant.mu * kp)
    x = v_inf * 3.0 + (plant.v0 - v_inf) * (1 - np.exp(-a * 3.0)) / a
    v_end = v_inf + (plant.v0 - v_inf) * np.exp(-a * 3.0)
    np.testing.assert_allclose(r.tsd, x, rtol=1e-9)
    np.testing.assert_allclose(r.mnf, kp * np.maximum(plant.v0, v_end), rtol=1e-9)
    assert np.all(np.isnan(r.stop_time)) and not r.finite_slip.any()


def test_body_stuck_from_rest_stays_put():
    """v0 = 0 and static friction of the first command holds: nothing moves."""
    # With v0 = 0 the first command is 0 N, so friction cannot hold m g: it slides.
    r = integrator.simulate("mpi", 30.0, 100.0, Plant(v0=0.0), duration=2.0)
    assert r.tsd[0] > 0 and np.isfinite(r.stop_time[0])
    # Without gravity nothing drives it: it stays stuck from t = 0.
    r = integrator.simulate("mpi", 30.0, 100.0, Plant(v0=0.0, gravity=0.0), duration=2.0)
    assert r.tsd[0] == 0.0 and r.stop_time[0] == 0.0


def test_upward_disturbance_slides_back_up():
    """|f_d| > m g upwards: the body stops, static friction cannot hold, it slides up.

    With K_P only and the force frozen at the stop (K_I = 0 means the force is K_P v,
    0 at rest), the body leaves upwards and ends with a negative slip distance.
    """
    plant = Plant(disturbance=-2 * 9.81)  # net 9.81 N upwards
    r = integrator.simulate("pi", 20.0, 0.0, plant, duration=2.0, record=True)
    assert r.slip[0].max() > 0 and r.tsd[0] < 0
    assert np.isnan(r.stop_time[0])  # it reached v = 0 once but did not stay


def test_lag_reading_is_unity_gain():
    """T f' = u - f: a held body whose command is constant settles at u, not T u."""
    # MPI stops and then commands its held peak P for ever; with lag f_n -> P.
    plant = Plant(tau=0.1)
    r = integrator.simulate("mpi", 40.0, 100.0, plant, duration=10.0, record=True)
    f = r.normal_force[0]
    assert f[-1] == pytest.approx(r.mnf[0], rel=1e-6)
    assert f[-1] > 20.0  # 0.1 x P would be about 4 N


def test_noise_is_band_limited_white_noise():
    """Samples are held for Ts, zero mean, variance PSD / Ts, and reproducible."""
    noise = BandLimitedWhiteNoise(1e-4, 0.01, 2000.0, seed=3)
    s = noise.samples
    n = s.size
    # var estimate has relative std sqrt(2/n) = 0.45 %: 5 sigma tolerance
    assert np.var(s) == pytest.approx(1e-4 / 0.01, rel=5 * np.sqrt(2 / n))
    assert abs(np.mean(s)) < 5 * np.sqrt(1e-2 / n)
    assert noise(0.0) == noise(0.0099) != noise(0.01)
    again = BandLimitedWhiteNoise(1e-4, 0.01, 2000.0, seed=3)
    np.testing.assert_array_equal(again.samples, s)
    assert not np.array_equal(BandLimitedWhiteNoise(1e-4, 0.01, 2000.0, seed=4).samples, s)


def test_noisy_runs_are_reproducible_and_seed_dependent():
    """3 s runs (30 noise samples of 0.1 s): both MPI pairs stop within 0.25 s."""
    kp, ki = np.array([20.0, 80.0]), np.array([50.0, 400.0])
    a = integrator.simulate("mpi", kp, ki, Plant(noise_psd=1e-4, seed=1), duration=3.0)
    b = integrator.simulate("mpi", kp, ki, Plant(noise_psd=1e-4, seed=1), duration=3.0)
    c = integrator.simulate("mpi", kp, ki, Plant(noise_psd=1e-4, seed=2), duration=3.0)
    assert np.all(a.stop_time < 3.0) and np.all(c.stop_time < 3.0)
    np.testing.assert_array_equal(a.tsd, b.tsd)
    np.testing.assert_array_equal(a.mnf, b.mnf)
    assert not np.array_equal(a.mnf, c.mnf)


def test_one_simulation_equals_the_same_inside_a_sweep():
    """Vectorisation changes nothing: run i of a sweep equals a run of gains i alone.

    3 s runs: each of the three stops within them (the slowest, MPI 10/20, at 0.62 s),
    so every event of the runs is compared."""
    kp, ki = np.array([10.0, 35.0, 90.0]), np.array([20.0, 150.0, 480.0])
    plant = Plant(tau=0.05, noise_psd=1e-5)
    sweep = integrator.simulate("mpi", kp, ki, plant, duration=3.0)
    assert np.all(sweep.stop_time < 3.0)
    for i in range(3):
        alone = integrator.simulate("mpi", kp[i], ki[i], plant, duration=3.0)
        assert alone.tsd[0] == sweep.tsd[i] and alone.mnf[0] == sweep.mnf[i]


def test_runaway_is_reported_as_diverged(monkeypatch):
    """A run whose force leaves the sane range is flagged and gets NaN metrics.

    Stick events stop real runaways in this model, so the bound is lowered to 1 kN
    to exercise the reporting path with a 10 kN command.
    """
    monkeypatch.setattr(integrator, "_RUNAWAY", 1e3)
    with pytest.warns(UserWarning, match="control loop too fast"):  # K_P = 1e4 at dt 1 ms
        r = integrator.simulate("pi", [20.0, 1e4], [30.0, 30.0], duration=1.0)
    assert not r.diverged[0] and r.diverged[1]
    assert np.isnan(r.tsd[1]) and np.isnan(r.mnf[1]) and np.isfinite(r.tsd[0])
