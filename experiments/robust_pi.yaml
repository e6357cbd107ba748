name: robust_pi
description: PI gains for a gripper that knows mu, m and v0 only as ranges (5 x 5 x 5 plants)
kind: sweep
backend: 1d
controller: pi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}  # nominal
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
uncertainty:     # every gain pair is judged by its worst case over these 125 plants
  plant.mu: {min: 0.5, max: 0.9, num: 5}     # rubber on cardboard, say
  plant.mass: {min: 0.8, max: 1.2, num: 5}   # (kg)
  plant.v0: {min: 1.0, max: 2.0, num: 5}     # (m/s)
bounds: {max_force: 60, max_slip: 0.2}       # (N, m): the feasible rectangle, as an example
figures: [pareto, robust]
