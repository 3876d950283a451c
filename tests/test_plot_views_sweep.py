"""Figures of sweeps with cases, motion classes, the 0–1 test and spectra: bifurcation (class
strip, case overlay), bifurcation_classes, chaos_indicators, waterfall and rms, on the real
store of tests.analysis_stores.CASES_STUDY (``cases_store``) and synthetic stores."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib import colors as mcolors
from matplotlib.collections import QuadMesh
from store_builders import synthetic_line, write_store

from gearsweep.analysis.classify import CHAOTIC, PERIODIC
from gearsweep.plot import bifurcation as bif_mod
from gearsweep.plot import bifurcation_classes as classes_mod
from gearsweep.plot import indicators as ind_mod
from gearsweep.plot import rms as rms_mod
from gearsweep.plot import waterfall as wf_mod
from gearsweep.plot.layers import Sweep, chaos_layers, safe_filename
from gearsweep.plot.motion_classes import (
    PENDING,
    class_key,
    key_color,
    key_label,
    legend_order,
)
from gearsweep.store import open_store

MAGIC = {"png": b"\x89PNG\r\n\x1a\n", "pdf": b"%PDF", "svg": b"<svg"}
CASES = ("ζ = 0.05", "ζ = 0.04")
LINES = ("ζ = 0.05/forward", "ζ = 0.05/backward", "ζ = 0.04/forward", "ζ = 0.04/backward")


def _sweep(path) -> Sweep:
    with open_store(path) as reader:
        return Sweep.read(reader)


def _texts(legend) -> list[str]:
    return [t.get_text() for t in legend.get_texts()]


def _rgba(colors) -> np.ndarray:
    return np.asarray([mcolors.to_rgba(c) for c in colors])


def _keys(line) -> np.ndarray:
    """Class keys straight from the stored codes: failed 0, not computed PENDING."""
    keys = class_key(line.motion, line.period)
    keys[line.done & (line.status != 0)] = 0
    keys[~line.done] = PENDING
    return keys


def _disagreeing(line) -> np.ndarray:
    """The rows where LLE class and 0–1 test disagree, from the stored fields."""
    k = np.asarray(line.zero_one, dtype=float)
    valid = line.done & (line.status == 0) & np.isfinite(k)
    with np.errstate(invalid="ignore"):
        return valid & ((line.motion == CHAOTIC) != (k > 0.5))


@pytest.fixture(scope="module")
def cases(cases_store) -> Sweep:
    return _sweep(cases_store)


@pytest.fixture
def plain_store(tmp_path):
    """forward + backward without cases, spectra or 0–1 test; forward fails at rank 30 and
    is pending from rank 36 on (an unfinished run)."""
    v = np.linspace(0.5, 1.5, 41)
    fwd = synthetic_line("forward", v, failed=(30,), pending=tuple(range(36, 41)), seed=1)
    bwd = synthetic_line("backward", v[::-1].copy(), seed=2)
    return write_store(tmp_path / "plain.h5", lines=[fwd, bwd], finish=False)


# ------------------------------------------------------------------------------ the store


def test_cases_store_layout(cases):
    # what the other tests rely on: two cases, both directions, the 0–1 test and spectra
    assert [ln.name for ln in cases.lines] == list(LINES)
    assert [ln.case for ln in cases.lines] == [c for c in CASES for _ in range(2)]
    assert all(ln.zero_one_test and ln.has_spectra for ln in cases.lines)
    assert sum(_disagreeing(ln).sum() for ln in cases.lines) >= 1  # something to mark


# ------------------------------------------------------------------------------ colours, legends


def test_case_colours_and_styles(cases, plain_store):
    colors, styles = cases.colors, cases.styles
    assert len(set(colors)) == 4
    assert colors[0] != colors[2]  # the two cases' forward lines differ
    for fwd, bwd in ((0, 1), (2, 3)):  # backward: the case's colour, lighter, dashed
        assert sum(mcolors.to_rgb(colors[bwd])) > sum(mcolors.to_rgb(colors[fwd]))
        assert (styles[fwd], styles[bwd]) == ("-", "--")
    # one case (the default study): forward blue, backward orange, solid, as before
    plain = _sweep(plain_store)
    assert [ln.name for ln in plain.lines] == ["forward", "backward"]
    assert plain.colors == ["#1f77b4", "#ff7f0e"] and plain.styles == ["-", "-"]


def test_bifurcation_legend_names_cases(cases):
    fig = bif_mod.figure(cases, 0)
    labels = _texts(fig.legends[0])
    assert labels[:4] == [
        "ζ = 0.05, forward",
        "ζ = 0.05, backward",
        "ζ = 0.04, forward",
        "ζ = 0.04, backward",
    ]
    assert all(case in label for case, label in zip(np.repeat(CASES, 2), labels, strict=False))
    # more than two lines: common chaos and chaos in some lines only, never "<line> only"
    assert set(labels[4:]) <= {"chaotic (every line)", "chaotic (some lines)"}
    assert "chaotic (every line)" in labels
    # the dots and the LLE curves are in the lines' colours and styles
    top, lle = fig.axes
    assert _rgba([ln.get_color() for ln in top.lines]).tolist() == _rgba(cases.colors).tolist()
    curves = [ln for ln in lle.lines if len(ln.get_xdata()) == 11]
    assert [ln.get_linestyle() for ln in curves] == ["-", "--", "-", "--"]
    assert lle.get_xlabel() == "backlash b"


def test_chaos_layers_of_several_lines():
    a, b, c = [(0.0, 2.0)], [(1.0, 3.0)], [(1.5, 4.0)]
    layers = chaos_layers([("a", "#1f77b4", a), ("b", "#d95f02", b), ("c", "#2ca02c", c)])
    assert [ly.label for ly in layers] == ["chaotic (every line)", "chaotic (some lines)"]
    assert layers[0].spans == [(1.5, 2.0)]
    assert layers[1].spans == [(0.0, 1.5), (2.0, 4.0)]
    # two lines: as before
    two = chaos_layers([("forward", "#1f77b4", a), ("backward", "#ff7f0e", b)])
    assert [ly.label for ly in two] == [
        "chaotic",
        "chaotic (forward only)",
        "chaotic (backward only)",
    ]


def test_rms_overlays_cases(cases):
    fig = rms_mod.figure(cases)
    labels = _texts(fig.legends[0])
    assert labels[:4] == [ln.label for ln in cases.lines]
    (ax,) = fig.axes
    curves = [ln for ln in ax.lines if len(ln.get_xdata()) == 11]
    assert _rgba([ln.get_color() for ln in curves]).tolist() == _rgba(cases.colors).tolist()
    for curve, line in zip(curves, cases.lines, strict=True):
        assert np.allclose(curve.get_ydata(), line.rms[line.order, 0])
    assert ax.get_ylabel() == "RMS λ [b_c]"


# ------------------------------------------------------------------------------ class strip


def test_class_strip_cells_are_the_classes(cases):
    fig = bif_mod.figure(cases, 0)
    strip = bif_mod.strip_axes(fig)
    assert strip is not None and strip not in fig.axes  # a child of the LLE panel
    assert strip.get_xlabel() == "backlash b"
    ticks = [t.get_text() for t in strip.get_yticklabels()]
    assert ticks == [ln.label for ln in cases.lines]
    every = []
    for line in cases.lines:
        (cells,) = [c for c in strip.collections if c.get_gid() == line.name]
        keys = _keys(line)[np.argsort(line.values)]
        assert np.allclose(cells.get_facecolors(), _rgba([key_color(int(k)) for k in keys]))
        # one cell per point, centred on its value
        centres = [np.ptp(p.vertices[:, 0]) / 2 + p.vertices[:, 0].min() for p in cells.get_paths()]
        assert np.allclose(np.sort(centres), np.sort(line.values), atol=1e-9)
        every.append(keys)
    legend = _texts(strip.get_legend())
    assert legend[:-1] == [key_label(k) for k in legend_order(np.concatenate(every))]
    assert {"period-1", "chaotic"} <= set(legend)


def test_class_strip_disagreement(cases):
    expected = int(sum(_disagreeing(ln).sum() for ln in cases.lines))
    strip = bif_mod.strip_axes(bif_mod.figure(cases, 0))
    assert _texts(strip.get_legend())[-1] == f"LLE and 0–1 disagree: {expected} points"
    ticks = [ln for ln in strip.lines if ln.get_marker() == "|"]
    marked = sorted((float(x), float(y)) for ln in ticks for x, y in ln.get_xydata())
    want = sorted(
        (float(v), row + 0.5)
        for row, line in enumerate(cases.lines)
        for v in line.values[_disagreeing(line)]
    )
    assert len(marked) == expected and np.allclose(marked, want)


def test_class_strip_pending_failed_no_zero_one(plain_store):
    sweep = _sweep(plain_store)
    fig = bif_mod.figure(sweep, 0)
    strip = bif_mod.strip_axes(fig)
    fwd = sweep.lines[0]
    (cells,) = [c for c in strip.collections if c.get_gid() == "forward"]
    faces = cells.get_facecolors()
    assert np.allclose(faces[30], mcolors.to_rgba(key_color(0)))  # failed: red
    assert np.allclose(faces[36:], mcolors.to_rgba(key_color(PENDING)))  # pending: white
    assert np.allclose(faces[:15], mcolors.to_rgba(key_color(1)))  # period-1
    legend = _texts(strip.get_legend())
    assert legend == ["period-1", "period-2", "chaotic", "failed", "not computed"]
    assert not any("disagree" in t for t in legend)  # no 0–1 test in the store
    assert not fwd.zero_one_test
    # the figure legend is the one of every sweep figure
    assert _texts(fig.legends[0])[-1] == "failed (1)"


# ------------------------------------------------------------------------------ bifurcation_classes


def test_bifurcation_classes_panels(cases, cases_store, tmp_path):
    with open_store(cases_store) as reader:
        paths = classes_mod.render(reader, tmp_path, "png")
    assert paths == [tmp_path / "bifurcation_classes.png"]  # one Poincaré observable
    fig = classes_mod.figure(cases, 0)
    assert len(fig.axes) == 4
    assert [ax.get_title(loc="left") for ax in fig.axes] == [ln.label for ln in cases.lines]
    present = []
    for ax, line in zip(fig.axes, cases.lines, strict=True):
        keys = _keys(line)
        for dots in ax.lines:
            key = int(dots.get_gid().removeprefix("class "))
            assert mcolors.to_hex(dots.get_color()) == key_color(key)
            rows = keys == key
            assert np.isin(dots.get_xdata(), line.values[rows]).all()
            assert dots.get_xdata().size == np.isfinite(line.poincare[rows, :, 0]).sum()
            present.append(key)
        assert sorted({int(d.get_gid().split()[1]) for d in ax.lines}) == sorted(
            {int(k) for k in keys if k != 0 and k != PENDING}
        )
    assert _texts(fig.legends[0]) == [key_label(k) for k in legend_order(present)]
    assert fig.get_supylabel() == "mesh displacement λ [b_c]"
    assert fig.axes[-1].get_xlabel() == "backlash b"


def test_bifurcation_classes_many_lines_and_failed(tmp_path):
    v = np.linspace(0.5, 1.5, 21)
    lines = [
        synthetic_line(f"line{i}", v, chaos=(5 + i, 12), failed=(2,) if i == 3 else (), seed=i)
        for i in range(8)
    ]
    path = write_store(tmp_path / "many.h5", lines=lines)
    with open_store(path) as reader:
        paths = classes_mod.render(reader, tmp_path / "out", "png")
    names = [p.name for p in paths]
    assert names == [
        "bifurcation_classes.png",
        "bifurcation_classes_part2.png",
        "bifurcation_classes_mesh_velocity.png",
        "bifurcation_classes_mesh_velocity_part2.png",
    ]
    assert all(p.is_file() for p in paths)
    sweep = _sweep(path)
    parts = classes_mod.chunks(sweep.lines)
    assert [len(p) for p in parts] == [4, 4]
    assert all(len(p) <= classes_mod.MAX_PANELS for p in classes_mod.chunks(sweep.lines * 2))
    fig = classes_mod.figure(sweep, 0, parts[0])
    assert [ax.get_title(loc="left") for ax in fig.axes] == ["line0", "line1", "line2", "line3"]
    crosses = [ln for ln in fig.axes[3].lines if ln.get_marker() == "x"]
    assert len(crosses) == 1 and np.allclose(crosses[0].get_xdata(), [v[2]])
    assert _texts(fig.legends[0]) == ["period-1", "period-2", "chaotic", "failed (1)"]


# ------------------------------------------------------------------------------ chaos_indicators


def test_chaos_indicators_figure(cases, cases_store, tmp_path):
    with open_store(cases_store) as reader:
        assert ind_mod.render(reader, tmp_path, "png") == [tmp_path / "chaos_indicators.png"]
    fig = ind_mod.figure(cases)
    ax_lle, ax_k = fig.axes
    expected = int(sum(_disagreeing(ln).sum() for ln in cases.lines))
    assert ind_mod.n_disagree(cases) == expected
    labels = _texts(fig.legends[0])
    assert labels[:4] == [ln.label for ln in cases.lines]
    assert f"LLE and 0–1 disagree: {expected} points" in labels
    assert "K = 0.5 (0–1 threshold)" in labels
    assert f"disagree at {expected} points" in fig.get_suptitle()
    assert ax_k.get_ylabel() == "K (0–1 test on λ)" and "LLE" in ax_lle.get_ylabel()
    assert any(np.allclose(ln.get_ydata(), 0.5) for ln in ax_k.lines)  # the threshold
    # the K curves are the stored K; open red circles on both panels at the disagreements
    curves = [ln for ln in ax_k.lines if len(ln.get_xdata()) == 11]
    for curve, line in zip(curves, cases.lines, strict=True):
        assert np.allclose(curve.get_ydata(), line.zero_one[line.order])
    for ax, field in ((ax_lle, "lle"), (ax_k, "zero_one")):
        rings = [ln for ln in ax.lines if ln.get_markerfacecolor() == "none"]
        got = sorted(tuple(map(float, xy)) for ln in rings for xy in ln.get_xydata())
        want = sorted(
            (float(x), float(y))
            for line in cases.lines
            for x, y in zip(
                line.values[_disagreeing(line)],
                getattr(line, field)[_disagreeing(line)],
                strict=True,
            )
        )
        assert len(got) == expected and np.allclose(got, want)


def test_chaos_indicators_need_the_zero_one_test(plain_store, tmp_path):
    with open_store(plain_store) as reader:
        assert ind_mod.render(reader, tmp_path / "x", "png") == []
    assert not (tmp_path / "x").exists()


# ------------------------------------------------------------------------------ waterfall


def test_waterfall_image_is_the_spectrum(cases):
    for line in cases.lines:
        for i, unit in enumerate(("b_c", "b_c ω_n")):
            fig = wf_mod.figure(cases, line, i)
            ax, bar = fig.axes
            (mesh,) = [c for c in ax.collections if isinstance(c, QuadMesh)]
            data = np.ma.getdata(mesh.get_array()).reshape(line.n, line.frequency.size)
            spectrum = line.spectrum[np.argsort(line.values), i, :]
            positive = spectrum > 0
            assert positive.mean() > 0.99
            assert np.array_equal(data[positive], spectrum[positive])
            assert isinstance(mesh.norm, mcolors.LogNorm)
            assert mesh.norm.vmax == pytest.approx(spectrum.max())
            assert mesh.norm.vmin == pytest.approx(spectrum.max() * wf_mod.DYNAMIC_RANGE)
            assert bar.get_ylabel().endswith(f"[{unit}]") and "amplitude" in bar.get_ylabel()
            assert ax.get_xlabel().startswith("order") and ax.get_ylabel() == "backlash b"
            marks = sorted(ln.get_xdata()[0] for ln in ax.lines)
            assert marks == [1.0, 2.0, 3.0, 4.0]  # max_harmonic 4
            assert line.label in fig.get_suptitle()


def test_waterfall_3d_lines(cases):
    line = cases.lines[3]
    fig = wf_mod.figure_3d(cases, line, 0)
    (ax,) = fig.axes
    assert ax.name == "3d"
    spectra = [ln for ln in ax.lines if ln.get_gid() is not None]
    assert len(spectra) == line.n <= wf_mod.MAX_3D_LINES
    order = np.argsort(line.values)
    spectrum = line.spectrum[order, 0, :]
    floor = spectrum.max() * wf_mod.DYNAMIC_RANGE
    keys = _keys(line)[order]
    for r, curve in enumerate(spectra):
        x, y, z = curve.get_data_3d()
        assert np.allclose(y, line.values[order][r]) and np.allclose(x, line.frequency)
        assert np.allclose(z, np.log10(np.maximum(spectrum[r], floor)))
        assert mcolors.to_hex(curve.get_color()) == key_color(int(keys[r]))
    assert _texts(fig.legends[0]) == [key_label(k) for k in legend_order(keys)]


def test_waterfall_files(cases_store, tmp_path):
    with open_store(cases_store) as reader:
        paths = wf_mod.render(reader, tmp_path, "png")
    stems = [
        f"{safe_filename(n)}_{o}" for n in LINES for o in ("mesh_displacement", "mesh_velocity")
    ]
    assert stems[0] == "zeta_0.05_forward_mesh_displacement"
    assert [p.name for p in paths] == [
        f"{kind}_{stem}.png" for stem in stems for kind in ("waterfall", "waterfall3d")
    ]


def test_waterfall_needs_spectra(plain_store, tmp_path):
    with open_store(plain_store) as reader:
        assert wf_mod.render(reader, tmp_path / "x", "png") == []
    assert not (tmp_path / "x").exists()


def test_safe_filename_greek():
    assert safe_filename("ζ = 0.05/forward") == "zeta_0.05_forward"
    assert safe_filename("mesh_velocity") == "mesh_velocity"
    assert safe_filename("Ω") == "omega"


# ------------------------------------------------------------------------------ every format


# png in `make test`; the vector formats (slower to write) in `make test-slow`
@pytest.mark.parametrize(
    "fmt",
    [
        "png",
        pytest.param("pdf", marks=pytest.mark.slow),
        pytest.param("svg", marks=pytest.mark.slow),
    ],
)
def test_new_kinds_in_every_format(cases_store, tmp_path, fmt):
    mods = (bif_mod, classes_mod, ind_mod, wf_mod, rms_mod)
    with open_store(cases_store) as reader:
        paths = [p for mod in mods for p in mod.render(reader, tmp_path, fmt)]
    names = {p.name for p in paths}
    for stem in ("bifurcation", "bifurcation_classes", "chaos_indicators", "rms"):
        assert f"{stem}.{fmt}" in names
    assert f"waterfall3d_zeta_0.04_backward_mesh_velocity.{fmt}" in names
    assert len(paths) == 4 + 16
    for p in paths:
        data = p.read_bytes()
        assert MAGIC[fmt] in data[:400]
        assert len(data) < 2_000_000


def test_motion_codes_used():
    # the class keys the strip uses follow the stored codes
    assert class_key(np.array([PERIODIC, CHAOTIC]), np.array([2, 0])).tolist() == [2, -3]
