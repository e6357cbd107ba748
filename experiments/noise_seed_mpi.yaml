name: noise_seed_mpi
description: MPI, Pareto fronts with sensor noise PSD 1e-4 held 1 ms, five noise realisations (seeds 0-4)
kind: sweep
backend: 1d
controller: mpi
# noise_dt 1 ms: the hold where the front moves (noise_dt_mpi.yaml); every gain pair of one
# front sees the same realisation, so the spread between fronts is the spread over draws.
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 1.0e-4, noise_dt: 0.001}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:
  plant.seed: {values: [0, 1, 2, 3, 4], labels: [seed 0, seed 1, seed 2, seed 3, seed 4]}
figures: [fronts]
