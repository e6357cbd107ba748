"""The event walker on systems whose event times are known in closed form: an undamped
and a damped oscillator, y = (x, v, 1), x' = v, v' = -w^2 x - 2 zeta w v + a."""

import numpy as np

from slipmj.onedim.batched_linalg import rate_bound
from slipmj.onedim.event_walk import walk

W = np.array([1.0, 7.0, 40.0, 300.0])  # (rad/s)


def _oscillator(w, zeta=0.0, a=0.0):
    n = w.size
    M = np.zeros((n, 3, 3))
    M[:, 0, 1] = 1.0
    M[:, 1, 0] = -w * w
    M[:, 1, 1] = -2 * zeta * w
    M[:, 1, 2] = a
    return M


def _walk(M, y0, L, C, strict=False, force=None, monitor=False):
    n, E = C.shape[:2]
    force = np.zeros((n, 3)) if force is None else force
    return walk(
        M,
        y0,
        L,
        C,
        active=np.ones((n, E), bool),
        strict=np.full((n, E), strict),
        at_zero=np.zeros((n, E), bool),
        force=force,
        monitor=np.full(n, monitor),
        scale=np.ones((n, 3)),
        rate=rate_bound(M[:, :2, :2]),
    )


def _start(n, v0=1.0):
    y0 = np.zeros((n, 3))
    y0[:, 1], y0[:, 2] = v0, 1.0
    return y0


def test_first_of_two_events_at_its_closed_form_time():
    """x = sin(w t) / w from rest at x = 0: the level x = 0.5 / w (event 0) comes at
    pi / (6 w), before v = 0 (event 1) at pi / (2 w); the state there is exact."""
    n = W.size
    C = np.zeros((n, 2, 3))
    C[:, 0, 0], C[:, 0, 2] = -1.0, 0.5 / W  # g0 = 0.5 / w - x
    C[:, 1, 1] = 1.0  # g1 = v
    L = 10 * np.pi / W  # five periods: many sub-steps before the event
    ev, t, y, _ = _walk(_oscillator(W), _start(n), L, C)
    np.testing.assert_array_equal(ev, 0)
    np.testing.assert_allclose(t, np.pi / (6 * W), rtol=1e-13)
    np.testing.assert_allclose(y[:, 0], 0.5 / W, rtol=1e-13)
    np.testing.assert_allclose(y[:, 1], np.cos(np.pi / 6), rtol=1e-13)
    # without the level, the stop at the quarter period
    ev, t, y, _ = _walk(_oscillator(W), _start(n), L, C[:, 1:])
    np.testing.assert_array_equal(ev, 0)
    np.testing.assert_allclose(t, np.pi / (2 * W), rtol=1e-13)
    np.testing.assert_allclose(y[:, 0], 1 / W, rtol=1e-13)


def test_a_dip_between_sub_step_ends_is_not_missed():
    """g = c - x with c 1e-6 below the peak 1 / w of x = sin(w t) / w: g dips below 0 for
    about 3e-3 / w around the quarter period, far less than a sub-step (about 1.4 / w), so
    both ends of that sub-step are positive; the crossing at asin(c w) / w is found. A level
    1e-9 above the peak is never reached."""
    n = W.size
    C = np.zeros((n, 1, 3))
    C[:, 0, 0], C[:, 0, 2] = -1.0, (1 - 1e-6) / W
    L = 4 * np.pi / W
    ev, t, _, _ = _walk(_oscillator(W), _start(n), L, C)
    np.testing.assert_array_equal(ev, 0)
    np.testing.assert_allclose(t, np.arcsin(1 - 1e-6) / W, rtol=1e-10)
    C[:, 0, 2] = (1 + 1e-9) / W
    ev, t, y, _ = _walk(_oscillator(W), _start(n), L, C)
    np.testing.assert_array_equal(ev, -1)
    np.testing.assert_array_equal(t, L)
    np.testing.assert_allclose(
        y[:, :2], np.stack([np.sin(W * L) / W, np.cos(W * L)], 1), rtol=0, atol=1e-12
    )


def test_damped_oscillator_stops_at_its_closed_form_time_and_keeps_the_maximum():
    """Under-damped, zeta = 0.3, pushed towards x = 1 (a = w^2) from x = 0, v0 = 1: the
    first v = 0 and the overshoot there from the closed form x(t); the monitored f = x
    peaks there too: with the event it is the event's value, without it an interior
    maximum found inside a sub-step."""
    zeta = 0.3
    wd = W * np.sqrt(1 - zeta**2)
    a = W * W
    # x(t) = 1 + e^{-zeta w t} (A cos wd t + B sin wd t), x(0) = 0, x'(0) = 1
    A = -1.0
    B = (1.0 + zeta * W * A) / wd
    # x'(t) = e^{-zeta w t} ((B wd - zeta w A) cos + (-A wd - zeta w B) sin) = 0
    t_stop = np.arctan2(-(B * wd - zeta * W * A), -A * wd - zeta * W * B) / wd
    t_stop = np.where(t_stop <= 0, t_stop + np.pi / wd, t_stop)
    x_stop = 1 + np.exp(-zeta * W * t_stop) * (A * np.cos(wd * t_stop) + B * np.sin(wd * t_stop))
    n = W.size
    C = np.zeros((n, 1, 3))
    C[:, 0, 1] = 1.0
    force = np.zeros((n, 3))
    force[:, 0] = 1.0
    M = _oscillator(W, zeta, a)
    ev, t, y, fmax = _walk(M, _start(n), 3 * np.pi / W, C, force=force, monitor=True)
    np.testing.assert_array_equal(ev, 0)
    np.testing.assert_allclose(t, t_stop, rtol=1e-12)
    np.testing.assert_allclose(y[:, 0], x_stop, rtol=1e-12)
    np.testing.assert_allclose(fmax, x_stop, rtol=1e-12)
    # without the event the walk runs on: f's maximum is the same first overshoot
    C[:, 0, 1], C[:, 0, 2] = 0.0, 10.0  # g = 10, never 0
    ev, t, y, fmax = _walk(M, _start(n), 3 * np.pi / W, C, force=force, monitor=True)
    np.testing.assert_array_equal(ev, -1)
    np.testing.assert_allclose(fmax, x_stop, rtol=1e-13)
