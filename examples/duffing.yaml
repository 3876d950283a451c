# Forced Duffing oscillator x'' + 0.2 x' − x + x³ = γ cos τ: a plug-in model (./models/duffing.py,
# relative to this file) with no switching surface and no Jacobian given (the engine takes
# finite differences). A sweep of the forcing amplitude γ through the period-doubling route to
# chaos, and the standard chaotic point γ = 0.3 kept with its time history.
study: duffing
model:
  name: ./models/duffing.py
  params: {delta: 0.2, gamma: 0.3, omega: 1.0}
solver:
  steps_per_period: auto                # from the model's fastest linear frequency (√2)
  transient_periods: 200
  periods: 1000
analysis:
  poincare: {observables: [x, velocity], max_points: 200}
  lyapunov: {exponents: 2}              # the sum of the two is −δ (Liouville)
sweep:
  parameter: gamma
  values: {start: 0.20, stop: 0.40, num: 41}
  direction: forward
points:
  - {gamma: 0.3}
