"""What the MuJoCo gripper cannot represent, said out loud instead of returned as a number.

* **A bar too light for its fingers** (:func:`check_plants`, an error). MuJoCo softens a
  contact by the inverse masses of both bodies, and the bar's inverse mass also softens
  the pad's normal row, which pushes only the finger. Below ``MIN_BAR_TO_FINGER`` times
  the finger mass the contact cannot follow the finger and the normal force chatters.
  Measured with scaled gains (same dynamics as nominal): clean at a bar 1/170 of a finger,
  a chattering normal force (rms 50 % of the applied force) at 1/500, an MPI TSD 30 % short
  at 1/1700, a PI TSD five times too long at 1/50,000 (a 1 mg bar with 50 g fingers).
  Lighter fingers lift the limit.
* **A loop faster than the step** (:func:`check_loop`, a warning). The controller acts
  one step late; relative to a stop that takes about the loop's time constant
  ``m / (mu K_P)``, that is about ``r = dt mu K_P / m``. (Euler's slip bias, as large,
  is removed by the trapezoid TSD.) Measured over the paper's variations (``slipmj
  crossval --variations --timestep``): worst TSD error about 0.4 r (1.4 % at
  r = 0.035, 2.8 % at r = 0.07, both at v0 = 3 m/s), MNF about 0.1 r. ``LOOP_WARN``
  (0.1) is past the measured range, where TSD may leave the cross-validation's 3 %;
  from r = 1 on, the bar stops within one step and MuJoCo's answer is meaningless
  (measured: a 1 g bar under MPI K_P = 20, r = 1.4, slipped -1 um, i.e. upwards).
* **Commands beyond the actuator's range** (:func:`warn_saturation`): MuJoCo clamps the
  command to the ctrlrange; MNF is the force applied, the warning says how many
  simulations saturated and the largest command.
* **Slip against the driving force** (:func:`flag_backwards`): the bar cannot move up
  while m g + f_d >= 0; where MuJoCo says it did, the run is marked diverged (its
  numbers NaN) and a warning says so.
* **The coupled solver where noslip's guard needs a larger y coefficient**
  (:func:`check_plants`, a warning): light friction or a heavy bar, see
  :func:`slipmj.gripper.friction.tangent_coefficients`; the coupled solver's cone
  coupling is then weaker than its nominal impratio says.
"""

from __future__ import annotations

import warnings

import numpy as np

from slipmj.errors import PlantError
from slipmj.gripper import friction
from slipmj.gripper.plant_arrays import PlantArrays
from slipmj.gripper.settings import GripperSettings

#: The bar must weigh at least this fraction of one finger (-), see the module doc.
MIN_BAR_TO_FINGER = 0.01  # (-)
#: dt / (loop time constant) beyond the measured range (worst TSD 2.8 % up to 0.0875) (-).
LOOP_WARN = 0.1  # (-)
#: Worst TSD error per unit of that ratio, measured (-).
LOOP_ERROR_PER_RATIO = 0.4  # (-)
#: A slip below this (m) with a downward driving force is the solver pushing the bar up.
BACKWARDS_SLIP = -1e-9  # (m)


def check_plants(params: PlantArrays, settings: GripperSettings, finger_mass: float) -> None:
    """Refuses bars too light for the fingers (``finger_mass`` kg each, the built model's);
    warns where the coupled solver's y coefficient must be raised. Raises PlantError (key
    ``mass``)."""
    light = params.mass < MIN_BAR_TO_FINGER * finger_mass
    if light.any():
        raise PlantError(
            "mass",
            f"{float(params.mass[light].min()):g} kg is too light for the MuJoCo "
            f"gripper's {finger_mass:g} kg fingers: the bar must weigh at least "
            f"{MIN_BAR_TO_FINGER:g} of a finger ({MIN_BAR_TO_FINGER * finger_mass:g} "
            "kg), or the contact cannot follow the fingers (models/gripper/README.md); give "
            "lighter fingers (GripperSettings(finger_mass=...))",
        )
    if settings.contact == "coupled":
        floor = friction.y_floor(params.mass)
        mu = np.minimum(params.mu, params.mu_static)
        lifted = friction.tangent_coefficients(mu, floor)[0] > friction.MU_Y_FACTOR * mu
        if lifted.any():
            warnings.warn(
                f"contact 'coupled': {int(lifted.sum())} simulation(s) have friction so low or "
                "a bar so heavy that noslip needs a larger y coefficient, which weakens the "
                "coupled solver's cone coupling below its impratio (models/gripper/README.md)",
                stacklevel=3,
            )


def loop_ratio(kp, ki, params: PlantArrays, dt: float) -> np.ndarray:
    """dt over the loop's fastest time constant, ``(n,)`` (-): max of ``dt mu K_P / m``
    and ``dt sqrt(mu K_I / m)``."""
    rate = np.maximum(
        params.mu * np.asarray(kp) / params.mass, np.sqrt(params.mu * np.asarray(ki) / params.mass)
    )
    return dt * rate


def check_loop(kp, ki, params: PlantArrays, dt: float) -> None:
    """Warns where the closed loop is too fast for the time step (see the module doc)."""
    r = loop_ratio(kp, ki, params, dt)
    fast = r > LOOP_WARN
    if fast.any():
        worst = float(r.max())
        what = (
            "MuJoCo's answer is meaningless (the bar stops within one step)"
            if worst >= 1
            else f"expect TSD errors up to about {100 * LOOP_ERROR_PER_RATIO * worst:.2g} %"
        )
        warnings.warn(
            f"{int(fast.sum())} simulation(s) have a control loop faster than the MuJoCo "
            f"step allows: dt mu K_P / m up to {worst:.3g} (> {LOOP_WARN:g}); {what}; use a "
            f"timestep below {dt * LOOP_WARN / worst:.2g} s",
            stacklevel=3,
        )


def warn_saturation(result) -> None:
    """One warning if any command exceeded the actuator's range (MNF is the clamped force)."""
    saturated = np.asarray(result.extras.get("saturated", ()), dtype=bool)
    if saturated.any():
        largest = float(np.max(result.extras["mnf_command"][saturated]))
        warnings.warn(
            f"{int(saturated.sum())} of {saturated.size} simulation(s) commanded more than the "
            f"actuator's range (largest command {largest:.4g} N); their MNF is the force it "
            "applied, at most the top of its ctrlrange",
            stacklevel=3,
        )


def flag_backwards(result, params: PlantArrays) -> None:
    """Marks runs whose bar moved up against a downward driving force as diverged (NaN
    metrics), with a warning. Changes ``result``'s arrays in place."""
    down = params.mass * params.gravity + params.disturbance >= 0
    slip = result.extras["tsd_euler"]  # the bar's position, not the trapezoid estimate
    back = down & (slip < BACKWARDS_SLIP) & ~result.diverged
    if back.any():
        warnings.warn(
            f"{int(back.sum())} simulation(s) slipped upwards (least slip "
            f"{float(slip[back].min()):.3g} m) against the driving force m g + f_d: "
            "MuJoCo's solver cannot represent them; marked diverged",
            stacklevel=3,
        )
        result.diverged[back] = True
        for values in (result.mnf, result.tsd, result.stop_time, result.extras["tsd_euler"]):
            values[back] = np.nan
        result.finite_slip[back] = False


#: The pads' measured contact normal force and the force the model transmits to them may
#: differ by this fraction of the latter before a run says so (-).
PAD_FORCE_TOL = 1e-2  # (-)


def warn_pad_force(result, settings: GripperSettings, params: PlantArrays) -> None:
    """One warning where the pads' peak normal force, as their contact sensors measured it
    (``mnf_contact``), is more than ``PAD_FORCE_TOL`` off the MNF the run reports (the
    force the actuators make the pads press, through the scene's force map); only for the
    rigid contact solver (with ``coupled`` and ``soft`` the measured force chatters around
    it, as documented), and one where, without a lag or saturation, the reported MNF is
    more than that off the command."""
    x = result.extras
    mnf, measured, command = result.mnf, x.get("mnf_contact"), x.get("mnf_command")
    if measured is None or command is None:
        return
    ok = np.isfinite(mnf) & ~np.asarray(x.get("dropped", np.zeros_like(mnf, bool)), bool)
    if settings.contact == "noslip":
        off = ok & (np.abs(measured - mnf) > PAD_FORCE_TOL * np.abs(mnf))
        if off.any():
            i = int(np.flatnonzero(off)[np.argmax(np.abs(measured - mnf)[off] / mnf[off])])
            bounced = int(np.asarray(x.get("pad_off_steps", np.zeros_like(mnf)))[i])
            cause = (
                f"a pad left the object on {bounced} step(s) while pressed and came back: a "
                "bounce (a collision, a fingertip that rocks, or a linkage that gives more "
                "under load than its pads' contact: docs/menagerie.md)"
                if bounced
                else "the pads never left the object: the scene's force map does not "
                "describe what they press"
            )
            warnings.warn(
                f"{int(off.sum())} simulation(s): the pads' measured peak normal force is more "
                f"than {100 * PAD_FORCE_TOL:g} % off the reported MNF (worst: measured "
                f"{measured[i]:.4g} N, reported {mnf[i]:.4g} N): {cause}; mnf_contact is "
                "the measured one",
                stacklevel=3,
            )
    tau = np.asarray(params.tau, float)
    free = ok & (tau == 0) & ~np.asarray(x.get("saturated", np.zeros_like(mnf, bool)), bool)
    off = free & (np.abs(command - mnf) > PAD_FORCE_TOL * np.abs(command))
    if off.any():
        i = int(np.flatnonzero(off)[np.argmax(np.abs(command - mnf)[off] / command[off])])
        warnings.warn(
            f"{int(off.sum())} simulation(s): the pads' peak normal force is more than "
            f"{100 * PAD_FORCE_TOL:g} % off the peak command without a lag or saturation "
            f"(worst: pads {mnf[i]:.4g} N, command {command[i]:.4g} N): the force map moved "
            "during the run",
            stacklevel=3,
        )


def warn_strays(result, labels) -> None:
    """One warning naming the geoms other than the pads that touched the object while it
    was held (their friction is the model's own, not slipmj's law)."""
    touched = np.asarray(result.extras.get("stray_geoms", np.zeros((result.n, 0), bool)))
    if touched.size == 0 or not touched.any():
        return
    hits = np.asarray(touched.any(axis=0), bool).tolist()
    names = [label for label, hit in zip(labels, hits) if hit]
    warnings.warn(
        f"{int(touched.any(axis=1).sum())} simulation(s): {', '.join(names)} touched the held "
        "object: not a listed pad, so its friction is the model's own, not slipmj's law "
        "(list it under the scene's pads, or keep it off the object)",
        stacklevel=3,
    )
