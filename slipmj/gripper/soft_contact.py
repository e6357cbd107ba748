"""Rung L1's pads: a stated stiffness (N/m) and damping (N s/m) as MuJoCo's solref/solimp.

MuJoCo's soft contact is a spring-damper in *acceleration* units (the direct solref form,
``solref = (-stiffness, -damping)``, modeling.rst "Solver parameters"): the reference
acceleration is ``a_ref = -(damping / d_w) v - (stiffness d(r) / d_w^2) r``, and the
regulariser of a contact row is ``R = (1 - d) / d * A_hat``, ``A_hat`` the compiler's
diagonal approximation of the row's inverse inertia: the sum of the two bodies'
translational ``body_invweight0`` (1/kg). With a constant impedance ``d = d_0 = d_w`` and
the unconstrained minimiser in the cone (computation/index.rst), a row obeys

    (1/A + 1/R) a = F_ext - (stiffness / ((1 - d) A_hat)) r - (damping / ((1 - d) A_hat)) v,

so the pad is a spring ``k = stiffness / ((1 - d) A_hat)`` and a damper
``c = damping / ((1 - d) A_hat)`` on a body whose mass MuJoCo raises by ``1/R = d / ((1 -
d) A_hat)``. Hence the conversion (:func:`solref`):

    solref = (-k (1 - d) A_hat, -c (1 - d) A_hat),    solimp = (d, d, 0.001, 0.5, 2).

A static squeeze F then presses the pad in by exactly ``F / k`` (MuJoCo's own rest
penetration ``a_u (1 - d) / stiffness``; tests/gripper/test_soft_contact.py measures it).

``d`` (:data:`IMPEDANCE`) is 0.05, so MuJoCo's added mass ``d / (1 - d)`` is 5 % of the
contact's own effective mass ``1 / A_hat``: the pad acts on (nearly) the finger's real
mass. MuJoCo's default ``d`` of 0.9 would make it 10 times heavier and slow the pad down.
The price is an explicit spring: the step must resolve the pad's frequency
``omega = sqrt(k / m)`` (:func:`max_timestep`).

Friction rows have no spring (``r = 0``): their damping ``c`` times the effective
impratio is the only thing that holds a stuck object, so a held load ``W`` shared by ``n``
pads creeps at ``W / (n c impratio_eff)`` (MuJoCo's "slow slippage"); that creep is part of
this rung and is measured (docs/ladder.md).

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
) -> None:
    """Writes the pads' solref/solimp into a compiled model (it needs ``body_invweight0``).

    Args:
      pairs: ids of the pad pairs (their two geoms' bodies give A_hat).
      geoms: ``(pad geom id, object body id)`` for pads that touch through any contact
        (the pad has the priority, so its solref/solimp are the contact's).

    Raises:
      ModelError: the step cannot resolve the pad (one line naming the fix).
    """
    dt = float(model.opt.timestep)
    limit = max_timestep(stiffness, finger_mass)
    if dt > limit * (1 + 1e-12):
        raise ModelError(
            f"pad_stiffness: {stiffness:g} N/m on {finger_mass:g} kg fingers needs a timestep "
            f"<= {limit:.3g} s (omega dt <= {MAX_OMEGA_DT}), got {dt:g} s; give a smaller "
            "timestep (gripper.timestep, --dt) or a softer pad"
        )
    for p in pairs:
        a_hat = inverse_weight(
            model,
            int(model.geom_bodyid[model.pair_geom1[p]]),
            int(model.geom_bodyid[model.pair_geom2[p]]),
        )
        model.pair_solref[p] = solref(stiffness, damping, a_hat)
        model.pair_solimp[p] = solimp()
    for g, body in geoms:
        a_hat = inverse_weight(model, int(model.geom_bodyid[g]), body)
        model.geom_solref[g] = solref(stiffness, damping, a_hat)
        model.geom_solimp[g] = solimp()
