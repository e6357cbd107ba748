name: fig08_mpi_pareto
description: MPI beside PI, Pareto front of MNF vs TSD, v0 = 1 m/s (paper Fig. 8 vs Fig. 5)
kind: sweep
backend: 1d
controller: [mpi, pi]          # the paper's Fig. 8 (MPI), with PI (Fig. 5) beside it
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
figures: [pareto]
