name: noise_dt_mpi
description: MPI, Pareto fronts with sensor noise PSD 1e-4 held for noise_dt 0.1 s, 10 ms, 1 ms (sample std 0.032, 0.1, 0.32 m/s)
kind: sweep
backend: 1d
controller: mpi
# One noise realisation (seed 0), shared by every gain pair; the spread over seeds is
# experiments/noise_seed_mpi.yaml.
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 1.0e-4, seed: 0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:   # slipmj's default hold 0.1 s (Fig. 14; the paper gives no sample time) and two shorter: the same PSD, more samples
  plant.noise_dt: {values: [0.1, 0.01, 0.001], labels: ["noise_dt = 0.1 s", "noise_dt = 10 ms", "noise_dt = 1 ms"]}
figures: [fronts]
