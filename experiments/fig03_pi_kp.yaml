name: fig03_pi_kp
description: PI, K_I = 30 N/m, K_P in {10, 20, 30} N s/m, v0 = 1 m/s (paper Fig. 3)
kind: time_response
backend: 1d
controller: pi
plant: {mass: 1.0, mu: 0.7, mu_static: 1.0, v0: 1.0, tau: 0.0, noise_psd: 0.0}
duration: 10.0   # (s)
sweep:
  kp: {values: [10, 20, 30]}   # (N s/m)
  ki: {values: [30]}           # (N/m)
snapshots: {width: 480, height: 360, cameras: [closeup], series: true}   # MuJoCo grasp per gain pair, beside its time series
