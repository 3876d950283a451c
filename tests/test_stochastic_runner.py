"""Stochastic study end to end with the real kernel (small): store layout, jobs independence,
critical values against the deterministic map, Monte Carlo vs quadrature consistency."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from gearsweep.config import resolve_study
from gearsweep.runner import run_study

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
        "quadrature": {"grid_points": 9, "range": [1.5, 2.0], "tolerance": 1e-3},
    },
}


@pytest.fixture(scope="module")
def stores(tmp_path_factory):
    d = tmp_path_factory.mktemp("stoch")
    study = resolve_study(RAW)
    a = run_study(study, d / "j1.h5", jobs=1, quiet=True)
    b = run_study(study, d / "j2.h5", jobs=2, quiet=True, auto_jobs=False)
    return a.store, b.store


def _all(path):
    out = {}
    with h5py.File(path) as f:
        f["stochastic"].visititems(
            lambda name, obj: (
                out.__setitem__(name, obj[()]) if isinstance(obj, h5py.Dataset) else None
            )
        )
    return out


def test_jobs_1_and_2_identical(stores):
    a, b = (_all(p) for p in stores)
    assert a.keys() == b.keys()
    for k in a:
        np.testing.assert_array_equal(a[k], b[k], err_msg=k)


def test_layout(stores):
    with h5py.File(stores[0]) as f:
        g = f["stochastic"]
        assert g["chaotic_index"].shape == (2, 2)
        assert g["chaotic_index_ci"].shape == (2, 2, 2)
        assert g["samples/values"].shape == (2, 2, 24)
        assert g["samples/lle"].shape == (2, 2, 24)
        assert g["critical_variance"].shape == (2,)
        assert g["quadrature/chaotic_index"].shape == (2, 2)
        assert g["critical_curve/mean"].shape == (2,)
        assert g.attrs["method"] == "both" and g.attrs["primary_method"] == "monte_carlo"
        for name in ("mean", "variance", "chaotic_index", "lle_mean", "critical_values"):
            assert "units" in g[name].attrs and "description" in g[name].attrs
        # σ² = 0: every draw equals the mean
        np.testing.assert_array_equal(g["samples/values"][0, 0], 1.70)
        ci = g["chaotic_index_ci"][()]
        R = g["chaotic_index"][()]
        assert np.all(ci[..., 0] <= R) and np.all(R <= ci[..., 1])


def test_critical_values_bracket_a_class_change(stores):
    """Each critical value separates map points of different class, within the tolerance."""
    with h5py.File(stores[0]) as f:
        g = f["stochastic"]
        x, lle = g["map/values"][()], g["map/lle"][()]
        motion, period = g["map/motion"][()], g["map/period"][()]
        cv = g["critical_values"][()]
    assert np.all(np.diff(x) > 0) and cv.size >= 1
    key = list(zip(lle > 0, motion, period, strict=True))
    for c in cv:
        i = np.searchsorted(x, c)
        assert x[i] - x[i - 1] <= 1e-3 + 1e-12
        assert key[i] != key[i - 1]


def test_monte_carlo_agrees_with_quadrature_on_the_same_map(stores):
    """The quadrature R is the probability that a draw lands in the map's chaotic set; the
    Monte Carlo draws, classified by the kernel, must be consistent with it (99.9 % interval)."""
    from gearsweep.analysis.stochastic import clopper_pearson

    with h5py.File(stores[0]) as f:
        g = f["stochastic"]
        lle = g["samples/lle"][()]
        q = g["quadrature/chaotic_index"][()] / 100.0
    for i in range(2):
        k = int(np.sum(lle[i, 1] > 0))
        lo, hi = clopper_pearson(k, lle.shape[2], 0.999)
        assert lo - 0.15 <= q[i, 1] <= hi + 0.15  # coarse map (9 points + bisection)
