"""Figures of kept points and maps: ``spectrum``, ``scalogram`` and ``map``, drawn from real
stores (tests/analysis_stores.py) and from stores the real writer builds
(tests/store_builders.py)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from matplotlib import colors as mcolors
from matplotlib.collections import LineCollection, QuadMesh
from matplotlib.image import AxesImage
from store_builders import Points, ellipse_history, synthetic_line, write_store

from gearsweep.analysis.classify import PERIODIC
from gearsweep.analysis.wavelet import cone_of_influence
from gearsweep.plot import maps as maps_mod
from gearsweep.plot import scalogram as scalo_mod
from gearsweep.plot import spectrum as spec_mod
from gearsweep.plot.layers import fmt_value, safe_filename
from gearsweep.plot.motion_classes import (
    PENDING,
    class_key,
    key_color,
    key_label,
    legend_order,
)
from gearsweep.store import open_store

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF", "svg": b"<svg"}
MODULES = {"spectrum": spec_mod, "scalogram": scalo_mod, "map": maps_mod}


@pytest.fixture(scope="module")
def points(cases_store):
    with open_store(cases_store) as reader:
        return reader.points()


@pytest.fixture(scope="module")
def map_data(map_store):
    with open_store(map_store) as reader:
        return reader.maps()[0]


def _point(points, backlash):
    return next(p for p in points if math.isclose(p.params["backlash"], backlash))


def _by_gid(artists, gid):
    return [a for a in artists if a.get_gid() == gid]


def _mesh(fig, gid) -> QuadMesh:
    found = [c for ax in fig.axes for c in ax.collections if c.get_gid() == gid]
    assert len(found) == 1, gid
    return found[0]


def _cell_colors(mesh: QuadMesh, shape) -> np.ndarray:
    """(n_row, n_col, 4) face colours of a pcolormesh from its data, colour map and norm."""
    data = np.ma.masked_invalid(np.ma.asarray(mesh.get_array())).reshape(shape)
    return np.asarray(mesh.to_rgba(data))


def _sorted_grid(m, key):
    rows = np.argsort(m.row_values, kind="stable")
    cols = np.argsort(m.values, kind="stable")
    return np.asarray(m.fields[key])[rows][:, cols]


# ------------------------------------------------------------------------------ spectrum


def test_spectrum_lines_are_the_stored_spectra(points):
    for point in points:
        assert point.has_spectra
        fig = spec_mod.figure(point, "views_cases", [])
        panels = [ax for ax in fig.axes if _by_gid(ax.lines, "spectrum")]
        assert len(panels) == point.spectrum.shape[0] == 2
        for i, ax in enumerate(panels):
            (line,) = _by_gid(ax.lines, "spectrum")
            x, y = line.get_data()
            np.testing.assert_array_equal(x, point.frequency)
            np.testing.assert_array_equal(y, point.spectrum[i])
            # log amplitude axis, floor at 1e-6 of the largest amplitude
            assert ax.get_yscale() == "log"
            lo, hi = ax.get_ylim()
            assert lo == pytest.approx(spec_mod.FLOOR * point.spectrum[i].max())
            assert hi > point.spectrum[i].max()
            assert point.spectral_units[i] in ax.get_ylabel()
            assert point.spectral_symbols[i] in ax.get_ylabel()
        assert panels[-1].get_xlabel() == "frequency / mesh frequency ω/ωh"


def test_spectrum_harmonic_marks_and_peak_labels(points):
    point = _point(points, 0.9)
    fig = spec_mod.figure(point, "views_cases", [])
    panels = [ax for ax in fig.axes if _by_gid(ax.lines, "spectrum")]
    max_order = point.frequency.max()
    expected = np.arange(1, math.floor(max_order) + 1, dtype=float)
    for i, ax in enumerate(panels):
        marks = _by_gid(ax.lines, "harmonic")
        xs = [ln.get_xdata()[0] for ln in marks]
        np.testing.assert_allclose(sorted(xs), expected)
        for ln in marks:  # vertical lines at one order each
            assert np.ptp(ln.get_xdata()) == 0
        labels = [t.get_text() for t in ax.texts if t.get_gid() == "peak_label"]
        assert labels == [fmt_value(o) for o in point.dominant_order[i]]
    # the harmonic labels on top of the upper panel
    top = [c for c in panels[0].child_axes if hasattr(c, "xaxis")]
    assert len(top) == 1
    np.testing.assert_allclose(top[0].get_xticks(), expected)
    texts = [t.get_text() for t in top[0].get_xticklabels()]
    assert texts == ["ωh", "2ωh", "3ωh", "4ωh"][: expected.size]


def test_spectrum_marks_the_combinations_of_two_excitations(points):
    """With ωF ≠ ωh the store names both frequencies, and the figure marks their harmonics
    and combinations (ωF − ωh, ωh + ωF, …), not only the multiples of ωh."""
    assert _point(points, 0.9).excitation_orders == [["ωh", 1.0]]
    point = dataclasses.replace(_point(points, 0.9), excitation_orders=[["ωh", 1.0], ["ωF", 1.5]])
    fig = spec_mod.figure(point, "views_cases", [])
    panel = next(ax for ax in fig.axes if _by_gid(ax.lines, "spectrum"))
    xs = sorted(ln.get_xdata()[0] for ln in _by_gid(panel.lines, "harmonic"))
    np.testing.assert_allclose(xs, [0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 3.5, 4.0])
    top = next(c for c in panel.child_axes if hasattr(c, "xaxis"))
    labels = [t.get_text() for t in top.get_xticklabels()]
    assert "ωF−ωh" in labels and "ωF" in labels


def test_spectrum_title_names_point_and_motion(cases_store, tmp_path):
    with open_store(cases_store) as reader:
        paths = spec_mod.render(reader, tmp_path, "png")
        pts = reader.points()
    assert [p.name for p in paths] == [f"spectrum_{p.index}.png" for p in pts]
    point = _point(pts, 1.9)
    fig = spec_mod.figure(point, "views_cases", ["backlash b = 1.9"])
    title = fig.get_suptitle()
    assert "point 1" in title and "backlash b = 1.9" in title and "chaotic" in title
    assert "Hann window" in title and "first 64 analysed periods" in title


# ------------------------------------------------------------------------------ scalogram


def test_scalogram_extent_and_ridge_of_the_period_1_point(points):
    point = _point(points, 0.9)
    assert point.motion == PERIODIC and point.period == 1
    assert point.dominant_order[0, 0] == pytest.approx(1.0)
    fig = scalo_mod.figure(point, "views_cases", [])
    images = [im for ax in fig.axes for im in ax.images if im.get_gid() == "scalogram"]
    assert len(images) == 1
    image: AxesImage = images[0]
    T = point.forcing_period
    t, x, periods = scalo_mod.window(point)
    dt = t[1] - t[0]
    # the last 64 whole periods, every sample
    assert periods == 64
    assert t.size == round(64 * T / dt)
    j = point.observable.index(point.spectral[0])
    np.testing.assert_array_equal(x, point.observables[: point.n_samples, j][-t.size :])
    # extent: cell edges in t/T and in orders, 0.05 up to the highest spectrum order
    x0, x1, y0, y1 = image.get_extent()
    data = np.asarray(image.get_array())
    n_rows, n_cols = data.shape
    top = min(point.frequency.max(), 0.8 * 0.5 * T / dt)
    step = (top - scalo_mod.MIN_ORDER) / (n_rows - 1)
    assert y0 == pytest.approx(scalo_mod.MIN_ORDER - 0.5 * step)
    assert y1 == pytest.approx(top + 0.5 * step)
    width = (x1 - x0) / n_cols
    assert x0 == pytest.approx(t[0] / T - 0.5 * width)
    assert x1 == pytest.approx(t[-1] / T + 0.5 * width, abs=width)
    assert x1 - x0 == pytest.approx(64, rel=0.01)
    # the ridge outside the cone of influence sits at the mesh order
    f = np.linspace(scalo_mod.MIN_ORDER, top, n_rows) / T
    coi = cone_of_influence(t.size, dt, f, scalo_mod.WAVELET)[:, scalo_mod.columns(t.size)]
    at_one = int(np.argmin(np.abs(f * T - 1.0)))
    free = ~coi[at_one]  # columns where order 1 is clear of the edges
    assert free.sum() > n_cols // 2
    outside = np.where(coi, np.nan, data)  # the ridge among the cells clear of the edges
    ridge = scalo_mod.ridge_orders(outside, image.get_extent())[free]
    np.testing.assert_allclose(ridge, 1.0, atol=2 * step)
    # the cone is drawn, colour bar in the observable's unit
    ax_sc = image.axes
    assert len(_by_gid(ax_sc.collections, "coi")) == 2
    assert ax_sc.get_ylabel() == "frequency / mesh frequency ω/ωh"
    assert "t/T" in ax_sc.get_xlabel()
    (bar_ax,) = [ax for ax in fig.axes if "amplitude" in ax.get_ylabel()]
    assert "[b_c]" in bar_ax.get_ylabel()
    # the top panel is the time series over the same span
    ax_ts = next(ax for ax in fig.axes if ax is not ax_sc and ax.lines)
    tx, ty = ax_ts.lines[0].get_data()
    np.testing.assert_allclose(tx, t / T)
    np.testing.assert_array_equal(ty, x)


def test_scalogram_window_is_shorter_for_short_histories(points):
    point = _point(points, 1.9)
    n = int(point.n_samples)
    spp = round(point.forcing_period / (point.t[1] - point.t[0]))
    keep = 10 * spp + 7  # ten whole periods and a bit
    short = dataclasses.replace(point, n_samples=keep, t=point.t[n - keep : n].copy())
    short.observables = point.observables[n - keep : n].copy()
    t, _, periods = scalo_mod.window(short)
    assert periods == 10
    assert t.size == 10 * spp


# ------------------------------------------------------------------------------ map


def test_map_class_panel_cells_are_the_class_colours(map_data):
    m = map_data
    fig = maps_mod.figure(maps_mod.MapGrid(m, "views_map", "sbg_mesh"))
    keys = class_key(_sorted_grid(m, "motion"), _sorted_grid(m, "period"))
    mesh = _mesh(fig, "class_map")
    got = _cell_colors(mesh, keys.shape)
    want = np.array([[mcolors.to_rgba(key_color(k)) for k in row] for row in keys])
    np.testing.assert_allclose(got, want)
    # the legend (a colour bar of categories) names the classes present, in legend order
    bar = mesh.colorbar
    labels = [t.get_text() for t in bar.ax.get_yticklabels()]
    assert labels == [key_label(k) for k in legend_order(keys)]
    # the real map changes class along its rows
    assert len(set(keys.ravel().tolist())) > 1
    assert any(len(set(row.tolist())) > 1 for row in keys)


def test_map_boundaries_exactly_between_cells_of_different_class(map_data):
    m = map_data
    g = maps_mod.MapGrid(m, "views_map", "sbg_mesh")
    fig = maps_mod.figure(g)
    keys = class_key(_sorted_grid(m, "motion"), _sorted_grid(m, "period"))
    x = np.sort(m.values)
    y = np.sort(m.row_values)
    xe = np.concatenate(
        [[x[0] - (x[1] - x[0]) / 2], (x[1:] + x[:-1]) / 2, [x[-1] + (x[-1] - x[-2]) / 2]]
    )
    ye = np.concatenate(
        [[y[0] - (y[1] - y[0]) / 2], (y[1:] + y[:-1]) / 2, [y[-1] + (y[-1] - y[-2]) / 2]]
    )
    np.testing.assert_allclose(g.x_edges, xe)
    np.testing.assert_allclose(g.y_edges, ye)
    expected, same = set(), set()
    n_row, n_col = keys.shape
    for i in range(n_row):
        for j in range(n_col):
            if j + 1 < n_col:
                seg = ((xe[j + 1], ye[i]), (xe[j + 1], ye[i + 1]))
                (expected if keys[i, j] != keys[i, j + 1] else same).add(seg)
            if i + 1 < n_row:
                seg = ((xe[j], ye[i + 1]), (xe[j + 1], ye[i + 1]))
                (expected if keys[i, j] != keys[i + 1, j] else same).add(seg)
    assert expected
    collections = [
        c for ax in fig.axes for c in ax.collections if c.get_gid() == "class_boundaries"
    ]
    assert isinstance(collections[0], LineCollection)
    assert len(collections) == 4  # on every panel: LLE, K, period, class
    for lines in collections:
        got = {tuple(map(tuple, np.round(s, 12))) for s in lines.get_segments()}
        assert len(got) == len(lines.get_segments())
        assert got == {tuple(tuple(np.round(p, 12)) for p in s) for s in expected}
        assert not got & {tuple(tuple(np.round(p, 12)) for p in s) for s in same}


def test_map_lle_period_and_zero_one_panels(map_data):
    m = map_data
    fig = maps_mod.figure(maps_mod.MapGrid(m, "views_map", "sbg_mesh"))
    lle = _sorted_grid(m, "lyapunov")[..., 0]
    mesh = _mesh(fig, "lle_map")
    np.testing.assert_allclose(np.ma.filled(mesh.get_array(), np.nan).reshape(lle.shape), lle)
    assert isinstance(mesh.norm, mcolors.TwoSlopeNorm) and mesh.norm.vcenter == 0
    assert mesh.norm.vmin <= np.nanmin(lle) and mesh.norm.vmax >= np.nanmax(lle)
    assert "[1/τ]" in mesh.colorbar.ax.get_ylabel()
    # K of the 0–1 test
    k = _mesh(fig, "zero_one_map")
    np.testing.assert_allclose(
        np.ma.filled(k.get_array(), np.nan).reshape(lle.shape), _sorted_grid(m, "zero_one")
    )
    assert (k.norm.vmin, k.norm.vmax) == (0.0, 1.0)
    # period: each period its colour, no period grey
    motion, period = _sorted_grid(m, "motion"), _sorted_grid(m, "period")
    got = _cell_colors(_mesh(fig, "period_map"), lle.shape)
    for i, j in np.ndindex(lle.shape):
        want = key_color(period[i, j]) if motion[i, j] == PERIODIC else maps_mod.NO_PERIOD_COLOR
        np.testing.assert_allclose(got[i, j], mcolors.to_rgba(want))
    # axes: symbols of both parameters
    labelled = [ax for ax in fig.axes if ax.get_ylabel() == "omega ωh"]
    assert len(labelled) == 2
    assert sum(ax.get_xlabel() == "backlash b" for ax in fig.axes) == 2


def test_map_failed_and_pending_cells(map_data):
    m = map_data
    f = dict(m.fields)
    f["status"], f["motion"], f["done"] = f["status"].copy(), f["motion"].copy(), f["done"].copy()
    f["status"][1, 2], f["motion"][1, 2] = 3, 0  # failed
    f["done"][3, 4:] = False  # not computed yet
    f["zero_one_test"] = False
    edited = dataclasses.replace(m, fields=f)
    g = maps_mod.MapGrid(edited, "views_map", "sbg_mesh")
    fig = maps_mod.figure(g)
    assert "1 failed point" in fig.get_suptitle() and "2 of 24 points pending" in fig.get_suptitle()
    # three panels without the 0–1 test
    assert not [c for ax in fig.axes for c in ax.collections if c.get_gid() == "zero_one_map"]
    crosses = [ln for ax in fig.axes for ln in ax.lines if ln.get_gid() == "failed"]
    assert len(crosses) == 3
    rows, cols = np.argsort(m.row_values), np.argsort(m.values)
    i, j = int(np.flatnonzero(rows == 1)[0]), int(np.flatnonzero(cols == 2)[0])
    for ln in crosses:
        np.testing.assert_allclose(ln.get_data(), [[g.x[j]], [g.y[i]]])
    keys = g.keys
    assert keys[i, j] == 0 and (keys == PENDING).sum() == 2
    # no boundary beside a cell not computed; a boundary all around the failed one
    segments = maps_mod.boundary_segments(keys, g.x_edges, g.y_edges)
    pi, pj = np.nonzero(keys == PENDING)
    for a, b in zip(pi, pj, strict=True):
        xs, ys = g.x_edges[b : b + 2], g.y_edges[a : a + 2]
        mid = segments.mean(axis=1)
        inside = (mid[:, 0] > xs[0] - 1e-12) & (mid[:, 0] < xs[1] + 1e-12)
        inside &= (mid[:, 1] > ys[0] - 1e-12) & (mid[:, 1] < ys[1] + 1e-12)
        assert not inside.any()
    around = segments.mean(axis=1)
    cx, cy = g.x[j], g.y[i]
    near = np.hypot(
        (around[:, 0] - cx) / np.diff(g.x_edges)[j], (around[:, 1] - cy) / np.diff(g.y_edges)[i]
    )
    assert (np.isclose(near, 0.5)).sum() == 4
    # blank (not a class colour) where there is no LLE
    lle = _mesh(fig, "lle_map")
    assert np.ma.getmaskarray(lle.get_array()).reshape(keys.shape)[i, j]


def test_cell_edges_and_boundary_segments_on_a_small_grid():
    np.testing.assert_allclose(maps_mod.cell_edges([0.0, 1.0, 3.0]), [-0.5, 0.5, 2.0, 4.0])
    np.testing.assert_allclose(maps_mod.cell_edges([2.0]), [1.9, 2.1])
    keys = np.array([[1, 1, 2], [1, -3, 2]])
    xe, ye = np.array([0.0, 1.0, 2.0, 3.0]), np.array([0.0, 1.0, 2.0])
    got = {tuple(map(tuple, s)) for s in maps_mod.boundary_segments(keys, xe, ye)}
    assert got == {
        ((2.0, 0.0), (2.0, 1.0)),  # 1 | 2, bottom row
        ((1.0, 1.0), (1.0, 2.0)),  # 1 | -3, top row
        ((2.0, 1.0), (2.0, 2.0)),  # -3 | 2
        ((1.0, 1.0), (2.0, 1.0)),  # 1 over -3
    }
    pending = np.array([[1, PENDING], [2, 2]])
    got = {tuple(map(tuple, s)) for s in maps_mod.boundary_segments(pending, xe[:3], ye)}
    assert got == {((0.0, 1.0), (1.0, 1.0))}


def test_map_file_names(map_store, tmp_path):
    with open_store(map_store) as reader:
        paths = maps_mod.render(reader, tmp_path, "png")
    assert [p.name for p in paths] == ["map_forward.png"]
    names = ["ζ = 0.05/forward", "ζ = 0.05/backward", "a/b", "a b"]
    stems = maps_mod.stems(names)
    assert stems[:3] == [f"map_{safe_filename(n)}" for n in names[:3]]
    assert stems[0] != stems[1]
    assert len(set(stems)) == 4  # 'a/b' and 'a b' clean to one name: made unique
    assert stems[3].startswith(stems[2])


# ------------------------------------------------------------------------------ files


# png in `make test`; the vector formats (slower to write) in `make test-slow`
@pytest.mark.parametrize(
    "fmt",
    [
        "png",
        pytest.param("pdf", marks=pytest.mark.slow),
        pytest.param("svg", marks=pytest.mark.slow),
    ],
)
def test_every_kind_writes_every_format(cases_store, map_store, tmp_path, fmt):
    written = []
    with open_store(cases_store) as reader:
        written += spec_mod.render(reader, tmp_path, fmt)
        written += scalo_mod.render(reader, tmp_path, fmt)
    with open_store(map_store) as reader:
        written += maps_mod.render(reader, tmp_path, fmt)
    names = sorted(p.name for p in written)
    assert names == sorted(
        [f"spectrum_{i}.{fmt}" for i in (0, 1)]
        + [f"scalogram_{i}.{fmt}" for i in (0, 1)]
        + [f"map_forward.{fmt}"]
    )
    for path in written:
        head = path.read_bytes()[:400]
        assert MAGIC[fmt] in head, path
        if fmt == "svg":  # vector output, the heat maps and the scalogram as embedded images
            assert b"<path" in path.read_bytes()


def test_nothing_to_draw_gives_no_files(cases_store, map_store, tmp_path):
    lines_only = write_store(
        tmp_path / "lines.h5", lines=[synthetic_line("forward", np.linspace(0.5, 1.5, 11))]
    )
    no_spectra = write_store(
        tmp_path / "pts.h5", points=Points([ellipse_history(0, {"backlash": 0.9})])
    )
    for store in (lines_only, no_spectra):
        with open_store(store) as reader:
            for name, mod in MODULES.items():
                assert mod.render(reader, tmp_path / name, "png") == [], (store, name)
    with open_store(map_store) as reader:  # no kept points
        assert spec_mod.render(reader, tmp_path, "png") == []
        assert scalo_mod.render(reader, tmp_path, "png") == []
    with open_store(cases_store) as reader:  # no maps
        assert maps_mod.render(reader, tmp_path, "png") == []
    assert not any(tmp_path.glob("*/*.png"))
