"""What resolving rung L1's friction rows costs per step: L0, L1 (its pads' friction rows
resolved, one noslip pass) and L1-regularised (the same pads on MuJoCo's regularised
friction rows, ``contact: soft-regularised``), side by side in one process.

    python3 docs/measure_l1_cost.py

PI over the ladder rerun's 25-pair sub-grid in one batch, 0.25 s simulated, no early end,
the rungs taking turns for 3 rounds, each keeping its best (the timing function of
``slipmj bench --only ladder``, :mod:`slipmj.ladder.bench`, which does the same on the
64-pair grid with every rung). Printed per configuration: microseconds per batch step,
the ratio to L0's, the share inside MuJoCo's step, and 10 s of one controller at that
cost. The load average is printed before and after: only the ratios mean anything on a
shared machine.
"""

from __future__ import annotations

import os

import numpy as np

from slipmj.ladder import bench

KP = [10, 20, 30, 55, 100]  # (N s/m)
KI = [10, 20, 30, 140, 500]  # (N/m)
NAMES = ("L0", "L1", "L1-regularised")


def main() -> None:
    kk, ii = np.meshgrid(KP, KI, indexing="ij")
    kp, ki = kk.ravel().astype(float), ii.ravel().astype(float)
    timed = {r.name: r for r in bench._timed_rungs() if r.name in NAMES}
    print(f"load before: {os.getloadavg()[0]:.1f}")
    best: dict[str, tuple[float, float, float]] = {}
    for _ in range(3):
        for name, rung in timed.items():
            wall, dt, share = bench._batch_step(rung, kp, ki, 0.25, 1)
            if wall < best.get(name, (np.inf, 0.0, 0.0))[0]:
                best[name] = (wall, dt, share)
    for name, (wall, dt, share) in best.items():
        print(
            f"{name}: {wall * 1e6:.0f} us per batch step of {kp.size}, step {dt:g} s, "
            f"x L0 {wall / best['L0'][0]:.2f}, in MuJoCo {share:.2f}, "
            f"10 s of one controller: {wall * 10 / dt:.0f} s"
        )
    print(f"load after: {os.getloadavg()[0]:.1f}")


if __name__ == "__main__":
    main()
