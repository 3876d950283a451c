"""Figures of sweep lines and kept points (gearsweep.plot) from stores built by the real writer."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from store_builders import (
    FAIL_MESSAGE,
    FAIL_STATUS,
    TAU,
    Points,
    ellipse_history,
    stochastic_record,
    synthetic_line,
    write_store,
)

from gearsweep.plot import KINDS, render
from gearsweep.plot import bifurcation as bif_mod
from gearsweep.plot import phase as phase_mod
from gearsweep.plot import rms as rms_mod
from gearsweep.plot.layers import Sweep, chaotic_spans, state_symbol, sweep_chaos
from gearsweep.store import StoreError, open_store

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MAGIC = {"png": PNG_MAGIC, "pdf": b"%PDF", "svg": b"<svg"}
N = 41
STEP = 0.025  # of the value grid 0.5 .. 1.5
FAILED_RANK = 30  # sorted-order rank of the failed row (forward only)


def _values():
    return np.linspace(0.5, 1.5, N)


def _both_lines(backward_chaos=(15, 25), **forward):
    """forward + backward, 2 observables, chaos over sorted ranks 15..24, forward fails at 30."""
    v = _values()
    fwd = synthetic_line("forward", v, failed=(FAILED_RANK,), seed=1, **forward)
    bwd = synthetic_line("backward", v[::-1].copy(), chaos=backward_chaos, seed=2)
    return [fwd, bwd]


def _points(backlashes, omega=1.0, **kw):
    return Points(
        [
            ellipse_history(i, {"zeta": 0.05, "omega": omega, "backlash": b}, 1.0 + i, omega, **kw)
            for i, b in enumerate(backlashes)
        ]
    )


@pytest.fixture
def both_store(tmp_path):
    return write_store(tmp_path / "sbg_backlash.h5", lines=_both_lines())


@pytest.fixture
def independent_store(tmp_path):
    """independent only, one observable without symbol or unit, k = 0."""
    line = synthetic_line(
        "independent",
        np.linspace(0.1, 0.9, 21),
        n_obs=1,
        k=0,
        parameter="force_mean",
        symbol="force_mean",
        observables=("mesh_displacement",),
        observable_symbols=("",),
        observable_units=("-",),
    )
    return write_store(tmp_path / "indep.h5", "indep_study", lines=[line])


@pytest.fixture
def points_store(tmp_path):
    return write_store(tmp_path / "pts.h5", "pts_study", points=_points([0.9, 1.9]))


def _png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_MAGIC
    return struct.unpack(">II", head[16:24])


def _sweep(path) -> Sweep:
    with open_store(path) as reader:
        return Sweep.read(reader)


def _legend(fig) -> list[str]:
    return [t.get_text() for t in fig.legends[0].get_texts()]


# ------------------------------------------------------------------------------ render()


def test_render_png_both_directions(both_store):
    paths = render(both_store)
    out = both_store.parent / "sbg_backlash"
    assert paths == [
        out / "bifurcation.png",
        out / "bifurcation_mesh_velocity.png",
        out / "bifurcation_classes.png",
        out / "bifurcation_classes_mesh_velocity.png",
        out / "rms.png",
    ]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 10_000
    for p in (paths[0], paths[1], paths[4]):
        assert _png_size(p) == (1400, 1200)  # 7 x 6 in at 200 dpi


def test_render_open_reader_and_study_folder(both_store, tmp_path):
    # the command line passes an open reader; the default folder is named by the study
    path = write_store(tmp_path / "file_name.h5", "the_study", lines=_both_lines())
    with open_store(path) as reader:
        paths = render(reader, kinds="rms")
        assert reader.header().study == "the_study"  # still open
    assert paths == [tmp_path / "the_study" / "rms.png"]


def test_render_independent_without_lyapunov(independent_store, tmp_path):
    out = tmp_path / "figs" / "nested"
    paths = render(independent_store, out_dir=out)
    assert paths == [out / "bifurcation.png", out / "bifurcation_classes.png", out / "rms.png"]
    for p in (paths[0], paths[2]):
        assert _png_size(p) == (1400, 1200)


@pytest.mark.parametrize("fmt, magic", [("pdf", b"%PDF"), ("svg", b"<svg"), ("PNG", PNG_MAGIC)])
def test_render_formats(both_store, tmp_path, fmt, magic):
    paths = render(both_store, out_dir=tmp_path / fmt, fmt=fmt, kinds=["bifurcation"])
    assert [p.name for p in paths] == [
        f"bifurcation.{fmt.lower()}",
        f"bifurcation_mesh_velocity.{fmt.lower()}",
    ]
    for p in paths:
        data = p.read_bytes()
        assert magic in data[:400]
        assert len(data) < 1_500_000  # rasterized dots keep the vector files small


@pytest.mark.parametrize("fmt", ["png", "pdf", "svg"])
def test_every_kind_in_every_format(tmp_path, fmt):
    path = write_store(
        tmp_path / "all.h5",
        lines=_both_lines(),
        points=_points([0.9, 1.9]),
        stochastic=stochastic_record(n=40),
    )
    out = tmp_path / fmt
    paths = render(path, out_dir=out, fmt=fmt)
    stems = ["bifurcation", "bifurcation_mesh_velocity"]
    stems += ["bifurcation_classes", "bifurcation_classes_mesh_velocity", "rms", "phase_0"]
    stems += ["phase_1"]
    stems += ["critical_variance", "chaotic_index", "lle_histograms"]
    assert paths == [out / f"{s}.{fmt}" for s in stems]
    for p in paths:
        assert MAGIC[fmt] in p.read_bytes()[:400]


def test_kinds_filter(both_store, tmp_path):
    assert [p.name for p in render(both_store, tmp_path / "a", kinds=["rms"])] == ["rms.png"]
    assert [p.name for p in render(both_store, tmp_path / "b", kinds="rms")] == ["rms.png"]
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["rms.png"]
    assert list(KINDS) == [
        "bifurcation",
        "bifurcation_classes",
        "chaos_indicators",
        "rms",
        "waterfall",
        "map",
        "phase",
        "spectrum",
        "scalogram",
        "critical_variance",
        "chaotic_index",
        "lle_histograms",
    ]


def test_unknown_kind_and_format(both_store, tmp_path):
    with pytest.raises(ValueError, match="bifurcation"):
        render(both_store, tmp_path / "x", kinds=["bifurcation", "phase_portrait"])
    with pytest.raises(ValueError, match="png"):
        render(both_store, tmp_path / "x", fmt="jpg")
    assert not (tmp_path / "x").exists()


def test_store_without_sweep(tmp_path):
    path = write_store(tmp_path / "stoch.h5", stochastic=stochastic_record("quadrature"))
    assert render(path, kinds=["bifurcation", "rms", "phase"]) == []
    assert not (tmp_path / "stoch").exists()


def test_empty_store(tmp_path):
    path = write_store(tmp_path / "empty.h5")
    assert render(path) == []
    assert not (tmp_path / "empty").exists()


def test_newer_schema_refused(tmp_path):
    path = write_store(tmp_path / "new.h5", lines=_both_lines(), schema_version=99)
    with pytest.raises(StoreError, match="schema 99"):
        render(path)


# ------------------------------------------------------------------------------ figure content


def test_bifurcation_figure_content(both_store):
    sweep = _sweep(both_store)
    assert [ln.name for ln in sweep.lines] == ["forward", "backward"]
    assert sweep.xlabel == "backlash b"  # dimensionless: no unit
    assert sweep.n_failed == 1 and sweep.n_pending == 0
    fig = bif_mod.figure(sweep, 0)
    top, bottom = fig.axes
    assert top.get_ylabel() == "mesh displacement λ [b_c]"
    assert bottom.get_xlabel() == "backlash b"
    assert "LLE" in bottom.get_ylabel() and "[1/τ]" in bottom.get_ylabel()
    title = fig.get_suptitle()
    assert "sbg_backlash" in title and "sbg_mesh" in title and "1 failed point" in title
    assert "pending" not in title
    assert _legend(fig) == ["forward", "backward", "chaotic", "failed (1)"]
    # the chaotic run (sorted ranks 15..24) is shaded, half a step either side
    lo, hi = 0.5 + 14.5 * STEP, 0.5 + 24.5 * STEP
    assert any(abs(p.get_x() - lo) < 1e-12 for p in top.patches)
    assert any(abs(p.get_x() + p.get_width() - hi) < 1e-12 for p in bottom.patches)
    # no Poincaré dots at the forward line's failed row (the backward line has some there)
    forward_dots, backward_dots = top.lines[0].get_xdata(), top.lines[1].get_xdata()
    failed_value = 0.5 + FAILED_RANK * STEP
    assert not np.isclose(forward_dots, failed_value).any()
    assert np.isclose(backward_dots, failed_value).any()


def test_chaos_shading_when_lines_differ(tmp_path):
    # backward chaotic one step further left: the common range + a "backward only" sliver
    path = write_store(tmp_path / "differ.h5", lines=_both_lines(backward_chaos=(14, 25)))
    sweep = _sweep(path)
    layers = sweep_chaos(sweep)
    assert [layer.label for layer in layers] == ["chaotic", "chaotic (backward only)"]
    assert np.allclose(layers[0].spans, [(0.5 + 14.5 * STEP, 0.5 + 24.5 * STEP)])
    assert np.allclose(layers[1].spans, [(0.5 + 13.5 * STEP, 0.5 + 14.5 * STEP)])
    assert "chaotic (backward only)" in _legend(bif_mod.figure(sweep, 0))


def test_independent_figures_content(independent_store):
    sweep = _sweep(independent_store)
    assert sweep.xlabel == "force mean"  # the symbol is the name: said once
    fig = bif_mod.figure(sweep, 0)
    assert len(fig.axes) == 1  # k == 0: no LLE panel
    assert "failed" not in fig.get_suptitle()
    assert _legend(fig) == ["chaotic"]
    rfig = rms_mod.figure(sweep)
    assert len(rfig.axes) == 1
    assert rfig.axes[0].get_ylabel() == "RMS mesh displacement"


def test_rms_figure_units(both_store):
    fig = rms_mod.figure(_sweep(both_store))
    assert [ax.get_ylabel() for ax in fig.axes] == ["RMS λ [b_c]", "RMS λ' [b_c ω_n]"]
    assert fig.axes[0].get_title(loc="left") == "mesh displacement λ"
    assert _legend(fig)[-1] == "failed (1)"


def test_partial_store_pending_rows(tmp_path):
    # an unfinished run: the forward line computed up to rank 33 (one failure at 30), the
    # backward line from the top down to rank 20; the rest pending (fill values in the store)
    v = _values()
    fwd = synthetic_line("forward", v, failed=(FAILED_RANK,), pending=tuple(range(34, N)))
    bwd = synthetic_line("backward", v[::-1].copy(), pending=tuple(range(20)), seed=2)
    path = write_store(tmp_path / "run.h5", "run_study", lines=[fwd, bwd], finish=False)
    assert path.name == "run.h5.partial"
    paths = render(tmp_path / "run.h5")
    assert [p.name for p in paths] == [
        "bifurcation.png",
        "bifurcation_mesh_velocity.png",
        "bifurcation_classes.png",
        "bifurcation_classes_mesh_velocity.png",
        "rms.png",
    ]
    assert paths[0].parent == tmp_path / "run_study"
    sweep = _sweep(tmp_path / "run.h5")
    assert sweep.n_failed == 1 and sweep.n_pending == (N - 34) + 20
    fig = bif_mod.figure(sweep, 0)
    title = fig.get_suptitle()
    assert "1 failed point" in title and f"{N - 34 + 20} of {2 * N} points pending" in title
    assert _legend(fig)[-1] == "failed (1)"
    top, bottom = fig.axes
    crosses = [ln for ln in bottom.lines if ln.get_marker() == "x"]
    assert len(crosses) == 1 and np.allclose(crosses[0].get_xdata(), [0.5 + FAILED_RANK * STEP])
    # nothing drawn at a value no line has computed (ranks 34.. forward, ..19 backward)
    dots = [(ln.get_xdata(), ln.get_color()) for ln in top.lines]
    fwd_x, bwd_x = dots[0][0], dots[1][0]
    assert fwd_x.max() <= 0.5 + 33 * STEP + 1e-12 and bwd_x.min() >= 0.5 + 20 * STEP - 1e-12
    lle = [ln.get_ydata() for ln in bottom.lines if len(ln.get_xdata()) == N]
    assert np.isnan(lle[0][34:]).all() and np.isnan(lle[1][:20]).all()
    # the chaotic run (15..24): the backward line has computed only 20..24 of it, and its
    # chaos stops at its last computed value (beyond it nothing is known)
    layers = sweep_chaos(sweep)
    assert [layer.label for layer in layers] == ["chaotic", "chaotic (forward only)"]
    assert np.allclose(layers[0].spans, [(0.5 + 20 * STEP, 0.5 + 24.5 * STEP)])
    assert np.allclose(layers[1].spans, [(0.5 + 14.5 * STEP, 0.5 + 20 * STEP)])


# ------------------------------------------------------------------------------ chaotic_spans


def test_chaotic_spans_middle_run():
    v = np.array([0.0, 1.0, 2.0, 3.0, 4.0, 5.0])
    c = np.array([0, 0, 1, 1, 0, 0], dtype=bool)
    assert chaotic_spans(v, c) == [(1.5, 3.5)]


def test_chaotic_spans_unsorted_and_uneven():
    v = np.array([4.0, 0.0, 3.0, 1.0, 2.0, 6.0])  # sorted: 0 1 2 3 4 6
    c = np.array([1, 0, 0, 0, 1, 0], dtype=bool)  # chaotic at 4 and 2
    assert chaotic_spans(v, c) == [(1.5, 2.5), (3.5, 5.0)]
    # backward (decreasing) order gives the same spans as forward
    w = np.linspace(0.0, 1.0, 11)
    cw = (w > 0.25) & (w < 0.65)
    assert chaotic_spans(w[::-1], cw[::-1]) == chaotic_spans(w, cw)
    assert np.allclose(chaotic_spans(w, cw), [(0.25, 0.65)])


def test_chaotic_spans_ends_single_and_empty():
    v = np.array([0.0, 1.0, 2.0, 3.0, 4.0])
    assert chaotic_spans(v, np.array([1, 1, 0, 0, 1], bool)) == [(0.0, 1.5), (3.5, 4.0)]
    assert chaotic_spans(v, np.ones(5, bool)) == [(0.0, 4.0)]
    assert chaotic_spans(v, np.zeros(5, bool)) == []
    assert chaotic_spans(v, np.array([0, 0, 1, 0, 0], bool)) == [(1.5, 2.5)]
    assert chaotic_spans(np.array([0.7]), np.array([True])) == [(0.7, 0.7)]
    assert chaotic_spans(np.array([]), np.array([], bool)) == []
    # isolated chaotic points are separate spans; adjacent ones merge
    assert chaotic_spans(v, np.array([0, 1, 0, 1, 0], bool)) == [(0.5, 1.5), (2.5, 3.5)]


def test_chaotic_spans_nan_and_mismatch():
    v = np.array([0.0, np.nan, 1.0, 2.0])
    assert chaotic_spans(v, np.array([0, 1, 1, 0], bool)) == [(0.5, 1.5)]
    with pytest.raises(ValueError):
        chaotic_spans(np.arange(3.0), np.ones(2, bool))


def test_state_symbol():
    assert [state_symbol(n) for n in ("lambda", "lambda_dot", "theta_ddot")] == ["λ", "λ'", "θ''"]
    assert [state_symbol(n) for n in ("x", "gear_angle", "Omega", "_dot")] == [
        "x",
        "gear angle",
        "Ω",
        "dot",
    ]


# ------------------------------------------------------------------------------ phase (/points)


def test_phase_files_written(points_store, tmp_path):
    out = tmp_path / "figs"
    paths = render(points_store, out_dir=out, kinds="phase")
    assert paths == [out / "phase_0.png", out / "phase_1.png"]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 10_000
        assert _png_size(p) == (2000, 920)  # 10 x 4.6 in at 200 dpi
    # all kinds: the store has no sweep, so only the phase figures
    assert [p.name for p in render(points_store, out_dir=tmp_path / "all")] == [
        "phase_0.png",
        "phase_1.png",
    ]
    pdf = render(points_store, out_dir=tmp_path / "pdf", fmt="pdf", kinds=["phase"])
    assert [p.name for p in pdf] == ["phase_0.pdf", "phase_1.pdf"]
    assert b"%PDF" in pdf[0].read_bytes()[:400]


def test_no_points_no_phase_files(both_store, tmp_path):
    assert render(both_store, out_dir=tmp_path / "x", kinds="phase") == []
    assert not (tmp_path / "x").exists()
    names = [p.name for p in render(both_store, out_dir=tmp_path / "y")]
    assert not any(n.startswith("phase") for n in names)


def test_sweep_and_points_store(tmp_path):
    path = write_store(tmp_path / "sp.h5", lines=_both_lines(), points=_points([0.9, 1.9]))
    names = [p.name for p in render(path, out_dir=tmp_path / "z")]
    assert names == [
        "bifurcation.png",
        "bifurcation_mesh_velocity.png",
        "bifurcation_classes.png",
        "bifurcation_classes_mesh_velocity.png",
        "rms.png",
        "phase_0.png",
        "phase_1.png",
    ]
    with open_store(path) as reader:
        swept, symbols = phase_mod.parameter_symbols(reader)
    assert swept == "backlash" and symbols == {"backlash": "b"}


def test_stroboscopic_interpolated_between_samples():
    T = TAU
    dt = T / 23.3
    t = 3 * T + dt * np.arange(1, 600)
    state = np.column_stack([np.cos(t), -np.sin(t)])
    tk, yk = phase_mod.stroboscopic(t, state, T)
    k = np.arange(4, int(t[-1] // T) + 1)
    assert np.allclose(tk, k * T)
    # nearest samples are up to half a spacing off; the cubic is within ~dt^4
    assert np.max(np.abs(yk - [1.0, 0.0])) < 2e-3
    # an exact hit keeps the sample; none outside the samples' span
    t2 = np.linspace(0.0, 2 * T, 9)
    tk2, yk2 = phase_mod.stroboscopic(t2, np.column_stack([t2, t2**2]), T)
    assert np.allclose(tk2, [0.0, T, 2 * T]) and np.allclose(yk2[:, 1], tk2**2)
    assert phase_mod.stroboscopic(t2, t2[:, None], 100.0)[0].size == 1
    assert phase_mod.stroboscopic(np.empty(0), np.empty((0, 2)), T)[0].size == 0


def test_phase_figure_content(points_store):
    with open_store(points_store) as reader:
        points = reader.points()
    assert [p.index for p in points] == [0, 1]
    assert phase_mod.forcing_period(points[0]) == pytest.approx(TAU)
    assert phase_mod.title_params(points, points[0], None) == ["zeta", "omega", "backlash"]
    assert phase_mod.title_params(points, points[0], "backlash")[0] == "backlash"
    assert phase_mod.state_labels(points[0]) == ["λ", "λ'"]
    text = [phase_mod.param_text("backlash", 0.9, {"backlash": "b"})]
    fig = phase_mod.figure(points[0], "pts_study", text)
    ax_ph, ax_ts = fig.axes
    assert (ax_ph.get_xlabel(), ax_ph.get_ylabel()) == ("λ", "λ'")
    assert ax_ts.get_ylabel() == "λ" and ax_ts.get_xlabel() == "time [τ]"
    assert "T = 6.283 τ" in ax_ts.get_title(loc="left")
    title = fig.get_suptitle()
    assert "pts_study" in title and "point 0: backlash b = 0.9" in title
    assert "period-1" in title and "LLE λ1 = -0.03 1/τ" in title
    # the stroboscopic points sit at (a, 0) on the ellipse
    strobe = ax_ph.lines[1].get_xydata()
    assert strobe.shape[0] > 100 and np.allclose(strobe, [1.0, 0.0], atol=2e-3)
    # time series: the last ~10 periods only
    t_shown = ax_ts.lines[0].get_xdata()
    assert t_shown[-1] - t_shown[0] == pytest.approx(10 * TAU, abs=TAU / 23.3)


def test_phase_uses_the_stored_forcing_period(tmp_path):
    # the history turns at ω = 1.3 and the stored T is 2π/1.3, while params say omega = 1.0:
    # 2π/omega would smear the stroboscopic points round the ellipse
    omega, T = 1.3, TAU / 1.3
    params = {"omega": 1.0, "backlash": 0.9}
    points = Points([ellipse_history(0, params, 2.0, omega, forcing_period=T)])
    path = write_store(tmp_path / "T.h5", points=points)
    with open_store(path) as reader:
        (point,) = reader.points()
    assert point.forcing_period == pytest.approx(T) and point.params["omega"] == 1.0
    fig = phase_mod.figure(point, "T", [])
    strobe = fig.axes[0].lines[1].get_xydata()
    assert np.allclose(strobe, [2.0, 0.0], atol=5e-3)
    tk = fig.axes[1].lines[1].get_xdata()
    assert np.allclose(np.diff(tk), T)
    assert f"T = {T:.4g} τ" in fig.axes[1].get_title(loc="left")


def test_phase_failed_and_pending_points(tmp_path):
    histories = [
        ellipse_history(0, {"omega": 2.0, "backlash": 0.5}, omega=2.0),
        ellipse_history(1, {"omega": 2.0, "backlash": 0.7}, status=FAIL_STATUS),
        ellipse_history(2, {"omega": 2.0, "backlash": 0.9}, omega=2.0),
    ]
    points = Points(histories, pending={2}, component=("x", "v"))
    path = write_store(tmp_path / "other.h5", points=points, model="no_such_model", finish=False)
    paths = render(path, out_dir=tmp_path / "o", kinds="phase")
    assert [p.name for p in paths] == ["phase_0.png", "phase_1.png"]  # 2 is not computed
    with open_store(path) as reader:
        points = reader.points()
    assert phase_mod.state_labels(points[0]) == ["x", "v"]
    assert phase_mod.forcing_period(points[0]) == pytest.approx(np.pi)
    assert phase_mod.forcing_period(points[1]) is None  # failed: NaN stored
    fig = phase_mod.figure(points[1], "other", ["backlash = 0.7"])
    assert f"failed: {FAIL_MESSAGE}" in fig.get_suptitle()
    assert any("no finite samples" in t.get_text() for t in fig.axes[0].texts)


def test_diverged_points_are_marked_apart_from_failures(tmp_path):
    """A row whose response grew without bound (status RUNAWAY, motion "diverged") is a
    result: counted as diverged, not failed, marked by its own triangle on the bifurcation
    figures, and left out of the lines (its samples and RMS are not drawn)."""
    from gearsweep.plot import bifurcation_classes as classes_mod

    v = _values()
    lines = [synthetic_line("forward", v, diverged=(FAILED_RANK,), seed=1)]
    sweep = _sweep(write_store(tmp_path / "div.h5", lines=lines))
    assert sweep.n_failed == 0 and sweep.n_diverged == 1
    assert "1 diverged point" in sweep.title() and "failed" not in sweep.title()
    fig = bif_mod.figure(sweep, 0)
    assert _legend(fig)[-1] == "diverged (1)" and "failed (1)" not in _legend(fig)
    diverged_value = 0.5 + FAILED_RANK * STEP
    assert not np.isclose(fig.axes[0].lines[0].get_xdata(), diverged_value).any()
    fig = classes_mod.figure(sweep, 0, sweep.lines)
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "diverged (1)" in labels and not any(t.startswith("failed") for t in labels)
    x, y = rms_mod.row_series(sweep.lines[0], sweep.lines[0].rms[:, 0])
    assert np.isnan(y[np.isclose(x, diverged_value)]).all()


def test_robust_range_cuts_a_few_far_values(tmp_path):
    """A response that grows towards divergence near one point must not squash the rest of
    the diagram: the axis keeps the bulk of the samples and says how many lie beyond."""
    import matplotlib.pyplot as plt

    from gearsweep.plot.layers import robust_ylim

    fig, ax = plt.subplots()
    bulk = np.linspace(0.0, 5.0, 1000)
    ax.plot(np.r_[bulk, 6000.0], ".")
    assert robust_ylim(ax, np.r_[bulk, 6000.0]) == 1
    lo, hi = ax.get_ylim()
    assert lo < 0.02 and 4.98 < hi < 6.0
    assert "1 value beyond the axis (to 6e+03)" in [t.get_text() for t in ax.texts]
    fig2, ax2 = plt.subplots()
    ax2.plot(bulk, ".")
    before = ax2.get_ylim()
    assert robust_ylim(ax2, bulk) == 0 and ax2.get_ylim() == before
    plt.close(fig)
    plt.close(fig2)
