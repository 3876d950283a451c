"""Typed result records: what a computation hands to the store and what the store hands back.

The runner builds these from kernel results, the store writes them by the layout in
:mod:`gearsweep.store.layout` (which names, for every dataset, the record attribute it holds),
and the store's readers build them again from a file, so that plots, tables and the command
line work with the same types whether the numbers come from a run or from disk.

Shapes use: n points of a sweep line, k Lyapunov exponents, n_obs observables, dim state
components, m means, v variances, N Monte Carlo samples.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np


@dataclass
class PointRecord:
    """Outcome of one parameter point (one kernel call), never an exception.

    Attributes
    ----------
    status : 0 ok, else a code of :mod:`gearsweep.solvers.status`
    status_message : '' if ok, else what went wrong and what to change
    lyapunov : (k,) leading Lyapunov exponents per unit model time (NaN where not computed)
    poincare : (n_samples, n_obs) stroboscopic samples of the analysed observables, oldest first
    rms : (n_obs,) RMS of the observables over the analysed periods
    final_state : (dim,) state at the end of the last completed period
    n_events : switching crossings located by the integrator
    motion : motion class code (:mod:`gearsweep.analysis.classify`)
    period : detected period in forcing periods, 0 where none
    forcing_period : the forcing period T of this point, in model time units
    steps_per_period : integration steps per forcing period used for this point
    compute_s : wall time of the point in its worker, s
    zero_one : K of the 0–1 test on the Poincaré samples (NaN: not computed)
    spectrum : (n_spec, n_order) amplitude spectrum of each ``analysis.spectrum`` observable
        on the orders (multiples of the forcing frequency) 0, 1/P, ..., max_harmonic
        (empty: not computed)
    peak_to_peak : (n_spec,) max − min of each spectrum observable over the analysed window
    dominant_order : (n_spec, peaks) orders of the largest spectral peaks (NaN-padded)
    dominant_amplitude : (n_spec, peaks) their amplitudes
    switch_range : (n_switch, 2) least and greatest value of each switching function over the
        analysed periods (NaN: not computed); a sign change along a line is a grazing
    """

    status: int
    status_message: str
    lyapunov: np.ndarray
    poincare: np.ndarray
    rms: np.ndarray
    final_state: np.ndarray
    n_events: int
    motion: int
    period: int
    forcing_period: float
    steps_per_period: int
    compute_s: float = 0.0
    zero_one: float = float("nan")
    spectrum: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    peak_to_peak: np.ndarray = field(default_factory=lambda: np.empty(0))
    dominant_order: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    dominant_amplitude: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))
    switch_range: np.ndarray = field(default_factory=lambda: np.empty((0, 2)))

    @property
    def ok(self) -> bool:
        return self.status == 0

    @property
    def lle(self) -> float:
        """Largest Lyapunov exponent, NaN when failed or not computed."""
        if self.status != 0 or self.lyapunov.size == 0:
            return float("nan")
        return float(self.lyapunov[0])


@dataclass
class HistoryRecord:
    """A kept time history (``points:`` entry): the point's record and its samples.

    ``t`` (T,) sample times in model time units, ``state`` (T, dim) the state there,
    ``observables`` (T, n_observables) every observable of the model there.
    """

    index: int
    params: dict
    point: PointRecord
    t: np.ndarray
    state: np.ndarray
    observables: np.ndarray = field(default_factory=lambda: np.empty((0, 0)))

    @property
    def n_samples(self) -> int:
        return int(self.t.shape[0])


@dataclass
class LLEMapRecord:
    """The deterministic LLE map of a stochastic study (quadrature and critical values).

    (n,) arrays, ascending ``values``: LLE, motion code, period and status per map point.
    """

    values: np.ndarray
    lle: np.ndarray
    motion: np.ndarray
    period: np.ndarray
    status: np.ndarray


@dataclass
class CellStatistics:
    """What both stochastic methods give per (mean, variance) cell (seed 000 §3.1).

    (m, v) arrays: ``chaotic_index`` R in percent, ``lle_mean`` E[LLE], ``lle_std``
    STD[LLE], each with its ``*_ci`` (m, v, 2) interval at the study's confidence; and
    ``critical_variance`` (m,) σc² per mean (NaN: not reached) with its
    ``critical_variance_ci`` (m, 2): the order-statistics interval of the c-quantile (Monte
    Carlo) or the map-resolution bounds (quadrature), NaN under ``any_chaotic``.
    """

    chaotic_index: np.ndarray
    chaotic_index_ci: np.ndarray
    lle_mean: np.ndarray
    lle_mean_ci: np.ndarray
    lle_std: np.ndarray
    lle_std_ci: np.ndarray
    critical_variance: np.ndarray
    critical_variance_ci: np.ndarray


@dataclass
class MonteCarloRecord(CellStatistics):
    """Monte Carlo results over the (mean, variance) grid: the :class:`CellStatistics` over
    the valid draws, ``n_valid`` (m, v) draws that computed and lie inside the parameter's
    range, and the draws themselves: ``sample_values``, ``sample_lle``, ``sample_motion``,
    ``sample_status`` (m, v, N); ``critical_variance_band`` (m, 2) the 10–90 % band of the
    replicate batches' σc² (``batch_probability``; NaN under ``any_chaotic``).
    """

    n_valid: np.ndarray
    critical_variance_band: np.ndarray
    sample_values: np.ndarray
    sample_lle: np.ndarray
    sample_motion: np.ndarray
    sample_status: np.ndarray

    @property
    def n_failed(self) -> int:
        """Draws that failed or lie outside the parameter's valid range."""
        return int(np.count_nonzero(self.sample_status))


@dataclass
class QuadratureRecord(CellStatistics):
    """Quadrature over the LLE map, corrected by verification draws (control variate).

    The :class:`CellStatistics` are the verified estimates; (m, v) arrays: ``map_*`` the
    plain quadrature of the map, ``uncovered_mass`` the probability outside the map but
    inside the valid range, ``invalid_mass`` outside the parameter's valid range, ``ess`` the
    effective number of verification draws per cell. Per mean (m,): ``verification_rounds``
    and ``disagreements`` (draws that disagreed with the map, all rounds). Per verification
    draw (d,): ``verification_values``, ``_lle``, ``_motion``, ``_period``, ``_status``,
    ``_mean_index``, ``_round``, ``_disagree``.
    """

    map_chaotic_index: np.ndarray
    map_lle_mean: np.ndarray
    map_lle_std: np.ndarray
    uncovered_mass: np.ndarray
    invalid_mass: np.ndarray
    ess: np.ndarray
    verification_rounds: np.ndarray
    disagreements: np.ndarray
    verification_values: np.ndarray
    verification_lle: np.ndarray
    verification_motion: np.ndarray
    verification_period: np.ndarray
    verification_status: np.ndarray
    verification_mean_index: np.ndarray
    verification_round: np.ndarray
    verification_disagree: np.ndarray


@dataclass
class CriticalCurveRecord:
    """σc²(μ) on the curve's means (c,); None for a method that did not run. The ``_band``
    (c, 2) is the Monte Carlo 10–90 % band of the replicates, the ``_ci`` (c, 2) each
    method's interval (as :class:`CellStatistics`)."""

    mean: np.ndarray
    variance_monte_carlo: np.ndarray | None = None
    variance_quadrature: np.ndarray | None = None
    variance_monte_carlo_band: np.ndarray | None = None
    variance_monte_carlo_ci: np.ndarray | None = None
    variance_quadrature_ci: np.ndarray | None = None


@dataclass
class StochasticRecord:
    """Everything the ``stochastic:`` section of a study produced (store group /stochastic)."""

    parameter: str
    parameter_symbol: str
    parameter_unit: str
    lle_unit: str
    distribution: str
    method: str
    criterion: str
    confidence: float
    r_tolerance: float
    samples: int
    seed: int
    map_range: np.ndarray
    kernel_calls: int
    calls_by_phase: dict[str, int]
    mean: np.ndarray
    variance: np.ndarray
    lle_map: LLEMapRecord
    critical_values: np.ndarray
    curve: CriticalCurveRecord
    monte_carlo: MonteCarloRecord | None = None
    quadrature: QuadratureRecord | None = None
    failed_draws: int = 0
    notes: list[str] = field(default_factory=list)
    batch_confidence: float = float("nan")
    batch_size: int = 0
    replicates: int = 0

    @property
    def batch_level(self) -> float:
        """r* = 1 − (1 − c)^(1/N) of the batch criterion, as a fraction (NaN otherwise)."""
        if self.criterion != "batch_probability" or self.batch_size < 1:
            return float("nan")
        return -math.expm1(math.log1p(-self.batch_confidence) / self.batch_size)

    def definition(self) -> str:
        """One line that says what σc² means in this record."""
        if self.criterion == "batch_probability":
            return (
                f"σc²: smallest σ² at which a batch of N = {self.batch_size} pairs holds a "
                f"chaotic pair with probability ≥ c = {self.batch_confidence:g} "
                f"(R ≥ {100 * self.batch_level:.3g} %)"
            )
        return (
            f"σc² (any_chaotic): quadrature R > {self.r_tolerance:g}; Monte Carlo one batch "
            f"of {self.samples}"
        )

    @property
    def primary_method(self) -> str:
        """The method whose results sit at the SPEC paths: Monte Carlo when it ran."""
        return "monte_carlo" if self.monte_carlo is not None else "quadrature"

    @property
    def primary(self) -> MonteCarloRecord | QuadratureRecord:
        return self.monte_carlo if self.monte_carlo is not None else self.quadrature


@dataclass
class Event:
    """One bifurcation event of one sweep line (gearsweep.analysis.events), located (or not)
    by bisection on the swept parameter.

    ``kind`` one of gearsweep.analysis.events.KINDS; ``detail`` what changes, in ascending
    parameter order; ``lower`` < ``upper`` the final bracket; ``evaluations`` kernel calls of
    the bisection; ``located``: the bracket is within the tolerance (False: a point failed or
    the iteration limit was reached); ``jump_size`` the Hausdorff distance of the final
    bracket's Poincaré sets over the line's range; ``surface`` the switching function of a
    grazing.
    """

    line: str
    kind: str
    detail: str
    lower: float
    upper: float
    evaluations: int = 0
    located: bool = False
    jump_size: float = float("nan")
    surface: str = ""

    @property
    def value(self) -> float:
        return 0.5 * (self.lower + self.upper)


@dataclass
class EventTable:
    """Every event of a store (``/events``), by line then by value, with the settings."""

    events: list[Event] = field(default_factory=list)
    parameter: str = ""
    parameter_unit: str = "-"
    tolerance: dict = field(default_factory=dict)
    jump_fraction: float = float("nan")

    def of_line(self, line: str) -> list[Event]:
        return [e for e in self.events if e.line == line]
