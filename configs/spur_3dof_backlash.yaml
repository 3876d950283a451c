# Seed 004 (spur gear 3-DOF with backlash and bearing clearance): backlash sweep
# b ∈ [0.06, 0.075] at ω = 2.3 with the bifurcation diagram and the largest Lyapunov exponent,
# in the resolved form of MODELS.md §5.4 item 3 (δ = x + y1 − y2 − e, bearing dead zones, the full δ
# equation; gearsweep models spur_3dof, docs/models/spur_3dof.md).
#
# Values stated by the seed: ω = 2.3, the b range [0.06, 0.075] and the point checks b = 0.059
# (periodic; outside the seed's own range, MODELS.md §5.4 item 5, kept as a point) and
# b = 0.063 (chaotic). Nothing else: the seed's parameter table has no numbers.
# Only the mesh backlash b is swept; the bearing clearances stay at b1 = b2 = 0.06 (the seed
# sweeps "backlash" alone).
# Values the seed leaves open, and where ours come from (MODELS.md §5.4 item 4 defaults):
#   equal gears as solid disks: μ1 = μ2 = m_c/m_i = 0.25;
#   k_b/k_h = 1, so k11 = k22 = μ k_b/k_hm = 0.25;
#   ζh = 0.05 (mesh), ζ11 = ζ22 = 0.02 (bearings); ε1 = 0.2, phase 0;
#   b1 = b2 = 0.06 (b_i = b̄ with the ω-sweep value b̄ = 0.06).
# Loads and errors (not in MODELS.md): the documented gear pair of docs/models/spur_3dof.md
# (k_hm = 2e8 N/m, b_c = 1 mm, 2000 N mean mesh force = 200 N/mm on a 10 mm face, a 5 µm
# static transmission error amplitude, 10 % torque fluctuation), chosen before any run and not
# fitted to the seed's intervals:
#   F'm = 0.01, ē1 = 0.005 (enters as −ē'' = 0.005 ω² cos ωτ), F'aT = 0.001, no bearing loads.
study: spur_3dof_backlash
model:
  name: spur_3dof
  params:
    coupling: full                      # the resolved equations (seed_literal: the seed's form)
    mass_ratio_1: 0.25                  # μ1 = m_c/m1
    mass_ratio_2: 0.25                  # μ2 = m_c/m2
    bearing_stiffness_1: 0.25           # k11 = k_b1/(m1 ω_n²)
    bearing_stiffness_2: 0.25           # k22
    zeta_mesh: 0.05                     # ζh (ζ33 = 1.5 ζh)
    zeta_bearing_1: 0.02                # ζ11
    zeta_bearing_2: 0.02                # ζ22
    stiffness_harmonics: [[0.2, 0.0]]   # κh = 1 + 0.2 cos(ω τ)
    error_harmonics: [[0.005, 0.0]]     # ē = 0.005 cos(ω τ)
    force_mean: 0.01                    # F'm
    force_harmonics: [[0.001, 0.0]]     # F'aT = 0.001 cos(ω τ)
    bearing_load_1: 0.0                 # F'b1
    bearing_load_2: 0.0                 # F'b2
    omega: 2.3                          # ω (seed 004)
    backlash: 0.06                      # overridden by the sweep
    bearing_clearance_1: 0.06           # b1 = b
    bearing_clearance_2: 0.06           # b2 = b
solver:
  method: rk4                           # fixed step, all six crossings located
  # MODELS.md §5.6: ω_max ≈ 1.38 (stiffest mesh) against ω ≥ 2.2, RK4 accurate from ~16
  # steps; 256 for clean switching and LLE
  steps_per_period: 256
  transient_periods: 1000
  periods: 1000
analysis:
  poincare: {observables: [mesh_deflection, mesh_velocity], max_points: 200}
  lyapunov: {exponents: 6}             # all six: their sum is the exact check −2(ζ11 + ζ22 + ζ33)
  rms: true
sweep:
  parameter: backlash
  values: {start: 0.06, stop: 0.075, num: 151}  # Δb = 1e-4 (the seed's ends 0.06125, 0.064,
                                                # 0.07245 need that resolution)
  # forward and backward continuation lines (final state of one b seeds the next)
  direction: both
points:                                 # kept time histories: the seed's point checks
  - {backlash: 0.059}
  - {backlash: 0.063}
