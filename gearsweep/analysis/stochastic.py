"""Stochastic assembly backlash: chaotic index, LLE statistics and critical variance.

Seed 000 §3 (docs/store.md, "The stochastic group"). The backlash of a batch of gear pairs is a
random variable B (normal in the paper, B ~ N(μ, σ²)); the chaotic index of the batch is

    R(μ, σ²) = P(B chaotic) = ∫ 1[b chaotic] p(b; μ, σ²) db      (§3.1, ×100 %)

and the critical variance σc²(μ) is the variance at which R first becomes significantly
greater than zero (§3.2). A point is chaotic iff its motion code is ``CHAOTIC``
(:func:`gearsweep.analysis.classify.is_chaotic`), the one definition shared with the
classification and the figures. Three ways to compute the statistics are offered:

* Monte Carlo (the paper's way): draw N values, integrate each, count chaotic ones;
  :func:`monte_carlo_statistics` gives R with its Clopper-Pearson interval and intervals for
  E[LLE] and STD[LLE]; :func:`critical_sigma_common_draws` finds σc with common random numbers.
* Quadrature: LLE(b) of the deterministic system on a grid refined at the boundaries of the
  motion classes (:func:`refine_candidates`, :class:`LLEMap`); R, E[LLE] and STD[LLE] then
  follow for every (μ, σ) without sampling noise (:func:`quadrature_statistics`,
  :func:`critical_sigma_quadrature`).
* Verification of the quadrature with the map as a control variate: a window of other motion
  narrower than a grid cell is invisible to the map. Stratified draws from a
  :class:`VerificationProposal` (the mixture of the batch distributions of one mean), compared
  point by point with :meth:`LLEMap.predict` (:func:`disagreements`), give unbiased corrected
  statistics with intervals (:func:`control_variate_statistics`) and the points to add to
  the map.

This module is pure numpy/scipy: it never calls the integrator. LLE values come in as
arrays, or through a callable (``is_chaotic``) that the caller backs with integrations.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
from scipy import optimize, special, stats

from gearsweep.analysis import classify as _classify

__all__ = [
    "DISTRIBUTION_KINDS",
    "Distribution",
    "FocusedProposal",
    "LLEMap",
    "MapPrediction",
    "VerificationProposal",
    "chaotic_flag_candidates",
    "chaotic_intervals",
    "clopper_pearson",
    "control_variate_statistics",
    "critical_sigma_common_draws",
    "critical_sigma_quadrature",
    "critical_values",
    "disagreements",
    "monte_carlo_statistics",
    "quadrature_statistics",
    "refine_candidates",
    "state_key",
    "suspect_intervals",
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

    def _uniform_bounds(self) -> tuple[float, float]:
        """Ends (mean - sqrt(3) σ, mean + sqrt(3) σ) of the uniform's support."""
        return (self.mean - self._half_width, self.mean + self._half_width)

    def pdf(self, x) -> np.ndarray:
        """Probability density p(x) of B, in 1 / (unit of B), for x a (...) array (same shape
        out); 0 outside the support (below `lower` for the truncated normal, outside the closed
        interval of :meth:`support` for the uniform). ValueError for a point mass
        (``variance == 0``), which has no density."""
        if self._point:
            raise ValueError(f"{self!r} is a point mass: it has no density")
        x = np.asarray(x, dtype=float)
        if self.kind == "uniform":
            lo, hi = self._uniform_bounds()
            return np.where((x >= lo) & (x <= hi), 1.0 / (hi - lo), 0.0)
        dens = _phi((x - self.mean) / self.sigma) / self.sigma
        if self.kind == "truncated_normal":
            dens = np.where(x >= self.lower, dens / self._z_norm, 0.0)
        return dens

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
            lo, hi = self._uniform_bounds()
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
            return self._uniform_bounds()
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
            lo, hi = self._uniform_bounds()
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


def _normal_quantile(confidence: float) -> float:
    """Two-sided normal quantile z with P(|Z| <= z) = confidence."""
    if not 0.0 < confidence < 1.0:
        raise ValueError(f"`confidence` must be in (0, 1), got {confidence!r}")
    return float(special.ndtri(0.5 * (1.0 + confidence)))


def _standard_error(t: np.ndarray) -> float:
    """iid standard error of the mean of the (k,) sample t (NaN for k < 2)."""
    return float(np.std(t, ddof=1)) / math.sqrt(t.size) if t.size > 1 else math.nan


def _interval(centre: float, half: float, lo: float = -np.inf, hi: float = np.inf):
    """(centre - half, centre + half) clipped to [lo, hi], as plain floats."""
    return (float(np.clip(centre - half, lo, hi)), float(np.clip(centre + half, lo, hi)))


def _mean_interval(x: np.ndarray, confidence: float) -> tuple[float, float]:
    """Student-t interval of the mean of the (n,) sample x; NaN for n < 2."""
    n = x.size
    if n < 2:
        return (math.nan, math.nan)
    t = float(stats.t.ppf(0.5 * (1.0 + confidence), n - 1))
    return _interval(float(np.mean(x)), t * _standard_error(x))


def _std_interval(x: np.ndarray, confidence: float) -> tuple[float, float]:
    """Bonett (2006) interval of the standard deviation of the (n,) sample x.

    ``exp(ln(c s²) ± z se)`` with ``c = n / (n - z)``, ``se = c sqrt((κ - (n - 3) / n) / (n - 1))``
    and the kurtosis ``κ = n Σ (x - m)⁴ / (Σ (x - x̄)²)²`` about the trimmed mean m (trim
    1 / (2 sqrt(n - 4))). (0, 0) for a constant sample; NaN for n < 5 or n <= z.
    """
    n = x.size
    z = _normal_quantile(confidence)
    if n < 5 or n <= z:
        return (math.nan, math.nan)
    if np.all(x == x[0]):
        return (0.0, 0.0)
    dev2 = float(np.sum((x - np.mean(x)) ** 2))
    m = float(stats.trim_mean(x, 1.0 / (2.0 * math.sqrt(n - 4))))
    kurt = n * float(np.sum((x - m) ** 4)) / (dev2 * dev2)
    c = n / (n - z)
    se = c * math.sqrt(max(kurt - (n - 3) / n, 0.0) / (n - 1))
    var = c * dev2 / (n - 1)
    return (math.sqrt(var * math.exp(-z * se)), math.sqrt(var * math.exp(z * se)))


def monte_carlo_statistics(
    lle: np.ndarray, chaotic: np.ndarray, valid: np.ndarray | None = None, confidence: float = 0.95
) -> dict:
    """Chaotic index and LLE statistics of one Monte Carlo batch (seed 000 §3.1).

    Parameters
    ----------
    lle : (N,) largest Lyapunov exponents of the sampled gear pairs, per unit of the model's
        time; NaN marks a failed point, which is excluded like ``valid == False``
    chaotic : (N,) bool, the draw is chaotic (``classify.is_chaotic`` of its motion code)
    valid : (N,) bool, optional; False for failed draws and for draws outside the
        parameter's range. Excluded draws enter no statistic and are counted in ``n_failed``.
        Default: every draw with a finite ``lle``.
    confidence : coverage of every interval, in (0, 1)

    Returns
    -------
    dict with keys
        ``chaotic_index`` : R in percent (NaN if no valid draw)
        ``chaotic_index_ci`` : (lo, hi) Clopper-Pearson interval of R, percent
        ``lle_mean``, ``lle_std`` : E[LLE] and STD[LLE] (ddof=1; 0.0 if n == 1)
        ``lle_mean_ci`` : (lo, hi) Student-t interval of E[LLE] (NaN for n < 2)
        ``lle_std_ci`` : (lo, hi) interval of STD[LLE] (NaN for n < 5), see Notes
        ``n_chaotic``, ``n``, ``n_valid``, ``n_failed`` : counts (``n == n_valid``)

    Notes
    -----
    The STD interval is Bonett's (Comput. Stat. Data Anal. 50, 2006, 775-782): the asymptotic
    variance of ln s² with the sample kurtosis (so it needs no normality), a trimmed-mean
    kurtosis estimate and a small-sample factor. An LLE sample is typically skewed or
    bimodal (a few draws in a window of other motion), where the normal-theory χ² interval
    is far too narrow (61 % coverage at nominal 99 % on the two-point sample below). Checked
    at N = 300 over 500 seeds, Bonett's 99 % intervals covered 98.8 % (two-point
    sample 95 % / 5 %), 98.6 % (normal) and 97.6 % (exponential); the linear asymptotic
    interval with the fourth moment (94.2 % exponential) and the percentile bootstrap
    (95.0 % exponential) fell short, and the bootstrap costs thousands of resamples per cell.
    """
    x = np.asarray(lle, dtype=float).ravel()
    flags = np.asarray(chaotic, dtype=bool).ravel()
    keep = np.ones(x.shape, bool) if valid is None else np.asarray(valid, dtype=bool).ravel()
    if flags.shape != x.shape or keep.shape != x.shape:
        raise ValueError(
            f"`chaotic` {flags.shape} and `valid` {keep.shape} must have the shape of `lle` "
            f"{x.shape}"
        )
    keep = keep & ~np.isnan(x)
    n_failed = int(x.size - np.count_nonzero(keep))
    x, flags = x[keep], flags[keep]
    n = int(x.size)
    n_chaotic = int(np.count_nonzero(flags))
    counts = {"n_chaotic": n_chaotic, "n": n, "n_valid": n, "n_failed": n_failed}
    if n == 0:
        nan, nan2 = math.nan, (math.nan, math.nan)
        return {
            "chaotic_index": nan,
            "chaotic_index_ci": nan2,
            "lle_mean": nan,
            "lle_mean_ci": nan2,
            "lle_std": nan,
            "lle_std_ci": nan2,
        } | counts
    lo, hi = clopper_pearson(n_chaotic, n, confidence)
    return {
        "chaotic_index": 100.0 * n_chaotic / n,
        "chaotic_index_ci": (100.0 * lo, 100.0 * hi),
        "lle_mean": float(np.mean(x)),
        "lle_mean_ci": _mean_interval(x, confidence),
        "lle_std": float(np.std(x, ddof=1)) if n > 1 else 0.0,
        "lle_std_ci": _std_interval(x, confidence),
    } | counts


# -- quadrature on an LLE map ----------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class MapPrediction:
    """What an :class:`LLEMap` predicts at k parameter values (:meth:`LLEMap.predict`).

    Attributes
    ----------
    lle : (k,) float, LLE interpolated linearly between map points, constant beyond the ends
    motion : (k,) int, motion code of the nearest map point (ties to the lower one)
    period : (k,) int, period of that point
    chaotic : (k,) bool, ``classify.is_chaotic(motion)``
    """

    lle: np.ndarray
    motion: np.ndarray
    period: np.ndarray
    chaotic: np.ndarray


@dataclass
class LLEMap:
    """LLE of the deterministic system on a sorted grid of parameter values (the quadrature's map).

    Attributes
    ----------
    values : (n,) parameter values (e.g. backlash b), strictly ascending
    lle : (n,) largest Lyapunov exponent at each value (NaN for a failed point: it makes
        E[LLE]/STD[LLE] NaN where it carries mass, so drop failed points or re-evaluate them
        before quadrature)
    motion : (n,) int motion codes (gearsweep.analysis.classify); a point is chaotic iff its
        code is ``CHAOTIC`` (:attr:`chaotic`)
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

    @property
    def chaotic(self) -> np.ndarray:
        """(n,) bool: the map point is chaotic (``classify.is_chaotic`` of its motion code)."""
        return np.asarray(_classify.is_chaotic(self.motion), dtype=bool)

    def predict(self, x) -> MapPrediction:
        """The map's prediction at parameter values x (seed 000 §3.1, the quadrature's model).

        LLE: linear interpolation between map points, constant beyond the ends, i.e. exactly
        the function :func:`quadrature_statistics` integrates. Motion, period and chaotic flag:
        those of the nearest map point, a tie (x at a midpoint) going to the lower point, so
        that x is chaotic iff it lies in one of the half-open intervals (lo, hi] of
        :func:`chaotic_intervals`, whose edges are those midpoints.

        Parameters
        ----------
        x : float or (k,) array of finite parameter values

        Returns
        -------
        MapPrediction of (k,) arrays
        """
        x = np.atleast_1d(np.asarray(x, dtype=float))
        if x.ndim != 1 or not np.all(np.isfinite(x)):
            raise ValueError("`x` must be a finite scalar or (k,) array")
        v = self.values
        if v.size == 1:
            idx = np.zeros(x.shape, dtype=np.intp)
        else:
            i = np.clip(np.searchsorted(v, x, side="left"), 1, v.size - 1)
            idx = np.where(x <= 0.5 * (v[i - 1] + v[i]), i - 1, i)
        return MapPrediction(
            lle=np.interp(x, v, self.lle),
            motion=self.motion[idx],
            period=self.period[idx],
            chaotic=self.chaotic[idx],
        )


def state_key(chaotic, motion, period) -> tuple:
    """Class of one map point used for boundaries: ``(chaotic, motion, period)``."""
    return (bool(chaotic), int(motion), int(period))


def _state_changes(m: LLEMap) -> np.ndarray:
    """(n-1,) bool: state_key of points i and i+1 differ."""
    chaotic = m.chaotic
    return (
        (chaotic[1:] != chaotic[:-1])
        | (m.motion[1:] != m.motion[:-1])
        | (m.period[1:] != m.period[:-1])
    )


def refine_candidates(m: LLEMap, tolerance: float) -> np.ndarray:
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
    return _midpoints(v, _state_changes(m) & (np.diff(v) > tolerance))


def chaotic_flag_candidates(m: LLEMap, tolerance: float, lo: float, hi: float) -> np.ndarray:
    """Like :func:`refine_candidates` for the changes of the chaotic flag only (what R needs),
    restricted to the intervals that reach into [lo, hi] (where the densities have mass)."""
    v, chaotic = m.values, m.chaotic
    sel = (chaotic[1:] != chaotic[:-1]) & (np.diff(v) > tolerance)
    sel &= (v[1:] >= lo) & (v[:-1] <= hi)
    return _midpoints(v, sel)


def _midpoints(v: np.ndarray, sel: np.ndarray) -> np.ndarray:
    """Midpoints of the selected intervals (v[i], v[i+1]), ascending."""
    mid = 0.5 * (v[:-1][sel] + v[1:][sel])
    # spacing at the float resolution: the midpoint may equal an end; nothing left to split
    keep = (mid > v[:-1][sel]) & (mid < v[1:][sel])
    return mid[keep]


def critical_values(m: LLEMap) -> np.ndarray:
    """Boundaries of the motion classes (the paper's critical backlash values, §2).

    The midpoint of every adjacent pair of map points with different :func:`state_key`;
    after refinement these pairs are at most the refinement tolerance apart.

    Returns
    -------
    (c,) float array, ascending
    """
    v = m.values
    sel = _state_changes(m)
    return 0.5 * (v[:-1][sel] + v[1:][sel])


def chaotic_intervals(m: LLEMap) -> list[tuple[float, float]]:
    """Maximal intervals of the parameter where the map's motion is chaotic.

    Each edge lies at the midpoint between the last chaotic and the first non-chaotic map
    point; an edge at an end of the map stays at the map's end value (chaos beyond the map is
    not known, so the distribution's mass there is reported as uncovered, not as chaotic).
    Points of an interval are those of (lo, hi], as in :meth:`LLEMap.predict`.

    Returns
    -------
    list of (lo, hi), ascending and disjoint
    """
    v = m.values
    chaotic = m.chaotic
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


def _chaotic_fraction(
    intervals: list[tuple[float, float]],
    dist: Distribution,
    lo: float = -np.inf,
    hi: float = np.inf,
) -> float:
    """P(B in the chaotic intervals, clipped to [lo, hi]) (not renormalised)."""
    if not intervals:
        return 0.0
    arr = np.asarray(intervals, dtype=float)
    return float(np.sum(dist.mass_between(np.maximum(arr[:, 0], lo), np.minimum(arr[:, 1], hi))))


def _valid_bounds(valid) -> tuple[float, float]:
    """(lower, upper) of a ``valid`` argument: None, or a pair whose None ends are ±inf."""
    if valid is None:
        return (-np.inf, np.inf)
    lower, upper = valid
    lower = -np.inf if lower is None else float(lower)
    upper = np.inf if upper is None else float(upper)
    if math.isnan(lower) or math.isnan(upper) or not lower < upper:
        raise ValueError(f"`valid` must be (lower, upper) with lower < upper, got {valid!r}")
    return (lower, upper)


def _outside_masses(
    dist: Distribution, lower: float, lo: float, hi: float, upper: float
) -> tuple[float, float]:
    """(P(lower <= B < lo) + P(hi < B <= upper), P(B < lower) + P(B > upper)).

    The uncovered and invalid masses of :func:`quadrature_statistics`, each summed from
    direct masses (no differences), so that tiny tails keep their relative precision.
    """
    if dist._point:
        mu = dist.mean
        return (float(lower <= mu < lo or hi < mu <= upper), float(mu < lower or mu > upper))
    uncovered = dist.mass_between(lower, lo) + dist.mass_between(hi, upper)
    invalid = dist.mass_between(-np.inf, lower) + dist.mass_between(upper, np.inf)
    return (float(uncovered), float(invalid))


def _interpolant_moments(
    m: LLEMap, dist: Distribution, lo: float, hi: float, norm: float
) -> tuple[float, float]:
    """(E, STD) of the map's interpolated LLE under dist restricted to [lo, hi] (mass norm).

    Exact cell by cell: closed-form partial moments, Gauss-Legendre for cells narrower than
    1e-2 σ (where the closed forms cancel). The variance is computed about the mean (two
    passes), so a small STD is not lost in E[LLE²] - E[LLE]².
    """
    v, y = m.values, m.lle
    a = v[:-1]
    m0, w1, w2 = dist._shifted_moments(np.clip(a, lo, hi), np.clip(v[1:], lo, hi), a)
    m0, w1, w2 = m0 / norm, w1 / norm, w2 / norm
    slope = np.diff(y) / np.diff(v)
    ya = y[:-1]

    def integral(shift: float) -> tuple[float, float]:
        """(∫ (f - shift) p̃, ∫ (f - shift)² p̃) with f the interpolated LLE."""
        c = ya - shift
        first = np.sum(c * m0 + slope * w1)
        second = np.sum(c * c * m0 + 2.0 * c * slope * w1 + slope * slope * w2)
        return float(first), float(second)

    mean1, _ = integral(0.0)
    # Second pass about the mean: the residual first moment corrects rounding of the mean.
    resid, var = integral(mean1)
    return mean1 + resid, math.sqrt(max(var - resid * resid, 0.0))


_NAN_STATISTICS = {"chaotic_index": math.nan, "lle_mean": math.nan, "lle_std": math.nan}


def quadrature_statistics(m: LLEMap, dist: Distribution, valid=None) -> dict:
    """Chaotic index and LLE statistics of a batch by quadrature over an LLE map (§3.1).

    Conditional on B in [lo, hi] = [max(v0, lower), min(vn, upper)] (the map range
    intersected with the parameter's valid range), i.e. with `dist` restricted and
    renormalised there. R = P(B in a chaotic interval) from :func:`chaotic_intervals` and
    exact interval masses; E[LLE] and STD[LLE] integrate LLE(b) taken piecewise linear between
    map points exactly against the density, cell by cell. The integrated function is
    :meth:`LLEMap.predict`; for a point mass the statistics are its prediction at the mean.

    Parameters
    ----------
    m : the LLE map
    dist : distribution of the parameter
    valid : (lower, upper), optional; the parameter's valid range (an end may be None for
        unbounded). Default: the map range only.

    Returns
    -------
    dict with keys
        ``chaotic_index`` : R in percent
        ``lle_mean``, ``lle_std`` : E[LLE], STD[LLE] (NaN where [lo, hi] has no mass)
        ``uncovered_mass`` : P(B outside the map range but inside the valid range); the
        caller checks it is negligible (the map says nothing there)
        ``invalid_mass`` : P(B outside the valid range) (0 for ``valid=None``)
    """
    lower, upper = _valid_bounds(valid)
    v = m.values
    lo, hi = max(float(v[0]), lower), min(float(v[-1]), upper)
    if not lo <= hi:
        raise ValueError(f"`valid`={valid!r} does not meet the map range [{v[0]!r}, {v[-1]!r}]")
    uncovered, invalid = _outside_masses(dist, lower, lo, hi, upper)
    out = {"uncovered_mass": uncovered, "invalid_mass": invalid}
    if dist._point:
        if not lo <= dist.mean <= hi:
            return _NAN_STATISTICS | out
        pred = m.predict(dist.mean)
        std = 0.0 if np.isfinite(pred.lle[0]) else math.nan
        return {
            "chaotic_index": 100.0 * float(pred.chaotic[0]),
            "lle_mean": float(pred.lle[0]),
            "lle_std": std,
        } | out
    norm = float(dist.mass_between(lo, hi))
    if not norm > 0.0:
        return _NAN_STATISTICS | out
    r = _chaotic_fraction(chaotic_intervals(m), dist, lo, hi) / norm
    mean, std = _interpolant_moments(m, dist, lo, hi, norm)
    return {"chaotic_index": 100.0 * min(r, 1.0), "lle_mean": mean, "lle_std": std} | out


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
    r_tolerance: float = 1e-6,
    lower: float | None = None,
    sigma_max: float | None = None,
    intervals: list[tuple[float, float]] | None = None,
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
    r_tolerance : level of R (fraction, not percent) that counts as "above 0"
    sigma_max : largest σ considered; default the largest σ whose 1e-15 support still lies
        inside the map range, so that uncovered mass cannot fake (or hide) the answer
    intervals : the chaotic set as intervals; default :func:`chaotic_intervals` of `m` (the
        batch criterion passes the map-resolution bounds of
        :func:`gearsweep.analysis.batch.chaotic_interval_bounds`)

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
    if intervals is None:
        intervals = chaotic_intervals(m)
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
        `mean`, else k = 2) and returning a (k,) bool array (``classify.is_chaotic`` of the
        motion codes found there)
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


# -- verification of the map: the map as a control variate -----------------------------------

# Relative tolerance on x of the proposal's inverse cdf, and a cap on the bisection steps
# (2**-200 of the range: the cap only binds for quantiles at x = 0).
_PPF_RTOL = 1e-13
_PPF_MAX_STEPS = 200
# A verification LLE that differs from the map's by more than this counts in `n_disagree`.
_LLE_EXACT_TOL = 1e-12


class VerificationProposal:
    """Density of the verification draws of one mean μ (seed 000 §3.1, map verification).

    The equal-weight mixture of the batch distributions ``Distribution(kind, mean, v, lower)``
    of every positive variance v of the study's grid at this mean, restricted and
    renormalised to [lo, hi] (the map range intersected with the parameter's valid range):

        q(x) = Σ_j p_j(x) 1[lo <= x <= hi] / Σ_j P_j([lo, hi]).

    Every cell's restricted distribution p̃_j = p_j 1[lo, hi] / P_j([lo, hi]) is dominated by
    q, with bounded importance weights p̃_j / q <= Σ_i P_i / P_j <= J / P_j. The narrow cells
    put their mass near μ, where q is largest: stratified draws (:meth:`stratified_sample`)
    are densest there, one per stratum of width about 1 / (k q(x)) around x. A window of
    other motion that contains a whole stratum always holds a draw, which is certain when the
    window is at least twice as wide as the strata around it; a window only between one and
    two strata wide straddles a stratum edge and is missed with probability
    (1 - f₁)(1 - f₂), f₁ and f₂ the fractions of the two strata it covers. Size k for the
    narrowest window to be found: k >= 2 / (width · min q over the region of interest).

    Parameters
    ----------
    kind, mean, lower : the batch distribution family, as in :class:`Distribution`
    variances : (J,) variances σ² of the grid at this mean; entries <= 0 (point masses, which
        :func:`quadrature_statistics` evaluates at the mean) are dropped
    lo, hi : finite ends of the restriction, lo < hi

    Attributes
    ----------
    variances : (J',) the positive variances used
    components : tuple of the J' Distribution objects
    mass : float, Σ_j P_j([lo, hi]) / J', the mixture's mass in [lo, hi] before renormalising
    """

    def __init__(self, kind: str, mean: float, variances, lower: float | None, lo, hi):
        var = np.atleast_1d(np.asarray(variances, dtype=float)).ravel()
        self.variances = var[var > 0.0]
        if self.variances.size == 0:
            raise ValueError("`variances` holds no positive variance")
        self.lo, self.hi = _check_finite("lo", lo), _check_finite("hi", hi)
        if not self.lo < self.hi:
            raise ValueError(f"`lo`={lo!r} must be below `hi`={hi!r}")
        self.kind, self.mean, self.lower = kind, float(mean), lower
        self.components = tuple(Distribution(kind, mean, v, lower) for v in self.variances)
        self.mass = float(np.mean([d.mass_between(self.lo, self.hi) for d in self.components]))
        if not self.mass > 0.0:
            raise ValueError(f"the mixture has no mass in [{self.lo!r}, {self.hi!r}]")

    def __repr__(self) -> str:
        return (
            f"VerificationProposal({self.kind!r}, mean={self.mean!r}, "
            f"variances={self.variances.tolist()!r}, lower={self.lower!r}, "
            f"lo={self.lo!r}, hi={self.hi!r})"
        )

    def pdf(self, x) -> np.ndarray:
        """Density q(x), 1 / (unit of B); 0 outside [lo, hi]. (...) array in, same shape out."""
        x = np.asarray(x, dtype=float)
        dens = sum(d.pdf(x) for d in self.components) / (len(self.components) * self.mass)
        return np.where((x >= self.lo) & (x <= self.hi), dens, 0.0)

    def cdf(self, x) -> np.ndarray:
        """Q(x) = ∫_lo^x q; 0 below lo, 1 above hi. (...) array in, same shape out."""
        xc = np.clip(np.asarray(x, dtype=float), self.lo, self.hi)
        g = sum(d.mass_between(self.lo, xc) for d in self.components) / len(self.components)
        return np.clip(g / self.mass, 0.0, 1.0)

    def ppf(self, u) -> np.ndarray:
        """Inverse cdf, by vectorised bisection to relative 1e-13 in x.

        Parameters
        ----------
        u : (...) probabilities in [0, 1]

        Returns
        -------
        (...) float array in [lo, hi], non-decreasing in u
        """
        u = np.asarray(u, dtype=float)
        if not np.all((u >= 0.0) & (u <= 1.0)):
            raise ValueError("`u` must lie in [0, 1]")
        t = u.ravel()
        a, b = np.full(t.shape, self.lo), np.full(t.shape, self.hi)
        for _ in range(_PPF_MAX_STEPS):
            mid = 0.5 * (a + b)
            wide = b - a > _PPF_RTOL * np.maximum(np.abs(a), np.abs(b))
            act = np.flatnonzero(wide & (mid > a) & (mid < b))
            if act.size == 0:
                break
            right = self.cdf(mid[act]) < t[act]
            a[act[right]] = mid[act[right]]
            b[act[~right]] = mid[act[~right]]
        return (0.5 * (a + b)).reshape(u.shape)

    def stratified_sample(self, rng: np.random.Generator, k: int) -> np.ndarray:
        """k draws, one per equal-probability stratum: x_j = Q⁻¹((j + U_j) / k), U_j ~ U(0, 1).

        Returns
        -------
        (k,) float array, ascending, inside [lo, hi]
        """
        k = int(k)
        if k < 1:
            raise ValueError(f"`k` must be >= 1, got {k}")
        return self.ppf((np.arange(k) + rng.random(k)) / k)

    def weights(self, dist: Distribution, x) -> np.ndarray:
        """Importance weights p̃(x) / q(x) of the cell distribution `dist`.

        p̃ is `dist` restricted and renormalised to [lo, hi] (0 outside its support, e.g.
        beyond the ends of a narrow uniform). Where q = 0 the weight is 0 if p̃ = 0, else inf
        (`dist` is not dominated by q: it is not one of the mixture's components).

        Parameters
        ----------
        dist : a continuous distribution (a point mass has no density: ValueError)
        x : (...) parameter values

        Returns
        -------
        (...) float array of weights >= 0, E_q[w] = 1
        """
        x = np.asarray(x, dtype=float)
        dens = dist.pdf(x)
        p_mass = float(dist.mass_between(self.lo, self.hi))
        if not p_mass > 0.0:
            raise ValueError(f"{dist!r} has no mass in [{self.lo!r}, {self.hi!r}]")
        p = np.where((x >= self.lo) & (x <= self.hi), dens, 0.0) / p_mass
        q = self.pdf(x)
        return np.divide(p, q, out=np.where(p > 0.0, np.inf, 0.0), where=q > 0.0)


class FocusedProposal(VerificationProposal):
    """A verification proposal that puts part of its draws where the map was found wrong.

    The defensive mixture q₂ = (1 - share) q + share u_S of a mean's base proposal q
    (:class:`VerificationProposal`) and the uniform density u_S on suspect intervals S (the
    structure around earlier disagreeing draws, :func:`suspect_intervals`). Half of the draws
    (for share = 1/2) then land in S, where a narrow window of other motion, or a region of
    coexisting attractors whose class flickers from one value of b to the next, makes the
    map's error; the other half keep checking everywhere else. The weights p̃ / q₂ stay
    bounded by 1 / (1 - share) times those of q, so the control-variate estimate keeps a
    bounded variance, and it stays unbiased because the draws are fresh (independent of the
    map refined from the earlier ones).

    Parameters
    ----------
    base : the mean's proposal
    intervals : (lo, hi) pairs of suspect intervals (clipped to [base.lo, base.hi], merged)
    share : probability of a draw from u_S, in (0, 1)
    """

    def __init__(self, base: VerificationProposal, intervals, share: float = 0.5) -> None:
        self.__dict__.update(base.__dict__)
        self.base = base
        self.share = float(share)
        if not 0.0 < self.share < 1.0:
            raise ValueError(f"`share` must be in (0, 1), got {share!r}")
        self.intervals = _merge_intervals(
            [(max(a, base.lo), min(b, base.hi)) for a, b in intervals]
        )
        self.length = float(sum(b - a for a, b in self.intervals))
        if not self.length > 0.0:
            raise ValueError("`intervals` cover no part of [lo, hi]")

    def __repr__(self) -> str:
        return f"FocusedProposal({self.base!r}, intervals={self.intervals!r}, share={self.share})"

    def pdf(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        inside = sum(((x >= a) & (x <= b)).astype(float) for a, b in self.intervals)
        return (1.0 - self.share) * self.base.pdf(x) + self.share * inside / self.length

    def cdf(self, x) -> np.ndarray:
        x = np.asarray(x, dtype=float)
        covered = sum(np.clip(x - a, 0.0, b - a) for a, b in self.intervals)
        return np.clip(
            (1.0 - self.share) * self.base.cdf(x) + self.share * covered / self.length, 0.0, 1.0
        )


def _merge_intervals(intervals) -> list[tuple[float, float]]:
    out: list[list[float]] = []
    for a, b in sorted((float(a), float(b)) for a, b in intervals if b > a):
        if out and a <= out[-1][1]:
            out[-1][1] = max(out[-1][1], b)
        else:
            out.append([a, b])
    return [(a, b) for a, b in out]


def suspect_intervals(m: LLEMap, points, reach: float, pad: float) -> list[tuple[float, float]]:
    """Where the map was found wrong: for each disagreeing point b, the span of the map's
    class boundaries within ``reach`` of b (b included), widened by ``pad`` on both sides;
    [b - reach/4, b + reach/4] when no boundary lies that near (an LLE-only disagreement).

    Parameters
    ----------
    m : the map after the disagreeing points were added and its new boundaries bisected
    points : (k,) disagreeing parameter values
    reach : how far from b the structure may extend (the map's coarse grid spacing)
    pad : margin beyond the outermost boundaries (a few refinement tolerances)

    Returns
    -------
    merged, ascending (lo, hi) pairs
    """
    cv = critical_values(m)
    out = []
    for b in np.atleast_1d(np.asarray(points, dtype=float)):
        near = cv[np.abs(cv - b) <= reach]
        if near.size:
            out.append((min(near.min(), b) - pad, max(near.max(), b) + pad))
        else:
            out.append((b - 0.25 * reach, b + 0.25 * reach))
    return _merge_intervals(out)


def disagreements(pred: MapPrediction, lle, motion, period, lle_tolerance: float) -> np.ndarray:
    """Verification points where the kernel disagrees with the map's prediction.

    A point disagrees where

    * its chaotic flag (``classify.is_chaotic(motion)``) differs from ``pred.chaotic``;
    * both are non-chaotic, the motion or period differs, and |lle - pred.lle| >
      `lle_tolerance` (a class change that leaves the LLE within the tolerance, e.g. a
      period doubling where the exponent is continuous, changes none of R, E, STD);
    * both are non-chaotic of the same class and |lle - pred.lle| > `lle_tolerance`;
    * the kernel failed (NaN lle), or the map's LLE there is NaN.

    Chaotic-chaotic pairs never disagree by LLE value: the LLE of chaotic motion is noisy in b.
    The disagreeing points are the ones to add to the map (then refine its new boundaries).

    Parameters
    ----------
    pred : :meth:`LLEMap.predict` at the k verification points
    lle, motion, period : (k,) kernel results there (LLE in the map's unit)
    lle_tolerance : >= 0, in the unit of the LLE

    Returns
    -------
    (k,) bool array
    """
    lle = np.atleast_1d(np.asarray(lle, dtype=float))
    motion = np.atleast_1d(np.asarray(motion, dtype=np.int64))
    period = np.atleast_1d(np.asarray(period, dtype=np.int64))
    if not lle.shape == motion.shape == period.shape == pred.lle.shape:
        raise ValueError("`lle`, `motion`, `period` must have the shape of the prediction")
    if not lle_tolerance >= 0.0:
        raise ValueError(f"`lle_tolerance` must be >= 0, got {lle_tolerance!r}")
    chaotic = np.asarray(_classify.is_chaotic(motion), dtype=bool)
    with np.errstate(invalid="ignore"):
        far = ~(np.abs(lle - pred.lle) <= lle_tolerance)  # NaN on either side: far
    # Both non-chaotic: the rules "other class and far" and "same class and far" together
    # are "far", whatever the class.
    regular = ~chaotic & ~pred.chaotic
    return np.isnan(lle) | (chaotic != pred.chaotic) | (regular & far)


def _corrections(ref: dict, y, flags, pred: MapPrediction, w) -> dict:
    """Weighted per-draw corrections of the map's statistics and the corrected estimates.

    Returns a dict of (k,) arrays ``r``, ``e``, ``v`` (the corrections of R as a fraction, of
    E, and the influence of each draw on the variance, for the delta method) and of the
    corrected ``r_hat`` (fraction), ``e_hat``, ``var_hat`` (floats; var_hat not clipped).
    """
    c = ref["lle_mean"]
    d_r = w * (flags.astype(float) - pred.chaotic.astype(float))
    d_1 = w * (y - pred.lle)
    d_2 = w * ((y - c) ** 2 - (pred.lle - c) ** 2)  # second moment about c = E_map
    shift = float(np.mean(d_1))  # E - E_map
    return {
        "r": d_r,
        "e": d_1,
        "v": d_2 - 2.0 * shift * d_1,  # d var / d(moments) applied to the corrections
        "r_hat": ref["chaotic_index"] / 100.0 + float(np.mean(d_r)),
        "e_hat": c + shift,
        "var_hat": ref["lle_std"] ** 2 + float(np.mean(d_2)) - shift * shift,
    }


def control_variate_statistics(
    m: LLEMap,
    dist: Distribution,
    proposal: VerificationProposal,
    x,
    lle,
    chaotic,
    confidence: float = 0.95,
) -> dict:
    """R, E[LLE], STD[LLE] of one (μ, σ²) cell, the map corrected by verification draws (§3.1).

    With p̃ = `dist` restricted to [proposal.lo, proposal.hi], f the kernel's LLE and f_map
    :meth:`LLEMap.predict`, w_i = ``proposal.weights(dist, x)``:
    R = R_map + mean(w (1[chaotic(x_i)] - 1[chaotic_map(x_i)])), E = E_map + mean(w (f - f_map)),
    and the second moment about E_map likewise; STD from the corrected moments (variance
    clipped at 0). R_map, E_map, STD_map are :func:`quadrature_statistics` of the map for p̃.

    Parameters
    ----------
    m : the map; it must not depend on these draws (see Notes)
    dist : the cell's continuous distribution, one of the proposal's components
    proposal : the proposal the draws came from
    x : (k,) verification draws, k >= 2 (``proposal.stratified_sample``)
    lle : (k,) kernel LLE at x (finite: re-evaluate or replace failed points first)
    chaotic : (k,) bool, ``classify.is_chaotic`` of the kernel's motion codes at x
    confidence : coverage of the intervals, in (0, 1)

    Returns
    -------
    dict with keys ``chaotic_index``, ``chaotic_index_ci`` (percent; the estimate is left
    unclipped to stay unbiased, the interval is clipped to [0, 100]), ``lle_mean``,
    ``lle_mean_ci``, ``lle_std``, ``lle_std_ci``, ``map_chaotic_index`` (percent),
    ``map_lle_mean``, ``map_lle_std``, ``n_draws``, ``ess`` (Kish, (Σw)² / Σw²),
    ``n_disagree`` (draws with w > 0 whose chaotic flag or LLE (beyond 1e-12) differs from
    the map's; :func:`disagreements` picks, with a physical tolerance, the points to add)

    Notes
    -----
    Unbiased: E_q[w (f - f_map)] = E_p̃[f] - E_p̃[f_map], and E_map is E_p̃[f_map] exactly (the
    quadrature integrates the same function), provided the draws are independent of the map
    they are compared with. The caller guarantees it: points added to the map after this
    verification must not be verified by the same draws.
    Intervals: normal approximation with the iid variance of the weighted corrections
    (delta method on the corrected first and second moments for the variance; the STD
    interval is the square root of the variance interval clipped at 0, to first order the
    delta-method interval STD ± z se_var / (2 STD), and still defined at STD = 0). With one
    draw per stratum the iid formula is conservative: its expectation exceeds the stratified
    estimator's variance by the spread of the stratum means.
    """
    x = np.atleast_1d(np.asarray(x, dtype=float))
    y = np.atleast_1d(np.asarray(lle, dtype=float))
    flags = np.atleast_1d(np.asarray(chaotic, dtype=bool))
    if x.ndim != 1 or not x.shape == y.shape == flags.shape or x.size < 2:
        raise ValueError("`x`, `lle`, `chaotic` must be (k,) arrays of one shape, k >= 2")
    z = _normal_quantile(confidence)
    ref = quadrature_statistics(m, dist, valid=(proposal.lo, proposal.hi))
    pred, w = m.predict(x), proposal.weights(dist, x)
    cor = _corrections(ref, y, flags, pred, w)
    r, e, var = cor["r_hat"], cor["e_hat"], cor["var_hat"]
    r_lo, r_hi = _interval(r, z * _standard_error(cor["r"]), 0.0, 1.0)
    v_lo, v_hi = _interval(var, z * _standard_error(cor["v"]), 0.0)
    with np.errstate(invalid="ignore"):
        differs = (flags != pred.chaotic) | ~(np.abs(y - pred.lle) <= _LLE_EXACT_TOL)
    sum_w2 = float(np.sum(w * w))
    return {
        "chaotic_index": 100.0 * r,
        "chaotic_index_ci": (100.0 * r_lo, 100.0 * r_hi),
        "lle_mean": e,
        "lle_mean_ci": _interval(e, z * _standard_error(cor["e"])),
        "lle_std": math.sqrt(max(var, 0.0)),
        "lle_std_ci": (math.sqrt(v_lo), math.sqrt(v_hi)),
        "map_chaotic_index": ref["chaotic_index"],
        "map_lle_mean": ref["lle_mean"],
        "map_lle_std": ref["lle_std"],
        "n_draws": int(x.size),
        "ess": float(np.sum(w)) ** 2 / sum_w2 if sum_w2 > 0.0 else 0.0,
        "n_disagree": int(np.count_nonzero(differs & (w > 0.0))),
    }
