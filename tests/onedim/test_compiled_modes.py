"""The compiled twins of the solver's per-segment NumPy work (balancing, the eigenvalue
bound, the first non-zero derivative, the event rows; slipmj.onedim.compiled_modes and
compiled_walk) against the NumPy code they twin, which stays the reference: the same
numbers bit for bit (they replicate einsum's summation order), but for the rate bound's
determinant (to 1e-14), and the rate bound against the eigenvalues themselves."""

import numpy as np
import pytest

pytest.importorskip("numba")

from slipmj.core.grids import paper_grid  # noqa: E402
from slipmj.core.plant import Plant  # noqa: E402
from slipmj.onedim import batched_linalg, compiled_modes, compiled_walk  # noqa: E402
from slipmj.onedim import piecewise_exact as pe  # noqa: E402


def _bits(a):
    """The bit patterns of a float array (so that -0.0 and 0.0 differ)."""
    return np.ascontiguousarray(a, float).view(np.int64)


def _solver_like(seed, n=2000):
    """Random (n, 5, 5) stacks shaped as the solver's modes (x row from v, a zero ``1``
    row, entries over 8 decades) and some with exact zeros and powers of 2 (ties of the
    balancing's rounding)."""
    rng = np.random.default_rng(seed)
    M = rng.standard_normal((n, 5, 5)) * 10.0 ** rng.uniform(-4, 4, (n, 5, 5))
    M[:, 4, :] = 0.0
    M[:, :, 0] = 0.0
    M[:, 0, :] = 0.0
    M[:, 0, 1] = 1.0
    M[: n // 4] = np.round(M[: n // 4])  # integers: exact sums, powers of 2 among ratios
    M[: n // 8, 2, :] = 0.0  # an empty row
    return M


def test_compiled_balance_is_numpys_bit_for_bit():
    for seed in (1, 2):
        M = _solver_like(seed)
        np.testing.assert_array_equal(
            _bits(compiled_walk.balance(M, (1, 2, 3))), _bits(batched_linalg.balance(M, (1, 2, 3)))
        )


def test_compiled_rate_bound_is_numpys_to_round_off_and_brackets_the_eigenvalues():
    """To 1e-14 of NumPy's (a determinant by cofactors, not LAPACK's LU); the largest
    eigenvalue modulus (numpy.linalg.eigvals) between 1/3 and 2 times the bound."""
    A = _solver_like(3)[:, 1:4, 1:4]
    got = compiled_walk.rate_bound(A)
    np.testing.assert_allclose(got, batched_linalg.rate_bound(A), rtol=1e-14, atol=0)
    top = np.abs(np.linalg.eigvals(A)).max(axis=1)
    assert np.all(top <= 2 * got * (1 + 1e-12))
    assert np.all(top >= got / 3 * (1 - 1e-12))


def test_compiled_sign_after_is_numpys(monkeypatch):
    """The sign of the first non-zero derivative, both paths, on random systems and on
    ones whose first derivatives vanish exactly (the sign then comes from a later one, or
    is 0); and a hand case: c . y = v for y' = M y with v' = 0, v'' = 0, v''' = -6."""
    rng = np.random.default_rng(4)
    n = 3000
    M = rng.standard_normal((n, 5, 5)) * 10.0 ** rng.uniform(-3, 3, (n, 5, 5))
    y = rng.standard_normal((n, 5))
    c = rng.standard_normal((n, 5))
    c[:1000] = 0.0
    c[:1000, 1] = 1.0
    M[:1000, 1, :] = 0.0  # v' = 0: the first derivative of c . y is 0
    M[:500] = 0.0  # nothing moves: every derivative 0
    got = compiled_walk.sign_after(c, M, y, 4, pe._ZERO_TOL)
    monkeypatch.setattr(compiled_walk, "ENABLED", False)
    ref = pe._Solver._sign_after(c, M, y)
    np.testing.assert_array_equal(got, ref)
    assert set(np.unique(got)) == {-1.0, 0.0, 1.0}
    # a chain v <- a <- j with j' = -6 (y = (x, v, a, j, 1)): v''' = -6
    chain = np.zeros((1, 5, 5))
    chain[0, 1, 2] = chain[0, 2, 3] = 1.0
    chain[0, 3, 4] = -6.0
    ones = np.zeros((1, 5))
    ones[0, 4] = 1.0
    v = np.zeros((1, 5))
    v[0, 1] = 1.0
    assert compiled_walk.sign_after(v, chain, ones, 4, pe._ZERO_TOL)[0] == -1.0


PLANTS = [
    Plant(tau=0.05),
    Plant(tau=0.02, lag_start="command", mu=0.5, mass=1.2, v0=1.5),
    Plant(tau=0.05, noise_psd=1e-4),
    Plant(noise_psd=1e-4),
    Plant(tau=0.1, v0=0.0, disturbance=3.0),
    Plant(tau=0.05, mu_static=0.75),
]


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_compiled_event_rows_are_numpys_bit_for_bit(kind, monkeypatch):
    """Every segment's event rows, system relative to the rest point, state and at-zero
    flags, from both paths, on a sample of the grid for plants with lag (either start),
    noise, a disturbance from rest and low static friction: the same bits."""
    kp, ki = paper_grid()
    kp, ki = kp[::97], ki[::97]
    real, kernel = pe._Solver._event_rows, compiled_modes.event_rows
    seen = {"segments": 0}

    def both(self, *args):
        ref = real(self, *args)
        got = kernel(*args, self.plant.mu_static, self.absF, pe._ZERO_TOL)
        assert got is not None
        for a, b in zip(ref, got, strict=True):
            if a.dtype == bool:
                np.testing.assert_array_equal(a, b)
            else:
                np.testing.assert_array_equal(_bits(a), _bits(b))
        seen["segments"] += 1
        return ref

    monkeypatch.setattr(pe._Solver, "_event_rows", both)
    # the solver takes the NumPy path (which `both` checks against the kernel)
    monkeypatch.setattr(compiled_modes, "event_rows", lambda *args: None)
    for plant in PLANTS:
        pe.solve(kind, kp, ki, plant)
    assert seen["segments"] >= 2 * len(PLANTS)


def test_event_rows_decline_arrays_of_another_layout():
    """Fortran-ordered inputs (another einsum order) go to NumPy: None."""
    M = np.asfortranarray(np.zeros((3, 5, 5)))
    one = np.ones((3, 5))
    flag = np.zeros(3, bool)
    args = (M, one, one, np.ones(3, np.int8), np.zeros(3, np.int8), np.zeros(3), one, flag,
            flag, one, 1.0, 1.0, 1e-12)  # fmt: skip
    assert compiled_modes.event_rows(*args) is None


@pytest.mark.parametrize("kind", ["pi", "mpi"])
def test_compiled_system_is_numpys_bit_for_bit(kind, monkeypatch):
    """Every segment's matrices, command and force rows, rest point and its flag from
    compiled_modes.system and from _Solver._system and _equilibrium, on the plants above
    plus a disturbance without lag from rest: the same bits."""
    kp, ki = paper_grid()
    kp, ki = kp[::97], ki[::97]
    real = pe._Solver._segment
    seen = {"segments": 0}

    def both(self, idx):
        body, cmd, m = self.body[idx], self.cmd[idx], self.m[idx]
        M, cp, _, cf = self._system(idx, body, cmd, m)
        z, rest = self._equilibrium(idx, body, cmd)
        pl = self.plant
        got = compiled_modes.system(self.kp[idx], self.ki[idx], self.w[self.k[idx]], body, cmd,
                                    m, pl.mu, pl.mass, self.F, self.tau, self.lag)  # fmt: skip
        for a, b in zip((M, cp, cf, z, rest), got, strict=True):
            if a.dtype == bool:
                np.testing.assert_array_equal(a, b)
            else:
                np.testing.assert_array_equal(_bits(a), _bits(b))
        seen["segments"] += 1
        return real(self, idx)

    monkeypatch.setattr(pe._Solver, "_segment", both)
    for plant in [*PLANTS, Plant(v0=0.0, disturbance=3.0)]:
        pe.solve(kind, kp, ki, plant)
    assert seen["segments"] >= 2 * len(PLANTS)
