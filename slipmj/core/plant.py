"""The paper's physical setup: a body held by two fingers, slipping under gravity.

Equation of motion along the slip direction (paper eq. 2), v > 0 downwards:

    m v' = m g + f_d - f_f

with Coulomb friction (eqs. 5-7): while sliding ``f_f = mu f_n sgn(v)``; at v = 0
the body sticks if ``mu_static f_n >= |m g + f_d|`` and otherwise slides off in the
direction of ``m g + f_d``.

Friction laws beyond the paper (``friction``; the paper names them as future work):

* ``"coulomb"`` (default): as above.
* ``"stribeck"``: while sliding ``f_f = (mu + (mu_static - mu) exp(-(v / v_stribeck)^2))
  f_n sgn(v)``: the coefficient falls smoothly from mu_static at rest to mu once the slip
  is much faster than ``v_stribeck`` (m/s); sticking is as Coulomb's (mu_static at v = 0).

Either law may add a viscous term ``viscous * v`` (``viscous`` = sigma_2 in N s/m,
independent of the normal force). Only Coulomb without viscous friction is linear between
events, so only it has exact solutions (:mod:`slipmj.onedim`); the others run on the
integrator. ``f_n`` is the total normal force the gripper applies
and ``mu`` the coefficient of the whole grasp (see models/gripper/README.md for how that
maps onto two pads). The paper's eq. 5 writes the stick test with ``f_d`` alone; with
``f_d = 0`` that would let a stuck body fall, so slipmj uses ``|m g + f_d|``.

Actuator (eq. 14): the paper prints ``f_n' = -(1/T) f_n + u``, whose steady-state
gain is T rather than 1, so a commanded 10 N would settle at 0.5 N with T = 0.05 s.
slipmj implements the unity-gain first-order lag ``T f_n' = u - f_n`` instead (the
usual reading of "actuator with time constant T"); ``tau = 0`` is the ideal
actuator, ``f_n = u``.

Initial state of the lag (``lag_start``, only with ``tau > 0``):

* ``"zero"`` (default): ``f_n(0) = 0``. The fingers start from no force and the lag
  builds it up, as a first-order transfer function starts from zero state. This is
  what a lag changes: the body first accelerates under gravity while the force catches
  up with the command.
* ``"command"``: ``f_n(0) = u(0) = K_P (v0 + w(0))``, the actuator already charged with
  the controller's first output. The lag then only filters later changes of the command;
  for most MPI gains (whose PI output falls at once) it changes nothing at all.

Sensor: the controller sees ``v + w`` where ``w`` is band-limited white noise
(:mod:`slipmj.core.noise`).

Each field of :class:`Plant` carries its unit, range and help text as metadata
(:class:`~slipmj.core.quantity.Quantity`): the command-line options, the experiment
schema and the figure labels are all made from it, so a field is described once.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from slipmj.core.quantity import Quantity, checked, field, quantities
from slipmj.errors import FieldError, PlantError

#: Nominal values of the paper (Sec. III-B); g is slipmj's choice (the paper gives none).
NOMINAL_MASS = 1.0  # (kg)
NOMINAL_GRAVITY = 9.81  # (m/s^2)
NOMINAL_MU = 0.7  # sliding friction coefficient (-)
NOMINAL_MU_STATIC = 1.0  # static friction coefficient (-)
NOMINAL_V0 = 1.0  # initial slip velocity (m/s)
NOMINAL_DURATION = 10.0  # length of one run (s)
#: Sample time of the band-limited white noise. The paper says "band-limited white
#: noise" with a power spectral density and gives no sample time: 0.1 s is slipmj's
#: choice (``noise_dt`` changes it; experiments/noise_dt_mpi.yaml shows its effect).
DEFAULT_NOISE_DT = 0.1  # (s)
#: Shortest actuator lag a plant may have, s (0, no lag, aside): a thousandth of the
#: loop's fastest time scale on the paper's grid (m / (mu K_P) >= 14 ms). Below about
#: 1e-10 s the piecewise-exact solver's event walk did not end, and at 1e-20 s it gave
#: a wrong answer (TSD 0.80 m where the lag-free plant slips 0.12 m).
MIN_TAU = 1e-6  # (s)
#: Initial states of the actuator lag (see the module doc); the first is the default.
LAG_STARTS = ("zero", "command")
#: Friction laws (see the module doc); the first, the paper's, is the default.
FRICTION_LAWS = ("coulomb", "stribeck")
#: Stribeck velocity: the slip speed over which friction falls from static to sliding.
#: A common order of magnitude for dry contacts (1 cm/s); the paper has no Stribeck law.
DEFAULT_V_STRIBECK = 0.01  # (m/s)


#: Upper bounds of the plant's fields, each where a larger value is no longer a grasp a
#: gripper makes (and the solvers' arithmetic would leave the range their results are
#: checked in: 1e300 kg gave TSD 0 m, a viscous 1e300 N s/m a TSD that is not a number).
#: Mass: 10 t, beyond any gripper's payload (the heaviest industrial arms lift about 2 t)
#: (kg).
MAX_MASS = 1e4  # (kg)
#: Gravity: 1,000 m/s^2, 40 times Jupiter's surface gravity (m/s^2).
MAX_GRAVITY = 1e3  # (m/s^2)
#: Friction coefficients: 10, beyond any dry contact's (soft rubber on a rough surface
#: reaches about 4) (-).
MAX_MU = 10.0  # (-)
#: Slip speeds (v0, the Stribeck velocity): 100 m/s, ten times a body's speed after a
#: second of free fall (the paper's v0: 1-3 m/s) (m/s).
MAX_SPEED = 100.0  # (m/s)
#: Viscous friction: 1e6 N s/m, which stops a 1 kg body's slip within a microsecond (a
#: lubricated contact's is below 1e3 N s/m) (N s/m).
MAX_VISCOUS = 1e6  # (N s/m)
#: The constant extra force: 1e6 N either way, 100 times the largest mass's weight (N).
MAX_DISTURBANCE = 1e6  # (N)
#: Actuator time constant: 100 s, ten times the paper's runs; an actuator that slow
#: does not act within them (the paper's: 0.05, 0.1 s) (s).
MAX_TAU = 100.0  # (s)
#: Sensor noise PSD: 1 (m/s)^2/Hz, 10^4 times the paper's largest (1e-4); held 0.1 s its
#: samples' standard deviation is already 3.2 m/s, three times the initial slip: a
#: sensor that reads noise only ((m/s)^2/Hz).
MAX_NOISE_PSD = 1.0  # ((m/s)^2/Hz)
#: The noise's hold time: 100 s, ten times the paper's runs (one sample for all) (s).
MAX_NOISE_DT = 100.0  # (s)


@dataclass(frozen=True)
class Plant:
    """Body, friction, actuator and sensor of one simulation (SI units throughout).

    Construct with keywords; every field is checked against its Quantity
    (:func:`quantity`), and ``mu_static >= mu``. Errors are :class:`PlantError`.
    """

    mass: float = field(
        NOMINAL_MASS, "kg", "body mass m", low=0, low_open=True, high=MAX_MASS, symbol="$m$"
    )
    gravity: float = field(
        NOMINAL_GRAVITY,
        "m/s^2",
        "gravitational acceleration g",
        low=0,
        high=MAX_GRAVITY,
        symbol="$g$",
    )
    mu: float = field(
        NOMINAL_MU,
        "",
        "sliding friction coefficient",
        low=0,
        low_open=True,
        high=MAX_MU,
        symbol=r"$\mu$",
    )
    mu_static: float = field(
        NOMINAL_MU_STATIC,
        "",
        "static friction coefficient (>= mu)",
        low=0,
        low_open=True,
        high=MAX_MU,
        symbol=r"$\mu_{st}$",
    )
    friction: str = field(
        FRICTION_LAWS[0],
        "",
        "friction law: coulomb (the paper's), or "
        "stribeck (mu falls from mu_static to mu over v_stribeck)",
        choices=FRICTION_LAWS,
        symbol="friction",
    )
    v_stribeck: float = field(
        DEFAULT_V_STRIBECK,
        "m/s",
        "Stribeck velocity of the stribeck law",
        low=0,
        low_open=True,
        high=MAX_SPEED,
        symbol="$v_s$",
    )
    viscous: float = field(
        0.0,
        "N s/m",
        "viscous friction coefficient sigma_2, any law",
        low=0,
        high=MAX_VISCOUS,
        symbol=r"$\sigma_2$",
    )
    v0: float = field(
        NOMINAL_V0, "m/s", "initial slip velocity", low=0, high=MAX_SPEED, symbol="$v_0$"
    )
    disturbance: float = field(
        0.0,
        "N",
        "constant extra force along the slip",
        low=-MAX_DISTURBANCE,
        high=MAX_DISTURBANCE,
        symbol="$f_d$",
    )
    tau: float = field(
        0.0,
        "s",
        "actuator time constant T_act; 0 = ideal actuator",
        low=0,
        high=MAX_TAU,
        symbol="$T_{act}$",
    )
    lag_start: str = field(
        LAG_STARTS[0],
        "",
        "applied force at t = 0 with lag: zero, or the first command",
        choices=LAG_STARTS,
        symbol="lag start",
    )
    noise_psd: float = field(
        0.0,
        "(m/s)^2/Hz",
        "velocity-sensor noise PSD (paper: 1e-5, 1e-4)",
        low=0,
        high=MAX_NOISE_PSD,
        symbol="PSD",
    )
    noise_dt: float = field(
        DEFAULT_NOISE_DT,
        "s",
        "sample (hold) time of the noise",
        low=0,
        low_open=True,
        high=MAX_NOISE_DT,
        symbol=r"$T_s$",
    )
    seed: int = field(0, "", "seed of the noise generator", low=0, integer=True, symbol="seed")

    def __post_init__(self):
        try:
            checked(self)
        except FieldError as err:
            raise PlantError(err.key, err.reason) from None
        if 0 < self.tau < MIN_TAU:
            raise PlantError(
                "tau",
                f"expected 0 (an ideal actuator) or at least {MIN_TAU:g} s, got {self.tau!r} "
                "(a lag that short changes nothing the loop can see, and the exact solver's "
                "exponentials in t / T_act lose their precision)",
            )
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
    def is_coulomb(self) -> bool:
        """True for the paper's friction: Coulomb, no viscous term (exact solvers apply)."""
        return self.friction == "coulomb" and self.viscous == 0.0

    def sliding_friction(self, speed, normal):
        """Friction force while sliding at ``speed`` >= 0 (m/s) under ``normal`` (N), N."""
        mu = self.mu
        if self.friction == "stribeck":
            mu = mu + (self.mu_static - mu) * np.exp(-((np.asarray(speed) / self.v_stribeck) ** 2))
        return mu * normal + self.viscous * speed

    def replace(self, **changes) -> Plant:
        """A copy with some fields changed (validated again)."""
        return dataclasses.replace(self, **changes)

    def scaled_friction(self, factor: float) -> Plant:
        """Both friction coefficients times ``factor`` (the paper's +-20 % study)."""
        return self.replace(mu=self.mu * factor, mu_static=self.mu_static * factor)

    def to_dict(self) -> dict:
        return dataclasses.asdict(self)


#: Names of the plant fields, in order.
FIELDS: tuple[str, ...] = tuple(f.name for f in dataclasses.fields(Plant))


def quantity(name: str) -> Quantity:
    """The :class:`~slipmj.core.quantity.Quantity` of plant field ``name``."""
    return quantities(Plant)[name]
