name: fig12_mpi_mass
description: MPI, Pareto fronts and gains for m in {0.8, 1, 1.2} kg (paper Fig. 12)
kind: sweep
backend: 1d
controller: mpi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:
  plant.mass: {values: [0.8, 1.0, 1.2], labels: ["m = 0.8 kg", "m = 1 kg", "m = 1.2 kg"]}
figures: [fronts]
