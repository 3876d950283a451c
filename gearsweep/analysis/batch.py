"""Critical variance by the batch criterion: one definition for quadrature and Monte Carlo.

Seed 000 §3.2 asks for the variance σc² at which a batch of gear pairs "turns chaotic". The
``batch_probability`` criterion makes that a probability statement about a production batch
of N pairs, the same for both methods:

    σc²(μ) = the smallest σ² with  P_N(σ) = 1 − (1 − R(μ, σ²))^N  >= c,

R the chaotic fraction (the probability that one pair is chaotic) and c the confidence.
Equivalently R(μ, σ²) >= r* = 1 − (1 − c)^(1/N) (:func:`batch_level`).

* **Quadrature** (:func:`critical_sigma_batch_quadrature`): the root of R(σ) = r* with the
  exact R of the LLE map, and an interval from the map's resolution. Each chaotic edge of
  the map lies somewhere between its last chaotic and first non-chaotic point: R computed
  with the intervals shrunk to the chaotic points (:func:`chaotic_interval_bounds`, inner)
  and grown to the neighbouring points (outer) brackets the true R, and their roots bracket
  σc.
* **Monte Carlo** (:func:`batch_replicates`): K independent batches of N pairs, each a fixed
  set of uniforms u (common random numbers), so that pair i of batch k has the parameter
  b_ki(σ) = F⁻¹(u_ki; μ, σ²) at every σ. Batch k contains a chaotic pair at σ when some
  b_ki(σ) lies in the chaotic set; let S_k be the set of such σ. The estimate of P_N(σ) is
  the share of batches with σ in S_k, and σ̂c(q) = inf{σ : share >= q}. When a batch, once
  chaotic, stays chaotic (S_k = [σ_k, ∞), σ_k its first-chaotic σ), σ̂c(q) is the
  ⌈qK⌉-th smallest σ_k: the c-quantile, the 10–90 % band of the replicates and the
  distribution-free interval of the c-quantile from order statistics
  (:func:`order_statistic_ranks`) are all of this form.

  A batch need *not* stay chaotic: where the first chaos beyond a stable interval is a
  window narrower than the spread of the draws (d3 = 1: windows of 1e-5 at b ≈ 1.7343), the
  largest draw enters it and leaves it again as σ grows. The first-chaotic σ then answers a
  different question, P(some σ' <= σ made the batch chaotic), and lies below σc; S_k keeps
  the batch's chaotic set exact, so that the estimate has the expectation P_N(σ) of the
  quadrature.

This module is pure numpy/scipy. The chaotic set comes in as intervals (from
:func:`gearsweep.analysis.stochastic.chaotic_intervals` of a kernel-computed map); the
caller checks the draws that decide an estimate with the kernel.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy import special, stats

from gearsweep.analysis.stochastic import (
    Distribution,
    LLEMap,
    critical_sigma_quadrature,
)

__all__ = [
    "BAND",
    "BatchEstimate",
    "batch_level",
    "batch_probability",
    "batch_replicates",
    "chaotic_interval_bounds",
    "critical_sigma_batch_quadrature",
    "decisive_draws",
    "order_statistic_ranks",
    "replicate_uniforms",
]

#: levels of the band of the replicates
BAND = (0.1, 0.9)
#: σ scan of the draws' paths for a truncated normal (whose draws do not move linearly in σ)
_SCAN_POINTS = 400
_SCAN_BISECTIONS = 50


def batch_level(confidence: float, batch_size: int) -> float:
    """r* = 1 − (1 − c)^(1/N): the chaotic fraction at which a batch of N pairs contains at
    least one chaotic pair with probability c (computed with log1p/expm1, so that tiny r*
    of large batches keep their digits)."""
    c, n = float(confidence), int(batch_size)
    if not 0.0 < c < 1.0:
        raise ValueError(f"`confidence` must be in (0, 1), got {confidence!r}")
    if n < 1:
        raise ValueError(f"`batch_size` must be >= 1, got {batch_size!r}")
    return -math.expm1(math.log1p(-c) / n)


def batch_probability(r, batch_size: int) -> np.ndarray:
    """P_N = 1 − (1 − R)^N for chaotic fractions R in [0, 1] (array in, array out)."""
    r = np.asarray(r, dtype=float)
    return -np.expm1(int(batch_size) * np.log1p(-np.clip(r, 0.0, 1.0)))


def chaotic_interval_bounds(m: LLEMap) -> tuple[list, list]:
    """(inner, outer) chaotic intervals of a map: each run of chaotic points from its first
    to its last point (inner; a run of one point has none), and from the non-chaotic point
    before it to the one after it (outer; the map's ends where the run touches them). The
    true chaotic set between the map points contains the inner and lies inside the outer
    intervals, as far as the map's points tell (a window between two points of one class is
    not seen: that is the verification draws' job)."""
    v, chaotic = m.values, m.chaotic
    padded = np.concatenate([[False], chaotic, [False]]).astype(np.int8)
    edges = np.diff(padded)
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1) - 1
    inner, outer = [], []
    for i, j in zip(starts, stops, strict=True):
        if j > i:
            inner.append((float(v[i]), float(v[j])))
        outer.append((float(v[max(i - 1, 0)]), float(v[min(j + 1, v.size - 1)])))
    return inner, outer


def critical_sigma_batch_quadrature(
    m: LLEMap,
    intervals: list,
    kind: str,
    mean: float,
    level: float,
    lower: float | None,
    sigma_max: float,
    unknown: list | None = None,
) -> tuple[float, tuple[float, float]]:
    """σc and its map-resolution interval by quadrature: roots of R(σ) = level.

    Parameters
    ----------
    m : the LLE map (its range must hold `mean`)
    intervals : chaotic intervals of `m` (:func:`~gearsweep.analysis.stochastic.chaotic_intervals`)
    kind, lower : distribution family and the parameter's lower bound
    mean : μ, parameter unit
    level : r* of :func:`batch_level`
    sigma_max : largest σ considered
    unknown : parameter intervals inside the valid range that the map does not cover (beyond
        its ends); σc treats them as not chaotic, σ_low as chaotic, so that the interval
        also holds what the map cannot say

    Returns
    -------
    (σc, (σ_low, σ_high)) : σ_low from the outer intervals and the unknown ones (more chaos,
    reached sooner), σ_high from the inner ones; NaN where not reached up to `sigma_max`
    """
    inner, outer = chaotic_interval_bounds(m)
    outer = outer + list(unknown or [])
    out = []
    for ivs in (intervals, outer, inner):
        out.append(
            critical_sigma_quadrature(
                m, kind, mean, level, lower, sigma_max=sigma_max, intervals=ivs
            )
        )
    return out[0], (out[1], out[2])


def order_statistic_ranks(k: int, q: float, confidence: float) -> tuple[int, int]:
    """Ranks (j, l) of the distribution-free interval [X_(j), X_(l)] of the q-quantile of K
    replicates: j the largest rank with P(Bin(K, q) < j) <= α/2 and l the smallest with
    P(Bin(K, q) >= l) <= α/2, α = 1 − confidence, so that the coverage is at least the
    confidence whatever the distribution. j = 0 means no lower end (σ >= 0 only), l = K + 1
    no upper end: K replicates are too few for that side at this confidence.
    """
    k = int(k)
    alpha = 1.0 - float(confidence)
    cdf = stats.binom.cdf(np.arange(-1, k + 1), k, q)  # cdf[r + 1] = P(Bin <= r)
    # P(Bin < j) = P(Bin <= j - 1) = cdf[j]
    j = max((r for r in range(0, k + 1) if cdf[r] <= alpha / 2.0), default=0)
    # P(Bin >= l) = 1 - P(Bin <= l - 1) = 1 - cdf[l]
    l = min((r for r in range(1, k + 1) if 1.0 - cdf[r] <= alpha / 2.0), default=k + 1)
    return j, l


def replicate_uniforms(seed: np.random.SeedSequence, replicates: int, n: int) -> np.ndarray:
    """(K, N) uniforms in (0, 1): batch k from child k of `seed` (independent batches; the
    same numbers whatever the number of workers)."""
    out = np.empty((int(replicates), int(n)))
    for k, child in enumerate(seed.spawn(int(replicates))):
        u = np.random.default_rng(child).random(int(n))
        out[k] = np.where(u > 0.0, u, np.nextafter(0.0, 1.0))  # ppf(0) is -inf
    return out


@dataclass
class BatchEstimate:
    """Monte Carlo σc of one mean (parameter unit; NaN: not reached up to ``sigma_max``).

    ``sigma`` σ̂c(c); ``band`` (σ̂c(0.1), σ̂c(0.9)); ``interval`` the order-statistics
    interval of the c-quantile at the interval confidence (0.0 / NaN for an open end);
    ``sigma_max`` the largest σ considered; ``first_chaotic`` (K,) each batch's first-chaotic
    σ.
    """

    sigma: float
    band: tuple[float, float]
    interval: tuple[float, float]
    sigma_max: float
    first_chaotic: np.ndarray


def _linear_offsets(kind: str, u: np.ndarray) -> np.ndarray | None:
    """z with b = μ + σ z for kinds whose draws move linearly in σ, else None."""
    if kind == "normal":
        return special.ndtri(u)
    if kind == "uniform":
        return math.sqrt(3.0) * (2.0 * u - 1.0)
    return None


def _sigma_max(kind, mean, u, lower, lo, hi, z) -> float:
    """Largest σ at which every draw lies in [max(lo, lower), hi]."""
    floor = lo if lower is None else max(lo, float(lower))
    if z is not None:
        s = np.inf
        if z.max() > 0:
            s = min(s, (hi - mean) / z.max())
        if z.min() < 0:
            s = min(s, (mean - floor) / -z.min())
        return float(s)

    def inside(sigma: float) -> bool:
        b = Distribution(kind, mean, sigma * sigma, lower).ppf(u)
        return bool(b.min() >= floor and b.max() <= hi)

    a, b = 0.0, max(hi - lo, 1e-300)
    while inside(b) and b < 1e6 * (hi - lo):  # the truncated draws stay above `lower`
        a, b = b, 2.0 * b
    for _ in range(_SCAN_BISECTIONS):
        mid = 0.5 * (a + b)
        a, b = (mid, b) if inside(mid) else (a, mid)
    return a


def _chaotic_sets_linear(intervals, mean: float, z: np.ndarray, sigma_max: float) -> list:
    """Per batch (row of z), the σ-intervals [s, t] in (0, sigma_max] where some draw
    μ + σ z_i lies in a chaotic interval, merged and ascending."""
    arr = np.asarray(intervals, dtype=float).reshape(-1, 2)
    above, below = arr[arr[:, 0] >= mean], arr[arr[:, 1] <= mean]
    out = []
    # only draws that reach a chaotic interval by sigma_max matter (a few per batch)
    z_up = (above[:, 0].min() - mean) / sigma_max if above.size else np.inf
    z_down = (below[:, 1].max() - mean) / sigma_max if below.size else -np.inf
    for zk in z:
        pieces = []
        zp, zn = zk[zk >= z_up], zk[zk <= z_down]
        if above.size and zp.size:
            s = (above[:, :1] - mean) / zp[None, :]
            t = (above[:, 1:] - mean) / zp[None, :]
            pieces.append(np.stack([s.ravel(), t.ravel()], axis=1))
        if below.size and zn.size:
            s = (below[:, 1:] - mean) / zn[None, :]
            t = (below[:, :1] - mean) / zn[None, :]
            pieces.append(np.stack([s.ravel(), t.ravel()], axis=1))
        out.append(_merge(np.concatenate(pieces) if pieces else np.empty((0, 2)), sigma_max))
    return out


def _merge(iv: np.ndarray, sigma_max: float) -> np.ndarray:
    """Union of closed intervals, clipped to (0, sigma_max], as an ascending (k, 2) array."""
    iv = iv[(iv[:, 1] > 0.0) & (iv[:, 0] <= sigma_max)]
    if iv.size == 0:
        return np.empty((0, 2))
    iv = iv[np.argsort(iv[:, 0], kind="stable")]
    iv = np.clip(iv, 0.0, sigma_max)
    merged = [list(iv[0])]
    for s, t in iv[1:]:
        if s <= merged[-1][1]:
            merged[-1][1] = max(merged[-1][1], t)
        else:
            merged.append([s, t])
    return np.asarray(merged)


def _chaotic_at(intervals, b: np.ndarray) -> np.ndarray:
    """(…) bool: b lies in one of the half-open chaotic intervals (lo, hi]."""
    arr = np.asarray(intervals, dtype=float).reshape(-1, 2)
    if arr.size == 0:
        return np.zeros(b.shape, bool)
    i = np.searchsorted(arr[:, 0], b, side="left") - 1
    ok = i >= 0
    ic = np.clip(i, 0, None)
    return ok & (b > arr[ic, 0]) & (b <= arr[ic, 1])


def _chaotic_sets_scanned(intervals, kind, mean, u, lower, sigma_max) -> list:
    """As :func:`_chaotic_sets_linear` for a truncated normal, whose lower draws turn back up
    as σ grows: each batch's chaotic flag on a geometric σ scan, every change bisected to
    relative 2^-50. A stretch shorter than one scan step can be missed (documented)."""
    grid = sigma_max * np.geomspace(1e-6, 1.0, _SCAN_POINTS)

    def flags(sigma: float) -> np.ndarray:
        b = Distribution(kind, mean, sigma * sigma, lower).ppf(u)
        return _chaotic_at(intervals, b).any(axis=1)

    f = np.array([flags(float(s)) for s in grid])  # (scan, K)
    out = []
    for k in range(u.shape[0]):
        starts, stops = [], []
        prev_s, prev_f = 0.0, False
        for s, fk in zip(grid, f[:, k], strict=True):
            if fk != prev_f:
                a, b = prev_s, float(s)
                for _ in range(_SCAN_BISECTIONS):
                    mid = 0.5 * (a + b)
                    a, b = (mid, b) if flags(mid)[k] == prev_f else (a, mid)
                (starts if fk else stops).append(b)
            prev_s, prev_f = float(s), fk
        if prev_f:
            stops.append(sigma_max)
        out.append(np.array(list(zip(starts, stops, strict=True))).reshape(-1, 2))
    return out


def _first_reaching(sets: list, threshold: int) -> float:
    """Smallest σ at which at least `threshold` batches are chaotic (NaN: never)."""
    if threshold <= 0:
        return 0.0
    events = [(s, 1) for iv in sets for s in iv[:, 0]] + [(t, -1) for iv in sets for t in iv[:, 1]]
    # closed intervals: at one σ an interval that starts counts before one that ends
    events.sort(key=lambda e: (e[0], -e[1]))
    count = 0
    for x, step in events:
        count += step
        if count >= threshold:
            return float(x)
    return float("nan")


def batch_replicates(
    intervals,
    kind: str,
    mean: float,
    u: np.ndarray,
    lower: float | None,
    map_range: tuple[float, float],
    confidence: float,
    interval_confidence: float,
    sigma_max: float | None = None,
) -> BatchEstimate:
    """Monte Carlo σc of one mean from K batches (see the module docstring).

    Parameters
    ----------
    intervals : the chaotic intervals (lo, hi] of the parameter, ascending
    kind, lower : distribution family and the parameter's lower bound
    mean : μ
    u : (K, N) uniforms of the batches (:func:`replicate_uniforms`)
    map_range : (lo, hi) where the chaotic set is known; σ stops where a draw leaves it (or
        the parameter's valid range)
    confidence : c of the criterion
    interval_confidence : coverage of the order-statistics interval
    sigma_max : largest σ considered; default: while every draw lies inside `map_range` and
        the parameter's valid range. Given, draws beyond the map count as not chaotic, as
        the quadrature's σc counts the mass there

    Returns
    -------
    BatchEstimate; every σ 0.0 when `mean` itself is chaotic
    """
    u = np.atleast_2d(np.asarray(u, dtype=float))
    k = u.shape[0]
    lo, hi = (float(x) for x in map_range)
    if _chaotic_at(intervals, np.array([float(mean)]))[0]:
        return BatchEstimate(0.0, (0.0, 0.0), (0.0, 0.0), 0.0, np.zeros(k))
    z = _linear_offsets(kind, u)
    if sigma_max is None:
        sigma_max = _sigma_max(kind, mean, u, lower, lo, hi, z)
    if not sigma_max > 0.0:
        nan = float("nan")
        return BatchEstimate(nan, (nan, nan), (nan, nan), sigma_max, np.full(k, nan))
    if z is not None:
        sets = _chaotic_sets_linear(intervals, mean, z, sigma_max)
    else:
        sets = _chaotic_sets_scanned(intervals, kind, mean, u, lower, sigma_max)
    first = np.array([iv[0, 0] if iv.size else np.nan for iv in sets])

    def at(q: float) -> float:
        return _first_reaching(sets, math.ceil(q * k - 1e-9))

    j, l = order_statistic_ranks(k, confidence, interval_confidence)
    interval = (_first_reaching(sets, j), _first_reaching(sets, l) if l <= k else float("nan"))
    return BatchEstimate(at(confidence), (at(BAND[0]), at(BAND[1])), interval, sigma_max, first)


def decisive_draws(intervals, kind: str, mean: float, u: np.ndarray, lower, sigma: float):
    """Parameter values of the draws that make batches chaotic at σ: per batch chaotic
    there, its draw in the chaotic set farthest inside it (the one the kernel should
    confirm). (d,) array, d <= K; empty for a NaN or zero σ."""
    if not (np.isfinite(sigma) and sigma > 0.0):
        return np.empty(0)
    b = Distribution(kind, float(mean), float(sigma) ** 2, lower).ppf(np.atleast_2d(u))
    hit = _chaotic_at(intervals, b)
    out = []
    arr = np.asarray(intervals, dtype=float).reshape(-1, 2)
    for bk, hk in zip(b, hit, strict=True):
        if hk.any():
            cand = bk[hk]
            i = np.searchsorted(arr[:, 0], cand, side="left") - 1
            depth = np.minimum(cand - arr[i, 0], arr[i, 1] - cand)
            out.append(cand[np.argmax(depth)])
    return np.asarray(out, dtype=float)
