# Three damping ratios on one backlash axis (the comparison of seed 001 §4, which overlays the
# bifurcation and RMS curves of three damping ratios on one frequency axis), on the reduced
# mesh equation of seed 000 with d3 = 1 (configs/sbg_backlash_d3_1.yaml):
#     λ'' + 2 ζh d3 λ' + κh(τ) d3 f(λ) = fm + fv(τ)
# Each case of `sweep.cases` runs as its own forward and backward continuation lines,
# /sweep/<case>/<direction> in the store; the figures and `gearsweep table` overlay them.
# With these parameters the chaotic band (from b ≈ 1.8 to 2) keeps its place; less damping
# moves its lower edge down a little (b = 1.83, 1.81, 1.80 for ζh = 0.08, 0.05, 0.03) and
# raises its LLE (`gearsweep table --which intervals`).
study: sbg_damping_cases
model:
  name: sbg_mesh
  params:
    zeta: 0.05                          # ζh, overridden by each case
    d3: 1.0
    stiffness_harmonics: [[0.2, 0.0]]   # κh = 1 + ε cos(ωh τ), ε = 0.2
    force_mean: 0.5                     # fm
    force_harmonics: [[2.092, 0.0]]     # fv = 2.092 cos(ωF τ)
    error_harmonics: []
    omega: 1.0                          # ωh
    omega_force: null                   # ωF = ωh
    backlash: 0.9                       # overridden by the sweep
solver:
  method: rk4
  steps_per_period: 256
  transient_periods: 500
  periods: 2000
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 200}
  lyapunov: {exponents: 1}
  rms: true
  zero_one: true                        # second chaos indicator beside the LLE
  spectrum: {observables: [mesh_displacement], sweep: true, max_harmonic: 4, periods: 64}
sweep:
  parameter: backlash
  values: {start: 0.0, stop: 2.0, num: 201}
  direction: both
  cases:
    - {name: "ζ = 0.03", zeta: 0.03}
    - {name: "ζ = 0.05", zeta: 0.05}
    - {name: "ζ = 0.08", zeta: 0.08}
