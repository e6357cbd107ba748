"""Batched polynomials of the piecewise-exact solver: the Taylor series of a linear system
against scipy's matrix exponential, Horner against numpy.polyval, roots against known ones."""

import numpy as np
from scipy.linalg import expm as scipy_expm

from slipmj.onedim.taylor_roots import crossing, deriv, horner, taylor


def test_taylor_polynomial_is_the_exponential_inside_a_sub_step():
    """y(sigma) = expm(Bh sigma) y0 for sigma in [0, 1], Bh of norm about 2 (a sub-step),
    to 1e-14 of |y|, with 26 terms (the walker's)."""
    rng = np.random.default_rng(5)
    Bh = rng.standard_normal((20, 5, 5))
    Bh *= 2.0 / np.abs(np.linalg.eigvals(Bh)).max(axis=1)[:, None, None]
    y0 = rng.standard_normal((20, 5))
    Y = taylor(Bh, y0, 26)
    for sigma in (0.0, 0.37, 1.0):
        s = np.full(20, sigma)
        got = np.stack([horner(Y[:, :, k], s) for k in range(5)], axis=1)
        ref = np.stack([scipy_expm(b * sigma) @ y for b, y in zip(Bh, y0)])
        scale = np.abs(ref).max(axis=1, keepdims=True)
        np.testing.assert_allclose(got, ref, rtol=0, atol=1e-14 * scale.max())


def test_horner_and_deriv_against_polyval():
    rng = np.random.default_rng(6)
    a, s = rng.standard_normal((30, 9)), rng.uniform(-2, 2, 30)
    ref = np.array([np.polyval(c[::-1], x) for c, x in zip(a, s)])
    dref = np.array([np.polyval(np.polyder(c[::-1]), x) for c, x in zip(a, s)])
    np.testing.assert_allclose(horner(a, s), ref, rtol=1e-13, atol=1e-13)
    np.testing.assert_allclose(horner(deriv(a), s), dref, rtol=1e-13, atol=1e-13)


def test_crossing_finds_the_first_root_to_round_off():
    """g = (r - s)(s + 2)(3 - s) is positive on [0, r) and changes sign at r: found to 4 ulp
    of 1, on the event side (g <= 0 for a non-strict event, g < 0 for a strict one)."""
    r = np.array([1e-9, 0.1, 0.5, 0.73, 0.999])
    a = np.stack([6 * r, r - 6, -(r + 1), np.ones_like(r)], axis=1)
    s = np.linspace(0, 1, 7)
    for row, root in zip(a, r):  # the coefficients are the product above
        np.testing.assert_allclose(
            np.polyval(row[::-1], s), (root - s) * (s + 2) * (3 - s), rtol=0, atol=1e-14
        )
    zero, one = np.zeros(5), np.ones(5)
    for strict in (False, True):
        got = crossing(a, zero, one, strict)
        np.testing.assert_allclose(got, r, rtol=0, atol=4 * np.finfo(float).eps)
        g = horner(a, got)
        assert np.all(g < 0) if strict else np.all(g <= 0), g
    # a bracket that starts inside: (lo, hi] = (0.2, 1] finds the root 0.73 as well
    got = crossing(a[3:4], np.array([0.2]), np.array([1.0]), False)
    assert abs(got[0] - 0.73) <= 4 * np.finfo(float).eps


def test_crossing_near_a_double_root():
    """g = (s - c)^2 - e^2 with e = 1e-6: two roots 2e apart; the first, c - e, is found (Newton
    converges linearly far from it, then quadratically) to its condition: the round-off of
    g (about eps c^2) over the slope there (2 e), on the event side."""
    c, e = 0.6, 1e-6
    a = np.array([[c * c - e * e, -2 * c, 1.0]])
    got = crossing(a, np.zeros(1), np.array([c]), False)
    condition = 4 * np.finfo(float).eps * np.abs(a).sum() / (2 * e)
    assert abs(got[0] - (c - e)) <= condition and horner(a, got)[0] <= 0
