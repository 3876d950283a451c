"""Stochastic backlash mathematics (seed 000 §3, gearsweep.analysis.stochastic).

Every expected value is computed independently: scipy.stats distributions, scipy.integrate.quad,
closed-form normal/uniform formulas written out here, or a hand computation from the uniforms.
The "system" is a synthetic LLE function with known chaotic intervals, so no integrator runs;
its motion codes come from gearsweep.analysis.classify (chaotic iff the code is CHAOTIC).
The verification tests hide a period-6 and a chaotic window, each narrower than a grid cell,
from a grid map, and check that stratified draws from the proposal find and correct them.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import integrate, optimize, special, stats

from gearsweep.analysis.classify import (
    CHAOTIC,
    FAILED,
    PERIODIC,
    QUASI_PERIODIC,
    UNCLASSIFIED,
    classify,
    is_chaotic,
)
from gearsweep.analysis.stochastic import (
    Distribution,
    LLEMap,
    MapPrediction,
    VerificationProposal,
    chaotic_intervals,
    clopper_pearson,
    control_variate_statistics,
    critical_sigma_common_draws,
    critical_sigma_quadrature,
    critical_values,
    disagreements,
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
        new = refine_candidates(m, tol)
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


@pytest.mark.parametrize("kind,mean,var,lower", CASES)
def test_pdf_matches_scipy_and_integrates_to_one(kind, mean, var, lower):
    dist = Distribution(kind, mean, var, lower)
    ref = scipy_dist(kind, mean, var, lower)
    s = dist.sigma
    x = np.linspace(mean - 8 * s, mean + 8 * s, 2001)
    inside = (x > ref.support()[0]) & (x < ref.support()[1])  # scipy's value at the ends
    np.testing.assert_allclose(dist.pdf(x)[inside], ref.pdf(x)[inside], rtol=1e-12, atol=0)
    assert np.all(dist.pdf(x)[~inside & (x != ref.support()[0])] == 0.0)
    lo, hi = dist.support(1e-15)
    total = integrate.quad(dist.pdf, lo, hi, points=[mean], epsabs=1e-14, epsrel=1e-12)[0]
    assert total == pytest.approx(1.0, abs=1e-10)
    assert dist.pdf(np.float64(mean)).shape == ()
    with pytest.raises(ValueError, match="point mass"):
        Distribution(kind, mean, 0.0, lower).pdf(mean)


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
    lle = np.array([-0.03, 0.02, np.nan, -0.01, 0.0, 0.04, np.nan, 0.03, -0.02])
    # chaos comes from the flags, not the sign: 0.03 is an unclassified (not chaotic) draw
    chaotic = np.array([False, True, False, False, False, True, False, False, False])
    valid = np.array([True, True, True, True, True, True, True, True, False])  # last: out of range
    out = monte_carlo_statistics(lle, chaotic, valid, confidence=0.95)
    kept = np.array([-0.03, 0.02, -0.01, 0.0, 0.04, 0.03])
    assert out["n"] == out["n_valid"] == 6 and out["n_failed"] == 3 and out["n_chaotic"] == 2
    assert out["chaotic_index"] == pytest.approx(100 * 2 / 6)
    lo, hi = clopper_pearson(2, 6, 0.95)
    assert out["chaotic_index_ci"] == pytest.approx((100 * lo, 100 * hi))
    assert out["lle_mean"] == pytest.approx(kept.mean(), abs=1e-15)
    assert out["lle_std"] == pytest.approx(np.std(kept, ddof=1), abs=1e-15)
    t = stats.t.ppf(0.975, 5) * np.std(kept, ddof=1) / math.sqrt(6)
    assert out["lle_mean_ci"] == pytest.approx((kept.mean() - t, kept.mean() + t), abs=1e-15)
    lo_s, hi_s = out["lle_std_ci"]
    assert 0.0 < lo_s < out["lle_std"] < hi_s
    one = monte_carlo_statistics(np.array([0.01]), np.array([True]))
    assert one["lle_std"] == 0.0 and one["chaotic_index"] == 100.0
    assert all(math.isnan(v) for v in one["lle_mean_ci"] + one["lle_std_ci"])
    none = monte_carlo_statistics(np.array([np.nan]), np.array([False]))
    assert none["n"] == 0 and none["n_failed"] == 1 and math.isnan(none["chaotic_index"])
    flat = monte_carlo_statistics(np.full(10, -0.03), np.zeros(10, bool))
    assert flat["lle_std_ci"] == (0.0, 0.0)
    with pytest.raises(ValueError, match="shape"):
        monte_carlo_statistics(lle, chaotic[:3])


@pytest.mark.parametrize("sample", ["bimodal", "normal"])
def test_monte_carlo_intervals_cover_mean_and_std(sample):
    """99 % intervals of E[LLE] (Student t) and STD[LLE] (Bonett) on N = 300, 500 seeds.

    Bimodal: 95 % of the pairs at LLE -0.0317 (period-1), 5 % at -0.01 (a window of other
    motion), skewness 4.1 and kurtosis 18: the normal-theory χ² interval of the std covers
    only 61 % here. Measured coverage: mean 97.8 %, std 98.8 % (normal: 98.8 %, 98.6 %).
    """
    p, a, b, n = 0.05, -0.0317, -0.01, 300
    if sample == "bimodal":
        true_mean, true_std = a + p * (b - a), abs(b - a) * math.sqrt(p * (1 - p))
    else:
        true_mean, true_std = a, 0.004
    hit_mean = hit_std = 0
    for seed in range(500):
        rng = np.random.default_rng(seed)
        if sample == "bimodal":
            x = np.where(rng.random(n) < p, b, a)
        else:
            x = rng.normal(true_mean, true_std, n)
        out = monte_carlo_statistics(x, np.zeros(n, bool), confidence=0.99)
        hit_mean += out["lle_mean_ci"][0] <= true_mean <= out["lle_mean_ci"][1]
        hit_std += out["lle_std_ci"][0] <= true_std <= out["lle_std_ci"][1]
    assert hit_mean / 500 >= 0.97
    assert hit_std / 500 >= 0.97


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
    assert state_key(True, 3, 0) == (True, 3, 0)
    assert state_key(np.False_, np.int64(1), 2) == (False, 1, 2)


def test_refinement_finds_the_critical_values(step_map):
    cv = critical_values(step_map)
    assert cv.shape == (2,)
    np.testing.assert_allclose(cv, [C1, C2], rtol=0, atol=1e-8)
    np.testing.assert_allclose(cv, [C1, C2], rtol=0, atol=REFINE_TOL)
    # every boundary pair is bracketed and resolved to the tolerance, nothing left to refine
    assert refine_candidates(step_map, REFINE_TOL).size == 0
    iv = chaotic_intervals(step_map)
    assert len(iv) == 1
    np.testing.assert_allclose(iv[0], [C1, C2], atol=REFINE_TOL)
    # a period change is a boundary too, though not a chaos edge
    m = LLEMap([0.0, 1.0, 2.0], [-0.1, -0.1, -0.1], [1, 1, 1], [1, 1, 2])
    np.testing.assert_allclose(refine_candidates(m, 1e-3), [1.5])
    np.testing.assert_allclose(critical_values(m), [1.5])
    assert chaotic_intervals(m) == []


def test_chaotic_interval_edges_at_map_ends():
    m = LLEMap([0.0, 1.0, 2.0, 3.0], [0.1, -0.1, -0.1, 0.2], [3, 1, 1, 3], [0, 1, 1, 0])
    assert chaotic_intervals(m) == [(0.0, 0.5), (2.5, 3.0)]


def test_chaos_is_the_chaotic_motion_code():
    """One definition: classify's CHAOTIC code, not the sign of the LLE."""
    assert is_chaotic(CHAOTIC) is True and is_chaotic(np.int64(PERIODIC)) is False
    codes = np.array([[FAILED, PERIODIC], [QUASI_PERIODIC, CHAOTIC], [UNCLASSIFIED, CHAOTIC]])
    np.testing.assert_array_equal(is_chaotic(codes), [[False, False], [False, True], [False, True]])
    # 0 < LLE <= lle_zero_tolerance without a period: quasi-periodic, hence not chaotic
    no_period = np.random.default_rng(1).random((64, 2))
    small, _ = classify(0, 0.001, no_period)
    big, _ = classify(0, 0.01, no_period)
    assert (small, big) == (QUASI_PERIODIC, CHAOTIC)
    m = LLEMap([0.0, 1.0, 2.0, 3.0], [0.001, 0.01, 0.03, -0.02], [small, big, PERIODIC, 3], [0] * 4)
    np.testing.assert_array_equal(m.chaotic, [False, True, False, True])
    assert chaotic_intervals(m) == [(0.5, 1.5), (2.5, 3.0)]
    np.testing.assert_allclose(refine_candidates(m, 1e-3), [0.5, 1.5, 2.5])


def test_predict_interpolates_lle_and_takes_the_nearest_class():
    v = [0.0, 1.0, 2.0, 4.0]
    m = LLEMap(
        v, [-0.1, 0.2, 0.0, -0.3], [PERIODIC, CHAOTIC, CHAOTIC, QUASI_PERIODIC], [2, 0, 0, 0]
    )
    x = np.array([-1.0, 0.0, 0.25, 0.5, 0.75, 1.0, 1.5, 3.0, 3.5, 4.0, 5.0])
    pred = m.predict(x)
    assert isinstance(pred, MapPrediction)
    # by hand: linear between the points, constant beyond the ends
    want = [-0.1, -0.1, -0.025, 0.05, 0.125, 0.2, 0.1, -0.15, -0.225, -0.3, -0.3]
    np.testing.assert_allclose(pred.lle, want, rtol=0, atol=1e-15)
    nearest = np.array([0, 0, 0, 0, 1, 1, 1, 2, 3, 3, 3])  # 0.5, 1.5, 3.0: ties to the lower
    np.testing.assert_array_equal(pred.motion, np.array(m.motion)[nearest])
    np.testing.assert_array_equal(pred.period, np.array(m.period)[nearest])
    np.testing.assert_array_equal(pred.chaotic, is_chaotic(np.array(m.motion)[nearest]))
    assert m.predict(0.75).lle.shape == (1,)
    with pytest.raises(ValueError, match="finite"):
        m.predict([np.nan])
    single = LLEMap([1.0], [0.3], [CHAOTIC], [0]).predict([0.0, 2.0])
    np.testing.assert_array_equal(single.chaotic, [True, True])


@pytest.mark.parametrize("chaotic_ends", [False, True])
def test_predict_is_consistent_with_chaotic_intervals(chaotic_ends):
    rng = np.random.default_rng(17)
    v = np.sort(rng.uniform(0.0, 3.0, 40))
    motion = np.where(rng.random(40) < 0.4, CHAOTIC, PERIODIC)
    if chaotic_ends:
        motion[[0, -1]] = CHAOTIC
    m = LLEMap(v, rng.normal(0, 0.01, 40), motion, np.where(motion == CHAOTIC, 0, 1))
    mids = 0.5 * (v[:-1] + v[1:])
    x = np.concatenate([v, mids, np.nextafter(mids, np.inf), rng.uniform(v[0], v[-1], 2000)])
    x = x[x > v[0]]  # the intervals are (lo, hi]; at v[0] an end-interval excludes its edge
    iv = chaotic_intervals(m)
    in_interval = np.zeros(x.shape, bool)
    for lo, hi in iv:
        in_interval |= (x > lo) & (x <= hi)
    np.testing.assert_array_equal(m.predict(x).chaotic, in_interval)
    # predict is exactly what the quadrature integrates
    dist = Distribution("uniform", 1.5, 1.2**2 / 3)  # on [0.3, 2.7], inside the map
    out = quadrature_statistics(m, dist)
    pts = np.concatenate([v, [l for lo_hi in iv for l in lo_hi]])
    pts = pts[(pts > 0.3) & (pts < 2.7)]
    quad = integrate.quad(lambda t: m.predict(t).lle[0], 0.3, 2.7, points=pts, limit=400)[0]
    assert out["lle_mean"] == pytest.approx(quad / 2.4, abs=1e-12)
    r = sum(max(0.0, min(hi, 2.7) - max(lo, 0.3)) for lo, hi in iv) / 2.4
    assert out["chaotic_index"] == pytest.approx(100 * r, abs=1e-10)


# -- quadrature ------------------------------------------------------------------------------


@pytest.mark.parametrize("mu,s", [(0.9, 0.02), (0.95, 0.05), (1.0, 0.01), (1.3, 0.2)])
def test_quadrature_chaotic_index_matches_normal_formula(step_map, mu, s):
    """R_quad and 100 (Φ((c2-μ)/σ) - Φ((c1-μ)/σ)) / P(0 < B < 2) agree to 1e-8 points.

    The map's edges are within REFINE_TOL/2 = 5e-12 of c1, c2 and the density is at most
    1/(σ sqrt(2π)) <= 20, so the fraction is exact to ~2e-10, i.e. 2e-8 percent. The
    statistics are conditional on the map range [0, 2] (μ = 1.3, σ = 0.2 has 2.3e-4 outside).
    """
    out = quadrature_statistics(step_map, Distribution("normal", mu, s * s))
    inside = normal_window_mass(mu, s, 0.0, 2.0)
    want = 100 * normal_window_mass(mu, s, C1, C2) / inside
    assert out["chaotic_index"] == pytest.approx(want, rel=0, abs=2e-8)
    assert out["uncovered_mass"] == pytest.approx(
        stats.norm.cdf(-mu / s) + stats.norm.sf((2.0 - mu) / s), rel=1e-9, abs=1e-300
    )
    assert out["invalid_mass"] == 0.0
    # LLE is a step: E = out + (in - out) R, STD = (in - out) sqrt(R (1 - R))
    r = want / 100
    assert out["lle_mean"] == pytest.approx(LLE_OUT + (LLE_IN - LLE_OUT) * r, abs=1e-10)
    assert out["lle_std"] == pytest.approx((LLE_IN - LLE_OUT) * math.sqrt(r * (1 - r)), abs=1e-9)


def test_quadrature_chaotic_index_truncated_and_uniform(step_map):
    tn = Distribution("truncated_normal", 0.9, 0.5**2, 0.0)
    ref = scipy_dist("truncated_normal", 0.9, 0.5**2, 0.0)
    out = quadrature_statistics(step_map, tn)
    want = 100 * (ref.cdf(C2) - ref.cdf(C1)) / ref.cdf(2.0)  # conditional on the map range
    assert out["chaotic_index"] == pytest.approx(want, abs=1e-8)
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
        total = 0.0
        for i in range(values.size - 1):
            xa, xb, ya, yb = values[i], values[i + 1], lle[i], lle[i + 1]

            def f(x, xa=xa, xb=xb, ya=ya, yb=yb):
                return g(ya + (yb - ya) * (x - xa) / (xb - xa)) * ref.pdf(x)

            total += integrate.quad(f, xa, xb, epsabs=1e-15, epsrel=1e-12)[0]
        return total

    inside = ref.cdf(2.0) - ref.cdf(0.0)  # conditional on the map range: no constant tails
    e = moment(lambda y: y) / inside
    var = moment(lambda y: (y - e) ** 2) / inside
    assert out["lle_mean"] == pytest.approx(e, abs=1e-10)
    assert out["lle_std"] == pytest.approx(math.sqrt(var), abs=1e-10)
    assert out["uncovered_mass"] == pytest.approx(ref.cdf(0.0) + ref.sf(2.0), rel=1e-9, abs=0)


def test_quadrature_on_the_valid_range(step_map):
    """Conditional on [max(0, lower), min(2, upper)]; uncovered and invalid masses reported."""
    mu, s = 1.0, 0.3
    ref = stats.norm(mu, s)
    out = quadrature_statistics(step_map, Distribution("normal", mu, s * s), valid=(0.5, 3.0))
    inside = ref.cdf(2.0) - ref.cdf(0.5)
    r = (ref.cdf(C2) - ref.cdf(C1)) / inside
    assert out["chaotic_index"] == pytest.approx(100 * r, abs=1e-8)
    assert out["lle_mean"] == pytest.approx(LLE_OUT + (LLE_IN - LLE_OUT) * r, abs=1e-10)
    assert out["lle_std"] == pytest.approx((LLE_IN - LLE_OUT) * math.sqrt(r * (1 - r)), abs=1e-9)
    assert out["uncovered_mass"] == pytest.approx(ref.cdf(3.0) - ref.cdf(2.0), rel=1e-9)
    assert out["invalid_mass"] == pytest.approx(ref.cdf(0.5) + ref.sf(3.0), rel=1e-9)
    # an open end; a valid range that misses the map is an error
    lower_only = quadrature_statistics(step_map, Distribution("normal", mu, s * s), (0.5, None))
    assert lower_only["chaotic_index"] == out["chaotic_index"]
    assert lower_only["uncovered_mass"] == pytest.approx(ref.sf(2.0), rel=1e-9)
    with pytest.raises(ValueError, match="does not meet"):
        quadrature_statistics(step_map, Distribution("normal", mu, s * s), valid=(2.5, 3.0))
    # point masses: the map's prediction inside, NaN outside the valid range
    pm = quadrature_statistics(step_map, Distribution("normal", 0.4, 0.0), valid=(0.5, 3.0))
    assert math.isnan(pm["lle_mean"]) and pm["invalid_mass"] == 1.0
    pm = quadrature_statistics(step_map, Distribution("normal", 2.5, 0.0), valid=(0.5, 3.0))
    assert math.isnan(pm["lle_mean"]) and pm["uncovered_mass"] == 1.0


# quadrature_statistics(step_map, N(μ, σ²)) of the previous, unconditional implementation (with
# constant tails beyond the map): (chaotic_index, lle_mean, lle_std).
PREVIOUS_QUADRATURE = {
    (0.9, 0.02): (0.032780454264570796, -0.029973775636588342, 0.0014481924441603988),
    (0.95, 0.05): (33.06656856753066, -0.0035467451459755047, 0.037636228502544146),
    (1.0, 0.1): (30.160024055811867, -0.0058719807553505214, 0.036716212043945096),
}


@pytest.mark.parametrize("mu,s", sorted(PREVIOUS_QUADRATURE))
def test_quadrature_with_negligible_outside_mass_equals_the_previous_result(step_map, mu, s):
    """Mass outside the map < 1e-15: conditioning changes nothing beyond rounding (1e-13),
    for every form of `valid`; the closed form of the step (edges C1, C2) holds to the
    refinement's accuracy (2e-8 percentage points, 1e-9 in LLE, as above)."""
    dist = Distribution("normal", mu, s * s)
    assert normal_window_mass(mu, s, -np.inf, 0.0) + normal_window_mass(mu, s, 2.0, np.inf) < 1e-15
    r = normal_window_mass(mu, s, C1, C2)
    closed = (
        100 * r,
        LLE_OUT + (LLE_IN - LLE_OUT) * r,
        (LLE_IN - LLE_OUT) * math.sqrt(r * (1 - r)),
    )
    keys = ("chaotic_index", "lle_mean", "lle_std")
    for valid in (None, (None, None), (-np.inf, np.inf), (-1.0, 3.0)):
        out = quadrature_statistics(step_map, dist, valid=valid)
        for key, prev, exact in zip(keys, PREVIOUS_QUADRATURE[mu, s], closed, strict=True):
            assert out[key] == pytest.approx(prev, rel=1e-13, abs=1e-16), (valid, key)
            tol = 2e-8 if key == "chaotic_index" else 1e-9
            assert out[key] == pytest.approx(exact, rel=0, abs=tol), (valid, key)
        assert out["uncovered_mass"] < 1e-15 and out["invalid_mass"] < 1e-15


def test_monte_carlo_agrees_with_quadrature_within_its_interval(step_map):
    mu, s = 0.95, 0.05
    dist = Distribution("normal", mu, s * s)
    quad = quadrature_statistics(step_map, dist)
    b = dist.sample(np.random.default_rng(20261215), 2000)
    lle, motion, _ = synthetic_points(b)
    mc = monte_carlo_statistics(lle, is_chaotic(motion), confidence=0.999)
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
    got = critical_sigma_quadrature(two_window_map, "normal", mu, r_tolerance=tol)
    want = analytic_sigma(mu, tol, windows)
    default_sigma_max = min(mu, 2.0 - mu) / -special.ndtri(1e-15)  # support inside [0, 2]
    if want > default_sigma_max:
        # e.g. μ = 0.3, tol = 1e-3: σc ≈ 0.049 > 0.3 / 7.94; out of reach unless asked for
        assert math.isnan(got)
        got = critical_sigma_quadrature(
            two_window_map, "normal", mu, r_tolerance=tol, sigma_max=0.2
        )
    assert got == pytest.approx(want, rel=1e-8, abs=0)


def test_critical_sigma_quadrature_single_window_and_edge_cases(step_map):
    mu, tol = 0.9, 1e-6
    got = critical_sigma_quadrature(step_map, "normal", mu, r_tolerance=tol)
    assert got == pytest.approx(analytic_sigma(mu, tol, [(C1, C2)]), rel=1e-8, abs=0)
    assert 0.013 < got < 0.016  # (C1 - μ) / 4.75 for R = 1e-6
    # uniform: (μ + √3σ - c1) / (2√3σ) = tol  ->  σ = (c1 - μ) / (√3 (1 - 2 tol))
    got = critical_sigma_quadrature(step_map, "uniform", mu, r_tolerance=tol)
    assert got == pytest.approx((C1 - mu) / (math.sqrt(3) * (1 - 2 * tol)), rel=1e-8, abs=0)
    assert critical_sigma_quadrature(step_map, "normal", 1.0) == 0.0
    assert math.isnan(critical_sigma_quadrature(step_map, "normal", mu, sigma_max=0.01))
    # a far window is out of reach with the default σ_max (support must stay in the map)
    assert math.isnan(critical_sigma_quadrature(step_map, "normal", 0.3))
    quiet = LLEMap([0.0, 1.0, 2.0], [-0.1] * 3, [1] * 3, [1] * 3)
    assert math.isnan(critical_sigma_quadrature(quiet, "normal", 1.0))
    # truncated normal far from the bound behaves as the normal
    got = critical_sigma_quadrature(step_map, "truncated_normal", mu, lower=0.0)
    assert got == pytest.approx(analytic_sigma(mu, tol, [(C1, C2)]), rel=1e-8, abs=0)


def _counting_indicator(windows):
    calls = []

    def chaotic_at(values):
        values = np.asarray(values)
        calls.append(values.size)
        return is_chaotic(synthetic_points(values, windows)[1])

    return chaotic_at, calls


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


# -- verification of the map (control variate) -----------------------------------------------


@pytest.mark.parametrize(
    "kind,mean,variances,lower,lo,hi",
    [
        ("normal", 1.5, [0.012**2, 0.025**2, 0.042**2], None, 1.3, 1.7),
        ("truncated_normal", 0.05, [0.02**2, 0.04**2, 0.08**2], 0.0, 0.0, 0.3),
        ("uniform", 1.0, [0.01**2, 0.05**2, 0.2**2], None, 0.8, 1.5),  # widest cut at 0.8
    ],
)
def test_verification_proposal_cdf_strata_and_weights(kind, mean, variances, lower, lo, hi):
    prop = VerificationProposal(kind, mean, [0.0, *variances], lower, lo, hi)
    assert prop.variances.size == len(variances)  # the point mass is dropped
    refs = [scipy_dist(kind, mean, v, lower) for v in variances]
    norm = sum(r.cdf(hi) - r.cdf(lo) for r in refs)
    x = np.linspace(lo - 0.05, hi + 0.05, 801)
    xc = np.clip(x, lo, hi)
    want = sum(r.cdf(xc) - r.cdf(lo) for r in refs) / norm
    np.testing.assert_allclose(prop.cdf(x), want, rtol=0, atol=1e-12)
    inside = (x > lo) & (x < hi) & np.all([np.abs(x - r.support()[0]) > 1e-12 for r in refs], 0)
    want_pdf = sum(r.pdf(x) for r in refs) / norm
    np.testing.assert_allclose(prop.pdf(x)[inside], want_pdf[inside], rtol=1e-12, atol=0)
    assert np.all(prop.pdf(x)[(x < lo) | (x > hi)] == 0.0)
    # equal-probability strata: Q(edge_j) = j / k, so each holds mass 1/k
    k = 48
    edges = prop.ppf(np.arange(k + 1) / k)
    np.testing.assert_allclose(np.diff(prop.cdf(edges)), 1.0 / k, rtol=0, atol=1e-10)
    assert prop.cdf(edges[0]) <= 1e-12 and prop.cdf(edges[-1]) == pytest.approx(1.0, abs=1e-12)
    assert lo <= edges[0] <= lo + 1e-13 * max(abs(lo), hi) and edges[-1] <= hi
    # one draw per stratum, ascending, inside [lo, hi], at the quantile of its own uniform
    xs = prop.stratified_sample(np.random.default_rng(4), k)
    u = (np.arange(k) + np.random.default_rng(4).random(k)) / k
    assert xs.shape == (k,) and np.all(np.diff(xs) >= 0) and lo <= xs[0] and xs[-1] <= hi
    np.testing.assert_allclose(prop.cdf(xs), u, rtol=0, atol=1e-11)
    assert np.all((xs >= edges[:-1]) & (xs <= edges[1:]))
    # weights integrate to 1 under the proposal, are 0 outside the cell's support
    # (the narrow uniform) and bounded by Σ P_i / P_j
    breaks = sorted({lo, hi, *[min(max(b, lo), hi) for r in refs for b in r.support()], mean})
    for v, ref in zip(variances, refs, strict=True):
        dist = Distribution(kind, mean, v, lower)
        total = sum(
            integrate.quad(
                lambda t, d=dist: (prop.weights(d, t) * prop.pdf(t)).item(), a, b, limit=200
            )[0]
            for a, b in zip(breaks[:-1], breaks[1:], strict=True)
        )
        assert total == pytest.approx(1.0, abs=1e-9)
        w = prop.weights(dist, x)
        assert np.all(w[(x < lo) | (x > hi)] == 0.0)
        p_j = ref.cdf(hi) - ref.cdf(lo)
        assert np.all(w <= norm / p_j * (1 + 1e-12))
        if kind == "uniform" and v == variances[0]:
            assert np.all(w[np.abs(x - mean) > math.sqrt(3 * v) + 1e-12] == 0.0)
    with pytest.raises(ValueError, match="point mass"):
        prop.weights(Distribution(kind, mean, 0.0, lower), x)
    with pytest.raises(ValueError, match="positive"):
        VerificationProposal(kind, mean, [0.0], lower, lo, hi)


def test_disagreements_rules():
    pred = MapPrediction(
        lle=np.array([0.03, 0.03, -0.03, -0.03, -0.03, -0.03, -0.03, 0.02, -0.03]),
        motion=np.array(
            [
                CHAOTIC,
                CHAOTIC,
                PERIODIC,
                PERIODIC,
                PERIODIC,
                PERIODIC,
                PERIODIC,
                CHAOTIC,
                np.int64(UNCLASSIFIED),
            ]
        ),
        period=np.array([0, 0, 1, 1, 1, 1, 1, 0, 0]),
        chaotic=np.array([True, True, False, False, False, False, False, True, False]),
    )
    lle = np.array([0.09, -0.02, 0.02, -0.008, -0.0301, -0.008, -0.0299, np.nan, -0.0305])
    motion = np.array(
        [CHAOTIC, PERIODIC, CHAOTIC, PERIODIC, PERIODIC, PERIODIC, PERIODIC, FAILED, PERIODIC]
    )
    period = np.array([0, 1, 0, 6, 6, 1, 1, 0, 2])
    got = disagreements(pred, lle, motion, period, lle_tolerance=1e-3)
    want = [
        False,  # chaotic-chaotic: the LLE value never matters
        True,  # chaotic in the map, periodic here
        True,  # periodic in the map, chaotic here
        True,  # other class (period 6) and LLE off by 0.022
        False,  # other class, but the LLE agrees within the tolerance
        True,  # same class, LLE off by 0.022
        False,  # same class, LLE within the tolerance
        True,  # failed kernel point
        False,  # unclassified vs period-2, LLE within the tolerance
    ]
    np.testing.assert_array_equal(got, want)
    with pytest.raises(ValueError, match="shape"):
        disagreements(pred, lle[:3], motion[:3], period[:3], 1e-3)


HIDDEN_MU = 1.5
HIDDEN_SIGMAS = (0.012, 0.019, 0.025, 0.032, 0.042)
HIDDEN_GRID = np.linspace(1.3, 1.7, 33)  # spacing 0.0125
P6_WINDOW, P6_LLE = (1.4949, 1.4964), -0.008  # period-6, inside the cell (1.4875, 1.5)
CH_WINDOW, CH_LLE = (1.5030, 1.5045), 0.02  # chaotic, inside the cell (1.5, 1.5125)
BASE_LLE = -0.03  # period-1 everywhere else
N_VERIFY, N_SEEDS = 48, 400


def in_window(x, window):
    """(k,) bool: x in the closed interval `window`."""
    return (x >= window[0]) & (x <= window[1])


def hits_both_windows(x):
    return all(np.any(in_window(x, w)) for w in (P6_WINDOW, CH_WINDOW))


def hidden_points(b):
    """(lle, motion, period) of the system with two windows narrower than a grid cell."""
    b = np.atleast_1d(np.asarray(b, dtype=float))
    in6, inc = in_window(b, P6_WINDOW), in_window(b, CH_WINDOW)
    lle = np.select([in6, inc], [P6_LLE, CH_LLE], BASE_LLE)
    return lle, np.where(inc, CHAOTIC, PERIODIC), np.select([in6, inc], [6, 0], 1)


def hidden_exact(dist):
    """(R %, E, STD) of the true piecewise-constant LLE, B restricted to the map range."""
    z = dist.mass_between(HIDDEN_GRID[0], HIDDEN_GRID[-1])
    p6, pc = dist.mass_between(*P6_WINDOW) / z, dist.mass_between(*CH_WINDOW) / z
    probs, levels = np.array([1 - p6 - pc, p6, pc]), np.array([BASE_LLE, P6_LLE, CH_LLE])
    e = float(probs @ levels)
    return 100 * pc, e, math.sqrt(probs @ (levels - e) ** 2)


def hidden_proposal():
    variances = [0.0] + [s * s for s in HIDDEN_SIGMAS]  # the σ = 0 column needs no draws
    return VerificationProposal(
        "normal", HIDDEN_MU, variances, None, HIDDEN_GRID[0], HIDDEN_GRID[-1]
    )


HIDDEN_DISTS = [Distribution("normal", HIDDEN_MU, s * s) for s in HIDDEN_SIGMAS]


@pytest.fixture(scope="module")
def hidden_runs():
    """Control-variate statistics of every cell for N_SEEDS independent verification batches."""
    grid_map = LLEMap(HIDDEN_GRID, *hidden_points(HIDDEN_GRID))
    prop = hidden_proposal()
    draws, runs = [], []
    for seed in range(N_SEEDS):
        x = prop.stratified_sample(np.random.default_rng(seed), N_VERIFY)
        lle, motion, _ = hidden_points(x)
        draws.append(x)
        runs.append(
            [
                control_variate_statistics(grid_map, d, prop, x, lle, is_chaotic(motion))
                for d in HIDDEN_DISTS
            ]
        )
    return grid_map, prop, draws, runs


def test_hidden_windows_are_invisible_to_the_grid_map(hidden_runs):
    """(a) Both windows sit inside one grid cell whose ends have the same class: the map sees
    constant period-1 motion, and quadrature reports R = 0 %, STD = 0 with no warning."""
    grid_map = hidden_runs[0]
    for lo, hi in (P6_WINDOW, CH_WINDOW):
        i = np.searchsorted(HIDDEN_GRID, lo)
        assert HIDDEN_GRID[i - 1] < lo < hi < HIDDEN_GRID[i]
    assert refine_candidates(grid_map, 1e-9).size == 0 and chaotic_intervals(grid_map) == []
    for dist in HIDDEN_DISTS:
        r, e, std = hidden_exact(dist)
        out = quadrature_statistics(grid_map, dist)
        assert out["chaotic_index"] == 0.0 and out["lle_std"] == 0.0
        assert out["lle_mean"] == pytest.approx(BASE_LLE, abs=1e-15)
        assert r > 1.0 and std > 0.006 and e - BASE_LLE > 1e-3  # σ = 0.012: 4.7 %, 0.0114
    # the period-6 window alone, σ = 0.012: STD 0.0046 where the map says 0
    p6 = HIDDEN_DISTS[0].mass_between(*P6_WINDOW)
    assert (P6_LLE - BASE_LLE) * math.sqrt(p6 * (1 - p6)) == pytest.approx(0.0046, abs=1e-4)


def _miss_probability(edges, window):
    """P(no stratified draw in the window): Π over strata of (1 - covered fraction)."""
    lo, hi = window
    cover = np.clip(np.minimum(edges[1:], hi) - np.maximum(edges[:-1], lo), 0, None)
    return float(np.prod(1.0 - cover / np.diff(edges)))


def test_stratified_draws_find_the_hidden_windows(hidden_runs):
    """(b) 48 draws: strata of 0.00118 near μ, below the window width 0.0015, but a window
    between one and two strata wide can straddle an edge and be missed; the misses follow
    Π (1 - covered fraction): P = 0.089 and 0.043, measured 19 and 8 of 200 seeds.
    80 draws: strata <= half the window width, so each window holds a whole stratum: 200 of 200.
    """
    grid_map, prop, draws, _ = hidden_runs
    edges = prop.ppf(np.arange(N_VERIFY + 1) / N_VERIFY)
    for window in (P6_WINDOW, CH_WINDOW):
        near = (edges[1:] > window[0] - 0.002) & (edges[:-1] < window[1] + 0.002)
        assert np.all(np.diff(edges)[near] < window[1] - window[0])
        p_miss = _miss_probability(edges, window)
        misses = sum(not np.any(in_window(x, window)) for x in draws[:200])
        assert 0.0 < p_miss < 0.2
        assert abs(misses - 200 * p_miss) <= 4 * math.sqrt(200 * p_miss * (1 - p_miss)) + 1
    k = 80
    edges = prop.ppf(np.arange(k + 1) / k)
    for seed in range(200):
        x = prop.stratified_sample(np.random.default_rng(10_000 + seed), k)
        flagged = disagreements(grid_map.predict(x), *hidden_points(x), lle_tolerance=1e-3)
        for window in (P6_WINDOW, CH_WINDOW):
            width = np.diff(edges)[(edges[1:] > window[0]) & (edges[:-1] < window[1])]
            assert np.all(width <= 0.5 * (window[1] - window[0]))
            assert np.any(in_window(x, window) & flagged), (seed, window)
        assert not np.any(flagged & ~in_window(x, (P6_WINDOW[0], CH_WINDOW[1])))


def test_control_variate_is_unbiased_and_covers(hidden_runs):
    """(c) Over 400 seeds: mean estimate within 3 standard errors of the exact value (R, E
    and STD, whose estimator is only asymptotically unbiased); 95 % intervals cover the exact
    R, E (and STD) in >= 88 % of the seeds where the correction is not degenerate (zero
    width). Measured, every σ: coverage R 100 %, E 98.5 %, STD 96.0 % of 382 / 398 / 398."""
    runs = hidden_runs[3]
    for j, dist in enumerate(HIDDEN_DISTS):
        exact = dict(zip(("chaotic_index", "lle_mean", "lle_std"), hidden_exact(dist), strict=True))
        for key, value in exact.items():
            est = np.array([run[j][key] for run in runs])
            se = est.std(ddof=1) / math.sqrt(est.size)
            assert abs(est.mean() - value) <= 3 * se, (dist, key, est.mean(), value, se)
            ci = np.array([run[j][key + "_ci"] for run in runs])
            live = ci[:, 1] > ci[:, 0]
            assert live.mean() > 0.9
            cover = np.mean((ci[live, 0] <= value) & (value <= ci[live, 1]))
            assert cover >= 0.88, (dist, key, cover)
        out = runs[0][j]
        assert out["map_chaotic_index"] == 0.0 and out["map_lle_std"] == 0.0
        assert out["n_draws"] == N_VERIFY and 0.5 * N_VERIFY < out["ess"] <= N_VERIFY
        assert out["n_disagree"] == sum(
            np.count_nonzero(in_window(hidden_runs[2][0], w)) for w in (P6_WINDOW, CH_WINDOW)
        )


def test_map_with_the_disagreeing_draws_and_bisection_is_exact(hidden_runs):
    """(d) Add the disagreeing draws of one batch and bisect the new class boundaries to 2e-5:
    quadrature is then within 1e-4 of the exact E and STD (and 0.05 points in R)."""
    grid_map, prop, draws, _ = hidden_runs
    x = next(x for x in draws if hits_both_windows(x))
    flagged = disagreements(grid_map.predict(x), *hidden_points(x), lle_tolerance=1e-3)
    m = grid_map.merged(x[flagged], *hidden_points(x[flagged]))
    added = 0
    while (new := refine_candidates(m, 2e-5)).size:
        m = m.merged(new, *hidden_points(new))
        added += new.size
    assert added <= 50  # "a few": 34 here, about 9 bisections per window edge
    for dist in HIDDEN_DISTS:
        r, e, std = hidden_exact(dist)
        out = quadrature_statistics(m, dist)
        assert out["lle_mean"] == pytest.approx(e, abs=1e-4)
        assert out["lle_std"] == pytest.approx(std, abs=1e-4)
        assert out["chaotic_index"] == pytest.approx(r, abs=0.05)


@pytest.mark.parametrize("valid_lower", [None, 1.46])
def test_control_variate_with_an_exact_map_returns_the_map(valid_lower):
    """No disagreement: the estimates are the map's under B restricted to [lo, hi] (here
    also cut by a valid range starting at 1.46), with zero-width intervals."""
    values = np.linspace(1.3, 1.7, 33)
    m = LLEMap(values, -0.03 + 0.1 * (values - 1.5), np.ones(33, int), np.ones(33, int))
    lo = values[0] if valid_lower is None else valid_lower
    prop = VerificationProposal(
        "normal", HIDDEN_MU, [s * s for s in HIDDEN_SIGMAS], None, lo, values[-1]
    )
    x = prop.stratified_sample(np.random.default_rng(0), N_VERIFY)
    for dist in HIDDEN_DISTS:
        out = control_variate_statistics(m, dist, prop, x, m.predict(x).lle, np.zeros(48, bool))
        ref = quadrature_statistics(m, dist, valid=(valid_lower, None))
        assert out["chaotic_index"] == 0.0 and out["chaotic_index_ci"] == (0.0, 0.0)
        assert out["lle_mean"] == ref["lle_mean"] == out["map_lle_mean"]
        assert out["lle_mean_ci"] == (ref["lle_mean"], ref["lle_mean"])
        assert out["lle_std"] == pytest.approx(ref["lle_std"], rel=1e-12)
        assert out["n_disagree"] == 0
        if valid_lower is not None and dist is HIDDEN_DISTS[-1]:  # the cut 0.95 σ below μ
            assert out["lle_mean"] > quadrature_statistics(m, dist)["lle_mean"] + 1e-3
    with pytest.raises(ValueError, match="k >= 2"):
        control_variate_statistics(m, HIDDEN_DISTS[0], prop, x[:1], [0.0], [False])


def test_control_variate_intervals_by_hand():
    """Estimates and intervals of a small batch against the formulas written out: the
    variance's standard error from the gradient of V_map + M2 - M1² and the covariance
    matrix of the corrections (M1 = mean(w Δf), M2 = mean(w Δ(f - E_map)²))."""
    grid_map, prop = LLEMap(HIDDEN_GRID, *hidden_points(HIDDEN_GRID)), hidden_proposal()
    x = prop.stratified_sample(np.random.default_rng(3), 6)
    f_map = grid_map.predict(x).lle
    y = f_map + np.array([0.0, 0.01, 0.0, -0.005, 0.05, 0.0])
    flags = np.array([False, False, False, False, True, False])
    z = stats.norm.ppf(0.95)
    for dist in HIDDEN_DISTS[:2]:
        out = control_variate_statistics(grid_map, dist, prop, x, y, flags, confidence=0.9)
        w = prop.weights(dist, x)
        c = BASE_LLE  # E_map; STD_map = 0, R_map = 0
        d_r, d_1, d_2 = w * flags, w * (y - f_map), w * ((y - c) ** 2 - (f_map - c) ** 2)
        m1, m2 = d_1.mean(), d_2.mean()
        var = m2 - m1**2
        grad = np.array([-2 * m1, 1.0])
        se_v = math.sqrt(grad @ np.cov(np.vstack([d_1, d_2])) @ grad / 6)
        se_e, se_r = d_1.std(ddof=1) / math.sqrt(6), d_r.std(ddof=1) / math.sqrt(6)
        assert out["lle_mean"] == pytest.approx(c + m1, rel=1e-13)
        assert out["lle_std"] == pytest.approx(math.sqrt(var), rel=1e-12)
        assert out["chaotic_index"] == pytest.approx(100 * d_r.mean(), rel=1e-13)
        assert out["lle_mean_ci"] == pytest.approx((c + m1 - z * se_e, c + m1 + z * se_e))
        want = (math.sqrt(max(var - z * se_v, 0.0)), math.sqrt(var + z * se_v))
        assert out["lle_std_ci"] == pytest.approx(want, rel=1e-10)
        r_lo, r_hi = max(d_r.mean() - z * se_r, 0.0), d_r.mean() + z * se_r
        assert out["chaotic_index_ci"] == pytest.approx((100 * r_lo, 100 * r_hi), rel=1e-12)
        assert out["ess"] == pytest.approx(w.sum() ** 2 / (w * w).sum(), rel=1e-13)
        assert out["n_disagree"] == 3
