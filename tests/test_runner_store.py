"""Runner and store: job-count independence, continuation, failures, resume, store layout."""

from __future__ import annotations

import json

import h5py
import numpy as np
import pytest

from gearsweep.config import resolve_study
from gearsweep.runner import run_study, sweep_lines
from gearsweep.store import StoreError, StoreWriter, open_store, partial_path, summary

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


def small(**changes) -> dict:
    raw = json.loads(json.dumps(SMALL))
    for key, value in changes.items():
        section, _, sub = key.partition("__")
        if sub:
            raw.setdefault(section, {})[sub] = value
        else:
            raw[section] = value
    return resolve_study(raw)


def _read(path):
    with h5py.File(path, "r") as f:
        return {
            d: {
                k: f["sweep"][d][k][()]
                for k in f["sweep"][d]
                if k not in ("compute_s", "status_message")
            }
            for d in f["sweep"]
        }


def _same(a, b):
    assert a.keys() == b.keys()
    for d in a:
        for k in a[d]:
            np.testing.assert_array_equal(a[d][k], b[d][k], err_msg=f"{d}/{k}")


@pytest.mark.parametrize("direction", ["independent", "both"])
def test_jobs_1_and_2_identical(tmp_path, direction):
    study = small(sweep__direction=direction)
    r1 = run_study(study, tmp_path / "j1.h5", jobs=1, quiet=True)
    r2 = run_study(study, tmp_path / "j2.h5", jobs=2, quiet=True, auto_jobs=False)
    with h5py.File(r2.store) as f:
        assert f.attrs["jobs_used"] == 2  # really ran in two worker processes
    assert r1.n_failed == 0 and r2.n_failed == 0
    _same(_read(r1.store), _read(r2.store))


def test_store_layout_and_round_trip(tmp_path):
    study = small(sweep__direction="both", points=[{"backlash": 0.5}])
    report = run_study(study, tmp_path / "s.h5", jobs=1, quiet=True, command="gearsweep run x")
    assert not partial_path(tmp_path / "s.h5").exists()
    with open_store(report.store) as f:
        assert f.attrs["study"] == "small" and f.attrs["model"] == "sbg_mesh"
        assert f.attrs["schema_version"] == 1 and bool(f.attrs["complete"])
        assert f.attrs["command"] == "gearsweep run x"
        assert resolve_study(__import__("yaml").safe_load(f.attrs["config_yaml"])) == study
        fw, bw = f["sweep/forward"], f["sweep/backward"]
        np.testing.assert_allclose(fw["values"][()], np.linspace(0, 2, 9))
        np.testing.assert_allclose(bw["values"][()], np.linspace(0, 2, 9)[::-1])
        assert fw["poincare"].shape == (9, 40, 2)
        assert fw["lyapunov"].shape == (9, 2)
        assert fw["rms"].shape == (9, 2)
        assert fw["final_state"].shape == (9, 2)
        for name in (
            "values",
            "poincare",
            "lyapunov",
            "rms",
            "motion",
            "period",
            "status",
            "final_state",
        ):
            assert "units" in fw[name].attrs and "description" in fw[name].attrs
        assert json.loads(fw["motion"].attrs["motion_codes"])["3"] == "chaotic"
        assert np.all(fw["done"][()])
        # sum of the two exponents is the mean trace of the Jacobian, -2 ζ d3; at 64 steps per
        # period RK4's own damping of the tangent flow, ~ (ω h)^6 / 72 per step, is ~2.5e-7
        np.testing.assert_allclose(fw["lyapunov"][()].sum(axis=1), -2 * 0.05 * 1.0, atol=1e-6)
        t, state = f["points/0/t"][()], f["points/0/state"][()]
        assert state.shape == (t.size, 2) and t.size == 60 * 64
        assert np.all(np.diff(t) > 0)
    s = summary(report.store)
    assert s["sweeps"]["forward"]["done"] == 9 and s["points"] == ["0"]


def test_continuation_seeds_next_point(tmp_path):
    """A forward line's point starts from the previous final state: rerunning one point
    from that state by hand gives the same numbers."""
    from gearsweep.models import get_model
    from gearsweep.runner import compute_point, point_params

    study = small(sweep__direction="forward")
    report = run_study(study, tmp_path / "f.h5", jobs=1, quiet=True)
    data = _read(report.store)["forward"]
    model = get_model("sbg_mesh")
    params, solver = point_params(study, "backlash", data["values"][5])
    again = compute_point(model, study, params, solver, data["final_state"][4])
    np.testing.assert_array_equal(again["lyapunov"], data["lyapunov"][5])
    cold = compute_point(model, study, params, solver, None)
    assert not np.array_equal(cold["final_state"], data["final_state"][5])


def test_failed_point_is_recorded_and_study_goes_on(tmp_path):
    study = small(sweep={"parameter": "force_mean", "values": [0.5, 1e12, 0.6]})
    report = run_study(study, tmp_path / "fail.h5", jobs=2, quiet=True, auto_jobs=False)
    assert report.n_failed == 1
    with open_store(report.store) as f:
        d = f["sweep/independent"]
        assert d["status"][0] == 0 and d["status"][1] != 0 and d["status"][2] == 0
        assert d["motion"][1] == 0 and np.all(np.isnan(d["lyapunov"][1]))
        assert "runaway" in json.loads(d["status"].attrs["status_codes"])[str(d["status"][1])]
        assert np.all(np.isfinite(d["lyapunov"][[0, 2]]))


def test_resume_completes_interrupted_store(tmp_path):
    study = small()
    full = run_study(study, tmp_path / "full.h5", jobs=1, quiet=True)
    # simulate an interruption: a partial store with the first 4 points written
    out = tmp_path / "res.h5"
    first = run_study(small(), tmp_path / "tmp.h5", jobs=1, quiet=True)
    with h5py.File(first.store, "r") as src:
        done = src["sweep/independent"]
        from gearsweep.config import dump_study
        from gearsweep.models import get_model

        model = get_model("sbg_mesh")
        w = StoreWriter(
            out,
            dump_study(study),
            "small",
            "sbg_mesh",
            {
                "parameter": "backlash",
                "parameter_label": "b",
                "parameter_unit": "-",
                "observables": model.observables,
                "observable_labels": model.observable_labels,
                "observable_units": model.observable_units,
                "state_names": model.state_names,
                "lines": sweep_lines(study),
            },
            {"max_points": 40, "exponents": 2, "dim": 2},
            "",
        )
        for i in range(4):
            w.write_point(
                "independent",
                i,
                {
                    k: done[k][i]
                    for k in (
                        "lyapunov",
                        "rms",
                        "motion",
                        "period",
                        "status",
                        "final_state",
                        "n_events",
                        "compute_s",
                    )
                }
                | {"poincare": done["poincare"][i][:40]},
            )
        w.close(1.0)
    assert partial_path(out).exists() and not out.exists()
    resumed = run_study(
        study, out, jobs=2, quiet=True, resume=True, overwrite=True, auto_jobs=False
    )
    assert resumed.store == out and not partial_path(out).exists()
    _same(_read(full.store), _read(out))


def test_resume_refuses_other_study(tmp_path):
    out = tmp_path / "x.h5"
    w = StoreWriter(
        out,
        "study: other\n",
        "other",
        "sbg_mesh",
        None,
        {"max_points": 1, "exponents": 1, "dim": 2},
        "",
    )
    w.close(0.0)
    with pytest.raises(StoreError, match="different study file"):
        run_study(small(), out, jobs=1, quiet=True, resume=True, overwrite=True)


def test_small_study_runs_in_process():
    from gearsweep.runner import effective_jobs, estimated_seconds

    study = small()
    assert estimated_seconds(study, 9) < 0.1
    assert effective_jobs(2, study, 9, 5) == 1
    big = small(solver={"steps_per_period": 256, "transient_periods": 500, "periods": 2000})
    assert effective_jobs(2, big, 401, 20) == 2 and effective_jobs(4, big, 401, 3) == 3


def test_newer_schema_refused(tmp_path):
    p = tmp_path / "new.h5"
    with h5py.File(p, "w") as f:
        f.attrs["schema_version"] = 99
    with pytest.raises(StoreError, match="schema version 99"):
        open_store(p)


def test_dask_backend_matches_loky(tmp_path):
    pytest.importorskip("distributed")
    study = small()
    a = run_study(study, tmp_path / "loky.h5", jobs=2, quiet=True, auto_jobs=False)
    b = run_study(study, tmp_path / "dask.h5", jobs=2, backend="dask", quiet=True)
    _same(_read(a.store), _read(b.store))
