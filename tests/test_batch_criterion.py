"""The batch criterion of the critical variance (gearsweep.analysis.batch) on synthetic LLE
maps whose σc has a closed form: quadrature to 1e-6 relative, the Monte Carlo c-quantile's
order-statistics interval covering it as often as its confidence says."""

from __future__ import annotations

import numpy as np
import pytest
from scipy import special, stats

from gearsweep.analysis import batch
from gearsweep.analysis import stochastic as sto
from gearsweep.analysis.classify import CHAOTIC

MU, EDGE, DELTA, N, C = 1.5, 1.8, 1e-7, 300, 0.5


def _map(chaotic_from: list[tuple[float, float]], lo=0.0, hi=1000.0) -> sto.LLEMap:
    """A map on [lo, hi] that is chaotic exactly on the given (a, b) runs: a non-chaotic
    point at a - δ and a chaotic one at a + δ (the edge, their midpoint, is a), likewise at b."""
    pts = {lo: False, hi: False}
    for a, b in chaotic_from:
        pts.update({a - DELTA: False, a + DELTA: True, b - DELTA: True})
        if b < hi:
            pts[b + DELTA] = False
        else:
            pts[hi] = True
    x = np.array(sorted(pts))
    flag = np.array([pts[v] for v in x])
    motion = np.where(flag, CHAOTIC, 1)
    return sto.LLEMap(x, np.where(flag, 0.1, -0.05), motion, np.where(flag, 0, 1))


def _closed_form_sigma(mu=MU, edge=EDGE) -> float:
    r_star = 1.0 - (1.0 - C) ** (1.0 / N)
    return (edge - mu) / -float(special.ndtri(r_star))


def test_batch_level_and_probability_are_inverse():
    r = batch.batch_level(C, N)
    assert batch.batch_probability(r, N) == pytest.approx(C, rel=1e-14)
    assert batch.batch_level(0.95, 1) == pytest.approx(0.95, rel=1e-14)
    # tiny levels keep their digits: 1 - (1 - c)^(1/N) for N = 1e9
    assert batch.batch_level(0.5, 10**9) == pytest.approx(np.log(2) / 1e9, rel=1e-6)


def test_quadrature_sigma_matches_the_closed_form():
    """One chaotic interval [EDGE, ∞) (on the map: up to 1000): R(σ) = Φ((μ - EDGE)/σ), so
    R = r* at σc = (EDGE - μ) / z* with z* = Φ⁻¹(1 - r*)."""
    m = _map([(EDGE, 1000.0)])
    level = batch.batch_level(C, N)
    sigma, (s_lo, s_hi) = batch.critical_sigma_batch_quadrature(
        m, sto.chaotic_intervals(m), "normal", MU, level, None, sigma_max=2.0
    )
    exact = _closed_form_sigma()
    assert sigma == pytest.approx(exact, rel=1e-6)
    z_star = -float(special.ndtri(level))
    # the interval: the chaotic edge anywhere between its two map points (EDGE ± δ)
    assert s_lo == pytest.approx((EDGE - DELTA - MU) / z_star, rel=1e-6)
    assert s_hi == pytest.approx((EDGE + DELTA - MU) / z_star, rel=1e-6)
    assert s_lo < sigma < s_hi


def test_monte_carlo_quantile_interval_covers_the_closed_form():
    """K = 20 batches of N = 300: the first-chaotic σ of batch k is (EDGE - μ) / max z, whose
    c-quantile is the closed form. Over 400 independent studies the order-statistics interval
    [X(6), X(15)] contains it with probability P(6 <= Bin(20, 0.5) <= 14) = 0.9586; the
    observed share must lie within 4 binomial standard errors of that."""
    m = _map([(EDGE, 1000.0)])
    iv = sto.chaotic_intervals(m)
    exact = _closed_form_sigma()
    j, l = batch.order_statistic_ranks(20, C, 0.95)
    assert (j, l) == (6, 15)
    expected = stats.binom.cdf(l - 1, 20, C) - stats.binom.cdf(j - 1, 20, C)
    covered, in_band, studies = 0, 0, 400
    root = np.random.SeedSequence(2026)
    for seq in root.spawn(studies):
        u = batch.replicate_uniforms(seq, 20, N)
        est = batch.batch_replicates(iv, "normal", MU, u, 0.0, (0.0, 1000.0), C, 0.95)
        # a stable interval then solid chaos: every batch stays chaotic once it is
        first = (EDGE - MU) / batch.special.ndtri(u).max(axis=1)
        assert np.allclose(np.sort(est.first_chaotic), np.sort(first), rtol=1e-12)
        assert est.sigma == pytest.approx(np.sort(first)[9], rel=1e-12)  # ⌈0.5·20⌉-th
        assert est.interval == pytest.approx((np.sort(first)[j - 1], np.sort(first)[l - 1]))
        covered += est.interval[0] <= exact <= est.interval[1]
        in_band += est.band[0] <= exact <= est.band[1]
    se = np.sqrt(expected * (1 - expected) / studies)
    assert abs(covered / studies - expected) < 4 * se, covered / studies
    # the band is [X(2), X(18)]: it misses the median with probability 2·P(Bin <= 1) = 4e-5
    assert in_band == studies


def test_narrow_window_before_the_band_first_chaotic_is_not_the_criterion():
    """A chaotic window 1e-5 wide at 1.70 before solid chaos from 1.80 (as d3 = 1 has at
    b ≈ 1.7343): the largest draw of a batch enters the window and leaves it again. The
    batches' first-chaotic σ lies far below σc, while the estimate of P_N(σ) >= c (a batch
    chaotic *at* σ) agrees with the quadrature: σc inside the 10-90 % band."""
    m = _map([(1.70, 1.70001), (EDGE, 1000.0)])
    iv = sto.chaotic_intervals(m)
    level = batch.batch_level(C, N)
    q_sigma, _ = batch.critical_sigma_batch_quadrature(m, iv, "normal", MU, level, None, 2.0)
    u = batch.replicate_uniforms(np.random.SeedSequence(5), 20, N)
    est = batch.batch_replicates(iv, "normal", MU, u, 0.0, (0.0, 1000.0), C, 0.95)
    assert est.band[0] <= q_sigma <= est.band[1]
    assert np.nanmedian(est.first_chaotic) < min(est.band[0], 0.8 * q_sigma)
    # the window alone barely moves σc: within 1 % of the solid-chaos closed form
    assert q_sigma == pytest.approx(_closed_form_sigma(), rel=1e-2)


def test_chaotic_mean_and_unreachable_chaos():
    m = _map([(EDGE, 1000.0)])
    iv = sto.chaotic_intervals(m)
    u = batch.replicate_uniforms(np.random.SeedSequence(1), 20, N)
    est = batch.batch_replicates(iv, "normal", 2.0, u, 0.0, (0.0, 1000.0), C, 0.95)
    assert est.sigma == 0.0 and est.band == (0.0, 0.0)
    # the lower draws leave the valid range (b >= 0) long before the upper ones reach 1.8
    est = batch.batch_replicates(iv, "normal", 0.2, u, 0.0, (0.0, 1000.0), C, 0.95)
    assert np.isnan(est.sigma) and est.sigma_max == pytest.approx(0.2 / -special.ndtri(u).min())


def test_uniform_and_truncated_normal_agree_with_their_quadrature():
    """The other two families on the same map: the quadrature root inside the band, and for
    the truncated normal (scanned paths) the same first-chaotic σ as the closed form of its
    upper draws."""
    m = _map([(EDGE, 1000.0)])
    iv = sto.chaotic_intervals(m)
    level = batch.batch_level(C, N)
    u = batch.replicate_uniforms(np.random.SeedSequence(3), 20, N)
    for kind in ("uniform", "truncated_normal"):
        q_sigma, _ = batch.critical_sigma_batch_quadrature(m, iv, kind, MU, level, 0.0, 0.4)
        est = batch.batch_replicates(iv, kind, MU, u, 0.0, (0.0, 1000.0), C, 0.95)
        assert est.band[0] <= q_sigma <= est.band[1], kind
    # uniform: b = μ + √3 σ (2u - 1) reaches EDGE at σ = (EDGE - μ) / (√3 (2 max u - 1))
    est = batch.batch_replicates(iv, "uniform", MU, u, 0.0, (0.0, 1000.0), C, 0.95)
    first = (EDGE - MU) / (np.sqrt(3.0) * (2.0 * u.max(axis=1) - 1.0))
    assert np.allclose(est.first_chaotic, first, rtol=1e-12)


def test_decisive_draws_lie_in_the_chaotic_set():
    m = _map([(EDGE, 1000.0)])
    iv = sto.chaotic_intervals(m)
    u = batch.replicate_uniforms(np.random.SeedSequence(4), 20, N)
    est = batch.batch_replicates(iv, "normal", MU, u, 0.0, (0.0, 1000.0), C, 0.95)
    d = batch.decisive_draws(iv, "normal", MU, u, 0.0, est.sigma * 1.0000001)
    assert d.size >= 10 and np.all(m.predict(d).chaotic)
