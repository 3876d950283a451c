# Two-parameter map of the reduced mesh equation of seed 000 (d3 = 1, as in
# configs/sbg_backlash_d3_1.yaml): backlash b (101 columns) × mesh frequency ωh (61 rows).
#     λ'' + 2 ζh d3 λ' + κh(τ) d3 f(λ) = fm + fv(τ),  κh = 1 + ε cos(ωh τ), fv = Fv cos(ωh τ)
# The store holds /map/independent with LLE, period, motion class and the 0–1 K per cell;
# `gearsweep plot` draws the LLE, period and class maps with the class boundaries.
# Every cell starts from rest, independently (parallel over the 6161 cells); with
# `direction: forward` each row is a continuation line along b instead (the final state of one
# b starts the next, seed 002), which follows a coexisting attractor where rest does not.
# steps_per_period: auto keeps h·ω_max fixed as ωh changes (the forcing period 2π/ωh varies).
# 500 transient + 1000 analysed periods per cell (the default study analyses 2000): the map
# runs in about 2 minutes on 2 cores.
study: sbg_map_backlash_omega
model:
  name: sbg_mesh
  params:
    zeta: 0.05
    d3: 1.0
    stiffness_harmonics: [[0.2, 0.0]]
    force_mean: 0.5
    force_harmonics: [[2.092, 0.0]]
    error_harmonics: []
    omega: 1.0                          # overridden by the map's rows
    omega_force: null                   # ωF = ωh: the force follows the mesh frequency
    backlash: 0.9                       # overridden by the sweep
solver:
  method: rk4
  steps_per_period: auto
  transient_periods: 500
  periods: 1000
analysis:
  poincare: {observables: [mesh_displacement], max_points: 64}
  lyapunov: {exponents: 1}
  rms: true
  zero_one: true
sweep:
  parameter: backlash                   # columns
  values: {start: 0.0, stop: 2.0, num: 101}
  direction: independent
  map:
    parameter: omega                    # rows
    values: {start: 0.5, stop: 2.0, num: 61}
