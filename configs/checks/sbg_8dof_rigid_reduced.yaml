# Check partner of configs/checks/sbg_8dof_rigid.yaml: the reduced equation (sbg_mesh) that the
# 8-DOF model with rigid bearings reduces to (MODELS.md §1.4 item 6, docs/models/sbg_8dof.md),
#     λ'' + 2 ζh D λ' + κh D f(λ) = FM + FV(τ),
# with, from the seed-000 §2 values and d3 = cos 20° cos 35° = 0.7697511313, ρp = 0.9174474232:
#     D  = d3²            = 0.592516804168508
#     FM = d3 · 0.5       = 0.3848755656600286
#     FV = d3 · ρp · 2.092 = 1.477383353458278   (fluctuation on the pinion torque)
# same ζh, ε, ωh, b values, step count per period of the slow dynamics and periods. Both start
# from the static equilibrium λ = b + FM/D (= b + fm/d3 in the 8-DOF model).
study: sbg_8dof_rigid_reduced
model:
  name: sbg_mesh
  params:
    zeta: 0.05
    d3: 0.592516804168508
    stiffness_harmonics: [[0.2, 0.0]]
    force_mean: 0.3848755656600286
    force_harmonics: [[1.477383353458278, 0.0]]
    error_harmonics: []
    omega: 1.0
    omega_force: null
    backlash: 0.9
solver:
  method: rk4
  steps_per_period: 256
  transient_periods: 500
  periods: 2000
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 100}
  lyapunov: {exponents: 1}
  rms: true
sweep:
  parameter: backlash
  values: {start: 0.2, stop: 2.0, num: 37}
  direction: independent
