"""Stochastic backlash mathematics (seed 000 §3, gearsweep.analysis.stochastic).

Every expected value is computed independently: scipy.stats distributions, scipy.integrate.quad,
closed-form normal/uniform formulas written out here, or a hand computation from the uniforms.
The "system" is a synthetic LLE function with known chaotic intervals, so no integrator runs.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize, special, stats

from gearsweep.analysis.classify import CHAOTIC, PERIODIC
from gearsweep.analysis.stochastic import (
    Distribution,
    LLEMap,
    chaotic_intervals,
    clopper_pearson,
    critical_sigma_common_draws,
    critical_sigma_quadrature,
    critical_values,
    monte_carlo_statistics,
    quadrature_statistics,
    refine_candidates,
    state_key,
)

# Critical backlash values of seed 000 §2 used as the edges of a synthetic chaotic window.
C1, C2 = 0.968150, 1.045836
LOW_WINDOW = (0.45, 0.52)  # a second chaotic window below, for two-sided cases
LLE_IN, LLE_OUT = 0.05, -0.03
REFINE_TOL = 1e-11


def synthetic_points(b, windows=((C1, C2),)):
    """(lle, motion, period) of a synthetic system: chaotic strictly inside the windows."""
    b = np.atleast_1d(np.asarray(b, dtype=float))
    inside = np.zeros(b.shape, dtype=bool)
    for lo, hi in windows:
        inside |= (b > lo) & (b < hi)
    lle = np.where(inside, LLE_IN, LLE_OUT)
    motion = np.where(inside, CHAOTIC, PERIODIC)
    period = np.where(inside, 0, 1)
    return lle, motion, period


def refined_map(windows=((C1, C2),), tol=REFINE_TOL, grid=None) -> LLEMap:
    """Evaluate the synthetic system on a coarse grid, then bisect every boundary to `tol`."""
    grid = np.linspace(0.0, 2.0, 41) if grid is None else grid
    m = LLEMap(grid, *synthetic_points(grid, windows))
    for _ in range(200):
        new = refine_candidates(m, 0.0, tol)
        if new.size == 0:
            return m
        m = m.merged(new, *synthetic_points(new, windows))
    raise AssertionError("refinement did not terminate")


@pytest.fixture(scope="module")
def step_map() -> LLEMap:
    return refined_map()


@pytest.fixture(scope="module")
def two_window_map() -> LLEMap:
    return refined_map(windows=(LOW_WINDOW, (C1, C2)))


def normal_window_mass(mu, s, lo, hi):
    """P(lo < B < hi) for B ~ N(mu, s²), via the survival function in the upper tail."""
    za, zb = (lo - mu) / s, (hi - mu) / s
    if za > 0:
        return special.ndtr(-za) - special.ndtr(-zb)
    return special.ndtr(zb) - special.ndtr(za)


def scipy_dist(kind, mean, var, lower=None):
    s = math.sqrt(var)
    if kind == "normal":
        return stats.norm(loc=mean, scale=s)
    if kind == "truncated_normal":
        return stats.truncnorm((lower - mean) / s, np.inf, loc=mean, scale=s)
    h = math.sqrt(3 * var)
    return stats.uniform(loc=mean - h, scale=2 * h)


CASES = [
    ("normal", 0.9, 0.03**2, None),
    ("truncated_normal", 0.05, 0.04**2, 0.0),  # truncation bites: lower bound 1.25σ below
    ("uniform", 0.9, 0.03**2, None),
]


# -- Distribution ----------------------------------------------------------------------------


@pytest.mark.parametrize("kind,mean,var,lower", CASES)
def test_sample_moments_within_statistical_error(kind, mean, var, lower):
    dist = Distribution(kind, mean, var, lower)
    ref = scipy_dist(kind, mean, var, lower)
    x = dist.sample(np.random.default_rng(12345), 200_000)
    n = x.size
    m4 = np.mean((x - x.mean()) ** 4)
    assert abs(x.mean() - ref.mean()) < 5 * math.sqrt(ref.var() / n)
    assert abs(x.var(ddof=1) - ref.var()) < 5 * math.sqrt((m4 - ref.var() ** 2) / n)
    if lower is not None:
        assert x.min() >= lower


@pytest.mark.parametrize("kind,mean,var,lower", CASES)
def test_cdf_and_mass_between_match_scipy(kind, mean, var, lower):
    dist = Distribution(kind, mean, var, lower)
    ref = scipy_dist(kind, mean, var, lower)
    x = np.linspace(mean - 10 * dist.sigma, mean + 10 * dist.sigma, 1001)
    np.testing.assert_allclose(dist.cdf(x), ref.cdf(x), rtol=0, atol=1e-12)
    rng = np.random.default_rng(7)
    a = rng.uniform(x[0], x[-1], 500)
    b = a + rng.uniform(0, 6 * dist.sigma, 500)
    np.testing.assert_allclose(dist.mass_between(a, b), ref.cdf(b) - ref.cdf(a), atol=1e-12)
    assert dist.mass_between(-np.inf, np.inf) == pytest.approx(1.0, abs=1e-15)
    assert dist.mass_between(1.0, 0.5) == 0.0  # empty interval


def test_tail_masses_keep_relative_precision():
    mu, s = 0.9, 0.02
    dist = Distribution("normal", mu, s * s)
    for k in (7.0, 8.0, 10.0):
        assert dist.mass_between(mu + k * s, np.inf) == pytest.approx(
            stats.norm.sf(k), rel=1e-6, abs=0
        )
        assert dist.mass_between(-np.inf, mu - k * s) == pytest.approx(
            stats.norm.sf(k), rel=1e-6, abs=0
        )
        assert dist.sf(mu + k * s) == pytest.approx(stats.norm.sf(k), rel=1e-6, abs=0)
    expected = stats.norm.sf(7.0) - stats.norm.sf(7.5)
    assert dist.mass_between(mu + 7 * s, mu + 7.5 * s) == pytest.approx(expected, rel=1e-6, abs=0)
    tn = Distribution("truncated_normal", 0.05, 0.04**2, 0.0)
    ref = scipy_dist("truncated_normal", 0.05, 0.04**2, 0.0)
    upper = 0.05 + 8 * 0.04
    assert tn.mass_between(upper, np.inf) == pytest.approx(ref.sf(upper), rel=1e-6, abs=0)
    assert tn.mass_between(-1.0, 0.0) == 0.0  # nothing below the lower bound


@pytest.mark.parametrize("kind,mean,var,lower", CASES)
def test_partial_moments_match_quadrature(kind, mean, var, lower):
    dist = Distribution(kind, mean, var, lower)
    ref = scipy_dist(kind, mean, var, lower)
    s = dist.sigma
    pairs = [
        (mean - 0.5 * s, mean + 1.3 * s),
        (mean + 1.0 * s, mean + 4.0 * s),
        (mean - 6 * s, mean - 2 * s),
        (-np.inf, mean + 0.2 * s),
        (mean - 0.1 * s, np.inf),
        (-np.inf, np.inf),
    ]
    lo_sup, hi_sup = ref.support()
    for a, b in pairs:
        got = dist.partial_moments(a, b)
        qa, qb = max(a, lo_sup), min(b, hi_sup)
        for k in range(3):
            if qb <= qa:
                want = 0.0
            else:
                want = integrate.quad(
                    lambda x, k=k: x**k * ref.pdf(x), qa, qb, epsabs=1e-14, epsrel=1e-13
                )[0]
            assert got[k] == pytest.approx(want, abs=1e-10), (a, b, k)
    m0, m1, m2 = dist.partial_moments(-np.inf, np.inf)
    assert m1 == pytest.approx(ref.mean(), abs=1e-12)
    assert m2 - m1**2 == pytest.approx(ref.var(), abs=1e-12)


@pytest.mark.parametrize("kind", ["normal", "uniform", "truncated_normal"])
def test_point_mass(kind):
    dist = Distribution(kind, 0.9, 0.0, lower=0.0)
    assert dist.sigma == 0.0
    np.testing.assert_array_equal(dist.cdf([0.8, 0.9, 1.0]), [0.0, 1.0, 1.0])
    np.testing.assert_array_equal(dist.sample(np.random.default_rng(0), 5), np.full(5, 0.9))
    assert dist.mass_between(0.5, 0.9) == 1.0
    assert dist.mass_between(0.9, 1.5) == 0.0
    assert dist.partial_moments(0.5, 1.0) == pytest.approx((1.0, 0.9, 0.81), abs=0)
    assert dist.partial_moments(1.0, 2.0) == (0.0, 0.0, 0.0)
    assert dist.support() == (0.9, 0.9)


def test_ppf_monotone_in_sigma_for_common_uniforms():
    u = np.random.default_rng(3).random(400)
    sigmas = np.linspace(1e-4, 0.5, 200)
    for kind in ("normal", "uniform"):
        dev = np.array([np.abs(Distribution(kind, 0.9, s * s).ppf(u) - 0.9) for s in sigmas])
        assert np.all(np.diff(dev, axis=0) >= 0), kind
    # truncated normal: the draws above the mean still move monotonically upward
    up = u[u > 0.5]
    draws = np.array([Distribution("truncated_normal", 0.9, s * s, 0.0).ppf(up) for s in sigmas])
    assert np.all(np.diff(draws, axis=0) >= 0)
    # sample() is ppf of the generator's uniforms
    dist = Distribution("normal", 0.9, 0.01)
    np.testing.assert_array_equal(
        dist.sample(np.random.default_rng(11), 50), dist.ppf(np.random.default_rng(11).random(50))
    )


@pytest.mark.parametrize("kind,mean,var,lower", CASES)
def test_support_tails(kind, mean, var, lower):
    dist = Distribution(kind, mean, var, lower)
    lo, hi = dist.support(1e-15)
    if kind == "uniform":
        assert (lo, hi) == pytest.approx((mean - math.sqrt(3 * var), mean + math.sqrt(3 * var)))
        return
    assert dist.mass_between(hi, np.inf) == pytest.approx(1e-15, rel=1e-6, abs=0)
    assert dist.mass_between(-np.inf, lo) == pytest.approx(1e-15, rel=1e-6, abs=0)
    if lower is not None:
        assert lo > lower
        # independent: so close to the bound the mass is (lo - lower) p(lower) (scipy's
        # truncnorm.cdf loses the relative precision there)
        s = math.sqrt(var)
        alpha = (lower - mean) / s
        p_lower = stats.norm.pdf(alpha) / (s * stats.norm.sf(alpha))
        assert (lo - lower) * p_lower == pytest.approx(1e-15, rel=1e-6, abs=0)


def test_distribution_validation():
    with pytest.raises(ValueError, match="`kind`"):
        Distribution("lognormal", 1.0, 0.1)
    with pytest.raises(ValueError, match="`variance`"):
        Distribution("normal", 1.0, -0.1)
    with pytest.raises(ValueError, match="`lower`"):
        Distribution("truncated_normal", 1.0, 0.1)


# -- Monte Carlo statistics ------------------------------------------------------------------


def test_clopper_pearson_known_values():
    lo, hi = clopper_pearson(0, 300, 0.95)
    assert lo == 0.0
    assert hi == pytest.approx(1 - 0.025 ** (1 / 300), rel=1e-12, abs=0)
    lo, hi = clopper_pearson(300, 300, 0.95)
    assert hi == 1.0
    assert lo == pytest.approx(0.025 ** (1 / 300), rel=1e-12, abs=0)
    # k = 1, n = 1: lower = alpha/2, upper = 1
    assert clopper_pearson(1, 1, 0.9) == pytest.approx((0.05, 1.0), rel=1e-12, abs=0)
    for k, n, conf in [(1, 300, 0.95), (13, 300, 0.95), (150, 300, 0.99), (7, 20, 0.999)]:
        want = stats.binomtest(k, n).proportion_ci(confidence_level=conf, method="exact")
        assert clopper_pearson(k, n, conf) == pytest.approx((want.low, want.high), rel=1e-10, abs=0)
    with pytest.raises(ValueError, match="`k`"):
        clopper_pearson(5, 3)


def test_monte_carlo_statistics_counts_and_failures():
    lle = np.array([-0.03, 0.02, np.nan, -0.01, 0.0, 0.04, np.nan])
    out = monte_carlo_statistics(lle, threshold=0.0, confidence=0.95)
    valid = lle[~np.isnan(lle)]
    assert out["n"] == 5 and out["n_failed"] == 2 and out["n_chaotic"] == 2  # 0.0 is not > 0
    assert out["chaotic_index"] == pytest.approx(40.0)
    lo, hi = clopper_pearson(2, 5, 0.95)
    assert out["chaotic_index_ci"] == pytest.approx((100 * lo, 100 * hi))
    assert out["lle_mean"] == pytest.approx(valid.mean(), abs=1e-15)
    assert out["lle_std"] == pytest.approx(np.std(valid, ddof=1), abs=1e-15)
    one = monte_carlo_statistics(np.array([0.01]))
    assert one["lle_std"] == 0.0 and one["chaotic_index"] == 100.0
    none = monte_carlo_statistics(np.array([np.nan]))
    assert none["n"] == 0 and math.isnan(none["chaotic_index"])


# -- LLE map, boundaries ---------------------------------------------------------------------


def test_lle_map_merge_sorted_and_deduplicated():
    m = LLEMap([0.0, 1.0, 2.0], [-0.1, 0.1, -0.1], [1, 3, 1], [1, 0, 1])
    m2 = m.merged([1.5, 0.5, 1.0], [0.2, -0.2, 9.9], [3, 1, 3], [0, 1, 0])
    np.testing.assert_array_equal(m2.values, [0.0, 0.5, 1.0, 1.5, 2.0])
    np.testing.assert_array_equal(m2.lle, [-0.1, -0.2, 0.1, 0.2, -0.1])  # old 1.0 point kept
    np.testing.assert_array_equal(m2.motion, [1, 1, 3, 3, 1])
    np.testing.assert_array_equal(m2.period, [1, 1, 0, 0, 1])
    with pytest.raises(ValueError, match="ascending"):
        LLEMap([0.0, 0.0], [0, 0], [1, 1], [1, 1])
    with pytest.raises(ValueError, match="`lle`"):
        LLEMap([0.0, 1.0], [0.0], [1, 1], [1, 1])
    assert state_key(0.01, 3, 0, 0.0) == (True, 3, 0)
    assert state_key(0.0, 1, 2, 0.0) == (False, 1, 2)


def test_refinement_finds_the_critical_values(step_map):
    cv = critical_values(step_map, 0.0)
    assert cv.shape == (2,)
    np.testing.assert_allclose(cv, [C1, C2], rtol=0, atol=1e-8)
    np.testing.assert_allclose(cv, [C1, C2], rtol=0, atol=REFINE_TOL)
    # every boundary pair is bracketed and resolved to the tolerance, nothing left to refine
    assert refine_candidates(step_map, 0.0, REFINE_TOL).size == 0
    iv = chaotic_intervals(step_map, 0.0)
    assert len(iv) == 1
    np.testing.assert_allclose(iv[0], [C1, C2], atol=REFINE_TOL)
    # a period change is a boundary too, though not a chaos edge
    m = LLEMap([0.0, 1.0, 2.0], [-0.1, -0.1, -0.1], [1, 1, 1], [1, 1, 2])
    np.testing.assert_allclose(refine_candidates(m, 0.0, 1e-3), [1.5])
    np.testing.assert_allclose(critical_values(m, 0.0), [1.5])
    assert chaotic_intervals(m, 0.0) == []


def test_chaotic_interval_edges_at_map_ends():
    m = LLEMap([0.0, 1.0, 2.0, 3.0], [0.1, -0.1, -0.1, 0.2], [3, 1, 1, 3], [0, 1, 1, 0])
    assert chaotic_intervals(m, 0.0) == [(0.0, 0.5), (2.5, 3.0)]


# -- quadrature ------------------------------------------------------------------------------


@pytest.mark.parametrize("mu,s", [(0.9, 0.02), (0.95, 0.05), (1.0, 0.01), (1.3, 0.2)])
def test_quadrature_chaotic_index_matches_normal_formula(step_map, mu, s):
    """R_quad and 100 (Φ((c2-μ)/σ) - Φ((c1-μ)/σ)) agree to 1e-8 percentage points.

    The map's edges are within REFINE_TOL/2 = 5e-12 of c1, c2 and the density is at most
    1/(σ sqrt(2π)) <= 20, so the fraction is exact to ~2e-10, i.e. 2e-8 percent.
    """
    out = quadrature_statistics(step_map, Distribution("normal", mu, s * s))
    want = 100 * normal_window_mass(mu, s, C1, C2)
    assert out["chaotic_index"] == pytest.approx(want, rel=0, abs=2e-8)
    assert out["uncovered_mass"] == pytest.approx(
        stats.norm.cdf(-mu / s) + stats.norm.sf((2.0 - mu) / s), rel=1e-9, abs=1e-300
    )
    # LLE is a step: E = out + (in - out) R, STD = (in - out) sqrt(R (1 - R))
    r = want / 100
    assert out["lle_mean"] == pytest.approx(LLE_OUT + (LLE_IN - LLE_OUT) * r, abs=1e-10)
    assert out["lle_std"] == pytest.approx((LLE_IN - LLE_OUT) * math.sqrt(r * (1 - r)), abs=1e-9)


def test_quadrature_chaotic_index_truncated_and_uniform(step_map):
    tn = Distribution("truncated_normal", 0.9, 0.5**2, 0.0)
    ref = scipy_dist("truncated_normal", 0.9, 0.5**2, 0.0)
    out = quadrature_statistics(step_map, tn)
    assert out["chaotic_index"] == pytest.approx(100 * (ref.cdf(C2) - ref.cdf(C1)), abs=1e-8)
    assert out["uncovered_mass"] == pytest.approx(ref.sf(2.0), rel=1e-9, abs=0)  # nothing below 0
    h = 0.1
    uni = Distribution("uniform", 1.0, h**2 / 3)  # on [0.9, 1.1]
    out = quadrature_statistics(step_map, uni)
    assert out["chaotic_index"] == pytest.approx(100 * (C2 - C1) / (2 * h), abs=1e-8)
    pm = Distribution("normal", 1.0, 0.0)
    assert quadrature_statistics(step_map, pm)["chaotic_index"] == 100.0
    assert quadrature_statistics(step_map, pm)["lle_mean"] == LLE_IN
    assert quadrature_statistics(step_map, Distribution("normal", 0.5, 0.0))["lle_std"] == 0.0


@pytest.mark.parametrize("kind,mean,var,lower", CASES)
def test_quadrature_mean_and_std_exact_for_linear_lle(kind, mean, var, lower):
    a, slope = -0.031, 0.17
    values = np.linspace(-0.2 if lower is None else lower, 1.5, 37)
    m = LLEMap(values, a + slope * values, np.ones(37, int), np.ones(37, int))
    ref = scipy_dist(kind, mean, var, lower)
    out = quadrature_statistics(m, Distribution(kind, mean, var, lower))
    assert out["uncovered_mass"] < 1e-15
    assert out["lle_mean"] == pytest.approx(a + slope * ref.mean(), abs=1e-10)
    assert out["lle_std"] == pytest.approx(abs(slope) * ref.std(), abs=1e-10)


def test_quadrature_piecewise_lle_against_cellwise_quad(two_window_map):
    """A refined map with steep cells (width 1e-11) and a smooth part: E and STD vs quad."""
    m = two_window_map
    values = m.values
    lle = m.lle + 0.01 * np.sin(7 * values)  # not a step: every cell has a slope
    m = LLEMap(values, lle, m.motion, m.period)
    mu, s = 0.8, 0.25
    ref = stats.norm(mu, s)
    out = quadrature_statistics(m, Distribution("normal", mu, s * s))

    def moment(g):
        total = g(lle[0]) * ref.cdf(values[0]) + g(lle[-1]) * ref.sf(values[-1])
        for i in range(values.size - 1):
            xa, xb, ya, yb = values[i], values[i + 1], lle[i], lle[i + 1]

            def f(x, xa=xa, xb=xb, ya=ya, yb=yb):
                return g(ya + (yb - ya) * (x - xa) / (xb - xa)) * ref.pdf(x)

            total += integrate.quad(f, xa, xb, epsabs=1e-15, epsrel=1e-12)[0]
        return total

    e = moment(lambda y: y)
    var = moment(lambda y: (y - e) ** 2)
    assert out["lle_mean"] == pytest.approx(e, abs=1e-10)
    assert out["lle_std"] == pytest.approx(math.sqrt(var), abs=1e-10)
    assert out["uncovered_mass"] == pytest.approx(ref.cdf(0.0) + ref.sf(2.0), rel=1e-9, abs=0)


def test_monte_carlo_agrees_with_quadrature_within_its_interval(step_map):
    mu, s = 0.95, 0.05
    dist = Distribution("normal", mu, s * s)
    quad = quadrature_statistics(step_map, dist)
    b = dist.sample(np.random.default_rng(20261215), 2000)
    lle, _, _ = synthetic_points(b)
    mc = monte_carlo_statistics(lle, 0.0, confidence=0.999)
    lo, hi = mc["chaotic_index_ci"]
    r = quad["chaotic_index"]
    assert 10.0 < r < 50.0  # not tiny, so the doubled value is a real alternative
    assert lo <= r <= hi
    assert not lo <= 2 * r <= hi
    assert not lo <= 0.5 * r <= hi
    se = mc["lle_std"] / math.sqrt(mc["n"])
    assert abs(mc["lle_mean"] - quad["lle_mean"]) < 4 * se
    assert mc["lle_std"] == pytest.approx(quad["lle_std"], rel=0.05, abs=0)


# -- critical sigma --------------------------------------------------------------------------


def analytic_sigma(mu, tol, windows):
    """Independent root of Σ_w P_N(μ,σ²)(window) = tol, by brentq on the Φ formula."""

    def g(s):
        return sum(normal_window_mass(mu, s, lo, hi) for lo, hi in windows) - tol

    d = min(min(abs(lo - mu), abs(hi - mu)) for lo, hi in windows)
    return optimize.brentq(g, d / 20, d, xtol=1e-16, rtol=1e-14)


@pytest.mark.parametrize("mu", [0.3, 0.6, 0.9, 1.2])
@pytest.mark.parametrize("tol", [1e-6, 1e-3])
def test_critical_sigma_quadrature_matches_analytic(two_window_map, mu, tol):
    windows = (LOW_WINDOW, (C1, C2))
    got = critical_sigma_quadrature(two_window_map, "normal", mu, 0.0, r_tolerance=tol)
    want = analytic_sigma(mu, tol, windows)
    default_sigma_max = min(mu, 2.0 - mu) / -special.ndtri(1e-15)  # support inside [0, 2]
    if want > default_sigma_max:
        # e.g. μ = 0.3, tol = 1e-3: σc ≈ 0.049 > 0.3 / 7.94; out of reach unless asked for
        assert math.isnan(got)
        got = critical_sigma_quadrature(
            two_window_map, "normal", mu, 0.0, r_tolerance=tol, sigma_max=0.2
        )
    assert got == pytest.approx(want, rel=1e-8, abs=0)


def test_critical_sigma_quadrature_single_window_and_edge_cases(step_map):
    mu, tol = 0.9, 1e-6
    got = critical_sigma_quadrature(step_map, "normal", mu, 0.0, r_tolerance=tol)
    assert got == pytest.approx(analytic_sigma(mu, tol, [(C1, C2)]), rel=1e-8, abs=0)
    assert 0.013 < got < 0.016  # (C1 - μ) / 4.75 for R = 1e-6
    # uniform: (μ + √3σ - c1) / (2√3σ) = tol  ->  σ = (c1 - μ) / (√3 (1 - 2 tol))
    got = critical_sigma_quadrature(step_map, "uniform", mu, 0.0, r_tolerance=tol)
    assert got == pytest.approx((C1 - mu) / (math.sqrt(3) * (1 - 2 * tol)), rel=1e-8, abs=0)
    assert critical_sigma_quadrature(step_map, "normal", 1.0, 0.0) == 0.0
    assert math.isnan(critical_sigma_quadrature(step_map, "normal", mu, 0.0, sigma_max=0.01))
    # a far window is out of reach with the default σ_max (support must stay in the map)
    assert math.isnan(critical_sigma_quadrature(step_map, "normal", 0.3, 0.0))
    quiet = LLEMap([0.0, 1.0, 2.0], [-0.1] * 3, [1] * 3, [1] * 3)
    assert math.isnan(critical_sigma_quadrature(quiet, "normal", 1.0, 0.0))
    # truncated normal far from the bound behaves as the normal
    got = critical_sigma_quadrature(step_map, "truncated_normal", mu, 0.0, lower=0.0)
    assert got == pytest.approx(analytic_sigma(mu, tol, [(C1, C2)]), rel=1e-8, abs=0)


def _counting_indicator(windows):
    calls = []

    def is_chaotic(values):
        values = np.asarray(values)
        calls.append(values.size)
        return synthetic_points(values, windows)[0] > 0.0

    return is_chaotic, calls


@pytest.mark.parametrize("mu", [0.6, 0.75, 0.9])
def test_critical_sigma_common_draws_matches_hand_computation(mu):
    # chaotic beyond both ends of the stable interval [0.52, C1] (the documented assumption)
    windows = ((-10.0, LOW_WINDOW[1]), (C1, 10.0))
    u = np.random.default_rng(99).random(300)
    z = special.ndtri(u)
    want = min((C1 - mu) / z.max(), (mu - LOW_WINDOW[1]) / -z.min())
    is_chaotic, calls = _counting_indicator(windows)
    got = critical_sigma_common_draws(is_chaotic, u, "normal", mu, sigma_max=0.5, xtol=1e-9)
    assert got == pytest.approx(want, rel=0, abs=1e-8)
    assert max(calls) <= 2
    assert len(calls) <= 2 + math.ceil(math.log2(0.5 / 1e-9)) + 1
    # uniform draws: b = μ + √3 σ (2u - 1)
    zu = math.sqrt(3) * (2 * u - 1)
    want = min((C1 - mu) / zu.max(), (mu - LOW_WINDOW[1]) / -zu.min())
    got = critical_sigma_common_draws(is_chaotic, u, "uniform", mu, sigma_max=0.5)
    assert got == pytest.approx(want, rel=0, abs=1e-8)


def test_critical_sigma_common_draws_edge_cases():
    u = np.random.default_rng(5).random(300)
    is_chaotic, calls = _counting_indicator(((C1, C2),))
    assert critical_sigma_common_draws(is_chaotic, u, "normal", 1.0, sigma_max=0.5) == 0.0
    assert calls == [1]  # only the mean was evaluated
    assert math.isnan(critical_sigma_common_draws(is_chaotic, u, "normal", 0.9, sigma_max=0.01))


def test_critical_sigma_common_draws_documented_limitation():
    """Narrow windows that both extreme draws have passed at sigma_max are not seen."""
    u = np.random.default_rng(99).random(300)
    is_chaotic, _ = _counting_indicator((LOW_WINDOW, (C1, C2)))
    assert math.isnan(critical_sigma_common_draws(is_chaotic, u, "normal", 0.9, sigma_max=0.5))
