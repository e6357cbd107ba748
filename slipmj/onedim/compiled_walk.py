"""Compiled twins of the event walker's hot loops (numba; the optional extra ``fast``).

:mod:`slipmj.onedim.event_walk` advances thousands of small systems at once with NumPy,
and most of its time is NumPy's cost per call, not arithmetic: a sub-step of a 5 x 5
system is some 65 multiplications, but the batched loop runs until the slowest system of
the batch is done, over ever fewer rows, and every root refinement runs its Newton loop
until the slowest root converges. Here the same steps run one system at a time, compiled:

* :func:`expm`: the matrix exponential of :func:`slipmj.onedim.batched_linalg.expm`
  (scaling and squaring, degree-18 Taylor by Paterson-Stockmeyer), per matrix;
* :func:`setup`: the set-up of :func:`slipmj.onedim.event_walk.walk` (sub-steps, the
  balanced ``B h`` and its exponential, the rows of the events, their slopes, the force
  and its slope, their values at the start);
* :func:`walk_rows`: the sub-step loop of :func:`slipmj.onedim.event_walk._walk_on` and
  the refinement of :func:`slipmj.onedim.event_walk._refine` (Taylor polynomial,
  bisection, safeguarded Newton and nudges of
  :func:`slipmj.onedim.taylor_roots.crossing`), per system, up to the sub-step where the
  NumPy walker would ask its tail certificate (NumPy, eigen-decompositions), which the
  caller then asks;
* :func:`balance`, :func:`rate_bound` and :func:`sign_after`: twins of the solver's
  per-segment NumPy work (balancing, the eigenvalue bound, the first non-zero derivative
  of an event function), with einsum's summation order (:func:`_dot_pairs`), so the same
  bits (the bound to an ulp: its determinant by cofactors).

The kernels are compiled for :data:`D` = 5 states (the 1-D model's); smaller systems are
padded with zeros (:func:`pad`).

Same algorithm, same decisions, step for step; only the order of the additions inside a
dot product may differ from NumPy's (BLAS sums in its own order), and the state at an
event is the Taylor polynomial by Horner (NumPy: the sum of ``sigma ** j`` terms), so
results agree to round-off, not bit for bit: ``tests/onedim/test_compiled_walk.py`` checks both
paths against each other. Without numba, or with ``SLIPMJ_COMPILED=0`` in the
environment, :data:`ENABLED` is False and the walker uses NumPy only.

The compiled code is cached on disk (numba's ``cache=True``: ``__pycache__`` beside this
file, or numba's user-wide cache directory where that is not writable, or
``NUMBA_CACHE_DIR``), so only the first process compiles (some seconds, see
docs/piecewise-exact.md); where no cache location is writable at all, every process
compiles on its first call.
"""

from __future__ import annotations

import math
import os
from types import ModuleType

import numpy as np

from slipmj.onedim.batched_linalg import EXPM_BLOCK, EXPM_DEGREE
from slipmj.onedim.taylor_roots import BISECTIONS, MAX_NEWTON_STEPS, NUDGES

numba: ModuleType | None
try:  # optional: the NumPy walker is the fallback and the reference
    import numba
except ImportError:  # pragma: no cover - depends on the environment
    numba = None

#: The compiled path is used (numba is importable and SLIPMJ_COMPILED is not "0").
ENABLED = numba is not None and os.environ.get("SLIPMJ_COMPILED", "1") != "0"

_EPS = float(np.finfo(float).eps)
#: The state dimension the kernels are compiled for: the 1-D model's (x, v, h, f_n, 1). A
#: constant, so that the compiler unrolls the 5 x 5 products (measured: about twice as
#: fast as loops of a run-time length); smaller systems are padded with zeros, which
#: changes no sum (see :func:`pad`).
D = 5


def _jit(fn):
    """numba.njit with NumPy's float semantics (x / 0 is inf or nan, as in the NumPy
    walker, not an exception) and an on-disk cache where one can be written."""
    if numba is None:
        return fn
    try:
        return numba.njit(cache=True, error_model="numpy")(fn)
    except RuntimeError:  # no writable cache location: compile in each process instead
        return numba.njit(error_model="numpy")(fn)


# -- linear algebra (twins of slipmj.onedim.batched_linalg) ---------------------------------


@_jit
def _matmul_into(A, B, out):
    """out = A B (D x D; out not A or B): each entry summed from 0.0 in the order of k, as
    a loop over k would, with a row of B at a time (which the compiler vectorises)."""
    for i in range(D):
        r0 = r1 = r2 = r3 = r4 = 0.0
        for k in range(D):
            x = A[i, k]
            r0 += x * B[k, 0]
            r1 += x * B[k, 1]
            r2 += x * B[k, 2]
            r3 += x * B[k, 3]
            r4 += x * B[k, 4]
        out[i, 0] = r0
        out[i, 1] = r1
        out[i, 2] = r2
        out[i, 3] = r3
        out[i, 4] = r4


@_jit
def _add_block(k, coef, powers, out):
    """out += sum_i coef[4k + i] A^i, i < 4 (fewer at the top), in batched_linalg's order
    (A^0 the identity: coef[4k] or 0, the products NumPy forms with it)."""
    d = D
    for r in range(d):
        for c in range(d):
            blk = coef[EXPM_BLOCK * k] if r == c else 0.0
            for i in range(1, EXPM_BLOCK):
                j = EXPM_BLOCK * k + i
                if j <= EXPM_DEGREE:
                    blk = blk + coef[j] * powers[i, r, c]
            out[r, c] += blk


@_jit
def _expm_one(A, coef, powers, P, tmp):
    """exp(A) into P; powers (EXPM_BLOCK + 1, D, D) and tmp (D, D) are scratch (P and tmp
    take turns as the product's target: no copies)."""
    d = D
    norm = 0.0  # the 1-norm
    for j in range(d):
        col = 0.0
        for i in range(d):
            col += abs(A[i, j])
        norm = max(norm, col)
    q = int(math.ceil(math.log2(norm))) if norm > 1.0 else 0
    scale = 2.0**-q
    for i in range(d):
        for j in range(d):
            powers[1, i, j] = A[i, j] * scale
    # A^2 = A A, A^3 = A^2 A, A^4 = A^2 A^2: the order of batched_linalg.expm
    for p in range(2, EXPM_BLOCK + 1):
        if p % 2:
            _matmul_into(powers[p - 1], powers[1], powers[p])
        else:
            _matmul_into(powers[p // 2], powers[p // 2], powers[p])
    k_top = EXPM_DEGREE // EXPM_BLOCK
    cur, other = P, tmp
    cur[:, :] = 0.0
    _add_block(k_top, coef, powers, cur)
    for k in range(k_top - 1, -1, -1):  # Horner in A^4
        _matmul_into(cur, powers[EXPM_BLOCK], other)
        cur, other = other, cur
        _add_block(k, coef, powers, cur)
    for _ in range(q):
        _matmul_into(cur, cur, other)
        cur, other = other, cur
    if (k_top + q) % 2:  # the result is in tmp
        P[:, :] = tmp


@_jit
def _expm_many(A, coef, out):
    d = D
    powers = np.empty((EXPM_BLOCK + 1, d, d))
    tmp = np.empty((d, d))
    for r in range(A.shape[0]):
        _expm_one(A[r], coef, powers, out[r], tmp)


_COEF = np.array([1.0 / math.factorial(j) for j in range(EXPM_DEGREE + 1)])


def pad(a: np.ndarray, axes) -> np.ndarray:
    """``a`` with its ``axes`` (the state axes, length d <= D) padded with zeros to D,
    float and C-contiguous. A padded state stays 0 and adds exact zeros to every sum, so a
    padded system gives the same numbers as the system itself."""
    a = np.asarray(a)
    if all(a.shape[ax] == D for ax in axes):
        return np.ascontiguousarray(a, dtype=a.dtype if a.dtype == bool else float)
    width = [(0, D - a.shape[ax]) if ax in axes else (0, 0) for ax in range(a.ndim)]
    return np.pad(a.astype(a.dtype if a.dtype == bool else float), width)


def expm(A: np.ndarray) -> np.ndarray:
    """``exp(A[i])`` for each matrix of ``A`` (n, d, d), d <= :data:`D`, compiled; the
    algorithm of :func:`slipmj.onedim.batched_linalg.expm` (which see), one matrix at a
    time."""
    d = A.shape[-1]
    Ap = pad(A, (1, 2))
    out = np.empty_like(Ap)
    _expm_many(Ap, _COEF, out)
    return out[:, :d, :d]


# -- balancing and the eigenvalue bound (twins of batched_linalg.balance, rate_bound) ----


@_jit
def _dot_pairs(a0, a1, a2, a3, a4, b0, b1, b2, b3, b4):
    """a . b over 5 terms in the order of numpy.einsum on contiguous operands (two lanes,
    even and odd terms, then summed, into an output that starts at 0: a sum of -0 terms
    is +0), so that a twin gives einsum's bits, not only its value to round-off."""
    return (((a0 * b0 + a2 * b2) + a4 * b4) + (a1 * b1 + a3 * b3)) + 0.0


@_jit
def _round_half_even(x):
    """numpy.round of a float to an integer value (ties to even)."""
    r = math.floor(x + 0.5)
    if r - x == 0.5 and r % 2.0 != 0.0:
        r -= 1.0
    return r


@_jit
def _half_log2_rounded(x):
    """numpy.round(0.5 * numpy.log2(x)) for x > 0, without the logarithm where the answer
    does not hang on its last bit: with x = f 2^p (f in [0.5, 1)), 0.5 log2 x lies in
    [(p - 1) / 2, p / 2), which holds one integer, p // 2; only near the ties, x = 2^odd,
    is the rounded logarithm asked (within 1e-12 relative: far wider than its error)."""
    if not (x < math.inf) or x <= 0.0:
        return _round_half_even(0.5 * math.log2(x))
    if 0.5 * (1 + 1e-12) < x < 2.0 * (1 - 1e-12):
        return 0.0  # (p = 0 or 1), the common case once balanced, without frexp
    f, p = math.frexp(x)
    # the ties: 2^(p - 1) with p - 1 odd (f = 0.5) or 2^p with p odd (f -> 1)
    if (p % 2 == 0 and f < 0.5 * (1 + 1e-12)) or (p % 2 == 1 and f > 1 - 1e-12):
        return _round_half_even(0.5 * math.log2(x))
    return float(p // 2)


@_jit
def _balance_rows(M, states, sweeps, s):
    """batched_linalg.balance per matrix, into s (n, D): the same sweeps, sums and
    roundings (the column sum strided, so einsum sums it in index order; the row sum in
    einsum's order for contiguous operands, :func:`_dot_pairs`)."""
    n = M.shape[0]
    d = D
    A = np.empty((d, d))
    inv = np.empty(d)
    for r in range(n):
        for i in range(d):
            s[r, i] = 1.0
            for j in range(d):
                A[i, j] = abs(M[r, i, j])
            inv[i] = 1.0
        for _ in range(sweeps):
            for i in states:  # (inv = 1 / s, kept up to date: the same numbers)
                col = 0.0
                for j in range(d):
                    col += A[j, i] * inv[j]
                c = s[r, i] * col - A[i, i]
                row = _dot_pairs(A[i, 0], A[i, 1], A[i, 2], A[i, 3], A[i, 4],
                                 s[r, 0], s[r, 1], s[r, 2], s[r, 3], s[r, 4])  # fmt: skip
                rr = row / s[r, i] - A[i, i]
                if c > 0 and rr > 0:
                    k = _half_log2_rounded(rr / c)
                    if k == 0.0:
                        continue  # balanced already: s stays
                    if abs(k) < 2048:
                        s[r, i] = math.ldexp(s[r, i], int(k))  # exact: s times 2^k
                    else:  # an overflowing ratio: inf or 0, as NumPy's exp2
                        s[r, i] *= 2.0**k
                    inv[i] = 1.0 / s[r, i]


def balance(M: np.ndarray, states, sweeps: int = 4) -> np.ndarray:
    """Compiled :func:`slipmj.onedim.batched_linalg.balance` for (n, D, D) stacks: the same
    scales (powers of 2)."""
    if M.shape[1:] != (D, D):
        raise ValueError(f"balance: expected (n, {D}, {D}) matrices, got {M.shape}")
    s = np.empty(M.shape[:2])
    _balance_rows(np.ascontiguousarray(M, float), np.asarray(states, np.int64), sweeps, s)
    return s


@_jit
def _rate_rows3(A, out):
    """batched_linalg.rate_bound for 3 x 3 matrices: max(|E1|, |E2|^(1/2), (|E3| / 2)^(1/3))
    from the principal minor sums (E3 the determinant, by cofactors: not LAPACK's
    bits, so the bound may differ from the NumPy one by an ulp)."""
    for r in range(A.shape[0]):
        a = A[r]
        e1 = a[0, 0] + a[1, 1] + a[2, 2]
        e2 = 0.0
        for i in range(3):
            for j in range(i + 1, 3):
                e2 = e2 + a[i, i] * a[j, j]
                e2 = e2 - a[i, j] * a[j, i]
        e3 = (
            a[0, 0] * (a[1, 1] * a[2, 2] - a[1, 2] * a[2, 1])
            - a[0, 1] * (a[1, 0] * a[2, 2] - a[1, 2] * a[2, 0])
            + a[0, 2] * (a[1, 0] * a[2, 1] - a[1, 1] * a[2, 0])
        )
        t1, t2, t3 = abs(e1), math.sqrt(abs(e2)), np.cbrt(abs(e3) / 2.0)
        if t1 != t1 or t2 != t2 or t3 != t3:
            out[r] = math.nan  # as numpy.maximum: a NaN wins
        else:
            out[r] = max(t1, t2, t3)


def rate_bound(A: np.ndarray) -> np.ndarray:
    """Compiled :func:`slipmj.onedim.batched_linalg.rate_bound` for (n, 3, 3) stacks (the
    solver's (v, h, f_n) block); other sizes go to the NumPy one."""
    if A.shape[1:] != (3, 3):
        from slipmj.onedim.batched_linalg import rate_bound as numpy_rate_bound

        return numpy_rate_bound(A)
    out = np.empty(A.shape[0])
    _rate_rows3(np.ascontiguousarray(A, float), out)
    return out


@_jit
def _sign_after_rows(c, M, y, orders, zero_tol, sign):
    """piecewise_exact._Solver._sign_after per system, into sign: the same sums in
    einsum's order (:func:`_dot_pairs`), the same tests."""
    d = D
    z = np.empty(d)
    za = np.empty(d)
    zn = np.empty(d)
    zan = np.empty(d)
    for r in range(c.shape[0]):
        for j in range(d):
            z[j] = y[r, j]
            za[j] = abs(y[r, j])
        sign[r] = 0.0
        for _ in range(orders):
            for i in range(d):
                zn[i] = _dot_pairs(M[r, i, 0], M[r, i, 1], M[r, i, 2], M[r, i, 3], M[r, i, 4],
                                   z[0], z[1], z[2], z[3], z[4])  # fmt: skip
                zan[i] = _dot_pairs(abs(M[r, i, 0]), abs(M[r, i, 1]), abs(M[r, i, 2]),
                                    abs(M[r, i, 3]), abs(M[r, i, 4]),
                                    za[0], za[1], za[2], za[3], za[4])  # fmt: skip
            for j in range(d):
                z[j] = zn[j]
                za[j] = zan[j]
            dv = _dot_pairs(c[r, 0], c[r, 1], c[r, 2], c[r, 3], c[r, 4],
                            z[0], z[1], z[2], z[3], z[4])  # fmt: skip
            scale = _dot_pairs(abs(c[r, 0]), abs(c[r, 1]), abs(c[r, 2]), abs(c[r, 3]),
                               abs(c[r, 4]), za[0], za[1], za[2], za[3], za[4])  # fmt: skip
            if sign[r] == 0 and abs(dv) > zero_tol * scale:
                sign[r] = 1.0 if dv > 0 else -1.0


def sign_after(c, M, y, orders: int, zero_tol: float):
    """Compiled ``piecewise_exact._Solver._sign_after`` (which see) for C-contiguous
    (n, D) rows, (n, D, D) matrices and (n, D) states: the sign (-1, 0, +1) of the first
    derivative of ``c . y`` that is not 0 within ``zero_tol``, or None where the arrays
    are not of that layout (then NumPy, whose summation order depends on it)."""
    arrays = (c, M, y)
    if not all(a.flags.c_contiguous and a.dtype == np.float64 for a in arrays):
        return None
    if c.shape[1:] != (D,) or M.shape[1:] != (D, D) or y.shape[1:] != (D,):
        return None
    sign = np.empty(c.shape[0])
    _sign_after_rows(c, M, y, orders, zero_tol, sign)
    return sign


# -- polynomials (twins of slipmj.onedim.taylor_roots) ----------------------------------------


@_jit
def _horner(a, n, s):
    v = a[n - 1]
    for j in range(n - 2, -1, -1):
        v = v * s + a[j]
    return v


@_jit
def _positive(v, strict):
    return v >= 0 if strict else v > 0


@_jit
def _horner3(a, n, x0, x1, x2):
    """_horner at three points, the three chains side by side (each the same operations)."""
    v0 = v1 = v2 = a[n - 1]
    for j in range(n - 2, -1, -1):
        c = a[j]
        v0 = v0 * x0 + c
        v1 = v1 * x1 + c
        v2 = v2 * x2 + c
    return v0, v1, v2


@_jit
def _bisect(a, n, lo, hi, strict):
    """The BISECTIONS bisections of taylor_roots.crossing on a[:n], two at a time: the
    midpoint and both midpoints the next bisection could take (each 0.5 (lo + hi) of its
    own bracket, the number the sequential bisection forms) evaluated side by side, so
    the same brackets result bit for bit in half the Horner latency."""
    for _ in range(BISECTIONS // 2):
        mid = 0.5 * (lo + hi)
        left = 0.5 * (lo + mid)
        right = 0.5 * (mid + hi)
        v, v_left, v_right = _horner3(a, n, mid, left, right)
        if _positive(v, strict):
            lo, mid2, v2 = mid, right, v_right
        else:
            hi, mid2, v2 = mid, left, v_left
        if _positive(v2, strict):
            lo = mid2
        else:
            hi = mid2
    for _ in range(BISECTIONS % 2):
        mid = 0.5 * (lo + hi)
        if _positive(_horner(a, n, mid), strict):
            lo = mid
        else:
            hi = mid
    return lo, hi


@_jit
def _crossing(a, n, lo, hi, strict):
    """taylor_roots.crossing for one polynomial a[:n]: bisections, safeguarded Newton,
    then nudges onto the event side."""
    lo, hi = _bisect(a, n, lo, hi, strict)
    x = 0.5 * (lo + hi)
    noise = 0.0
    for j in range(n):
        noise += abs(a[j])
    noise *= 4 * _EPS
    v = 0.0
    d = 0.0
    for _ in range(MAX_NEWTON_STEPS):
        # horner_with_slope
        v = a[n - 1]
        d = 0.0
        for j in range(n - 2, -1, -1):
            d = d * x + v
            v = v * x + a[j]
        if _positive(v, strict):
            lo = max(lo, x)
        else:
            hi = min(hi, x)
        step = x - v / d
        inside = math.isfinite(step) and lo < step < hi
        xn = step if inside else 0.5 * (lo + hi)
        tiny = 2 * np.spacing(max(abs(xn), abs(hi)))
        if abs(xn - x) <= tiny or hi - lo <= tiny or abs(v) <= noise:
            break  # a converged root keeps the point it evaluated (v and d belong to it)
        x = xn
    if not _positive(v, strict):
        return x
    # Newton from the positive side stays there: step past the root
    push = 2 * abs(v / d) + 2 * np.spacing(abs(x))
    if not math.isfinite(push):
        push = hi - x
    for k in range(NUDGES):
        cand = min(x + push * 4.0**k, hi)
        if not _positive(_horner(a, n, cand), strict):
            return cand
    return hi


@_jit
def _fmax(a, b):
    """np.fmax: the larger, ignoring a NaN."""
    if a != a:
        return b
    if b != b:
        return a
    return a if a >= b else b


# -- the walk (twin of event_walk._walk_on and event_walk._refine) --------------------------


@_jit
def _taylor_into(Bh, r, yb, Y, Cb, cfb, P):
    """Y[j] = Bh[r] Y[j - 1] / j from Y[0] = yb[r]: the Taylor coefficients of the state
    over the sub-step (sigma in [0, 1]), each entry summed from 0.0 in the order of k and
    then divided by j, as taylor_roots.taylor does; and with them the coefficients of the
    event functions, P[e, j] = Y[j] . Cb[r, e], and of the force, P[E, j] = Y[j] . cfb[r]
    (summed from 0.0 in the order of i, as the separate loops did).

    The chain of 25 terms is latency-bound (a product, five sums and a division a term):
    the projections run in its shadow, and the matrix and the last coefficients are held
    in scalars (registers), so that stores to Y and P cannot force their reloads."""
    E = Cb.shape[1]
    b00, b01, b02, b03, b04 = Bh[r, 0, 0], Bh[r, 0, 1], Bh[r, 0, 2], Bh[r, 0, 3], Bh[r, 0, 4]
    b10, b11, b12, b13, b14 = Bh[r, 1, 0], Bh[r, 1, 1], Bh[r, 1, 2], Bh[r, 1, 3], Bh[r, 1, 4]
    b20, b21, b22, b23, b24 = Bh[r, 2, 0], Bh[r, 2, 1], Bh[r, 2, 2], Bh[r, 2, 3], Bh[r, 2, 4]
    b30, b31, b32, b33, b34 = Bh[r, 3, 0], Bh[r, 3, 1], Bh[r, 3, 2], Bh[r, 3, 3], Bh[r, 3, 4]
    b40, b41, b42, b43, b44 = Bh[r, 4, 0], Bh[r, 4, 1], Bh[r, 4, 2], Bh[r, 4, 3], Bh[r, 4, 4]
    f0, f1, f2, f3, f4 = cfb[r, 0], cfb[r, 1], cfb[r, 2], cfb[r, 3], cfb[r, 4]
    y0, y1, y2, y3, y4 = yb[r, 0], yb[r, 1], yb[r, 2], yb[r, 3], yb[r, 4]
    for j in range(Y.shape[0]):
        if j > 0:
            n0 = ((((0.0 + b00 * y0) + b01 * y1) + b02 * y2) + b03 * y3) + b04 * y4
            n1 = ((((0.0 + b10 * y0) + b11 * y1) + b12 * y2) + b13 * y3) + b14 * y4
            n2 = ((((0.0 + b20 * y0) + b21 * y1) + b22 * y2) + b23 * y3) + b24 * y4
            n3 = ((((0.0 + b30 * y0) + b31 * y1) + b32 * y2) + b33 * y3) + b34 * y4
            n4 = ((((0.0 + b40 * y0) + b41 * y1) + b42 * y2) + b43 * y3) + b44 * y4
            fj = float(j)
            y0, y1, y2, y3, y4 = n0 / fj, n1 / fj, n2 / fj, n3 / fj, n4 / fj
        Y[j, 0], Y[j, 1], Y[j, 2], Y[j, 3], Y[j, 4] = y0, y1, y2, y3, y4
        for e in range(E):
            P[e, j] = (
                (((0.0 + y0 * Cb[r, e, 0]) + y1 * Cb[r, e, 1]) + y2 * Cb[r, e, 2])
                + y3 * Cb[r, e, 3]
            ) + y4 * Cb[r, e, 4]
        P[E, j] = ((((0.0 + y0 * f0) + y1 * f1) + y2 * f2) + y3 * f3) + y4 * f4


@_jit
def _refine_row(r, Y, P, da, Bh, yb, Zp, Cb, cfb, active, strict, first_zero, monitor,
                step, h, s, fmax, ev, s_ev, y_out):  # fmt: skip
    """event_walk._refine for system r: the earliest event in its sub-step (True, with
    ev, s_ev, y_out set) or none (False); fmax takes the force's interior maximum.
    Y (terms, D), P (E + 1, terms) and da (terms,) are scratch."""
    terms = Y.shape[0]
    E = Cb.shape[1]
    # Taylor coefficients of y over the sub-step, sigma in [0, 1], and of the events
    _taylor_into(Bh, r, yb, Y, Cb, cfb, P)
    best = math.inf
    best_ev = -1
    for e in range(E):
        if not active[r, e]:
            continue
        st = strict[r, e]
        a = P[e]
        if first_zero[r, e] and step[r] == 0:
            a[0] = abs(a[0])
        g1 = _horner(a, terms, 1.0)
        cross = g1 < 0 if st else g1 <= 0
        root = math.inf
        if cross:
            root = _crossing(a, terms, 0.0, 1.0, st)
        if not cross and Zp[r, E + e] < 0:
            for j in range(terms - 1):
                da[j] = a[j + 1] * (j + 1)
        if not cross and Zp[r, E + e] < 0 and _horner(da, terms - 1, 1.0) > 0:
            # a dip: the minimum is the root of the derivative (negative at 0, positive at 1)
            for j in range(terms - 1):
                da[j] = -da[j]
            smin = _crossing(da, terms - 1, 0.0, 1.0, False)
            gmin = _horner(a, terms, smin)
            tol = 0.0
            if e == 0:
                for j in range(terms):
                    tol += abs(a[j])
                tol *= 8 * _EPS
            below = gmin < 0 if st else gmin <= tol
            hard = below and (gmin < 0 if st else gmin <= 0)
            if hard:
                root = _crossing(a, terms, 0.0, smin, st)
            elif below:
                root = smin  # a tangency within round-off: the event at the minimum
        if root < best:
            best = root
            best_ev = e
    hit = math.isfinite(best)
    sig_end = best if hit else 1.0
    # force maxima inside [0, sig_end] where f rose at the start
    if monitor[r] and Zp[r, 2 * E + 1] > 0:
        a = P[E]
        for j in range(terms - 1):
            da[j] = a[j + 1] * (j + 1)
        if _horner(da, terms - 1, sig_end) < 0:
            smax = _crossing(da, terms - 1, 0.0, sig_end, False)
            fmax[r] = _fmax(fmax[r], _horner(a, terms, smax))
    if not hit:
        return False
    # the state there, each component's polynomial by Horner in sigma (five chains side
    # by side; NumPy's walker sums sigma^j Y[j] with powers from pow(), which cost 26
    # calls of the library's pow a root: the two agree to round-off, not bit for bit)
    e0 = Y[terms - 1, 0]
    e1 = Y[terms - 1, 1]
    e2 = Y[terms - 1, 2]
    e3 = Y[terms - 1, 3]
    e4 = Y[terms - 1, 4]
    for j in range(terms - 2, -1, -1):
        e0 = e0 * best + Y[j, 0]
        e1 = e1 * best + Y[j, 1]
        e2 = e2 * best + Y[j, 2]
        e3 = e3 * best + Y[j, 3]
        e4 = e4 * best + Y[j, 4]
    y_out[r, 0], y_out[r, 1], y_out[r, 2] = e0 * s[r, 0], e1 * s[r, 1], e2 * s[r, 2]
    y_out[r, 3], y_out[r, 4] = e3 * s[r, 3], e4 * s[r, 4]
    f = ((((0.0 + e0 * cfb[r, 0]) + e1 * cfb[r, 1]) + e2 * cfb[r, 2]) + e3 * cfb[r, 3]) + e4 * cfb[
        r, 4
    ]
    s_ev[r] = (step[r] + best) * h[r]
    ev[r] = best_ev
    fmax[r] = _fmax(fmax[r], f)
    return True


@_jit
def walk_rows(rows, check, every, terms, Phi, Bh, Dall, Cb, cfb, active, strict, first_zero,
              monitor, K, h, L, s, yb, Zp, fmax, step, ev, s_ev, y_out):  # fmt: skip
    """Walks each system of ``rows`` from sub-step end to sub-step end, refining every
    candidate sub-step, until its event, its end K (then finished: y_out, s_ev = L) or
    its next tail check (``step == check``); updates the walk's arrays (those of
    event_walk._Walk) and ``check`` in place.

    The checks come where event_walk._walk_on asks them: ``every - 1`` sub-steps after
    the start or after a refined sub-step without an event, then every ``every``
    sub-steps (the caller adds those), so that both paths jump from the same states."""
    d = D
    E = Cb.shape[1]
    nz = Dall.shape[1]
    yn = np.empty(d)
    Zn = np.empty(nz)
    Y = np.empty((terms, d))
    P = np.empty((E + 1, terms))
    da = np.empty(terms)
    for r in rows:
        while step[r] < K[r] and step[r] != check[r]:
            for i in range(d):  # yn = Phi yb (indices, not views: no reference counting)
                acc = 0.0
                for j in range(d):
                    acc += Phi[r, i, j] * yb[r, j]
                yn[i] = acc
            for i in range(nz):  # Zn = Dall yn
                acc = 0.0
                for j in range(d):
                    acc += Dall[r, i, j] * yn[j]
                Zn[i] = acc
            cand = monitor[r] and Zp[r, 2 * E + 1] > 0 and Zn[2 * E + 1] < 0
            for e in range(E):
                if active[r, e]:
                    g = Zn[e]
                    crossed = (g < 0) if strict[r, e] else (g <= 0)
                    dipped = Zp[r, E + e] < 0 and Zn[E + e] > 0  # g' from - to +
                    cand = cand or crossed or dipped
            if cand and _refine_row(r, Y, P, da, Bh, yb, Zp, Cb, cfb, active, strict,
                                    first_zero, monitor, step, h, s, fmax, ev, s_ev,
                                    y_out):  # fmt: skip
                break
            # no event (or no candidate): on to the sub-step's end
            for i in range(d):
                yb[r, i] = yn[i]
            for i in range(nz):
                Zp[r, i] = Zn[i]
            step[r] += 1
            fmax[r] = _fmax(fmax[r], Zn[2 * E])
            if cand and every > 0:  # the NumPy walker starts a new round here
                check[r] = step[r] + every - 1
        if ev[r] < 0 and step[r] >= K[r]:
            for i in range(d):
                y_out[r, i] = yb[r, i] * s[r, i]
            s_ev[r] = L[r]


@_jit
def setup_rows(M, y0, L, C, active, at_zero, force, monitor, s, rate, theta, zero_tol, coef,
               K, h, Bh, Phi, Dall, Cb, cfb, yb, Z, first_zero):  # fmt: skip
    """The set-up of event_walk.walk, per system, into the given arrays: the sub-steps K
    and h, the balanced ``B h`` and ``expm(B h)``, the rows of the events, their slopes,
    f and f' (Dall), the balanced state and Dall . yb (functions that start at 0 and rise
    counted as positive and rising, a flat start given the sign of the curvature)."""
    n = M.shape[0]
    d = D
    E = C.shape[1]
    B = np.empty((d, d))
    By = np.empty(d)
    powers = np.empty((EXPM_BLOCK + 1, d, d))
    tmp = np.empty((d, d))
    tiny = np.finfo(np.float64).tiny
    for r in range(n):
        for i in range(d):
            for j in range(d):
                B[i, j] = M[r, i, j] * (s[r, j] / s[r, i])
        rho = max(rate[r], 1e-300)
        K[r] = max(1, int(math.ceil(L[r] * rho / theta - 1e-9)))
        h[r] = L[r] / K[r]
        for i in range(d):
            for j in range(d):
                Bh[r, i, j] = B[i, j] * h[r]
        _expm_one(Bh[r], coef, powers, Phi[r], tmp)
        for j in range(d):
            cfb[r, j] = force[r, j] * s[r, j]
            yb[r, j] = y0[r, j] / s[r, j]
            for e in range(E):
                Cb[r, e, j] = C[r, e, j] * s[r, j]
        for e in range(E):  # Dall: Cb, then Cb B, then cfb, then B^T cfb
            for j in range(d):
                Dall[r, e, j] = Cb[r, e, j]
                acc = 0.0
                for k in range(d):
                    acc += Cb[r, e, k] * B[k, j]
                Dall[r, E + e, j] = acc
        for j in range(d):
            Dall[r, 2 * E, j] = cfb[r, j]
            acc = 0.0
            for i in range(d):
                acc += B[i, j] * cfb[r, i]
            Dall[r, 2 * E + 1, j] = acc
        for i in range(2 * E + 2):
            acc = 0.0
            for j in range(d):
                acc += Dall[r, i, j] * yb[r, j]
            Z[r, i] = acc
        for i in range(d):  # B yb, for the curvature of a flat start
            acc = 0.0
            for j in range(d):
                acc += B[i, j] * yb[r, j]
            By[i] = acc
        for e in range(E):
            first_zero[r, e] = at_zero[r, e] and active[r, e]
            if first_zero[r, e]:
                Z[r, e] = abs(Z[r, e]) + 0.0
                Z[r, E + e] = abs(Z[r, E + e])
            elif active[r, e]:
                size = 0.0
                for j in range(d):
                    size += abs(Dall[r, E + e, j]) * abs(yb[r, j])
                if abs(Z[r, E + e]) <= zero_tol * size:
                    d2 = 0.0
                    for j in range(d):
                        d2 += Dall[r, E + e, j] * By[j]
                    Z[r, E + e] = -tiny if d2 < 0 else 0.0
        if monitor[r]:
            size = 0.0
            for j in range(d):
                size += abs(Dall[r, 2 * E + 1, j]) * abs(yb[r, j])
            if abs(Z[r, 2 * E + 1]) <= zero_tol * size:
                d2 = 0.0
                for j in range(d):
                    d2 += Dall[r, 2 * E + 1, j] * By[j]
                Z[r, 2 * E + 1] = tiny if d2 > 0 else 0.0


def setup(M, y0, L, C, active, at_zero, force, monitor, scale, rate, theta, zero_tol):
    """:func:`setup_rows` for all systems: returns K, h, Bh, Phi, Dall, Cb, cfb, yb, Z and
    first_zero (the arrays of event_walk._Walk)."""
    n, d, _ = M.shape
    E = C.shape[1]
    K = np.empty(n, np.int64)
    h = np.empty(n)
    Bh, Phi = np.empty((n, d, d)), np.empty((n, d, d))
    Dall, Cb = np.empty((n, 2 * E + 2, d)), np.empty((n, E, d))
    cfb, yb = np.empty((n, d)), np.empty((n, d))
    Z = np.empty((n, 2 * E + 2))
    first_zero = np.empty((n, E), bool)
    f64 = np.ascontiguousarray
    setup_rows(
        f64(M, float), f64(y0, float), f64(L, float), f64(C, float), f64(active, bool),
        f64(at_zero, bool), f64(force, float), f64(monitor, bool), f64(scale, float),
        f64(rate, float), float(theta), float(zero_tol), _COEF, K, h, Bh, Phi, Dall, Cb,
        cfb, yb, Z, first_zero,
    )  # fmt: skip
    return K, h, Bh, Phi, Dall, Cb, cfb, yb, Z, first_zero


def warm() -> None:
    """Compiles (or loads from the cache) every kernel of this module, on a tiny system
    (:func:`slipmj.onedim.compiled_modes.warm` does that module's)."""
    M = np.zeros((1, D, D))
    M[0, 0, 1] = 1.0
    y0 = np.zeros((1, D))
    y0[0, 1] = 1.0
    C = np.zeros((1, 1, D))
    C[0, 0, 1] = 1.0
    one = np.ones((1, 1), bool)
    K, h, Bh, Phi, Dall, Cb, cfb, yb, Z, first_zero = setup(
        M, y0, np.ones(1), C, one, ~one, y0, np.ones(1, bool), np.ones((1, D)), np.ones(1),
        1.0, 1e-12,
    )  # fmt: skip
    walk_rows(
        np.arange(1), np.full(1, -1), 0, 26, Phi, Bh, Dall, Cb, cfb, one, ~one, first_zero,
        np.ones(1, bool), K, h, np.ones(1), np.ones((1, D)), yb, Z, Z[:, 2].copy(),
        np.zeros(1, np.int64), np.full(1, -1), np.ones(1), y0.copy(),
    )  # fmt: skip
    expm(M)
    balance(M, (1, 2, 3))
    rate_bound(M[:, 1:4, 1:4])
    sign_after(y0, M, y0, 4, 1e-12)
