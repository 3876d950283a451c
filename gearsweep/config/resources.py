"""A memory estimate of a study, checked when the study is resolved.

A study whose results cannot fit in this machine's memory is refused before anything runs,
with the key that dominates the estimate, its value, the sizes and how large it may be.

The estimate is deliberately simple: 8 bytes per number, linear in every count, the terms
below. Every term is held in memory by the run; every term but ``kernel_buffers`` is also
written to the store (but ``batches``), which is what :func:`estimate_bytes` gives the
runner to check disk space with.

``sweep``
    lines (1; 2 for ``direction: both``; times the cases; times the rows of a map) × points
    × (Poincaré samples × observables + exponents + RMS per observable + final state + 8
    per-point scalars + the spectra: spectrum observables × (orders + 2 × peaks + 1) with
    ``analysis.spectrum.sweep``), where the Poincaré samples per point are
    min(``max_points``, ``periods``).
``monte_carlo``
    means × variances × samples × 3 (drawn value, LLE, status), when the method includes
    Monte Carlo.
``critical_variance``
    critical-variance curve means × samples, when ``critical_variance.means`` is given.
``batches``
    under ``critical_variance.criterion: batch_probability``, the uniforms and draws of one
    mean's Monte Carlo replicate batches: replicates × batch size × 2 (held in memory while
    that mean is computed, not written).
``quadrature``
    the LLE map, grid points × 4 (value, LLE, motion, period), when the method includes
    quadrature.
``verification``
    means × verification draws × rounds × 5 (value, LLE, motion, period, status), when the
    method includes quadrature.
``points``
    ``points:`` entries × 50 000 kept history samples × (state + time).
``kernel_buffers``
    one Poincaré buffer per worker: workers × Poincaré samples × observables.

``kernel_buffers`` and ``batches`` are held in memory only (:data:`HELD_ONLY`).

At most half of the physical memory (``os.sysconf``) is allowed, leaving room for Python, the
compiled kernels and the rest of the machine.
"""

from __future__ import annotations

import math
import os
from dataclasses import dataclass, replace
from typing import Protocol

from gearsweep.config._messages import Ctx, KeyPath
from gearsweep.config.analysis import Analysis
from gearsweep.config.grid import Grid
from gearsweep.config.model import ModelSection
from gearsweep.config.params import Params
from gearsweep.config.run import Run
from gearsweep.config.solver import Solver
from gearsweep.config.stochastic import Stochastic
from gearsweep.config.sweep import Sweep
from gearsweep.models import get_model


class Study(Protocol):
    """What the estimate reads of a :class:`gearsweep.config.Study` (named here so that this
    module, which the study calls, does not import it)."""

    model: ModelSection
    solver: Solver
    analysis: Analysis
    sweep: Sweep | None
    stochastic: Stochastic | None
    points: tuple[Params, ...] | None
    run: Run


BYTES_PER_NUMBER = 8
#: time-history samples kept per ``points:`` entry (the runner's HISTORY_SAMPLES)
HISTORY_SAMPLES = 50_000
#: per-point scalars besides the arrays: status, motion, period, events, timing, ...
POINT_SCALARS = 8
#: numbers per Monte Carlo draw, per LLE map point, per verification draw
MC_NUMBERS, MAP_NUMBERS, VERIFICATION_NUMBERS = 3, 4, 5
#: the share of physical memory a study may use
#: terms held in memory only, not written to the store
HELD_ONLY = ("kernel_buffers", "batches")
MEMORY_SHARE = 0.5


@dataclass(frozen=True)
class Counts:
    """The counts the estimate is linear in (0 where a part of the study is absent)."""

    lines: int
    sweep_points: int
    spectral_numbers: int
    poincare_samples: int
    observables: int
    exponents: int
    dim: int
    workers: int
    means: int
    variances: int
    draws: int
    curve_means: int
    replicates: int
    batch_size: int
    monte_carlo: bool
    grid_points: int
    verification_draws: int
    rounds: int
    point_entries: int


def _terms(c: Counts) -> dict[str, int]:
    """Bytes of each term (see the module docstring)."""
    record = c.poincare_samples * c.observables + c.exponents + c.observables + c.dim
    record += c.spectral_numbers
    terms = {
        "sweep": c.lines * c.sweep_points * (record + POINT_SCALARS),
        "monte_carlo": c.means * c.variances * c.draws * MC_NUMBERS if c.monte_carlo else 0,
        "critical_variance": c.curve_means * c.draws,
        "batches": 2 * c.replicates * c.batch_size,
        "quadrature": c.grid_points * MAP_NUMBERS,
        "verification": c.means * c.verification_draws * c.rounds * VERIFICATION_NUMBERS,
        "points": c.point_entries * HISTORY_SAMPLES * (c.dim + 1),
        "kernel_buffers": c.workers * c.poincare_samples * c.observables,
    }
    return {name: n * BYTES_PER_NUMBER for name, n in terms.items()}


def _counts(study: Study) -> Counts:
    model = get_model(study.model.name)
    periods = study.solver.periods
    sweep, sto = study.sweep, study.stochastic
    if sweep is not None and sweep.parameter == "solver.periods":
        periods = int(sweep.values.bounds()[1])
    quadrature = sto is not None and sto.method in ("quadrature", "both")
    verification = sto.quadrature.verification if quadrature else None
    curve = sto.critical_variance.means if sto is not None else None
    spec = study.analysis.spectrum
    spectral = 0
    if spec.sweep:
        n_freq = int(math.floor(spec.max_harmonic * spec.periods + 1e-9)) + 1
        spectral = len(spec.observables) * (n_freq + 2 * spec.peaks + 1)
    return Counts(
        lines=len(sweep.lines) * len(sweep.case_list) * sweep.n_rows if sweep is not None else 0,
        sweep_points=len(sweep.values) if sweep is not None else 0,
        spectral_numbers=spectral,
        poincare_samples=min(study.analysis.poincare.max_points, periods),
        observables=len(study.analysis.poincare.observables),
        exponents=study.analysis.lyapunov.exponents,
        dim=model.dim,
        workers=study.run.jobs or os.cpu_count() or 1,
        means=len(sto.mean) if sto is not None else 0,
        variances=len(sto.variance) if sto is not None else 0,
        draws=sto.samples if sto is not None else 0,
        curve_means=len(curve) if curve is not None else 0,
        replicates=_batched(sto).replicates if _batched(sto) else 0,
        batch_size=_batch_size(sto) if _batched(sto) else 0,
        monte_carlo=sto is not None and sto.method in ("monte_carlo", "both"),
        grid_points=sto.quadrature.grid_points if quadrature else 0,
        verification_draws=verification.draws if verification is not None else 0,
        rounds=verification.rounds if verification is not None else 0,
        point_entries=len(study.points or ()),
    )


def _batched(sto):
    """The critical-variance section when it uses the batch criterion, else None."""
    cv = sto.critical_variance if sto is not None else None
    return cv if cv is not None and cv.criterion == "batch_probability" else None


def _batch_size(sto) -> int:
    n = sto.critical_variance.batch_size
    return int(sto.samples if n is None else n)


def estimate_bytes(study: Study) -> dict[str, int]:
    """Estimated bytes of each part of a study's results (see the module docstring).

    Returns
    -------
    dict
        ``sweep``, ``monte_carlo``, ``critical_variance``, ``quadrature``, ``verification``,
        ``points``, ``kernel_buffers`` (0 for parts the study does not have). All are held in
        memory; all but ``kernel_buffers`` are written to the store.
    """
    return _terms(_counts(study))


def physical_memory() -> int | None:
    """Bytes of physical memory of this machine, or None where the system does not say."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (AttributeError, ValueError, OSError):
        return None


def format_bytes(n: float) -> str:
    """``1536`` -> ``"1.5 KiB"``."""
    for unit in ("B", "KiB", "MiB", "GiB", "TiB", "PiB"):
        if abs(n) < 1024 or unit == "PiB":
            return f"{n:.0f} {unit}" if unit == "B" else f"{n:.1f} {unit}"
        n /= 1024
    raise AssertionError("unreachable")


# --------------------------------------------------------------------------------------------
# The key to blame


@dataclass(frozen=True)
class _Factor:
    """A count one term is linear in, the key that sets it, and what it counts."""

    field: str
    path: KeyPath
    value: object
    unit: str


def _grid_factor(field: str, path: KeyPath, grid: Grid, unit: str) -> _Factor:
    if grid.is_linspace:
        return _Factor(field, path + ("num",), grid.num, unit)
    return _Factor(field, path, grid.to_yaml(), unit)


def _factors(study: Study) -> dict[str, list[_Factor]]:
    """For each term, the counts it is linear in that a study file sets directly."""
    sto = study.stochastic
    max_points = _Factor(
        "poincare_samples",
        ("analysis", "poincare", "max_points"),
        study.analysis.poincare.max_points,
        "Poincaré samples per point",
    )
    factors: dict[str, list[_Factor]] = {"sweep": [max_points], "kernel_buffers": [max_points]}
    if study.sweep is not None:
        factors["sweep"].insert(
            0, _grid_factor("sweep_points", ("sweep", "values"), study.sweep.values, "points")
        )
    if sto is not None:
        mean = _grid_factor("means", ("stochastic", "mean"), sto.mean, "means")
        variance = _grid_factor("variances", ("stochastic", "variance"), sto.variance, "variances")
        samples = _Factor("draws", ("stochastic", "samples"), sto.samples, "samples")
        factors["monte_carlo"] = [mean, variance, samples]
        factors["critical_variance"] = [samples]
        if sto.critical_variance.means is not None:
            path = ("stochastic", "critical_variance", "means")
            grid = sto.critical_variance.means
            factors["critical_variance"].insert(0, _grid_factor("curve_means", path, grid, "means"))
        if _batched(sto):
            cv_path = ("stochastic", "critical_variance")
            n = sto.critical_variance.batch_size
            factors["batches"] = [
                _Factor(
                    "replicates",
                    cv_path + ("replicates",),
                    sto.critical_variance.replicates,
                    "replicates",
                ),
                _Factor(
                    "batch_size",
                    cv_path + ("batch_size",) if n is not None else ("stochastic", "samples"),
                    _batch_size(sto),
                    "pairs per batch",
                ),
            ]
        factors["quadrature"] = [
            _Factor(
                "grid_points",
                ("stochastic", "quadrature", "grid_points"),
                sto.quadrature.grid_points,
                "grid points",
            )
        ]
        draws = sto.quadrature.verification.draws
        path = ("stochastic", "quadrature", "verification", "draws")
        factors["verification"] = [mean, _Factor("verification_draws", path, draws, "draws")]
    if study.points:
        factors["points"] = [
            _Factor("point_entries", ("points",), len(study.points), "points entries")
        ]
    return factors


def _describe(term: str, c: Counts) -> str:
    """What a term holds, with its numbers."""
    extra = c.exponents + c.observables + c.dim + POINT_SCALARS + c.spectral_numbers
    texts = {
        "sweep": f"the sweep's results ({c.lines} line(s) × {c.sweep_points} points × "
        f"({c.poincare_samples} Poincaré samples × {c.observables} observable(s) + {extra} "
        "other numbers) × 8 bytes)",
        "monte_carlo": f"the Monte Carlo draws ({c.means} means × {c.variances} variances × "
        f"{c.draws} samples × {MC_NUMBERS} numbers × 8 bytes)",
        "critical_variance": f"the critical-variance curve ({c.curve_means} means × "
        f"{c.draws} samples × 8 bytes)",
        "batches": f"one mean's replicate batches ({c.replicates} batches × {c.batch_size} "
        "pairs × 2 numbers × 8 bytes)",
        "quadrature": f"the LLE map ({c.grid_points} grid points × {MAP_NUMBERS} numbers × "
        "8 bytes)",
        "verification": f"the verification draws ({c.means} means × {c.verification_draws} "
        f"draws × {c.rounds} rounds × {VERIFICATION_NUMBERS} numbers × 8 bytes)",
        "points": f"the kept time histories ({c.point_entries} entries × {HISTORY_SAMPLES} "
        f"samples × {c.dim + 1} numbers × 8 bytes)",
        "kernel_buffers": f"the workers' Poincaré buffers ({c.workers} workers × "
        f"{c.poincare_samples} samples × {c.observables} observable(s) × 8 bytes)",
    }
    return texts[term]


def _largest_fitting(counts: Counts, name: str, budget: int) -> int:
    """The largest value of the count ``name`` that fits ``budget``, others unchanged."""
    total = sum(_terms(counts).values())
    base = sum(_terms(replace(counts, **{name: 0})).values())
    per_unit = (total - base) / max(getattr(counts, name), 1)
    return max(0, math.floor((budget - base) / per_unit)) if per_unit > 0 else 0


def check_fits(study: Study, ctx: Ctx) -> None:
    """Refuse a study whose estimated memory exceeds half this machine's memory.

    Raises
    ------
    ConfigError
        Naming the key whose count dominates the largest term, with its value, the estimate
        and the largest value that would fit.
    """
    memory = physical_memory()
    if memory is None:
        return
    budget = int(memory * MEMORY_SHARE)
    counts = _counts(study)
    terms = _terms(counts)
    total = sum(terms.values())
    if total <= budget:
        return
    factors = _factors(study)
    term = max((t for t in terms if factors.get(t)), key=terms.__getitem__)
    factor = max(factors[term], key=lambda f: getattr(counts, f.field))
    fits = _largest_fitting(counts, factor.field, budget)
    raise ctx.error(
        factor.path,
        f"the study would need {format_bytes(total)} of memory, "
        f"{format_bytes(terms[term])} of it for {_describe(term, counts)}; this machine has "
        f"{format_bytes(memory)} of memory and a study may use at most half of it, so at most "
        f"{fits} {factor.unit} fit",
        factor.value,
    )
