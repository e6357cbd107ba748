"""Small dense matrices batched over a leading axis: products, the matrix exponential,
balancing and a bound on the eigenvalue moduli.

Every function takes a stack of ``n`` matrices ``(n, d, d)`` (``d`` about 5: one linear
mode of the 1-D model per gain pair) and works on all of them at once; nothing here knows
what the states mean. :mod:`slipmj.onedim.event_walk` propagates states with these.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from itertools import combinations

import numpy as np

#: Degree of the Taylor polynomial of expm on a matrix scaled to 1-norm <= 1 (remainder
#: below e / 19! ~ 2e-17 of the result).
EXPM_DEGREE = 18
#: The Taylor polynomial is evaluated in powers of A^EXPM_BLOCK (Paterson-Stockmeyer):
#: 3 products for A^2..A^4 and 4 for the Horner steps in A^4, instead of 18.
EXPM_BLOCK = 4


def matvec(A: np.ndarray, y: np.ndarray) -> np.ndarray:
    """``A[i] @ y[i]`` for each i: A (n, r, d), y (n, d) -> (n, r).

    (einsum: about twice as fast as ``matmul(A, y[..., None])`` for such small matrices.)
    """
    return np.einsum("nij,nj->ni", A, y)


def expm(A: np.ndarray) -> np.ndarray:
    """``exp(A[i])`` for each matrix of ``A`` (n, d, d): scaling and squaring of a Taylor
    polynomial.

    Each matrix is scaled by ``2^-q`` to 1-norm <= 1, its Taylor polynomial of degree
    :data:`EXPM_DEGREE` evaluated by Paterson-Stockmeyer (7 matrix products), and the
    result squared ``q`` times; ``q`` is chosen per matrix, so a batch of mixed norms
    costs each matrix only its own squarings. Accurate to a few ulp times the condition
    of the squaring for the matrices met here (eigenvalue moduli times the step <= 2).
    """
    d = A.shape[-1]
    norm = np.abs(A).sum(axis=1).max(axis=1)  # 1-norm
    with np.errstate(divide="ignore"):
        q = np.where(norm > 1.0, np.ceil(np.log2(np.maximum(norm, 1e-300))), 0.0)
    q = q.astype(int)
    As = A * np.exp2(-q)[:, None, None]
    eye = np.broadcast_to(np.eye(d), A.shape)
    powers = [eye, As]
    for _ in range(2, EXPM_BLOCK + 1):
        powers.append(
            np.matmul(powers[-1], As)
            if len(powers) % 2
            else np.matmul(powers[len(powers) // 2], powers[len(powers) // 2])
        )
    coef = [1.0 / math.factorial(j) for j in range(EXPM_DEGREE + 1)]
    top = powers[EXPM_BLOCK]

    def block(k):  # sum_i coef[4k + i] A^i, i < 4 (fewer at the top)
        out = coef[EXPM_BLOCK * k] * eye
        for i in range(1, EXPM_BLOCK):
            j = EXPM_BLOCK * k + i
            if j <= EXPM_DEGREE:
                out = out + coef[j] * powers[i]
        return out

    k_top = EXPM_DEGREE // EXPM_BLOCK
    P = block(k_top)
    for k in range(k_top - 1, -1, -1):
        P = np.matmul(P, top) + block(k)
    for r in range(1, int(q.max(initial=0)) + 1):
        sel = np.flatnonzero(q >= r)
        P[sel] = np.matmul(P[sel], P[sel])
    return P


def balance(M: np.ndarray, states: Sequence[int], sweeps: int = 4) -> np.ndarray:
    """Diagonal scales ``s`` (n, d), powers of 2, with ``M * s_j / s_i`` balanced (Osborne).

    Only the rows and columns ``states`` are balanced (each row sum counts every column,
    the constant-input column included); the other scales stay 1. A row or column that is
    empty off the diagonal keeps its scale. Powers of 2 make the scaling exact: ``B =
    M s_j / s_i`` and ``y / s`` carry no round-off.
    """
    A = np.abs(M)
    s = np.ones(M.shape[:2])
    for _ in range(sweeps):
        for i in states:
            # off-diagonal column and row sums of |B| = |M| s_j / s_i at index i
            c = s[:, i] * np.einsum("nj,nj->n", A[:, :, i], 1.0 / s) - A[:, i, i]
            r = np.einsum("nj,nj->n", A[:, i, :], s) / s[:, i] - A[:, i, i]
            ok = (c > 0) & (r > 0)
            ratio = np.where(ok, r / np.where(ok, c, 1.0), 1.0)
            s[:, i] *= np.exp2(np.round(0.5 * np.log2(ratio)))
    return s


def principal_minor_sums(A: np.ndarray) -> list[np.ndarray]:
    """``E_k``, the sum of the k x k principal minors of each matrix of ``A`` (n, d, d), for
    k = 1..d: the characteristic polynomial is ``z^d - E_1 z^(d-1) + E_2 z^(d-2) - ...``."""
    d = A.shape[-1]
    sums = [np.trace(A, axis1=1, axis2=2)]
    if d >= 2:
        # 2 x 2 minors written out (summed in a fixed order, so the bound is reproducible)
        e2 = np.zeros(A.shape[0])
        for i, j in combinations(range(d), 2):
            e2 = e2 + A[:, i, i] * A[:, j, j]
            e2 = e2 - A[:, i, j] * A[:, j, i]
        sums.append(e2)
    for k in range(3, d):
        sums.append(
            sum(np.linalg.det(A[:, list(c)][:, :, list(c)]) for c in combinations(range(d), k))
        )
    if d >= 3:
        sums.append(np.linalg.det(A))
    return sums


def rate_bound(A: np.ndarray) -> np.ndarray:
    """The moduli of the eigenvalues of each matrix of ``A`` (n, d, d), to within a factor 2.

    Half Fujiwara's bound on the roots of the characteristic polynomial: ``max_k
    |E_k|^(1/k)`` with the last term halved first: every eigenvalue modulus is at most 2
    times the result, and the result at most ``d`` times the largest modulus.
    """
    sums = principal_minor_sums(A)
    d = len(sums)
    terms = []
    for k, e_k in enumerate(sums, start=1):
        e = np.abs(e_k) / 2.0 if k == d and k > 1 else np.abs(e_k)
        # sqrt and cbrt are correctly rounded where a general power is not
        terms.append(
            e if k == 1 else np.sqrt(e) if k == 2 else np.cbrt(e) if k == 3 else e ** (1.0 / k)
        )
    return np.maximum.reduce(terms)
