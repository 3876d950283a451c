# Seed 003's experiment (its Table 2): the driven gear's X acceleration at 2000, 3000 and 4000
# rpm, set beside the measured 4.59, 8.88 and 12.41 m/s² and the seed's model 4.98, 9.52 and
# 13.48 m/s² (`gearsweep table results/sbg_bearings_experiment.h5`).
#
# The test gears are not Table 1's: 19/39 teeth, module 3 mm, αn 20°, βm 35° (the seed's §5);
# the face width, masses, load, bearings and stiffnesses of the rig are not given, so those
# are documented assumptions (docs/reproduction.md): face 20 mm (≈ R_e/3.3), solid steel disks
# of the mean radius, the motor's rated torque at 4000 rpm (3 kW / 419 rad/s = 7.2 N m) as the
# load at every speed, the bearings of the simulation study. The seed's "average acceleration
# magnitude" is read as the RMS (the usual meaning of a measured vibration level; MODELS.md
# §4.5 item 5); the table also gives the mean |a| for the other reading.
study: sbg_bearings_experiment
model:
  name: sbg_bearings
  physical:
    teeth_pinion: 19
    teeth_gear: 39
    module: 3.0e-3
    face_width: 20.0e-3                # assumed (R_e = 65.1 mm)
    pressure_angle_deg: 20.0
    spiral_angle_deg: 35.0
    shaft_angle_deg: 90.0
    youngs_modulus: 206.0e9
    poisson_ratio: 0.3
    pinion_mass: null                  # steel disks of the mean radius and the face width
    gear_mass: null
    pinion_inertia: null
    gear_inertia: null
    mesh_stiffness: null               # the potential-energy mean of this geometry
    mesh_damping_ratio: 0.05
    half_backlash: 31.0e-6
    error_amplitude: 5.0e-6
    speed_rpm: 3000.0                  # set by each case
    shaft_stiffness: 2.0e8
    shaft_damping_ratio: 0.02
    bearing_pinion: 7206C
    bearing_gear: 7206C
    bearing_clearance: 10.0e-6
    housing_damping: 1000.0
    gravity: 9.81
  params:
    # f1m = T / (r_m1 k_m b_m) with T = 7.2 N m, r_m1 = 24.12 mm, k_m = 2.40e8 N/m (mean of the
    # potential-energy K_h(t), `gearsweep stiffness configs/sbg_bearings_experiment.yaml`) and
    # b_m = 31 µm
    force: 0.0402
solver:
  method: rk4
  steps_per_period: auto
  transient_periods: 300
  periods: 1000
analysis:
  # the RMS is taken of the Poincaré observables: the acceleration and its sgn·√|a| (mean |a|)
  poincare:
    observables: [mesh_displacement, gear_x_acceleration, gear_x_acceleration_root]
    max_points: 200
  lyapunov: {exponents: 1}
  rms: true
sweep:
  parameter: force
  values: [0.0402]
  direction: independent
  cases:
    - {name: "2000 rpm", speed_rpm: 2000.0}
    - {name: "3000 rpm", speed_rpm: 3000.0}
    - {name: "4000 rpm", speed_rpm: 4000.0}
comparison:
  title: "Driven gear X acceleration vs seed 003 Table 2 (m/s²)"
  observable: gear_x_acceleration
  mean_abs_observable: gear_x_acceleration_root
  reference_label: seed model
  rows:
    - {case: "2000 rpm", measured: 4.59, reference_model: 4.98}
    - {case: "3000 rpm", measured: 8.88, reference_model: 9.52}
    - {case: "4000 rpm", measured: 12.41, reference_model: 13.48}
