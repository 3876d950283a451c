# Variant of configs/sbg_backlash.yaml with d3 = 1 (the plain form of the reduced equation,
# κh d3 = κh, as in the study-file example of the product contract) instead of the d3 = 0.634
# read from the seed's E[LLE].
# Everything else is the seed's §2 / §3 study. With d3 = 1 the model has a chaotic band
# (b ≈ 1.80-2.0, with small windows near 1.71-1.79), so the chaotic index, the critical
# backlash values and the critical variance σc²(μ) are not trivially 0 / not reached.
# This is a demonstration of the stochastic study, not a reproduction of the seed's numbers.
study: sbg_backlash_d3_1
model:
  name: sbg_mesh
  params:
    zeta: 0.05                          # ζh
    d3: 1.0                             # cos αn cos βm = 1 (see the head of the file)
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
  # a second chaos indicator beside the LLE: the 0–1 test (Gottwald & Melbourne) on the
  # Poincaré samples of λ, K per point at /sweep/<line>/zero_one
  zero_one: true
  # spectra of λ at every sweep point (the waterfall figure) and at the kept points: FFT over
  # 64 forcing periods, Hann window, orders up to 4 ωh
  spectrum: {observables: [mesh_displacement], sweep: true, max_harmonic: 4, periods: 64}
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
# Means: in the stable interval below the first chaotic window, nearer and nearer to its edge.
stochastic:
  parameter: backlash
  distribution: normal
  mean: [0.9, 1.3, 1.5, 1.6, 1.65, 1.7]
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
    means: {start: 0.05, stop: 1.75, num: 35}   # the σc²(μ) curve over the stable interval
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
