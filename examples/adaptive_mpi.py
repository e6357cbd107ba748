"""An MPI controller that needs no friction coefficient: it measures mu f_n / m online.

The paper ends with "implementation of MPI control with minimal knowledge of the friction
characteristics". This controller knows g and its own commands, not mu and not m. While
the body slides under an ideal actuator (paper eq. 2 with f_d = 0),

    v' = g - (mu / m) f_n,

so each control period, from the measured velocity's change and the force it held over
the period, it measures the grasp's friction per unit mass

    k_meas = (g - (v_k - v_{k-1}) / dt) / f_{k-1}        (mu/m, 1/kg)

and follows it with a first-order filter ``k_hat`` (time constant ``t_est``, s), starting
from the design value ``k_design`` (the plant the gains were chosen for: 0.7 / 1 kg). The
integral gain is then scaled so that the integral action of the closed loop is the design
plant's on whatever plant it meets:

    K_I,eff = K_I k_design / k_hat,        p = K_P v + K_I,eff h,

and the command is MPI's running maximum of p (the force never decreases). K_P is left as
given: at t = 0 nothing has been measured yet, so the first squeeze K_P v0 is the fixed
gains' own.

It follows slipmj's controller protocol (``slipmj.core.controllers.SlipController``) and
uses nothing from slipmj::

    slipmj simulate --controller examples/adaptive_mpi.py:AdaptiveMPI --kp 20 --ki 150

Limits, said plainly: the estimate differentiates the measured velocity, so sensor noise
goes straight into it (the uncertainty sets here have none); with an actuator lag the
applied force is not the last command, so ``k_meas`` is biased while the lag catches up.
"""

import numpy as np

#: Gravitational acceleration the controller assumes, m/s^2 (slipmj's nominal g).
GRAVITY = 9.81


class AdaptiveMPI:
    """MPI with K_I scaled by ``k_design / k_hat``, ``k_hat`` measured online (1/kg).

    Args:
      kp: proportional gains, N s/m, ``(n,)``.
      ki: integral gains of the design plant, N/m, ``(n,)``.
      k_design: mu/m of the plant the gains were designed for, 1/kg.
      t_est: time constant of the estimate's filter, s.
      k_range: the estimate is kept inside (low, high) times ``k_design``.
      min_force: no estimate from a period with a smaller command, N (0/0 otherwise).
      min_speed: nor from one slower than this, m/s (the body may be stuck).
    """

    def __init__(
        self, kp, ki, k_design=0.7, t_est=0.005, k_range=(0.25, 4.0), min_force=0.5, min_speed=1e-4
    ):
        if not (k_design > 0 and t_est >= 0 and 0 < k_range[0] <= 1 <= k_range[1]):
            raise ValueError(
                f"AdaptiveMPI: expected k_design > 0 1/kg, t_est >= 0 s and "
                f"k_range (low <= 1 <= high), got {k_design!r}, {t_est!r}, "
                f"{k_range!r}"
            )
        self.kp = np.asarray(kp, dtype=float)
        self.ki = np.asarray(ki, dtype=float)
        self.k_design = float(k_design)
        self.t_est = float(t_est)
        self.k_low, self.k_high = (float(r) * self.k_design for r in k_range)
        self.min_force = float(min_force)
        self.min_speed = float(min_speed)

    def reset(self, velocity):
        velocity = np.asarray(velocity, dtype=float)
        self.integral = np.zeros_like(self.kp)  # h, m
        self.last = velocity.copy()  # m/s
        self.k_hat = np.full_like(self.kp, self.k_design)  # 1/kg
        self.peak = self.kp * velocity  # N
        self.command = np.maximum(self.peak, 0.0)  # N, held over the next period
        return self.command.copy()

    def step(self, velocity, dt):
        velocity = np.asarray(velocity, dtype=float)
        sliding = (
            (velocity > self.min_speed)
            & (self.last > self.min_speed)
            & (self.command > self.min_force)
        )
        with np.errstate(divide="ignore", invalid="ignore"):
            k_meas = (GRAVITY - (velocity - self.last) / dt) / self.command
        gain = dt / (self.t_est + dt)  # one step of the first-order filter
        self.k_hat = np.where(sliding, self.k_hat + gain * (k_meas - self.k_hat), self.k_hat)
        self.k_hat = np.clip(self.k_hat, self.k_low, self.k_high)
        self.integral = self.integral + 0.5 * dt * (self.last + velocity)
        self.last = velocity.copy()
        raw = self.kp * velocity + self.ki * (self.k_design / self.k_hat) * self.integral
        self.peak = np.maximum(self.peak, raw)
        self.command = np.maximum(self.peak, 0.0)
        return self.command.copy()
