"""Soft pads: a stated normal stiffness (N/m) and damping (N s/m) as MuJoCo's solref/solimp,
with friction rows the step resolves (``contact="soft"``) or MuJoCo's regularised friction
(``contact="soft-regularised"``).

**The normal row.** MuJoCo's soft contact is a spring-damper in *acceleration* units (the
direct solref form, ``solref = (-stiffness, -damping)``, modeling.rst "Solver
parameters"): the reference acceleration is ``a_ref = -b v - k r`` with ``b = damping /
d_w`` and ``k = stiffness d(r) / d_w^2``, and the regulariser of a contact row is ``R = (1
- d) / d * A_hat``, ``A_hat`` the compiler's diagonal approximation of the row's inverse
inertia: the sum of the two bodies' translational ``body_invweight0`` (1/kg). With a
constant impedance ``d = d_0 = d_w`` and the unconstrained minimiser in the cone
(computation/index.rst), a row obeys

    (1/A + 1/R) a = F_ext - (stiffness / ((1 - d) A_hat)) r - (damping / ((1 - d) A_hat)) v,

so the pad is a spring ``k = stiffness / ((1 - d) A_hat)`` and a damper ``c = damping /
((1 - d) A_hat)`` on a body whose mass MuJoCo raises by ``1/R = d / ((1 - d) A_hat)``.
Hence the conversion (:func:`solref`):

    solref = (-k (1 - d) A_hat, -c (1 - d) A_hat),    solimp = (d, d, 0.001, 0.5, 2).

A static squeeze F then presses the pad in by exactly ``F / k`` (MuJoCo's own rest
penetration ``a_u (1 - d) / stiffness``; tests/gripper/test_soft_contact.py measures it).
``d`` (:data:`IMPEDANCE`) is 0.05, so MuJoCo's added mass ``d / (1 - d)`` is 5 % of the
contact's own effective mass ``1 / A_hat``: the pad acts on (nearly) the finger's real
mass. The spring is explicit, so the step must resolve the pad's frequency ``omega =
sqrt(k / m)`` (:func:`max_timestep`).

**The friction rows** have no spring (``r = 0``, modeling.rst "Friction"): a row relaxes
its slip velocity as ``dv/dt = -b v`` through the same reference acceleration, with the
normal row's ``b`` unless the pair has its own ``solreffriction``. Over one step of the
regularised row the slip velocity is multiplied by ``1 - g``, ``g = b dt A / (A + R)``,
and a held load ``W`` shared by ``n`` rows leaves a steady slip ``v = (W / n) R / b``
(MuJoCo's "slow slippage", modeling.rst; the tendon section's ``tau_creep = (1 - d_0) /
d_0 / b`` is the same law).

* ``"soft-regularised"`` keeps the normal row's damping, ``b = c (1 - d) A_hat / d``:
  ``b dt = 14.1`` for the default pad (1e5 N/m, critical on 50 g fingers, at 0.25 ms),
  which no step-resolved solver follows (with noslip's R = 0 the slip overshoots 13-fold
  a step and the cone clips it into a limit cycle), and the regulariser leaves a held load
  a creep ``W / (n c impratio_eff)`` = 34.7 mm/s for a 1 kg bar on two pads at any
  squeeze. That creep is a property of MuJoCo's regularised friction at this damping, not
  of soft fingers: a real pad that holds does not slide.
* ``"soft"`` gives each pad pair's friction rows their own direct-form
  ``solreffriction`` with ``b dt = 1`` (:func:`friction_solref`; :data:`FRICTION_B_DT`):
  the step undoes a slip velocity in one step, the fastest a step can follow without
  overshooting. The scene's Coulomb recipe (its ``noslip`` solver's impratio and noslip
  passes) then computes the friction without softness on the pair's cone, so a held
  object does not creep (1e-19 m/s measured) while the normal row is untouched: the
  penetration stays ``F / k``, and a bar sliding under a constant squeeze keeps its
  normal force to 4e-10 rms.

Pads that touch through dynamic contacts (a scene's ``contacts: geoms``) have no
``solreffriction`` in MuJoCo: their friction rows take the normal row's ``b``. There
``"soft"`` picks the impedance that makes that ``b`` the resolved one, ``b dt = 1``:
``d / (1 - d) = c A_hat dt`` (:func:`resolved_impedance`). The added mass ``1/R`` is then
``c dt``, and ``(1/A + c dt) a = F - k r - c v`` is the same pad with its damper taken at
the end of the step (implicit), so k and c are still the pad's; a pad without damping
cannot resolve its friction this way and is refused.

Units: N/m, N s/m, kg, s.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from slipmj.errors import ModelError

if TYPE_CHECKING:  # importing slipmj must not import MuJoCo (settings.py imports this)
    import mujoco

#: The pads' constant impedance d (-): MuJoCo's regularisation adds d / (1 - d) = 5.3 % to
#: the contact's effective mass (module doc).
IMPEDANCE = 0.05  # (-)
#: solimp's width, midpoint, power: irrelevant with d_0 = d_w (a constant impedance).
SOLIMP_TAIL = (0.001, 0.5, 2.0)
#: The default pad stiffness (N/m): a rubber-covered fingertip, 0.2 mm in at 20 N.
DEFAULT_PAD_STIFFNESS = 1e5  # (N/m)
#: The largest omega * dt (-) at which a critically damped explicit spring-damper stays
#: stable is 2 (sqrt(2) - 1) = 0.83 (semi-implicit Euler, zeta = 1); this keeps a margin.
MAX_OMEGA_DT = 0.5  # (-)
#: The friction rows' velocity decay per step, b dt (-), of contact "soft": a slip
#: velocity is undone in one step (module doc).
FRICTION_B_DT = 1.0  # (-)
#: The ways a soft pad's friction rows are solved (GripperSettings.contact): "resolved"
#: (b dt = 1 and the scene's Coulomb recipe) or MuJoCo's "regularised" friction.
RESOLVED, REGULARISED = "resolved", "regularised"


def critical_damping(stiffness: float, mass: float) -> float:
    """Critical damping 2 sqrt(k m) of a pad of ``stiffness`` N/m on ``mass`` kg (N s/m)."""
    return 2.0 * math.sqrt(stiffness * mass)


def inverse_weight(model: mujoco.MjModel, body1: int, body2: int) -> float:
    """MuJoCo's diagonal approximation A_hat of a contact row between two bodies (1/kg):
    the sum of their translational ``body_invweight0`` (what the regulariser uses)."""
    return float(model.body_invweight0[body1, 0] + model.body_invweight0[body2, 0])


def solref(stiffness: float, damping: float, a_hat: float, d: float = IMPEDANCE) -> np.ndarray:
    """The direct-form solref (-stiffness', -damping') that makes MuJoCo's contact a pad of
    ``stiffness`` N/m and ``damping`` N s/m on a row of inverse weight ``a_hat`` 1/kg."""
    scale = (1.0 - d) * a_hat
    return np.array([-stiffness * scale, -damping * scale])


def solimp(d: float = IMPEDANCE) -> np.ndarray:
    """A constant impedance ``d`` (solimp d_0 = d_w)."""
    return np.array([d, d, *SOLIMP_TAIL])


def friction_solref(timestep: float, d: float = IMPEDANCE) -> np.ndarray:
    """A pair's direct-form ``solreffriction`` whose friction rows have ``b dt =
    FRICTION_B_DT`` at ``timestep`` s, for the pads' impedance ``d``: ``b = damping' /
    d_w`` (modeling.rst), so damping' = d b. The first entry (a stiffness) is ignored on
    friction rows (r = 0); 0 keeps the direct form."""
    return np.array([0.0, -d * FRICTION_B_DT / timestep])


def friction_damping_per_step(damping: float, a_hat: float, timestep: float, d: float) -> float:
    """b dt (-) of friction rows that reuse a pad's normal damping (``solref`` with
    ``damping`` N s/m, impedance ``d``): ``c (1 - d) A_hat dt / d`` (module doc)."""
    return damping * (1.0 - d) * a_hat * timestep / d


def resolved_impedance(damping: float, a_hat: float, timestep: float) -> float:
    """The constant impedance d (-) at which a pad's normal damping ``damping`` N s/m also
    gives its friction rows ``b dt = FRICTION_B_DT``: ``d / (1 - d) = c A_hat dt / b dt``
    (dynamic contacts, which have no solreffriction; module doc)."""
    x = damping * a_hat * timestep / FRICTION_B_DT
    return x / (1.0 + x)


def max_timestep(stiffness: float, mass: float) -> float:
    """The largest step (s) that resolves a pad of ``stiffness`` N/m on ``mass`` kg
    (:data:`MAX_OMEGA_DT` / omega)."""
    return MAX_OMEGA_DT / math.sqrt(stiffness / mass)


def apply(
    model: mujoco.MjModel,
    stiffness: float,
    damping: float,
    finger_mass: float,
    pairs: list[int],
    geoms: list[tuple[int, int]],
    friction: str = RESOLVED,
) -> None:
    """Writes the pads' solref/solimp (and solreffriction) into a compiled model (it needs
    ``body_invweight0``).

    Args:
      pairs: ids of the pad pairs (their two geoms' bodies give A_hat).
      geoms: ``(pad geom id, object body id)`` for pads that touch through any contact
        (the pad has the priority, so its solref/solimp are the contact's).
      friction: :data:`RESOLVED` (``contact="soft"``) or :data:`REGULARISED`.

    Raises:
      ModelError: the step cannot resolve the pad, or a pad touching through dynamic
        contacts has no damping to resolve its friction with (one line naming the fix).
    """
    dt = float(model.opt.timestep)
    limit = max_timestep(stiffness, finger_mass)
    if dt > limit * (1 + 1e-12):
        raise ModelError(
            f"pad_stiffness: {stiffness:g} N/m on {finger_mass:g} kg fingers needs a timestep "
            f"<= {limit:.3g} s (omega dt <= {MAX_OMEGA_DT}), got {dt:g} s; give a smaller "
            "timestep (gripper.timestep, --dt) or a softer pad"
        )
    resolved = friction == RESOLVED
    for p in pairs:
        a_hat = inverse_weight(
            model,
            int(model.geom_bodyid[model.pair_geom1[p]]),
            int(model.geom_bodyid[model.pair_geom2[p]]),
        )
        model.pair_solref[p] = solref(stiffness, damping, a_hat)
        model.pair_solimp[p] = solimp()
        if resolved:
            model.pair_solreffriction[p] = friction_solref(dt)
    if geoms and resolved and not damping > 0:
        raise ModelError(
            "pad_damping: the pads touch through dynamic contacts, whose friction rows take "
            "the normal row's damping, so contact 'soft' needs a damping > 0 N s/m to "
            f"resolve them, got {damping:g}; give pad_damping > 0 (or contact "
            "'soft-regularised')"
        )
    for g, body in geoms:
        a_hat = inverse_weight(model, int(model.geom_bodyid[g]), body)
        d = resolved_impedance(damping, a_hat, dt) if resolved else IMPEDANCE
        model.geom_solref[g] = solref(stiffness, damping, a_hat, d)
        model.geom_solimp[g] = solimp(d)
