# Seed 000 (spiral bevel gear pair with backlash), §2: deterministic backlash sweep of the
# reduced dimensionless mesh equation
#     λ'' + 2 ζh d3 λ' + κh(τ) d3 f(λ) = fm + fv(τ) + fe(τ)
# with the bifurcation diagram and the largest Lyapunov exponent over b in [0, 2].
#
# Values stated by the seed: fm = 0.5, fv amplitude 2.092, ε = 0.2, ωh = 1, ζh = 0.05.
# Values the seed leaves open, and where ours come from:
#   d3 = 0.634: the seed's table gives E[LLE] = −0.0317 at σ² = 0 (μ = 0.9). While contact is
#       never lost the variational equation is linear with exponents −ζh·d3 (docs/models.md), so
#       d3 = 0.0317 / 0.05 = 0.634 (e.g. αn = 20°, βm ≈ 47.6°). This is read from the seed's
#       own number, not fitted to its critical backlash values.
#   phases: 0 for stiffness and force (the seed gives none); fv at the mesh frequency (ωF = ωh).
#   transmission error: none (the seed's §2 study names no error harmonics).
# The seed's critical backlash values (0.968, 1.046, 1.685, 1.853) are not reproduced by these
# parameters for any d3 we tried; the store reports what the model gives.
study: sbg_backlash
model:
  name: sbg_mesh
  params:
    zeta: 0.05                          # ζh
    d3: 0.634                           # cos αn cos βm (see above)
    stiffness_harmonics: [[0.2, 0.0]]   # κh = 1 + ε cos(ωh τ), ε = 0.2
    force_mean: 0.5                     # fm
    force_harmonics: [[2.092, 0.0]]     # fv = 2.092 cos(ωF τ)
    error_harmonics: []                 # no static transmission error
    omega: 1.0                          # ωh
    omega_force: null                   # ωF = ωh
    backlash: 0.9                       # overridden by the sweep
solver:
  method: rk4                           # fixed step, backlash crossings located
  steps_per_period: 256
  transient_periods: 500
  periods: 2000
analysis:
  poincare: {observables: [mesh_displacement, mesh_velocity], max_points: 200}
  lyapunov: {exponents: 1}
  rms: true
sweep:
  parameter: backlash
  values: {start: 0.0, stop: 2.0, num: 401}
  # forward and backward continuation lines (final state of one b seeds the next), so that
  # coexisting attractors show up as differences between the two lines
  direction: both
points:                                 # kept time histories
  - {backlash: 0.9}
  - {backlash: 1.9}
# Seed 000 §3: stochastic assembly backlash B ~ N(μ, σ²) over a batch of gear pairs.
# The seed's table gives its variance column as 0.012, 0.019², 0.025², 0.032, 0.042, mixing σ
# and σ²; we read it as σ = 0.012, 0.019, 0.025, 0.032, 0.042, i.e. the σ² below.
# Means: spread over the stable intervals the deterministic sweep finds (with these parameters
# the whole of [0, 2] is non-chaotic, see `gearsweep table`), including the seed's μ = 0.9.
stochastic:
  parameter: backlash
  distribution: normal
  mean: [0.3, 0.6, 0.9, 1.2, 1.5, 1.8]
  variance: [0.0, 0.000144, 0.000361, 0.000625, 0.001024, 0.001764]
  samples: 300                          # N pairs per (μ, σ²), as in the seed
  seed: 20261215
  method: both                          # Monte Carlo (the seed's) and verified quadrature
  critical_variance:                    # σc²(μ): the smallest σ² at which a batch of N pairs
    criterion: batch_probability        # holds a chaotic pair with probability >= c, by both
    confidence: 0.5                     # methods: c (the median batch)
    batch_size: 300                     # N, the seed's batch
    replicates: 20                      # Monte Carlo batches per mean (σc: their c-quantile)
    interval_confidence: 0.95           # coverage of every interval (R, E, STD, σc²)
    means: {start: 0.05, stop: 1.95, num: 39}   # the σc²(μ) curve
  quadrature:
    grid_points: 201                    # LLE map before refinement
    range: [0.0, 2.5]                   # map range: covers every density used
    refine_tolerance: 1.0e-4            # bisection of class changes under the densities (finds
                                        # narrow chaotic windows between grid points)
    tolerance: 1.0e-6                   # bisection width of the critical backlash values
    verification:                       # stratified draws per mean that check the map between
      draws: 48                         # its points (a window of other motion inside one grid
      rounds: 2                         # cell); disagreeing draws refine the map, the last
      lle_tolerance: 0.005              # round corrects R, E, STD (control variate)
# Chaos has one definition for the sweep, the figures and R: no period found and
# LLE > analysis.classify.lle_zero_tolerance (0.002 by default).
