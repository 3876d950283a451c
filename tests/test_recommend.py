"""Tolerance design (``gearsweep recommend``): R(μ, σ) of chaotic intervals, admissible means,
stable intervals of a sweep line, and the tables of real stores, against exact answers."""

from __future__ import annotations

import csv
import io
import math

import numpy as np
import pytest
from scipy import optimize
from scipy.special import ndtr
from store_builders import stochastic_record, synthetic_line, write_store

from gearsweep.analysis import stochastic as sto
from gearsweep.analysis.classify import CHAOTIC, FAILED, PERIODIC, QUASI_PERIODIC
from gearsweep.analysis.tolerance import (
    admissible_means,
    chaotic_index_at,
    nearest_edge_distance,
    stable_intervals,
)
from gearsweep.recommend import format_tables, recommend_tables
from gearsweep.store import open_store


def exact_r(intervals, mu: float, sigma: float) -> float:
    """R in percent of B ~ N(μ, σ²): Σ Φ((b - μ)/σ) - Φ((a - μ)/σ), written as
    Φ((μ - a)/σ) - Φ((μ - b)/σ) above the mean (the upper tail keeps its digits)."""

    def mass(a: float, b: float) -> float:
        za, zb = (a - mu) / sigma, (b - mu) / sigma
        return ndtr(-za) - ndtr(-zb) if za > 0 else ndtr(zb) - ndtr(za)

    return 100.0 * sum(mass(a, b) for a, b in intervals)


def root(intervals, sigma: float, p: float, lo: float, hi: float) -> float:
    """The mean in [lo, hi] where the exact R equals p percent."""
    return optimize.brentq(
        lambda mu: exact_r(intervals, mu, sigma) - p, lo, hi, xtol=1e-14, rtol=1e-15
    )


# ------------------------------------------------------------------------------ R(μ, σ)


@pytest.mark.parametrize("mu", [0.5, 0.9, 0.95, 1.0, 1.07, 1.4])
def test_chaotic_index_single_interval_is_the_normal_probability(mu):
    a, b, sigma = 0.96, 1.05, 0.03
    got = chaotic_index_at([(a, b)], "normal", mu, sigma)
    assert got == pytest.approx(exact_r([(a, b)], mu, sigma), rel=1e-12, abs=1e-300)


def _map() -> sto.LLEMap:
    """A map on [0.1, 2.0] with chaos on two runs of points (and one at the first point)."""
    v = np.linspace(0.1, 2.0, 191)
    k = np.arange(v.size)  # v = 0.1 + 0.01 k
    chaotic = ((k >= 81) & (k <= 94)) | ((k >= 121) & (k <= 125)) | (k == 0)
    motion = np.where(chaotic, CHAOTIC, PERIODIC)
    return sto.LLEMap(v, np.where(chaotic, 0.02, -0.03), motion, np.where(chaotic, 0, 1))


@pytest.mark.parametrize(
    ("kind", "mu", "var"),
    [
        ("normal", 1.0, 0.01),
        ("normal", 0.3, 0.04),
        ("normal", 1.2, 0.0),
        ("normal", 0.1, 0.0),
        ("truncated_normal", 0.2, 0.09),
        ("truncated_normal", 1.3, 1e-4),
        ("uniform", 1.25, 0.003),
        ("uniform", 1.0, 0.0),
    ],
)
def test_chaotic_index_matches_the_quadrature(kind, mu, var):
    """Same R as quadrature_statistics: restricted to the map range within the valid range."""
    m, valid = _map(), (0.0, None)
    dist = sto.Distribution(kind, mu, var, 0.0)
    want = sto.quadrature_statistics(m, dist, valid=valid)["chaotic_index"]
    got = chaotic_index_at(
        sto.chaotic_intervals(m),
        kind,
        mu,
        math.sqrt(var),
        lower=0.0,
        valid=valid,
        map_range=(m.values[0], m.values[-1]),
    )
    assert got == pytest.approx(want, rel=1e-13, abs=1e-13)


# ------------------------------------------------------------------------------ admissible means


def test_admissible_edges_of_one_interval_solve_the_normal_equation():
    a, b, sigma, p = 0.9675, 1.0475, 0.02, 1.0
    got = admissible_means([(a, b)], "normal", sigma, p, 0.0, 2.0, tolerance=1e-11)
    assert len(got) == 2
    (s0, t0, w0), (s1, t1, w1) = got
    assert s0 == 0.0 and t1 == 2.0
    assert t0 == pytest.approx(root([(a, b)], sigma, p, 0.5, a), abs=1e-8)
    assert s1 == pytest.approx(root([(a, b)], sigma, p, b, 1.5), abs=1e-8)
    # the ends are on the admissible side, and R peaks there
    assert exact_r([(a, b)], t0, sigma) <= p and exact_r([(a, b)], s1, sigma) <= p
    assert w0 == pytest.approx(p, abs=1e-6) and w1 == pytest.approx(p, abs=1e-6)
    assert w0 <= p + 1e-12
    # the lower edge is z σ below a, z the (1 - P) normal quantile (b's tail is negligible)
    assert (a - t0) / sigma == pytest.approx(2.3263478740, abs=1e-6)


def test_admissible_means_between_two_intervals():
    iv = [(0.9, 1.0), (1.1, 1.15)]
    sigma, p = 0.01, 0.5
    got = admissible_means(iv, "normal", sigma, p, 0.5, 1.5, tolerance=1e-11)
    assert len(got) == 3
    edges = [root(iv, sigma, p, 0.6, 0.9), root(iv, sigma, p, 1.0, 1.05)]
    edges += [root(iv, sigma, p, 1.05, 1.1), root(iv, sigma, p, 1.15, 1.4)]
    assert got[0][0] == 0.5 and got[2][1] == 1.5
    found = [got[0][1], got[1][0], got[1][1], got[2][0]]
    np.testing.assert_allclose(found, edges, atol=1e-8, rtol=0)
    # in the gap R dips to its minimum near the middle and rises to P at both ends
    mid = got[1]
    assert mid[2] == pytest.approx(p, abs=1e-6)
    assert exact_r(iv, 1.05, sigma) < p


def test_a_gap_too_narrow_for_the_spread_admits_no_mean():
    iv = [(0.9, 1.0), (1.02, 1.1)]
    got = admissible_means(iv, "normal", 0.02, 1.0, 0.5, 1.5, tolerance=1e-9)
    assert len(got) == 2
    assert got[0][1] < 0.9 and got[1][0] > 1.1


def test_no_admissible_mean_and_no_chaos():
    assert admissible_means([(0.0, 1.0)], "normal", 0.3, 1.0, 0.0, 1.0) == []
    assert admissible_means([], "uniform", 0.1, 0.0, 0.0, 1.0) == [(0.0, 1.0, 0.0)]


def test_sigma_zero_gives_the_deterministic_stable_intervals():
    """σ = 0: R is 0 or 100; the admissible means are the stable runs of the map out to the
    critical values (the midpoints to the chaotic points), as stable_intervals finds them."""
    m = _map()
    iv = sto.chaotic_intervals(m)
    lo, hi = float(m.values[0]), float(m.values[-1])
    got = admissible_means(iv, "normal", 0.0, 1.0, lo, hi)
    runs = stable_intervals(m.values, m.motion, m.period)
    want = [(r["critical_low"], min(r["critical_high"], hi), 0.0) for r in runs]
    assert len(got) == len(want) == 3
    np.testing.assert_allclose(got, want, rtol=0, atol=1e-15)
    # R = 0 inside every admissible interval, R = 100 inside every chaotic one
    for x in np.linspace(lo, hi, 401):
        r = chaotic_index_at(iv, "normal", x, 0.0, map_range=(lo, hi))
        in_chaos = any(a < x < b for a, b in iv)
        in_admissible = any(s < x < t for s, t, _ in got)
        assert not (in_chaos and in_admissible)
        if in_chaos or in_admissible:
            assert r == (100.0 if in_chaos else 0.0)
        else:  # an edge or an end; the map's first point is chaotic, and so is its R
            assert min(abs(x - e) for e in [*np.ravel(iv), lo, hi]) < 1e-12
            assert r == (100.0 if x == lo else 0.0)
    assert admissible_means(iv, "normal", 0.0, 100.0, lo, hi) == [(lo, hi, 100.0)]


def test_admissible_means_rejects_bad_input():
    with pytest.raises(ValueError, match="max_chaotic"):
        admissible_means([(0.4, 0.5)], "normal", 0.1, 101.0, 0.0, 1.0)
    with pytest.raises(ValueError, match="sigma"):
        admissible_means([(0.4, 0.5)], "normal", -0.1, 1.0, 0.0, 1.0)


def test_nearest_edge_distance():
    assert nearest_edge_distance(0.8, [(1.0, 1.2), (0.5, 0.7)]) == pytest.approx(0.1)
    assert nearest_edge_distance(0.8, []) == math.inf


# ------------------------------------------------------------------------------ sweep line


def test_stable_intervals_of_a_synthetic_line():
    v = np.round(np.linspace(0.0, 1.0, 11), 12)
    motion = np.array([PERIODIC] * 4 + [CHAOTIC] * 2 + [PERIODIC] * 2 + [FAILED])
    motion = np.concatenate([motion, [QUASI_PERIODIC, PERIODIC]])
    period = np.array([1, 1, 2, 2, 0, 0, 2, 2, 0, 0, 1])
    shuffle = np.random.default_rng(3).permutation(11)
    runs = stable_intervals(v[shuffle], motion[shuffle], period[shuffle])
    assert [(r["start"], r["stop"], r["points"]) for r in runs] == [
        (0.0, 0.3, 4),
        (0.6, 0.7, 2),
        (0.9, 1.0, 2),
    ]
    assert [r["motions"] for r in runs] == [
        ["period-1", "period-2"],
        ["period-2"],
        ["quasi-periodic", "period-1"],
    ]
    first, second, third = runs
    assert first["margin_low"] == math.inf and first["beyond_low"] == "grid end"
    assert first["critical_high"] == pytest.approx(0.35, abs=1e-15)
    assert first["margin_high"] == pytest.approx(0.05, abs=1e-15)
    assert first["beyond_high"] == "chaotic"
    assert second["margin_low"] == pytest.approx(0.05, abs=1e-15)
    assert (second["beyond_low"], second["beyond_high"]) == ("chaotic", "failed")
    assert third["margin_high"] == math.inf and third["beyond_high"] == "grid end"


def test_stable_intervals_treat_rows_not_computed_as_a_boundary():
    runs = stable_intervals([0.0, 0.1, 0.2], [PERIODIC, -1, PERIODIC], [1, 0, 1])
    assert [r["beyond_high"] for r in runs] == ["not computed", "grid end"]
    assert stable_intervals([0.0, 0.1], [CHAOTIC, FAILED], [0, 0]) == []


# ------------------------------------------------------------------------------ stores


def _rows(text: str) -> list[list[str]]:
    return list(csv.reader(io.StringIO(text)))


def test_recommend_a_stochastic_store(tmp_path):
    path = write_store(tmp_path / "sto.h5", stochastic=stochastic_record("quadrature"))
    sigma, p = 0.02, 1.0
    with open_store(path) as reader:
        tables = recommend_tables(reader, sigma, p)
    assert [t.name for t in tables] == ["admissible_means", "critical_variance"]
    md = format_tables(tables)
    # the map's chaotic points are 0.970 ... 1.045 (step 0.005): edges at the midpoints
    iv = [(0.9675, 1.0475)]
    low, high = root(iv, sigma, p, 0.7, 0.9675), root(iv, sigma, p, 1.0475, 1.3)
    assert f"| 0.02 | 0.6 | {low:.6g} |" in md
    assert f"| 0.02 | {high:.6g} | 1.4 |" in md
    assert "| 2.326 |" in md  # the margin in σ: the 99 % normal quantile
    title = md.splitlines()[0]
    assert title.startswith("### Admissible means of backlash b: R <= 1% of a normal batch")
    assert "LLE map" in title and "(0.9675, 1.0475]" in title
    assert "critical values 0.96815, 1.04584" in title
    assert md.splitlines()[3].startswith("|---|")
    rows = _rows(format_tables(tables[:1], as_csv=True))
    assert rows[0][:3] == ["σ", "μ from (b)", "μ to (b)"] and len(rows) == 3
    assert float(rows[1][2]) == pytest.approx(low, abs=1e-6)
    assert float(rows[1][8]) == pytest.approx(0.9675 - low, rel=1e-3)


def test_recommend_uses_the_stores_critical_variance_definition(tmp_path):
    """Without --max-chaotic the accepted R is the batch criterion's r* = 1 − (1 − c)^(1/N)
    (c = 0.5, N = 200 in the store), and the critical-variance table follows."""
    rec = stochastic_record("quadrature")
    path = write_store(tmp_path / "sto.h5", stochastic=rec)
    sigma = 0.02
    with open_store(path) as reader:
        tables = recommend_tables(reader, sigma, None)
    r_star = 100.0 * (1.0 - 0.5 ** (1.0 / 200))
    title = tables[0].title
    assert f"R <= {r_star:.4g}%" in title and "batch of N = 200 pairs" in title
    iv = [(0.9675, 1.0475)]
    low = root(iv, sigma, r_star, 0.7, 0.9675)
    assert float(tables[0].rows[0][2]) == pytest.approx(low, abs=1e-6)
    assert tables[1].name == "critical_variance" and "c = 0.5" in tables[1].title
    assert len(tables[1].rows) == rec.mean.size


def test_recommend_every_sigma_of_the_grid_and_none_rows(tmp_path):
    rec = stochastic_record("quadrature")
    path = write_store(tmp_path / "sto.h5", stochastic=rec)
    with open_store(path) as reader:
        table, _ = recommend_tables(reader, None, 1.0)
        wide, _ = recommend_tables(reader, 0.5, 1.0)
    sigmas = {f"{math.sqrt(v):.4g}" for v in rec.variance}
    assert {row[0] for row in table.rows} == sigmas
    deterministic = [row for row in table.rows if row[0] == "0"]
    assert [row[1:3] for row in deterministic] == [["0.6", "0.9675"], ["1.0475", "1.4"]]
    assert wide.rows == [["0.5", "none: no mean keeps R <= 1% at σ = 0.5"] + [""] * 7]


def test_recommend_sweep_lines(tmp_path):
    values = np.linspace(0.5, 1.5, 41)  # step 0.025: chaos 0.875 ... 1.1, failed 1.25
    line = synthetic_line("forward", values, chaos=(15, 25), failed=(30,))
    path = write_store(tmp_path / "lines.h5", lines=[line])
    with open_store(path) as reader:
        tables = recommend_tables(reader, None, 1.0)
    assert [t.name for t in tables] == ["stable_intervals"]
    rows = _rows(format_tables(tables, as_csv=True))[1:]
    assert [r[:5] for r in rows] == [
        ["forward", "0.5", "0.85", "0.35", "15"],
        ["forward", "1.125", "1.225", "0.1", "5"],
        ["forward", "1.275", "1.5", "0.225", "10"],
    ]
    assert [r[6:] for r in rows] == [
        ["inf", "grid end", "0.0125", "chaotic"],
        ["0.0125", "chaotic", "0.0125", "failed"],
        ["0.0125", "failed", "inf", "grid end"],
    ]
    assert rows[0][5] == "period-1" and rows[1][5] == "period-2"


def test_recommend_a_store_with_both_parts(tmp_path):
    line = synthetic_line("forward", np.linspace(0.5, 1.5, 41))
    path = write_store(tmp_path / "both.h5", lines=[line], stochastic=stochastic_record())
    with open_store(path) as reader:
        tables = recommend_tables(reader, 0.03, 2.0)
    text = format_tables(tables, as_csv=True)
    assert [t.name for t in tables] == ["admissible_means", "critical_variance", "stable_intervals"]
    assert text.startswith("# admissible_means\nσ,")
    assert "\n\n# stable_intervals\nline," in text
    md = format_tables(tables)
    assert md.count("### ") == 3


def test_recommend_a_store_with_neither_part(tmp_path):
    path = write_store(tmp_path / "empty.h5")
    with open_store(path) as reader, pytest.raises(ValueError) as err:
        recommend_tables(reader, None, 1.0)
    assert "no stochastic study" in str(err.value) and "no sweep lines" in str(err.value)


def test_recommend_rejects_bad_options(tmp_path):
    path = write_store(tmp_path / "sto.h5", stochastic=stochastic_record("quadrature"))
    with open_store(path) as reader:
        with pytest.raises(ValueError, match="max-chaotic"):
            recommend_tables(reader, 0.01, -1.0)
        with pytest.raises(ValueError, match="sigma"):
            recommend_tables(reader, float("nan"), 1.0)
