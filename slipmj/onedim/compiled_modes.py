"""Compiled twin of the piecewise-exact solver's per-segment set-up (numba; the ``fast``
extra): the event rows of each gain pair's mode and its system relative to the rest
point, :meth:`slipmj.onedim.piecewise_exact._Solver._event_rows`, one pair at a time.

NumPy builds them with some 25 masked assignments and einsum calls over the batch's
(8,192, 3, 5) arrays each segment: its cost per call, not arithmetic. The kernel forms
the same numbers bit for bit: each dot product sums in einsum's order for such operands
(:func:`slipmj.onedim.compiled_walk._dot_pairs`; ``cp . M`` down a column, in index
order), which holds for the C-contiguous float arrays the solver passes; other layouts,
no numba, or ``SLIPMJ_COMPILED=0`` get None, and the solver takes the NumPy path.
``tests/onedim/test_compiled_modes.py`` compares the two.
"""

from __future__ import annotations

import numpy as np

from slipmj.onedim import compiled_walk
from slipmj.onedim.compiled_walk import D, _dot_pairs, _jit

# The solver's layout (piecewise_exact): states, command forms, event slots.
_X, _V, _H, _FN, _ONE = range(5)
_PI_POS, _PI_NEG, _TRACK_POS, _TRACK_NEG, _HOLD = range(5)
_NEV = 3


@_jit
def _dot(A, r, i, e, b):
    """A[r, i, e, :] . b[r, :] (A of 4 dimensions) in einsum's order; indices, not views
    (a view costs reference counting in the loop)."""
    return _dot_pairs(A[r, i, e, 0], A[r, i, e, 1], A[r, i, e, 2], A[r, i, e, 3],
                      A[r, i, e, 4], b[r, 0], b[r, 1], b[r, 2], b[r, 3], b[r, 4])  # fmt: skip


@_jit
def _event_rows_kernel(M, cp, cf, body, cmd, m, z, rest, settle_h, y0, mu_static, absF,
                       zero_tol, M2, C, active, strict, cf2, y0r, at_zero):  # fmt: skip
    d = D
    pdot = np.empty(d)
    Mz = np.empty(d)
    # 4-d views (made once) for _dot's indices
    M4 = M.reshape(M.shape[0], d, 1, d)
    C4 = C.reshape(C.shape[0], _NEV, 1, d)
    cf4 = cf.reshape(cf.shape[0], 1, 1, d)
    for r in range(M.shape[0]):
        # the event rows in the original coordinates
        for e in range(_NEV):
            active[r, e] = False
            strict[r, e] = False
            for j in range(d):
                C[r, e, j] = 0.0
        if body[r] != 0:
            C[r, 0, _V] = float(body[r])
        else:
            for j in range(d):
                C[r, 0, j] = mu_static * cf[r, j]
            C[r, 0, _ONE] -= absF
            strict[r, 0] = True
        active[r, 0] = True
        form = cmd[r]
        if form == _PI_POS:
            for j in range(d):
                C[r, 1, j] = cp[r, j]
        elif form in (_PI_NEG, _HOLD):
            for j in range(d):
                C[r, 1, j] = -cp[r, j]
            if form == _HOLD:
                C[r, 1, _ONE] += m[r]
        elif form in (_TRACK_POS, _TRACK_NEG):
            for k in range(d):  # p' = cp . M, summed down the column in index order
                acc = 0.0
                for j in range(d):
                    acc += cp[r, j] * M[r, j, k]
                pdot[k] = acc
            for j in range(d):
                C[r, 1, j] = pdot[j]
        active[r, 1] = form <= _HOLD
        if form == _TRACK_NEG:
            for j in range(d):
                C[r, 2, j] = -cp[r, j]
            active[r, 2] = True
        # relative to the rest point z
        for i in range(d):
            Mz[i] = _dot(M4, r, i, 0, z)
            y0r[r, i] = y0[r, i] - z[r, i]
        for i in range(d):
            for j in range(d):
                M2[r, i, j] = M[r, i, j]
            M2[r, i, _ONE] += Mz[i]
        if rest[r]:
            M2[r, _V, _ONE] = 0.0
            M2[r, _FN, _ONE] = 0.0
        if settle_h[r]:
            M2[r, _H, _ONE] = 0.0
        for e in range(_NEV):
            C[r, e, _ONE] += _dot(C4, r, e, 0, z)
        for j in range(d):
            cf2[r, j] = cf[r, j]
        cf2[r, _ONE] += _dot(cf4, r, 0, 0, z)
        # the active functions that are 0 at the start
        for e in range(_NEV):
            g0 = _dot(C4, r, e, 0, y0r)
            scale = _dot_pairs(
                abs(C[r, e, 0]), abs(C[r, e, 1]), abs(C[r, e, 2]), abs(C[r, e, 3]),
                abs(C[r, e, 4]), abs(y0r[r, 0]), abs(y0r[r, 1]), abs(y0r[r, 2]),
                abs(y0r[r, 3]), abs(y0r[r, 4]),
            )  # fmt: skip
            at_zero[r, e] = active[r, e] and abs(g0) <= zero_tol * scale


@_jit
def _system_kernel(kp, ki, w, body, cmd, m, mu, mass, F, tau, lag, M, cp, cf, z, rest):
    d = D
    for r in range(kp.shape[0]):
        for j in range(d):
            cp[r, j] = 0.0
            cf[r, j] = 0.0
            z[r, j] = 0.0
            for i in range(d):
                M[r, i, j] = 0.0
        cp[r, _V], cp[r, _H], cp[r, _ONE] = kp[r], ki[r], kp[r] * w[r]
        form = cmd[r]
        usep = form in (_PI_POS, _TRACK_POS)
        cu0, cu1, cu2, cu3, cu4 = 0.0, 0.0, 0.0, 0.0, 0.0  # u's row: p's, a held value or 0
        if usep:
            cu0, cu1, cu2, cu3, cu4 = cp[r, 0], cp[r, 1], cp[r, 2], cp[r, 3], cp[r, 4]
        if form == _HOLD:
            held = m[r]
            cu4 = held if (held != held or held > 0.0) else 0.0  # numpy.maximum(m, 0)
        if lag:
            cf[r, _FN] = 1.0
        else:
            cf[r, 0], cf[r, 1], cf[r, 2], cf[r, 3], cf[r, 4] = cu0, cu1, cu2, cu3, cu4
        sliding = body[r] != 0
        M[r, _X, _V] = 1.0 if sliding else 0.0
        if sliding:
            a = -(body[r] * mu / mass)
            for j in range(d):
                M[r, _V, j] = a * cf[r, j]
            M[r, _V, _ONE] += F / mass
        M[r, _H, _V] = 1.0
        M[r, _H, _ONE] = w[r]
        if lag:
            M[r, _FN, 0], M[r, _FN, 1], M[r, _FN, 2] = cu0 / tau, cu1 / tau, cu2 / tau
            M[r, _FN, 3], M[r, _FN, 4] = cu3 / tau, cu4 / tau
            M[r, _FN, _FN] -= 1.0 / tau
        if not sliding:
            for i in range(d):
                M[r, i, _V] = 0.0
        # the rest point of a body sliding under u = p
        ok = sliding and usep and (ki[r] > 0 or kp[r] > 0)
        rest[r] = ok
        if ok:
            fstar = body[r] * F / mu
            if ki[r] > 0:
                z[r, _V] = -w[r]
                z[r, _H] = fstar / ki[r]
            else:
                z[r, _V] = fstar / kp[r] - w[r]
                z[r, _H] = 0.0
            if lag:
                z[r, _FN] = fstar


def system(kp, ki, w, body, cmd, m, mu, mass, F, tau, lag):
    """Compiled ``_Solver._system`` and ``_Solver._equilibrium`` of a segment (which see):
    (M, cp, cf, z, rest), the same bits; None where the compiled path is off."""
    if not compiled_walk.ENABLED:
        return None
    n = kp.shape[0]
    M = np.empty((n, D, D))
    cp, cf, z = np.empty((n, D)), np.empty((n, D)), np.empty((n, D))
    rest = np.empty(n, bool)
    f64 = np.ascontiguousarray
    _system_kernel(
        f64(kp, float), f64(ki, float), f64(w, float), f64(body, np.int8), f64(cmd, np.int8),
        f64(m, float), float(mu), float(mass), float(F), float(tau), bool(lag), M, cp, cf, z,
        rest,
    )  # fmt: skip
    return M, cp, cf, z, rest


def event_rows(M, cp, cf, body, cmd, m, z, rest, settle_h, y0, mu_static, absF, zero_tol):
    """Compiled ``_Solver._event_rows`` (which see): (M, C, active, strict, cf, y0 - z,
    at_zero), or None where the compiled path is off or the arrays are not the solver's
    C-contiguous float (n, 5, 5) / (n, 5) ones (the summation order depends on it)."""
    if not compiled_walk.ENABLED:
        return None
    floats = (M, cp, cf, z, y0)
    if not all(a.dtype == np.float64 and a.flags.c_contiguous for a in floats):
        return None
    if M.shape[1:] != (D, D) or any(a.shape[1:] != (D,) for a in (cp, cf, z, y0)):
        return None
    n = M.shape[0]
    M2 = np.empty_like(M)
    C = np.empty((n, _NEV, D))
    active = np.empty((n, _NEV), bool)
    strict = np.empty((n, _NEV), bool)
    cf2, y0r = np.empty_like(cf), np.empty_like(y0)
    at_zero = np.empty((n, _NEV), bool)
    _event_rows_kernel(
        M, cp, cf, np.ascontiguousarray(body, np.int8), np.ascontiguousarray(cmd, np.int8),
        np.ascontiguousarray(m, float), z, np.ascontiguousarray(rest, bool),
        np.ascontiguousarray(settle_h, bool), y0, float(mu_static), float(absF),
        float(zero_tol), M2, C, active, strict, cf2, y0r, at_zero,
    )  # fmt: skip
    return M2, C, active, strict, cf2, y0r, at_zero


def warm() -> None:
    """Compiles (or loads from the cache) the kernels, on one pair."""
    ones = np.ones(1)
    for lag in (False, True):
        system(ones, ones, ones * 0, np.ones(1, np.int8), np.zeros(1, np.int8), ones, 0.7, 1.0,
               9.81, 0.05, lag)  # fmt: skip
    one = np.ones((1, D))
    M = np.zeros((1, D, D))
    flag = np.zeros(1, bool)
    event_rows(M, one, one, np.ones(1, np.int8), np.zeros(1, np.int8), np.zeros(1), one * 0,
               flag, flag, one, 1.0, 1.0, 1e-12)  # fmt: skip
