"""The ensemble kernel (points in lockstep) against the scalar kernel, point by point.

The lanes do the scalar kernel's arithmetic operation for operation, so every output must be
*equal*, not close: chaotic points included (a difference in the last bit would grow to
O(1) over the run and show in the exponent).
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import h5py
import numpy as np
import pytest

from gearsweep.config import ConfigError, resolve_study
from gearsweep.models import canonical_name, get_model
from gearsweep.runner import run_study
from gearsweep.runner.tasks import compute_point, compute_points
from gearsweep.solvers import status as st
from gearsweep.solvers.point import integrate, integrate_ensemble

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"

#: the reference-point setting of the check (seed 000 reduced equation), short
MESH = dict(
    zeta=0.05,
    d3=1.0,
    stiffness_harmonics=[[0.2, 0.0]],
    force_mean=0.5,
    force_harmonics=[[2.092, 0.0]],
    error_harmonics=[],
    omega=1.0,
)
SHORT = dict(steps_per_period=128, transient_periods=60, periods=120)


def _points(model, base, key, values):
    out = []
    for v in values:
        prm = {**model.defaults(), **base, key: float(v)}
        out.append(prm)
    return out


def _both(model, prms, exponents=1, y0=None, **kw):
    packed = [model.pack(p) for p in prms]
    periods = [model.period(p) for p in prms]
    periodic = model.periodic_excitation(prms[0])
    starts = [model.default_initial_state(p) if y0 is None else y0 for p in prms]
    lanes = integrate_ensemble(model, packed, periods, periodic, starts, exponents=exponents, **kw)
    alone = [
        integrate(model, q, T, periodic, y, exponents=exponents, **kw)
        for q, T, y in zip(packed, periods, starts, strict=True)
    ]
    return lanes, alone


def _assert_same(lanes, alone):
    assert len(lanes) == len(alone)
    for i, (a, b) in enumerate(zip(lanes, alone, strict=True)):
        for name in ("lyapunov", "final_state", "tangent", "poincare", "rms", "switch_range"):
            x, y = getattr(a, name), getattr(b, name)
            assert x.shape == y.shape, (i, name, x.shape, y.shape)
            assert np.array_equal(x, y, equal_nan=True), (i, name, x, y)
        for name in ("status", "n_events", "n_events_analysed", "periods_done", "sliding"):
            assert getattr(a, name) == getattr(b, name), (i, name)


def test_sbg_mesh_lanes_equal_scalar_through_chaos_and_a_partial_block():
    """20 backlash values (a block of 16 and one of 4 with 12 idle lanes) across periodic and
    chaotic motion (b near 1.9): every output equal to the scalar kernel's."""
    model = get_model("sbg_mesh")
    prms = _points(model, MESH, "backlash", np.linspace(0.2, 1.95, 20))
    lanes, alone = _both(model, prms, **SHORT)
    _assert_same(lanes, alone)
    lle = np.array([r.lyapunov[0] for r in alone])
    assert lle.max() > 0.01 and lle.min() < -0.01  # both kinds of motion are in the block
    assert min(r.n_events for r in alone) > 100  # the lanes cross the kinks


@pytest.mark.parametrize("lockstep", [False, True])
def test_kernels_release_the_gil_while_they_compute(lockstep):
    """A Python thread keeps running while a kernel computes in the main thread (the run
    process hands out tasks to its workers while it computes its own). With the GIL held the
    thread would only run in the call's Python prologue (well under the 25 % asserted of a
    call of a tenth of a second or more)."""
    import threading
    import time

    model = get_model("sbg_mesh")
    prms = _points(model, MESH, "backlash", np.linspace(0.5, 1.9, 16 if lockstep else 1))
    if lockstep:
        kw = dict(steps_per_period=256, transient_periods=500, periods=1000)
    else:
        kw = dict(steps_per_period=256, transient_periods=2000, periods=6000)
    _both(model, prms[:1], steps_per_period=8, transient_periods=0, periods=1)  # loaded
    ticks = [0]
    stop = threading.Event()

    def count() -> None:
        while not stop.is_set():
            ticks[0] += 1

    thread = threading.Thread(target=count, daemon=True)
    thread.start()
    try:
        t0, n0 = time.perf_counter(), ticks[0]
        time.sleep(0.05)  # the thread's rate with the GIL its own
        rate = (ticks[0] - n0) / (time.perf_counter() - t0)
        t0, n0 = time.perf_counter(), ticks[0]
        if lockstep:
            integrate_ensemble(
                model,
                [model.pack(p) for p in prms],
                [model.period(p) for p in prms],
                True,
                [model.default_initial_state(p) for p in prms],
                **kw,
            )
        else:
            p = prms[0]
            q, T, y = model.pack(p), model.period(p), model.default_initial_state(p)
            integrate(model, q, T, True, y, **kw)
        elapsed = time.perf_counter() - t0
        ran = (ticks[0] - n0) / rate
    finally:
        stop.set()
        thread.join()
    assert elapsed > 0.05, elapsed  # long enough to tell
    assert ran > 0.25 * elapsed, (ran, elapsed)


def test_two_exponents_and_nonperiodic_excitation():
    """Two tangent vectors, and a force frequency incommensurate with the mesh frequency (the
    excitation evaluated at every step, not tabulated)."""
    model = get_model("sbg_mesh")
    prms = _points(model, {**MESH, "omega_force": math.sqrt(2.0)}, "backlash", [0.5, 0.9, 1.5])
    assert not model.periodic_excitation(prms[0])
    lanes, alone = _both(model, prms, exponents=2, **SHORT)
    _assert_same(lanes, alone)


def test_a_failing_lane_does_not_stop_the_block():
    """One lane runs away (huge force): it gets its status and period count, the others their
    own numbers."""
    model = get_model("sbg_mesh")
    prms = _points(model, MESH, "backlash", np.linspace(0.4, 1.6, 8))
    prms[3] = {**prms[3], "force_mean": 1e9}
    lanes, alone = _both(model, prms, **SHORT)
    assert alone[3].status != st.OK and lanes[3].status == alone[3].status
    _assert_same(lanes, alone)


def test_jump_surface_with_saltation_lanes_equal_scalar():
    """The friction oscillator (a jump surface, saltation matrices at each reversal)."""
    model = get_model(canonical_name(str(EXAMPLES / "models" / "friction_oscillator.py")))
    prms = _points(model, {}, "force", [0.22, 0.26, 0.30, 0.34, 0.40])
    lanes, alone = _both(model, prms, steps_per_period=200, transient_periods=20, periods=60)
    _assert_same(lanes, alone)
    assert min(r.n_events for r in alone) > 100


STUDY = {
    "study": "lanes",
    "model": {"name": "sbg_mesh", "params": {**MESH, "backlash": 0.9}},
    "solver": {"steps_per_period": 128, "transient_periods": 40, "periods": 80},
    "analysis": {"lyapunov": {"exponents": 1}, "zero_one": True},
    "sweep": {
        "parameter": "backlash",
        "values": {"start": 0.3, "stop": 1.95, "num": 19},
        "direction": "independent",
    },
}


def test_records_of_the_runner_equal_one_point_at_a_time():
    """compute_points (blocks, the rest alone) gives compute_point's records."""
    study = resolve_study(STUDY)
    model = get_model("sbg_mesh")
    settings = [study.point_settings("backlash", float(b)) for b in np.linspace(0.3, 1.9, 21)]
    many = compute_points(model, study, settings)
    for rec, (params, solver) in zip(many, settings, strict=True):
        one, _, _ = compute_point(model, study, params, solver, None)
        assert np.array_equal(rec.lyapunov, one.lyapunov, equal_nan=True)
        assert np.array_equal(rec.poincare, one.poincare, equal_nan=True)
        assert (rec.motion, rec.period, rec.status) == (one.motion, one.period, one.status)
        assert rec.zero_one == one.zero_one or (np.isnan(rec.zero_one) and np.isnan(one.zero_one))


def test_untracked_switch_range_changes_no_other_number():
    """switch_range=False (a stochastic study's lean draws): the range is NaN, every other
    output of both kernels is what it is with the range tracked, to the last bit."""
    model = get_model("sbg_mesh")
    prms = _points(model, MESH, "backlash", np.linspace(0.2, 1.95, 20))
    lanes, alone = _both(model, prms, **SHORT)
    lanes_off, alone_off = _both(model, prms, switch_range=False, **SHORT)
    for tracked, untracked in ((lanes, lanes_off), (alone, alone_off)):
        for a, b in zip(tracked, untracked, strict=True):
            assert np.isfinite(a.switch_range).all() and a.switch_range.shape == (2, 2)
            assert b.switch_range.shape == (2, 2) and np.isnan(b.switch_range).all()
            b.switch_range = a.switch_range
        _assert_same(tracked, untracked)
    study = resolve_study(STUDY)
    settings = [study.point_settings("backlash", float(b)) for b in np.linspace(0.3, 1.9, 21)]
    full = compute_points(model, study, settings)
    lean = compute_points(model, study, settings, lean=True)
    for a, b in zip(full, lean, strict=True):
        assert np.isfinite(a.switch_range).all() and np.isnan(b.switch_range).all()
        assert np.array_equal(a.lyapunov, b.lyapunov) and np.array_equal(a.poincare, b.poincare)
        assert (a.motion, a.period, a.status) == (b.motion, b.period, b.status)


def test_store_is_the_same_with_the_ensemble_off(tmp_path):
    study = resolve_study(STUDY)
    off = resolve_study({**STUDY, "solver": {**STUDY["solver"], "ensemble": "off"}})
    run_study(study, tmp_path / "on.h5", jobs=1, quiet=True)
    run_study(off, tmp_path / "off.h5", jobs=1, quiet=True)
    with h5py.File(tmp_path / "on.h5") as a, h5py.File(tmp_path / "off.h5") as b:
        for name in ("lyapunov", "poincare", "final_state", "rms", "n_events", "motion"):
            x, y = a["sweep/independent/" + name][()], b["sweep/independent/" + name][()]
            assert np.array_equal(x, y, equal_nan=True), name


@pytest.mark.parametrize("value, mode", [("auto", "auto"), ("off", "off"), (False, "off")])
def test_ensemble_key_accepts_auto_and_off(value, mode):
    """YAML reads a bare `off` as false: that is `off` too."""
    study = resolve_study({**STUDY, "solver": {**STUDY["solver"], "ensemble": value}})
    assert study.solver.ensemble == mode


def test_ensemble_key_rejects_other_values():
    with pytest.raises(ConfigError, match="solver.ensemble"):
        resolve_study({**STUDY, "solver": {**STUDY["solver"], "ensemble": "fast"}})


@pytest.mark.slow  # one ensemble compile per model, ~1 min each
@pytest.mark.parametrize(
    "name, key, values",
    [
        ("spur_3dof", None, None),
        ("sbg_8dof", None, None),
        ("examples:impact_oscillator", "force", [0.6, 0.8, 1.0, 1.2]),
    ],
)
def test_multi_dof_and_reset_models_lanes_equal_scalar(name, key, values):
    if name.startswith("examples:"):
        model = get_model(canonical_name(str(EXAMPLES / "models" / f"{name[9:]}.py")))
    else:
        model = get_model(name)
    if name == "spur_3dof":  # runs one point at a time; its 16 lanes stay covered (6 states)
        model = dataclasses.replace(model, ensemble_lanes=16)
    base = model.defaults()
    if key is None:  # vary the first scalar parameter by ±10 %
        key = model.scalar_parameter_names()[0]
        values = [base[key] * f for f in (0.9, 0.95, 1.0, 1.05, 1.1)]
    prms = _points(model, {}, key, values)
    lanes, alone = _both(model, prms, steps_per_period=128, transient_periods=20, periods=40)
    _assert_same(lanes, alone)
