name: fig10_mpi_v0
description: MPI, Pareto fronts and gains for v0 in {1, 2, 3} m/s (paper Fig. 10)
kind: sweep
backend: 1d
controller: mpi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:
  plant.v0: {values: [1.0, 2.0, 3.0], labels: ["v0 = 1 m/s", "v0 = 2 m/s", "v0 = 3 m/s"]}
figures: [fronts]
