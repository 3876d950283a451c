"""Section "two cores": `-j 2` against `-j 1`, forked against spawned workers, and the ceiling.

The issue's scaling setting: a 401-point independent backlash sweep of sbg_mesh (b 0.2-1.95,
256 steps per period, 500 + 2000 periods, one tangent vector), run by the `gearsweep` command
as a user runs it, whole wall-clock time including the process's start. Interleaved rounds of

* `-j 1` (in-process);
* `-j 2` with `run.start_method: fork` (workers copied from the run process, kernels loaded);
* `-j 2` with `run.start_method: spawn` (joblib's loky workers: fresh interpreters);

and two measurements that bound what `-j 2` can give on this machine:

* **start-up**: `gearsweep run` of the same study cut to one point and one period (imports,
  kernel load from numba's cache, store);
* **the machine's two-core ceiling**: the same block of points integrated by the ensemble kernel
  in one process alone, then in two processes at once (no runner, no communication): the
  throughput ratio two cores give to pure computing here.

The stores of every `-j` and start method are compared with the `-j 1` store (lyapunov, final
states, status): equal to the last bit, or the script exits 1. Run:
``.venv/bin/python benchmarks/bench_scaling.py [--rounds N]`` (``make bench`` runs it).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import h5py
import numpy as np

ROOT = Path(__file__).resolve().parent.parent
GS = Path(sys.executable).with_name("gearsweep")
STUDY = """\
study: bench_scale
model: {name: sbg_mesh, params: {zeta: 0.05, d3: 1.0, backlash: 0.9}}
solver: {method: rk4, steps_per_period: 256, transient_periods: 500, periods: 2000}
analysis: {lyapunov: {exponents: 1}}
sweep: {parameter: backlash, values: {start: 0.2, stop: 1.95, num: 401}, direction: independent}
"""
FIELDS = ("lyapunov", "final_state", "status")

# one process's share of the ceiling measurement: 64 points of the sweep, 4 ensemble blocks
_CEILING = """
import sys, time
import numpy as np
from gearsweep.models import get_model
from gearsweep.solvers.point import integrate_ensemble, short_run_lanes
m = get_model("sbg_mesh")
P = [{**m.defaults(), "zeta": 0.05, "d3": 1.0, "backlash": float(b)}
     for b in np.linspace(0.2, 1.95, 64)]
short_run_lanes(m, P[0], m.default_initial_state(P[0]))
sys.stdout.write("ready\\n"); sys.stdout.flush(); sys.stdin.readline()
t0 = time.perf_counter()
integrate_ensemble(m, [m.pack(p) for p in P], [m.period(p) for p in P], True,
                   [m.default_initial_state(p) for p in P])
print(time.perf_counter() - t0)
"""


def _run(study: Path, out: Path, *args: str) -> float:
    out.unlink(missing_ok=True)
    t0 = time.perf_counter()
    subprocess.run(
        [str(GS), "run", str(study), "--out", str(out), "-q", *args],
        check=True,
        stdout=subprocess.DEVNULL,
    )
    return time.perf_counter() - t0


def _ceiling(n: int) -> float:
    """Seconds of the 64-point block in each of ``n`` processes started together (the
    slowest); the processes load the kernel first, then compute on a common signal."""
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", _CEILING],
            stdin=subprocess.PIPE,
            stdout=subprocess.PIPE,
            text=True,
        )
        for _ in range(n)
    ]
    for p in procs:
        assert p.stdout.readline().strip() == "ready"
    for p in procs:
        p.stdin.write("go\n")
        p.stdin.flush()
    times = [float(p.communicate()[0].strip()) for p in procs]
    return max(times)


def _same(a: Path, b: Path) -> bool:
    with h5py.File(a) as x, h5py.File(b) as y:
        gx, gy = x["sweep/independent"], y["sweep/independent"]
        return all(np.array_equal(gx[f][()], gy[f][()], equal_nan=True) for f in FIELDS)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--rounds", type=int, default=3)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        study = tmp / "scale.yaml"
        study.write_text(STUDY)
        cut = ("--set", "sweep.values.num=1", "--set", "solver.transient_periods=0")
        _run(study, tmp / "warm.h5", "-j", "1", *cut, "--set", "solver.periods=1")
        runs = {
            "-j 1": ("-j", "1"),
            "-j 2, fork": ("-j", "2", "--set", "run.start_method=fork"),
            "-j 2, spawn (loky)": ("-j", "2", "--set", "run.start_method=spawn"),
        }
        times: dict[str, list[float]] = {k: [] for k in runs}
        start: list[float] = []
        ceiling1: list[float] = []
        ceiling2: list[float] = []
        equal = True
        for r in range(args.rounds):
            start.append(_run(study, tmp / "one.h5", "-j", "1", *cut, "--set", "solver.periods=1"))
            for name, extra in runs.items():
                out = tmp / f"{r}_{name.split(',')[-1].strip().replace(' ', '_')}.h5"
                times[name].append(_run(study, out, *extra))
                if name != "-j 1":
                    equal &= _same(tmp / f"{r}_-j_1.h5", out)
            ceiling1.append(_ceiling(1))
            ceiling2.append(_ceiling(2))
    best = {k: min(v) for k, v in times.items()}
    print(f"401-point sbg_mesh sweep (500 + 2000 periods), best of {args.rounds} rounds")
    print("| run | wall s (best) | all rounds | speed-up over -j 1 |")
    print("|---|---:|---|---:|")
    for name, v in times.items():
        rounds = ", ".join(f"{t:.2f}" for t in v)
        print(f"| {name} | {best[name]:.2f} | {rounds} | {best['-j 1'] / best[name]:.2f} |")
    print(f"start-up (1 point, 1 period): best {min(start):.2f} s")
    c1, c2 = min(ceiling1), min(ceiling2)
    print(
        f"two-core ceiling: 64 points in one process alone {c1:.2f} s, in each of two at once "
        f"{c2:.2f} s: throughput x{2 * c1 / c2:.2f} from the second core"
    )
    s, w = min(start), best["-j 1"] - min(start)
    print(
        f"bound for -j 2 with instant workers and that ceiling: "
        f"(start-up + work) / (start-up + work / ceiling) = "
        f"{(s + w) / (s + w / (2 * c1 / c2)):.2f}"
    )
    print(f"stores equal to -j 1, bit for bit: {'yes' if equal else 'NO'}")
    return 0 if equal else 1


if __name__ == "__main__":
    sys.exit(main())
