"""Figures from synthetic result stores (gearsweep.plot)."""

from __future__ import annotations

import json
import struct

import h5py
import numpy as np
import pytest

from gearsweep.plot import KINDS, render
from gearsweep.plot import bifurcation as bif_mod
from gearsweep.plot import phase as phase_mod
from gearsweep.plot import rms as rms_mod
from gearsweep.plot._common import chaos_layers, chaotic_spans, read_sweep

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
MOTION_CODES = {
    "0": "failed",
    "1": "periodic",
    "2": "quasi_periodic",
    "3": "chaotic",
    "4": "unclassified",
}
STATUS_CODES = {"0": "ok", "2": "integration diverged"}

N = 41
CHAOS = slice(15, 25)  # sorted-order indices of the chaotic run
FAILED = 30  # sorted-order index of the failed point (forward only)


def _dataset(group, name, data, units="", description=""):
    ds = group.create_dataset(name, data=data)
    ds.attrs["units"] = units
    ds.attrs["description"] = description or name
    return ds


def _direction(group, name, values, n_obs, k, fail_index=None, max_points=24, seed=0):
    """One /sweep/<name> group; ``values`` in sweep order, chaos over CHAOS in sorted order."""
    rng = np.random.default_rng(seed)
    n = values.size
    sorted_pos = np.argsort(np.argsort(values))  # rank of each point in sorted order
    chaotic = (sorted_pos >= CHAOS.start) & (sorted_pos < CHAOS.stop)
    poincare = np.full((n, max_points, n_obs), np.nan)
    lyap = np.empty((n, k))
    motion = np.ones(n, dtype=np.int8)
    period = np.ones(n, dtype=np.int32)
    status = np.zeros(n, dtype=np.int32)
    for i, v in enumerate(values):
        if chaotic[i]:
            poincare[i, :, :] = rng.normal(v, 0.3, size=(max_points, n_obs))
            lyap[i] = 0.05 + 0.01 * rng.random(k)
            motion[i], period[i] = 3, 0
        else:
            per = 1 if sorted_pos[i] < CHAOS.start else 2
            pts = v + 0.2 * np.arange(per)
            poincare[i, :per, :] = pts[:, None] * (1 + np.arange(n_obs))[None, :]
            lyap[i] = -0.02 - 0.01 * rng.random(k)
            period[i] = per
    if fail_index is not None:
        i = int(np.flatnonzero(sorted_pos == fail_index)[0])
        poincare[i] = np.nan
        lyap[i] = np.nan
        motion[i], period[i], status[i] = 0, 0, 2
    with np.errstate(invalid="ignore"):
        counts = np.isfinite(poincare).sum(axis=1)
        rms = np.sqrt(np.nansum(poincare**2, axis=1) / np.where(counts, counts, np.nan))
    g = group.create_group(name)
    _dataset(g, "values", values, units="", description="swept parameter")
    _dataset(g, "poincare", poincare, description="stroboscopic samples")
    _dataset(g, "lyapunov", lyap, units="1/tau", description="leading Lyapunov exponents")
    _dataset(g, "rms", rms, description="RMS of each observable")
    m = _dataset(g, "motion", motion, description="motion class")
    m.attrs["motion_codes"] = json.dumps(MOTION_CODES)
    _dataset(g, "period", period, description="period in forcing periods")
    s = _dataset(g, "status", status, description="0 ok, else failure code")
    s.attrs["status_codes"] = json.dumps(STATUS_CODES)
    _dataset(g, "final_state", np.zeros((n, 2)), description="final state")


def _root(f, study, model="sbg_mesh"):
    f.attrs["study"] = study
    f.attrs["model"] = model
    f.attrs["config_yaml"] = f"study: {study}\nmodel:\n  name: {model}\n"
    f.attrs["gearsweep_version"] = "0.1.0"
    f.attrs["schema_version"] = 1
    f.attrs["created"] = "2024-01-01T00:00:00+00:00"
    f.attrs["elapsed_s"] = 1.5
    f.attrs["command"] = "gearsweep run test.yaml"


@pytest.fixture
def both_store(tmp_path):
    """forward + backward, 2 observables with labels, chaotic run in the middle, 1 failure."""
    path = tmp_path / "sbg_backlash.h5"
    values = np.linspace(0.5, 1.5, N)
    with h5py.File(path, "w") as f:
        _root(f, "sbg_backlash")
        sw = f.create_group("sweep")
        sw.attrs["parameter"] = "backlash"
        sw.attrs["parameter_label"] = "b"
        sw.attrs["observables"] = json.dumps(["mesh_displacement", "mesh_velocity"])
        sw.attrs["observable_labels"] = json.dumps(["λ", "λ'"])
        _direction(sw, "forward", values, n_obs=2, k=2, fail_index=FAILED, seed=1)
        _direction(sw, "backward", values[::-1].copy(), n_obs=2, k=2, seed=2)
    return path


@pytest.fixture
def independent_store(tmp_path):
    """independent only, one observable, k = 0, no label attributes."""
    path = tmp_path / "indep.h5"
    with h5py.File(path, "w") as f:
        _root(f, "indep_study")
        sw = f.create_group("sweep")
        sw.attrs["parameter"] = "force_mean"
        sw.attrs["observables"] = json.dumps(["mesh_displacement"])
        _direction(sw, "independent", np.linspace(0.1, 0.9, 21), n_obs=1, k=0)
    return path


def _png_size(path):
    head = path.read_bytes()[:24]
    assert head[:8] == PNG_MAGIC
    return struct.unpack(">II", head[16:24])


# --------------------------------------------------------------------------- render()


def test_render_png_both_directions(both_store):
    paths = render(both_store)
    out = both_store.parent / "sbg_backlash"
    assert paths == [
        out / "bifurcation.png",
        out / "bifurcation_mesh_velocity.png",
        out / "rms.png",
    ]
    for p in paths:
        assert p.is_file() and p.stat().st_size > 10_000
        assert _png_size(p) == (1400, 1200)  # 7 x 6 in at 200 dpi


def test_render_independent_without_lyapunov(independent_store, tmp_path):
    out = tmp_path / "figs" / "nested"
    paths = render(independent_store, out_dir=out)
    assert paths == [out / "bifurcation.png", out / "rms.png"]
    for p in paths:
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
        # rasterized dots keep the vector files small
        assert len(data) < 1_500_000


def test_kinds_filter(both_store, tmp_path):
    assert [p.name for p in render(both_store, tmp_path / "a", kinds=["rms"])] == ["rms.png"]
    assert [p.name for p in render(both_store, tmp_path / "b", kinds="rms")] == ["rms.png"]
    assert sorted(p.name for p in (tmp_path / "a").iterdir()) == ["rms.png"]
    assert set(KINDS) >= {"bifurcation", "rms"}


def test_unknown_kind_and_format(both_store, tmp_path):
    with pytest.raises(ValueError, match="bifurcation"):
        render(both_store, tmp_path / "x", kinds=["bifurcation", "phase_portrait"])
    with pytest.raises(ValueError, match="png"):
        render(both_store, tmp_path / "x", fmt="jpg")
    assert not (tmp_path / "x").exists()


def test_store_without_sweep(tmp_path):
    path = tmp_path / "stoch.h5"
    with h5py.File(path, "w") as f:
        _root(f, "stoch")
        g = f.create_group("stochastic")
        _dataset(g, "mean", np.linspace(0.5, 1.0, 3))
    assert render(path) == []
    assert render(path, kinds=["rms"]) == []
    assert not (tmp_path / "stoch").exists()


def test_newer_schema_refused(both_store):
    with h5py.File(both_store, "a") as f:
        f.attrs["schema_version"] = 99
    with pytest.raises(ValueError, match="schema version 99"):
        render(both_store)


# --------------------------------------------------------------------------- figure content


def test_bifurcation_figure_content(both_store):
    with h5py.File(both_store, "r") as f:
        sweep = read_sweep(f)
        assert [d.name for d in sweep.directions] == ["forward", "backward"]
        assert sweep.xlabel == "backlash b"
        assert sweep.n_failed == 1
        fig = bif_mod.figure(sweep, 0)
    top, bottom = fig.axes
    assert top.get_ylabel() == "mesh displacement λ"
    assert bottom.get_xlabel() == "backlash b"
    assert "LLE" in bottom.get_ylabel()
    title = fig.get_suptitle()
    assert "sbg_backlash" in title and "sbg_mesh" in title and "1 failed" in title
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert labels == ["forward", "backward", "chaotic", "failed (1)"]
    # the chaotic run (sorted indices 15..24, step 0.025) is shaded, half a step either side
    lo, hi = 0.5 + 14.5 * 0.025, 0.5 + 24.5 * 0.025
    spans = [p.get_x() for p in top.patches]
    assert any(abs(x - lo) < 1e-12 for x in spans)
    assert any(abs(p.get_x() + p.get_width() - hi) < 1e-12 for p in bottom.patches)


def test_chaos_shading_when_directions_differ(both_store):
    # backward chaotic one step further left: common range + a "backward only" sliver
    with h5py.File(both_store, "a") as f:
        g = f["sweep/backward"]
        motion = g["motion"][()]
        motion[np.flatnonzero(np.isclose(g["values"][()], 0.5 + 14 * 0.025))] = 3
        g["motion"][...] = motion
    with h5py.File(both_store, "r") as f:
        sweep = read_sweep(f)
        layers = chaos_layers(sweep)
        fig = bif_mod.figure(sweep, 0)
    assert [label for _, _, label in layers] == ["chaotic", "chaotic (backward only)"]
    assert np.allclose(layers[0][1], [(0.5 + 14.5 * 0.025, 0.5 + 24.5 * 0.025)])
    assert np.allclose(layers[1][1], [(0.5 + 13.5 * 0.025, 0.5 + 14.5 * 0.025)])
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "chaotic (backward only)" in labels


def test_independent_figures_content(independent_store):
    with h5py.File(independent_store, "r") as f:
        sweep = read_sweep(f)
        assert sweep.xlabel == "force mean"  # no parameter_label -> the name
        fig = bif_mod.figure(sweep, 0)
        assert len(fig.axes) == 1  # k == 0: no LLE panel
        assert "failed" not in fig.get_suptitle()
        assert [t.get_text() for t in fig.legends[0].get_texts()] == ["chaotic"]
        rfig = rms_mod.figure(sweep)
        assert len(rfig.axes) == 1
        assert rfig.axes[0].get_ylabel() == "RMS mesh displacement"


# --------------------------------------------------------------------------- chaotic_spans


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


# --------------------------------------------------------------------------- phase (/points)

PHASE_DT = 2 * np.pi / 23.3  # sample spacing that does not divide the forcing period


def _points(f, backlashes, omega=1.0, periods=120, statuses=None, model_params=None):
    """/points/<i>: ellipse histories x = a cos(ω t), x' = -a ω sin(ω t), a = 1 + i."""
    g = f.create_group("points")
    T = 2 * np.pi / omega
    t = 3 * T + PHASE_DT * np.arange(1, int(periods * T / PHASE_DT))
    for i, b in enumerate(backlashes):
        a = 1.0 + i
        state = np.column_stack([a * np.cos(omega * t), -a * omega * np.sin(omega * t)])
        p = g.create_group(str(i))
        params = dict(model_params or {"zeta": 0.05, "omega": omega, "backlash": b})
        params["backlash"] = b
        p.attrs["params"] = json.dumps(params)
        p.attrs["status"] = int((statuses or [0] * len(backlashes))[i])
        p.attrs["lyapunov"] = np.array([-0.03 - 0.01 * i])
        p.attrs["motion"] = 1 if not statuses or not statuses[i] else 0
        p.attrs["period"] = 1 if not statuses or not statuses[i] else 0
        p.create_dataset("t", data=t)
        p.create_dataset("state", data=state)


@pytest.fixture
def points_store(tmp_path):
    path = tmp_path / "pts.h5"
    with h5py.File(path, "w") as f:
        _root(f, "pts_study")
        _points(f, [0.9, 1.9])
    return path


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


def test_sweep_and_points_store(both_store, tmp_path):
    with h5py.File(both_store, "a") as f:
        _points(f, [0.9, 1.9])
    names = [p.name for p in render(both_store, out_dir=tmp_path / "z")]
    assert names == [
        "bifurcation.png",
        "bifurcation_mesh_velocity.png",
        "rms.png",
        "phase_0.png",
        "phase_1.png",
    ]


def test_stroboscopic_interpolated_between_samples():
    T = 2 * np.pi
    t = 3 * T + PHASE_DT * np.arange(1, 600)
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
    with h5py.File(points_store, "r") as f:
        points = phase_mod.read_points(f)
        assert [p.index for p in points] == [0, 1]
        model = phase_mod._model("sbg_mesh")
        period = phase_mod.forcing_period(model, points[0].params)
        assert period == pytest.approx(2 * np.pi)
        keys = phase_mod.title_params(points, points[0], None, model)
        assert keys == ["backlash"]
        labels = phase_mod.state_labels(f, model, 2)
        assert labels == ["λ", "λ'"]
        fig = phase_mod.figure(
            points[0], labels, period, "pts_study", [phase_mod._param_text("backlash", 0.9, model)]
        )
    ax_ph, ax_ts = fig.axes
    assert (ax_ph.get_xlabel(), ax_ph.get_ylabel()) == ("λ", "λ'")
    assert ax_ts.get_ylabel() == "λ" and "τ" in ax_ts.get_xlabel()
    title = fig.get_suptitle()
    assert "pts_study" in title and "point 0: backlash b = 0.9" in title
    assert "period-1" in title and "LLE" in title and "-0.03" in title
    # the stroboscopic points sit at (a, 0) on the ellipse
    strobe = ax_ph.lines[1].get_xydata()
    assert strobe.shape[0] > 100 and np.allclose(strobe, [1.0, 0.0], atol=2e-3)
    # time series: the last ~10 periods only
    t_shown = ax_ts.lines[0].get_xdata()
    assert t_shown[-1] - t_shown[0] == pytest.approx(10 * 2 * np.pi, abs=PHASE_DT)


def test_phase_unregistered_model_and_failed_point(tmp_path):
    path = tmp_path / "other.h5"
    with h5py.File(path, "w") as f:
        _root(f, "other", model="no_such_model")
        _points(
            f, [0.5, 0.7], omega=2.0, statuses=[0, 2], model_params={"omega": 2.0, "backlash": 0.0}
        )
    with h5py.File(path, "r") as f:
        points = phase_mod.read_points(f)
        assert phase_mod._model("no_such_model") is None
        assert phase_mod.state_labels(f, None, 2) == ["y0", "y1"]
        assert phase_mod.forcing_period(None, points[0].params) == pytest.approx(np.pi)
    paths = render(path, out_dir=tmp_path / "o", kinds="phase")
    assert [p.name for p in paths] == ["phase_0.png", "phase_1.png"]
    with h5py.File(path, "r") as f:
        points = phase_mod.read_points(f)
        fig = phase_mod.figure(points[1], ["y0", "y1"], np.pi, "other", ["backlash = 0.7"])
    assert "failed" in fig.get_suptitle()
