# Seed 001 (straight bevel gear pair with tooth-surface friction, backlash and bearing
# clearance): mesh-frequency sweep ω ∈ [0.1, 2.5], forward and backward, with the bifurcation
# diagram of the relative mesh displacement x_n (the seed's Fig. 2), the largest Lyapunov
# exponent and the bifurcation events found between the grid points (`gearsweep table
# --which events`). Model: straight_bevel_7dof, the resolved form of MODELS.md §2.6
# (docs/models/straight_bevel_7dof.md).
#
# Values the seed states (Table 1, §2): m 4 mm, z 12/18, δ1 32°, αn 25°, K_m 1e9 N/m,
# b_c 1e-4 m, b = 0.4, b_j = 1, T_g 200 N m, E_m 2e-5 m (e_m = 0.2); the ω range.
# Values it leaves open, and where ours come from (MODELS.md §2.5 item 8, documented defaults
# chosen before any run): face width 12 mm; gears as solid steel disks of the mean pitch radius,
# 20 mm thick (M1 0.214 kg, M2 0.481 kg); bearings K_b 5e8 N/m, ζ_b 0.03; k_a1 0.25, φ1 0;
# μ 0.05; T_e = T_g z2/z1; the mesh damping ratio of Fig. 2, ξ = 0.07 (inferred from Table 2).
# The physical inputs below convert to the dimensionless parameters (`gearsweep models
# straight_bevel_7dof` lists both); the store records both.
study: straight_bevel_frequency
model:
  name: straight_bevel_7dof
  physical:
    module: 4.0e-3
    teeth_pinion: 12
    teeth_gear: 18
    pitch_angle_deg: 32.0
    shaft_angle_deg: 90.0
    pressure_angle_deg: 25.0
    face_width: 12.0e-3                 # documented default (R_e / 3.8)
    disk_thickness: 20.0e-3             # documented default
    mesh_stiffness: 1.0e9
    stiffness_amplitude: 0.25           # documented default (0.2–0.3)
    bearing_stiffness: 5.0e8            # documented default (1e8–1e9)
    bearing_damping_ratio: 0.03         # documented default (0.02–0.05)
    mesh_damping_ratio: 0.07            # Fig. 2 baseline, inferred from Table 2
    characteristic_length: 1.0e-4
    half_backlash: 0.4e-4               # b = 0.4
    bearing_clearance: 1.0e-4           # b_j = 1
    error_amplitude: 2.0e-5             # e_m = 0.2
    input_torque: 200.0
    friction_coefficient: 0.05          # documented default (0.05–0.1)
  params:
    friction: kinematic                 # λ(τ), S1(τ), S2(τ) from the mesh phase
    # the seed's own dimensionless coefficients (MODELS.md §2.6): 2 a1 (a1 + λ μ γ a4) F̄,
    # a1 (f_g + f_e) and −a3 (z1'' − z2''), as its figures were computed; `derived` gives the
    # resolved ones (η = 2, c_γ = 1, c_T = 2, +a3: twice the static mesh force) and
    # configs/straight_bevel_frequency_derived.yaml runs them
    coefficients: seed_literal
    omega: 1.0                          # overridden by the sweep
solver:
  method: rk4
  # MODELS.md §2.8: ω_max ≈ 1.85 at the stiffest mesh (k_a1 = 0.25); `auto` gives
  # N = max(64, ⌈50 ω_max/ω⌉, 20): 925 steps at ω = 0.1, 93 at ω = 1, 64 from ω ≈ 1.45
  steps_per_period: auto
  transient_periods: 500
  periods: 1000
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 200}
  lyapunov: {exponents: 1}
  rms: true
  events: {enabled: true, tolerance: 1.0e-3}   # bifurcation events, located to Δω ≤ 1e-3
sweep:
  parameter: omega
  values: {start: 0.1, stop: 2.5, num: 241}   # Δω = 0.01
  direction: both
points:                                 # kept time histories: the seed's point statements
  - {omega: 0.874}
  - {omega: 1.04}
  - {omega: 1.8}
