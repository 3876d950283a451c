# Forced double-well Duffing oscillator with Coulomb friction against a vibrating belt
# (./models/friction_oscillator.py): the friction force flips with the sliding velocity
# x' − V sin(nωτ), a jump surface that moves with time, with saltation matrices at every
# reversal. A sweep of the forcing amplitude F across periodic and chaotic motion; the belt
# vibration keeps every reversal transversal (no sticking; see the model's docstring).
# Cross-check: `--set analysis.lyapunov.method=two_trajectory` gives the independent estimate
# of the largest exponent from two nearby trajectories; it agrees with the variational one.
study: friction_oscillator
model:
  name: ./models/friction_oscillator.py
  params: {zeta: 0.05, alpha: -1.0, beta: 1.0, force: 0.3, omega: 1.0, mu: 0.3,
           belt_amplitude: 3.0, belt_harmonic: 10}
solver:
  steps_per_period: auto
  transient_periods: 200
  periods: 1000
analysis:
  poincare: {observables: [x, velocity], max_points: 200}
  lyapunov: {exponents: 1, method: variational}
sweep:
  parameter: force
  values: {start: 0.2, stop: 0.6, num: 21}
  direction: forward
