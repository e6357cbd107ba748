"""How much more a sliding PI run can slip, and how much more force it can need.

These bounds let a long sweep end a simulation once the rest of its run cannot change its
metrics by more than a stated tolerance (:mod:`slipmj.gripper.loop` uses them for the
MuJoCo gripper). They follow from the plant and the gains alone, not from any solution.

While the bar slides (v > 0) under Coulomb friction with the linear PI law
``f = K_P v + K_I h`` (``h``, m, the controller's integral of the measured v), with no
actuator lag, no noise and no viscous friction, the slip obeys

    m v' = F - mu (K_P v + K_I h),        F = m g + f_d  (the driving force, N)

a damped oscillator about ``h* = F / (mu K_I)``. Its energy

    E = m v^2 / 2 + mu K_I (h - h*)^2 / 2            (J)

can only fall: ``E' = -mu K_P v^2 <= 0``. So from now on ``|h - h*| <= sqrt(2 E / (mu K_I))``
and ``|v| <= sqrt(2 E / m)``, which bound

* the slip still to come (the growth of h, which integrates v):
  ``R = sqrt(2 E / (mu K_I)) - (h - h*)``  (m);
* the force still to come: ``f <= F / mu + K_P sqrt(2 E / m) + sqrt(2 K_I E / mu)``  (N).

A simulation may only end by these bounds if it is also certain not to stop (stick)
later, or its stop time would be lost: :func:`pi_will_not_stop` certifies that from the
loop's modes. With real roots ``s_fast < s_slow < 0`` of ``m s^2 + mu K_P s + mu K_I``
the velocity is ``v(t) = a_f e^{s_fast t} + a_s e^{s_slow t}``; once ``a_s > 0`` and
``|a_f| <= FAST_SHARE a_s``, the slow term dominates ``v`` for ever and ``v`` never reaches
0. Near critical damping the two modes are hard to tell apart and MuJoCo's discrete
loop (its one-step delay) moves them a little, so the certificate also asks for a
damping ratio squared ``(mu K_P)^2 / (4 m mu K_I) >= ZETA2_MIN``.

A certified run also approaches h* from below (had h passed h* with v > 0, the loop
could only settle by coming back with v < 0), so its slip still to come is at most
``h* - h``, half the energy bound in the creeping tail (:func:`pi_creep_remaining`).

If the bar sticks, it stays stuck and slips no more: v can only fall to 0 where
``F - mu K_I h <= 0``, i.e. h >= h*, and there the PI force ``K_I h`` holds it by static
friction (``mu_static >= mu``), for ever, with a constant force below the bound. Both
bounds therefore hold to the end of any run, however long. They do not hold for MPI
(whose force law differs), a lag, noise, a friction law other than Coulomb, or a user's
controller; :func:`applies` says where they do.
"""

from __future__ import annotations

import numpy as np


def applies(*, monotonic: bool, tau, viscous, stribeck, noise_psd: float) -> np.ndarray:
    """Where the bounds hold, ``(n,)`` bool: the built-in linear PI (``monotonic`` False),
    no lag (``tau`` == 0 s), Coulomb friction (``stribeck`` False) without a viscous term
    (``viscous`` == 0 N s/m), no noise (``noise_psd`` == 0). K_I > 0 is
    :func:`pi_tail`'s to check."""
    tau, viscous, stribeck = np.broadcast_arrays(
        np.asarray(tau, float), np.asarray(viscous, float), np.asarray(stribeck, bool)
    )
    if monotonic or noise_psd != 0:
        return np.zeros(tau.shape, bool)
    return (tau == 0.0) & (viscous == 0.0) & ~stribeck


#: Largest share of the fast mode in v for :func:`pi_will_not_stop` (-).
FAST_SHARE = 0.1  # (-)
#: Least squared damping ratio for :func:`pi_will_not_stop` (-): the modes' rates then
#: differ by a factor of 1.56 or more.
ZETA2_MIN = 1.05  # (-)


def pi_modes(kp, ki, mass, mu) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The sliding PI loop's rates, roots of ``m s^2 + mu K_P s + mu K_I`` (1/s), and
    its discriminant: ``(s_fast, s_slow, disc)``. With complex roots (``disc < 0``)
    both rates are their real part ``-mu K_P / (2 m)``."""
    damping, stiffness = mu * kp, mu * ki  # N s/m, N/m
    disc = damping * damping - 4.0 * mass * stiffness
    root = np.sqrt(np.maximum(disc, 0.0))
    return (-damping - root) / (2 * mass), (-damping + root) / (2 * mass), disc


def pi_will_not_stop(kp, ki, mass, mu, drive, integral, velocity) -> np.ndarray:
    """True where the sliding PI loop is certain never to reach v = 0 (never stick),
    ``(n,)`` bool: over-damped with margin and its fast mode gone (module doc). Same
    arguments as :func:`pi_tail`."""
    kp, ki, mass, mu, drive, h, v = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (kp, ki, mass, mu, drive, integral, velocity))
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        s_fast, s_slow, disc = pi_modes(kp, ki, mass, mu)
        stiffness = mu * ki  # N/m
        e = h - drive / stiffness
        # e = c_f + c_s, v = c_f s_fast + c_s s_slow; a_* = c_* s_* is each mode's share of v
        a_fast = s_fast * (v - s_slow * e) / (s_fast - s_slow)
        a_slow = s_slow * (s_fast * e - v) / (s_fast - s_slow)
        ok = (disc >= (ZETA2_MIN - 1.0) * 4.0 * mass * stiffness) & (ki > 0)
        ok &= (a_slow > 0) & (np.abs(a_fast) <= FAST_SHARE * a_slow)
    return ok & np.isfinite(a_slow)


def pi_creep_remaining(ki, mu, drive, integral) -> np.ndarray:
    """``max(h* - h, 0)`` (m), the slip still to come of a run that
    :func:`pi_will_not_stop` certifies (module doc), ``(n,)``."""
    ki, mu, drive, h = (np.asarray(a, dtype=float) for a in (ki, mu, drive, integral))
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.maximum(drive / (mu * ki) - h, 0.0)


def pi_tail(kp, ki, mass, mu, drive, integral, velocity) -> tuple[np.ndarray, np.ndarray]:
    """The bounds of the module doc for the present state, ``(n,)`` each.

    Args:
      kp, ki: gains, N s/m and N/m; mass: kg; mu: sliding coefficient (-); drive: the
        driving force m g + f_d, N; integral: the controller's h, m; velocity: v, m/s.

    Returns:
      ``(remaining_slip, force)``: the most the slip can still grow (m) and the largest
      force the PI law can still command (N); ``inf`` where K_I <= 0 (no equilibrium).
    """
    kp, ki, mass, mu, drive, h, v = np.broadcast_arrays(
        *(np.asarray(a, dtype=float) for a in (kp, ki, mass, mu, drive, integral, velocity))
    )
    with np.errstate(divide="ignore", invalid="ignore"):
        stiffness = mu * ki  # N/m, the friction's spring about h*
        e = h - drive / stiffness
        energy = 0.5 * mass * v * v + 0.5 * stiffness * e * e
        reach = np.sqrt(2.0 * energy / stiffness)  # the largest |h - h*| from now on
        remaining = np.maximum(reach - e, 0.0)
        force = drive / mu + kp * np.sqrt(2.0 * energy / mass) + ki * reach
    bad = ~(ki > 0) | ~np.isfinite(remaining) | ~np.isfinite(force)
    return np.where(bad, np.inf, remaining), np.where(bad, np.inf, force)
