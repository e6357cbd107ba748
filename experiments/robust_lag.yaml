name: robust_lag
description: PI and MPI gains for a gripper that knows mu, m, v0 and its actuator lag only as ranges (3 x 3 x 3 x 3 plants, the robust speed set; piecewise-exact solver)
kind: sweep
backend: 1d
controller: [pi, mpi]
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}  # nominal: the paper's plant
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
uncertainty:     # every gain pair is judged by its worst case over these 81 plants
  plant.mu: [0.5, 0.7, 0.9]
  plant.mass: [0.8, 1.0, 1.2]      # (kg)
  plant.v0: [0.5, 1.0, 1.5]        # (m/s)
  plant.tau: [0.02, 0.05, 0.1]     # (s): the actuator's first-order lag T_act
bounds: {max_force: 60, max_slip: 0.2}       # (N, m): the feasible rectangle, as an example
figures: [pareto, robust]
