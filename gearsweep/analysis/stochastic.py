"""Stochastic assembly backlash: chaotic index, LLE statistics and critical variance.

Seed 000 §3 (DESIGN.md, "Stochastic backlash"). The backlash of a batch of gear pairs is a
random variable B (normal in the paper, B ~ N(μ, σ²)); the chaotic index of the batch is

    R(μ, σ²) = P(LLE(B) > 0) = ∫ 1[LLE(b) > 0] p(b; μ, σ²) db      (§3.1, ×100 %)

and the critical variance σc²(μ) is the variance at which R first becomes significantly
greater than zero (§3.2). Two ways to compute them are offered:

* Monte Carlo (the paper's way): draw N values, integrate each, count chaotic ones;
  :func:`monte_carlo_statistics` gives R with its Clopper-Pearson interval, and
  :func:`critical_sigma_common_draws` finds σc with common random numbers.
* Quadrature: LLE(b) of the deterministic system on a grid refined at the boundaries of the
  motion classes (:func:`refine_candidates`, :class:`LLEMap`); R, E[LLE] and STD[LLE] then
  follow for every (μ, σ) without sampling noise (:func:`quadrature_statistics`,
  :func:`critical_sigma_quadrature`).

This module is pure numpy/scipy: it never calls the integrator. LLE values come in as
arrays, or through a callable (``is_chaotic``) that the caller backs with integrations.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import optimize, special, stats

__all__ = [
    "DISTRIBUTION_KINDS",
    "Distribution",
    "LLEMap",
    "chaotic_intervals",
    "clopper_pearson",
    "critical_sigma_common_draws",
    "critical_sigma_quadrature",
    "critical_values",
    "monte_carlo_statistics",
    "quadrature_statistics",
    "refine_candidates",
    "state_key",
]

DISTRIBUTION_KINDS = ("normal", "truncated_normal", "uniform")

_SQRT3 = math.sqrt(3.0)
_INV_SQRT_2PI = 1.0 / math.sqrt(2.0 * math.pi)
# Cells narrower than this many standard deviations are integrated by Gauss-Legendre on the
# density instead of by the closed forms, whose terms cancel to second order in the width.
_NARROW_CELL_Z = 1e-2
_GL_NODES, _GL_WEIGHTS = np.polynomial.legendre.leggauss(4)


def _phi(z: np.ndarray) -> np.ndarray:
    """Standard normal density, 0 at ±inf."""
    return _INV_SQRT_2PI * np.exp(-0.5 * z * z)


def _z_phi(z: np.ndarray) -> np.ndarray:
    """z φ(z), with the limit 0 at ±inf (instead of inf * 0 = NaN)."""
    finite = np.isfinite(z)
    zf = np.where(finite, z, 0.0)
    return np.where(finite, zf * _phi(zf), 0.0)


def _gl_norm_mass(za: np.ndarray, width: np.ndarray) -> np.ndarray:
    """∫_za^(za + width) φ(z) dz by 4-point Gauss-Legendre (for width << 1)."""
    half = 0.5 * width
    z = za[..., None] + half[..., None] * (1.0 + _GL_NODES)
    return (half[..., None] * _GL_WEIGHTS * _phi(z)).sum(axis=-1)


def _norm_mass(za, zb, width=None) -> np.ndarray:
    """P(za < Z <= zb) for Z ~ N(0, 1), accurate in both tails and for narrow intervals.

    In the upper tail the survival function Φ(-z) is used, so that masses like 1e-12 beyond
    7σ keep full relative precision (1 - Φ(z) would lose it). For an interval narrower than
    _NARROW_CELL_Z the difference of nearly equal cdf values is replaced by Gauss-Legendre on
    the density; `width` (zb - za computed without rounding, e.g. (b - a) / σ) then sets
    the length, so that intervals of a few ulps keep their relative precision too.
    """
    za, zb = np.broadcast_arrays(np.asarray(za, dtype=float), np.asarray(zb, dtype=float))
    width = zb - za if width is None else np.broadcast_to(np.asarray(width, dtype=float), za.shape)
    upper = za > 0.0
    out = np.where(
        upper, special.ndtr(-za) - special.ndtr(-zb), special.ndtr(zb) - special.ndtr(za)
    )
    narrow = np.isfinite(za) & np.isfinite(width) & (np.abs(width) < _NARROW_CELL_Z)
    if np.any(narrow):
        out = np.array(out, dtype=float)
        out[narrow] = _gl_norm_mass(za[narrow], width[narrow])
    return out


def _norm_shifted_moments(
    za: np.ndarray, zb: np.ndarray, zc: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """∫_za^zb (z - zc)^k φ(z) dz for k = 0, 1, 2 (closed forms)."""
    m0 = _norm_mass(za, zb)
    d1 = _phi(za) - _phi(zb)  # = ∫ z φ dz; φ(±inf) = exp(-inf) = 0
    i2 = m0 + _z_phi(za) - _z_phi(zb)  # ∫ z² φ dz
    w1 = d1 - zc * m0
    w2 = i2 - 2.0 * zc * d1 + zc * zc * m0
    return m0, w1, w2


def _check_finite(name: str, value: float) -> float:
    value = float(value)
    if not math.isfinite(value):
        raise ValueError(f"`{name}` must be finite, got {value!r}")
    return value


class Distribution:
    """Random parameter B (e.g. the assembly backlash of seed 000 §3) with a mean and variance.

    Parameters
    ----------
    kind : {"normal", "truncated_normal", "uniform"}
        ``"normal"``: B ~ N(mean, variance).
        ``"truncated_normal"``: N(mean, variance) truncated to [lower, inf) and renormalized.
        Here `mean` and `variance` are the parameters of the *underlying* normal, not the
        mean and variance of B (which are larger mean, smaller variance once the truncation
        bites).
        ``"uniform"``: uniform on [mean - sqrt(3 variance), mean + sqrt(3 variance)], so its
        mean is `mean` and its variance is `variance`.
    mean : float
        Mean (of the underlying normal for ``truncated_normal``).
    variance : float
        Variance σ² >= 0. ``variance == 0`` is a point mass at `mean` for every kind: the cdf
        is a step, :meth:`sample` returns `mean`, :meth:`mass_between` is an indicator.
    lower : float, optional
        Lower bound of the parameter (0.0 for a backlash); required by ``truncated_normal``,
        ignored by the other kinds.

    Attributes
    ----------
    sigma : float
        Standard deviation parameter sqrt(variance).
    """

    def __init__(self, kind: str, mean: float, variance: float, lower: float | None = None):
        if kind not in DISTRIBUTION_KINDS:
            raise ValueError(f"`kind` must be one of {DISTRIBUTION_KINDS}, got {kind!r}")
        self.kind = kind
        self.mean = _check_finite("mean", mean)
        self.variance = _check_finite("variance", variance)
        if self.variance < 0.0:
            raise ValueError(f"`variance` must be >= 0, got {self.variance!r}")
        self.sigma = math.sqrt(self.variance)
        self.lower = None if lower is None else _check_finite("lower", lower)
        self._point = self.sigma == 0.0
        if kind == "truncated_normal":
            if self.lower is None:
                raise ValueError("`lower` is required for kind 'truncated_normal'")
            if self._point:
                if self.mean < self.lower:
                    raise ValueError(
                        f"a point mass at `mean`={self.mean!r} lies below `lower`={self.lower!r}"
                    )
            else:
                self._alpha = (self.lower - self.mean) / self.sigma
                # Z = P(X >= lower) of the underlying normal: the renormalization.
                self._z_norm = float(special.ndtr(-self._alpha))
                if self._z_norm < 1e-300:
                    raise ValueError(
                        f"`lower`={self.lower!r} is {self._alpha:.1f} standard deviations above "
                        f"`mean`={self.mean!r}: the truncated normal has no mass left"
                    )
        if kind == "uniform":
            self._half_width = _SQRT3 * self.sigma

    def __repr__(self) -> str:
        extra = "" if self.lower is None else f", lower={self.lower!r}"
        return f"Distribution({self.kind!r}, mean={self.mean!r}, variance={self.variance!r}{extra})"

    # -- sampling -------------------------------------------------------------------------

    def sample(self, rng: np.random.Generator, n: int) -> np.ndarray:
        """Draw `n` values by inverse CDF: ``b = self.ppf(rng.random(n))``.

        Drawing through the quantile function makes the draws, for fixed uniforms u, move
        monotonically with sigma (common random numbers): the same ``rng`` state gives
        comparable batches for every variance. ``u == 0`` (probability 2**-53 per draw, the
        only value of ``rng.random`` where the normal quantile is infinite) is replaced by
        2**-54.

        Returns
        -------
        (n,) float array
        """
        u = rng.random(int(n))
        u = np.where(u == 0.0, 2.0**-54, u)
        return self.ppf(u)

    def ppf(self, u: np.ndarray) -> np.ndarray:
        """Quantile function (inverse CDF).

        Parameters
        ----------
        u : (...) array of probabilities in [0, 1]

        Returns
        -------
        (...) float array, same shape as `u`
        """
        u = np.asarray(u, dtype=float)
        if self._point:
            return np.full(u.shape, self.mean)
        if self.kind == "normal":
            return self.mean + self.sigma * special.ndtri(u)
        if self.kind == "uniform":
            return self.mean + self._half_width * (2.0 * u - 1.0)
        # truncated normal: (Φ(z) - Φ(α)) / Z = u, solved from the side where it is accurate
        alpha = self._alpha
        target = u * self._z_norm
        z_lo = special.ndtri(special.ndtr(alpha) + target)
        z_hi = -special.ndtri((1.0 - u) * self._z_norm)
        use_lo = (u <= 0.5) & (alpha <= 0.0)
        x = np.maximum(self.mean + self.sigma * np.where(use_lo, z_lo, z_hi), self.lower)
        # Close to the bound, Φ(α) + uZ has lost the digits of uZ and mean + σz those of
        # the offset: solve ∫_α^(α+t) φ = uZ for t = (x - lower) / σ by Newton instead.
        near = use_lo & (np.abs(z_lo - alpha) < _NARROW_CELL_Z)
        if np.any(near):
            tgt = np.atleast_1d(target)[np.atleast_1d(near)]
            a = np.full(tgt.shape, alpha)
            t = tgt / _phi(a)
            for _ in range(4):
                t = t - (_gl_norm_mass(a, t) - tgt) / _phi(alpha + t)
            x = np.array(x, dtype=float, ndmin=1)
            x[np.atleast_1d(near)] = self.lower + self.sigma * t
            x = x.reshape(u.shape)
        return x

    def _isf(self, q: float) -> float:
        """Upper quantile x with P(B > x) = q, accurate for tiny q."""
        if self._point:
            return self.mean
        if self.kind == "normal":
            return self.mean - self.sigma * float(special.ndtri(q))
        if self.kind == "uniform":
            return self.mean + self._half_width * (1.0 - 2.0 * q)
        return self.mean - self.sigma * float(special.ndtri(q * self._z_norm))

    # -- probabilities --------------------------------------------------------------------

    def cdf(self, x) -> np.ndarray:
        """P(B <= x).

        Parameters
        ----------
        x : (...) array

        Returns
        -------
        (...) float array
        """
        x = np.asarray(x, dtype=float)
        return self.mass_between(np.full(x.shape, -np.inf), x)

    def sf(self, x) -> np.ndarray:
        """Survival function P(B > x), accurate in the upper tail."""
        x = np.asarray(x, dtype=float)
        return self.mass_between(x, np.full(x.shape, np.inf))

    def mass_between(self, a, b) -> float | np.ndarray:
        """P(a < B <= b), exact through the cdf and survival function (broadcasting).

        Tiny masses keep their relative precision in both tails (e.g. 1.28e-12 beyond 7σ).
        Returns 0 where ``b <= a``.

        Parameters
        ----------
        a, b : (...) arrays (broadcast together); ±inf allowed

        Returns
        -------
        float for scalar inputs, else (...) float array
        """
        a_arr, b_arr = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        scalar = a_arr.ndim == 0
        b_arr = np.maximum(b_arr, a_arr)
        if self._point:
            out = ((a_arr < self.mean) & (self.mean <= b_arr)).astype(float)
        elif self.kind == "normal":
            with np.errstate(invalid="ignore"):  # inf - inf: not narrow
                width = (b_arr - a_arr) / self.sigma
            out = _norm_mass(
                (a_arr - self.mean) / self.sigma, (b_arr - self.mean) / self.sigma, width
            )
        elif self.kind == "uniform":
            lo, hi = self.mean - self._half_width, self.mean + self._half_width
            out = (np.clip(b_arr, lo, hi) - np.clip(a_arr, lo, hi)) / (hi - lo)
        else:
            a_cl, b_cl = np.maximum(a_arr, self.lower), np.maximum(b_arr, self.lower)
            with np.errstate(invalid="ignore"):
                width = (b_cl - a_cl) / self.sigma
            za, zb = (a_cl - self.mean) / self.sigma, (b_cl - self.mean) / self.sigma
            out = _norm_mass(za, zb, width) / self._z_norm
        out = np.clip(out, 0.0, 1.0)
        return float(out) if scalar else out

    def support(self, tail: float = 1e-15) -> tuple[float, float]:
        """Interval (lo, hi) with P(B < lo) <= tail and P(B > hi) <= tail.

        Exact ends for the uniform and for a point mass; for the truncated normal the lower
        end is never below `lower`.
        """
        if not 0.0 < tail < 0.5:
            raise ValueError(f"`tail` must be in (0, 0.5), got {tail!r}")
        if self._point:
            return (self.mean, self.mean)
        if self.kind == "uniform":
            return (self.mean - self._half_width, self.mean + self._half_width)
        return (float(self.ppf(np.asarray(tail))), self._isf(tail))

    def partial_moments(self, a, b) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Partial moments ∫_a^b x^k p(x) dx for k = 0, 1, 2 (closed forms).

        For a point mass, the indicator of ``a < mean <= b`` times 1, mean, mean².

        Parameters
        ----------
        a, b : (...) arrays (broadcast together), a <= b; ±inf allowed

        Returns
        -------
        m0, m1, m2 : (...) float arrays (floats for scalar inputs)
        """
        a_arr, b_arr = np.broadcast_arrays(np.asarray(a, dtype=float), np.asarray(b, dtype=float))
        m0, w1, w2 = self._shifted_moments(a_arr, b_arr, np.zeros(a_arr.shape), closed=True)
        if a_arr.ndim == 0:
            return float(m0), float(w1), float(w2)
        return m0, w1, w2

    def _shifted_moments(
        self, a: np.ndarray, b: np.ndarray, c: np.ndarray, closed: bool = False
    ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """∫_a^b (x - c)^k p(x) dx for k = 0, 1, 2 (arrays of one shape, a <= b).

        With ``closed=False`` cells narrower than _NARROW_CELL_Z standard deviations use a
        4-point Gauss-Legendre rule on the density (exact to relative ~1e-16 there), which
        avoids the second-order cancellation of the closed forms in refined, steep cells.
        """
        b = np.maximum(b, a)
        if self._point:
            ind = ((a < self.mean) & (self.mean <= b)).astype(float)
            d = self.mean - c
            return ind, ind * d, ind * d * d
        if self.kind == "uniform":
            lo, hi = self.mean - self._half_width, self.mean + self._half_width
            width = hi - lo
            ac = np.clip(a, lo, hi) - c
            bc = np.clip(b, lo, hi) - c
            return (bc - ac) / width, (bc**2 - ac**2) / (2 * width), (bc**3 - ac**3) / (3 * width)
        s = self.sigma
        if self.kind == "truncated_normal":
            a = np.maximum(a, self.lower)
            b = np.maximum(b, self.lower)
            norm = self._z_norm
        else:
            norm = 1.0
        za, zb, zc = (a - self.mean) / s, (b - self.mean) / s, (c - self.mean) / s
        m0, w1, w2 = _norm_shifted_moments(za, zb, zc)
        m0, w1, w2 = m0 / norm, s * w1 / norm, s * s * w2 / norm
        if not closed:
            narrow = np.isfinite(za) & np.isfinite(zb) & (zb - za < _NARROW_CELL_Z)
            if np.any(narrow):
                na, nb, nc = a[narrow], b[narrow], c[narrow]
                half = 0.5 * (nb - na)
                x = 0.5 * (na + nb)[:, None] + half[:, None] * _GL_NODES[None, :]
                wq = half[:, None] * _GL_WEIGHTS[None, :] * _phi((x - self.mean) / s) / (s * norm)
                dx = (na - nc)[:, None] + half[:, None] * (1.0 + _GL_NODES)  # no x - c rounding
                m0 = m0.copy()
                w1 = w1.copy()
                w2 = w2.copy()
                m0[narrow] = wq.sum(axis=1)
                w1[narrow] = (wq * dx).sum(axis=1)
                w2[narrow] = (wq * dx * dx).sum(axis=1)
        return m0, w1, w2


# -- Monte Carlo -----------------------------------------------------------------------------


def clopper_pearson(k: int, n: int, confidence: float = 0.95) -> tuple[float, float]:
    """Two-sided exact (Clopper-Pearson) interval of a binomial proportion.

    Parameters
    ----------
    k : number of successes (chaotic samples), 0 <= k <= n
    n : number of trials, n >= 1
    confidence : coverage of the interval, in (0, 1)

    Returns
    -------
    (lo, hi) : fractions in [0, 1]; lo = 0 for k = 0 and hi = 1 for k = n
    """
    k, n = int(k), int(n)
    if n < 1:
        raise ValueError(f"`n` must be >= 1, got {n}")
    if not 0 <= k <= n:
        raise ValueError(f"`k` must be in [0, n={n}], got {k}")
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"`confidence` must be in (0, 1), got {confidence!r}")
    alpha = 1.0 - confidence
    lo = 0.0 if k == 0 else float(stats.beta.ppf(alpha / 2.0, k, n - k + 1))
    hi = 1.0 if k == n else float(stats.beta.ppf(1.0 - alpha / 2.0, k + 1, n - k))
    return lo, hi


def monte_carlo_statistics(
    lle: np.ndarray, threshold: float = 0.0, confidence: float = 0.95
) -> dict:
    """Chaotic index and LLE statistics of one Monte Carlo batch (seed 000 §3.1).

    Parameters
    ----------
    lle : (N,) largest Lyapunov exponents of the sampled gear pairs; NaN marks a failed point,
        which is excluded from every statistic and counted in ``n_failed``
    threshold : a sample is chaotic where ``lle > threshold``
    confidence : coverage of the Clopper-Pearson interval

    Returns
    -------
    dict with keys
        ``chaotic_index`` : R in percent (NaN if no valid sample)
        ``chaotic_index_ci`` : (lo, hi) Clopper-Pearson interval of R, percent
        ``lle_mean``, ``lle_std`` : E[LLE] and STD[LLE] (ddof=1; 0.0 if n == 1)
        ``n_chaotic``, ``n``, ``n_failed`` : counts (n counts valid samples only)
    """
    x = np.asarray(lle, dtype=float).ravel()
    failed = np.isnan(x)
    x = x[~failed]
    n = int(x.size)
    n_chaotic = int(np.count_nonzero(x > threshold))
    if n == 0:
        nan = float("nan")
        return {
            "chaotic_index": nan,
            "chaotic_index_ci": (nan, nan),
            "lle_mean": nan,
            "lle_std": nan,
            "n_chaotic": 0,
            "n": 0,
            "n_failed": int(failed.sum()),
        }
    lo, hi = clopper_pearson(n_chaotic, n, confidence)
    return {
        "chaotic_index": 100.0 * n_chaotic / n,
        "chaotic_index_ci": (100.0 * lo, 100.0 * hi),
        "lle_mean": float(np.mean(x)),
        "lle_std": float(np.std(x, ddof=1)) if n > 1 else 0.0,
        "n_chaotic": n_chaotic,
        "n": n,
        "n_failed": int(failed.sum()),
    }


# -- quadrature on an LLE map ----------------------------------------------------------------


@dataclass
class LLEMap:
    """LLE of the deterministic system on a sorted grid of parameter values (the quadrature's map).

    Attributes
    ----------
    values : (n,) parameter values (e.g. backlash b), strictly ascending
    lle : (n,) largest Lyapunov exponent at each value (NaN for a failed point: it counts as
        not chaotic and makes E[LLE]/STD[LLE] NaN where it carries mass, so drop failed
        points or re-evaluate them before quadrature)
    motion : (n,) int motion codes (gearsweep.analysis.classify)
    period : (n,) int periods (0 where none)
    """

    values: np.ndarray
    lle: np.ndarray
    motion: np.ndarray
    period: np.ndarray

    def __post_init__(self) -> None:
        self.values = np.atleast_1d(np.asarray(self.values, dtype=float))
        self.lle = np.atleast_1d(np.asarray(self.lle, dtype=float))
        self.motion = np.atleast_1d(np.asarray(self.motion, dtype=np.int64))
        self.period = np.atleast_1d(np.asarray(self.period, dtype=np.int64))
        n = self.values.shape
        for name in ("lle", "motion", "period"):
            if getattr(self, name).shape != n or len(n) != 1:
                raise ValueError(
                    f"`{name}` must have the shape of `values` {n}, got {getattr(self, name).shape}"
                )
        if n[0] == 0:
            raise ValueError("an LLEMap needs at least one point")
        if not np.all(np.isfinite(self.values)):
            raise ValueError("`values` must be finite")
        if np.any(np.diff(self.values) <= 0.0):
            raise ValueError("`values` must be strictly ascending (use LLEMap.from_points)")

    @classmethod
    def from_points(cls, values, lle, motion, period) -> LLEMap:
        """Map from points in any order (sorted; of duplicate values the first is kept)."""
        values = np.atleast_1d(np.asarray(values, dtype=float))
        _, idx = np.unique(values, return_index=True)
        pick = lambda arr: np.atleast_1d(np.asarray(arr))[idx]  # noqa: E731
        return cls(values[idx], pick(lle), pick(motion), pick(period))

    def merged(self, values, lle, motion, period) -> LLEMap:
        """New map with points added, kept sorted; a value already in the map keeps its old point.

        Parameters
        ----------
        values, lle, motion, period : (k,) arrays (or scalars) of the new points

        Returns
        -------
        LLEMap with n + k' points (k' new distinct values)
        """
        cat = lambda old, new: np.concatenate([old, np.atleast_1d(np.asarray(new))])  # noqa: E731
        return LLEMap.from_points(
            cat(self.values, np.asarray(values, dtype=float)),
            cat(self.lle, np.asarray(lle, dtype=float)),
            cat(self.motion, np.asarray(motion, dtype=np.int64)),
            cat(self.period, np.asarray(period, dtype=np.int64)),
        )


def state_key(lle, motion, period, threshold) -> tuple:
    """Class of one map point used for boundaries: ``(lle > threshold, motion, period)``."""
    return (bool(lle > threshold), int(motion), int(period))


def _state_changes(m: LLEMap, threshold: float) -> np.ndarray:
    """(n-1,) bool: state_key of points i and i+1 differ."""
    chaotic = m.lle > threshold
    return (
        (chaotic[1:] != chaotic[:-1])
        | (m.motion[1:] != m.motion[:-1])
        | (m.period[1:] != m.period[:-1])
    )


def refine_candidates(m: LLEMap, threshold: float, tolerance: float) -> np.ndarray:
    """Next parameter values to evaluate to locate the class boundaries of a map.

    The midpoints of adjacent map points whose :func:`state_key` differs and whose spacing is
    larger than `tolerance`. Evaluate them, :meth:`LLEMap.merged` the results and call again
    until the result is empty: that is bisection of every boundary down to `tolerance`.

    Returns
    -------
    (k,) float array, ascending (empty when every boundary is resolved)
    """
    if not tolerance > 0.0:
        raise ValueError(f"`tolerance` must be > 0, got {tolerance!r}")
    v = m.values
    sel = _state_changes(m, threshold) & (np.diff(v) > tolerance)
    mid = 0.5 * (v[:-1][sel] + v[1:][sel])
    # spacing at the float resolution: the midpoint may equal an end; nothing left to split
    keep = (mid > v[:-1][sel]) & (mid < v[1:][sel])
    return mid[keep]


def critical_values(m: LLEMap, threshold: float) -> np.ndarray:
    """Boundaries of the motion classes (the paper's critical backlash values, §2).

    The midpoint of every adjacent pair of map points with different :func:`state_key`;
    after refinement these pairs are at most the refinement tolerance apart.

    Returns
    -------
    (c,) float array, ascending
    """
    v = m.values
    sel = _state_changes(m, threshold)
    return 0.5 * (v[:-1][sel] + v[1:][sel])


def chaotic_intervals(m: LLEMap, threshold: float) -> list[tuple[float, float]]:
    """Maximal intervals of the parameter where LLE > threshold, from the map.

    Each edge lies at the midpoint between the last chaotic and the first non-chaotic map
    point; an edge at an end of the map stays at the map's end value (chaos beyond the map is
    not known, so the distribution's mass there is reported as uncovered, not as chaotic).

    Returns
    -------
    list of (lo, hi), ascending and disjoint
    """
    v = m.values
    chaotic = m.lle > threshold
    if not np.any(chaotic):
        return []
    padded = np.concatenate([[False], chaotic, [False]]).astype(np.int8)
    edges = np.diff(padded)
    starts = np.flatnonzero(edges == 1)  # first chaotic index of each run
    stops = np.flatnonzero(edges == -1) - 1  # last chaotic index of each run
    n = v.size
    out = []
    for i, j in zip(starts, stops, strict=True):
        lo = v[0] if i == 0 else 0.5 * (v[i - 1] + v[i])
        hi = v[-1] if j == n - 1 else 0.5 * (v[j] + v[j + 1])
        out.append((float(lo), float(hi)))
    return out


def _chaotic_fraction(intervals: list[tuple[float, float]], dist: Distribution) -> float:
    if not intervals:
        return 0.0
    arr = np.asarray(intervals, dtype=float)
    return float(np.sum(dist.mass_between(arr[:, 0], arr[:, 1])))


def _uncovered_mass(dist: Distribution, lo: float, hi: float) -> float:
    """P(B < lo) + P(B > hi)."""
    if dist._point:
        return float(dist.mean < lo or dist.mean > hi)
    return float(dist.mass_between(-np.inf, lo) + dist.mass_between(hi, np.inf))


def quadrature_statistics(m: LLEMap, dist: Distribution, threshold: float = 0.0) -> dict:
    """Chaotic index and LLE statistics of a batch by quadrature over an LLE map (§3.1).

    R = P(B in a chaotic interval) from :func:`chaotic_intervals` and exact interval masses.
    E[LLE] and STD[LLE] integrate LLE(b) taken piecewise linear between map points (constant
    beyond the map's ends) exactly against the density, cell by cell (closed-form partial
    moments; Gauss-Legendre for cells narrower than 1e-2 σ, where the closed forms cancel).
    The variance is computed about the mean (two passes), so a small STD is not lost in
    E[LLE²] - E[LLE]².

    Parameters
    ----------
    m : the LLE map
    dist : distribution of the parameter
    threshold : a point is chaotic where ``lle > threshold``

    Returns
    -------
    dict with keys
        ``chaotic_index`` : R in percent
        ``lle_mean``, ``lle_std`` : E[LLE], STD[LLE]
        ``uncovered_mass`` : P(B outside [values[0], values[-1]]); the caller checks it is
        negligible (there, chaos is not counted and LLE is extended as a constant)
    """
    v, y = m.values, m.lle
    r = _chaotic_fraction(chaotic_intervals(m, threshold), dist)
    uncovered = _uncovered_mass(dist, v[0], v[-1])

    # Masses and shifted moments of every cell, and of the two constant tails.
    a, b = v[:-1], v[1:]
    m0, w1, w2 = dist._shifted_moments(a, b, a)
    p_left = float(dist.mass_between(-np.inf, v[0]))
    p_right = float(dist.mass_between(v[-1], np.inf))
    slope = np.diff(y) / np.diff(v) if v.size > 1 else np.zeros(0)
    ya = y[:-1]

    def integral(shift: float) -> tuple[float, float]:
        """(∫ (f - shift) p, ∫ (f - shift)² p) with f the interpolated LLE."""
        c = ya - shift
        first = np.sum(c * m0 + slope * w1)
        second = np.sum(c * c * m0 + 2.0 * c * slope * w1 + slope * slope * w2)
        tl, tr = y[0] - shift, y[-1] - shift
        first += tl * p_left + tr * p_right
        second += tl * tl * p_left + tr * tr * p_right
        return float(first), float(second)

    mean1, _ = integral(0.0)
    # Second pass about the mean: the residual first moment corrects rounding of the mean.
    resid, var = integral(mean1)
    mean = mean1 + resid
    var = max(var - resid * resid, 0.0)
    return {
        "chaotic_index": 100.0 * r,
        "lle_mean": mean,
        "lle_std": math.sqrt(var),
        "uncovered_mass": uncovered,
    }


def _default_sigma_max(m: LLEMap, kind: str, mean: float, lower: float | None) -> float:
    """Largest sigma whose 1e-15 support still lies inside the map range."""
    lo, hi = float(m.values[0]), float(m.values[-1])
    if kind in ("normal", "uniform"):
        k = -float(special.ndtri(1e-15)) if kind == "normal" else _SQRT3
        return min(mean - lo, hi - mean) / k

    def margin(sigma: float) -> float:
        s_lo, s_hi = Distribution(kind, mean, sigma * sigma, lower).support(1e-15)
        return min(s_lo - lo, hi - s_hi)

    # margin decreases from min(mean - lo, hi - mean) at sigma = 0; first sign change, brentq
    scale = max(hi - lo, abs(mean), 1e-300)
    grid = scale * np.geomspace(1e-12, 1e3, 301)
    prev = 0.0
    for s in grid:
        if margin(s) < 0.0:
            if prev == 0.0:
                return 0.0
            return float(optimize.brentq(margin, prev, s, xtol=1e-15 * s, rtol=1e-13))
        prev = s
    return float(grid[-1])


def critical_sigma_quadrature(
    m: LLEMap,
    kind: str,
    mean: float,
    threshold: float,
    r_tolerance: float = 1e-6,
    lower: float | None = None,
    sigma_max: float | None = None,
) -> float:
    """Critical standard deviation σc(μ) by quadrature: smallest σ with R(μ, σ²) > r_tolerance.

    Seed 000 §3.2 with "R significantly above 0" read as R (a fraction) above `r_tolerance`.
    R(σ) = Σ P(B in chaotic interval) from :func:`chaotic_intervals`. R(σ) need not be
    monotone (the mass on a narrow, distant interval rises and falls again), so σ is scanned
    on a geometric grid from 1e-10 σ_max to σ_max for the first sign change of
    R - r_tolerance, which :func:`scipy.optimize.brentq` then resolves to relative 1e-12.

    Parameters
    ----------
    m : the LLE map; `mean` must lie inside its range
    kind, lower : distribution family, as in :class:`Distribution`
    mean : mean parameter μ
    threshold : a map point is chaotic where ``lle > threshold``
    r_tolerance : level of R (fraction, not percent) that counts as "above 0"
    sigma_max : largest σ considered; default the largest σ whose 1e-15 support still lies
        inside the map range, so that uncovered mass cannot fake (or hide) the answer

    Returns
    -------
    σc : float; 0.0 if `mean` itself is chaotic (R(0) = 1); NaN if R stays <= r_tolerance for
    every σ <= sigma_max (not reached) or the map has no chaotic point
    """
    mean = _check_finite("mean", mean)
    v0, vn = float(m.values[0]), float(m.values[-1])
    if not v0 <= mean <= vn:
        raise ValueError(f"`mean`={mean!r} lies outside the map range [{v0!r}, {vn!r}]")
    if not 0.0 < r_tolerance < 1.0:
        raise ValueError(f"`r_tolerance` must be in (0, 1), got {r_tolerance!r}")
    intervals = chaotic_intervals(m, threshold)
    if not intervals:
        return float("nan")
    if any(lo <= mean <= hi for lo, hi in intervals):
        return 0.0
    if sigma_max is None:
        sigma_max = _default_sigma_max(m, kind, mean, lower)
    sigma_max = float(sigma_max)
    if not sigma_max > 0.0:
        return float("nan")

    def excess(sigma: float) -> float:
        dist = Distribution(kind, mean, sigma * sigma, lower)
        return _chaotic_fraction(intervals, dist) - r_tolerance

    grid = sigma_max * np.geomspace(1e-10, 1.0, 600)
    prev = 0.0  # R(0) = 0 since mean is not chaotic
    for s in grid:
        if excess(float(s)) > 0.0:
            return float(optimize.brentq(excess, prev, float(s), xtol=1e-15 * s, rtol=1e-12))
        prev = float(s)
    return float("nan")


def critical_sigma_common_draws(
    is_chaotic: Callable[[np.ndarray], np.ndarray],
    u: np.ndarray,
    kind: str,
    mean: float,
    sigma_max: float,
    lower: float | None = None,
    xtol: float = 1e-9,
) -> float:
    """Critical standard deviation σc(μ) by Monte Carlo with common random numbers.

    The batch is fixed by its uniforms u: b_i(σ) = Distribution(kind, mean, σ², lower).ppf(u_i).
    The criterion is the paper's "R significantly above 0" as the Clopper-Pearson lower bound
    of R being positive, i.e. at least one chaotic draw. σc is found by bisection on σ in
    (0, sigma_max], calling ``is_chaotic`` once per step with the two extreme draws only
    (smallest and largest u), about log2(sigma_max / xtol) calls in all.

    Assumptions (documented, not checked):

    * the draws move monotonically away from `mean` as σ grows. True for ``normal`` and
      ``uniform``; for ``truncated_normal`` only while the truncation is negligible (σ well
      below mean - lower), since the lower draws are held above `lower` and turn back up;
    * the non-chaotic set around `mean` is an interval [l, r], and the chaotic set just
      beyond each end is wider than the bisection steps, so that "an extreme draw is chaotic"
      is monotone in σ. Then the first draw to become chaotic is an extreme one, at the σ
      where it leaves [l, r].

    Parameters
    ----------
    is_chaotic : callable taking a (k,) array of parameter values (k = 1 for the check at
        `mean`, else k = 2) and returning a (k,) bool array (LLE > threshold)
    u : (N,) uniforms in (0, 1) of the batch
    kind, mean, lower : distribution, as in :class:`Distribution`
    sigma_max : largest σ considered
    xtol : absolute tolerance on σ

    Returns
    -------
    σc : float, within xtol / 2 of the transition; 0.0 if `mean` itself is chaotic; NaN if
    neither extreme draw is chaotic at sigma_max (not reached)
    """
    u = np.asarray(u, dtype=float).ravel()
    if u.size == 0:
        raise ValueError("`u` must hold at least one uniform")
    if not np.all((u > 0.0) & (u < 1.0)):
        raise ValueError("`u` must lie in the open interval (0, 1)")
    if not sigma_max > 0.0:
        raise ValueError(f"`sigma_max` must be > 0, got {sigma_max!r}")
    if not xtol > 0.0:
        raise ValueError(f"`xtol` must be > 0, got {xtol!r}")
    u_ext = np.array([u.min(), u.max()])

    def any_chaotic(values: np.ndarray) -> bool:
        return bool(np.any(np.asarray(is_chaotic(values), dtype=bool)))

    def extremes(sigma: float) -> np.ndarray:
        return Distribution(kind, mean, sigma * sigma, lower).ppf(u_ext)

    if any_chaotic(np.array([float(mean)])):
        return 0.0
    if not any_chaotic(extremes(float(sigma_max))):
        return float("nan")
    lo, hi = 0.0, float(sigma_max)
    while hi - lo > xtol:
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:  # float resolution reached
            break
        if any_chaotic(extremes(mid)):
            hi = mid
        else:
            lo = mid
    return 0.5 * (lo + hi)
