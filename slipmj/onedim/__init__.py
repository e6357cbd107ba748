"""The paper's 1-D Coulomb model, solved exactly: the piecewise closed form (no lag, no
noise) and the event-exact RK4 integrator (lag, noise, disturbance), which checks it."""
