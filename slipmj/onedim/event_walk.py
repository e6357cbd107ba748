"""The event walker: advances linear systems ``y' = M y``, batched over a leading axis, to
the first root of any of their event functions.

Each of ``n`` systems has a state ``y`` (d,), a matrix ``M`` (d, d), a time limit ``L`` and
``E`` event functions ``g_e = C_e . y``, each positive while the system's mode lasts (an
event is ``g_e <= 0``, or ``g_e < 0`` where ``strict``), and one monitored functional
``f = force . y`` whose maximum on the way is returned. Nothing here knows what the states
or events mean: :mod:`slipmj.onedim.piecewise_exact` builds the systems of the 1-D model.

Root finding: the interval is cut into ``K`` sub-steps of ``h = L / K`` with ``rate h <=``
:data:`THETA` (``rate`` bounds the eigenvalue moduli of ``M`` to within a factor 2, so no
mode turns by more than two radians in a sub-step), and ``y`` is propagated exactly from
sub-step to sub-step with ``expm(B h)``, ``B`` the balanced ``M``. A root is bracketed
where ``g`` changes sign between sub-step ends, or where ``g'`` goes from negative to
positive (a minimum inside the sub-step) and ``g`` at that minimum is <= 0 (for event 0:
<= round-off, a tangency): a double root, or a dip below zero between two positive
samples, is not missed. Inside the sub-step ``y`` is a Taylor polynomial of
:data:`POLY_TERMS` terms (exact to round-off), and the root is refined on it
(:func:`slipmj.onedim.taylor_roots.crossing`) to about 1e-16 of the sub-step. Interior
maxima of ``f`` (where ``f'`` turns negative inside a sub-step) are located the same way.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slipmj.onedim import compiled_walk
from slipmj.onedim.batched_linalg import expm, matvec
from slipmj.onedim.taylor_roots import crossing, deriv, horner, taylor

#: Sub-step: rate h <= THETA, rate a bound on the eigenvalue moduli of the mode.
THETA = 1.0
#: Taylor terms of the state polynomial inside a sub-step, used to refine roots.
POLY_TERMS = 26
#: Event functions within this fraction of their scale count as 0 at an interval start.
ZERO_TOL = 1e-12
#: Sub-steps between the questions to ``tail`` (a certificate costs about one sub-step).
CHECK_EVERY = 16
#: The walking systems are gathered into compact arrays again when fewer than this
#: fraction of the gathered rows is still walking (gathering costs about one sub-step).
COMPACT = 0.7


def walk(
    M,
    y0,
    L,
    C,
    *,
    active,
    strict,
    at_zero,
    force,
    monitor,
    scale,
    rate,
    tail=None,
    check_every=CHECK_EVERY,
):
    """Advances every system through ``y' = M y`` for up to ``L`` seconds, to its first event.

    Args:
      M: (n, d, d) the systems; y0: (n, d) their states at the start; L: (n,) s.
      C: (n, E, d) the event functions' rows, ``g_e = C[:, e] . y``.
      active: (n, E) bool, the events watched; strict: (n, E) bool, the event is ``g < 0``
        (else ``g <= 0``).
      at_zero: (n, E) bool, functions that are 0 at the start and rise (the caller has
        decided so from their derivatives): counted as positive and rising.
      force: (n, d) the monitored functional ``f``; monitor: (n,) bool, also find the
        maxima of ``f`` inside sub-steps (else only at sub-step ends and events).
      scale: (n, d) diagonal balancing scales, powers of 2 (``B = M s_j / s_i``).
      rate: (n,) a bound on ``M``'s eigenvalue moduli within a factor 2, 1/s.
      tail: optional ``tail(rows, y) -> bool (len(rows),)``, asked every ``check_every``
        sub-steps about the systems still walking (``rows`` into the n systems, ``y``
        their states): True certifies that no event comes and ``f`` is monotone from
        there to ``L`` (for any time, e.g. :mod:`slipmj.onedim.modal_bound`); those
        systems jump to ``L`` with one exact ``expm(M (L - t))``.

    Returns (event number or -1, time advanced (s), state there, max of ``f`` on the way).
    """
    na = L.size
    s = scale
    E = C.shape[1]
    d = M.shape[-1]
    if compiled_walk.ENABLED and d <= compiled_walk.D:
        # the compiled kernels work on D states: pad (exactly: see compiled_walk.pad)
        pad = compiled_walk.pad
        M, y0, C, force = pad(M, (1, 2)), pad(y0, (1,)), pad(C, (2,)), pad(force, (1,))
        s = np.pad(s, ((0, 0), (0, compiled_walk.D - d)), constant_values=1.0)
        K, h, Bh, Phi, Dall, Cb, cfb, yb, Z, first_zero = compiled_walk.setup(
            M, y0, L, C, active, at_zero, force, monitor, s, rate, THETA, ZERO_TOL
        )
        w = _Walk(M=M, L=L, h=h, s=s, K=K, Bh=Bh, Phi=Phi, Dall=Dall, Cb=Cb, cfb=cfb,
                  force=force, active=active, strict=strict, monitor=monitor,
                  first_zero=first_zero, yb=yb, Zp=Z, fmax=Z[:, 2 * E].copy(),
                  step=np.zeros(na, dtype=np.int64), ev=np.full(na, -1), s_ev=L.copy(),
                  y_out=y0.copy())  # fmt: skip
        _walk_compiled(w, _unpadded(tail, d), check_every)
        return w.ev, np.where(w.ev >= 0, w.s_ev, L), w.y_out[:, :d], w.fmax
    B = M * (s[:, None, :] / s[:, :, None])
    rho = np.maximum(rate, 1e-300)
    K = np.maximum(1, np.ceil(L * rho / THETA - 1e-9)).astype(np.int64)
    h = L / K
    Bh = B * h[:, None, None]
    Phi = expm(Bh)
    Cb = C * s[:, None, :]
    dC = np.matmul(Cb, B)  # time derivatives of the event functions
    cfb = force * s
    dcf = matvec(np.swapaxes(B, 1, 2), cfb)  # f'
    # rows: events, their derivatives, f, f'
    Dall = np.concatenate((Cb, dC, cfb[:, None, :], dcf[:, None, :]), axis=1)
    yb = y0 / s
    Z = matvec(Dall, yb)
    # functions that start at 0 and rise (decided by the caller) count as positive and rising
    at_zero = at_zero & active
    Z[:, :E] = np.where(at_zero, np.abs(Z[:, :E]) + 0.0, Z[:, :E])
    Z[:, E : 2 * E] = np.where(at_zero, np.abs(Z[:, E : 2 * E]), Z[:, E : 2 * E])
    first_zero = at_zero.copy()
    # a slope that is 0 at the start takes the sign of the curvature, so that a dip of an
    # event function, or a maximum of f (in the 1-D model a lag charged with the command),
    # inside the first sub-step is still seen
    dz = Z[:, E : 2 * E]
    flat_e = (
        active
        & ~at_zero
        & (np.abs(dz) <= ZERO_TOL * np.einsum("ned,nd->ne", np.abs(dC), np.abs(yb)))
    )
    if flat_e.any():
        r, e = np.nonzero(flat_e)
        d2 = np.einsum("nd,nd->n", dC[r, e], matvec(B[r], yb[r]))
        Z[r, E + e] = np.where(d2 < 0, -np.finfo(float).tiny, 0.0)
    df = Z[:, 2 * E + 1]
    flat = monitor & (np.abs(df) <= ZERO_TOL * (np.abs(dcf) * np.abs(yb)).sum(axis=1))
    if flat.any():
        d2 = np.einsum("nd,nd->n", dcf[flat], matvec(B[flat], yb[flat]))
        Z[flat, 2 * E + 1] = np.where(d2 > 0, np.finfo(float).tiny, 0.0)

    w = _Walk(
        M=M,
        L=L,
        h=h,
        s=s,
        K=K,
        Bh=Bh,
        Phi=Phi,
        Dall=Dall,
        Cb=Cb,
        cfb=cfb,
        force=force,
        active=active,
        strict=strict,
        monitor=monitor,
        first_zero=first_zero,
        yb=yb,
        Zp=Z,
        fmax=Z[:, 2 * E].copy(),
        step=np.zeros(na, dtype=np.int64),
        ev=np.full(na, -1),
        s_ev=L.copy(),
        y_out=y0.copy(),
    )
    pending = np.arange(na)
    while pending.size:
        cur = pending
        cand_rows = _walk_on(w, cur, tail, check_every)
        w.finish(cur[w.step[cur] >= K[cur]])
        pending = np.array([], dtype=np.int64)
        if cand_rows.size:
            again = _refine(w, cand_rows)
            pending = again[w.step[again] < K[again]]
            w.finish(again[w.step[again] >= K[again]])
        w.first_zero &= (w.step == 0)[:, None]
    return w.ev, np.where(w.ev >= 0, w.s_ev, L), w.y_out, w.fmax


@dataclass
class _Walk:
    """The walk of ``n`` systems: what :func:`walk` set up (read only) and where each
    system is (updated in place by :func:`_walk_on` and :func:`_refine`); arrays over the
    n systems, in the balanced coordinates ``yb = y / s`` where said.

    Set up: M (n, d, d), L (n,) s, h (n,) the sub-step, s (n, d) the scales, K (n,) the
    sub-steps, Bh (n, d, d) the balanced M times h, Phi (n, d, d) = expm(Bh), Dall
    (n, 2E + 2, d) the rows of the events, their slopes, f and f' (balanced), Cb (n, E, d)
    the balanced event rows, cfb (n, d) the balanced force row, force (n, d) the force
    row, active / strict (n, E), monitor (n,).

    State: first_zero (n, E) the events that started at 0 (first sub-step only), yb
    (n, d) the balanced state at the current sub-step end, Zp (n, 2E + 2) Dall . yb there,
    fmax (n,) the largest force so far, step (n,) the sub-steps done; the results: ev
    (n,) the event (or -1), s_ev (n,) its time, y_out (n, d) the state there.
    """

    M: np.ndarray
    L: np.ndarray
    h: np.ndarray
    s: np.ndarray
    K: np.ndarray
    Bh: np.ndarray
    Phi: np.ndarray
    Dall: np.ndarray
    Cb: np.ndarray
    cfb: np.ndarray
    force: np.ndarray
    active: np.ndarray
    strict: np.ndarray
    monitor: np.ndarray
    first_zero: np.ndarray
    yb: np.ndarray
    Zp: np.ndarray
    fmax: np.ndarray
    step: np.ndarray
    ev: np.ndarray
    s_ev: np.ndarray
    y_out: np.ndarray

    @property
    def E(self) -> int:
        return self.Cb.shape[1]

    def finish(self, rows):
        """Systems ``rows`` reached L without an event."""
        self.y_out[rows] = self.yb[rows] * self.s[rows]
        self.s_ev[rows] = self.L[rows]


def _certified_end(w: _Walk, rows, rest, y, expm_of):
    """Where systems ``rows``, certified by the tail never to meet an event again, end:
    their state ``y`` (unscaled) carried over the ``rest`` of their interval (s) in one
    matrix exponential (``expm_of``: the walk's own, compiled or NumPy), and the applied
    force there (N), the last candidate for the maximum."""
    y_end = matvec(expm_of(w.M[rows] * rest[:, None, None]), y)
    return y_end, np.einsum("rd,rd->r", w.force[rows], y_end)


def _unpadded(tail, d):
    """``tail`` asked about the first ``d`` states of padded systems (None stays None)."""
    if tail is None:
        return None
    return lambda rows, y: tail(rows, y[:, :d])


def _walk_compiled(w: _Walk, tail, check_every):
    """The walk with the compiled loop (:func:`slipmj.onedim.compiled_walk.walk_rows`):
    each system is walked and refined on its own up to ``check_every`` sub-steps at a time;
    in between, the systems still walking are offered to ``tail`` (NumPy) as in
    :func:`_walk_on`, and the certified ones jump to their end."""
    rows = np.arange(w.L.size)
    # the sub-step at which each system is offered to tail next (-1: never)
    check = np.full(rows.size, check_every - 1 if tail is not None else -1, dtype=np.int64)
    every = check_every if tail is not None else 0
    while rows.size:
        compiled_walk.walk_rows(
            rows, check, every, POLY_TERMS, w.Phi, w.Bh, w.Dall, w.Cb, w.cfb, w.active,
            w.strict, w.first_zero, w.monitor, w.K, w.h, w.L, w.s, w.yb, w.Zp, w.fmax,
            w.step, w.ev, w.s_ev, w.y_out,
        )  # fmt: skip
        rows = rows[(w.ev[rows] < 0) & (w.step[rows] < w.K[rows])]
        if tail is None or rows.size == 0:
            break
        sure = tail(rows, w.yb[rows] * w.s[rows])
        g = rows[sure]
        if g.size:
            rest = w.L[g] - w.step[g] * w.h[g]
            y_end, f_end = _certified_end(w, g, rest, w.yb[g] * w.s[g], compiled_walk.expm)
            w.fmax[g] = np.fmax(w.fmax[g], f_end)
            w.yb[g] = y_end / w.s[g]
            w.step[g] = w.K[g]
            w.finish(g)
        rows = rows[~sure]
        check[rows] += check_every


def _walk_on(w: _Walk, cur, tail, check_every):
    """Steps the systems ``cur`` from sub-step end to sub-step end until each reaches a
    candidate sub-step (a sign change, a dip, or a maximum of f inside) or its end K;
    updates ``w.yb``, ``w.Zp``, ``w.step`` and ``w.fmax`` in place and returns the
    candidates' rows.

    The walking rows are held in compact copies (gathered once, not every sub-step); rows
    that stop walking stay in them, masked, until fewer than :data:`COMPACT` walk.
    """
    E, s, h, L = w.E, w.s, w.h, w.L
    cand_rows = []
    rows = cur
    it = 0
    while rows.size:
        wPhi, wD = w.Phi[rows], w.Dall[rows]
        wy, wZ, wstep, wf = w.yb[rows], w.Zp[rows], w.step[rows], w.fmax[rows]
        wact, wstrict, wmon, wK = w.active[rows], w.strict[rows], w.monitor[rows], w.K[rows]
        live = wstep < wK
        n_live = int(live.sum())
        while n_live >= COMPACT * rows.size and n_live:
            it += 1
            if tail is not None and it % check_every == 0:
                lv = np.flatnonzero(live)
                g = rows[lv]
                sure = tail(g, wy[lv] * s[g])
                if sure.any():
                    wc, gc = lv[sure], g[sure]
                    rest = L[gc] - wstep[wc] * h[gc]
                    y_end, f_end = _certified_end(w, gc, rest, wy[wc] * s[gc], expm)
                    wf[wc] = np.fmax(wf[wc], f_end)
                    wy[wc] = y_end / s[gc]
                    wstep[wc] = wK[wc]
                    live[wc] = False
                    n_live -= wc.size
                    continue
            yn = matvec(wPhi, wy)
            Zn = matvec(wD, yn)
            G1 = Zn[:, :E]
            cross = wact & np.where(wstrict, G1 < 0, G1 <= 0)
            dip = wact & (wZ[:, E : 2 * E] < 0) & (Zn[:, E : 2 * E] > 0) & ~cross
            peak = wmon & (wZ[:, 2 * E + 1] > 0) & (Zn[:, 2 * E + 1] < 0)
            cand = live & (cross.any(axis=1) | dip.any(axis=1) | peak)
            if cand.any():
                cand_rows.append(rows[cand])
                adv = live & ~cand
            else:
                adv = live
            # masked copies (not fancy assignments): the same values, without gathering
            np.copyto(wy, yn, where=adv[:, None])
            np.copyto(wZ, Zn, where=adv[:, None])
            wstep += adv
            np.copyto(wf, np.fmax(wf, Zn[:, 2 * E]), where=adv)
            live = adv & (wstep < wK)
            n_live = int(live.sum())
        w.yb[rows], w.Zp[rows], w.step[rows], w.fmax[rows] = wy, wZ, wstep, wf
        rows = rows[live]
    return np.concatenate(cand_rows) if cand_rows else np.array([], dtype=np.int64)


def _refine(w: _Walk, rows):
    """Locates the earliest event in each candidate sub-step (updating ev, s_ev, y_out and
    fmax in place); returns the rows that had none, stepped over it, to walk on."""
    E, yb, Zp, Cb, cfb, step, h, s = w.E, w.yb, w.Zp, w.Cb, w.cfb, w.step, w.h, w.s
    active, strict, first_zero, monitor, fmax = w.active, w.strict, w.first_zero, w.monitor, w.fmax
    Bh, Phi, Dall = w.Bh, w.Phi, w.Dall
    nr = rows.size
    # Taylor coefficients of y over the sub-step, in sigma = (t - t_k) / h in [0, 1]
    Y = taylor(Bh[rows], yb[rows], POLY_TERMS)
    best = np.full(nr, np.inf)
    best_ev = np.full(nr, -1)
    one = np.ones(nr)
    zero = np.zeros(nr)
    Z0 = Zp[rows]
    for e in range(E):
        act = active[rows, e]
        if not act.any():
            continue
        a = np.einsum("rjd,rd->rj", Y, Cb[rows, e])
        a[first_zero[rows, e], 0] = np.abs(a[first_zero[rows, e], 0])
        st = strict[rows, e]
        g1 = horner(a, one)
        cross = act & np.where(st, g1 < 0, g1 <= 0)
        root = np.full(nr, np.inf)
        if cross.any():
            r = crossing(a[cross], zero[cross], one[cross], st[cross])
            root[cross] = r
        da = deriv(a)
        dip = act & ~cross & (Z0[:, E + e] < 0) & (horner(da, one) > 0)
        if dip.any():
            # the minimum: root of the derivative (negative at 0, positive at 1)
            smin = crossing(-da[dip], zero[dip], one[dip], False)
            gmin = horner(a[dip], smin)
            tol = 8 * np.finfo(float).eps * np.abs(a[dip]).sum(axis=1) if e == 0 else 0.0
            below = np.where(st[dip], gmin < 0, gmin <= tol)
            r = np.full(smin.shape, np.inf)
            hard = below & np.where(st[dip], gmin < 0, gmin <= 0)
            if hard.any():
                sub = np.flatnonzero(dip)[hard]
                r[hard] = crossing(a[sub], zero[sub], smin[hard], st[sub])
            touch = below & ~hard  # a tangency within round-off: the event at the minimum
            r[touch] = smin[touch]
            root[dip] = r
        earlier = root < best
        best = np.where(earlier, root, best)
        best_ev = np.where(earlier, e, best_ev)
    hit = np.isfinite(best)
    sig_end = np.where(hit, best, 1.0)
    # force maxima inside [0, sig_end], on the monitored rows whose f rose at the start
    # (the force's polynomial only for those: MPI monitors none)
    rising = np.flatnonzero(monitor[rows] & (Z0[:, 2 * E + 1] > 0))
    if rising.size:
        fa = np.einsum("rjd,rd->rj", Y[rising], cfb[rows[rising]])
        dfa = deriv(fa)
        falls = horner(dfa, sig_end[rising]) < 0
        if falls.any():
            mon = rows[rising[falls]]
            smax = crossing(dfa[falls], zero[rising[falls]], sig_end[rising[falls]], False)
            fmax[mon] = np.fmax(fmax[mon], horner(fa[falls], smax))
    # events: state at the event
    hr = rows[hit]
    if hr.size:
        sig = best[hit]
        powers = sig[:, None] ** np.arange(POLY_TERMS)
        ye = np.einsum("rj,rjd->rd", powers, Y[hit])
        w.y_out[hr] = ye * s[hr]
        w.s_ev[hr] = (step[hr] + sig) * h[hr]
        w.ev[hr] = best_ev[hit]
        fmax[hr] = np.fmax(fmax[hr], np.einsum("rd,rd->r", ye, cfb[hr]))
    # no event after all: step over the sub-step and walk on
    go = rows[~hit]
    if go.size:
        yn = matvec(Phi[go], yb[go])
        yb[go] = yn
        Zp[go] = matvec(Dall[go], yn)
        step[go] += 1
        fmax[go] = np.fmax(fmax[go], Zp[go, 2 * E])
    return go
