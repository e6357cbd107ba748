"""Exact piecewise-analytic solution of the 1-D model for PI and MPI.

Valid without actuator lag and sensor noise, with ``F = m g + f_d >= 0`` and
``K_I > 0``. While the body slides (v > 0) the slip distance x obeys the linear ODE
(paper eq. 12-13)

    m x'' + mu K_P x' + mu K_I x = F,      x(0) = 0, x'(0) = v0.

With ``y = x - x*``, ``x* = F / (mu K_I)``, every quantity we need is a solution of
the homogeneous ODE ``g'' + a g' + b g = 0`` (a = mu K_P / m, b = mu K_I / m): y, the
velocity v = y' and the derivative of the PI output p' = K_P v' + K_I v. Each is
fixed by its value and slope at t = 0 (:class:`_Homogeneous`), and its first zero
has a closed form in each damping regime.

PI: slides until the first zero of v (then sticks for good, because at that moment
mu K_I x >= F and mu_static >= mu), else to the end of the run.

MPI: equals PI until the first maximum of p (p' = 0), then holds that force P. With
the force held, v' = (F - mu P)/m < 0 is constant, so the body stops at
``t_peak + v_peak / d`` with ``d = (mu P - F) / m``; the underlying PI output only
falls after its peak, so the hold is never released.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from slipmj.core.budget import FLOAT, Estimate
from slipmj.core.controllers import MPI, PI, Controller, builtin
from slipmj.core.plant import NOMINAL_DURATION, Plant
from slipmj.core.results import RunResult
from slipmj.errors import NotApplicableError

#: |a^2 - 4b| below this fraction of a^2 + 4b counts as critical damping; the error
#: this makes is of order that fraction times (omega t)^2, far below 1e-9 here.
_CRITICAL_TOLERANCE = 1e-12


class ClosedFormNotApplicable(NotApplicableError):
    """The plant or gains fall outside what the closed form covers."""


def check_applicable(plant: Plant, ki) -> None:
    """Raises :class:`ClosedFormNotApplicable` unless the closed form is exact here."""
    if not plant.is_coulomb:
        raise ClosedFormNotApplicable(
            "the closed form needs Coulomb friction without a viscous term"
        )
    if plant.tau != 0:
        raise ClosedFormNotApplicable("the closed form needs tau = 0 (no actuator lag)")
    if plant.noise_psd != 0:
        raise ClosedFormNotApplicable("the closed form needs noise_psd = 0 (no sensor noise)")
    if plant.driving_force < 0:
        raise ClosedFormNotApplicable("the closed form needs m g + disturbance >= 0")
    if np.any(np.asarray(ki) <= 0):
        raise ClosedFormNotApplicable("the closed form needs ki > 0")


def applies(plant: Plant, ki) -> bool:
    """True if :func:`solve` is exact for this plant and these gains."""
    try:
        check_applicable(plant, ki)
    except ClosedFormNotApplicable:
        return False
    return True


class _Homogeneous:
    """Solutions g of g'' + a g' + b g = 0 with g(0) = g0, g'(0) = g1, vectorised.

    a, b, g0, g1 have shape (n,); each element picks its damping regime.
    """

    def __init__(self, a, b, g0, g1):
        self.a, self.b, self.g0, self.g1 = np.broadcast_arrays(
            *(np.asarray(x, dtype=float) for x in (a, b, g0, g1))
        )
        disc = self.a**2 - 4 * self.b
        scale = self.a**2 + 4 * self.b
        self.critical = np.abs(disc) <= _CRITICAL_TOLERANCE * scale
        self.under = (disc < 0) & ~self.critical
        self.over = (disc > 0) & ~self.critical
        root = np.sqrt(np.abs(disc)) / 2
        self.sigma = self.a / 2
        # Underdamped: g = e^{-sigma t} (g0 cos wt + B sin wt).
        self.omega = np.where(self.under, root, 1.0)
        self.B = (self.g1 + self.sigma * self.g0) / self.omega
        # Overdamped: g = P e^{r1 t} + Q e^{r2 t}, r1 > r2.
        self.r1 = -self.sigma + root
        self.r2 = -self.sigma - root
        spread = np.where(self.over, self.r1 - self.r2, 1.0)
        self.P = (self.g1 - self.r2 * self.g0) / spread
        self.Q = self.g0 - self.P
        # Critical: g = e^{-sigma t} (g0 + C t).
        self.C = self.g1 + self.sigma * self.g0

    def _pick(self, under, over, critical):
        return np.where(self.under, under, np.where(self.over, over, critical))

    def value(self, t):
        """g(t); ``t`` broadcasts against (n,) (use t[None, :] with a[:, None] for grids)."""
        t = np.asarray(t, dtype=float)
        if t.ndim <= 1 and np.broadcast_shapes(t.shape, self.a.shape) == self.a.shape:
            return self._value_by_regime(np.broadcast_to(t, self.a.shape))
        with np.errstate(over="ignore", invalid="ignore"):
            decay = np.exp(-self.sigma * t)
            under = decay * (self.g0 * np.cos(self.omega * t) + self.B * np.sin(self.omega * t))
            over = self.P * np.exp(self.r1 * t) + self.Q * np.exp(self.r2 * t)
            critical = decay * (self.g0 + self.C * t)
        return self._pick(under, over, critical)

    def _value_by_regime(self, t):
        """:meth:`value` at one time per element, each element's own regime formula only
        (the same operations on fewer elements, so the same bits: a robust sweep calls
        this 125 times per gain grid)."""
        out = np.empty(self.a.shape)
        with np.errstate(over="ignore", invalid="ignore"):
            for mask, formula in (
                (self.under, self._under),
                (self.over, self._over),
                (~(self.under | self.over), self._critical),
            ):
                if mask.all():
                    out[...] = formula(t, slice(None))
                elif mask.any():
                    out[mask] = formula(t[mask], mask)
        return out

    def _under(self, t, i):
        decay = np.exp(-self.sigma[i] * t)
        w = self.omega[i] * t
        return decay * (self.g0[i] * np.cos(w) + self.B[i] * np.sin(w))

    def _over(self, t, i):
        return self.P[i] * np.exp(self.r1[i] * t) + self.Q[i] * np.exp(self.r2[i] * t)

    def _critical(self, t, i):
        return np.exp(-self.sigma[i] * t) * (self.g0[i] + self.C[i] * t)

    def first_zero(self):
        """First t > 0 where g falls to 0, for g(0) >= 0; inf where it never does."""
        with np.errstate(divide="ignore", invalid="ignore"):
            # g0 cos wt + B sin wt = 0 first at wt = atan2(g0, -B), which lies in (0, pi]
            # for g0 > 0 and avoids the cancellation of atan2(B, g0) + pi/2.
            under = np.arctan2(self.g0, -self.B) / self.omega
            over = np.where(self.P < 0, np.log(self.Q / -self.P) / (self.r1 - self.r2), np.inf)
            critical = np.where(self.C < 0, -self.g0 / self.C, np.inf)
        t = self._pick(under, over, critical)
        return np.where(np.isfinite(t) & (t >= 0), t, np.inf)


class _Sliding:
    """The PI sliding phase from t = 0: x(t), v(t), p(t) and the first zero of v and p'."""

    def __init__(self, kp, ki, plant: Plant):
        m, mu, F, v0 = plant.mass, plant.mu, plant.driving_force, plant.v0
        self.kp, self.ki = kp, ki
        a = mu * kp / m
        b = mu * ki / m
        self.x_eq = F / (mu * ki)  # x*, the slip at which K_I x balances F/mu (m)
        accel0 = (F - mu * kp * v0) / m  # v'(0)
        jerk0 = -a * accel0 - b * v0  # v''(0), from the homogeneous ODE
        self.y = _Homogeneous(a, b, -self.x_eq, v0)
        self.v = _Homogeneous(a, b, v0, accel0)
        self.dp = _Homogeneous(a, b, kp * accel0 + ki * v0, kp * jerk0 + ki * accel0)

    def slip(self, t):
        return self.y.value(t) + self.x_eq

    def velocity(self, t):
        return self.v.value(t)

    def force(self, t):
        return self.ki * self.slip(t) + self.kp * self.velocity(t)


#: Float arrays alive at once per gain pair, for the metrics and for each recorded sample
#: (the damping-regime formulas make many temporaries); seconds per pair and per sample,
#: measured on the project's shared 2-core machine.
_ARRAYS_PER_PAIR = 100
_ARRAYS_PER_SAMPLE = 20
_SECONDS_PER_PAIR = 2e-6
_SECONDS_PER_SAMPLE = 2e-7


def estimate(n: int, duration: float = NOMINAL_DURATION, nt: int = 0) -> Estimate:
    """Time and memory of :func:`solve` for ``n`` gain pairs and ``nt`` recorded times."""
    memory = FLOAT * n * (_ARRAYS_PER_PAIR + _ARRAYS_PER_SAMPLE * nt)
    seconds = n * (_SECONDS_PER_PAIR + _SECONDS_PER_SAMPLE * nt)
    what = f"{n:,} simulation(s) (1-D closed form{f', {nt:,} recorded samples' if nt else ''})"
    return Estimate(what, seconds, memory)


def solve(
    controller: Controller | str,
    kp,
    ki,
    plant: Plant = Plant(),
    duration: float = NOMINAL_DURATION,
    *,
    t_eval=None,
) -> RunResult:
    """Exact MNF, TSD and stop time of PI or MPI for every gain pair.

    Args:
      controller: :data:`~slipmj.core.controllers.PI` or
        :data:`~slipmj.core.controllers.MPI` (or "pi", "mpi").
      kp, ki: gains, N s/m and N/m, scalars or ``(n,)``.
      plant: the plant; must satisfy :func:`check_applicable`.
      duration: length of the run, s.
      t_eval: optional times ``(nt,)`` in [0, duration] at which to also return the
        velocity, slip distance and normal force.
    """
    controller = builtin(controller)
    kp, ki = (np.atleast_1d(np.asarray(g, dtype=float)) for g in (kp, ki))
    kp, ki = (np.array(g) for g in np.broadcast_arrays(kp, ki))
    if np.any(kp < 0):
        raise ClosedFormNotApplicable("the closed form needs kp >= 0")
    check_applicable(plant, ki)
    T = float(duration)
    mnf, tsd, stop = metrics(controller, kp, ki, plant, T)
    series = {}
    if t_eval is not None:
        series = _time_series(controller, plant, kp, ki, np.asarray(t_eval, float), T)
    finite = np.isfinite(stop) | (ki > 0)
    return RunResult(
        controller=controller,
        kp=kp,
        ki=ki,
        mnf=mnf,
        tsd=tsd,
        stop_time=stop,
        finite_slip=finite,
        diverged=np.zeros(kp.shape, bool),
        method="closed-form",
        duration=T,
        **series,
    )


def general(controller: Controller, kp, ki, plant: Plant, T: float):
    """MNF, TSD and stop time from the general formulas (every damping regime's formula
    evaluated and picked per element, each time of interest evaluated on its own), with
    the intermediates the time series needs: ``(mnf, tsd, stop, t_zero, hold)``.

    :func:`metrics` gives the same bits faster; this stays as its reference and for
    :func:`_time_series`.
    """
    F, mu, m = plant.driving_force, plant.mu, plant.mass
    slide = _Sliding(kp, ki, plant)

    # First peak of the PI output: p' falls through 0, or t = 0 if p starts falling.
    p_rising = slide.dp.g0 > 0
    t_peak = np.where(p_rising, slide.dp.first_zero(), 0.0)
    t_zero = slide.v.first_zero()  # where PI's velocity reaches 0
    if plant.v0 == 0 and F == 0:  # nothing moves: the body is at rest from the start
        t_zero = np.zeros_like(kp)

    if controller == PI:
        t_end = np.minimum(t_zero, T)
        candidates = [slide.force(0.0), slide.force(t_end)]
        candidates.append(np.where(t_peak < t_end, slide.force(np.minimum(t_peak, t_end)), 0.0))
        mnf = np.max(candidates, axis=0)
        tsd = slide.slip(t_end)
        stop = np.where(t_zero <= T, t_zero, np.nan)
        hold = None
    else:
        holds = t_peak < np.minimum(t_zero, T)
        t_h = np.where(holds, t_peak, 0.0)
        # At t = 0 use the exact start, not the formulas' round-off: a hold from t = 0
        # must not depend on K_I at all (Pareto ties, see slipmj.pareto).
        at_start = t_h == 0
        force_h = np.where(at_start, kp * plant.v0, slide.force(t_h))
        v_h = np.where(at_start, plant.v0, slide.velocity(t_h))
        x_h = np.where(at_start, 0.0, slide.slip(t_h))
        decel = (mu * force_h - F) / m  # > 0 after a peak; guarded below
        with np.errstate(divide="ignore", invalid="ignore"):
            t_rest = np.where(decel > 0, t_h + v_h / decel, np.inf)
        # Not holding: MPI is PI for the whole run (the PI output never peaked in time).
        t_end_pi = np.minimum(t_zero, T)
        pi_mnf = np.maximum(slide.force(0.0), slide.force(t_end_pi))
        pi_tsd = slide.slip(t_end_pi)
        tau_end = np.minimum(t_rest, T) - t_h
        hold_tsd = x_h + v_h * tau_end - 0.5 * np.maximum(decel, 0) * tau_end**2
        mnf = np.where(holds, force_h, pi_mnf)
        tsd = np.where(holds, hold_tsd, pi_tsd)
        t_stop = np.where(holds, t_rest, t_zero)
        stop = np.where(t_stop <= T, t_stop, np.nan)
        hold = (holds, t_h, force_h, v_h, x_h, decel, t_rest)
    return mnf, tsd, stop, t_zero, hold


#: Bisection steps of :func:`time_to_slip`: the time to 2**-50 of the run's length.
_SLIP_BISECTIONS = 50


def time_to_slip(controller: Controller | str, kp, ki, plant: Plant, distance: float, T: float):
    """When each run's slip first reaches ``distance`` (m), s, ``(n,)``; inf where it never
    does within ``T`` s (its TSD is shorter). The slip grows while the body slides and is
    frozen once it stops, so the crossing is found by bisection on :func:`general`'s own
    formulas, to ``T * 2**-50``."""
    controller = builtin(controller)
    kp, ki = (np.atleast_1d(np.asarray(g, dtype=float)) for g in (kp, ki))
    kp, ki = (np.array(g) for g in np.broadcast_arrays(kp, ki))
    check_applicable(plant, ki)
    _, tsd, _, t_zero, hold = general(controller, kp, ki, plant, float(T))
    out = np.full(kp.shape, np.inf)
    reach = np.flatnonzero(tsd >= distance)
    if reach.size == 0:
        return out
    slide = _Sliding(kp[reach], ki[reach], plant)
    t_zero = t_zero[reach]
    if hold is not None:
        holds, t_h, _, v_h, x_h, decel, t_rest = (np.asarray(a)[reach] for a in hold)

    def slip(t):
        x = slide.slip(np.minimum(t, t_zero))
        if hold is None:
            return x
        dt = np.clip(t, t_h, t_rest) - t_h
        return np.where(holds & (t > t_h), x_h + v_h * dt - 0.5 * decel * dt**2, x)

    lo, hi = np.zeros(reach.size), np.full(reach.size, float(T))
    for _ in range(_SLIP_BISECTIONS):
        mid = 0.5 * (lo + hi)
        past = slip(mid) >= distance
        hi, lo = np.where(past, mid, hi), np.where(past, lo, mid)
    out[reach] = hi
    return out


# -- the same metrics, one damping regime at a time ----------------------------------------
#
# Every metric of a gain pair depends on that pair alone, so the grid can be cut by damping
# regime and each part solved with its own formula only: no formula is evaluated for pairs
# of another regime, the three solutions (y, v, p') share their exponentials and sines at
# each time, and each time of interest is evaluated once. The operations on each element
# are those of :func:`general`, in the same order, so the results are the same bits (tested).


class _Under:
    """Underdamped: g = e^{-sigma t} (g0 cos wt + B sin wt)."""

    #: :meth:`basis` at t = 0, exactly (exp(0) = cos(0) = 1, sin(0) = 0 in any libm).
    AT_ZERO = (1.0, 1.0, 0.0)

    def __init__(self, sigma, root):
        self.sigma, self.omega = sigma, root

    def take(self, i):
        return _Under(self.sigma[i], self.omega[i])

    def coeffs(self, g0, g1):
        return g0, (g1 + self.sigma * g0) / self.omega

    def basis(self, t):
        w = self.omega * t
        return np.exp(-self.sigma * t), np.cos(w), np.sin(w)

    @staticmethod
    def value(c, basis):
        (g0, B), (decay, cw, sw) = c, basis
        return decay * (g0 * cw + B * sw)

    def first_zero(self, c):
        g0, B = c
        return np.arctan2(g0, -B) / self.omega


class _Over:
    """Overdamped: g = P e^{r1 t} + Q e^{r2 t}, r1 > r2."""

    AT_ZERO = (1.0, 1.0)

    def __init__(self, sigma, root):
        self.r1 = -sigma + root
        self.r2 = -sigma - root
        self.spread = self.r1 - self.r2

    def take(self, i):
        out = _Over.__new__(_Over)
        out.r1, out.r2, out.spread = self.r1[i], self.r2[i], self.spread[i]
        return out

    def coeffs(self, g0, g1):
        P = (g1 - self.r2 * g0) / self.spread
        return P, g0 - P

    def basis(self, t):
        return np.exp(self.r1 * t), np.exp(self.r2 * t)

    @staticmethod
    def value(c, basis):
        (P, Q), (e1, e2) = c, basis
        return P * e1 + Q * e2

    def first_zero(self, c):
        P, Q = c
        return np.where(P < 0, np.log(Q / -P) / (self.r1 - self.r2), np.inf)


class _Critical:
    """Critical: g = e^{-sigma t} (g0 + C t)."""

    AT_ZERO = (1.0, 0.0)

    def __init__(self, sigma, root):
        self.sigma = sigma

    def take(self, i):
        return _Critical(self.sigma[i], None)

    def coeffs(self, g0, g1):
        return g0, g1 + self.sigma * g0

    def basis(self, t):
        return np.exp(-self.sigma * t), t

    @staticmethod
    def value(c, basis):
        (g0, C), (decay, t) = c, basis
        return decay * (g0 + C * t)

    def first_zero(self, c):
        g0, C = c
        return np.where(C < 0, -g0 / C, np.inf)


def _regimes(a, b):
    """``[(formulas class, indices)]`` of the gain pairs in each damping regime, as
    :class:`_Homogeneous` classifies them, and the discriminant a^2 - 4 b."""
    disc = a**2 - 4 * b
    scale = a**2 + 4 * b
    critical = np.abs(disc) <= _CRITICAL_TOLERANCE * scale
    under = (disc < 0) & ~critical
    over = (disc > 0) & ~critical
    rest = ~(under | over)
    parts = [(_Under, under), (_Over, over), (_Critical, rest)]
    return [(cls, np.flatnonzero(mask)) for cls, mask in parts], disc


def metrics(controller: Controller, kp, ki, plant: Plant, T: float):
    """``(mnf, tsd, stop)`` of every gain pair: :func:`general`'s bits, faster."""
    return metrics_of((controller,), kp, ki, plant, T)[controller]


def metrics_of(controllers, kp, ki, plant, T: float) -> dict:
    """``{controller: (mnf, tsd, stop)}`` for PI and/or MPI on the same gains and plant,
    sharing what they have in common (the PI solution up to MPI's peak): the two together
    cost little more than one.

    ``plant``: a :class:`Plant` the closed form applies to, or one plant per gain pair as
    :class:`PlantArrays` (many plants in one call: the same bits as one call per plant).
    """
    if isinstance(plant, Plant):
        plant = PlantArrays.of(plant)
    a = plant.mu * kp / plant.mass
    b = plant.mu * ki / plant.mass
    out = {c: tuple(np.empty(kp.shape) for _ in range(3)) for c in controllers}
    parts, disc = _regimes(a, b)
    for cls, i in parts:
        if i.size == kp.size:  # one regime only: no gather
            i = slice(None)
        elif i.size == 0:
            continue
        got = _part(controllers, cls, kp[i], ki[i], a[i], b[i], disc[i], plant.take(i), T)
        for c, arrays in got.items():
            for whole, piece in zip(out[c], arrays):
                whole[i] = piece
    return out


@dataclass(frozen=True)
class PlantArrays:
    """What the closed form reads of a plant: each a number, or ``(n,)`` values, one per
    gain pair. mass (kg), mu (-), driving_force m g + f_d (N), v0 (m/s)."""

    mass: Any
    mu: Any
    driving_force: Any
    v0: Any

    @staticmethod
    def of(plant: Plant) -> PlantArrays:
        return PlantArrays(plant.mass, plant.mu, plant.driving_force, plant.v0)

    @staticmethod
    def stack(plants, n: int) -> PlantArrays:
        """``plants`` each repeated for ``n`` consecutive gain pairs (plant-major)."""
        cols = [[p.mass, p.mu, p.driving_force, p.v0] for p in plants]
        return PlantArrays(*(np.repeat(np.asarray(c, float), n) for c in zip(*cols)))

    def take(self, i) -> PlantArrays:
        pick = lambda x: x[i] if np.ndim(x) else x  # noqa: E731
        return PlantArrays(*(pick(x) for x in (self.mass, self.mu, self.driving_force, self.v0)))


def _part(controllers, cls, kp, ki, a, b, disc, plant: PlantArrays, T: float) -> dict:
    """:func:`general` on gain pairs of one damping regime (formulas ``cls``) for each of
    ``controllers``; ``disc``: a^2 - 4 b."""
    F, mu, m, v0 = plant.driving_force, plant.mu, plant.mass, plant.v0
    n = kp.shape
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        sigma = a / 2
        root = np.sqrt(np.abs(disc)) / 2
        f = cls(sigma, root)
        x_eq = F / (mu * ki)
        accel0 = (F - mu * kp * v0) / m
        jerk0 = -a * accel0 - b * v0
        full = np.ones(n)
        cy = f.coeffs(-x_eq, v0 * full)
        cv = f.coeffs(v0 * full, accel0)
        dp0 = kp * accel0 + ki * v0
        cdp = f.coeffs(dp0, kp * jerk0 + ki * accel0)

        def first_zero(c):
            t = f.first_zero(c)
            return np.where(np.isfinite(t) & (t >= 0), t, np.inf)

        def state(t, i=None):
            """Slip, force and velocity at times ``t``, one per pair (of the pairs ``i``;
            ``t`` None: at t = 0)."""
            if i is None or i.size == kp.size:
                g, y, v, k_i, k_p, xe = f, cy, cv, ki, kp, x_eq
            else:
                g, k_i, k_p, xe = f.take(i), ki[i], kp[i], x_eq[i]
                y, v = (tuple(c[i] for c in cc) for cc in (cy, cv))
            basis = cls.AT_ZERO if t is None else g.basis(t)
            x = g.value(y, basis) + xe
            vel = g.value(v, basis)
            return x, k_i * x + k_p * vel, vel

        def states(t, i):
            """:func:`state` of the pairs ``i`` (indices, or None for all) in arrays of
            every pair (0 elsewhere)."""
            if i is None:
                return state(t)
            got = state(None if t is None else t[i], i)
            whole = tuple(np.zeros(n) for _ in got)
            for w, g in zip(whole, got):
                w[i] = g
            return whole

        t_peak = np.where(dp0 > 0, first_zero(cdp), 0.0)
        t_zero = first_zero(cv)
        at_rest = (v0 == 0) & (F == 0)  # nothing moves: the body is at rest from the start
        if np.ndim(at_rest):
            t_zero = np.where(at_rest, 0.0, t_zero)
        elif at_rest:
            t_zero = np.zeros_like(kp)
        zero = np.zeros(n)
        t_end = np.minimum(t_zero, T)
        early = t_peak < t_end  # PI: its output peaks within the run; MPI: it holds
        t_h = np.where(early, t_peak, 0.0)
        at_start = t_h == 0
        # Each pair is evaluated only where a controller asked for needs it: PI at 0, at
        # its end and at an early peak; MPI at its peak if it holds from one after t = 0,
        # else at 0 and at the end of its PI run.
        if PI in controllers:
            rest, peaks = None, np.flatnonzero(early)
        else:
            rest, peaks = np.flatnonzero(~early), np.flatnonzero(~at_start)
        _, force0, _ = states(None, rest)
        x_end, force_end, _ = states(t_end, rest)
        x_pk, force_pk, v_pk = states(t_peak, peaks)
        out = {}
        if PI in controllers:
            peak = np.zeros(n)
            peak[peaks] = force_pk[peaks]
            mnf = np.maximum(np.maximum(force0, force_end), peak)
            out[PI] = (mnf, x_end, np.where(t_zero <= T, t_zero, np.nan))
        if MPI not in controllers:
            return out
        holds = early
        force_h, v_h, x_h = kp * v0, v0 * full, zero.copy()
        peaked = np.flatnonzero(~at_start)
        x_h[peaked], force_h[peaked], v_h[peaked] = x_pk[peaked], force_pk[peaked], v_pk[peaked]
        decel = (mu * force_h - F) / m
        t_rest = np.where(decel > 0, t_h + v_h / decel, np.inf)
        pi_mnf, pi_tsd = zero.copy(), zero.copy()
        pi = np.flatnonzero(~holds)
        pi_tsd[pi] = x_end[pi]
        pi_mnf[pi] = np.maximum(force0[pi], force_end[pi])
        tau_end = np.minimum(t_rest, T) - t_h
        hold_tsd = x_h + v_h * tau_end - 0.5 * np.maximum(decel, 0) * tau_end**2
        mnf = np.where(holds, force_h, pi_mnf)
        tsd = np.where(holds, hold_tsd, pi_tsd)
        t_stop = np.where(holds, t_rest, t_zero)
        out[MPI] = (mnf, tsd, np.where(t_stop <= T, t_stop, np.nan))
        return out


def _time_series(controller: Controller, plant: Plant, kp, ki, t, T: float):
    """Velocity, slip and normal force at times ``t`` for every simulation, (n, nt)."""
    _, _, _, t_zero, hold = general(controller, kp, ki, plant, T)
    tt = t[None, :]
    col = lambda x: np.asarray(x)[:, None]  # noqa: E731  (n,) -> (n, 1)
    slide = _Sliding(col(kp), col(ki), plant)  # the same formulas on an (n, nt) grid
    ts = np.minimum(tt, col(t_zero))  # PI: slides until t_zero, then frozen there
    v = np.where(tt < col(t_zero), slide.velocity(ts), 0.0)
    x = slide.slip(ts)
    f = slide.force(ts)
    if controller == MPI:
        holds, t_h, force_h, v_h, x_h, decel, t_rest = (col(a) for a in hold)
        dt = np.clip(tt, t_h, t_rest) - t_h
        v_hold = np.where(tt < t_rest, v_h - decel * dt, 0.0)
        x_hold = x_h + v_h * dt - 0.5 * decel * dt**2
        after = holds & (tt > t_h)
        v = np.where(after, v_hold, v)
        x = np.where(after, x_hold, x)
        f = np.where(after, force_h, f)
    return {"t": t, "velocity": v, "slip": x, "normal_force": f}
