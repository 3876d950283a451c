"""Stochastic study end to end with the real kernel (small): store layout, jobs independence,
critical values against the map, failed draws, Monte Carlo vs verified quadrature."""

from __future__ import annotations

import copy
import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gearsweep.analysis import stochastic as sto
from gearsweep.analysis.classify import is_chaotic
from gearsweep.config import load_study, resolve_study
from gearsweep.runner import run_study
from gearsweep.solvers import status as st
from gearsweep.store import open_store

ROOT = Path(__file__).resolve().parent.parent

# d3 = 1: periodic below b ≈ 1.70, chaotic band from b ≈ 1.80 (see configs/sbg_backlash_d3_1.yaml)
RAW = {
    "study": "stoch_small",
    "model": {"name": "sbg_mesh", "params": {"d3": 1.0}},
    "solver": {"steps_per_period": 64, "transient_periods": 40, "periods": 80},
    "stochastic": {
        "mean": [1.70, 1.75],
        "variance": [0.0, 0.0025],
        "samples": 24,
        "seed": 7,
        "method": "both",
        "critical_variance": {"means": [1.65, 1.72]},
        "quadrature": {
            "grid_points": 9,
            "range": [1.5, 2.0],
            "tolerance": 1e-3,
            "verification": {"draws": 12},
        },
    },
}


def study_with(**changes):
    raw = copy.deepcopy(RAW)
    for key, value in changes.items():
        raw["stochastic"][key] = value
    return resolve_study(raw)


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    d = tmp_path_factory.mktemp("stoch")
    study = resolve_study(RAW)
    a = run_study(study, d / "j1.h5", jobs=1, quiet=True)
    b = run_study(study, d / "j2.h5", jobs=2, quiet=True, auto_jobs=False)
    return a.store, b.store


def _record(path):
    with open_store(path) as r:
        return r.stochastic()


def _assert_records_equal(a, b) -> None:
    for name in ("monte_carlo", "quadrature", "lle_map", "curve"):
        x, y = getattr(a, name), getattr(b, name)
        for f in dataclasses.fields(x):
            np.testing.assert_array_equal(getattr(x, f.name), getattr(y, f.name), err_msg=f.name)
    np.testing.assert_array_equal(a.critical_values, b.critical_values)


def test_jobs_1_and_2_identical(stores):
    _assert_records_equal(*(_record(p) for p in stores))


def test_layout(stores):
    s = _record(stores[0])
    mc, q = s.monte_carlo, s.quadrature
    assert mc.chaotic_index.shape == (2, 2) and mc.chaotic_index_ci.shape == (2, 2, 2)
    assert mc.sample_values.shape == mc.sample_status.shape == (2, 2, 24)
    assert q.chaotic_index.shape == (2, 2) and q.lle_std_ci.shape == (2, 2, 2)
    assert s.curve.mean.shape == (2,) and s.method == "both" and s.primary_method == "monte_carlo"
    np.testing.assert_array_equal(mc.sample_values[0, 0], 1.70)  # σ² = 0: every draw at μ
    for rec in (mc, q):
        ci, r = rec.chaotic_index_ci, rec.chaotic_index
        assert np.all(ci[..., 0] <= r + 1e-9) and np.all(r <= ci[..., 1] + 1e-9)
    assert q.verification_values.size >= 2 * 12 and set(np.unique(q.verification_round)) <= {1, 2}
    assert s.kernel_calls == sum(s.calls_by_phase.values())


def test_critical_values_bracket_a_class_change(stores):
    """Each critical value separates map points of different class, within the tolerance."""
    m = _record(stores[0]).lle_map
    assert np.all(np.diff(m.values) > 0)
    cv = _record(stores[0]).critical_values
    assert cv.size >= 1
    key = list(zip(is_chaotic(m.motion), m.motion, m.period, strict=True))
    for c in cv:
        i = np.searchsorted(m.values, c)
        assert m.values[i] - m.values[i - 1] <= 1e-3 + 1e-12
        assert key[i] != key[i - 1]


def test_point_mass_cells_are_exact(stores):
    """σ² = 0: every method gives the kernel's own value at μ (the mean is a map point)."""
    s = _record(stores[0])
    m = s.lle_map
    for i, mu in enumerate(s.mean):
        k = int(np.flatnonzero(m.values == mu)[0])
        assert s.monte_carlo.lle_mean[i, 0] == pytest.approx(m.lle[k], rel=1e-13)
        assert s.quadrature.lle_mean[i, 0] == pytest.approx(m.lle[k], rel=1e-13)
        assert s.quadrature.lle_std[i, 0] == 0.0


def test_failed_draws_are_stored_counted_and_exit_1(tmp_path):
    """A normal of mean 0.05 and σ = 0.1 draws negative backlash: those draws get status
    OUT_OF_RANGE, are not integrated, are excluded from R, E, STD and make the run exit 1;
    the quadrature reports the probability they carry."""
    study = study_with(
        mean=[0.05],
        variance=[0.01],
        samples=40,
        method="both",
        critical_variance={"means": [0.05]},
        quadrature={"grid_points": 5, "tolerance": 1e-2, "verification": {"draws": 8}},
    )
    report = run_study(study, tmp_path / "f.h5", jobs=1, quiet=True)
    s = _record(report.store)
    mc = s.monte_carlo
    out = mc.sample_values[0, 0] < 0
    assert out.any() and np.all(mc.sample_status[0, 0][out] == st.OUT_OF_RANGE)
    assert np.all(np.isnan(mc.sample_lle[0, 0][out]))
    assert mc.n_valid[0, 0] == 40 - int(out.sum()) and s.failed_draws == int(out.sum())
    assert report.n_failed == int(out.sum()) and report.exit_code == 1
    assert s.quadrature.invalid_mass[0, 0] == pytest.approx(0.3085, abs=1e-3)  # P(B < 0)
    assert s.notes and "outside the valid range" in s.notes[0]


def test_truncated_normal_monte_carlo_runs(tmp_path):
    """The bracket of the Monte Carlo critical σ needs no closed form (it used to crash)."""
    study = study_with(distribution="truncated_normal", method="monte_carlo", samples=12)
    s = _record(run_study(study, tmp_path / "t.h5", jobs=1, quiet=True).store)
    assert s.monte_carlo.n_failed == 0 and np.all(s.monte_carlo.sample_values >= 0)
    assert s.monte_carlo.critical_variance.shape == (2,)


def _mc_interval(mc, i, j, key, confidence=0.99):
    valid = mc.sample_status[i, j] == st.OK
    chaotic = is_chaotic(mc.sample_motion[i, j])
    return sto.monte_carlo_statistics(mc.sample_lle[i, j], chaotic, valid, confidence)[key + "_ci"]


def test_verified_quadrature_within_the_monte_carlo_interval(tmp_path):
    """Every cell's verified quadrature E[LLE], STD[LLE] and R lie inside the Monte Carlo
    99 % interval of an independent batch of 300 draws (the must-show of the restructuring
    issue on a reduced grid: d3 = 1, means near the first chaotic window, 600 analysed
    periods). E and STD are compared to the resolution of a finite-time LLE, 1 / (analysed
    time) = 1 / (600 · 2π), below which two estimates of the same exponent are not
    distinguishable. (The kernel calls of both methods on the full configs are measured by
    `make bench`.)"""
    raw = copy.deepcopy(RAW)
    raw["solver"] = {"steps_per_period": 128, "transient_periods": 300, "periods": 600}
    raw["stochastic"] = {
        "mean": [1.55, 1.68],
        "variance": [0.0, 0.000361, 0.001764],
        "samples": 300,
        "seed": 11,
        "method": "both",
        "critical_variance": {"means": [1.55]},
        "quadrature": {"grid_points": 81, "range": [1.2, 2.0]},
    }
    s = _record(run_study(resolve_study(raw), tmp_path / "agree.h5", jobs=2, quiet=True).store)
    mc, q = s.monte_carlo, s.quadrature
    resolution = 1.0 / (600 * 2 * np.pi)
    for i in range(2):
        for j in range(3):
            lo, hi = _mc_interval(mc, i, j, "chaotic_index")
            assert lo - 1e-9 <= q.chaotic_index[i, j] <= hi + 1e-9, (i, j)
            for key in ("lle_mean", "lle_std"):
                lo, hi = _mc_interval(mc, i, j, key)
                assert lo - resolution <= getattr(q, key)[i, j] <= hi + resolution, (key, i, j)


@pytest.mark.parametrize("stop_after", [2, 6])
def test_interrupted_stochastic_part_resumes_to_the_same_record(
    tmp_path, monkeypatch, stores, stop_after
):
    """An interrupt inside the stochastic part (map, verification, Monte Carlo, σc) leaves the
    finished tasks in the journal; --resume replays them and ends with the same record."""
    import gearsweep.runner.interrupt as interrupt
    from gearsweep.runner.stochastic import StochasticDriver

    original = StochasticDriver.evaluate
    calls = [0]

    def evaluate(self, values, phase):
        out = original(self, values, phase)
        calls[0] += 1
        if calls[0] == stop_after:
            interrupt._handler(2, None)
        return out

    study = resolve_study(RAW)
    out = tmp_path / "r.h5"
    monkeypatch.setattr(StochasticDriver, "evaluate", evaluate)
    first = run_study(study, out, jobs=1, quiet=True)
    monkeypatch.undo()
    assert first.interrupted
    with open_store(out) as r:
        assert r.header().journal_records > 0 and r.stochastic() is None
    run_study(study, out, jobs=1, quiet=True, resume=True)
    _assert_records_equal(_record(stores[0]), _record(out))


def test_batch_criterion_quadrature_inside_the_monte_carlo_band(tmp_path):
    """configs/sbg_backlash_d3_1.yaml on a reduced setting (128 steps, 200 + 400 periods,
    two variances, a 9-mean curve): for every mean where both exist, the quadrature σc² of
    the batch criterion (N = 300, c = 0.5) lies inside the Monte Carlo 10–90 % band of its
    20 replicate batches; the order-statistics interval of the Monte Carlo c-quantile (0.959
    coverage each) holds the quadrature at most means. The first chaos above these means is
    a window 1e-5 wide at b ≈ 1.734, which a batch's largest draw enters and leaves again:
    the test is that the two methods agree all the same."""
    study = load_study(
        ROOT / "configs" / "sbg_backlash_d3_1.yaml",
        [
            "sweep=null",
            "points=null",
            "analysis.zero_one=false",
            "analysis.spectrum=null",
            "solver.steps_per_period=128",
            "solver.transient_periods=200",
            "solver.periods=400",
            "stochastic.variance=[0.0, 0.001764]",
            "stochastic.critical_variance.means={start: 1.0, stop: 1.72, num: 9}",
        ],
    )
    s = _record(run_study(study, tmp_path / "d31.h5", jobs=2, quiet=True).store)
    assert s.criterion == "batch_probability" and s.batch_size == 300 and s.replicates == 20
    pairs = [
        (
            s.quadrature.critical_variance,
            s.monte_carlo.critical_variance_band,
            s.monte_carlo.critical_variance_ci,
            s.monte_carlo.critical_variance,
        ),
        (
            s.curve.variance_quadrature,
            s.curve.variance_monte_carlo_band,
            s.curve.variance_monte_carlo_ci,
            s.curve.variance_monte_carlo,
        ),
    ]
    both, in_ci = 0, 0
    for quad, band, ci, mc in pairs:
        for k in range(quad.size):
            if not (np.isfinite(quad[k]) and np.isfinite(band[k]).all()):
                continue
            both += 1
            assert band[k, 0] <= quad[k] <= band[k, 1], (k, quad[k], band[k])
            assert ci[k, 0] <= mc[k] <= ci[k, 1]
            in_ci += ci[k, 0] <= quad[k] <= ci[k, 1]
    assert both >= 8, both  # most means reach chaos within the map
    # P(the 0.959 interval misses the quadrature at more than a third of the means) < 1e-3
    assert in_ci >= (2 * both) // 3, (in_ci, both)
    assert s.calls_by_phase["sigma_check"] > 0


def test_repeated_values_are_integrated_once_with_the_same_numbers():
    """The driver integrates a value that occurs several times once (σ² = 0 cells, repeated
    draws): the results at every occurrence equal those of the values computed alone, and the
    kernel calls counted are the distinct values."""
    from gearsweep.runner.pool import TaskPool
    from gearsweep.runner.stochastic import StochasticDriver
    from gearsweep.runner.tasks import evaluate

    study = resolve_study(RAW)
    values = np.array([1.72, 1.9, 1.72, 1.55, 1.9, 1.72])
    with TaskPool(1) as pool:
        driver = StochasticDriver(pool, study)
        ev = driver.evaluate(values, "test")
    assert driver.calls["test"] == 3
    alone = evaluate(study, study.stochastic.parameter, [1.72, 1.9, 1.55])
    index = [0, 1, 0, 2, 1, 0]
    for field in ("lle", "motion", "period", "status"):
        assert np.array_equal(getattr(ev, field), getattr(alone, field)[index]), field
    assert ev.chaotic[1] and not ev.chaotic[3]  # both kinds of motion among them


@pytest.mark.parametrize("start", ["fork", "spawn"])
def test_draws_run_ahead_on_two_jobs_with_the_same_numbers(start):
    """On two jobs the first verification round and the Monte Carlo draws run ahead on the
    worker while the parent bisects the map: some are taken from there, none is left unused,
    and the record is the one computed in-process; forked and spawned (loky) workers alike."""
    from gearsweep.runner.pool import TaskPool, fork_available
    from gearsweep.runner.stochastic import StochasticDriver

    if start == "fork" and not fork_available():
        pytest.skip("forked workers need Linux")
    study = resolve_study(RAW)
    with TaskPool(1) as pool:
        alone = StochasticDriver(pool, study).run()
    with TaskPool(2, start_method=start) as pool:
        ahead = StochasticDriver(pool, study).run()
        assert pool.taken_ahead > 0
        assert pool.left_ahead == 0
    _assert_records_equal(alone, ahead)
