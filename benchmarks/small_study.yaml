# Small study for benchmarks/bench.py: timing of a first (compiling) and a second (cached) run.
study: bench_small
model:
  name: sbg_mesh
  params:
    d3: 0.634
solver:
  method: rk4
  steps_per_period: 256
  transient_periods: 100
  periods: 200
sweep:
  parameter: backlash
  values: {start: 0.0, stop: 2.0, num: 21}
  direction: independent
