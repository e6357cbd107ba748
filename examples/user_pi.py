"""A slip controller written outside slipmj: the paper's PI law, as a user would write it.

Run it in either model::

    slipmj simulate --controller examples/user_pi.py:UserPI --kp 10 --ki 30
    slipmj simulate --backend mujoco --controller examples/user_pi.py:UserPI --kp 10 --ki 30

or name it in an experiment file (``controller: examples/user_pi.py:UserPI``, with
``params: {monotonic: true}`` for MPI). It follows slipmj's controller protocol
(``slipmj.core.controllers.SlipController``): built as ``UserPI(kp=..., ki=..., **params)``
with one gain pair per simulation, then ``reset(velocity)`` once and ``step(velocity, dt)``
every control period, each on arrays of shape ``(n,)`` and returning the commanded normal
force (N) of every simulation. It uses nothing from slipmj.
"""

import numpy as np


class UserPI:
    """f = K_P v + K_I h with h the trapezoidal integral of v; the running maximum if monotonic.

    Args:
      kp: proportional gains, N s/m, ``(n,)``.
      ki: integral gains, N/m, ``(n,)``.
      monotonic: command the running maximum (MPI): the force never decreases.
    """

    def __init__(self, kp, ki, monotonic=False):
        self.kp = np.asarray(kp, dtype=float)
        self.ki = np.asarray(ki, dtype=float)
        self.monotonic = bool(monotonic)

    def reset(self, velocity):
        self.integral = np.zeros_like(self.kp)  # m
        self.last = np.asarray(velocity, dtype=float).copy()  # m/s
        self.peak = self.kp * self.last  # N
        return np.maximum(self.peak, 0.0)

    def step(self, velocity, dt):
        velocity = np.asarray(velocity, dtype=float)
        self.integral = self.integral + 0.5 * dt * (self.last + velocity)
        self.last = velocity.copy()
        raw = self.ki * self.integral + self.kp * velocity
        self.peak = np.maximum(self.peak, raw)
        return np.maximum(self.peak if self.monotonic else raw, 0.0)
