name: fig15_mpi_feasible
description: MPI, feasible part of the Pareto front for MNF <= 40 N and TSD <= 0.05 m, v0 = 1 m/s, m = 1 kg (paper Fig. 15)
kind: sweep
backend: 1d
controller: mpi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
bounds:            # the feasible rectangle: the paper gives no numbers, these are examples
  max_force: 40.0  # largest normal force the gripper may apply (N)
  max_slip: 0.05   # the body length: slip it can afford (m)
figures: [feasible]
