"""Independent references for the tests: plain, slow, straight from the definitions."""

from __future__ import annotations

import numpy as np

from slipmj.core.pareto import quantize


def pareto_mask_brute_force(points, digits: int | None = 12) -> np.ndarray:
    """O(n^2) reference for :func:`pareto_mask`, straight from the definition."""
    points = quantize(points, digits)
    n = points.shape[0]
    mask = np.zeros(n, dtype=bool)
    for i in range(n):
        if not np.all(np.isfinite(points[i])):
            continue
        others = points[np.all(np.isfinite(points), axis=1)]
        dominated = np.any(np.all(others <= points[i], axis=1) & np.any(others < points[i], axis=1))
        mask[i] = not dominated
    return mask


def mpi_with_friction_law(kp: float, ki: float, plant, duration: float, dt: float = 1e-5):
    """MNF, TSD of MPI under ``plant``'s friction law, by a plain scalar RK4 loop.

    Straight from the equations, independently of slipmj's integrator: no lag, no noise,
    no disturbance; m v' = m g - f_f(v, f_n) while sliding, f_f from
    ``plant.sliding_friction``; the body sticks for good at the first v <= 0 (MPI's force
    never falls, so static friction then holds). Accurate to O(dt) at the stop.
    """
    m, g = plant.mass, plant.gravity
    x, v, h, peak = 0.0, plant.v0, 0.0, kp * plant.v0
    mnf = max(peak, 0.0)

    def rhs(x, v, h, peak):
        f = max(peak, ki * h + kp * v, 0.0)
        return v, (m * g - float(plant.sliding_friction(abs(v), f))) / m, v

    for _ in range(int(round(duration / dt))):
        k1 = rhs(x, v, h, peak)
        k2 = rhs(x + dt / 2 * k1[0], v + dt / 2 * k1[1], h + dt / 2 * k1[2], peak)
        k3 = rhs(x + dt / 2 * k2[0], v + dt / 2 * k2[1], h + dt / 2 * k2[2], peak)
        k4 = rhs(x + dt * k3[0], v + dt * k3[1], h + dt * k3[2], peak)
        x_new = x + dt / 6 * (k1[0] + 2 * k2[0] + 2 * k3[0] + k4[0])
        v_new = v + dt / 6 * (k1[1] + 2 * k2[1] + 2 * k3[1] + k4[1])
        h_new = h + dt / 6 * (k1[2] + 2 * k2[2] + 2 * k3[2] + k4[2])
        if v_new <= 0:  # the stop: interpolate the slip to v = 0
            x += (x_new - x) * v / (v - v_new)
            break
        x, v, h = x_new, v_new, h_new
        peak = max(peak, ki * h + kp * v)
        mnf = max(mnf, peak)
    return mnf, x
