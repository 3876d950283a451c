"""Cost of one integration step of each built-in model, against the sbg_mesh step, in one
process (``make bench`` runs it; benchmarks/README.md has the table).

Each model runs at its defaults (the parameters ``gearsweep models NAME`` lists) from its
default initial state, with one tangent vector and the Poincaré/RMS bookkeeping a study does
(plus the friction modes of straight_bevel_7dof, ``VARIANTS``), at 256 steps per forcing
period for all (the reference point setting of bench.py; every model is stable there), so
that the per-step costs compare like with like. The repetitions are interleaved across the
models (a background load slows all alike) and the best is kept. ns per step = best time /
(steps per period · periods); it includes the steps redone around located crossings, whose
rate is printed too.

    .venv/bin/python benchmarks/bench_models.py [--periods 400] [--reps 5]
"""

from __future__ import annotations

import argparse
import time

from gearsweep.models import get_model, model_names
from gearsweep.solvers.codegen import kernel_module
from gearsweep.solvers.point import integrate

REFERENCE = "sbg_mesh"
STEPS = 256
#: further rows: (label, model, parameter overrides): the friction modes of the straight bevel
#: pair (the default row is its `kinematic` mode)
VARIANTS = [
    ("  friction none", "straight_bevel_7dof", {"friction": "none"}),
    ("  sliding_vel.", "straight_bevel_7dof", {"friction": "sliding_velocity"}),
    (
        "  sliding, lit.",
        "straight_bevel_7dof",
        {"friction": "sliding_velocity", "coefficients": "seed_literal", "omega": 0.3},
    ),
    ("  ω 1, f1m 0.02", "sbg_bearings", {"omega": 1.0, "force": 0.02}),
]


def _setup(name: str, overrides: dict | None = None) -> dict:
    model = get_model(name)
    prm = model.defaults()
    prm.update(overrides or {})
    steps = STEPS
    return {
        "model": model,
        "p": model.pack(prm),
        "T": model.period(prm),
        "periodic": model.periodic_excitation(prm),
        "y0": model.default_initial_state(prm),
        "steps": int(steps),
    }


def _run(c: dict, periods: int):
    return integrate(
        c["model"],
        c["p"],
        c["T"],
        c["periodic"],
        c["y0"],
        steps_per_period=c["steps"],
        transient_periods=0,
        periods=periods,
        exponents=1,
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=400, help="periods timed per repetition")
    ap.add_argument("--reps", type=int, default=5, help="interleaved repetitions")
    args = ap.parse_args(argv)
    rows = [(n, n, {}) for n in [REFERENCE] + [n for n in model_names() if n != REFERENCE]]
    rows += VARIANTS
    names = [label for label, _, _ in rows]
    print(
        f"\n[models] ns per RK4 step of each built-in model at its defaults, 1 tangent vector, "
        f"{args.periods} periods, best of {args.reps} interleaved repetitions"
    )
    cases = {}
    for label, name, overrides in rows:
        t0 = time.perf_counter()
        kernel_module(get_model(name), 1)
        cases[label] = _setup(name, overrides)
        _run(cases[label], 2)  # warm-up (loads the cache, or compiles)
        cases[label]["load_s"] = time.perf_counter() - t0
    best = {n: float("inf") for n in names}
    events = {}
    for _ in range(args.reps):
        for name in names:
            t = time.perf_counter()
            res = _run(cases[name], args.periods)
            best[name] = min(best[name], time.perf_counter() - t)
            events[name] = res.n_events / args.periods
            if res.status != 0:
                print(f"  {name}: status {res.status} ({res.message})")
    ref = best[REFERENCE] / (cases[REFERENCE]["steps"] * args.periods)
    hdr = (
        f"  {'model':<20}{'dim':>4}{'switch':>7}{'steps/T':>9}{'events/T':>9}"
        f"{'ns/step':>10}{'× sbg_mesh':>11}{'kernel load (s)':>16}"
    )
    print(hdr)
    print("  " + "-" * (len(hdr) - 2))
    for name in names:
        c = cases[name]
        per_step = best[name] / (c["steps"] * args.periods)
        print(
            f"  {name:<20}{c['model'].dim:>4}{c['model'].n_switch:>7}{c['steps']:>9}"
            f"{events[name]:>9.2f}{per_step * 1e9:>10.1f}{per_step / ref:>11.2f}"
            f"{c['load_s']:>16.1f}"
        )
    print(
        "  (sbg_torsional runs on sbg_mesh's kernel: the regular steps read its 20 stiffness "
        "harmonics from the per-period table, the located sub-steps at crossings evaluate "
        "them directly, hence the ratio above 1)"
    )
    print(
        "  (straight_bevel_7dof: the default row is friction: kinematic; `sliding, lit.` is "
        "sliding_velocity with the seed's coefficients at ω = 0.3, where the mesh sticks "
        "(Filippov sliding) over ~29 % of the time, at 256 steps per period)"
    )
    print(
        "  (sbg_bearings: the default row is Table 1's pair at 3000 rpm, ω = 0.092, periodic; "
        "`ω 1, f1m 0.02` the chaotic point of the force study, with impacts; 4 × 14 balls, "
        "the Hertz contacts not located)"
    )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
