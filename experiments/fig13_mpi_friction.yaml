name: fig13_mpi_friction
description: MPI, Pareto fronts and gains with friction parameters -20 %, nominal, +20 % (paper Fig. 13)
kind: sweep
backend: 1d
controller: mpi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:   # scales mu and mu_static together
  plant.friction_scale: {values: [0.8, 1.0, 1.2], labels: ["Model- (friction -20 %)", "Model_n (nominal)", "Model+ (friction +20 %)"]}
figures: [fronts]
