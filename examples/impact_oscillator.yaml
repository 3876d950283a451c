# Forced linear oscillator against a rigid stop with restitution r (./models/impact_oscillator.py):
# a reset surface. Given in physical units (model.physical, SI); the model converts them to
# ζ, ω and the gap d (length scale F/k, time scale 1/ω_n) and the store records both.
# Exact check (tests/test_examples.py): the two Lyapunov exponents sum to −2ζ + 2ν ln r, ν the
# impact rate (Liouville between impacts, det S = r² at each impact).
study: impact_oscillator
model:
  name: ./models/impact_oscillator.py
  physical:
    mass: 1.0                   # kg
    stiffness: 1.0e4            # N/m: ω_n = 100 rad/s
    damping: 10.0               # N s/m: ζ = 0.05
    gap: 5.0e-4                 # m: d = 0.5 in units of F/k = 1 mm
    force_amplitude: 10.0       # N
    forcing_frequency: 80.0     # rad/s: ω = 0.8 (overridden by the sweep)
  params:
    restitution: 0.8
solver:
  steps_per_period: auto
  transient_periods: 200
  periods: 1000
analysis:
  poincare: {observables: [x, velocity], max_points: 200}
  lyapunov: {exponents: 2}
sweep:
  parameter: omega
  values: {start: 0.5, stop: 1.7, num: 25}   # impacts at every frequency of the range
  direction: forward
points:
  - {omega: 0.8}
