"""Static and sliding friction of the pad contacts: the coefficient MuJoCo gets each
step, and when the bar counts as stuck.

MuJoCo has one friction coefficient per contact and no static coefficient, so slipmj
writes the pairs' coefficient before every step, per simulation
(``pair_friction``, expanded in a batch). Three small functions make the law:

* :func:`coefficient` picks the coefficient for the next step from the stuck state,
  the slip speed, the normal force and the plant: mu_static while stuck; while sliding,
  Coulomb's mu (paper eqs. 5-7) or the Stribeck curve at the slip speed, plus a viscous
  term as its share of the normal force (``plant.friction``, ``viscous``;
  :mod:`slipmj.core.plant`). It is the one place a friction law lives.
* :func:`update_stuck` decides stuck or sliding from what the contacts did in the step
  just taken: the pads' total friction F against the cone mu_used N of their total
  normal force N, both from the netforce contact sensors. With the noslip solver the
  friction is exactly on the cone while the bar slides and strictly inside it once the
  cone can hold the bar, so "strictly inside" (F < (1 - ``CONE_TOL``) mu_used N) is the
  stick, at the velocity's real zero crossing: no velocity threshold, no 1-D solution.
  A stuck bar slides again when F reaches the cone of mu_static.
* :func:`tangent_coefficients` turns a coefficient into the pair's two tangential
  coefficients (the contact frame's y and z, models/gripper/README.md).

The totals, not each contact, are compared with the cone: noslip may spread a held load
unevenly over redundant contacts, while the total is exact.
"""

from __future__ import annotations

import numpy as np

#: Friction within this fraction of its cone counts as on the cone: sliding (-). The
#: friction of a sliding contact is on the cone to round-off; a held bar at its
#: borderline stop (PI 10/20) sits at 99.99 % of it, so 1e-3 would call it sliding.
CONE_TOL = 1e-6  # (-)
#: A free object sticks only with its contacts slower than this (m/s): a box that slides
#: while it turns has a contact inside its cone at the turn's centre
#: (:func:`update_stuck_free`); a stop leaves 1e-4 m/s or less (1 % of the last speed).
V_SLOW = 1e-3  # (m/s)
#: ... and only where the step cut its contacts' speed to this fraction or less: a stop
#: leaves 1 % or less, a creeping object loses 2 % a step or less (-).
STOP_DROP = 0.5  # (-)
#: The pair's y coefficient is this times its z (slip) coefficient (models/gripper/README.md).
MU_Y_FACTOR = 10.0  # (-)
#: noslip's 2-D cone solve gives up unless mu_y^2 mu_z^2 / m_bar >= 1 (kg^-1 kg); the y
#: coefficient is raised where needed so that this holds with this margin (-).
NOSLIP_GUARD_MARGIN = 2.0  # (-)
#: MuJoCo's floor on friction coefficients (mjMINMU): a smaller one acts as this (-).
MJ_MIN_MU = 1e-5  # (-)


def coefficient(stuck: np.ndarray, speed: np.ndarray, plant, normal: np.ndarray) -> np.ndarray:
    """The contacts' friction coefficient for the next step, per simulation (-).

    ``mu_static`` while stuck. While sliding, Coulomb's ``mu`` (paper eqs. 5-7), or with
    ``plant.stribeck`` the Stribeck curve ``mu + (mu_static - mu) exp(-(speed /
    v_stribeck)^2)`` at the slip speed of the step just taken; a viscous term
    ``viscous * speed`` (N) is added as its share of the contacts' normal force, so that
    the contacts' friction is ``coefficient * normal``. The coefficient of a step is that
    of the speed at its start: at dt = 1e-4 s the Stribeck curve moves by less than 1e-4
    of itself per step (measured against the 1-D integrator, tests/gripper).

    Args:
      stuck: True where the bar is stuck, ``(n,)``.
      speed: |slip velocity| after the step just taken, m/s, ``(n,)``.
      plant: the per-simulation plants (:class:`~slipmj.gripper.plant_arrays.PlantArrays`:
        ``mu``, ``mu_static``, ``stribeck``, ``v_stribeck``, ``viscous``, each ``(n,)``).
      normal: the contacts' total normal force in that step, N, ``(n,)`` (0: none yet,
        and then no viscous share).
    """
    sliding = plant.mu
    if plant.stribeck is not None and plant.stribeck.any():
        drop = np.exp(-((speed / plant.v_stribeck) ** 2))
        sliding = np.where(plant.stribeck, plant.mu + (plant.mu_static - plant.mu) * drop, plant.mu)
    if plant.viscous is not None and plant.viscous.any():
        with np.errstate(divide="ignore", invalid="ignore"):
            share = np.where(normal > 0, plant.viscous * speed / normal, 0.0)
        sliding = sliding + share
    return np.where(stuck, plant.mu_static, sliding)


def on_cone(friction: np.ndarray, normal: np.ndarray, mu_used: np.ndarray) -> np.ndarray:
    """True where the contacts' total friction (N) is on the cone ``mu_used * normal`` (N).

    Without normal force there is no cone, and the bar counts as sliding.
    """
    return (normal <= 0.0) | (friction >= (1.0 - CONE_TOL) * mu_used * normal)


def update_stuck(
    stuck: np.ndarray, friction: np.ndarray, normal: np.ndarray, mu_used: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The stuck state after a step, and where it changed.

    Args:
      stuck: before the step, ``(n,)`` bool.
      friction: the pads' total friction along the slip in that step, N, ``(n,)`` (>= 0).
      normal: their total normal force, N, ``(n,)``.
      mu_used: the coefficient that step was taken with, ``(n,)``.

    Returns:
      ``(stuck, entered, left)``: the new state, where it became stuck, where it broke
      loose.
    """
    sliding = on_cone(friction, normal, mu_used)
    entered = ~stuck & ~sliding
    left = stuck & sliding & (normal > 0.0)  # a step without contact changes nothing
    return (stuck | entered) & ~left, entered, left


def update_stuck_free(
    stuck: np.ndarray,
    speed: np.ndarray,
    speed_before: np.ndarray,
    normal: np.ndarray,
    total_use: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The stuck state of a free object after a step, from its contacts' cone use and
    sliding speeds.

    As for a slide object, it sticks where its friction ends strictly inside its cones
    (the total cone use ``total_use`` below ``1 - CONE_TOL``): the velocity's zero
    crossing, in the step in which the friction can stop it. Two guards keep the cones'
    false signals out. A box that slides while it turns has a contact inside its cone at
    the centre of its turn: so the contacts must also be nearly at rest (the largest
    contact speed below ``V_SLOW``). A creeping object (an over-damped PI approaching its
    final slip) never crosses zero, its speed only shrinks by ``exp(-lambda dt)``
    (0.98-0.9999 a step) while the solver's tolerance may let a contact dip inside its
    cone: so the stop must be a drop of the speed within the step to below
    ``STOP_DROP`` of the speed before it (a stop leaves 1 % or less, measured). It
    slides again once its friction reaches the static cone (``total_use`` at least
    ``1 - CONE_TOL``) or a contact moves faster than ``V_SLOW``.

    Args:
      stuck: before the step, ``(n,)`` bool.
      speed, speed_before: the largest sliding speed over the pad contacts after the step
        and after the one before, m/s, ``(n,)``.
      normal: the pads' total normal force in that step, N, ``(n,)`` (no contact: no
        change).
      total_use: the contacts' summed cone use (``|(f_1/mu, f_2/mu, tau/mu_t)|``) over
        their summed normal force in that step, ``(n,)`` (-): 1 when every contact is on
        its cone.

    Returns:
      ``(stuck, entered, left)`` as :func:`update_stuck`.
    """
    touching = normal > 0.0
    inside = total_use < 1.0 - CONE_TOL
    stops = inside & (speed < V_SLOW) & (speed <= STOP_DROP * speed_before)
    breaking = ~inside | (speed > V_SLOW)
    entered = ~stuck & stops & touching
    left = stuck & breaking & touching
    return (stuck | entered) & ~left, entered, left


def y_floor(mass: np.ndarray) -> np.ndarray:
    """The least mu_y * mu_z for which noslip acts on a bar of ``mass`` kg, ``(n,)``."""
    return np.sqrt(NOSLIP_GUARD_MARGIN * np.asarray(mass, dtype=float))


def tangent_coefficients(mu: np.ndarray, floor: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The pair's (mu_y, mu_z) for a friction coefficient ``mu``, ``(n,)`` each.

    mu_z = mu acts along the slip. mu_y carries no load (nothing moves along y) and is
    ``MU_Y_FACTOR * mu``, raised to ``floor / mu`` (:func:`y_floor`) where a light
    coefficient or a heavy bar would leave noslip's guard unmet; a raised mu_y only makes
    the main solver's friction softer still. Below ``MJ_MIN_MU`` MuJoCo clamps a
    coefficient to it, and so does the guard here.
    """
    return np.maximum(MU_Y_FACTOR * mu, floor / np.maximum(mu, MJ_MIN_MU)), mu
