name: ladder_soft
description: "The realism ladder on the rungs this build runs without the physics side: L0, L1 (soft pads), the jaws gripper (docs/ladder.md)"
kind: sweep
backend: mujoco
controller: [pi, mpi]
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s), as in the paper
# A stated sub-grid of the paper's (K_P 10..100 N s/m, K_I 10..500 N/m): it holds every
# gain the claims need (Fig. 3: K_I 30 with K_P 10, 20, 30 and 55, 100; Figs. 4, 7: K_P 10
# with K_I 10, 20, 30) and spans the grid for the fronts (Fig. 8) and Fig. 15's rectangle.
sweep:
  kp: [10, 20, 30, 40, 55, 70, 85, 100]     # (N s/m)
  ki: [10, 20, 30, 50, 80, 140, 250, 500]   # (N/m)
# One front per rung (slipmj.ladder.rungs); ladder.yaml has every rung.
vary:
  rung: [L0, L1, L3-jaws]
# The claims' reference rung; `--set ladder.solver_check=true` reruns every rung with the
# tighter solver (the shipped rungs' chunks are reused) and claims.md then says what holds.
ladder: {reference: L0}
bounds:            # Fig. 15's rectangle, the fig15 file's example bounds
  max_force: 40.0  # (N)
  max_slip: 0.05   # (m)
figures: [ladder, fronts, feasible]
