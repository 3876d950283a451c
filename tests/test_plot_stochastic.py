"""Figures of a stochastic study (/stochastic) from synthetic stores (gearsweep.plot.stochastic)."""

from __future__ import annotations

import json
import math
import struct

import h5py
import numpy as np
import pytest

from gearsweep.plot import KINDS, render
from gearsweep.plot import stochastic as st
from gearsweep.plot._common import read_sweep

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MOTION_CODES = {"0": "failed", "1": "periodic", "2": "quasi_periodic", "3": "chaotic"}
# the seed's first two critical backlash values: chaos in between
CHAOS = (0.968150, 1.045836)
STOCHASTIC_KINDS = ["critical_variance", "chaotic_index", "lle_histograms"]


def _lle(b):
    b = np.asarray(b, dtype=float)
    inside = (b > CHAOS[0]) & (b < CHAOS[1])
    return np.where(inside, 0.02, -0.03 + 0.01 * np.abs(b - 1.0))


def _p_chaos(mu, var):
    """P(CHAOS[0] < B < CHAOS[1]) for B ~ N(mu, var), in percent."""
    if var <= 0:
        return 100.0 if CHAOS[0] < mu < CHAOS[1] else 0.0
    s = math.sqrt(2 * var)
    return 50.0 * (math.erf((CHAOS[1] - mu) / s) - math.erf((CHAOS[0] - mu) / s))


def _root(f, study):
    f.attrs["study"] = study
    f.attrs["model"] = "sbg_mesh"
    f.attrs["schema_version"] = 1


def _first_positive(var, r):
    hit = np.flatnonzero(np.asarray(r) > 0)
    return float(var[hit[0]]) if hit.size else np.nan


def _stochastic(
    f,
    method="both",
    means=(0.80, 0.90, 0.93, 1.00, 1.10, 1.20),
    variances=(0.0, 2e-4, 5e-4, 1e-3, 2e-3, 5e-3),
    n=200,
    with_map=True,
    with_curve=True,
    seed=0,
):
    rng = np.random.default_rng(seed)
    mean, var = np.asarray(means, float), np.asarray(variances, float)
    m, v = mean.size, var.size
    g = f.create_group("stochastic")
    g.attrs.update(
        parameter="backlash",
        parameter_label="b",
        distribution="normal",
        method=method,
        threshold=0.0,
        criterion="clopper_pearson",
        confidence=0.95,
        samples=n,
    )
    g.create_dataset("mean", data=mean)
    g.create_dataset("variance", data=var)
    r_q = np.array([[_p_chaos(mu, s2) for s2 in var] for mu in mean])
    q_lle = np.full((m, v), -0.025)
    if method in ("monte_carlo", "both"):
        values = mean[:, None, None] + np.sqrt(var)[None, :, None] * rng.standard_normal((m, v, n))
        lle = _lle(values) + 1e-3 * rng.standard_normal((m, v, n))
        r = 100.0 * np.mean(lle > 0, axis=2)
        g.create_dataset("chaotic_index", data=r)
        ci = np.stack([np.clip(r - 2.0, 0, 100), np.clip(r + 3.0, 0, 100)], axis=2)
        g.create_dataset("chaotic_index_ci", data=ci)
        g.create_dataset("lle_mean", data=lle.mean(axis=2))
        g.create_dataset("lle_std", data=lle.std(axis=2))
        g.create_dataset("critical_variance", data=[_first_positive(var, row) for row in r])
        g.create_dataset("samples/values", data=values)
        g.create_dataset("samples/lle", data=lle)
    else:
        g.create_dataset("chaotic_index", data=r_q)
        g.create_dataset("lle_mean", data=q_lle)
        g.create_dataset("lle_std", data=np.zeros((m, v)))
        g.create_dataset("critical_variance", data=[_first_positive(var, row) for row in r_q])
    if method == "both":
        g.create_dataset("quadrature/chaotic_index", data=r_q)
        g.create_dataset("quadrature/lle_mean", data=q_lle)
        g.create_dataset("quadrature/lle_std", data=np.zeros((m, v)))
        g.create_dataset(
            "quadrature/critical_variance", data=[_first_positive(var, row) for row in r_q]
        )
    if with_map:
        b = np.linspace(0.6, 1.4, 161)
        lle_map = _lle(b)
        g.create_dataset("critical_values", data=np.array(CHAOS))
        g.create_dataset("map/values", data=b)
        g.create_dataset("map/lle", data=lle_map)
        mo = g.create_dataset("map/motion", data=np.where(lle_map > 0, 3, 1).astype(np.int8))
        mo.attrs["motion_codes"] = json.dumps(MOTION_CODES)
        g.create_dataset("map/period", data=np.where(lle_map > 0, 0, 1).astype(np.int32))
    if with_curve:
        cm = np.linspace(0.7, 1.3, 61)
        dist = np.minimum(np.abs(cm - CHAOS[0]), np.abs(cm - CHAOS[1]))
        inside = (cm > CHAOS[0]) & (cm < CHAOS[1])
        sc_q = np.where(inside, np.nan, (dist / 2.5) ** 2)
        g.create_dataset("critical_curve/mean", data=cm)
        g.create_dataset("critical_curve/variance_quadrature", data=sc_q)
        if method != "quadrature":
            g.create_dataset("critical_curve/variance_monte_carlo", data=sc_q * 0.8)
    return g


def _sweep(f, n=81):
    """A minimal /sweep/independent with Poincaré samples (chaos between the critical values)."""
    rng = np.random.default_rng(5)
    values = np.linspace(0.5, 1.5, n)
    chaotic = (values > CHAOS[0]) & (values < CHAOS[1])
    poincare = np.full((n, 16, 1), np.nan)
    poincare[~chaotic, 0, 0] = values[~chaotic]
    poincare[chaotic, :, 0] = rng.normal(1.0, 0.2, size=(int(chaotic.sum()), 16))
    sw = f.create_group("sweep")
    sw.attrs["parameter"] = "backlash"
    sw.attrs["parameter_label"] = "b"
    sw.attrs["observables"] = json.dumps(["mesh_displacement"])
    sw.attrs["observable_labels"] = json.dumps(["λ"])
    g = sw.create_group("independent")
    g.create_dataset("values", data=values)
    g.create_dataset("poincare", data=poincare)
    g.create_dataset("lyapunov", data=_lle(values)[:, None])
    m = g.create_dataset("motion", data=np.where(chaotic, 3, 1).astype(np.int8))
    m.attrs["motion_codes"] = json.dumps(MOTION_CODES)
    g.create_dataset("status", data=np.zeros(n, dtype=np.int32))


def _store(tmp_path, name, **kw):
    path = tmp_path / f"{name}.h5"
    with_sweep = kw.pop("with_sweep", False)
    with h5py.File(path, "w") as f:
        _root(f, name)
        _stochastic(f, **kw)
        if with_sweep:
            _sweep(f)
    return path


def _png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_MAGIC
    return struct.unpack(">II", head[16:24])


def _read(path):
    with h5py.File(path, "r") as f:
        return st.read_stochastic(f)


# --------------------------------------------------------------------------- render()


def test_kinds_registered():
    assert set(STOCHASTIC_KINDS) <= set(KINDS)


def test_render_both_methods(tmp_path):
    path = _store(tmp_path, "stoch_both", with_sweep=True)
    out = tmp_path / "figs"
    paths = render(path, out_dir=out, kinds=STOCHASTIC_KINDS)
    assert paths == [out / f"{k}.png" for k in STOCHASTIC_KINDS]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 10_000
        w, h = _png_size(p)
        assert w >= 1200 and h >= 800
    # all kinds: the sweep figures and the stochastic ones
    names = [p.name for p in render(path, out_dir=tmp_path / "all")]
    assert names[0] == "bifurcation.png"
    assert names[-3:] == [f"{k}.png" for k in STOCHASTIC_KINDS]


def test_render_quadrature_only(tmp_path):
    path = _store(tmp_path, "stoch_quad", method="quadrature")
    out = tmp_path / "q"
    paths = render(path, out_dir=out)
    assert paths == [out / "critical_variance.png", out / "chaotic_index.png"]
    for p in paths:
        _png_size(p)
    assert render(path, out_dir=tmp_path / "h", kinds="lle_histograms") == []
    assert not (tmp_path / "h").exists()
    s = _read(path)
    assert s.primary == "quadrature" and s.chaotic_index_ci is None and s.sample_lle is None
    fig = st.chaotic_index_figure(s)
    heat = [ax for ax in fig.axes if ax.collections]
    assert len(heat) == 2  # one heat map + the colour bar
    assert "quadrature" in heat[0].get_title("left")


@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<svg")])
def test_render_vector_formats(tmp_path, fmt, magic):
    path = _store(tmp_path, "stoch_vec", with_sweep=True)
    paths = render(path, out_dir=tmp_path / fmt, fmt=fmt, kinds=STOCHASTIC_KINDS)
    assert [p.name for p in paths] == [f"{k}.{fmt}" for k in STOCHASTIC_KINDS]
    for p in paths:
        assert magic in p.read_bytes()[:400]


def test_no_stochastic_group(tmp_path):
    path = tmp_path / "sweep_only.h5"
    with h5py.File(path, "w") as f:
        _root(f, "sweep_only")
        _sweep(f)
    assert render(path, out_dir=tmp_path / "x", kinds=STOCHASTIC_KINDS) == []
    assert not (tmp_path / "x").exists()
    assert [p.name for p in render(path, out_dir=tmp_path / "y")] == ["bifurcation.png"]


def test_incomplete_stochastic_group(tmp_path):
    # only the means: nothing to draw
    path = tmp_path / "bare.h5"
    with h5py.File(path, "w") as f:
        _root(f, "bare")
        f.create_group("stochastic").create_dataset("mean", data=np.linspace(0.5, 1.0, 3))
    assert render(path, out_dir=tmp_path / "x", kinds=STOCHASTIC_KINDS) == []
    assert not (tmp_path / "x").exists()


def test_grid_without_map_or_curve(tmp_path):
    # no map, no critical curve: σc² only at the grid means
    path = _store(tmp_path, "stoch_grid", method="monte_carlo", with_map=False, with_curve=False)
    out = tmp_path / "g"
    names = [p.name for p in render(path, out_dir=out)]
    assert names == [f"{k}.png" for k in STOCHASTIC_KINDS]
    s = _read(path)
    fig = st.critical_variance_figure(s)
    assert len(fig.axes) == 1 and fig.axes[0].get_yscale() == "log"


# --------------------------------------------------------------------------- figure content


def test_critical_variance_figure_content(tmp_path):
    path = _store(tmp_path, "stoch_cv", with_sweep=True)
    with h5py.File(path, "r") as f:  # the sweep reads its Poincaré samples lazily
        s, sweep = st.read_stochastic(f), read_sweep(f)
        fig = st.critical_variance_figure(s, sweep)
    assert s.method == "both" and s.primary == "Monte Carlo"
    assert s.xlabel == "μ (mean backlash b)"
    strip, lle, crit = fig.axes[:3]
    assert strip.get_ylabel() == "λ"
    assert "LLE" in lle.get_ylabel()
    assert crit.get_yscale() == "log"
    assert "sigma_c" in crit.get_ylabel()
    assert crit.get_xlabel() == "μ (mean backlash b)"
    lo, hi = crit.get_ylim()
    assert 0 < lo < hi and np.isfinite(hi)
    # the chaotic range of the map is shaded in every panel (half a map step either side)
    step = 0.8 / 160
    i0 = np.flatnonzero(_lle(np.linspace(0.6, 1.4, 161)) > 0)[0]
    x0 = 0.6 + (i0 - 0.5) * step
    for ax in (strip, lle, crit):
        assert any(abs(p.get_x() - x0) < 1e-9 for p in ax.patches)
    # the critical values as vertical lines in every panel
    for ax in (strip, lle, crit):
        xs = {round(float(ln.get_xdata()[0]), 6) for ln in ax.lines if len(ln.get_xdata()) == 2}
        assert {round(c, 6) for c in CHAOS} <= xs
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels[0] == "LLE map" and "chaotic" in labels
    assert "critical values (2)" in labels
    assert any("Monte Carlo" in t for t in labels) and any("quadrature" in t for t in labels)
    assert "stoch_cv" in fig.get_suptitle()


def test_critical_variance_nan_handled(tmp_path):
    path = _store(tmp_path, "stoch_nan", with_map=False)
    with h5py.File(path, "a") as f:
        g = f["stochastic"]
        for name in (
            "critical_variance",
            "quadrature/critical_variance",
            "critical_curve/variance_monte_carlo",
            "critical_curve/variance_quadrature",
        ):
            g[name][...] = np.nan
    s = _read(path)
    fig = st.critical_variance_figure(s)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    lo, hi = ax.get_ylim()
    assert 0 < lo < hi and np.isfinite(hi)
    assert any("not reached" in t.get_text() for t in ax.texts)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "not reached (> max σ²)" in labels
    assert render(path, out_dir=tmp_path / "n", kinds="critical_variance")[0].is_file()


def test_critical_variance_some_nan_and_zero(tmp_path):
    path = _store(tmp_path, "stoch_mixed", method="monte_carlo", variances=(1e-4, 1e-3, 1e-2))
    with h5py.File(path, "a") as f:
        cv = f["stochastic/critical_variance"]
        cv[...] = [np.nan, 1e-3, 0.0, np.nan, 1e-2, 1e-4]
        del f["stochastic/critical_curve/variance_quadrature"]
    s = _read(path)
    assert s.curve_quad is None and s.curve_mc is not None
    fig = st.critical_variance_figure(s)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "not reached (> max σ²)" in labels and any("= 0" in t for t in labels)
    assert not any("quadrature" in t for t in labels)
    path_png = render(path, out_dir=tmp_path / "m", kinds="critical_variance")[0]
    _png_size(path_png)


def test_chaotic_index_annotations(tmp_path):
    path = _store(tmp_path, "stoch_ci")
    s = _read(path)
    fig = st.chaotic_index_figure(s)
    heat = [ax for ax in fig.axes if ax.collections and ax.get_title("left")]
    assert len(heat) == 2
    mc, quad = heat
    assert "Monte Carlo" in mc.get_title("left") and "quadrature" in quad.get_title("left")
    assert len(mc.texts) == len(quad.texts) == 6 * 6
    # the Monte Carlo cells carry the Clopper-Pearson interval; the quadrature ones do not
    assert all("[" in t.get_text() for t in mc.texts)
    assert not any("[" in t.get_text() for t in quad.texts)
    assert mc.get_xlabel() == "μ (mean backlash b)" and mc.get_ylabel() == "variance σ²"
    cbar = [ax for ax in fig.axes if ax.get_ylabel() == "R (%)"]
    assert len(cbar) == 1


def test_chaotic_index_large_grid_not_annotated(tmp_path):
    means = np.linspace(0.7, 1.3, 20)
    variances = np.geomspace(1e-5, 1e-2, 15)
    path = _store(tmp_path, "stoch_big", means=means, variances=variances, n=20)
    s = _read(path)
    fig = st.chaotic_index_figure(s)
    heat = [ax for ax in fig.axes if ax.collections and ax.get_title("left")]
    assert all(len(ax.texts) == 0 for ax in heat)
    assert heat[0].get_yscale() == "log"  # geometric variance grid
    _png_size(render(path, out_dir=tmp_path / "b", kinds="chaotic_index")[0])


def test_cell_axis_modes():
    lin = st.CellAxis.of(np.array([0.0, 0.5, 1.0]))
    assert lin.mode == "linear" and np.allclose(lin.edges, [-0.25, 0.25, 0.75, 1.25])
    log = st.CellAxis.of(np.array([1e-4, 1e-3, 1e-2]))
    assert log.mode == "log" and np.allclose(log.edges[1], math.sqrt(1e-7))
    idx = st.CellAxis.of(np.array([0.0, 2e-4, 5e-4, 1e-2]))
    assert idx.mode == "index" and np.allclose(idx.centres, [0, 1, 2, 3])
    one = st.CellAxis.of(np.array([0.9]))
    assert one.mode == "index" and np.allclose(one.edges, [-0.5, 0.5])


def test_lle_histograms_capped(tmp_path):
    means = np.linspace(0.8, 1.2, 10)
    variances = np.linspace(0.0, 2e-3, 9)
    path = _store(tmp_path, "stoch_hist", means=means, variances=variances, n=50)
    s = _read(path)
    fig = st.lle_histograms_figure(s)
    assert len(fig.axes) == 8 * 8
    titles = [ax.get_title() for ax in fig.axes]
    assert all("R = " in t and "E[LLE] = " in t for t in titles)
    assert titles[0].startswith("σ² = 0\n")
    assert fig.axes[0].get_ylabel() == "μ = 0.8" and fig.axes[-8].get_ylabel() == "μ = 1.2"
    assert "8 of 10 means" in fig.get_suptitle()


def test_single_cell_grid(tmp_path):
    path = _store(tmp_path, "stoch_one", method="monte_carlo", means=(0.9,), variances=(0.0,))
    names = [p.name for p in render(path, out_dir=tmp_path / "o")]
    assert names == [f"{k}.png" for k in STOCHASTIC_KINDS]


def test_pick_indices():
    assert list(st.pick_indices(5)) == [0, 1, 2, 3, 4]
    picked = st.pick_indices(20, 8)
    assert picked.size == 8 and picked[0] == 0 and picked[-1] == 19
    assert st.pick_indices(0).size == 0
