"""Studies on a Dask cluster (a LocalCluster of two worker processes): the same numbers as
loky, also when a worker is killed mid-study."""

from __future__ import annotations

import os
import signal
import threading

import h5py
import numpy as np
import pytest

pytest.importorskip("distributed")

from gearsweep.config import resolve_study  # noqa: E402
from gearsweep.runner import run_study  # noqa: E402
from gearsweep.runner.pool import TaskPool  # noqa: E402
from gearsweep.runner.tasks import EvaluateValues, Evaluations  # noqa: E402

STUDY = {
    "study": "on_dask",
    "model": {"name": "sbg_mesh", "params": {"zeta": 0.05, "d3": 1.0, "backlash": 0.9}},
    "solver": {"steps_per_period": 64, "transient_periods": 30, "periods": 60},
    "analysis": {"lyapunov": {"exponents": 1}},
    "sweep": {
        "parameter": "backlash",
        "values": {"start": 1.0, "stop": 2.0, "num": 24},
        "direction": "independent",
    },
}
FIELDS = ("lyapunov", "poincare", "final_state", "rms", "n_events", "status")


def test_local_cluster_gives_the_numbers_of_loky(tmp_path):
    study = resolve_study(STUDY)
    run_study(study, tmp_path / "loky.h5", jobs=2, backend="loky", quiet=True, auto_jobs=False)
    run_study(study, tmp_path / "dask.h5", jobs=2, backend="dask", quiet=True)
    with h5py.File(tmp_path / "loky.h5") as a, h5py.File(tmp_path / "dask.h5") as b:
        assert b.attrs["backend"] == "dask"
        for name in FIELDS:
            x, y = a["sweep/independent/" + name][()], b["sweep/independent/" + name][()]
            assert np.array_equal(x, y, equal_nan=True), name


@pytest.mark.slow  # a cluster start, a worker restart: ~30 s
def test_killed_worker_has_its_tasks_rerun_with_the_same_numbers():
    """SIGKILL one of the two workers after the first result: the scheduler gives its tasks
    to the other (and to the restarted one), and every number is the in-process one."""
    study = resolve_study(STUDY)
    values = np.linspace(1.0, 2.0, 48)
    tasks = [EvaluateValues(study, "backlash", tuple(values[c : c + 4])) for c in range(0, 48, 4)]
    with TaskPool(1) as inline:
        reference = Evaluations.concatenate(inline.map(tasks))
    killed = threading.Event()
    with TaskPool(2, backend="dask", preload=("sbg_mesh", 1, True, "variational")) as pool:
        pids = list(pool._client.run(os.getpid).values())
        assert len(pids) == 2

        def kill_one(_n: int) -> None:
            if not killed.is_set():
                killed.set()
                os.kill(pids[0], signal.SIGKILL)

        got = Evaluations.concatenate(pool.map(tasks, progress=kill_one))
    assert killed.is_set()
    assert np.array_equal(got.lle, reference.lle, equal_nan=True)
    assert np.array_equal(got.status, reference.status)
    assert np.array_equal(got.motion, reference.motion)
