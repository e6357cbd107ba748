name: fig11_mpi_actuator_lag
description: MPI, Pareto fronts and gains for actuator lag T_act in {0, 0.05, 0.1} s (paper Fig. 11)
kind: sweep
backend: 1d
controller: mpi
# lag_start zero: f_n(0) = 0, the lag builds the force up (a first-order lag from rest; the paper
# does not say where it starts);
# --set plant.lag_start=command starts it charged with the first command K_P v0
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0, lag_start: zero}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:   # unity-gain lag T f_n' = u - f_n (slipmj/core/plant.py); T > 0: the piecewise-exact solver
  plant.tau: {values: [0.0, 0.05, 0.1], labels: ["T_act = 0 s", "T_act = 0.05 s", "T_act = 0.1 s"]}
figures: [fronts]
