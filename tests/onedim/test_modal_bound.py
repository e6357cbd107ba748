"""The modal certificates against the functionals sampled densely from the closed form, and
the walker's early end against the full walk."""

import numpy as np
from scipy.linalg import expm as scipy_expm

from slipmj.onedim.batched_linalg import rate_bound
from slipmj.onedim.event_walk import walk
from slipmj.onedim.modal_bound import Modes


def _damped(w, zeta):
    """x'' + 2 zeta w x' + w^2 x = 0 as z' = A z, z = (x, v): (n, 2, 2)."""
    A = np.zeros((w.size, 2, 2))
    A[:, 0, 1] = 1.0
    A[:, 1, 0] = -w * w
    A[:, 1, 1] = -2 * zeta * w
    return A


def _sampled(A, z, c, t):
    """c . z(t) at the evenly spaced times t (t[0] = 0), stepping with scipy's expm of one
    spacing: (n, len(t))."""
    out = np.empty((len(A), t.size))
    for i in range(len(A)):
        step, zi = scipy_expm(A[i] * (t[1] - t[0])), z[i].copy()
        for k in range(t.size):
            out[i, k] = c[i] @ zi
            zi = step @ zi
    return out


def test_a_certified_sign_holds_and_an_uncertified_one_fails():
    """Over-damped (zeta = 2), from states where x's slow mode outweighs the fast one or not:
    keeps_sign is True exactly where x(t) never changes sign (dense samples to 40 time
    constants); an under-damped oscillator (zeta = 0.2) never gets a certificate."""
    w = np.full(6, 10.0)
    A = _damped(w, 2.0)
    # slow mode (lam = -w (2 - sqrt 3)) dominates x when v0 is small against x0
    z = np.array([[1.0, 0.0], [1.0, -2.0], [1.0, -30.0], [1.0, -37.0], [1.0, -200.0], [-1.0, 1.0]])
    c = np.tile([1.0, 0.0], (6, 1))
    modes = Modes(A)
    rows = np.arange(6)
    modes.ensure(rows)
    sure = modes.keeps_sign(rows, c, z)
    x = _sampled(A, z, c, np.linspace(0, 40 / 2.7, 4001))
    changes = np.any(np.sign(x) != np.sign(x[:, :1]), axis=1)
    assert sure.any() and not np.any(sure & changes), (sure, changes)
    assert np.any(~sure & changes)  # a state where x does cross 0 is not certified
    osc = Modes(_damped(w, 0.2))
    osc.ensure(rows)
    assert not osc.keeps_sign(rows, c, z).any()


def test_stays_positive_with_a_constant_above_the_modes():
    """g = c0 + x: certified where c0 exceeds the sum of the modes' amplitudes (then g > 0
    at every sample), not where g does reach 0."""
    w = np.full(3, 5.0)
    A = _damped(w, 0.3)  # decaying, oscillating
    z = np.tile([1.0, 0.0], (3, 1))
    c = np.tile([1.0, 0.0], (3, 1))
    c0 = np.array([3.0, 1.5, 0.2])
    modes = Modes(A)
    rows = np.arange(3)
    modes.ensure(rows)
    sure = modes.stays_positive(rows, c, c0, z)
    g = c0[:, None] + _sampled(A, z, c, np.linspace(0, 3, 3001))
    assert sure[0] and not sure[2]
    assert np.all(g[sure] > 0) and np.any(g[2] <= 0)


def test_the_walkers_early_end_changes_nothing():
    """A decaying oscillator walked to L with an event that never comes: with the modal
    certificate as ``tail`` the state at L and the maximum of x are those of the full walk
    to 1e-12 (the jump is one exact expm)."""
    n = 4
    w = np.array([3.0, 10.0, 50.0, 200.0])
    M = np.zeros((n, 3, 3))
    M[:, :2, :2] = _damped(w, 2.5)
    y0 = np.zeros((n, 3))
    y0[:, 0], y0[:, 1], y0[:, 2] = 1.0, -0.5, 1.0
    C = np.zeros((n, 1, 3))
    C[:, 0, 0], C[:, 0, 2] = 1.0, 0.5  # g = 0.5 + x > 0: x decays from 1 without crossing 0
    force = np.zeros((n, 3))
    force[:, 0] = 1.0
    L = 200 / w
    modes = Modes(M[:, :2, :2])
    asked = []

    def tail(rows, y):
        asked.append(rows.size)
        modes.ensure(rows)
        z = y[:, :2]
        return modes.stays_positive(rows, C[rows, 0, :2], C[rows, 0, 2], z) & modes.keeps_sign(
            rows, np.einsum("nd,nde->ne", force, M)[rows, :2], z
        )

    common = dict(
        active=np.ones((n, 1), bool),
        strict=np.zeros((n, 1), bool),
        at_zero=np.zeros((n, 1), bool),
        force=force,
        monitor=np.ones(n, bool),
        scale=np.ones((n, 3)),
        rate=rate_bound(M[:, :2, :2]),
    )
    full = walk(M, y0, L, C, **common)
    early = walk(M, y0, L, C, tail=tail, **common)
    assert asked and sum(asked) >= n  # the certificate was asked and ended the walks
    np.testing.assert_array_equal(full[0], -1)
    np.testing.assert_array_equal(early[0], -1)
    np.testing.assert_allclose(early[2], full[2], rtol=0, atol=1e-12)
    np.testing.assert_allclose(early[3], full[3], rtol=1e-12)
