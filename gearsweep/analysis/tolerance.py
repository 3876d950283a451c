"""Tolerance design: which nominal values keep a batch out of chaos (``gearsweep recommend``).

Two questions, both answered from results already in a store (pure functions, no store
access, no integration):

* Stochastic study: the parameter B of a batch is random, B ~ `Distribution` (kind, μ, σ²).
  For a production spread σ and an accepted chaotic index P (percent of the batch), which
  nominal means μ keep R(μ, σ) = P(B chaotic) <= P? :func:`chaotic_index_at` evaluates R
  from the chaotic intervals of the deterministic LLE map exactly as
  :func:`gearsweep.analysis.stochastic.quadrature_statistics` does, and
  :func:`admissible_means` returns the intervals of μ where R <= P, edges refined by
  bisection.
* Sweep line: :func:`stable_intervals` gives the maximal runs of computed, non-chaotic
  points along one parameter, with the distance from each end to the class change beyond
  (the margin a design value inside the run has before the motion changes).

A point is chaotic iff its motion code is ``CHAOTIC`` (:func:`gearsweep.analysis.classify.
is_chaotic`), the one definition shared with the classification, the tables and the figures.
"""

from __future__ import annotations

import math

import numpy as np
from scipy import optimize

from gearsweep.analysis import classify as _classify
from gearsweep.analysis import stochastic as _sto

__all__ = [
    "admissible_means",
    "chaotic_index_at",
    "nearest_edge_distance",
    "restriction",
    "stable_intervals",
]

#: half-width, in σ, of the dense window of means placed around every chaotic edge and range
#: end by :func:`admissible_means` (R(μ) changes only there when σ is small against the range)
EDGE_WINDOW_SIGMAS = 12.0
#: points of the dense window around each edge (spacing 0.2 σ)
EDGE_WINDOW_POINTS = 121
#: points of the uniform grid of means over the whole range
BASE_GRID_POINTS = 2001
#: bisection steps at most per edge (the float resolution ends it earlier)
_MAX_BISECTIONS = 200


def restriction(map_range=None, valid=None) -> tuple[float, float]:
    """The interval [lo, hi] the quadrature restricts the distribution to.

    [max(map start, valid lower), min(map end, valid upper)]: the LLE map's range intersected
    with the parameter's valid range, as in :func:`~gearsweep.analysis.stochastic.
    quadrature_statistics`.

    Parameters
    ----------
    map_range : (start, end) of the LLE map in the parameter's unit, or None (unbounded)
    valid : (lower, upper) valid range of the parameter (an end may be None), or None

    Returns
    -------
    (lo, hi) : floats, possibly infinite; ValueError where the two ranges do not meet
    """
    lower, upper = _sto._valid_bounds(valid)
    m_lo, m_hi = (-np.inf, np.inf) if map_range is None else map(float, map_range)
    lo, hi = max(m_lo, lower), min(m_hi, upper)
    if not lo <= hi:
        raise ValueError(f"the valid range {valid!r} does not meet the map range {map_range!r}")
    return lo, hi


def _as_intervals(intervals) -> np.ndarray:
    """(c, 2) float array of (lo, hi) pairs (c may be 0)."""
    arr = np.asarray(list(intervals), dtype=float).reshape(-1, 2)
    if np.any(arr[:, 1] < arr[:, 0]):
        raise ValueError("every chaotic interval must have lo <= hi")
    return arr


def _r_point(arr: np.ndarray, mean: float, lo: float, hi: float, map_start: float) -> float:
    """R of a point mass at `mean`: 100 if mean lies in a chaotic interval (lo, hi] (or at
    the start of an interval that starts at the map's first point, which the map's
    prediction calls chaotic), else 0; NaN outside the restriction [lo, hi]."""
    if not lo <= mean <= hi:
        return math.nan
    inside = (arr[:, 0] < mean) & (mean <= arr[:, 1])
    inside |= (arr[:, 0] == mean) & (mean == map_start)
    return 100.0 * float(np.any(inside))


def _r(
    arr: np.ndarray,
    kind: str,
    mean: float,
    sigma: float,
    lower: float | None,
    lo: float,
    hi: float,
    map_start: float,
) -> float:
    """R in percent for one mean: see :func:`chaotic_index_at` (intervals as an array)."""
    dist = _sto.Distribution(kind, mean, sigma * sigma, lower)
    if dist._point:
        return _r_point(arr, dist.mean, lo, hi, map_start)
    norm = float(dist.mass_between(lo, hi))
    if not norm > 0.0:
        return math.nan
    chaotic = _sto._chaotic_fraction(arr.tolist(), dist, lo, hi)
    return 100.0 * min(chaotic / norm, 1.0)


def _check_sigma(sigma: float) -> float:
    sigma = float(sigma)
    if not (math.isfinite(sigma) and sigma >= 0.0):
        raise ValueError(f"`sigma` must be finite and >= 0, got {sigma!r}")
    return sigma


def chaotic_index_at(
    intervals,
    kind: str,
    mean: float,
    sigma: float,
    lower: float | None = None,
    valid=None,
    map_range=None,
) -> float:
    """Chaotic index R(μ, σ) in percent: P(B in the union of the chaotic intervals).

    B ~ ``Distribution(kind, mean, sigma**2, lower)``, restricted and renormalised to
    [lo, hi] = :func:`restriction` (map_range, valid), exactly as
    :func:`~gearsweep.analysis.stochastic.quadrature_statistics` computes its R:

        R = 100 · Σ_k P(max(a_k, lo) < B <= min(b_k, hi)) / P(lo < B <= hi),   clipped at 100,

    with the interval masses of :meth:`Distribution.mass_between`. Mass outside the map or
    outside the valid range is thus neither chaotic nor stable: R is conditional on B lying
    where the map (and the model) says something. With neither `map_range` nor `valid`, R is
    the plain probability P(B in the intervals). For σ = 0 (a point mass) R is 100 if the
    mean lies in a half-open interval (a, b] (the map's prediction; an interval starting at
    the map's first point includes it), else 0.

    Parameters
    ----------
    intervals : sequence of (a, b) pairs, ascending and disjoint, in the parameter's unit
        (:func:`~gearsweep.analysis.stochastic.chaotic_intervals` of the LLE map)
    kind : ``"normal"``, ``"truncated_normal"`` or ``"uniform"`` (see ``Distribution``)
    mean : μ, the distribution's mean parameter (of the underlying normal for the truncated
        normal), parameter unit
    sigma : σ >= 0, standard deviation parameter, parameter unit
    lower : the parameter's lower bound (required by ``truncated_normal``, ignored otherwise)
    valid : (lower, upper) valid range of the parameter (an end may be None), or None
    map_range : (start, end) of the LLE map, or None

    Returns
    -------
    float, R in percent in [0, 100]; NaN where [lo, hi] holds no mass (or, for σ = 0, the
    mean lies outside it), as in the quadrature
    """
    arr = _as_intervals(intervals)
    sigma = _check_sigma(sigma)
    lo, hi = restriction(map_range, valid)
    start = -np.inf if map_range is None else float(map_range[0])
    return _r(arr, kind, float(mean), sigma, lower, lo, hi, start)


def _mean_grid(arr: np.ndarray, sigma: float, lo: float, hi: float) -> np.ndarray:
    """Ascending means in [lo, hi]: a uniform grid plus dense windows of ±12 σ around every
    chaotic edge and both ends (where R(μ) varies on the scale σ)."""
    base = np.linspace(lo, hi, BASE_GRID_POINTS)
    window = sigma * np.linspace(-EDGE_WINDOW_SIGMAS, EDGE_WINDOW_SIGMAS, EDGE_WINDOW_POINTS)
    edges = np.concatenate([arr.ravel(), [lo, hi]])
    dense = (edges[:, None] + window[None, :]).ravel()
    grid = np.unique(np.concatenate([base, dense]))
    return grid[(grid >= lo) & (grid <= hi)]


def _bisect_edge(r_of, good: float, bad: float, limit: float, tolerance: float) -> float:
    """Between `good` (R <= limit) and `bad` (R > limit or NaN), the admissible end of the
    crossing, within `tolerance` of it (on the admissible side)."""
    for _ in range(_MAX_BISECTIONS):
        if abs(bad - good) <= tolerance:
            break
        mid = 0.5 * (good + bad)
        if mid in (good, bad):  # float resolution
            break
        if r_of(mid) <= limit:
            good = mid
        else:
            bad = mid
    return good


def _run_maximum(r_of, grid: np.ndarray, r: np.ndarray, i: int, j: int, start, stop) -> float:
    """Largest R over [start, stop]: the grid maximum of the run i..j and the two ends,
    refined by a bounded scalar search between the neighbours of an interior grid maximum."""
    r_start, r_stop = r_of(start), r_of(stop)
    k = i + int(np.argmax(r[i : j + 1]))
    best = max(float(r[k]), r_start, r_stop)
    if i < k < j:
        res = optimize.minimize_scalar(
            lambda x: -r_of(x), bounds=(grid[k - 1], grid[k + 1]), method="bounded"
        )
        if res.success and np.isfinite(res.fun):
            best = max(best, -float(res.fun))
    return best


def admissible_means(
    intervals,
    kind: str,
    sigma: float,
    max_chaotic: float,
    lo: float,
    hi: float,
    lower: float | None = None,
    valid=None,
    tolerance: float = 1e-6,
) -> list[tuple[float, float, float]]:
    """Intervals of the mean μ in [lo, hi] where R(μ, σ) <= `max_chaotic` percent.

    R is :func:`chaotic_index_at` with the distribution restricted to the map range [lo, hi]
    intersected with `valid` (as the quadrature); only means inside that restriction are
    searched. R is evaluated on a grid of means (2001 uniform points plus 121 points over
    ±12 σ around every chaotic edge and both ends, where R varies when σ is small); every
    change of R <= P between neighbours is then bisected down to `tolerance`, and the end
    reported is the admissible side (R there <= P). A window where R exceeds P between two
    grid points and returns is not seen. For σ = 0 the answer is exact: the complement of
    the chaotic intervals (R is 0 or 100).

    Parameters
    ----------
    intervals : (a, b) chaotic intervals, ascending and disjoint (parameter unit)
    kind, lower : the distribution family, as in ``Distribution``
    sigma : σ >= 0, parameter unit
    max_chaotic : P, the largest accepted chaotic index, percent in [0, 100]
    lo, hi : the LLE map's range, lo < hi (parameter unit)
    valid : (lower, upper) valid range of the parameter (an end may be None), or None
    tolerance : > 0, absolute accuracy of the interval ends (parameter unit)

    Returns
    -------
    list of (start, stop, worst_R): ascending, disjoint intervals of μ (parameter unit)
    with worst_R the largest R inside, percent (the grid maximum, refined locally); empty
    when no mean qualifies
    """
    arr = _as_intervals(intervals)
    sigma = _check_sigma(sigma)
    limit = float(max_chaotic)
    if not 0.0 <= limit <= 100.0:
        raise ValueError(f"`max_chaotic` must be a percentage in [0, 100], got {max_chaotic!r}")
    if not tolerance > 0.0:
        raise ValueError(f"`tolerance` must be > 0, got {tolerance!r}")
    if not float(lo) < float(hi):
        raise ValueError(f"`lo`={lo!r} must be below `hi`={hi!r}")
    r_lo, r_hi = restriction((lo, hi), valid)
    if sigma == 0.0:
        return _deterministic_admissible(arr, limit, r_lo, r_hi)

    def r_of(x: float) -> float:
        return _r(arr, kind, float(x), sigma, lower, r_lo, r_hi, float(lo))

    grid = _mean_grid(arr, sigma, r_lo, r_hi)
    r = np.array([r_of(x) for x in grid])
    ok = r <= limit  # NaN: not admissible
    out = []
    padded = np.concatenate([[False], ok, [False]]).astype(np.int8)
    starts = np.flatnonzero(np.diff(padded) == 1)
    stops = np.flatnonzero(np.diff(padded) == -1) - 1
    last = grid.size - 1
    for i, j in zip(starts, stops, strict=True):
        start = grid[i] if i == 0 else _bisect_edge(r_of, grid[i], grid[i - 1], limit, tolerance)
        stop = grid[j] if j == last else _bisect_edge(r_of, grid[j], grid[j + 1], limit, tolerance)
        worst = _run_maximum(r_of, grid, r, i, j, start, stop)
        out.append((float(start), float(stop), float(worst)))
    return out


def _deterministic_admissible(
    arr: np.ndarray, limit: float, lo: float, hi: float
) -> list[tuple[float, float, float]]:
    """σ = 0: [lo, hi] minus the chaotic intervals (R = 0 there), or all of it for P >= 100."""
    inside = arr[(arr[:, 1] > lo) & (arr[:, 0] < hi)]
    if limit >= 100.0:
        return [(lo, hi, 100.0 if inside.size else 0.0)]
    out, cursor = [], lo
    for a, b in inside:
        if a > cursor:
            out.append((float(cursor), float(a), 0.0))
        cursor = max(cursor, float(b))
    if cursor < hi:
        out.append((float(cursor), float(hi), 0.0))
    return out


def nearest_edge_distance(x: float, intervals) -> float:
    """Distance from x to the nearest edge of the chaotic intervals (inf when none).

    Parameters
    ----------
    x : a parameter value
    intervals : (a, b) chaotic intervals

    Returns
    -------
    float >= 0 in the parameter's unit
    """
    arr = _as_intervals(intervals)
    if arr.size == 0:
        return math.inf
    return float(np.min(np.abs(arr.ravel() - float(x))))


#: motion code of rows not computed yet (a partial store), as in :mod:`gearsweep.tables`
PENDING = -1


def _beyond(code: int) -> str:
    """What ends a stable run: the class of the neighbour point."""
    if code == _classify.CHAOTIC:
        return "chaotic"
    if code == _classify.FAILED:
        return "failed"
    return "not computed"


def stable_intervals(values, motion, period) -> list[dict]:
    """Maximal runs of computed, non-chaotic points along a one-parameter sweep line.

    A point is stable when its motion code is neither ``CHAOTIC`` (``classify.is_chaotic``)
    nor ``FAILED``, nor negative (``PENDING``, a row not computed yet). Each end of a run is
    bounded by the critical value beyond it, the midpoint between the run's end point and
    the neighbour point that is chaotic, failed or not computed (the same midpoint rule as
    the LLE map's critical values); a failed or missing neighbour counts like chaos (the
    class there is unknown). The margin of an end is its distance to that critical value;
    at an end of the grid it is inf.

    Parameters
    ----------
    values : (n,) parameter values, any order (sorted here, stable)
    motion : (n,) int motion codes (:mod:`gearsweep.analysis.classify`; -1 = not computed)
    period : (n,) int periods (0 where none)

    Returns
    -------
    list of dicts, ascending in the parameter, with keys
        ``start``, ``stop`` : first and last parameter value of the run
        ``points`` : number of points
        ``motions`` : labels of the motions inside, in order (``classify.motion_label``)
        ``critical_low``, ``critical_high`` : critical values bounding the run (-inf / inf
        at the grid ends)
        ``margin_low``, ``margin_high`` : start - critical_low, critical_high - stop
        (parameter unit; inf at the grid ends)
        ``beyond_low``, ``beyond_high`` : ``"chaotic"``, ``"failed"``, ``"not computed"``
        or ``"grid end"``
    """
    v = np.atleast_1d(np.asarray(values, dtype=float))
    m = np.atleast_1d(np.asarray(motion, dtype=np.int64))
    p = np.atleast_1d(np.asarray(period, dtype=np.int64))
    if v.ndim != 1 or not v.shape == m.shape == p.shape:
        raise ValueError("`values`, `motion`, `period` must be (n,) arrays of one shape")
    order = np.argsort(v, kind="stable")
    v, m, p = v[order], m[order], p[order]
    stable = ~np.asarray(_classify.is_chaotic(m), dtype=bool) & (m != _classify.FAILED) & (m >= 0)
    padded = np.concatenate([[False], stable, [False]]).astype(np.int8)
    starts = np.flatnonzero(np.diff(padded) == 1)
    stops = np.flatnonzero(np.diff(padded) == -1) - 1
    out = []
    for i, j in zip(starts, stops, strict=True):
        labels = [
            _classify.motion_label(run["motion"], run["period"])
            for run in _classify.intervals(v[i : j + 1], m[i : j + 1], p[i : j + 1])
        ]
        if i == 0:
            c_lo, beyond_lo = -math.inf, "grid end"
        else:
            c_lo, beyond_lo = float(0.5 * (v[i - 1] + v[i])), _beyond(int(m[i - 1]))
        if j == v.size - 1:
            c_hi, beyond_hi = math.inf, "grid end"
        else:
            c_hi, beyond_hi = float(0.5 * (v[j] + v[j + 1])), _beyond(int(m[j + 1]))
        out.append(
            {
                "start": float(v[i]),
                "stop": float(v[j]),
                "points": int(j - i + 1),
                "motions": labels,
                "critical_low": c_lo,
                "critical_high": c_hi,
                "margin_low": float(v[i]) - c_lo,
                "margin_high": c_hi - float(v[j]),
                "beyond_low": beyond_lo,
                "beyond_high": beyond_hi,
            }
        )
    return out
