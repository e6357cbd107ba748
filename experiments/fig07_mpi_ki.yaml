name: fig07_mpi_ki
description: MPI beside PI, K_P = 10 N s/m, K_I in {10, 20, 30} N/m, v0 = 1 m/s (paper Fig. 7 vs Fig. 4)
kind: time_response
backend: 1d
controller: [mpi, pi]          # the paper's Fig. 7 (MPI), with PI (Fig. 4) beside it
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {values: [10]}           # (N s/m)
  ki: {values: [10, 20, 30]}   # (N/m)
snapshots: {width: 480, height: 360, cameras: [closeup], series: true}   # MuJoCo grasp per gain pair, beside its time series
