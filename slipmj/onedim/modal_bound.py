"""Certificates, from the eigenvalues, that a linear system has no event left: batched.

For ``z' = A z`` (n, k, k) with ``A = V diag(lam) V^-1`` each functional is a sum of modes,
``c . z(t) = sum_i alpha_i exp(lam_i t)`` with ``alpha_i = (c . V_i) (V^-1 z(0))_i``. Two
bounds then hold for every ``t >= 0`` (not only up to some step):

* **Decay**: with every ``Re lam_i <= 0``, ``|c . z(t)| <= sum_i |alpha_i|``; so
  ``g = c0 + c . z`` stays positive if ``c0`` exceeds that sum.
* **Dominance**: if the mode ``s`` of the largest real part is real and ``|alpha_s| >
  sum_(i != s) |alpha_i|``, then ``c . z(t)`` has the sign of ``alpha_s`` for good (the
  other modes shrink relative to it: ``exp((Re lam_i - lam_s) t) <= 1``).

:mod:`slipmj.onedim.event_walk` uses them to end a walk early: a PI body that creeps to its
rest point without stopping again would otherwise be walked in sub-steps of the fastest
mode to the end of the run. Each test keeps a margin for the round-off of the
eigen-decomposition (its condition number times a few ulp); a nearly defective ``V``
(critical damping) gets no certificate and is walked as before.
"""

from __future__ import annotations

import numpy as np

#: Relative margin of every bound, times the eigenvector matrix's condition number.
MARGIN = 1e-12
#: No certificate above this condition number of V (eigenvalues too close to tell apart).
MAX_CONDITION = 1e8


class Modes:
    """Eigen-decompositions of matrices ``A`` (n, k, k), made on demand per row
    (:meth:`ensure`) and kept for repeated tests.

    With ``block`` (k indices), the matrices are the ``block`` x ``block`` sub-matrices of
    ``A`` (n, d, d), cut out only for the rows decomposed (most rows of a walk never
    are)."""

    def __init__(self, A: np.ndarray, block=None):
        self.A = A
        self.block = None if block is None else np.asarray(block)
        n = A.shape[0]
        k = A.shape[1] if block is None else len(block)
        self.ready = np.zeros(n, bool)
        self.lam = np.zeros((n, k), complex)
        self.V = np.zeros((n, k, k), complex)
        self.Vinv = np.zeros((n, k, k), complex)
        self.usable = np.zeros(n, bool)
        self.slack = np.full(n, np.inf)
        self.top = np.zeros(n, np.int64)
        self.top_real = np.zeros(n, bool)
        self.decaying = np.zeros(n, bool)

    def ensure(self, rows: np.ndarray) -> None:
        """Decomposes the matrices of ``rows`` not decomposed yet."""
        rows = rows[~self.ready[rows]]
        if rows.size == 0:
            return
        self.ready[rows] = True
        A = self.A[rows]
        if self.block is not None:
            A = A[:, self.block][:, :, self.block]
        ok = np.isfinite(A).all(axis=(1, 2))
        rows, A = rows[ok], A[ok]
        if rows.size == 0:
            return
        lam, V = np.linalg.eig(A)
        with np.errstate(all="ignore"):
            cond = np.linalg.cond(V)
        usable = np.isfinite(cond) & (cond < MAX_CONDITION)
        rows, lam, V, cond = rows[usable], lam[usable], V[usable], cond[usable]
        if rows.size == 0:
            return
        self.lam[rows], self.V[rows] = lam, V
        self.Vinv[rows] = np.linalg.inv(V)
        self.usable[rows] = True
        self.slack[rows] = MARGIN * cond
        # the mode of the largest real part; dominance needs it real and alone there
        top = np.argmax(lam.real, axis=1)
        lam_top = lam[np.arange(rows.size), top]
        alone = np.sum(lam.real >= lam_top.real[:, None], axis=1) == 1
        self.top[rows] = top
        self.top_real[rows] = (lam_top.imag == 0) & alone
        self.decaying[rows] = lam.real.max(axis=1) <= 0

    def amplitudes(self, rows: np.ndarray, c: np.ndarray, z: np.ndarray) -> np.ndarray:
        """``alpha`` (len(rows), k) of the functionals ``c`` (len(rows), k) at states ``z``
        (rows made ready by :meth:`ensure`; others give 0 and no certificate)."""
        a = np.einsum("rij,rj->ri", self.Vinv[rows], z)
        return np.einsum("ri,rij->rj", c, self.V[rows]) * a

    def stays_positive(self, rows, c, c0, z) -> np.ndarray:
        """``c0 + c . z(t) > 0`` for all t >= 0, certified (bool (len(rows),))."""
        alpha = self.amplitudes(rows, c, z)
        size = np.abs(alpha).sum(axis=1)
        with np.errstate(invalid="ignore"):  # 0 * inf for rows without modes: no certificate
            room = c0 - size * (1 + self.slack[rows])
        decay = self.decaying[rows] & (room > 0)
        return self.usable[rows] & (decay | ((c0 >= 0) & self._dominant(rows, alpha, +1)))

    def keeps_sign(self, rows, c, z) -> np.ndarray:
        """``c . z(t)`` never changes sign for t >= 0, certified (bool (len(rows),))."""
        alpha = self.amplitudes(rows, c, z)
        zero = np.abs(alpha).sum(axis=1) == 0
        return self.usable[rows] & (zero | self._dominant(rows, alpha, 0))

    def _dominant(self, rows, alpha, sign) -> np.ndarray:
        """The top mode outweighs the others (and has ``sign``, unless 0)."""
        r = np.arange(rows.size)
        top = alpha[r, self.top[rows]]
        rest = np.abs(alpha).sum(axis=1) - np.abs(top)
        lead = top.real if sign > 0 else np.abs(top.real)
        size = np.abs(alpha).sum(axis=1)
        with np.errstate(invalid="ignore"):  # 0 * inf for rows without modes: no certificate
            return self.top_real[rows] & (lead - rest > 2 * self.slack[rows] * size)
