name: ladder_search
description: The realism ladder's full-range fronts by search, PI and MPI on every rung (docs/ladder.md)
kind: sweep
backend: mujoco
controller: [pi, mpi]
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s), as in the paper
# The paper's whole gain range (K_P 10..100 N s/m, K_I 10..500 N/m), searched per rung and
# controller (docs/search.md: the kept sampler, 900 simulations of the grid's 44,681),
# instead of ladder.yaml's 8 x 8 sub-grid. The claims that need named gains (Figs. 3, 4,
# 7) stay ladder.yaml's; the fronts' claims (Figs. 8, 15) and the ladder figure come from
# these fronts.
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m): the search's bounds, 10..100
  ki: {start: 10, stop: 500, num: 491}   # (N/m): 10..500
  method: search
  budget: 900
  baseline: none   # the random sample of the same budget doubles the cost; docs/search.md has it
  reference: none  # no grid on these rungs; a rung's grid run folder can be named here
vary:
  rung: [L0, L1, L2, L3-block, L3-block-com10mm, L3-block-com15mm, L3-finger, L3-jaws]
bounds:            # Fig. 15's rectangle, the fig15 file's example bounds
  max_force: 40.0  # (N)
  max_slip: 0.05   # (m)
figures: [ladder, fronts, feasible]
