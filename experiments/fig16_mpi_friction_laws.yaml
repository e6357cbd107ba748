name: fig16_mpi_friction_laws
description: "Beyond the paper: MPI, Pareto fronts under Coulomb and Stribeck friction (v_s = 1 cm/s; --set plant.v_stribeck=0.1 for 10 cm/s)"
kind: sweep
backend: 1d
controller: mpi
# The paper leaves "alternative friction models" for future work. Stribeck: the coefficient
# falls from mu_static = 1 at rest to mu = 0.7 over the Stribeck velocity (slipmj/core/plant.py).
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {start: 10, stop: 100, num: 91}    # (N s/m), step 1
  ki: {start: 10, stop: 500, num: 491}   # (N/m), step 1
vary:
  plant.friction: {values: [coulomb, stribeck], labels: [Coulomb, "Stribeck, v_s = 1 cm/s"]}
figures: [fronts]
