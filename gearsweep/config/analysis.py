"""``analysis:``: what is computed at each point (Poincaré samples, Lyapunov exponents, RMS)
and how a point is classified.

``analysis.classify.lle_zero_tolerance`` is the one definition of chaos in gearsweep: a point
is chaotic when no period is found and its largest Lyapunov exponent exceeds it. The
classification, the figures, the tables and the stochastic study all use it.
"""

from __future__ import annotations

from gearsweep.config._checks import Bool, Choice, Float, Int, Observables, StateCount
from gearsweep.config._messages import Ctx, KeyPath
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


LYAPUNOV_METHODS = ("variational", "two_trajectory")


@section
class Lyapunov:
    """Lyapunov exponents: from the variational equation (tangent vectors with saltation
    matrices at the events), or the largest one from two nearby trajectories."""

    exponents: int = key(1, StateCount(0), "leading exponents computed: 1 = largest only, 0 = none")
    method: str = key(
        "variational",
        Choice(LYAPUNOV_METHODS),
        "`variational`: tangent vectors, QR every period (Benettin et al. 1980); "
        "`two_trajectory`: a second trajectory at distance `separation`, renormalized every "
        "period (an independent check of the largest exponent; needs exponents <= 1)",
    )
    separation: float = key(
        1e-8,
        Float(0.0, 1e-3, exclusive_min=True),
        "`two_trajectory`: distance of the second trajectory (Euclidean, state units)",
    )

    def cross_check(self, ctx: Ctx, path: KeyPath) -> None:
        if self.method == "two_trajectory" and self.exponents > 1:
            raise ctx.error(
                path + ("exponents",),
                "the two_trajectory method gives the largest exponent only: use exponents: 1 "
                "(or method: variational for more)",
                self.exponents,
            )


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
