"""``stochastic:``: one model parameter drawn at random over a batch of gear pairs (seed 000 §3).

For each mean μ and variance σ² of the drawn parameter, the fraction R of chaotic pairs and
the mean and spread of the largest Lyapunov exponent, by Monte Carlo, by quadrature over an LLE
map of the deterministic system, or both; and the critical variance σc²(μ).

A point is chaotic by the one definition of :mod:`gearsweep.config.analysis`
(``analysis.classify.lle_zero_tolerance``): the former ``stochastic.threshold`` is refused.
"""

from __future__ import annotations

from gearsweep.config._checks import (
    Choice,
    Float,
    GridOf,
    Int,
    Interval,
    Optional,
    ParameterValue,
    VariedParameter,
)
from gearsweep.config._schema import REQUIRED, Section, key, section
from gearsweep.config.grid import Grid

DISTRIBUTIONS = ("normal", "truncated_normal", "uniform")
STOCHASTIC_METHODS = ("monte_carlo", "quadrature", "both")
CRITERIA = ("batch_probability", "any_chaotic")

THRESHOLD_REMOVED = (
    "this key was removed: chaos has one definition for the classification, the figures, the "
    "tables and the stochastic study, `analysis.classify.lle_zero_tolerance` (a point is "
    "chaotic when no period is found and its LLE exceeds it). Delete `stochastic.threshold` "
    "and set `analysis.classify.lle_zero_tolerance` instead"
)

_OPEN_UNIT = Float(0.0, 1.0, exclusive_min=True, exclusive_max=True)
_POSITIVE = Float(0.0, exclusive_min=True)


@section
class Verification:
    """Draws from the means' variance mixture, stratified, that check the LLE map between its
    grid points; see docs/store.md."""

    draws: int = key(48, Int(2, limit=1_000_000), "verification draws per mean and round")
    rounds: int = key(2, Int(1, 10), "verification rounds (more draws where the map disagreed)")
    lle_tolerance: float = key(
        0.005,
        _POSITIVE,
        "an LLE difference above this between a draw and the map counts as a disagreement",
    )


@section
class Quadrature:
    """The LLE map of the deterministic system that the quadrature integrates."""

    grid_points: int = key(201, Int(3, limit=1_000_000), "points of the LLE map before refinement")
    range: tuple[float, float] | None = key(
        None,
        Optional(Interval(ParameterValue())),
        "parameter range of the map; `null`: wide enough for every density used",
    )
    tolerance: float = key(1e-6, _POSITIVE, "bisection width of the critical parameter values")
    refine_tolerance: float = key(
        1e-4,
        _POSITIVE,
        "bisection width of class changes under the densities (narrow chaotic windows)",
    )
    verification: Verification = key(
        None, Section(Verification), "verification draws that check the map"
    )


@section
class CriticalVariance:
    """The critical variance σc²(μ): the smallest variance at which a batch turns chaotic.

    ``batch_probability`` (default): the smallest σ² at which a batch of ``batch_size``
    pairs contains at least one chaotic pair with probability >= ``confidence``, i.e.
    1 − (1 − R(μ, σ²))^N >= c; the same definition for quadrature (root of that equation
    with the map's R) and Monte Carlo (the c-quantile over ``replicates`` batches, with a
    10–90 % band and an order-statistics interval). ``any_chaotic``: the seed's own reading,
    quadrature's R above ``r_tolerance`` and one Monte Carlo batch's first chaotic σ.
    """

    criterion: str = key(
        "batch_probability",
        Choice(CRITERIA),
        "`batch_probability`: a batch of `batch_size` pairs holds a chaotic pair with "
        "probability >= `confidence`; `any_chaotic`: the seed's criterion (R above "
        "`r_tolerance` for quadrature, one batch's first chaotic σ for Monte Carlo)",
    )
    confidence: float = key(
        0.5,
        _OPEN_UNIT,
        "c of `batch_probability`: the probability that a batch holds a chaotic pair at σc²",
    )
    batch_size: int | None = key(
        None,
        Optional(Int(1, limit=10_000_000_000)),
        "N of `batch_probability`: gear pairs per batch; `null`: `stochastic.samples`",
    )
    replicates: int = key(
        20,
        Int(2, limit=100_000),
        "Monte Carlo batches per mean of `batch_probability` (σc is their c-quantile)",
    )
    interval_confidence: float = key(
        0.95,
        _OPEN_UNIT,
        "coverage of every confidence interval of the study (R, E[LLE], STD[LLE], σc²)",
    )
    r_tolerance: float = key(
        1e-6,
        _OPEN_UNIT,
        "`any_chaotic`, quadrature: a chaotic fraction R above this counts as chaos reached",
    )
    means: Grid | None = key(
        None,
        Optional(GridOf(ParameterValue())),
        "means of the σc²(μ) curve; `null`: no curve",
    )


@section(removed={"threshold": THRESHOLD_REMOVED})
class Stochastic:
    """A stochastic study of one model parameter."""

    parameter: str = key("backlash", VariedParameter(), "the scalar model parameter drawn")
    distribution: str = key("normal", Choice(DISTRIBUTIONS), "distribution of the draws")
    mean: Grid = key(REQUIRED, GridOf(ParameterValue()), "means μ of the distribution")
    variance: Grid = key(
        REQUIRED, GridOf(Float(0.0, label="variance")), "variances σ² of the distribution"
    )
    samples: int = key(
        300, Int(1, limit=10_000_000), "Monte Carlo draws (gear pairs) per mean and variance"
    )
    seed: int = key(0, Int(0, limit=2**63 - 1), "seed of the random draws")
    method: str = key(
        "monte_carlo",
        Choice(STOCHASTIC_METHODS),
        "Monte Carlo, quadrature over the LLE map, or both",
    )
    critical_variance: CriticalVariance = key(
        None, Section(CriticalVariance), "the critical variance σc²(μ)"
    )
    quadrature: Quadrature = key(None, Section(Quadrature), "the LLE map and its quadrature")
