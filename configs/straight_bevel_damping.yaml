# Seed 001 (straight bevel gear pair with tooth-surface friction, backlash and bearing
# clearance): the damping study of the seed's Table 2. The frequency sweep of
# configs/straight_bevel_frequency.yaml (ω ∈ [0.1, 2.5], forward and backward, `auto` steps)
# for the three mesh damping ratios ξ = 0.06, 0.07, 0.08 as three cases, overlaid on one
# bifurcation diagram and one LLE panel (one colour per case, the backward lines dashed), with
# the bifurcation events of every line (`gearsweep table --which events`).
#
# The seed's statements (Table 2 and §4): ξ = 0.06 chaotic (jump, period-doubling cascade,
# chaos with merging attractors); 0.07 mixed periodic and chaotic; 0.08 stable periodic (period
# doubling only up to P8, then P1); at ω = 1.04 chaos for ξ = 0.06 and P8 for ξ = 0.08.
# docs/reproduction.md says what the model gives. Every other value as in
# configs/straight_bevel_frequency.yaml (the seed's Table 1 and the documented defaults of
# MODELS.md §2.5 item 8).
study: straight_bevel_damping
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
    mesh_damping_ratio: 0.07            # overridden by each case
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
  cases:                                # Table 2 of the seed
    - {name: "ξ = 0.06", mesh_damping_ratio: 0.06}
    - {name: "ξ = 0.07", mesh_damping_ratio: 0.07}
    - {name: "ξ = 0.08", mesh_damping_ratio: 0.08}
points:                                 # the seed's point statement at ω = 1.04
  - {omega: 1.04, zeta: 0.06}             # ξ = mesh_damping_ratio
  - {omega: 1.04, zeta: 0.08}
