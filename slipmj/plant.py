"""The paper's physical setup: a body held by two fingers, slipping under gravity.

Equation of motion along the slip direction (paper eq. 2), v > 0 downwards:

    m v' = m g + f_d - f_f

with Coulomb friction (eqs. 5-7): while sliding ``f_f = mu f_n sgn(v)``; at v = 0
the body sticks if ``mu_static f_n >= |m g + f_d|`` and otherwise slides off in the
direction of ``m g + f_d``. ``f_n`` is the total normal force the gripper applies
and ``mu`` the coefficient of the whole grasp (see models/gripper/README.md for how that
maps onto two pads).

Actuator (eq. 14): the paper prints ``f_n' = -(1/T) f_n + u``, whose steady-state
gain is T rather than 1, so a commanded 10 N would settle at 0.5 N with T = 0.05 s.
slipmj implements the unity-gain first-order lag ``T f_n' = u - f_n`` instead (the
usual reading of "actuator with time constant T"); ``tau = 0`` is the ideal
actuator, ``f_n = u``.

Sensor: the controller sees ``v + w`` where ``w`` is band-limited white noise
(:mod:`slipmj.noise`).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

#: Nominal values of the paper (Sec. III-B).
NOMINAL_MASS = 1.0  # (kg)
NOMINAL_GRAVITY = 9.81  # (m/s^2)
NOMINAL_MU = 0.7  # sliding friction coefficient (-)
NOMINAL_MU_STATIC = 1.0  # static friction coefficient (-)
NOMINAL_V0 = 1.0  # initial slip velocity (m/s)
NOMINAL_DURATION = 10.0  # length of one run (s)
#: Sample time of the band-limited white noise. The paper does not state it; 0.1 s
#: is the default of Simulink's "Band-Limited White Noise" block, which the paper's
#: wording ("band-limited white noise" with a power spectral density) names.
DEFAULT_NOISE_DT = 0.1  # (s)


class PlantError(ValueError):
    """A plant parameter is out of its physical range; ``key`` names it."""

    def __init__(self, key: str, message: str):
        super().__init__(f"{key}: {message}")
        self.key = key
        self.reason = message


@dataclass(frozen=True)
class Plant:
    """Body, friction, actuator and sensor of one simulation.

    Attributes:
      mass: body mass m, kg (> 0).
      gravity: gravitational acceleration g along the slip direction, m/s^2 (>= 0).
      mu: sliding friction coefficient of the grasp (> 0).
      mu_static: static friction coefficient (>= mu).
      v0: slip velocity at t = 0, m/s (>= 0: the body starts slipping downwards).
      disturbance: constant extra force f_d along the slip direction, N.
      tau: actuator time constant T_act, s (>= 0; 0 = ideal actuator).
      noise_psd: power spectral density of the velocity-sensor noise, (m/s)^2/Hz (>= 0).
      noise_dt: sample (hold) time of that noise, s (> 0).
      seed: seed of the noise generator.
    """

    mass: float = NOMINAL_MASS
    gravity: float = NOMINAL_GRAVITY
    mu: float = NOMINAL_MU
    mu_static: float = NOMINAL_MU_STATIC
    v0: float = NOMINAL_V0
    disturbance: float = 0.0
    tau: float = 0.0
    noise_psd: float = 0.0
    noise_dt: float = DEFAULT_NOISE_DT
    seed: int = 0

    def __post_init__(self):
        for field in dataclasses.fields(self):
            value = getattr(self, field.name)
            if field.name == "seed":
                if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                    raise PlantError("seed", f"expected an integer >= 0, got {value!r}")
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)):
                raise PlantError(field.name, f"expected a number, got {value!r}")
            if not math.isfinite(value):
                raise PlantError(field.name, f"expected a finite number, got {value!r}")
            object.__setattr__(self, field.name, float(value))  # 2 and 2.0 behave alike
        positive = {"mass": "kg", "mu": "(-)", "noise_dt": "s"}
        for key, unit in positive.items():
            if getattr(self, key) <= 0:
                raise PlantError(key, f"expected a value > 0 {unit}, got {getattr(self, key)!r}")
        nonnegative = {"gravity": "m/s^2", "v0": "m/s", "tau": "s", "noise_psd": "(m/s)^2/Hz"}
        for key, unit in nonnegative.items():
            if getattr(self, key) < 0:
                raise PlantError(key, f"expected a value >= 0 {unit}, got {getattr(self, key)!r}")
        if self.mu_static < self.mu:
            raise PlantError(
                "mu_static",
                f"expected a value >= mu = {self.mu} (static friction is at least sliding "
                f"friction), got {self.mu_static!r}",
            )

    @property
    def driving_force(self) -> float:
        """m g + f_d, the force that makes the body slip, N."""
        return self.mass * self.gravity + self.disturbance

    @property
    def is_deterministic(self) -> bool:
        """True when the sensor is noise-free."""
        return self.noise_psd == 0.0

    def replace(self, **changes) -> "Plant":
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def scaled_friction(self, factor: float) -> "Plant":
        """Both friction coefficients times ``factor`` (the paper's +-20 % study)."""
        return self.replace(mu=self.mu * factor, mu_static=self.mu_static * factor)
