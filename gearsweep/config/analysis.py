"""``analysis:``: what is computed at each point (Poincaré samples, Lyapunov exponents, RMS)
and how a point is classified; spectra and the 0–1 test.

``analysis.classify.lle_zero_tolerance`` is the one definition of chaos in gearsweep: a point
is chaotic when no period is found and its largest Lyapunov exponent exceeds it. The
classification, the figures, the tables and the stochastic study all use it.
"""

from __future__ import annotations

from gearsweep.config._checks import Bool, Choice, Float, Int, Observables, Optional, StateCount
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


SPECTRUM_WINDOWS = ("hann", "rectangular", "blackman", "flattop")


@section
class Spectrum:
    """Amplitude spectra (FFT over whole forcing periods, windowed), dominant frequencies and
    peak-to-peak values of observables: for every ``points:`` entry, and for every sweep point
    with ``sweep: true``."""

    observables: tuple[str, ...] = key(
        Derived(lambda scope: [scope.model().observables[0]], "the model's first observable"),
        Observables(),
        "observables whose spectrum is computed",
    )
    window: str = key(
        "hann",
        Choice(SPECTRUM_WINDOWS),
        "FFT window (amplitudes corrected by its coherent gain: a tone on a bin reads its "
        "amplitude)",
    )
    max_harmonic: float = key(
        4.0,
        Float(0.0, 64.0, exclusive_min=True),
        "highest frequency kept, in multiples of the forcing (mesh) frequency",
    )
    periods: int = key(
        64,
        Int(4, limit=100_000),
        "forcing periods analysed (the first ones after the transient): the resolution is "
        "1/periods of the forcing frequency",
    )
    peaks: int = key(3, Int(1, limit=20), "dominant frequencies stored per observable")
    sweep: bool = key(
        False,
        Bool(),
        "also at every sweep (and map) point: the spectra over the parameter, the response "
        "waterfall",
    )


@section
class Events:
    """Bifurcation events along every 1-parameter line (gearsweep.analysis.events): jumps
    of the attractor and hysteresis between the directions, period doublings, grazings of
    switching surfaces, onset and end of chaos, each located between its grid points by
    bisection on the parameter."""

    enabled: bool = key(
        False,
        Bool(),
        "find the events after the sweep (kernel calls: about log2(spacing / tolerance) per "
        "event); stored under /events, drawn on the bifurcation diagrams, listed by "
        "`gearsweep table --which events`",
    )
    tolerance: float | None = key(
        None,
        Optional(Float(0.0, exclusive_min=True)),
        "width of the parameter interval each event is located to (swept parameter's "
        "units); null: 1/32 of the grid spacing",
    )
    jump_fraction: float = key(
        0.1,
        Float(0.0, 1.0, exclusive_min=True),
        "a jump: the Poincaré set of the first Poincaré observable moves between neighbours "
        "by more than this fraction of its range over the line",
    )
    max_events: int = key(
        200, Int(1, limit=100_000), "most events located per line (the rest are listed unlocated)"
    )


@section
class Analysis:
    """What is computed at each point."""

    poincare: Poincare = key(None, Section(Poincare), "Poincaré section")
    lyapunov: Lyapunov = key(None, Section(Lyapunov), "Lyapunov exponents")
    rms: bool = key(True, Bool(), "RMS of each observable over the analysed periods")
    classify: Classify = key(None, Section(Classify), "classification of each point")
    spectrum: Spectrum = key(
        None, Section(Spectrum), "amplitude spectra, dominant frequencies, peak-to-peak values"
    )
    events: Events = key(
        None,
        Section(Events),
        "bifurcation events found along each sweep line (jumps, hysteresis, period "
        "doublings, grazings, chaos onset and end)",
    )
    zero_one: bool = key(
        False,
        Bool(),
        "the 0–1 test for chaos (Gottwald & Melbourne 2009, median K over 100 random c) on the "
        "Poincaré samples of the first Poincaré observable, at every point: a second chaos "
        "indicator stored beside the LLE (K near 0 regular, near 1 chaotic)",
    )
