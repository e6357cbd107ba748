"""The compiled event walker (slipmj.onedim.compiled_walk, numba) against the NumPy walker,
the reference it twins: same algorithm, so the same results to round-off, on the matrix
exponential, on oscillators with closed-form events (padded from 3 states to 5) and on
the piecewise-exact solver over a grid with the hard cases."""

import numpy as np
import pytest

pytest.importorskip("numba")

from slipmj.core.grids import paper_grid  # noqa: E402
from slipmj.core.plant import Plant  # noqa: E402
from slipmj.onedim import compiled_walk, piecewise_exact  # noqa: E402
from slipmj.onedim.batched_linalg import expm, rate_bound  # noqa: E402
from slipmj.onedim.event_walk import walk  # noqa: E402

#: Largest relative difference allowed between the two paths (MNF, TSD, stop time): the
#: dot products sum in another order, and a PI run that creeps for 10 s jumps to its end
#: with one expm of a large matrix, whose round-off is some 1e-13 of the slip.
RTOL = 1e-12


def _rel(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    assert np.array_equal(np.isnan(a), np.isnan(b))
    ok = ~np.isnan(a)
    den = np.maximum(np.abs(a[ok]), np.finfo(float).tiny)
    return float(np.max(np.abs(a[ok] - b[ok]) / den, initial=0.0))


@pytest.fixture
def numpy_walker(monkeypatch):
    """Runs its argument with the NumPy walker (compiled_walk switched off)."""

    def run(fn, *args, **kwargs):
        with monkeypatch.context() as m:
            m.setattr(compiled_walk, "ENABLED", False)
            return fn(*args, **kwargs)

    return run


def test_expm_equals_the_numpy_one_and_scipy():
    scipy_linalg = pytest.importorskip("scipy.linalg")
    rng = np.random.default_rng(3)
    n = 200
    A = rng.normal(size=(n, 5, 5)) * rng.uniform(0.01, 8.0, size=(n, 1, 1))
    A[:20] = np.triu(A[:20])  # defective-looking (repeated eigenvalues on the diagonal)
    A[20:40, :, 4] = 0.0  # a constant-input column, as the solver's modes have
    got = compiled_walk.expm(A)
    np.testing.assert_allclose(got, expm(A), rtol=1e-13, atol=1e-13 * np.abs(expm(A)).max())
    # against scipy: about as accurate as the NumPy twin (both square up to 6 times)
    ref = np.stack([scipy_linalg.expm(a) for a in A])
    scale = np.abs(ref).max(axis=(1, 2))
    err_compiled = np.abs(got - ref).max(axis=(1, 2)) / scale
    err_numpy = np.abs(expm(A) - ref).max(axis=(1, 2)) / scale
    assert err_compiled.max() <= 2 * err_numpy.max()
    assert err_compiled.max() < 1e-11
    # a 3 x 3 stack is padded to 5 x 5 and cut back: the same numbers as the 3 x 3 blocks
    small = expm(A[:, :3, :3])
    np.testing.assert_allclose(
        compiled_walk.expm(A[:, :3, :3]), small, rtol=1e-13, atol=1e-13 * np.abs(small).max()
    )


def test_padded_oscillator_walk_equals_the_numpy_walk(numpy_walker):
    """Undamped and damped oscillators y = (x, v, 1) (3 states, padded to 5), three events
    (a level of x, v = 0, a level of v) and the maximum of x: both walkers give the same
    events, times, states and maxima, and the times are the closed-form ones."""
    w = np.array([1.0, 7.0, 40.0, 300.0, 2.0, 9.0])
    zeta = np.array([0.0, 0.0, 0.0, 0.0, 0.3, 1.0])  # the last critically damped
    n = w.size
    M = np.zeros((n, 3, 3))
    M[:, 0, 1] = 1.0
    M[:, 1, 0] = -w * w
    M[:, 1, 1] = -2 * zeta * w
    y0 = np.zeros((n, 3))
    y0[:, 1], y0[:, 2] = 1.0, 1.0
    C = np.zeros((n, 3, 3))
    C[:, 0, 0], C[:, 0, 2] = -1.0, 0.5 / w  # x reaches 0.5 / w (undamped: at pi / (6 w))
    C[:, 1, 1] = 1.0  # v = 0
    C[:, 2, 1], C[:, 2, 2] = 1.0, 2.0  # v = -2: never
    force = np.zeros((n, 3))
    force[:, 0] = 1.0
    kwargs = dict(
        active=np.ones((n, 3), bool),
        strict=np.zeros((n, 3), bool),
        at_zero=np.zeros((n, 3), bool),
        force=force,
        monitor=np.ones(n, bool),
        scale=np.ones((n, 3)),
        rate=rate_bound(M[:, :2, :2]),
    )
    L = 10 * np.pi / w
    got = walk(M, y0, L, C, **kwargs)
    ref = numpy_walker(walk, M, y0, L, C, **kwargs)
    np.testing.assert_array_equal(got[0], ref[0])
    for a, b in zip(got[1:], ref[1:], strict=True):
        np.testing.assert_allclose(a, b, rtol=1e-14, atol=1e-15)
    undamped = zeta == 0
    np.testing.assert_array_equal(got[0][undamped], 0)
    np.testing.assert_allclose(got[1][undamped], np.pi / (6 * w[undamped]), rtol=1e-13)
    # without the level: the stop, and the maximum of x there, at the quarter period
    got = walk(M, y0, L, C[:, 1:], **{**kwargs, "active": kwargs["active"][:, 1:],
               "strict": kwargs["strict"][:, 1:], "at_zero": kwargs["at_zero"][:, 1:]})  # fmt: skip
    np.testing.assert_array_equal(got[0][undamped], 0)
    np.testing.assert_allclose(got[1][undamped], np.pi / (2 * w[undamped]), rtol=1e-13)
    np.testing.assert_allclose(got[3][undamped], 1 / w[undamped], rtol=1e-13)


def _hard_gains():
    """A sample of the paper grid plus the hard pairs: critical damping of the ideal
    actuator's PI (K_I = mu K_P^2 / (4 m)), strong over-damping (high K_P, low K_I: a slow
    creep), the smallest and largest gains."""
    kp, ki = paper_grid()
    kp, ki = kp[::211], ki[::211]
    crit_kp = np.array([20.0, 30.0, 40.0, 60.0])
    hard_kp = np.concatenate((crit_kp, [100.0, 90.0, 10.0, 100.0, 10.0]))
    hard_ki = np.concatenate((0.7 * crit_kp**2 / 4, [10.0, 11.0, 10.0, 500.0, 500.0]))
    return np.concatenate((kp, hard_kp)), np.concatenate((ki, hard_ki))


PLANTS = {
    "lag": Plant(tau=0.05),
    "lag_from_command": Plant(tau=0.02, lag_start="command", mu=0.5, mass=1.2, v0=1.5),
    "lag_noise": Plant(tau=0.05, noise_psd=1e-4),
    "lag_disturbance_from_rest": Plant(tau=0.1, v0=0.0, disturbance=3.0),
    "lag_low_static_friction": Plant(tau=0.05, mu_static=0.75),
    "noise_no_lag": Plant(noise_psd=1e-4),
}


@pytest.mark.parametrize("kind", ["pi", "mpi"])
@pytest.mark.parametrize("name", list(PLANTS))
def test_solver_with_the_compiled_walker_equals_the_numpy_one(kind, name, numpy_walker):
    """MNF, TSD and stop time of the piecewise-exact solver, both walkers, on a grid with
    critical damping, over-damped creep, MPI's peak, hold and release (lag, noise) and
    noise jumps: equal to RTOL, and the same runs stop."""
    kp, ki = _hard_gains()
    plant = PLANTS[name]
    got = piecewise_exact.solve(kind, kp, ki, plant)
    ref = numpy_walker(piecewise_exact.solve, kind, kp, ki, plant)
    for key in ("mnf", "tsd", "stop_time"):
        assert _rel(getattr(got, key), getattr(ref, key)) <= RTOL, key


def test_without_a_writable_cache_the_kernels_still_compile(monkeypatch):
    """numba refuses cache=True at decoration (RuntimeError "no locator available") where
    no cache directory can be written: _jit then compiles without a cache."""
    numba = compiled_walk.numba
    real = numba.njit

    def refusing(*args, **kwargs):
        if kwargs.get("cache"):
            raise RuntimeError("cannot cache function: no locator available for file")
        return real(*args, **kwargs)

    monkeypatch.setattr(numba, "njit", refusing)

    def halve(x):
        return x / 0.0 if x == 0 else x / 2  # NumPy's float semantics: 0 / 0 is nan

    kernel = compiled_walk._jit(halve)
    assert kernel is not halve and kernel(3.0) == 1.5
    assert np.isnan(kernel(0.0))


def test_compiled_crossing_is_the_numpy_one():
    """The compiled root refinement (its bisections two at a time) against
    taylor_roots.crossing on cubics with known roots r in (0, 1] (strict and not): the
    same point but for the order of one sum (to 8 ulp), and within 4 ulp of 1 (the
    sub-step) of r."""
    import numba

    from slipmj.onedim.taylor_roots import crossing

    @numba.njit
    def compiled(a, lo, hi, strict, out):
        for i in range(a.shape[0]):
            out[i] = compiled_walk._crossing(a[i], a.shape[1], lo[i], hi[i], strict)

    r = np.array([1e-9, 0.1, 0.3, 0.5, 0.73, 0.999, 1.0])
    a = np.stack([6 * r, r - 6, -(r + 1), np.ones_like(r)], axis=1)  # (r - s)(s + 2)(3 - s)
    lo, hi = np.zeros(r.size), np.ones(r.size)
    for strict in (False, True):
        got = np.empty(r.size)
        compiled(a, lo, hi, strict, got)
        ref = crossing(a, lo, hi, strict)
        np.testing.assert_allclose(got, ref, rtol=8 * np.finfo(float).eps, atol=0)
        np.testing.assert_allclose(got, r, rtol=0, atol=4 * np.finfo(float).eps)
