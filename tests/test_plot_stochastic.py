"""Figures of a stochastic study (critical_variance, chaotic_index, lle_histograms) from
stores built by the real writer."""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from store_builders import CHAOS, map_lle, stochastic_record, synthetic_line, write_store

from gearsweep.analysis.classify import CHAOTIC, PERIODIC
from gearsweep.plot import KINDS, render
from gearsweep.plot import chaotic_index as ci_mod
from gearsweep.plot import critical_variance as cv_mod
from gearsweep.plot import lle_histograms as hist_mod
from gearsweep.plot.layers import CHAOS_DEFINITION, Sweep, pick_indices
from gearsweep.store import open_store

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
STOCHASTIC_KINDS = ["critical_variance", "chaotic_index", "lle_histograms"]


def _sweep_line(n=81):
    """An independent line over [0.5, 1.5], chaotic between the critical values."""
    values = np.linspace(0.5, 1.5, n)
    inside = np.flatnonzero((values > CHAOS[0]) & (values < CHAOS[1]))
    chaos = (int(inside[0]), int(inside[-1]) + 1)
    return synthetic_line(
        "independent",
        values,
        chaos=chaos,
        n_obs=1,
        k=1,
        samples=16,
        observables=("mesh_displacement",),
        observable_symbols=("λ",),
        observable_units=("b_c",),
        seed=5,
    )


def _store(tmp_path, name, with_sweep=False, edit=None, **kw):
    """A store with the stochastic study of ``stochastic_record(**kw)`` (changed by ``edit``
    before it is written) and, ``with_sweep``, a sweep line."""
    record = stochastic_record(**kw)
    if edit is not None:
        edit(record)
    lines = [_sweep_line()] if with_sweep else []
    return write_store(tmp_path / f"{name}.h5", lines=lines, stochastic=record)


def _read(path):
    with open_store(path) as reader:
        return reader.stochastic(), Sweep.read(reader)


def _png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_MAGIC
    return struct.unpack(">II", head[16:24])


def _legend(fig) -> list[str]:
    return [t.get_text() for t in fig.legends[0].get_texts()]


def _heat_axes(fig):
    return [ax for ax in fig.axes if ax.collections and ax.get_title("left")]


# ------------------------------------------------------------------------------ render()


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
    rec, _ = _read(path)
    assert rec.primary_method == "quadrature" and rec.monte_carlo is None
    fig = ci_mod.figure(rec)
    heat = [ax for ax in fig.axes if ax.collections]
    assert len(heat) == 2  # one heat map + the colour bar
    assert "quadrature" in heat[0].get_title("left")


@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<svg")])
def test_render_vector_formats(tmp_path, fmt, magic):
    path = _store(tmp_path, "stoch_vec", with_sweep=True, n=40)
    paths = render(path, out_dir=tmp_path / fmt, fmt=fmt, kinds=STOCHASTIC_KINDS)
    assert [p.name for p in paths] == [f"{k}.{fmt}" for k in STOCHASTIC_KINDS]
    for p in paths:
        assert magic in p.read_bytes()[:400]


def test_no_stochastic_study(tmp_path):
    path = write_store(tmp_path / "sweep_only.h5", lines=[_sweep_line()])
    assert render(path, out_dir=tmp_path / "x", kinds=STOCHASTIC_KINDS) == []
    assert not (tmp_path / "x").exists()
    names = [p.name for p in render(path, out_dir=tmp_path / "y")]
    assert names == ["bifurcation.png", "bifurcation_classes.png", "rms.png"]


def test_grid_without_map_or_curve(tmp_path):
    # no map, no critical curve: σc² only at the grid means
    path = _store(tmp_path, "stoch_grid", method="monte_carlo", with_map=False, with_curve=False)
    names = [p.name for p in render(path, out_dir=tmp_path / "g")]
    assert names == [f"{k}.png" for k in STOCHASTIC_KINDS]
    rec, _ = _read(path)
    fig = cv_mod.figure(rec)
    assert len(fig.axes) == 1 and fig.axes[0].get_yscale() == "log"


def test_titles_state_the_definition_of_chaos(tmp_path):
    rec, _ = _read(_store(tmp_path, "stoch_title", n=20))
    for fig in (cv_mod.figure(rec), ci_mod.figure(rec), hist_mod.figure(rec)):
        title = fig.get_suptitle()
        assert CHAOS_DEFINITION in title and "threshold" not in title
        assert "Monte Carlo + quadrature" in title and "N = 20" in title


# ------------------------------------------------------------------------------ figure content


def test_critical_variance_figure_content(tmp_path):
    path = _store(tmp_path, "stoch_cv", with_sweep=True)
    rec, sweep = _read(path)
    assert rec.method == "both" and rec.primary_method == "monte_carlo"
    fig = cv_mod.figure(rec, sweep, "stoch_cv", "sbg_mesh")
    strip, lle, crit = fig.axes[:3]
    assert strip.get_ylabel() == "λ"
    assert "LLE" in lle.get_ylabel() and "[1/τ]" in lle.get_ylabel()
    assert crit.get_yscale() == "log"
    assert "sigma_c" in crit.get_ylabel()
    assert crit.get_xlabel() == "μ (mean backlash b)"
    lo, hi = crit.get_ylim()
    assert 0 < lo < hi and np.isfinite(hi)
    # the chaotic range of the map is shaded in every panel (half a map step either side)
    step = 0.8 / 160
    i0 = np.flatnonzero(map_lle(np.linspace(0.6, 1.4, 161)) > 0)[0]
    x0 = 0.6 + (i0 - 0.5) * step
    for ax in (strip, lle, crit):
        assert any(abs(p.get_x() - x0) < 1e-9 for p in ax.patches)
    # the critical values as vertical lines in every panel
    for ax in (strip, lle, crit):
        xs = {round(float(ln.get_xdata()[0]), 6) for ln in ax.lines if len(ln.get_xdata()) == 2}
        assert {round(c, 6) for c in CHAOS} <= xs
    labels = _legend(fig)
    assert labels[0] == "LLE map" and "chaotic" in labels
    assert "critical values (2)" in labels
    assert any("Monte Carlo" in t for t in labels) and any("quadrature" in t for t in labels)
    assert not any(t.startswith("failed") for t in labels)
    assert "stoch_cv" in fig.get_suptitle()


def test_critical_variance_failed_map_points(tmp_path):
    def fail_two(rec):
        rec.lle_map.status[[10, 11]] = 2

    rec, _ = _read(_store(tmp_path, "stoch_fail", edit=fail_two))
    fig = cv_mod.figure(rec)
    assert "failed (2)" in _legend(fig)
    crosses = [ln for ln in fig.axes[0].lines if ln.get_marker() == "x"]
    assert np.allclose(crosses[0].get_xdata(), rec.lle_map.values[[10, 11]])


def test_critical_variance_nan_handled(tmp_path):
    def no_sigma(rec):
        for part in (rec.monte_carlo, rec.quadrature):
            part.critical_variance[:] = np.nan
        rec.curve.variance_monte_carlo[:] = np.nan
        rec.curve.variance_quadrature[:] = np.nan
        rec.curve.variance_monte_carlo_band[:] = np.nan  # no batch reached chaos either
        rec.monte_carlo.critical_variance_band[:] = np.nan

    path = _store(tmp_path, "stoch_nan", with_map=False, edit=no_sigma)
    rec, _ = _read(path)
    fig = cv_mod.figure(rec)
    (ax,) = fig.axes
    assert ax.get_yscale() == "log"
    lo, hi = ax.get_ylim()
    assert 0 < lo < hi and np.isfinite(hi)
    assert any("not reached" in t.get_text() for t in ax.texts)
    assert "not reached within the map and valid range" in _legend(fig)
    assert render(path, out_dir=tmp_path / "n", kinds="critical_variance")[0].is_file()


def test_critical_variance_some_nan_and_zero(tmp_path):
    def mixed(rec):
        rec.monte_carlo.critical_variance[:] = [np.nan, 1e-3, 0.0, np.nan, 1e-2, 1e-4]

    path = _store(
        tmp_path, "stoch_mixed", method="monte_carlo", variances=(1e-4, 1e-3, 1e-2), edit=mixed
    )
    rec, _ = _read(path)
    assert rec.curve.variance_quadrature is None and rec.curve.variance_monte_carlo is not None
    labels = _legend(cv_mod.figure(rec))
    assert "not reached within the map and valid range" in labels and any(
        "= 0" in t for t in labels
    )
    assert not any("quadrature" in t for t in labels)
    _png_size(render(path, out_dir=tmp_path / "m", kinds="critical_variance")[0])


def test_chaotic_index_annotations(tmp_path):
    rec, _ = _read(_store(tmp_path, "stoch_ci"))
    fig = ci_mod.figure(rec)
    heat = _heat_axes(fig)
    assert len(heat) == 2
    mc, quad = heat
    assert "Monte Carlo" in mc.get_title("left") and "Clopper-Pearson" in mc.get_title("left")
    assert "quadrature" in quad.get_title("left") and "95% interval" in quad.get_title("left")
    assert len(mc.texts) == len(quad.texts) == 6 * 6
    # both methods' cells carry their interval
    assert all("[" in t.get_text() for t in mc.texts)
    assert all("[" in t.get_text() for t in quad.texts)
    assert mc.get_xlabel() == "μ (mean backlash b)" and mc.get_ylabel() == "variance σ²"
    assert len([ax for ax in fig.axes if ax.get_ylabel() == "R (%)"]) == 1


def test_chaotic_index_exact_cells_without_interval(tmp_path):
    def exact(rec):
        q = rec.quadrature
        q.chaotic_index_ci[...] = q.chaotic_index[..., None]  # zero-width intervals

    rec, _ = _read(_store(tmp_path, "stoch_exact", method="quadrature", edit=exact))
    (heat,) = _heat_axes(ci_mod.figure(rec))
    assert len(heat.texts) == 36 and not any("[" in t.get_text() for t in heat.texts)


def test_chaotic_index_large_grid_not_annotated(tmp_path):
    means = np.linspace(0.7, 1.3, 20)
    variances = np.geomspace(1e-5, 1e-2, 15)
    path = _store(tmp_path, "stoch_big", means=means, variances=variances, n=20)
    rec, _ = _read(path)
    heat = _heat_axes(ci_mod.figure(rec))
    assert all(len(ax.texts) == 0 for ax in heat)
    assert all("interval" not in ax.get_title("left") for ax in heat)
    assert heat[0].get_yscale() == "log"  # geometric variance grid
    _png_size(render(path, out_dir=tmp_path / "b", kinds="chaotic_index")[0])


def test_cell_axis_modes():
    lin = ci_mod.CellAxis.of(np.array([0.0, 0.5, 1.0]))
    assert lin.mode == "linear" and np.allclose(lin.edges, [-0.25, 0.25, 0.75, 1.25])
    log = ci_mod.CellAxis.of(np.array([1e-4, 1e-3, 1e-2]))
    assert log.mode == "log" and np.allclose(log.edges[1], math.sqrt(1e-7))
    idx = ci_mod.CellAxis.of(np.array([0.0, 2e-4, 5e-4, 1e-2]))
    assert idx.mode == "index" and np.allclose(idx.centres, [0, 1, 2, 3])
    one = ci_mod.CellAxis.of(np.array([0.9]))
    assert one.mode == "index" and np.allclose(one.edges, [-0.5, 0.5])


def test_lle_histograms_capped(tmp_path):
    means = np.linspace(0.8, 1.2, 10)
    variances = np.linspace(0.0, 2e-3, 9)
    rec, _ = _read(_store(tmp_path, "stoch_hist", means=means, variances=variances, n=50))
    fig = hist_mod.figure(rec)
    assert len(fig.axes) == 8 * 8
    titles = [ax.get_title() for ax in fig.axes]
    assert all("R = " in t and "E[LLE] = " in t for t in titles)
    assert titles[0].startswith("σ² = 0\n")
    assert {ax.title.get_fontsize() for ax in fig.axes} == {6.5}
    assert fig.axes[0].get_ylabel() == "μ = 0.8" and fig.axes[-8].get_ylabel() == "μ = 1.2"
    assert "8 of 10 means" in fig.get_suptitle()
    assert _legend(fig) == ["not chaotic", "chaotic (no period and LLE > tolerance)", "LLE = 0"]


def test_lle_histograms_chaos_from_motion_codes(tmp_path):
    # draws with a positive LLE but a detected period are not chaotic; failed draws are out
    def periods_and_failures(rec):
        mc = rec.monte_carlo
        positive = mc.sample_lle[0, 0] > 0
        mc.sample_lle[0, 0, :10] = 0.02
        mc.sample_motion[0, 0, :10] = PERIODIC
        mc.sample_motion[0, 0, 10:15] = CHAOTIC
        mc.sample_lle[0, 0, 10:15] = 0.03
        mc.sample_status[0, 0, 15:20] = 2
        mc.sample_lle[0, 0, 15:20] = np.nan
        assert not positive.any()  # μ = 0.8, σ² = 0: no chaos of its own

    rec, _ = _read(
        _store(
            tmp_path, "stoch_codes", means=(0.8,), variances=(0.0,), n=40, edit=periods_and_failures
        )
    )
    fig = hist_mod.figure(rec)
    (ax,) = fig.axes
    bars = ax.patches
    n_bins = len(bars) // 2
    other = sum(b.get_height() for b in bars[:n_bins])
    chaotic = sum(b.get_height() for b in bars[n_bins:])
    assert (other, chaotic) == (40 - 5 - 5, 5)
    assert "5 draws failed or out of range" in fig.get_suptitle()


def test_single_cell_grid(tmp_path):
    path = _store(tmp_path, "stoch_one", method="monte_carlo", means=(0.9,), variances=(0.0,))
    names = [p.name for p in render(path, out_dir=tmp_path / "o")]
    assert names == [f"{k}.png" for k in STOCHASTIC_KINDS]


def test_pick_indices():
    assert list(pick_indices(5, 8)) == [0, 1, 2, 3, 4]
    picked = pick_indices(20, 8)
    assert picked.size == 8 and picked[0] == 0 and picked[-1] == 19
    assert pick_indices(0, 8).size == 0
