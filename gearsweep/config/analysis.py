"""``analysis:``: what is computed at each point (Poincaré samples, Lyapunov exponents, RMS)
and how a point is classified.

``analysis.classify.lle_zero_tolerance`` is the one definition of chaos in gearsweep: a point
is chaotic when no period is found and its largest Lyapunov exponent exceeds it. The
classification, the figures, the tables and the stochastic study all use it.
"""

from __future__ import annotations

from gearsweep.config._checks import Bool, Float, Int, Observables, StateCount
from gearsweep.config._schema import Derived, Section, key, section


@section
class Poincare:
    """Poincaré section: the observables sampled once per forcing period."""

    observables: tuple[str, ...] = key(
        Derived(lambda scope: [scope.model().observables[0]], "the model's first observable"),
        Observables(),
        "observables sampled once per forcing period",
    )
    max_points: int = key(
        200, Int(1, limit=1_000_000), "Poincaré samples kept per point (the last ones)"
    )


@section
class Lyapunov:
    """Lyapunov exponents from the variational equation."""

    exponents: int = key(1, StateCount(0), "leading exponents computed: 1 = largest only, 0 = none")


@section
class Classify:
    """Classification of each point: periodic (with its period), quasi-periodic or chaotic."""

    period_tolerance: float = key(
        1e-6,
        Float(0.0, exclusive_min=True),
        "tolerance, relative to max(1, max |x|), under which Poincaré samples repeat",
    )
    max_period: int = key(
        32, Int(1, limit=10_000), "longest period (in forcing periods) looked for"
    )
    lle_zero_tolerance: float = key(
        0.002,
        Float(0.0),
        "chaos: no period found and the largest Lyapunov exponent above this",
    )


@section
class Analysis:
    """What is computed at each point."""

    poincare: Poincare = key(None, Section(Poincare), "Poincaré section")
    lyapunov: Lyapunov = key(None, Section(Lyapunov), "Lyapunov exponents")
    rms: bool = key(True, Bool(), "RMS of each observable over the analysed periods")
    classify: Classify = key(None, Section(Classify), "classification of each point")
