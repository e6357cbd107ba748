"""The sliding PI loop as the MuJoCo loop steps it, continued to the end in closed form.

While the bar slides (v > 0) under rigid Coulomb friction, with the built-in linear PI
law, no actuator lag, no noise and no viscous or Stribeck term, one step of the MuJoCo
loop (:mod:`slipmj.gripper.loop`: semi-implicit Euler, the command of the previous
sample acting during the step, the trapezoidal integral) is the affine recurrence

    v' = v + dt (F - mu u) / m,      u = K_P v + K_I h      (the command of the step)
    h' = h + dt (v + v') / 2,        x' = x + dt v'

with ``F = m g + f_d`` the driving force (N), ``h`` the controller's integral (m) and
``x`` the slip (m). About ``h* = F / (mu K_I)`` it is linear: ``(v, h - h*)`` is
multiplied each step by ``I + D``, with

    D = [[-c K_P, -c K_I], [dt (1 - c K_P / 2), -dt c K_I / 2]],    c = mu dt / m,

whose trace is ``-c (K_P + dt K_I / 2)`` and determinant ``c dt K_I``. With its two
eigenvalues ``delta_i`` apart, ``v_j = a_1 l_1^j + a_2 l_2^j`` with ``l_i = 1 + delta_i``,
and over the ``M`` steps still to come:

* real modes (the over-damped loop): a sum of two exponentials changes sign at most once
  and has at most one extremum, so the bar never stops (never sticks) iff ``v_0 > 0``
  and ``v_M > 0``;
* complex modes (the loop oscillates): ``v_j = 2 |a| r^j cos(j theta + phi)``, positive
  to the end iff ``M theta + phi < pi / 2``; the phase then spans less than ``pi``, so
  the command, of the same form, has at most one extremum too;
* the slip still to come is ``dt sum_j v_j``, two geometric series;
* the largest and smallest commands are among ``u_0``, ``u_{M-1}`` and the integer
  neighbours of the one interior extremum of ``u_j``.

:func:`continue_sliding` gives those, exact to round-off for the recurrence. Whether
MuJoCo's own steps *are* that recurrence is the loop's to check from its steps (the
pads' contact force equal to the applied force, the bar's acceleration that of ``F`` and
the friction alone); :func:`applies` says where the recurrence is the loop's law at
all. Units: SI (m, s, N, kg).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


def applies(*, monotonic: bool, tau, viscous, stribeck, noise_psd: float) -> np.ndarray:
    """Where the recurrence is the loop's law, ``(n,)`` bool: the built-in linear PI
    (``monotonic`` False), no lag (``tau`` == 0 s), Coulomb friction (``stribeck``
    False) without a viscous term (``viscous`` == 0 N s/m), no noise (``noise_psd``
    == 0)."""
    tau, viscous, stribeck = np.broadcast_arrays(
        np.asarray(tau, float), np.asarray(viscous, float), np.asarray(stribeck, bool)
    )
    if monotonic or noise_psd != 0:
        return np.zeros(tau.shape, bool)
    return (tau == 0.0) & (viscous == 0.0) & ~stribeck


def pi_modes(kp, ki, mass, mu) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The continuous sliding PI loop's rates, roots of ``m s^2 + mu K_P s + mu K_I``
    (1/s), and its discriminant: ``(s_fast, s_slow, disc)``. With complex roots
    (``disc < 0``) both rates are their real part ``-mu K_P / (2 m)``."""
    damping, stiffness = mu * kp, mu * ki  # N s/m, N/m
    disc = damping * damping - 4.0 * mass * stiffness
    root = np.sqrt(np.maximum(disc, 0.0))
    return (-damping - root) / (2 * mass), (-damping + root) / (2 * mass), disc


#: Least separation of the two discrete modes, ``|delta_2 - delta_1| / |delta_1|`` (-):
#: closer modes (the loop at critical damping) make the two-mode form lose digits (about
#: 1e-16 over this), so such runs are not continued.
MODE_GAP = 1e-3  # (-)


@dataclass(frozen=True)
class Continuation:
    """What the rest of a sliding run does, ``(n,)`` arrays (:func:`continue_sliding`).

    Attributes:
      ok: True where the modes are apart (``MODE_GAP``) and the bar slides to the end
        (v > 0 at every step to come): the other fields hold there.
      slip: the slip after the last step, m; velocity: the velocity then, m/s.
      command_max, command_min: the largest and smallest command of the steps to come
        (the one already set included), N.
    """

    ok: np.ndarray
    slip: np.ndarray
    velocity: np.ndarray
    command_max: np.ndarray
    command_min: np.ndarray


def continue_sliding(kp, ki, mass, mu, drive, dt: float, velocity, integral, slip, steps):
    """The recurrence of the module doc from its state after a step to ``steps`` more.

    Args:
      kp, ki: gains, N s/m and N/m; mass: kg; mu: the sliding coefficient (-); drive:
        ``F``, N; all ``(n,)`` or scalars.
      dt: the step, s.
      velocity, integral, slip: v (m/s), the controller's h (m) and x (m) after the
        step just taken; the command ``K_P v + K_I h`` is the next step's.
      steps: steps still to come, ``(n,)`` integers >= 0.

    Returns:
      A :class:`Continuation`.
    """
    kp, ki, mass, mu, drive, v, h, x, m_steps = np.broadcast_arrays(
        *(
            np.asarray(a, dtype=float)
            for a in (kp, ki, mass, mu, drive, velocity, integral, slip, steps)
        )
    )
    with np.errstate(all="ignore"):
        c = mu * dt / mass
        d11, d12 = -c * kp, -c * ki
        d21, d22 = dt * (1.0 - 0.5 * c * kp), -0.5 * dt * c * ki
        trace = d11 + d22  # < 0
        det = c * dt * ki  # > 0 (K_I > 0)
        disc = trace * trace - 4.0 * det
        root = np.sqrt(disc.astype(complex))  # imaginary where the loop oscillates
        delta1 = 0.5 * (trace - root)  # the faster where real; no cancellation
        delta2 = det / delta1  # the product of the roots is det
        spiral = disc < 0  # complex conjugate modes
        apart = (disc != 0) & (ki > 0) & (np.sqrt(np.abs(disc)) >= MODE_GAP * np.abs(delta1))
        apart &= np.where(spiral, np.abs(1.0 + delta1) < 1.0, delta1.real > -1.0)
        e = h - drive / (mu * ki)  # h - h*
        gap = delta1 - delta2
        # the spectral projectors of D on (v, e): coefficients of l_1^j and l_2^j
        a1 = ((d11 - delta2) * v + d12 * e) / gap
        a2 = ((d11 - delta1) * v + d12 * e) / -gap
        b1 = (d21 * v + (d22 - delta2) * e) / gap
        b2 = (d21 * v + (d22 - delta1) * e) / -gap
        g1, g2 = kp * a1 + ki * b1, kp * a2 + ki * b2  # of the command u_j - F / mu
        log1, log2 = np.log1p(delta1), np.log1p(delta2)

        def power(log, j):
            return np.exp(j * log)

        # sum_{j=1..M} l^j = l (1 - l^M) / (1 - l), without cancellation near l = 1
        def series(delta, log):
            return (1.0 + delta) * -np.expm1(m_steps * log) / -delta

        travel = (dt * (a1 * series(delta1, log1) + a2 * series(delta2, log2))).real
        v_end = (a1 * power(log1, m_steps) + a2 * power(log2, m_steps)).real
        u_star = drive / mu

        def command(j):
            return (u_star + g1 * power(log1, j) + g2 * power(log2, j)).real

        last = np.maximum(m_steps - 1.0, 0.0)
        # real modes: the interior extremum of g1 l1^j + g2 l2^j, g1 log1 l1^j = -g2 log2 l2^j
        ratio = (-(g2 * log2) / (g1 * log1)).real
        inner = np.where(
            ratio > 0, np.log(np.where(ratio > 0, ratio, 1.0)) / (log1 - log2).real, 0.0
        )
        # complex modes: v_j = 2 |a| r^j cos(j theta + phi) with the mode of theta > 0; it
        # stays positive to the end iff M theta + phi < pi / 2 (v_0 > 0: |phi| < pi / 2),
        # a phase span under pi, so the command 2 |g| r^j cos(j theta + psi) has at most
        # one extremum there, where tan(j theta + psi) = ln r / theta
        upper = delta1.imag > 0
        lam = np.where(upper, 1.0 + delta1, 1.0 + delta2)
        theta = np.angle(lam)
        phi = np.angle(np.where(upper, a1, a2))
        psi = np.angle(np.where(upper, g1, g2))
        alpha = np.arctan(np.log(np.abs(lam)) / theta)
        turn = alpha + np.ceil((psi - alpha) / np.pi) * np.pi  # the first phase >= psi
        inner = np.where(spiral, (turn - psi) / theta, inner)
        inner = np.where(np.isfinite(inner), inner, 0.0)
        candidates = [np.zeros_like(last), last]
        for j in (np.floor(inner), np.ceil(inner)):
            candidates.append(np.clip(j, 0.0, last))
        values = np.stack([command(j) for j in candidates])
        slides = np.where(spiral, m_steps * theta + phi < 0.5 * np.pi, v_end > 0)
        ok = apart & (v > 0) & slides & np.isfinite(travel) & np.all(np.isfinite(values), 0)
    return Continuation(
        ok=ok,
        slip=x + travel,
        velocity=v_end,
        command_max=values.max(axis=0),
        command_min=values.min(axis=0),
    )
