name: fig14_mpi_noise
description: MPI, Pareto fronts and gains without noise and with sensor noise of PSD 1e-5, 1e-4 (paper Fig. 14)
kind: sweep
backend: 1d
controller: mpi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:   # band-limited white noise, held for plant.noise_dt = 0.1 s (slipmj/core/noise.py); piecewise-exact solver
  plant.noise_psd: {values: [0.0, 1.0e-5, 1.0e-4], labels: [no noise, "level 1 (PSD 1e-5)", "level 2 (PSD 1e-4)"]}
figures: [fronts]
