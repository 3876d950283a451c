# Seed 001, the frequency sweep of configs/straight_bevel_frequency.yaml with the RESOLVED
# coefficients of the x_n equation (MODELS.md §2.5 items 4–5: η = M_e (R1²/I1 + R2²/I2) = 2,
# c_γ = 1, c_T = 2 from the physical inputs, and the consistent +a3 projection) instead of the
# seed's literal ones: the same pair with twice the static mesh force, for the comparison in
# docs/reproduction.md. Everything else as there.
study: straight_bevel_frequency_derived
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
    coefficients: derived               # η, c_γ, c_T from the physical inputs; +a3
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
