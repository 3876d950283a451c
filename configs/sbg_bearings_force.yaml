# Seed 003 (spiral bevel gears on four rolling bearings, Hertz ball contacts, mesh stiffness by
# the potential-energy method with slicing): the sweep of the dimensionless driving force
# f1m = F_t / (k_m b_m) over [0, 0.1] (the seed's bifurcation and LLE figures), the 3-D response
# (the spectra over f1m: the `waterfall` figure) and, at f1m = 0.02, 0.06 and 0.08, the phase
# portrait, Poincaré section, spectrum and wavelet (scalogram) of the seed's point statements
# (chaos at 0.02, P2 at 0.06, P1 at 0.08).
#
# Geometry: the seed's Table 1 (12/48 teeth, module 5 mm, face 37.1 mm, αn 20°, βm 35°), masses
# and inertias of MODELS.md §4.5 item 5; the mesh stiffness K_h(t) from that geometry
# (`gearsweep stiffness configs/sbg_bearings_force.yaml` prints it: mean 4.49e8 N/m); the half
# backlash b_m = 31 µm makes k_m b_m = 13.9 kN, the seed's force scale (896 N ↔ f1m = 0.064 ↔
# 22.85 N m, MODELS.md §4.4). Bearings, shafts and damping: documented defaults
# (docs/models/sbg_bearings.md).
#
# The seed does not say at which speed it swept f1m. At its 3000 rpm the mesh frequency is ω =
# 0.092 of ω_n, far below every mode the mesh drives, and the model is periodic over the whole
# f1m range (docs/reproduction.md); the sweep is run at ω = 1.0, the mesh resonance, where the
# model shows the seed's three regimes.
study: sbg_bearings_force
model:
  name: sbg_bearings
  physical:
    teeth_pinion: 12
    teeth_gear: 48
    module: 5.0e-3
    face_width: 37.1e-3
    pressure_angle_deg: 20.0
    spiral_angle_deg: 35.0
    shaft_angle_deg: 90.0
    youngs_modulus: 206.0e9
    poisson_ratio: 0.3
    pinion_mass: 0.58                  # MODELS.md §4.5 item 5 (solid-body estimates)
    gear_mass: 6.4
    pinion_inertia: 1.9e-4
    gear_inertia: 3.3e-2
    mesh_stiffness: null               # the potential-energy mean
    mesh_damping_ratio: 0.05
    half_backlash: 31.0e-6             # k_m b_m = 13.9 kN, the seed's force scale
    error_amplitude: 5.0e-6
    speed_rpm: 3000.0                  # the seed's Fig. 2 (cage speeds; ω is set below)
    frequency_ratio: 1.0               # ω = 1: the mesh resonance (see above)
    shaft_stiffness: 2.0e8
    shaft_damping_ratio: 0.02
    bearing_pinion: 7206C
    bearing_gear: 7206C
    bearing_clearance: 10.0e-6
    hertz_stiffness: null              # from each bearing's geometry (Hertz point contact)
    bearing_mass_pinion: 0.3
    bearing_mass_gear: 0.6
    housing_stiffness: 0.0
    housing_damping: 1000.0
    gravity: 9.81
  params:
    force: 0.064                       # overridden by the sweep
solver:
  method: rk4
  # N = 480 at ω = 1 (`auto`: 20 × 24 stiffness harmonics); the LLE against N at f1m = 0.02
  # and 0.08 is in docs/models/sbg_bearings.md (the Hertz contacts are not located)
  steps_per_period: auto
  transient_periods: 300
  periods: 600
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 300}
  lyapunov: {exponents: 1}
  rms: true
  # the ball-pass modulation (incommensurate with the mesh) widens the mesh-period section of a
  # periodic orbit into a closed curve 0.0015–0.0022 b_m wide (docs/reproduction.md): samples
  # within 1 % of the backlash count as the same point, so P1 and P2 are found as such
  classify: {period_tolerance: 0.01}
  spectrum:
    observables: [mesh_displacement, bearing_force_b11]
    max_harmonic: 4.0
    periods: 64
    sweep: true                        # the 3-D response over f1m (`waterfall`)
sweep:
  parameter: force
  values: {start: 0.0, stop: 0.1, num: 101}
  direction: independent
points:
  - {force: 0.02}
  - {force: 0.06}
  - {force: 0.08}
