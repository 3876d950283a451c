# Seed 000 §2 backlash sweep on the 8-DOF bending–torsion–axial model of seed 000 §1.3, resolved
# as in MODELS.md §1.4–§1.5 (gearsweep/models/sbg_8dof.py, docs/models/sbg_8dof.md): six bearing
# translations and the mesh deflection λ (the rigid rotation removed), backlash b in [0, 2],
# bifurcation diagram and largest Lyapunov exponent, forward and backward continuation.
#
# Values stated by the seed (§2, for its reduced equation; used here unchanged):
#   fm = 0.5, fv amplitude 2.092, ε = 0.2, ωh = 1, ζh = 0.05, b in [0, 2].
# Values the seed leaves open (it gives no number for the 8-DOF model), and where ours come from:
#   geometry: seed 003's spiral bevel pair (MODELS.md §1.7): z 12/48, module 5 mm, face 37.1 mm,
#       αn = 20°, βm = 35°, δp = atan(12/48) = 14.036° -> d = (0.4625, −0.4399, 0.7698).
#   masses: steel pinion cylinder rp = 25.50 mm × 35.99 mm (m_p = 0.5772 kg) and gear disk
#       rg = 102.0 mm × 25 mm (m_g = 6.415 kg), J = m r²/2 (MODELS.md §1.7). m_e = 0.26478 kg,
#       μp = m_e/m_p = 0.458724, μg = m_e/m_g = 0.041276, ρp = m_e rp²/Jp = 0.917447.
#   bearings: k = 5e8 N/m in every direction (the middle of MODELS.md §1.7's 1e8–1e9 N/m and of
#       the §1.8 table: the same order as k_m = 6e8 N/m, so the bearing modes 0.18–0.62 ω_n lie
#       between the mesh frequency ωh = 1 and its subharmonics: the case where the 8-DOF model
#       differs from the reduced one); κ_ij = k/(m_j ω_n²) = (5/6) μ_j = 0.382270 (pinion),
#       0.034397 (gear). ζ_ij = 0.03 (middle of the documented 0.02–0.05).
#   load: the fluctuation fv is the pinion torque T_p(t) against a constant balanced load
#       (load_fluctuation: pinion, gear_load: null = fm; MODELS.md §1.4 item 3), so λ feels
#       ρp fv; phases 0, ωF = ωh, no transmission error (as configs/sbg_backlash.yaml).
# Run time: 201 points (Δb = 0.01) instead of the reduced study's 401 — each step of the
#   14-state kernel costs about 5× a step of sbg_mesh; 256 steps per period (h·ω_max = 0.030,
#   ω_max = 1.225 at κh = 1.2: far inside RK4's stability, ≈ 200 steps per fastest period).
study: sbg_8dof_backlash
model:
  name: sbg_8dof
  params:
    zeta: 0.05                          # ζh (seed §2)
    pressure_angle_deg: 20.0            # αn (seed 003 Table 1)
    spiral_angle_deg: 35.0              # βm (seed 003 Table 1)
    pitch_angle_deg: 14.036243467926479 # δp = atan(12/48)
    mass_ratio_pinion: 0.45872371157842895
    mass_ratio_gear: 0.04127628842157115
    inertia_share_pinion: 0.9174474231568578
    kappa_xp: 0.38226975964869075       # k = 5e8 N/m on the pinion
    kappa_yp: 0.38226975964869075
    kappa_zp: 0.38226975964869075
    kappa_xg: 0.03439690701797596       # k = 5e8 N/m on the gear
    kappa_yg: 0.03439690701797596
    kappa_zg: 0.03439690701797596
    zeta_xp: 0.03
    zeta_yp: 0.03
    zeta_zp: 0.03
    zeta_xg: 0.03
    zeta_yg: 0.03
    zeta_zg: 0.03
    stiffness_harmonics: [[0.2, 0.0]]   # κh = 1 + ε cos(ωh τ), ε = 0.2 (seed §2)
    force_mean: 0.5                     # fm (seed §2)
    force_harmonics: [[2.092, 0.0]]     # fv = 2.092 cos(ωF τ) (seed §2)
    load_fluctuation: pinion
    gear_load: null                     # balanced: fg = fm
    error_harmonics: []
    omega: 1.0                          # ωh (seed §2)
    omega_force: null                   # ωF = ωh
    backlash: 0.9                       # overridden by the sweep
solver:
  method: rk4
  steps_per_period: 256
  transient_periods: 500
  periods: 2000
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity, mesh_force], max_points: 200}
  lyapunov: {exponents: 1}
  rms: true
sweep:
  parameter: backlash
  values: {start: 0.0, stop: 2.0, num: 201}
  direction: both
