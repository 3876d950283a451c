"""Processes that load a model's kernels at once compile them once (codegen.compile_lock).

Spawned workers load the kernels while the run process compiles them, and the Dask workers of
one host all load them at their start. Without the lock each compiled the same kernel side by
side (numba's cache writes are atomic, so only time was lost); with it one compiles, the others
wait for it and load numba's cache.
"""

from __future__ import annotations

import os
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import pytest

from gearsweep.solvers.codegen import compile_lock

EXAMPLE = Path(__file__).resolve().parent.parent / "examples" / "models" / "duffing.py"

# waits for the start file, loads the example's scalar kernel as a worker does, and prints how
# many signatures numba compiled and how many it loaded from the cache
LOADER = textwrap.dedent("""\
    import os, sys, time
    from gearsweep.models import canonical_name, get_model
    from gearsweep.runner.pool import preload_kernels
    from gearsweep.solvers.codegen import kernel_module
    name = canonical_name(sys.argv[1])
    while not os.path.exists(sys.argv[2]):
        time.sleep(0.005)
    preload_kernels(name, 1, False)
    stats = kernel_module(get_model(name), 1).integrate_point.stats
    print(sum(stats.cache_misses.values()), sum(stats.cache_hits.values()))
    """)


@pytest.mark.slow
def test_workers_starting_at_once_compile_a_kernel_once(tmp_path):
    """Two processes load the kernel of a model never compiled in their kernel directory, at
    the same moment: one compiles it (about 20 s), the other loads what it wrote."""
    env = {**os.environ, "GEARSWEEP_KERNEL_DIR": str(tmp_path / "kernels")}
    go = tmp_path / "go"
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", LOADER, str(EXAMPLE), str(go)],
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            env=env,
        )
        for _ in range(2)
    ]
    time.sleep(3.0)  # both have imported gearsweep and wait for the start
    go.touch()
    counts = []
    for proc in procs:
        out, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err[-2000:]
        counts.append(tuple(int(v) for v in out.split()))
    assert sorted(counts) == [(0, 1), (1, 0)], counts  # (compiled, loaded) per process


def test_the_lock_excludes_and_is_released(tmp_path, monkeypatch):
    """A second holder waits until the first leaves the block (flock on its own open file),
    and can take it at once afterwards; a kernel directory that cannot be created runs the
    block unlocked."""
    monkeypatch.setenv("GEARSWEEP_KERNEL_DIR", str(tmp_path))
    order: list[str] = []
    inside = threading.Event()

    def second() -> None:
        inside.wait()
        with compile_lock("sbg_mesh"):
            order.append("second in")

    thread = threading.Thread(target=second)
    thread.start()
    with compile_lock("sbg_mesh"):
        inside.set()
        time.sleep(0.3)
        order.append("first out")
    thread.join(timeout=10)
    assert order == ["first out", "second in"]
    assert (tmp_path / ".lock_gearsweep_models_sbg_mesh").exists()

    blocked = tmp_path / "file"
    blocked.write_text("")
    monkeypatch.setenv("GEARSWEEP_KERNEL_DIR", str(blocked / "kernels"))  # under a file
    with compile_lock("sbg_mesh"):
        order.append("unlocked")
    assert order[-1] == "unlocked"


def test_a_cached_kernel_is_loaded_without_the_lock(tmp_path, monkeypatch):
    """The lock is taken only where numba's cache has no index of the entry points newer than
    the kernel file: loads of a cached kernel stay side by side (a Dask host's workers all load
    at their start)."""
    from gearsweep.models import get_model
    from gearsweep.solvers.codegen import _kernel_file, kernels_cached

    monkeypatch.setenv("GEARSWEEP_KERNEL_DIR", str(tmp_path))
    monkeypatch.delenv("NUMBA_CACHE_DIR", raising=False)
    mesh = get_model("sbg_mesh")
    path, source = _kernel_file(mesh, 1)
    assert not kernels_cached(mesh, 1, False)  # no kernel file
    path.write_text(source)
    cache = tmp_path / "__pycache__"
    cache.mkdir()
    point = cache / f"{path.stem}.integrate_point-900.py311.nbi"
    point.write_text("")
    os.utime(path, (1000.0, 1000.0))
    os.utime(point, (900.0, 900.0))  # older than the kernel file: stale
    assert not kernels_cached(mesh, 1, False)
    os.utime(point, (1100.0, 1100.0))
    assert kernels_cached(mesh, 1, False)
    assert not kernels_cached(mesh, 1, True)  # the ensemble kernel's entry is missing
    ens = cache / f"{path.stem}.integrate_ensemble-1400.py311.nbi"
    ens.write_text("")
    os.utime(ens, (1100.0, 1100.0))
    assert kernels_cached(mesh, 1, True)
    assert not kernels_cached(mesh, 2, False)  # another kernel: another file
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "elsewhere"))
    assert not kernels_cached(mesh, 1, True)

    held = []
    monkeypatch.delenv("NUMBA_CACHE_DIR")
    with compile_lock(mesh, 1, True):
        held.append((tmp_path / ".lock_gearsweep_models_sbg_mesh").exists())
    assert held == [False]  # cached: no lock file taken


@pytest.mark.parametrize(
    "method, exponents, ensemble, want",
    [("variational", 2, True, (2, True)), ("two_trajectory", 1, False, (0, False))],
)
def test_workers_preload_the_kernel_of_the_studys_method(
    monkeypatch, method, exponents, ensemble, want
):
    """A worker loads, under the lock, the kernel its tasks call: the two-trajectory estimate's
    has no tangent vectors (a kernel of its own), the variational one has one per exponent."""
    from gearsweep.runner.pool import preload_kernels
    from gearsweep.solvers import codegen, point

    seen = {}

    class Held:
        def __init__(self, model, n_tangent, lanes):
            seen["lock"] = (n_tangent, lanes)

        def __enter__(self):
            return self

        def __exit__(self, *exc):
            return False

    monkeypatch.setattr(codegen, "compile_lock", Held)
    monkeypatch.setattr(point, "short_run", lambda m, p, y, k, how: seen.update(run=(k, how)))
    monkeypatch.setattr(point, "short_run_lanes", lambda m, p, y, k: seen.update(lanes=k))
    assert preload_kernels("sbg_mesh", exponents, ensemble, method) == os.getpid()
    assert seen["lock"] == want
    assert seen["run"] == (exponents, method)
    assert ("lanes" in seen) is ensemble
