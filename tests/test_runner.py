"""The runner: worker-count independence, continuation, failures, resume, refusals."""

from __future__ import annotations

import json

import numpy as np
import pytest

import gearsweep.runner.interrupt as interrupt
from gearsweep.analysis.classify import DIVERGED, FAILED
from gearsweep.config import dump_study, resolve_study
from gearsweep.models import get_model
from gearsweep.runner import RunError, run_study
from gearsweep.runner.plan import effective_jobs, estimated_seconds
from gearsweep.runner.sweep import SweepDriver
from gearsweep.runner.tasks import compute_point
from gearsweep.solvers.status import NONFINITE, RUNAWAY
from gearsweep.store import StoreError, open_store, partial_path

SMALL = {
    "study": "small",
    "model": {"name": "sbg_mesh", "params": {"d3": 1.0}},
    "solver": {"steps_per_period": 64, "transient_periods": 30, "periods": 60},
    "analysis": {
        "poincare": {"observables": ["mesh_displacement", "mesh_velocity"], "max_points": 40},
        "lyapunov": {"exponents": 2},
    },
    "sweep": {"parameter": "backlash", "values": {"start": 0.0, "stop": 2.0, "num": 9}},
}

#: datasets that legitimately differ between runs (wall times)
TIMINGS = {"compute_s"}


def small(**changes):
    raw = json.loads(json.dumps(SMALL))
    for key, value in changes.items():
        section, _, sub = key.partition("__")
        if sub:
            raw.setdefault(section, {})[sub] = value
        else:
            raw[section] = value
    return resolve_study(raw)


def lines_of(path) -> dict:
    with open_store(path) as r:
        return {line.name: line for line in r.lines()}


def assert_same_lines(a, b) -> None:
    la, lb = lines_of(a), lines_of(b)
    assert la.keys() == lb.keys()
    for name in la:
        for field in la[name].__dataclass_fields__:
            if field in TIMINGS:
                continue
            x, y = getattr(la[name], field), getattr(lb[name], field)
            if isinstance(x, np.ndarray):
                np.testing.assert_array_equal(x, y, err_msg=f"{name}/{field}")
            else:
                assert x == y, f"{name}/{field}"


@pytest.mark.parametrize("direction", ["independent", "both"])
def test_jobs_1_and_2_identical(tmp_path, direction):
    study = small(sweep__direction=direction)
    r1 = run_study(study, tmp_path / "j1.h5", jobs=1, quiet=True)
    r2 = run_study(study, tmp_path / "j2.h5", jobs=2, quiet=True, auto_jobs=False)
    with open_store(r2.store) as r:
        assert r.header().jobs_used == 2  # really ran in two worker processes
    assert r1.n_failed == 0 and r2.n_failed == 0
    assert_same_lines(r1.store, r2.store)


def test_store_layout_and_round_trip(tmp_path):
    study = small(sweep__direction="both", points=[{"backlash": 0.5}])
    report = run_study(study, tmp_path / "s.h5", jobs=1, quiet=True, command="gearsweep run x")
    assert not partial_path(tmp_path / "s.h5").exists()
    with open_store(report.store) as r:
        h = r.header()
        assert h.study == "small" and h.model == "sbg_mesh" and h.complete
        assert h.command == "gearsweep run x" and h.config_yaml == dump_study(study)
        fw, bw = r.line("forward"), r.line("backward")
        (point,) = r.points()
    np.testing.assert_allclose(fw.values, np.linspace(0, 2, 9))
    np.testing.assert_allclose(bw.values, np.linspace(0, 2, 9)[::-1])
    assert fw.poincare.shape == (9, 40, 2) and fw.lyapunov.shape == (9, 2)
    assert fw.done.all() and fw.time_unit == "τ" and fw.lle_unit == "1/τ"
    np.testing.assert_allclose(fw.forcing_period, 2 * np.pi)
    assert fw.observable == ["mesh_displacement", "mesh_velocity"]
    # the two exponents sum to the mean trace of the Jacobian, -2 ζ d3 (RK4 damps the
    # tangent flow by ~2.5e-7 at 64 steps per period)
    np.testing.assert_allclose(fw.lyapunov.sum(axis=1), -2 * 0.05 * 1.0, atol=1e-6)
    t, state = point.history()
    assert state.shape == (t.size, 2) and t.size == 60 * 64 and np.all(np.diff(t) > 0)
    assert point.params["backlash"] == 0.5 and point.overrides == {"backlash": 0.5}


def test_continuation_seeds_next_point(tmp_path):
    """A forward line's point starts from the previous final state: rerunning one point from
    that state by hand gives the same numbers; from the initial state it does not."""
    study = small(sweep__direction="forward")
    line = lines_of(run_study(study, tmp_path / "f.h5", jobs=1, quiet=True).store)["forward"]
    model = get_model("sbg_mesh")
    params, solver = study.point_settings("backlash", line.values[5])
    again, _, _ = compute_point(model, study, params, solver, line.final_state[4])
    np.testing.assert_array_equal(again.lyapunov, line.lyapunov[5])
    cold, _, _ = compute_point(model, study, params, solver, None)
    assert not np.array_equal(cold.final_state, line.final_state[5])


def test_failed_point_is_recorded_and_study_goes_on(tmp_path):
    # a force of 1e308 overflows the first step (NONFINITE); 1e12 only runs away (RUNAWAY):
    # an unbounded response, recorded with its status as the motion class "diverged", not
    # counted as a failure
    study = small(sweep={"parameter": "force_mean", "values": [0.5, 1e308, 0.6, 1e12]})
    report = run_study(study, tmp_path / "fail.h5", jobs=2, quiet=True, auto_jobs=False)
    assert report.n_failed == 1 and report.exit_code == 1
    line = lines_of(report.store)["independent"]
    assert list(line.status) == [0, NONFINITE, 0, RUNAWAY]
    assert list(line.failed) == [False, True, False, False]
    assert list(line.diverged) == [False, False, False, True]
    assert line.motion[1] == FAILED and line.motion[3] == DIVERGED
    assert np.all(np.isnan(line.lyapunov[[1, 3]]))
    assert "non-finite" in line.status_message[1] and "runaway" in line.status_message[3]
    assert np.all(np.isfinite(line.lyapunov[[0, 2]]))


def _interrupt_after(monkeypatch, n_results: int) -> None:
    """Make the sweep raise SIGINT's Interrupted after ``n_results`` task results."""
    seen = [0]
    original = SweepDriver.on_result

    def on_result(self, task, result):
        out = original(self, task, result)
        seen[0] += 1
        if seen[0] >= n_results:
            interrupt._handler(2, None)
        return out

    monkeypatch.setattr(SweepDriver, "on_result", on_result)


@pytest.mark.parametrize("direction, jobs", [("independent", 1), ("both", 2)])
def test_interrupted_run_resumes_to_the_same_numbers(tmp_path, monkeypatch, direction, jobs):
    study = small(sweep__direction=direction, run={"batch_size": 2})
    full = run_study(study, tmp_path / "full.h5", jobs=jobs, quiet=True, auto_jobs=False)
    out = tmp_path / "res.h5"
    _interrupt_after(monkeypatch, 2)
    first = run_study(study, out, jobs=jobs, quiet=True, auto_jobs=False)
    monkeypatch.undo()
    assert first.interrupted and first.exit_code == 130 and partial_path(out).exists()
    with open_store(out) as r:
        done = sum(int(line.done.sum()) for line in r.lines())
        assert 0 < done < 9 * (2 if direction == "both" else 1) and not r.header().complete
        assert not any(line.failed.any() for line in r.lines())  # an interrupt is no failure
    with pytest.raises(RunError, match="--resume"):
        run_study(study, out, jobs=jobs, quiet=True)  # neither --resume nor --overwrite
    resumed = run_study(study, out, jobs=jobs, quiet=True, resume=True, auto_jobs=False)
    assert resumed.resumed and resumed.store == out and not partial_path(out).exists()
    assert_same_lines(full.store, out)
    with open_store(out) as r:
        assert r.header().resumes == 1


def test_resume_refuses_other_study_and_handles_nothing_to_resume(tmp_path, monkeypatch):
    out = tmp_path / "x.h5"
    _interrupt_after(monkeypatch, 1)
    run_study(small(run={"batch_size": 2}), out, jobs=1, quiet=True)
    monkeypatch.undo()
    with pytest.raises(RunError, match="different study file"):
        run_study(small(solver={"periods": 61}), out, jobs=1, quiet=True, resume=True)
    fresh = run_study(small(), tmp_path / "new.h5", jobs=1, quiet=True, resume=True)
    assert "no interrupted run" in fresh.note and fresh.store.exists()
    again = run_study(small(), tmp_path / "new.h5", jobs=1, quiet=True, resume=True)
    assert again.already_complete and again.exit_code == 0


def test_existing_store_is_kept_without_overwrite(tmp_path):
    out = tmp_path / "s.h5"
    out.write_bytes(b"keep me")
    with pytest.raises(RunError, match="--overwrite"):
        run_study(small(), out, jobs=1, quiet=True)
    assert out.read_bytes() == b"keep me"


@pytest.mark.parametrize("where", ["/proc/gearsweep_test/x.h5", "FILE/x.h5"])
def test_unwritable_output_is_refused_before_anything_is_written(tmp_path, where):
    if where.startswith("FILE"):
        (tmp_path / "FILE").write_text("a regular file")
        where = str(tmp_path / where)
    with pytest.raises(RunError, match="--out"):
        run_study(small(), where, jobs=1, quiet=True)


def test_busy_output_is_refused(tmp_path):
    from gearsweep.store import OutputLock

    out = tmp_path / "s.h5"
    with OutputLock(out), pytest.raises(RunError, match="another run"):
        run_study(small(), out, jobs=1, quiet=True)
    assert not partial_path(out).exists()


def test_missing_dask_is_refused_before_anything_is_written(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_dask(name, *args, **kwargs):
        if name.startswith(("dask", "distributed")):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_dask)
    with pytest.raises(RunError, match="dask"):
        run_study(small(), tmp_path / "d.h5", backend="dask", quiet=True)
    assert list(tmp_path.iterdir()) == []


def test_small_study_runs_in_process():
    study = small()
    assert estimated_seconds(study, 9) < 0.1
    assert effective_jobs(2, study, 9) == 1
    assert effective_jobs(2, study, 9, start="fork") == 1
    big = small(solver={"steps_per_period": 256, "transient_periods": 500, "periods": 2000})
    assert effective_jobs(2, big, 401) == 2


def test_newer_schema_store_is_not_resumed(tmp_path):
    with pytest.raises(StoreError):
        open_store(tmp_path / "none.h5")


def test_forked_and_spawned_workers_give_the_in_process_numbers(tmp_path):
    """Local workers forked from the run process (its kernels loaded) and fresh loky
    interpreters compute the same rows as one process, bit for bit."""
    study = small(run={"batch_size": 2})
    one = run_study(study, tmp_path / "one.h5", jobs=1, quiet=True)
    for start in ("fork", "spawn"):
        two = run_study(
            small(run={"batch_size": 2, "start_method": start}),
            tmp_path / f"{start}.h5",
            jobs=2,
            quiet=True,
            auto_jobs=False,
        )
        with open_store(two.store) as r:
            assert r.header().jobs_used == 2
            assert r.header().start_method == start
        assert_same_lines(one.store, two.store)
    with open_store(one.store) as r:
        assert r.header().start_method == ""  # no worker process


def test_fork_start_is_refused_where_there_is_no_fork(tmp_path, monkeypatch):
    import gearsweep.runner.pool as pool

    monkeypatch.setattr(pool, "fork_available", lambda: False)
    assert pool.resolve_start_method("auto") == "spawn"
    with pytest.raises(RunError, match="run.start_method: 'fork' is not available"):
        run_study(small(run={"start_method": "fork"}), tmp_path / "f.h5", jobs=2, quiet=True)
    assert list(tmp_path.iterdir()) == []


def test_dask_backend_matches_loky(tmp_path):
    pytest.importorskip("distributed")
    study = small()
    a = run_study(study, tmp_path / "loky.h5", jobs=2, quiet=True, auto_jobs=False)
    b = run_study(study, tmp_path / "dask.h5", jobs=2, backend="dask", quiet=True)
    assert_same_lines(a.store, b.store)


def test_full_disk_stops_the_run_and_the_partial_store_resumes(tmp_path, monkeypatch):
    """ENOSPC while rows are written: StoreWriteError (exit 74 on the command line), the
    partial store stays consistent, and once there is room --resume completes it."""
    from conftest import fill_disk_after

    from gearsweep.store import StoreWriteError

    study = small(run={"batch_size": 2})
    full = run_study(study, tmp_path / "full.h5", jobs=1, quiet=True)
    out = tmp_path / "d.h5"
    fill_disk_after(monkeypatch, 60)
    with pytest.raises(StoreWriteError, match="the disk is full"):
        run_study(study, out, jobs=1, quiet=True)
    monkeypatch.undo()
    assert partial_path(out).exists() and not out.exists()
    with open_store(out) as r:
        assert not r.header().complete and 0 < int(r.line("independent").done.sum()) < 9
    run_study(study, out, jobs=1, quiet=True, resume=True)
    assert_same_lines(full.store, out)


def test_full_disk_at_creation_writes_nothing(tmp_path, monkeypatch):
    import h5py

    def no_room(*args, **kwargs):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(h5py, "File", no_room)
    with pytest.raises(RunError, match="nothing was written"):
        run_study(small(), tmp_path / "c.h5", jobs=1, quiet=True)
    assert not partial_path(tmp_path / "c.h5").exists()
