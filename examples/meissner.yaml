# Meissner's equation x'' + 2ζx' + (a + b sign cos ωτ) x = 0 (./models/meissner.py): the stiffness
# switches at known phases, a time event. Its Floquet multipliers are exact (a product of
# matrix exponentials, tests/test_examples.py); a sweep of ω crosses the parametric-resonance
# tongue around ω = 2√a, where the largest exponent turns positive (the solution grows).
study: meissner
model:
  name: ./models/meissner.py
  params: {zeta: 0.0, a: 1.0, b: 0.3, omega: 1.7}
solver:
  steps_per_period: auto
  transient_periods: 0
  periods: 20
analysis:
  poincare: {observables: [x, velocity], max_points: 20}
  lyapunov: {exponents: 2}
sweep:
  parameter: omega
  values: {start: 1.5, stop: 2.5, num: 21}
  direction: independent
