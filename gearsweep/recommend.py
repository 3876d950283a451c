"""The tolerance-design answer of a store (``gearsweep recommend STORE``).

Which nominal values of the studied parameter keep the motion out of chaos, and by how much:

* a stochastic study (``/stochastic``): for a production spread σ and an accepted chaotic
  index P (percent of a batch; by default the store's critical-variance definition, under
  ``batch_probability`` R* = 1 − (1 − c)^(1/N): a batch of N pairs holds a chaotic pair with
  probability at most c), the intervals of the mean μ with R(μ, σ) <= P, from the
  chaotic set of the deterministic LLE map (the quadrature's R), with the distance of each
  interval end to the nearest chaotic edge in units of σ (table ``admissible_means``), and
  σc² per mean with its interval (table ``critical_variance``);
* sweep lines (``/sweep``): the maximal runs of computed, non-chaotic points of each line,
  with the distance of each end to the critical value beyond it (table ``stable_intervals``).

The logic lives in :mod:`gearsweep.analysis.tolerance`; this module reads the store through
:class:`gearsweep.store.StoreReader` and renders :class:`gearsweep.tables.Table` objects with
:func:`gearsweep.tables.format_table` (Markdown with the title as a heading, or CSV).
"""

from __future__ import annotations

import math

import numpy as np

from gearsweep.analysis import stochastic as sto
from gearsweep.analysis import tolerance as tol
from gearsweep.records import StochasticRecord
from gearsweep.store import LineData
from gearsweep.tables import PENDING, Table, critical_variance_table, format_table

__all__ = [
    "admissible_means_table",
    "format_tables",
    "parameter_bounds",
    "recommend_tables",
    "stable_intervals_table",
]

#: relative accuracy of the admissible interval ends, as a fraction of the map's range
EDGE_RTOL = 1e-7
#: critical values listed in a title at most
_TITLE_VALUES = 8


def parameter_bounds(model: str, parameter: str) -> tuple[float | None, float | None] | None:
    """(minimum, maximum) of a model's parameter (None = unbounded), as the stochastic runner
    uses them (lower bound of the truncated normal, valid range of the quadrature); None
    when the model or the parameter cannot be found (e.g. a plug-in that is not installed)."""
    from gearsweep.models import ModelLoadError, get_model

    try:
        par = get_model(model).parameter(parameter)
    except (KeyError, ModelLoadError, ImportError):
        return None
    return (par.minimum, par.maximum)


def _g(x: float, fmt: str = ".6g") -> str:
    """A number, ``inf`` for an infinite one (CSV-readable), ``n/a`` for NaN."""
    if math.isnan(x):
        return "n/a"
    if math.isinf(x):
        return "inf" if x > 0 else "-inf"
    return format(x, fmt)


def _interval_text(intervals: list[tuple[float, float]]) -> str:
    if not intervals:
        return "empty (no chaotic point on the map)"
    return " ∪ ".join(f"({a:.6g}, {b:.6g}]" for a, b in intervals)


def _values_text(values: np.ndarray) -> str:
    vals = [f"{c:.6g}" for c in np.asarray(values, dtype=float)]
    if not vals:
        return "none"
    if len(vals) > _TITLE_VALUES:
        return ", ".join(vals[:_TITLE_VALUES]) + f", … ({len(vals)} in all)"
    return ", ".join(vals)


def _study_sigmas(rec: StochasticRecord) -> list[float]:
    var = np.asarray(rec.variance, dtype=float)
    var = var[np.isfinite(var) & (var >= 0.0)]
    return [float(s) for s in np.unique(np.sqrt(var))]


def admissible_means_table(
    rec: StochasticRecord,
    sigmas: list[float],
    max_chaotic: float,
    bounds: tuple[float | None, float | None] | None,
) -> Table:
    """Table ``admissible_means``: per σ, the intervals of μ with R(μ, σ) <= `max_chaotic`.

    Parameters
    ----------
    rec : the store's stochastic record (its LLE map must hold points)
    sigmas : standard deviations σ >= 0, parameter unit
    max_chaotic : P, percent in [0, 100]
    bounds : (minimum, maximum) of the parameter (:func:`parameter_bounds`), or None when
        unknown: then R is conditional on the map range only, and a truncated normal cannot
        be evaluated (ValueError)

    Returns
    -------
    Table with one row per interval (or one ``none: …`` row per σ without one); margins
    are the distance of each end to the nearest chaotic edge, in σ and in parameter units
    (``range end`` for an end at the map's or valid range's end; ``n/a`` in σ for σ = 0)
    """
    lmap = rec.lle_map
    m = sto.LLEMap(lmap.values, lmap.lle, lmap.motion, lmap.period)
    intervals = sto.chaotic_intervals(m)
    lo, hi = float(m.values[0]), float(m.values[-1])
    lower = None if bounds is None else bounds[0]
    if rec.distribution == "truncated_normal" and lower is None:
        raise ValueError(
            f"the truncated normal of `{rec.parameter}` needs the parameter's lower bound, "
            "which the store's model does not give (is its plug-in installed?)"
        )
    valid = None if bounds is None else bounds
    r_lo, r_hi = tol.restriction((lo, hi), valid)
    p = rec.parameter_symbol or rec.parameter
    header = [
        "σ",
        f"μ from ({p})",
        f"μ to ({p})",
        "width",
        "max R in interval [%]",
        "margin low [σ]",
        "margin high [σ]",
        f"margin low [{p}]",
        f"margin high [{p}]",
    ]
    rows = []
    for sigma in sigmas:
        found = tol.admissible_means(
            intervals,
            rec.distribution,
            sigma,
            max_chaotic,
            lo,
            hi,
            lower=lower,
            valid=valid,
            tolerance=EDGE_RTOL * (hi - lo),
        )
        if not found:
            msg = f"none: no mean keeps R <= {max_chaotic:g}% at σ = {sigma:.4g}"
            rows.append([f"{sigma:.4g}", msg] + [""] * (len(header) - 2))
            continue
        for start, stop, worst in found:
            ends = []
            for x, at_end in ((start, start <= r_lo), (stop, stop >= r_hi)):
                d = tol.nearest_edge_distance(x, intervals)
                if at_end:
                    ends.append(("range end", "range end"))
                else:
                    in_sigma = _g(d / sigma, ".3f") if sigma > 0.0 else "n/a"
                    ends.append((in_sigma, _g(d, ".4g")))
            rows.append(
                [
                    f"{sigma:.4g}",
                    f"{start:.6g}",
                    f"{stop:.6g}",
                    f"{stop - start:.4g}",
                    _g(worst, ".4g"),
                    ends[0][0],
                    ends[1][0],
                    ends[0][1],
                    ends[1][1],
                ]
            )
    if bounds is None:
        valid_text = "valid range unknown, R conditional on the map range"
    else:
        fmt = lambda b, inf: inf if b is None else f"{b:g}"  # noqa: E731
        valid_text = f"valid range [{fmt(bounds[0], '-inf')}, {fmt(bounds[1], 'inf')}]"
    batch = ""
    if rec.criterion == "batch_probability" and math.isclose(
        max_chaotic, default_max_chaotic(rec), rel_tol=1e-12
    ):
        batch = (
            f" (a batch of N = {rec.batch_size} pairs holds a chaotic pair with probability "
            f"<= c = {rec.batch_confidence:g}, the store's σc² definition)"
        )
    title = (
        f"Admissible means of {rec.parameter} {p}: R <= {max_chaotic:.4g}%{batch} of a "
        f"{rec.distribution.replace('_', ' ')} batch B ~ (μ, σ²); chaotic set from the LLE map "
        f"({m.values.size} points on [{lo:.6g}, {hi:.6g}], {valid_text}): "
        f"{_interval_text(intervals)}; critical values {_values_text(rec.critical_values)}"
    )
    return Table("admissible_means", title, header, rows)


def _line_motion(line: LineData) -> np.ndarray:
    return np.where(line.done, line.motion, PENDING)


def stable_intervals_table(lines: list[LineData]) -> Table:
    """Table ``stable_intervals``: per sweep line, the maximal runs of computed, non-chaotic
    points (:func:`gearsweep.analysis.tolerance.stable_intervals`), margins in parameter
    units (inf at a grid end) and what lies beyond each end."""
    p = lines[0].parameter_symbol or lines[0].parameter
    header = [
        "line",
        f"{p} from",
        f"{p} to",
        "width",
        "points",
        "motion",
        f"margin low [{p}]",
        "beyond low",
        f"margin high [{p}]",
        "beyond high",
    ]
    rows = []
    for line in lines:
        runs = tol.stable_intervals(line.values, _line_motion(line), line.period)
        if not runs:
            msg = "none: no computed, non-chaotic point on this line"
            rows.append([line.name, msg] + [""] * (len(header) - 2))
        for run in runs:
            rows.append(
                [
                    line.name,
                    f"{run['start']:.6g}",
                    f"{run['stop']:.6g}",
                    f"{run['stop'] - run['start']:.4g}",
                    str(run["points"]),
                    ", ".join(run["motions"]),
                    _g(run["margin_low"], ".4g"),
                    run["beyond_low"],
                    _g(run["margin_high"], ".4g"),
                    run["beyond_high"],
                ]
            )
    title = (
        f"Stable intervals of {lines[0].parameter} {p} along each sweep line (computed, "
        "non-chaotic points; margin: distance of an end to the critical value beyond it, the "
        "midpoint to the next chaotic, failed or missing point)"
    )
    return Table("stable_intervals", title, header, rows)


def default_max_chaotic(rec: StochasticRecord | None) -> float:
    """The accepted chaotic index of the store's critical-variance definition, percent: under
    ``batch_probability`` R* = 1 − (1 − c)^(1/N) (a batch of N pairs holds a chaotic pair
    with probability c), so that the admissible means at σ = σc(μ) end at μ; otherwise 1 %."""
    if rec is not None and rec.criterion == "batch_probability" and rec.batch_size >= 1:
        return 100.0 * rec.batch_level
    return 1.0


def recommend_tables(reader, sigma: float | None, max_chaotic: float | None) -> list[Table]:
    """The tables that answer ``gearsweep recommend`` for one store.

    Parameters
    ----------
    reader : an open :class:`gearsweep.store.StoreReader`
    sigma : production spread σ >= 0 of the parameter (its unit), or None for every
        σ = sqrt(variance) of the stochastic study's variance grid (σ = 0 included: the
        deterministic stable intervals of the map)
    max_chaotic : P, the largest accepted chaotic index, percent in [0, 100]; None: the
        store's critical-variance definition (:func:`default_max_chaotic`)

    Returns
    -------
    ``[admissible_means, critical_variance]`` for a stochastic study (the second: σc² per
    mean with its interval, the largest spread each nominal value allows),
    ``[stable_intervals]`` for sweep lines, all (in this order) for a store with both

    Raises
    ------
    ValueError : a bad `sigma` or `max_chaotic`; a store with neither a stochastic study with
        an LLE map nor sweep lines (the message says what it lacks)
    """
    if sigma is not None and not (math.isfinite(sigma) and sigma >= 0.0):
        raise ValueError(f"--sigma must be finite and >= 0, got {sigma!r}")
    rec = reader.stochastic()
    max_chaotic = default_max_chaotic(rec) if max_chaotic is None else float(max_chaotic)
    if not 0.0 <= max_chaotic <= 100.0:  # NaN fails too
        raise ValueError(f"--max-chaotic must be a percentage in [0, 100], got {max_chaotic!r}")
    lines = reader.lines()
    tables: list[Table] = []
    missing = []
    if rec is None:
        missing.append("no stochastic study (group /stochastic)")
    elif np.asarray(rec.lle_map.values).size == 0:
        missing.append("a stochastic study without an LLE map (no map points)")
    else:
        sigmas = _study_sigmas(rec) if sigma is None else [float(sigma)]
        bounds = parameter_bounds(reader.header().model, rec.parameter)
        tables.append(admissible_means_table(rec, sigmas, max_chaotic, bounds))
        tables.append(critical_variance_table(rec))
    if lines:
        tables.append(stable_intervals_table(lines))
    else:
        missing.append("no sweep lines (group /sweep)")
    if not tables:
        raise ValueError(
            f"{reader.path}: nothing to recommend from: the store has {' and '.join(missing)}; "
            "run a study with a `stochastic:` or `sweep:` section"
        )
    return tables


def format_tables(tables: list[Table], as_csv: bool = False) -> str:
    """Text of the tables: Markdown (:func:`gearsweep.tables.format_table`, a ``###`` title
    and a pipe table each, separated by a blank line), or CSV: one table as plain CSV,
    several each preceded by ``# <name>`` and separated by a blank line."""
    if not as_csv:
        return "\n".join(format_table(t) for t in tables)
    if len(tables) == 1:
        return format_table(tables[0], as_csv=True)
    return "\n".join(f"# {t.name}\n" + format_table(t, as_csv=True) for t in tables)
