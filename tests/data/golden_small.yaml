# A golden small study: its numbers are in golden_small.json, checked by tests/test_golden.py.
# A refactor that moves one of them fails that test loudly. To accept a change on purpose
# (and say why in the commit), regenerate: .venv/bin/python tests/test_golden.py
study: golden_small
model:
  name: sbg_mesh
  params: {d3: 1.0}
solver: {steps_per_period: 128, transient_periods: 100, periods: 300}
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 16}
  lyapunov: {exponents: 2}
sweep:
  parameter: backlash
  values: [0.3, 0.9, 1.5, 1.7, 1.75, 1.85, 1.95]
  direction: both
points:
  - {backlash: 0.9}
stochastic:
  mean: [1.5, 1.7]
  variance: [0.0, 0.0004, 0.0016]
  samples: 40
  seed: 42
  method: both
  # the seed's criterion, as when the golden numbers were written (the batch criterion has
  # its own tests: tests/test_batch_criterion.py, tests/test_stochastic_runner.py)
  critical_variance: {criterion: any_chaotic, means: [1.6]}
  quadrature:
    grid_points: 21
    range: [1.3, 1.95]
    tolerance: 1.0e-3
    verification: {draws: 16}
