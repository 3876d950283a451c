"""Cost of the generated kernel against the model size: compile time, cache-load time and ns
per step for DIM = 2, 6, 14, 38 with k = 1 and k = DIM tangent vectors, on the synthetic chain
of benchmarks/chain_model.py (``make bench`` runs it; benchmarks/README.md has the table).

Each size is its own plug-in file; each measurement runs in a fresh process (a cold compile
into an empty kernel folder, then a second process that loads the cache).

    .venv/bin/python benchmarks/bench_size.py [--dims 2 6 14 38] [--quick]
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import tempfile
import time
from pathlib import Path

BENCH = Path(__file__).resolve().parent
TEMPLATE = (BENCH / "chain_model.py").read_text()

MEASURE = r"""
import json, sys, time
t0 = time.perf_counter()
from gearsweep.models import get_model
from gearsweep.solvers.codegen import kernel_module
from gearsweep.solvers.point import integrate
model = get_model(sys.argv[1])
k = int(sys.argv[2]); steps = int(sys.argv[3]); periods = int(sys.argv[4])
prm = model.defaults()
t1 = time.perf_counter()
kernel_module(model, k)
res = integrate(model, model.pack(prm), model.period(prm), True, model.default_initial_state(prm),
                steps_per_period=steps, transient_periods=0, periods=1, exponents=k)
t2 = time.perf_counter()
best = float("inf")
for _ in range(3):
    t = time.perf_counter()
    res = integrate(model, model.pack(prm), model.period(prm), True,
                    model.default_initial_state(prm), steps_per_period=steps,
                    transient_periods=0, periods=periods, exponents=k)
    best = min(best, time.perf_counter() - t)
assert res.status == 0, res.message
print(json.dumps({"import_s": t1 - t0, "kernel_s": t2 - t1,
                  "ns_per_step": best / (steps * periods) * 1e9, "events": res.n_events}))
"""


def measure(model_file: Path, k: int, kernels: Path, periods: int, fast: bool = True) -> dict:
    env = {
        "GEARSWEEP_KERNEL_DIR": str(kernels),
        "PATH": "/usr/bin:/bin",
        "GEARSWEEP_FAST_INLINE": "1" if fast else "0",
    }
    cmd = [sys.executable, "-c", MEASURE, str(model_file), str(k), "128", str(periods)]
    out = subprocess.run(cmd, capture_output=True, text=True, env=env, timeout=3600)
    if out.returncode != 0:
        raise RuntimeError(out.stderr[-2000:])
    return json.loads(out.stdout.strip().splitlines()[-1])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--dims", type=int, nargs="+", default=[2, 6, 14, 38])
    ap.add_argument("--quick", action="store_true", help="fewer periods per timing")
    ap.add_argument(
        "--numba-inlining",
        action="store_true",
        help="compile with numba's own IR inliner (GEARSWEEP_FAST_INLINE=0): the 'before' row",
    )
    args = ap.parse_args()
    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for dim in args.dims:
            masses = dim // 2
            model_file = tmp / f"chain_{dim}.py"
            model_file.write_text(TEMPLATE.replace("N_MASSES = 3  #", f"N_MASSES = {masses}  #"))
            for k in sorted({1, dim}):
                kernels = tmp / f"kernels_{dim}_{k}"
                periods = max(2, (20 if args.quick else 100) // max(1, dim * k // 16))
                t = time.perf_counter()
                fast = not args.numba_inlining
                cold = measure(model_file, k, kernels, periods, fast)
                warm = measure(model_file, k, kernels, periods, fast)
                rows.append((dim, k, cold["kernel_s"], warm["kernel_s"], warm["ns_per_step"]))
                print(
                    f"DIM {dim:>3}  k {k:>3}: compile {cold['kernel_s']:7.1f} s, "
                    f"cache load {warm['kernel_s']:6.2f} s, {warm['ns_per_step']:10.0f} ns/step "
                    f"({time.perf_counter() - t:.0f} s)",
                    flush=True,
                )
    print("\n| DIM | k | compile (s) | load from cache (s) | ns per step |")
    print("|---:|---:|---:|---:|---:|")
    for dim, k, c, w, ns in rows:
        print(f"| {dim} | {k} | {c:.1f} | {w:.2f} | {ns:.0f} |")
    bad = [r for r in rows if r[2] > 60.0 or r[3] > 1.0]
    if bad:
        print(f"\nover the limits (compile 60 s, cache load 1 s): {bad}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
