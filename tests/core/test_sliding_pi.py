"""The closed-form continuation of the sliding PI recurrence against the recurrence
itself, stepped one step at a time (the brute-force reference, written out here).

Random over-damped and oscillating loops, plants and states, up to 5,000 steps: the
continuation must say "slides to the end" exactly where every stepped velocity stays
positive (never where one does not), and there give the end slip and velocity and the
largest and smallest command to round-off.
"""

import numpy as np
import pytest

from slipmj.core import sliding_pi

DT = 1e-3  # (s)


def _stepped(kp, ki, mass, mu, drive, v, h, x, steps):
    """The recurrence of the module doc, one step at a time, for every run at once."""
    v, h, x = v.copy(), h.copy(), x.copy()
    high, low = np.full(v.shape, -np.inf), np.full(v.shape, np.inf)
    positive = np.ones(v.shape, bool)
    for j in range(int(steps.max())):
        on = j < steps
        u = kp * v + ki * h
        high, low = np.where(on, np.maximum(high, u), high), np.where(on, np.minimum(low, u), low)
        v_next = v + DT * (drive - mu * u) / mass
        h_next = h + 0.5 * DT * (v + v_next)
        positive &= ~on | (v_next > 0)
        v, h, x = (np.where(on, a, b) for a, b in ((v_next, v), (h_next, h), (x + DT * v_next, x)))
    return v, x, high, low, positive


@pytest.fixture(scope="module")
def cases():
    rng = np.random.default_rng(3)
    n = 400
    kp, ki = rng.uniform(10, 100, n), rng.uniform(10, 500, n)
    mass, mu = rng.uniform(0.5, 2.0, n), rng.uniform(0.3, 1.0, n)
    drive = mass * 9.81 + rng.uniform(-2.0, 2.0, n)
    v = rng.uniform(0.0, 1.0, n)
    h = rng.uniform(0.0, 1.2, n) * drive / (mu * ki)
    x = rng.uniform(0.0, 0.1, n)
    steps = rng.integers(1, 5000, n).astype(float)
    args = (kp, ki, mass, mu, drive, v, h, x, steps)
    return args, sliding_pi.continue_sliding(*args[:5], DT, *args[5:]), _stepped(*args)


def test_slides_to_the_end_only_where_every_step_slides(cases):
    args, got, (_, _, _, _, positive) = cases
    assert not np.any(got.ok & ~positive)
    _, _, disc = sliding_pi.pi_modes(*args[:2], args[2], args[3])
    # loops that slide to the end are all recognised where their modes are apart: the
    # over-damped (real modes) and the oscillating ones whose first zero lies beyond
    assert np.all(got.ok[positive & (np.abs(disc) > 0.05 * (args[3] * args[0]) ** 2)])
    assert got.ok.sum() > 100 and (~got.ok).sum() > 50
    assert (got.ok & (disc < 0)).sum() >= 5  # oscillating ones among them


def test_end_state_and_commands_to_round_off(cases):
    _, got, (v, x, high, low, _) = cases
    ok = got.ok
    np.testing.assert_allclose(got.slip[ok], x[ok], rtol=1e-12)
    np.testing.assert_allclose(got.velocity[ok], v[ok], rtol=1e-9, atol=1e-14)
    np.testing.assert_allclose(got.command_max[ok], high[ok], rtol=1e-12)
    np.testing.assert_allclose(got.command_min[ok], low[ok], rtol=1e-12)


def test_a_command_peak_inside_the_window_is_found():
    """K_P = 10 from v = 1 m/s: the command starts below m g / mu and rises past it
    before it settles, so its largest value lies inside the run, not at an end."""
    args = [np.array([a]) for a in (10.0, 10.0, 1.0, 0.7, 9.81, 1.0, 0.0, 0.0, 3000.0)]
    got = sliding_pi.continue_sliding(*args[:5], DT, *args[5:])
    _, _, high, _, positive = _stepped(*args)
    assert positive[0] and got.ok[0]
    assert high[0] > 9.81 / 0.7 + 0.5  # a real interior peak
    np.testing.assert_allclose(got.command_max, high, rtol=1e-12)


def test_no_integral_gain_or_a_stopped_bar_is_never_continued():
    no_ki = sliding_pi.continue_sliding(50.0, 0.0, 1.0, 0.7, 9.81, DT, 0.5, 0.0, 0.0, 100)
    at_rest = sliding_pi.continue_sliding(50.0, 30.0, 1.0, 0.7, 9.81, DT, 0.0, 0.5, 0.0, 100)
    assert not no_ki.ok and not at_rest.ok


def test_applies_only_to_the_linear_coulomb_loop():
    one = dict(
        tau=[0.0, 0.1, 0.0, 0.0], viscous=[0.0, 0.0, 1.0, 0.0], stribeck=[False, False, False, True]
    )
    assert sliding_pi.applies(monotonic=False, noise_psd=0.0, **one).tolist() == [
        True,
        False,
        False,
        False,
    ]
    assert not sliding_pi.applies(monotonic=True, noise_psd=0.0, **one).any()
    assert not sliding_pi.applies(monotonic=False, noise_psd=1e-5, **one).any()
