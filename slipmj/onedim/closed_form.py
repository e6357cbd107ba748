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
    F, mu, m, T = plant.driving_force, plant.mu, plant.mass, float(duration)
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

    finite = np.isfinite(stop) | (ki > 0)
    series = {}
    if t_eval is not None:
        series = _time_series(controller, plant, kp, ki, np.asarray(t_eval, float), t_zero, hold)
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


def _time_series(controller: Controller, plant: Plant, kp, ki, t, t_zero, hold):
    """Velocity, slip and normal force at times ``t`` for every simulation, (n, nt)."""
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
