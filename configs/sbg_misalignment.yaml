# Seed 002 (spiral bevel gear pair with small spiral angle, radial and axial misalignment):
# forward and backward frequency sweeps of the torsional mesh equation
#     x'' + 2ζ x' + K̄(τ) f(x) = T̄g,      x = λ̄ − ē (dynamic transmission error / θ_b)
# for the three misalignment cases of the seed's Table 1, as three cases of one study. Model
# `sbg_torsional` (docs/models.md); the numbers below, one by one:
#
# Stated by the seed: ζ = 0.01; torque 250 N m; backlash 0.015 mm; αn = 20°, βm = 5°; teeth
#   19/32, module 2.75 mm, pitch angle 30.42°, face width 12 mm (Table 2); peak-to-peak mesh
#   stiffness 0.428 / 0.318 / 0.378 MN/mm for cases 1 / 2 / 3 (Table 1); ω/ωn in (0.1, 2.5),
#   1000 transient and 3000 analysed periods, forward and backward continuation (§3).
# Not given by the seed, and where ours come from (MODELS.md §3.5):
#   * the stiffness samples (the seed's Fig. 3, data of its ref. [1]) and the mean k0: the
#     tables in data/seed002/ are rectangular waves (double-tooth contact over 0.70 of the mesh
#     period, from the contact ratio 1.70; 41 samples, fitted by S = 20 harmonics as the
#     seed's Eq. (4) does with S = (N_p − 1)/2), mean 1. Their relative peak-to-peak Δ is
#     inferred from the seed's own 1T–2T tongue edges (case 1: 1.837 and 2.160; cases 2 and 3:
#     "about 1.9" and "about 2.1"), by Floquet analysis of the contact orbit's variational
#     (Hill) equation: data/seed002/make_tables.py rebuilds the tables and prints the fit.
#     So those edges are inputs here, not results (docs/reproduction.md). Then k0 = p-p / Δ:
#     case 1: Δ = 0.6643, k0 = 6.443e8 N/m; cases 2, 3: Δ = 0.4102, k0 = 7.752e8 / 9.215e8 N/m.
#   * the backlash 0.015 mm read as the half gap (the dead zone's half-width): T̄g = F_n/(b k0)
#     with F_n = T / (r_m1 cos αn cos βm) = 11.57 kN, r_m1 = 23.09 mm (derived from Table 2).
#     The model converts this (model.physical; each case sets its own k0).
#   * the transmission error: none. The seed's LTE p-p (Table 1) does not fit this k0 (it
#     would imply k0 ≈ 2.3 MN/mm, MODELS.md §3.5 item 3), so it is left out.
#   * the initial state of the first frequency of each line: static contact x = 1 + T̄g.
#   * the sweep grid: 0.005 in ω/ωn (481 points), fine enough for the seed's narrowest stated
#     window (0.620 to 0.633, backward); the step count per frequency is `auto`.
study: sbg_misalignment
model:
  name: sbg_torsional
  physical:
    torque: 250.0                       # T1 [N m]
    half_backlash: 1.5e-5               # [m]
    mean_mesh_stiffness: 6.443e8        # k0 [N/m], set by each case
    mean_radius: 0.02309                # r_m1 [m]
    pressure_angle_deg: 20.0
    spiral_angle_deg: 5.0
  params:
    zeta: 0.01
    stiffness_table: {file: data/seed002/case1_stiffness.csv}   # set by each case
    table_harmonics: 20                 # S
    stiffness_harmonics: []
    error_harmonics: []
    backlash: 1.0                       # the dead zone's half-width is θ_b: 1 by the scaling
    omega: 1.0                          # overridden by the sweep
solver:
  method: rk4
  steps_per_period: auto                # N(ω) = max(64, ⌈50 ω_max / ω⌉, 20 S)
  transient_periods: 1000
  periods: 3000
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 200}
  lyapunov: {exponents: 1}
  rms: true
sweep:
  parameter: omega
  values: {start: 0.1, stop: 2.5, num: 481}
  direction: both
  cases:
    - name: "case 1 axial 0.01 mm"
      stiffness_table: {file: data/seed002/case1_stiffness.csv}
      mean_mesh_stiffness: 6.443e8
    - name: "case 2 radial 0.015 mm"
      stiffness_table: {file: data/seed002/case2_stiffness.csv}
      mean_mesh_stiffness: 7.752e8
    - name: "case 3 axial and radial"
      stiffness_table: {file: data/seed002/case3_stiffness.csv}
      mean_mesh_stiffness: 9.215e8
