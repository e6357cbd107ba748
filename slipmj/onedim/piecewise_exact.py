"""Exact piecewise solution of the 1-D model with actuator lag, sensor noise and disturbance.

Covers everything :mod:`slipmj.onedim.integrator` covers (PI and MPI; unity-gain lag
``T f_n' = u - f_n`` from either ``plant.lag_start``; band-limited noise held for
``noise_dt``; any constant disturbance), without a time step.

Between events the model is linear with a constant input. With the state

    y = (x, v, h, f_n, 1)     slip (m), velocity (m/s), controller integral (m),
                              applied force (N, lag only), and the constant 1

every mode is ``y' = M y`` for a 5 x 5 matrix ``M`` per gain pair, fixed by the body's
mode (sliding down, up, stuck), the command's form (``u = p = K_I h + K_P (v + w)``, a
held constant, or the clamp ``u = 0``) and the noise sample ``w`` held in that interval
(``h' = v + w`` grows linearly while the body is stuck). Each interval is solved with
the matrix exponential of ``M``; no eigen-decomposition is used, so repeated or complex
eigenvalues (critical damping, the lag's third pole) need no special case.

Events are roots of scalar functions ``g = c . y`` (each positive while its mode lasts):

=================  =============================================  ==================
event              g                                              then
=================  =============================================  ==================
stop               s v  (s = +1 sliding down, -1 up)              stick if mu_st f_n
                                                                  >= |m g + f_d|,
                                                                  else slide off
break-away         mu_st f_n - |m g + f_d|  (stuck; event if < 0) slide along m g + f_d
MPI peak           p'  (while tracking the PI output)             hold the peak
MPI release        peak - p  (while holding)                      track p again
clamp (PI)         p, or -p while clamped at 0                    u = 0, or u = p
MPI clamp          -p  (tracking a negative running maximum)      u = p
new noise sample   (interval boundary, k noise_dt)                w, p and u jump
=================  =============================================  ==================

Root finding, per interval and vectorised over all gain pairs, is
:func:`slipmj.onedim.event_walk.walk` (sub-steps of ``1 / rho`` propagated with the
matrix exponential of :mod:`slipmj.onedim.batched_linalg`, roots bracketed by sign
changes and dips and refined on the Taylor polynomial of the sub-step to round-off,
:mod:`slipmj.onedim.taylor_roots`). This module holds the modes: which matrix, which
event functions, and what happens at each event. A function that is 0 when its mode
starts (v after a break-away, peak - p after the peak) is decided by its first non-zero
derivative: it rises (the mode stands), stays 0 (the event is off) or falls (the event
is now).

While the body slides under ``u = p`` the state is taken relative to the mode's rest
point (v* = -w, h* = (m g + f_d) / (mu K_I), f_n* = (m g + f_d) / mu), so a velocity that
creeps towards 0 (over-damped PI) keeps its own relative precision and does not reach 0
through round-off of the large h.

The maximum normal force is the maximum of the applied force: at sub-step ends, at events,
at interior maxima of ``f_n`` (where ``f_n'`` turns negative inside a sub-step, PI) and
at the end. MPI's force never decreases, so once an MPI body sticks it stays stuck
(static friction only grows) and the rest of its run (the noise can still raise the
held peak) is summed over the remaining noise samples in closed form.

Same results as the integrator at a fine step (tests/test_piecewise_exact.py) and as
the closed form where both apply (to ~1e-12).
"""

from __future__ import annotations

import math

import numpy as np

from slipmj.core.budget import FLOAT, Estimate
from slipmj.core.controllers import MPI, Controller, builtin, gain_arrays
from slipmj.core.noise import BandLimitedWhiteNoise, sample_count
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RunResult
from slipmj.errors import InputError, SlipmjError
from slipmj.onedim import (
    batched_linalg,
    compiled_modes,
    compiled_walk,
    event_walk,
    modal_bound,
)
from slipmj.onedim.batched_linalg import expm, matvec

METHOD = "piecewise-exact"
#: Bumped when the solver's numbers change by round-off, so that stored results
#: (experiment chunks, robust member parts) are computed again, not mixed with new ones
#: (2: the compiled walker forms the state at an event by Horner, not with pow()).
NUMERICS = 2

# State layout.
X, V, H, FN, ONE = range(5)
_DIM = 5
# Command forms.
PI_POS, PI_NEG, TRACK_POS, TRACK_NEG, HOLD = range(5)
# Event slots: 0 the body (stop or break-away), 1 and 2 the command.
_NEV = 3

#: Event functions within this fraction of their scale count as 0 at an interval start.
_ZERO_TOL = event_walk.ZERO_TOL
#: Consecutive events at the same instant before the solver gives up (a logic error).
_MAX_ZERO_STEPS = 64
#: Gain pairs solved in one batch (measured: 10,000 pairs cost less per pair than 44,681).
CHUNK = 8192
#: Gain pairs x noise samples held at once in the closed-form finish of stuck MPI runs.
_BULK_CELLS = 2_000_000


class SolverError(SlipmjError, RuntimeError):
    """The event logic did not advance (should not happen; report it)."""


def applies(plant: Plant, ki=None) -> bool:
    """True where the model is linear between events: Coulomb friction, no viscous term
    (any lag, noise, disturbance and gains >= 0)."""
    return plant.is_coulomb


#: Rough cost, measured on the project's 2-core machine (full paper grid, MPI): seconds per
#: gain pair and interval between events (a noise sample, a stick, a peak), and the float
#: arrays held per gain pair.
_SECONDS_PER_PAIR_INTERVAL = 2e-6
_ARRAYS_PER_PAIR = 200


def estimate(
    n: int, plant: Plant = Plant(), duration: float = NOMINAL_DURATION, nt: int = 0
) -> Estimate:
    """Time and memory of :func:`solve` for ``n`` gain pairs and ``nt`` recorded times.

    Pessimistic about noise: every run is taken to live through every noise sample of
    ``duration`` (most MPI runs stop within 0.1 s and skip the rest in closed form).
    """
    samples = sample_count(plant.noise_dt, duration) if plant.noise_psd > 0 else 0
    intervals = 8 + samples
    seconds = n * intervals * _SECONDS_PER_PAIR_INTERVAL
    memory = FLOAT * (n * (_ARRAYS_PER_PAIR + 3 * nt) + samples)  # + the noise realisation
    what = (
        f"{n:,} simulation(s) (1-D piecewise-exact, up to {intervals:,} intervals each"
        f"{f', {samples:,} noise samples (noise_dt {plant.noise_dt:g} s)' if samples else ''}"
        f"{f', {nt:,} recorded samples' if nt else ''})"
    )
    return Estimate(what, seconds, memory)


# -- the solver ------------------------------------------------------------------------------


class _Solver:
    def __init__(self, controller, kp, ki, plant: Plant, duration: float, dense: bool):
        self.mpi = builtin(controller) == MPI
        self.kp, self.ki = kp, ki
        self.n = n = kp.size
        self.plant = plant
        self.T = float(duration)
        self.F = plant.driving_force
        self.absF = abs(self.F)
        self.sF = float(np.sign(self.F))
        self.lag = plant.tau > 0
        self.tau = plant.tau
        self.noisy = plant.noise_psd > 0
        if self.noisy:
            noise = BandLimitedWhiteNoise(plant.noise_psd, plant.noise_dt, duration, plant.seed)
            self.Ts = plant.noise_dt
            count = max(1, math.ceil(self.T / self.Ts - 1e-9))  # samples used in [0, T)
            self.w = noise.samples[:count].astype(float)
        else:
            self.Ts = math.inf
            self.w = np.zeros(1)
        self.dense = dense
        self.log: list[tuple] | None = [] if dense else None  # the segments, for series
        # per-pair state
        self.t = np.zeros(n)
        self.y = np.zeros((n, _DIM))
        self.y[:, V] = plant.v0
        self.y[:, ONE] = 1.0
        self.k = np.zeros(n, dtype=np.int64)
        self.m = np.zeros(n)  # MPI: running maximum of p (while tracking: updated at ends)
        self.body = np.ones(n, dtype=np.int8)
        self.cmd = np.zeros(n, dtype=np.int8)
        self.mnf = np.zeros(n)
        self.stop = np.full(n, np.nan)
        self.done = np.zeros(n, bool)
        self.zero_steps = np.zeros(n, dtype=np.int64)

    # -- per-mode linear system -------------------------------------------------------------

    def _system(self, idx, body, cmd, m):
        """M (na, 5, 5) and the functionals of p, u and the applied force f_n, (na, 5)."""
        pl = self.plant
        kp, ki = self.kp[idx], self.ki[idx]
        w = self.w[self.k[idx]]
        na = idx.size
        cp = np.zeros((na, _DIM))
        cp[:, V], cp[:, H], cp[:, ONE] = kp, ki, kp * w
        usep = (cmd == PI_POS) | (cmd == TRACK_POS)
        cu = np.where(usep[:, None], cp, 0.0)
        hold = cmd == HOLD
        cu[hold, ONE] = np.maximum(m[hold], 0.0)
        if self.lag:
            cf = np.zeros((na, _DIM))
            cf[:, FN] = 1.0
        else:
            cf = cu
        M = np.zeros((na, _DIM, _DIM))
        sliding = body != 0
        M[:, X, V] = sliding
        M[:, V, :] = (-(body * pl.mu / pl.mass))[:, None] * cf
        M[:, V, ONE] += self.F / pl.mass
        M[~sliding, V, :] = 0.0
        M[:, H, V] = 1.0
        M[:, H, ONE] = w
        if self.lag:
            M[:, FN, :] = cu / self.tau
            M[:, FN, FN] -= 1.0 / self.tau
        M[~sliding, :, V] = 0.0  # v = 0 while stuck
        return M, cp, cu, cf

    def _equilibrium(self, idx, body, cmd):
        """Rest point (v*, h*, f_n*) of a body sliding under u = p, else 0; (na, 5).

        b mu f* = m g + f_d; with K_I > 0: v* = -w, h* = f* / K_I; with K_I = 0 and K_P > 0:
        v* = f* / K_P - w and h drifts (h* = 0). x always drifts.
        """
        z = np.zeros((idx.size, _DIM))
        kp, ki = self.kp[idx], self.ki[idx]
        w = self.w[self.k[idx]]
        ok = (body != 0) & ((cmd == PI_POS) | (cmd == TRACK_POS)) & ((ki > 0) | (kp > 0))
        fstar = body * self.F / self.plant.mu
        with np.errstate(divide="ignore", invalid="ignore"):
            z[:, V] = np.where(ki > 0, -w, fstar / kp - w)
            z[:, H] = np.where(ki > 0, fstar / ki, 0.0)
        if self.lag:
            z[:, FN] = fstar
        z[~ok] = 0.0
        return z, ok

    def _p(self, idx, y=None):
        y = self.y[idx] if y is None else y
        return self.ki[idx] * y[:, H] + self.kp[idx] * (y[:, V] + self.w[self.k[idx]])

    def _force(self, idx, y=None):
        """Applied force now, with the stored modes."""
        y = self.y[idx] if y is None else y
        if self.lag:
            return y[:, FN].copy()
        _, _, cu, _ = self._system(idx, self.body[idx], self.cmd[idx], self.m[idx])
        return np.einsum("ij,ij->i", cu, y)

    @staticmethod
    def _sign_after(c, M, y, orders=4):
        """Sign of the first derivative of ``c . y`` (orders 1..4) that is not 0 (0 if none)."""
        if compiled_walk.ENABLED:
            sign = compiled_walk.sign_after(c, M, y, orders, _ZERO_TOL)
            if sign is not None:
                return sign
        sign = np.zeros(y.shape[0])
        z, za = y, np.abs(y)
        Ma, ca = np.abs(M), np.abs(c)
        for _ in range(orders):
            z, za = matvec(M, z), matvec(Ma, za)
            d = np.einsum("ij,ij->i", c, z)
            scale = np.einsum("ij,ij->i", ca, za)
            clear = (sign == 0) & (np.abs(d) > _ZERO_TOL * scale)
            sign = np.where(clear, np.sign(d), sign)
        return sign

    # -- mode decisions ------------------------------------------------------------------------

    def _decide_command(self, idx):
        """PI: u = p or clamped; MPI: track or hold, given self.m = running max incl. p now."""
        y = self.y[idx]
        p = self._p(idx, y)
        body = self.body[idx]
        if not self.mpi:
            cmd = np.where(p > 0, PI_POS, PI_NEG).astype(np.int8)
            edge = p == 0
            if edge.any():
                sub = idx[edge]
                M, cp, _, _ = self._system(sub, body[edge], np.full(sub.size, PI_POS), p[edge])
                up = self._sign_after(cp, M, y[edge]) > 0
                cmd[edge] = np.where(up, PI_POS, PI_NEG)
            self.cmd[idx] = cmd
            return
        m = np.maximum(self.m[idx], p)
        self.m[idx] = m
        at_max = p >= m
        cmd = np.full(idx.size, HOLD, dtype=np.int8)
        if at_max.any():
            sub = idx[at_max]
            trial = np.where(m[at_max] >= 0, TRACK_POS, TRACK_NEG).astype(np.int8)
            M, cp, _, _ = self._system(sub, body[at_max], trial, m[at_max])
            up = self._sign_after(cp, M, y[at_max]) > 0
            cmd[at_max] = np.where(up, trial, HOLD)
        self.cmd[idx] = cmd

    def _holds(self, idx):
        """Static friction holds the body at rest (with the stored command), (na,) bool."""
        return self.plant.mu_static * self._force(idx) >= self.absF

    def _settle_body(self, idx, t_now):
        """At v = 0 (a stop, a start from rest): stick if static friction holds, else slide."""
        self.y[idx, V] = 0.0
        holds = self._holds(idx) | (self.sF == 0)
        self.body[idx] = np.where(holds, 0, self.sF).astype(np.int8)
        self.stop[idx] = np.where(holds, t_now[idx] if np.ndim(t_now) else t_now, np.nan)

    def _redecide_tracking(self, idx):
        """MPI: after a change of the body's mode, p' changes: track or hold again."""
        if self.mpi and idx.size:
            tracking = (self.cmd[idx] == TRACK_POS) | (self.cmd[idx] == TRACK_NEG)
            self._decide_command(idx[tracking])

    # -- main loop ---------------------------------------------------------------------------

    def start(self):
        pl = self.plant
        idx = np.arange(self.n)
        p0 = self._p(idx)
        self.m[:] = p0
        if self.lag:
            self.y[:, FN] = 0.0 if pl.lag_start == "zero" else np.maximum(p0, 0.0)
        self._decide_command(idx)
        if pl.v0 == 0:
            self._settle_body(idx, 0.0)
            self._redecide_tracking(idx)
        self.mnf[:] = self._force(idx)

    def run(self):
        self.start()
        for _ in range(10_000_000):
            self._finish_settled()
            idx = np.flatnonzero(~self.done)
            if idx.size == 0:
                break
            self._segment(idx)
        return self

    def _segment_end(self, idx):
        if not self.noisy:
            return np.full(idx.size, self.T)
        end = (self.k[idx] + 1) * self.Ts
        last = (self.k[idx] + 1 >= self.w.size) | (end >= self.T - 1e-9 * self.Ts)
        return np.where(last, self.T, end)

    def _segment(self, idx):
        t0 = self.t[idx]
        t_end = self._segment_end(idx)
        L = np.maximum(t_end - t0, 0.0)
        body, cmd, m = self.body[idx], self.cmd[idx], self.m[idx]
        pl = self.plant
        modes = compiled_modes.system(
            self.kp[idx], self.ki[idx], self.w[self.k[idx]], body, cmd, m, pl.mu, pl.mass,
            self.F, self.tau, self.lag,
        )  # fmt: skip
        if modes is not None:  # the compiled twin of the two calls below
            M, cp, cf, z, rest = modes
        else:
            M, cp, _, cf = self._system(idx, body, cmd, m)
            # Coordinates relative to the equilibrium, where the mode has one: a velocity
            # creeping to 0 is then computed to its own relative precision, not to h's.
            z, rest = self._equilibrium(idx, body, cmd)
        y0 = self.y[idx]
        na = idx.size
        settle_h = rest & (self.ki[idx] > 0)
        args = (M, cp, cf, body, cmd, m, z, rest, settle_h, y0)
        rows = compiled_modes.event_rows(*args, self.plant.mu_static, self.absF, _ZERO_TOL)
        if rows is None:  # the NumPy path (no numba, or SLIPMJ_COMPILED=0)
            rows = self._event_rows(*args)
        M, C, active, strict, cf, y0, at_zero = rows
        monitor = np.zeros(na, bool) if self.mpi else np.ones(na, bool)
        now = np.full(na, -1)
        for e in range(_NEV - 1, -1, -1):
            zr = np.flatnonzero(at_zero[:, e])
            if zr.size:
                sign = self._sign_after(C[zr, e], M[zr], y0[zr])
                active[zr[sign == 0], e] = False
                now[zr[sign < 0]] = e
        go = (now < 0) & (L > 0)
        ev = np.where(now >= 0, now, -1)
        s = np.zeros(na)
        y1 = y0.copy()
        fmax = np.einsum("id,id->i", cf, y0)
        if go.any():
            # all of them, mostly: then the arrays themselves, not gathered copies (the
            # walk only reads them)
            g = slice(None) if go.all() else np.flatnonzero(go)
            Mg = M[g]
            # the compiled twins where the walk is compiled (the same scales; the rate to
            # an ulp, which moves no sub-step count K in practice: docs/piecewise-exact.md)
            linalg = compiled_walk if compiled_walk.ENABLED else batched_linalg
            scale = linalg.balance(Mg, (V, H, FN))
            scale[:, X] = scale[:, V]  # nothing depends on x
            Cg, active_g, cf_g = C[g], active[g], cf[g]
            ev[g], s[g], y1[g], fmax[g] = event_walk.walk(
                Mg,
                y0[g],
                L[g],
                Cg,
                active=active_g,
                strict=strict[g],
                at_zero=at_zero[g],
                force=cf_g,
                monitor=monitor[g],
                scale=scale,
                rate=linalg.rate_bound(Mg[:, V : FN + 1, V : FN + 1]),
                tail=self._tail(Mg, Cg, active_g, cf_g, rest[g] & (self.ki[idx[g]] > 0)),
            )

        moved = s > 0
        self.zero_steps[idx] = np.where(moved, 0, self.zero_steps[idx] + 1)
        if np.any(self.zero_steps[idx] > _MAX_ZERO_STEPS):
            bad = idx[self.zero_steps[idx] > _MAX_ZERO_STEPS][:3]
            raise SolverError(
                f"no progress at t = {self.t[bad]} for kp = {self.kp[bad]}, "
                f"ki = {self.ki[bad]} (modes {self.body[bad]}, {self.cmd[bad]})"
            )
        if self.log is not None:
            self.log.append((idx, t0, y0, M, cf, np.where(ev >= 0, s, L), z))
        hit = ev >= 0
        self.t[idx] = np.where(hit, t0 + s, t_end)
        self.y[idx] = y1 + z
        self.y[idx, ONE] = 1.0
        self.mnf[idx] = np.fmax(self.mnf[idx], fmax)
        if self.mpi:
            tracking = (cmd == TRACK_POS) | (cmd == TRACK_NEG)
            self.m[idx] = np.where(tracking, np.maximum(m, self._p(idx)), m)
        self._events(idx[hit], ev[hit], body[hit], cmd[hit])
        self._boundaries(idx[~hit])

    def _event_rows(self, M, cp, cf, body, cmd, m, z, rest, settle_h, y0):
        """A segment's event functionals and its system relative to the rest point ``z``.

        Returns M (with the rest point's offsets in its ``1`` column; exactly 0 for v', f_n'
        and, where ``settle_h``, h'), C (na, 3, 5) the event rows, active and strict (na,
        3), the force row cf, the state y0 - z, and at_zero (na, 3): the active functions
        that are 0 at the start (to :data:`_ZERO_TOL` of their scale).
        (:func:`slipmj.onedim.compiled_modes.event_rows` is its compiled twin.)
        """
        na = body.size
        C = np.zeros((na, _NEV, _DIM))
        active = np.zeros((na, _NEV), bool)
        strict = np.zeros((na, _NEV), bool)
        sliding = body != 0
        C[sliding, 0, V] = body[sliding]
        C[~sliding, 0, :] = self.plant.mu_static * cf[~sliding]
        C[~sliding, 0, ONE] -= self.absF
        strict[~sliding, 0] = True
        active[:, 0] = True
        pdot = np.einsum("ij,ijk->ik", cp, M)
        for form, row in ((PI_POS, cp), (PI_NEG, -cp), (TRACK_POS, pdot), (TRACK_NEG, pdot)):
            sel = cmd == form
            C[sel, 1] = row[sel]
            active[sel, 1] = True
        sel = cmd == HOLD
        C[sel, 1] = -cp[sel]
        C[sel, 1, ONE] += m[sel]
        active[sel, 1] = True
        sel = cmd == TRACK_NEG
        C[sel, 2] = -cp[sel]
        active[sel, 2] = True
        y0 = y0 - z
        M = M.copy()
        M[:, :, ONE] += matvec(M, z)
        # at the rest point v', f_n' (and h' if K_I > 0) vanish: exactly, not to round-off
        M[rest, V, ONE] = 0.0
        M[rest, FN, ONE] = 0.0
        M[settle_h, H, ONE] = 0.0
        C[:, :, ONE] += np.einsum("ied,id->ie", C, z)
        cf = cf.copy()
        cf[:, ONE] += np.einsum("id,id->i", cf, z)
        # An event function that is 0 at the start is on for good only if it rises; one
        # that stays 0 (all derivatives 0) is off; one that falls is an event right now.
        G0 = np.einsum("ied,id->ie", C, y0)
        scale = np.einsum("ied,id->ie", np.abs(C), np.abs(y0))
        at_zero = active & (np.abs(G0) <= _ZERO_TOL * scale)
        return M, C, active, strict, cf, y0, at_zero

    def _tail(self, M, C, active, cf, settles):
        """The walker's certificate for bodies sliding to their rest point (``settles``, in
        coordinates relative to it): no event left and a monotone force, from the modes of
        the (v, h, f_n) block (:mod:`slipmj.onedim.modal_bound`).

        Relative to the rest point with K_I > 0 that block is autonomous (v', h', f_n' have
        no constant term and nothing depends on x), and each event function is a constant
        (its ``1`` column) plus a functional of the block.
        """
        if not settles.any():
            return None
        dyn = [V, H, FN] if self.lag else [V, H]
        # the blocks and f_n' of the rows asked only (most rows meet an event first)
        modes = modal_bound.Modes(M, block=dyn)

        def tail(rows, y):
            ok = settles[rows]
            rows, z = rows[ok], y[ok][:, dyn]
            sure = np.zeros(ok.size, bool)
            if rows.size == 0:
                return sure
            modes.ensure(rows)
            dforce = np.einsum("nd,nde->ne", cf[rows], M[rows])[:, dyn]  # f_n' on the block
            good = modes.keeps_sign(rows, dforce, z)
            for e in range(_NEV):
                on = active[rows, e]
                c = C[rows, e]
                good &= ~on | modes.stays_positive(rows, c[:, dyn], c[:, ONE], z)
            sure[np.flatnonzero(ok)] = good
            return sure

        return tail

    def _events(self, idx, ev, body, cmd):
        if idx.size == 0:
            return
        # body events
        b = ev == 0
        stop = idx[b & (body != 0)]
        if stop.size:
            self._settle_body(stop, self.t)
        brk = idx[b & (body == 0)]
        if brk.size:
            self.y[brk, V] = 0.0
            self.body[brk] = np.int8(self.sF)
            self.stop[brk] = np.nan
        self._redecide_tracking(idx[b])
        # command events
        c = ev >= 1
        for form, to in ((PI_POS, PI_NEG), (PI_NEG, PI_POS)):
            sel = idx[c & (cmd == form)]
            self.cmd[sel] = to
        sel = idx[(ev == 1) & ((cmd == TRACK_POS) | (cmd == TRACK_NEG))]
        self.cmd[sel] = HOLD  # the peak: m holds p's value there (set at the segment end)
        sel = idx[(ev == 1) & (cmd == HOLD)]
        if sel.size:
            self.m[sel] = np.maximum(self.m[sel], self._p(sel))
            self.cmd[sel] = np.where(self.m[sel] >= 0, TRACK_POS, TRACK_NEG)
        sel = idx[(ev == 2) & (cmd == TRACK_NEG)]
        self.cmd[sel] = TRACK_POS
        f = self._force(idx)
        self.mnf[idx] = np.fmax(self.mnf[idx], f)

    def _boundaries(self, idx):
        """Interval ends without an event: the end of the run, or a new noise sample."""
        if idx.size == 0:
            return
        end = self.t[idx] >= self.T
        self.done[idx[end]] = True
        idx = idx[~end]
        if idx.size == 0:
            return
        self.k[idx] += 1  # (MPI: the running max already holds p just before the jump)
        self._decide_command(idx)  # p jumps by K_P (w_new - w_old); MPI: m = max(m, p_new)
        stuck = idx[self.body[idx] == 0]
        if stuck.size:
            free = stuck[~self._holds(stuck)]
            if free.size:
                self.body[free] = np.int8(self.sF)
                self.stop[free] = np.nan
                self._redecide_tracking(free)
        self.mnf[idx] = np.fmax(self.mnf[idx], self._force(idx))

    # -- runs that can no longer change, finished in closed form -----------------------------

    def _finish_settled(self):
        if self.dense:
            return
        idx = np.flatnonzero(~self.done & (self.body == 0))
        if idx.size == 0:
            return
        if self.mpi:
            self._finish_mpi_stuck(idx)
        else:
            self._finish_pi_stuck(idx)

    def _finish_pi_stuck(self, idx):
        """PI at rest without noise: the command is constant; stuck for good if f_n never
        falls below |m g + f_d| / mu_st on its way to it. With noise (no lag): see
        :meth:`_pi_stuck_noise`."""
        if self.noisy:
            if not self.lag:
                # most runs break loose again soon: scan the samples a window at a time
                span = 256
                while idx.size:
                    per_chunk = max(1, _BULK_CELLS // span)
                    rest = [
                        self._pi_stuck_noise(idx[i : i + per_chunk], span)
                        for i in range(0, idx.size, per_chunk)
                    ]
                    idx = np.concatenate(rest)
                    span = min(4 * span, self.w.size)
            return
        u = np.maximum(self._p(idx), 0.0)
        if not self.lag:
            self.done[idx] = True  # nothing changes any more
            return
        f = self.y[idx, FN]
        safe = self.plant.mu_static * np.minimum(u, f) >= self.absF
        idx, u, f = idx[safe], u[safe], f[safe]
        decay = np.exp(-(self.T - self.t[idx]) / self.tau)
        self.y[idx, FN] = u + (f - u) * decay
        self.mnf[idx] = np.fmax(self.mnf[idx], self.y[idx, FN])
        self.t[idx] = self.T
        self.done[idx] = True

    def _finish_mpi_stuck(self, idx):
        """MPI at rest: its command never falls, so neither does f_n: stuck for good.

        Only the force still changes (the noise can raise the running maximum): MNF is
        the force at the end, summed over the remaining noise samples in closed form.
        """
        p = self._p(idx)
        tracking = (self.cmd[idx] == TRACK_POS) | (self.cmd[idx] == TRACK_NEG)
        m = np.where(tracking, np.maximum(self.m[idx], p), self.m[idx])
        ok = m > 0
        if self.lag:
            ok &= self.y[idx, FN] <= m * (1 + 1e-12)
        idx, m, p = idx[ok], m[ok], p[ok]
        if idx.size == 0:
            return
        if not self.noisy:
            if self.lag:
                decay = np.exp(-(self.T - self.t[idx]) / self.tau)
                f = self.y[idx, FN]
                self.y[idx, FN] = m + (f - m) * decay
                self.mnf[idx] = np.fmax(self.mnf[idx], self.y[idx, FN])
            else:
                self.mnf[idx] = np.fmax(self.mnf[idx], m)
            self.t[idx] = self.T
            self.done[idx] = True
            return
        per_chunk = max(1, _BULK_CELLS // max(1, self.w.size))
        for start in range(0, idx.size, per_chunk):
            sl = slice(start, start + per_chunk)
            self._bulk_noise(idx[sl], m[sl], p[sl])

    def _intervals(self, idx, stop=None):
        """The noise samples after each pair's current one, as (n, stop - j0) arrays.

        Returns cols (the sample numbers j0..stop-1, stop = J by default), later (j > k, per
        pair), p at the start
        and at the end of each later sample (h' = w: h(tb[j]) = c + W[j] per pair), and the
        current, partial sample: its length d0 and p at its end.
        """
        Ts, T, w = self.Ts, self.T, self.w
        J = w.size
        tb = np.arange(J) * Ts
        te = np.minimum(tb + Ts, T)
        te[-1] = T
        W = np.concatenate(([0.0], np.cumsum(w * (te - tb))))  # integral of w up to tb[j]
        kp, ki, ks = self.kp[idx], self.ki[idx], self.k[idx]
        d0 = np.maximum(te[ks] - self.t[idx], 0.0)
        p = self._p(idx)
        p_end0 = p + ki * w[ks] * d0
        c = self.y[idx, H] + w[ks] * d0 - W[ks + 1]
        cols = np.arange(int(ks.min()) + 1, J if stop is None else min(stop, J))
        later = cols[None, :] > ks[:, None]
        p_start = np.where(
            later, ki[:, None] * (c[:, None] + W[None, cols]) + kp[:, None] * w[None, cols], -np.inf
        )
        p_stop = np.where(
            later,
            ki[:, None] * (c[:, None] + W[None, cols + 1]) + kp[:, None] * w[None, cols],
            -np.inf,
        )
        return {
            "tb": tb,
            "te": te,
            "W": W,
            "cols": cols,
            "later": later,
            "p": p,
            "p_start": p_start,
            "p_stop": p_stop,
            "d0": d0,
            "p_end0": p_end0,
            "c": c,
        }

    def _pi_stuck_noise(self, idx, span):
        """PI at rest with noise, no lag: f_n = max(p, 0) with p affine in each sample.

        The body breaks away at the first instant p < |m g + f_d| / mu_st: at a jump
        (a sample's start) or where p falls through it inside a sample. Before that only
        MNF changes. Runs that break away go back to the event loop from that instant.
        Scans the samples up to ``span`` past the latest current one; returns the runs
        still stuck at the end of that window (moved there, to be scanned on).
        """
        stop = int(self.k[idx].max()) + 1 + span
        q = self._intervals(idx, stop)
        ki, ks, w = self.ki[idx], self.k[idx], self.w
        thr = self.absF / self.plant.mu_static
        cols, later, p_start, p_stop = q["cols"], q["later"], q["p_start"], q["p_stop"]
        top = np.maximum(p_start, p_stop)
        if self.absF == 0:  # nothing can pull the body loose
            best = np.max(top, axis=1, initial=-np.inf)
            self.mnf[idx] = np.fmax(self.mnf[idx], np.maximum.reduce([best, q["p_end0"], 0 * best]))
            if stop < w.size:
                self.y[idx, H] = q["c"] + q["W"][stop]
                self.t[idx] = q["tb"][stop]
                self.k[idx] = stop
                return idx
            self.t[idx] = self.T
            self.done[idx] = True
            return idx[:0]
        # the current, partial sample
        slope0 = ki * w[ks]
        now = q["p"] < thr
        inside0 = ~now & (q["p_end0"] < thr)
        with np.errstate(divide="ignore", invalid="ignore"):
            t0_cross = self.t[idx] + (q["p"] - thr) / -slope0
        # later samples
        at_jump = later & (p_start < thr)
        inside = later & ~at_jump & (p_stop < thr)
        hit = at_jump | inside
        has = hit.any(axis=1)
        rows = np.arange(idx.size)
        j = np.zeros(idx.size, int)
        t_break = np.full(idx.size, np.inf)
        if cols.size:
            first = np.argmax(hit, axis=1)
            j = cols[first]
            ps = p_start[rows, first]
            with np.errstate(divide="ignore", invalid="ignore"):
                t_in = q["tb"][j] + (ps - thr) / -(ki * w[j])
            t_break = np.where(has, np.where(at_jump[rows, first], q["tb"][j], t_in), np.inf)
            before = cols[None, :] < np.where(has, j, cols[-1] + 1)[:, None]
            mnf_later = np.max(np.where(before, top, -np.inf), axis=1, initial=-np.inf)
            mnf_later = np.where(has, np.maximum(mnf_later, ps), mnf_later)
        else:
            mnf_later = np.full(idx.size, -np.inf)
        # break in the current sample first, else in a later one, else never
        t_break = np.where(now, self.t[idx], np.where(inside0, t0_cross, t_break))
        k_break = np.where(now | inside0, ks, j)
        mnf_run = np.where(
            now,
            -np.inf,
            np.where(inside0, q["p"], np.maximum.reduce([q["p"], q["p_end0"], mnf_later])),
        )
        self.mnf[idx] = np.fmax(self.mnf[idx], mnf_run)
        free = np.isfinite(t_break)
        stay, go = idx[~free], idx[free]
        if stop < w.size:  # not resolved yet: stuck at the start of sample `stop`
            fs = ~free
            self.y[stay, H] = q["c"][fs] + q["W"][stop]
            self.t[stay] = q["tb"][stop]
            self.k[stay] = stop
        else:
            self.t[stay] = self.T
            self.done[stay] = True
        if go.size:
            tb = t_break[free]
            kb = k_break[free]
            # h at the break: h(t) = h_s + w_ks (t - t_s) inside the current sample, else
            # c + W[kb] + w_kb (t - tb[kb])
            cur = (now | inside0)[free]
            h_cur = self.y[go, H] + w[ks[free]] * (tb - self.t[go])
            h_later = q["c"][free] + q["W"][kb] + w[kb] * (tb - q["tb"][kb])
            self.y[go, H] = np.where(cur, h_cur, h_later)
            self.t[go] = tb
            self.k[go] = kb
            self.y[go, V] = 0.0
            self.body[go] = np.int8(self.sF)
            self.stop[go] = np.nan
            self._decide_command(go)
            self.mnf[go] = np.fmax(self.mnf[go], self._force(go))
        return stay if stop < w.size else idx[:0]

    def _bulk_noise(self, idx, m, p):
        """Stuck MPI with noise: p(t) = K_I h(t) + K_P w(t), h' = w, u = max_{s<=t} p(s)."""
        Ts, T, w = self.Ts, self.T, self.w
        J = w.size
        tb = np.arange(J) * Ts
        te = np.minimum(tb + Ts, T)
        te[-1] = T
        dur = te - tb
        W = np.concatenate(([0.0], np.cumsum(w * dur)))  # integral of w up to tb[j] (J + 1)
        kp, ki = self.kp[idx], self.ki[idx]
        ks = self.k[idx]
        ts = self.t[idx]
        # the current, partial interval [ts, te[ks])
        d0 = np.maximum(te[ks] - ts, 0.0)
        slope0 = ki * w[ks]
        p_end0 = p + slope0 * d0
        c = self.y[idx, H] + w[ks] * d0 - W[ks + 1]  # h(tb[j]) = c + W[j] for j > ks
        j0 = int(ks.min()) + 1
        cols = np.arange(j0, J)
        later = cols[None, :] > ks[:, None]  # (na, J - j0)
        ninf = -np.inf
        p_start = np.where(
            later, ki[:, None] * (c[:, None] + W[None, cols]) + kp[:, None] * w[None, cols], ninf
        )
        p_stop = np.where(
            later,
            ki[:, None] * (c[:, None] + W[None, cols + 1]) + kp[:, None] * w[None, cols],
            ninf,
        )
        m_end0 = np.maximum(m, p_end0)
        if not self.lag:
            top = np.max(np.maximum(p_start, p_stop), axis=1, initial=ninf)
            self.mnf[idx] = np.fmax(self.mnf[idx], np.maximum(m_end0, top))
            self.t[idx] = T
            self.done[idx] = True
            return
        tau = self.tau
        # running max at each later interval's start: max(m_end0, p_start_i (i <= j),
        # p_stop_i (i < j))
        prev_stop = np.concatenate((np.full((idx.size, 1), ninf), p_stop[:, :-1]), axis=1)
        run = np.maximum(np.maximum(p_start, prev_stop), m_end0[:, None])
        m_start = np.maximum.accumulate(run, axis=1)
        # lag over the current interval, then each later one; forced responses b_j
        f0 = self.y[idx, FN]
        f_cur = _lag_interval(f0, m, p, slope0, d0, tau)
        slope = ki[:, None] * w[None, cols]
        dj = dur[None, cols]
        b = _lag_interval(0.0, m_start, p_start, slope, dj, tau)
        b = np.where(later, b, 0.0)
        # f(T) = f_cur e^{-(T - te[ks])/tau} + sum_j b_j e^{-(T - te_j)/tau}
        f_T = f_cur * np.exp(-(T - te[ks]) / tau)
        f_T = f_T + np.sum(b * np.exp(-(T - te[None, cols]) / tau), axis=1)
        self.y[idx, FN] = f_T
        self.mnf[idx] = np.fmax(self.mnf[idx], f_T)
        self.t[idx] = T
        self.done[idx] = True

    # -- output --------------------------------------------------------------------------------

    def series(self, t_eval):
        """Velocity, slip and applied force at ``t_eval`` for every pair, each (n, nt)."""
        assert self.log is not None, "series needs a solver made with dense=True"
        t_eval = np.asarray(t_eval, float)
        n, nt = self.n, t_eval.size
        out = {k: np.zeros((n, nt)) for k in ("velocity", "slip", "normal_force")}
        # per pair, the segments in time order
        rows = [[] for _ in range(n)]
        for entry_no, (idx, t0, _, _, _, dur, _) in enumerate(self.log):
            for local, i in enumerate(idx):
                rows[i].append((t0[local], dur[local], entry_no, local))
        which_entry, which_local, dt = [], [], []
        for i in range(n):
            segs = rows[i]
            starts = np.array([s[0] for s in segs])
            j = np.clip(np.searchsorted(starts, t_eval, side="right") - 1, 0, len(segs) - 1)
            which_entry.append(np.array([segs[q][2] for q in j]))
            which_local.append(np.array([segs[q][3] for q in j]))
            dt.append(np.minimum(t_eval - starts[j], np.array([segs[q][1] for q in j])))
        entry = np.stack(which_entry)
        local = np.stack(which_local)
        delta = np.maximum(np.stack(dt), 0.0)
        for e, (_idx, _t0, y0, M, cf, _, z) in enumerate(self.log):
            sel = np.nonzero(entry == e)
            if sel[0].size == 0:
                continue
            loc = local[sel]
            A = M[loc] * delta[sel][:, None, None]
            yt = matvec(expm(A), y0[loc])
            f = np.einsum("ij,ij->i", cf[loc], yt)
            y = yt + z[loc]
            out["velocity"][sel] = y[:, V]
            out["slip"][sel] = y[:, X]
            out["normal_force"][sel] = f
        return {"t": t_eval, **out}


def _phi2(z):
    """z - (1 - e^{-z}) = z + expm1(-z), accurate for small z."""
    z = np.asarray(z, float)
    small = z < 1e-3
    series = z * z / 2 * (1 - z / 3 * (1 - z / 4))
    return np.where(small, series, z + np.expm1(-np.where(small, 1.0, z)))


def _lag_interval(f0, m_start, p_start, slope, dur, tau):
    """Lag output after ``dur`` from f0, with u = max(m_start, p_start + slope s)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        t_cross = np.where(slope > 0, (m_start - p_start) / slope, np.inf)
    t_cross = np.clip(t_cross, 0.0, None)
    ramp = np.maximum(dur - t_cross, 0.0)  # time spent tracking the rising p
    decay = np.exp(-dur / tau)
    ramp_part = np.where(ramp > 0, slope * tau * _phi2(ramp / tau), 0.0)
    forced = m_start * -np.expm1(-dur / tau) + ramp_part
    return f0 * decay + forced


def solve(
    controller: Controller | str,
    kp,
    ki,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    t_eval=None,
) -> RunResult:
    """Exact MNF, TSD and stop time of PI or MPI for every gain pair, any plant.

    Args:
      controller: PI or MPI (:mod:`slipmj.core.controllers`), or "pi", "mpi".
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``, each >= 0.
      plant: the plant: lag (either ``lag_start``), noise, disturbance, any v0 >= 0.
      duration: length of the run, s.
      t_eval: optional times ``(nt,)`` in [0, duration] at which to also return the
        velocity, slip distance and applied normal force.
    """
    controller = builtin(controller)
    kp, ki = gain_arrays(kp, ki)
    if not (duration > 0 and math.isfinite(duration)):
        raise InputError(f"duration: expected a number > 0 s, got {duration!r}")
    mnf, tsd, stop = np.empty(kp.size), np.empty(kp.size), np.empty(kp.size)
    series = {}
    # Chunks: every batched step runs until the slowest pair of its batch is done, over
    # arrays that stop fitting in cache beyond some 10,000 pairs (each pair's result does
    # not depend on its batch). Dense output is for a few pairs: one batch.
    size = kp.size if t_eval is not None else CHUNK
    for start in range(0, kp.size, max(size, 1)):
        part = slice(start, start + size)
        solver = _Solver(
            controller, kp[part], ki[part], plant, duration, dense=t_eval is not None
        ).run()
        mnf[part] = solver.mnf
        tsd[part] = solver.y[:, X]
        stop[part] = np.where(solver.body == 0, solver.stop, np.nan)
        if t_eval is not None:
            series = solver.series(t_eval)
    return RunResult(
        controller=controller,
        kp=kp,
        ki=ki,
        mnf=mnf,
        tsd=tsd,
        stop_time=stop,
        finite_slip=np.isfinite(stop) | (ki > 0),
        diverged=np.zeros(kp.shape, bool),
        method=METHOD,
        duration=float(duration),
        **series,
    )
