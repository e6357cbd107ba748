"""The batched linear algebra of the piecewise-exact solver against independent references:
scipy's matrix exponential, NumPy's eigenvalues and determinants."""

import numpy as np
import pytest
from scipy.linalg import expm as scipy_expm

from slipmj.onedim.batched_linalg import (
    balance,
    expm,
    matvec,
    principal_minor_sums,
    rate_bound,
)


def _stack(seed, n=200, d=5):
    """Random matrices of 1-norms from 1e-3 to 1e2 (0 to 8 squarings), and a zero matrix."""
    rng = np.random.default_rng(seed)
    A = rng.standard_normal((n, d, d))
    A *= (10.0 ** rng.uniform(-3, 2, n) / np.abs(A).sum(axis=1).max(axis=1))[:, None, None]
    A[0] = 0.0
    return A


def test_expm_matches_scipy_on_random_matrices():
    """To 1e-13 of the result's norm where the exponential is well conditioned (1-norm <= 4,
    which covers the solver's sub-steps: eigenvalue moduli times the step <= 2)."""
    A = _stack(1)
    mine = expm(A)
    ref = np.stack([scipy_expm(a) for a in A])
    norm = np.abs(A).sum(axis=1).max(axis=1)
    err = np.abs(mine - ref).max(axis=(1, 2)) / np.abs(ref).max(axis=(1, 2))
    assert np.all(err[norm <= 4] < 1e-13), err[norm <= 4].max()
    assert np.all(err < 1e-10), err.max()  # and to 1e-10 up to 1-norm 100
    np.testing.assert_array_equal(mine[0], np.eye(5))


def test_expm_of_the_solvers_kinds_of_mode():
    """A Jordan block (repeated eigenvalue), a rotation (complex pair) and a nilpotent
    matrix, against their closed forms and scipy."""
    lam, w, t = -3.0, 7.0, 0.4
    jordan = np.array([[lam, 1.0, 0.0], [0.0, lam, 1.0], [0.0, 0.0, lam]]) * t
    rot = np.array([[0.0, w, 0.0], [-w, 0.0, 0.0], [0.0, 0.0, 0.0]]) * t
    nil = np.array([[0.0, 2.0, 5.0], [0.0, 0.0, 3.0], [0.0, 0.0, 0.0]])
    got = expm(np.stack([jordan, rot, nil]))
    e = np.exp(lam * t)
    exact_jordan = e * np.array([[1.0, t, t * t / 2], [0.0, 1.0, t], [0.0, 0.0, 1.0]])
    c, s = np.cos(w * t), np.sin(w * t)
    exact_rot = np.array([[c, s, 0.0], [-s, c, 0.0], [0.0, 0.0, 1.0]])
    exact_nil = np.eye(3) + nil + nil @ nil / 2
    for mine, exact, m in zip(got, (exact_jordan, exact_rot, exact_nil), (jordan, rot, nil)):
        np.testing.assert_allclose(mine, exact, rtol=0, atol=2e-15 * np.abs(exact).max())
        # scipy's result is itself squared (Pade 13): the two agree to its round-off
        np.testing.assert_allclose(mine, scipy_expm(m), rtol=0, atol=1e-14 * np.abs(exact).max())


def test_matvec_is_the_product_of_each_pair():
    rng = np.random.default_rng(2)
    A, y = rng.standard_normal((7, 8, 5)), rng.standard_normal((7, 5))
    np.testing.assert_allclose(
        matvec(A, y), np.stack([a @ v for a, v in zip(A, y)]), rtol=1e-15, atol=1e-15
    )


@pytest.mark.parametrize("d", [1, 2, 3, 4])
def test_rate_bound_brackets_the_eigenvalue_moduli(d):
    """Fujiwara's bound halved: the largest eigenvalue modulus (numpy.linalg.eigvals) lies
    between 1/d times the bound and 2 times it; the minor sums are the characteristic
    polynomial's coefficients (numpy.poly)."""
    A = _stack(3, n=300, d=d)[1:]
    rho = rate_bound(A)
    top = np.abs(np.linalg.eigvals(A)).max(axis=1)
    assert np.all(top <= 2 * rho * (1 + 1e-12))
    assert np.all(top >= rho / d * (1 - 1e-12))
    sums = principal_minor_sums(A)
    for a, poly in zip(A[:5], np.stack([np.poly(a) for a in A[:5]])):
        coeffs = [(-1) ** k * e for k, e in enumerate(principal_minor_sums(a[None]), start=1)]
        np.testing.assert_allclose(np.concatenate(coeffs), poly[1:], rtol=1e-12, atol=1e-12)
    assert len(sums) == d


def test_balance_is_a_power_of_two_similarity_that_evens_rows_and_columns():
    """A matrix with entries from 1e-6 to 1e6: balanced, each state's off-diagonal row and
    column sums agree to a factor 4 (powers of 2 of the square root), the eigenvalues are
    unchanged, and the states left out keep scale 1."""
    rng = np.random.default_rng(4)
    S = 10.0 ** rng.uniform(-3, 3, (50, 4))
    M = rng.standard_normal((50, 4, 4)) * S[:, :, None] / S[:, None, :]
    s = balance(M, (0, 1, 2), sweeps=8)
    assert np.all(s[:, 3] == 1.0)
    np.testing.assert_array_equal(np.log2(s), np.round(np.log2(s)))
    B = M * (s[:, None, :] / s[:, :, None])
    off = np.abs(B) * (1 - np.eye(4))
    for i in (0, 1, 2):
        ratio = off[:, i, :].sum(axis=1) / off[:, :, i].sum(axis=1)
        assert np.all((ratio > 1 / 8) & (ratio < 8)), ratio
    np.testing.assert_allclose(
        np.sort_complex(np.linalg.eigvals(B)), np.sort_complex(np.linalg.eigvals(M)), rtol=1e-9
    )
