"""Runs that survive anything: SIGINT, SIGTERM and SIGKILL of the parent, a killed worker, a
second run into the same output, two runs compiling into an empty kernel folder. Each run is
a real `gearsweep run` process in its own session (as from a terminal); its store after
`--resume` must equal an uninterrupted run's, bitwise, and no worker may outlive it."""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from gearsweep.config import load_study
from gearsweep.runner import run_study
from gearsweep.store import StoreError, open_store, partial_path

STUDY = textwrap.dedent("""\
    study: survive
    model: {name: sbg_mesh, params: {d3: 1.0}}
    solver: {steps_per_period: 256, transient_periods: 200, periods: 800}
    analysis: {lyapunov: {exponents: 1}}
    sweep: {parameter: backlash, values: {start: 0.5, stop: 2.0, num: 161}, direction: both}
    run: {batch_size: 8}
    """)


@pytest.fixture(scope="module")
def study_file(tmp_path_factory):
    d = tmp_path_factory.mktemp("survive")
    path = d / "survive.yaml"
    path.write_text(STUDY)
    return path


@pytest.fixture(scope="module")
def reference(study_file):
    """The uninterrupted run (in-process; the numbers do not depend on the worker count)."""
    out = study_file.with_name("reference.h5")
    return run_study(load_study(study_file), out, jobs=1, quiet=True).store


def gearsweep(*args, **kwargs) -> subprocess.Popen:
    """`gearsweep ARGS` in a new session (its own process group), as a terminal starts it."""
    return subprocess.Popen(
        [sys.executable, "-m", "gearsweep", *map(str, args)],
        stdout=subprocess.PIPE,
        stderr=subprocess.STDOUT,
        start_new_session=True,
        **kwargs,
    )


def group_members(pgid: int) -> list[int]:
    """Live processes of a process group (from /proc)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if fields[0] != "Z" and int(fields[2]) == pgid:
            pids.append(int(entry.name))
    return pids


def worker_processes(parent: int) -> list[int]:
    """The worker processes of a run (its children, forked or loky's, not multiprocessing's
    resource tracker)."""
    pids = []
    for pid in group_members(parent):
        try:
            fields = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == parent and b"tracker" not in _cmdline(pid):
            pids.append(pid)
    return pids


def _cmdline(pid: int) -> bytes:
    try:
        return Path(f"/proc/{pid}/cmdline").read_bytes()
    except OSError:
        return b""


def assert_no_orphans(pgid: int, within: float = 3.0) -> None:
    deadline = time.monotonic() + within
    while group_members(pgid) and time.monotonic() < deadline:
        time.sleep(0.1)
    left = group_members(pgid)
    for pid in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, f"processes outlived the run: {left}"


def rows_done(out: Path) -> int:
    try:
        with open_store(out) as r:
            return sum(int(line.done.sum()) for line in r.lines())
    except (StoreError, OSError, KeyError):
        return 0


def wait_for_rows(out: Path, proc: subprocess.Popen, n: int, timeout: float = 60.0) -> None:
    deadline = time.monotonic() + timeout
    while rows_done(out) < n:
        assert proc.poll() is None, proc.stdout.read().decode()
        assert time.monotonic() < deadline, "the run wrote no rows"
        time.sleep(0.05)


def assert_same_sweep(a: Path, b: Path) -> None:
    with open_store(a) as ra, open_store(b) as rb:
        la, lb = ra.lines(), rb.lines()
        assert rb.header().complete
    assert [x.name for x in la] == [y.name for y in lb]
    for x, y in zip(la, lb, strict=True):
        for field in x.__dataclass_fields__:
            if field == "compute_s":
                continue
            u, v = getattr(x, field), getattr(y, field)
            if isinstance(u, np.ndarray):
                np.testing.assert_array_equal(u, v, err_msg=f"{x.name}/{field}")
            else:
                assert u == v, f"{x.name}/{field}"


def resume(study_file: Path, out: Path, jobs: int = 2) -> None:
    proc = gearsweep("run", study_file, "--out", out, "--resume", "-q", "-j", jobs)
    output = proc.communicate(timeout=300)[0].decode()
    assert proc.returncode == 0, output


@pytest.mark.parametrize("jobs", [1, 2])
def test_ctrl_c_exits_130_and_resumes_to_the_same_store(tmp_path, study_file, reference, jobs):
    out = tmp_path / "k.h5"
    proc = gearsweep("run", study_file, "--out", out, "-q", "-j", jobs)
    wait_for_rows(out, proc, 20)
    os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does: the whole group
    output = proc.communicate(timeout=60)[0].decode()
    assert proc.returncode == 130, output
    assert "Traceback" not in output and "--resume" in output
    assert_no_orphans(proc.pid)
    with open_store(out) as r:
        assert r.header().partial and not r.header().complete
        lines = r.lines()
    assert 0 < sum(int(x.done.sum()) for x in lines) < 322
    assert not any(x.failed.any() for x in lines)  # the interrupt failed no point
    resume(study_file, out)
    assert_same_sweep(reference, out)


def test_sigterm_exits_143_and_resumes(tmp_path, study_file, reference):
    out = tmp_path / "t.h5"
    proc = gearsweep("run", study_file, "--out", out, "-q", "-j", 2)
    wait_for_rows(out, proc, 20)
    proc.send_signal(signal.SIGTERM)  # the parent only, as a batch system does
    output = proc.communicate(timeout=60)[0].decode()
    assert proc.returncode == 143, output
    assert_no_orphans(proc.pid)
    resume(study_file, out)
    assert_same_sweep(reference, out)


@pytest.mark.parametrize("delay", [0.1, 0.3, 0.6])
def test_ctrl_c_while_starting_exits_130(tmp_path, study_file, delay):
    """Ctrl-C while the command imports, loads the study or compiles: exit 130 at once, no
    traceback (a KeyboardInterrupt inside an import used to surface as another error)."""
    proc = gearsweep("run", study_file, "--out", tmp_path / "e.h5", "-q")
    time.sleep(delay)
    os.killpg(proc.pid, signal.SIGINT)
    output = proc.communicate(timeout=60)[0].decode()
    assert proc.returncode == 130, output
    assert "Traceback" not in output and "Aborted" not in output
    assert_no_orphans(proc.pid)


def _kill_and_resume(tmp_path, study_file, reference, delay: float) -> None:
    out = tmp_path / f"kill_{delay:.2f}.h5"
    proc = gearsweep("run", study_file, "--out", out, "-q", "-j", 2)
    time.sleep(delay)
    proc.kill()
    proc.wait()
    assert_no_orphans(proc.pid)
    partial = partial_path(out)
    if partial.exists():  # the store opens at any moment, and says it is incomplete
        with open_store(out) as r:
            assert r.header().partial and not r.header().complete
    resume(study_file, out)
    assert_same_sweep(reference, out)


@pytest.mark.parametrize("delay", [1.2, 2.5])
def test_sigkill_then_resume_gives_the_same_store(tmp_path, study_file, reference, delay):
    _kill_and_resume(tmp_path, study_file, reference, delay)


@pytest.mark.slow
def test_sigkill_at_ten_random_moments(tmp_path, study_file, reference):
    rng = np.random.default_rng(2026)
    for delay in rng.uniform(0.3, 4.5, 10):
        _kill_and_resume(tmp_path, study_file, reference, float(delay))


@pytest.mark.parametrize("start", ["fork", "spawn"])
def test_a_killed_worker_costs_only_its_task(tmp_path, study_file, reference, start):
    out = tmp_path / "w.h5"
    proc = gearsweep(
        "run", study_file, "--out", out, "-q", "-j", 2, "--set", f"run.start_method={start}"
    )
    wait_for_rows(out, proc, 20)
    workers = worker_processes(proc.pid)
    if start == "spawn":
        assert all(b"LokyProcess" in _cmdline(p) for p in workers)
    assert workers, "no worker process found"
    os.kill(workers[0], signal.SIGKILL)
    output = proc.communicate(timeout=300)[0].decode()
    assert proc.returncode == 0, output
    assert "Traceback" not in output
    assert_same_sweep(reference, out)


def test_second_run_into_a_busy_output_is_refused(tmp_path, study_file):
    out = tmp_path / "busy.h5"
    # long enough (about 10 s) that it is still running when the second one starts
    first = gearsweep(
        "run", study_file, "--out", out, "-q", "-j", 2, "--set", "solver.periods=4000"
    )
    wait_for_rows(out, first, 5)
    before = partial_path(out).stat().st_ino
    second = gearsweep("run", study_file, "--out", out, "-q", "--overwrite")
    output = second.communicate(timeout=60)[0].decode()
    assert second.returncode == 2 and "another run" in output and "Traceback" not in output
    assert partial_path(out).stat().st_ino == before  # untouched
    assert first.wait(timeout=300) == 0
    with open_store(out) as r:
        assert r.header().complete


@pytest.mark.slow
def test_two_runs_with_an_empty_kernel_folder_both_succeed(tmp_path, study_file):
    env = dict(os.environ, GEARSWEEP_KERNEL_DIR=str(tmp_path / "kernels"))
    procs = [
        gearsweep(
            "run",
            study_file,
            "--out",
            tmp_path / f"r{i}.h5",
            "-q",
            "-j",
            1,
            "--set",
            "sweep.values.num=11",
            env=env,
        )
        for i in range(2)
    ]
    for p in procs:
        output = p.communicate(timeout=600)[0].decode()
        assert p.returncode == 0, output


STOCHASTIC_STUDY = textwrap.dedent("""\
    study: survive_stochastic
    model: {name: sbg_mesh, params: {d3: 1.0}}
    solver: {steps_per_period: 128, transient_periods: 200, periods: 600}
    stochastic:
      mean: [1.6, 1.7]
      variance: [0.0, 0.000625, 0.001764]
      samples: 150
      seed: 5
      method: both
      critical_variance: {means: [1.65]}
      quadrature: {grid_points: 41, range: [1.3, 2.0], verification: {draws: 24}}
    """)


def stochastic_reference(tmp_path: Path):
    """(study file, record) of :data:`STOCHASTIC_STUDY` run uninterrupted in one process."""
    path = tmp_path / "s.yaml"
    path.write_text(STOCHASTIC_STUDY)
    ref = run_study(load_study(path), tmp_path / "ref.h5", jobs=1, quiet=True).store
    with open_store(ref) as r:
        return path, r.stochastic()


def assert_same_stochastic(want, store: Path) -> None:
    """The stochastic record of ``store`` equals ``want``, every field."""
    import dataclasses

    with open_store(store) as r:
        got = r.stochastic()
    for name in ("monte_carlo", "quadrature", "lle_map", "curve"):
        a, b = getattr(want, name), getattr(got, name)
        for f in dataclasses.fields(a):
            np.testing.assert_array_equal(getattr(a, f.name), getattr(b, f.name))


@pytest.mark.slow
def test_sigkill_in_the_stochastic_part_then_resume(tmp_path):
    path, want = stochastic_reference(tmp_path)
    for delay in (2.0, 4.0, 6.0):
        out = tmp_path / f"s{delay}.h5"
        proc = gearsweep("run", path, "--out", out, "-q", "-j", 2)
        time.sleep(delay)
        proc.kill()
        proc.wait()
        assert_no_orphans(proc.pid)
        resume(path, out)
        assert_same_stochastic(want, out)


@pytest.mark.slow
def test_sigterm_while_draws_run_ahead_then_resume(tmp_path):
    """SIGTERM during the stochastic part on two jobs, while the worker computes draws ahead of
    the map's rounds (a feeder thread hands them over): the run stops with 143 at once, leaves
    no worker, and the resumed store holds the uninterrupted record. The signal comes at half
    and at four fifths of an uninterrupted two-job run's time (measured here: fixed delays
    fell after the end once the runs got faster)."""
    path, want = stochastic_reference(tmp_path)
    t0 = time.perf_counter()
    full = gearsweep("run", path, "--out", tmp_path / "full.h5", "-q", "-j", 2)
    output = full.communicate(timeout=300)[0].decode()
    length = time.perf_counter() - t0
    assert full.returncode == 0, output
    assert_same_stochastic(want, tmp_path / "full.h5")
    for delay in (0.5 * length, 0.8 * length):
        out = tmp_path / f"t{delay:.2f}.h5"
        proc = gearsweep("run", path, "--out", out, "-q", "-j", 2)
        time.sleep(delay)
        proc.send_signal(signal.SIGTERM)
        output = proc.communicate(timeout=30)[0].decode()
        assert proc.returncode == 143, output
        assert_no_orphans(proc.pid)
        resume(path, out)
        assert_same_stochastic(want, out)
