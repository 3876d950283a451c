# Check: the rigid-bearing limit of the 8-DOF model (MODELS.md §1.4 item 6, §1.9 check 1).
# With every bearing 1e6 times stiffer than the mesh (k_ij = 1e6 k_m, κ_ij = 1e6 μ_j) the six
# translations are ~1e-6 b_c and slaved, and λ obeys
#     λ'' + d3² (κh f(λ) + 2 ζh λ') = d3 (fm + ρp fv(τ)) + fe(τ)      (load_fluctuation: pinion)
# which is sbg_mesh with d3 -> d3², fm -> d3 fm, fv -> d3 ρp fv: configs/checks/
# sbg_8dof_rigid_reduced.yaml. The two LLE curves must agree to 1e-3 at every b.
# Parameters: the seed-000 §2 values (fm 0.5, fv 2.092, ε 0.2, ωh 1, ζh 0.05) and the documented
# geometry and masses of configs/sbg_8dof_backlash.yaml (αn 20°, βm 35°, δp 14.036°:
# d3 = 0.769751); only the bearings differ. Nothing is tuned to the check.
# Steps: the fastest mode is ω_max = 677.3 ω_n (a pinion bearing mode), so RK4 needs
# N >= 2π·677.3/2.5 = 1703 steps per period; 2048 gives h·ω_max = 2.08 (the fast modes are
# damped by RK4 itself at this step and stay slaved; the mesh mode 0.77 gets 2048 steps).
study: sbg_8dof_rigid
model:
  name: sbg_8dof
  params:
    zeta: 0.05
    pressure_angle_deg: 20.0
    spiral_angle_deg: 35.0
    pitch_angle_deg: 14.036243467926479
    mass_ratio_pinion: 0.45872371157842895
    mass_ratio_gear: 0.04127628842157115
    inertia_share_pinion: 0.9174474231568578
    kappa_xp: 458723.71157842895        # 1e6 μp
    kappa_yp: 458723.71157842895
    kappa_zp: 458723.71157842895
    kappa_xg: 41276.28842157115         # 1e6 μg
    kappa_yg: 41276.28842157115
    kappa_zg: 41276.28842157115
    zeta_xp: 0.03
    zeta_yp: 0.03
    zeta_zp: 0.03
    zeta_xg: 0.03
    zeta_yg: 0.03
    zeta_zg: 0.03
    stiffness_harmonics: [[0.2, 0.0]]
    force_mean: 0.5
    force_harmonics: [[2.092, 0.0]]
    load_fluctuation: pinion
    gear_load: null
    error_harmonics: []
    omega: 1.0
    omega_force: null
    backlash: 0.9
solver:
  method: rk4
  steps_per_period: 2048
  transient_periods: 500
  periods: 2000
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 100}
  lyapunov: {exponents: 1}
  rms: true
sweep:
  parameter: backlash
  values: {start: 0.2, stop: 2.0, num: 37}
  direction: independent               # every b from the static equilibrium, as the reduced one
