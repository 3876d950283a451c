"""How the step count of sbg_bearings (seed 003) was chosen: the largest Lyapunov exponent and
the state after a fixed time against the steps per mesh period, at a chaotic (f1m = 0.02) and
a periodic (f1m = 0.08) force of the force study (ω = 1), in one process (``make bench``;
docs/models/sbg_bearings.md has the table).

The Hertz ball contacts are C¹ and are not located: a ball entering or leaving its load zone
inside a step costs RK4 its order locally (MODELS.md §4.7). At the periodic point the final
state of N and 2N steps shows the order that is left; at the chaotic one single trajectories
diverge, and the LLE is compared with its own spread over nearby initial states at the same N.

    .venv/bin/python benchmarks/bench_steps.py [--periods 1000] [--transient 300]
"""

from __future__ import annotations

import argparse

import numpy as np

from gearsweep.models import get_model
from gearsweep.solvers.point import integrate

MODEL = "sbg_bearings"
STEPS = (120, 240, 480, 960, 1920)
FORCES = (0.02, 0.08)


def _run(model, prm, y0, n, transient, periods):
    return integrate(
        model,
        model.pack(prm),
        model.period(prm),
        False,
        y0,
        steps_per_period=n,
        transient_periods=transient,
        periods=periods,
        exponents=1,
    )


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--periods", type=int, default=1000, help="analysed mesh periods")
    ap.add_argument("--transient", type=int, default=300, help="transient mesh periods")
    args = ap.parse_args(argv)
    model = get_model(MODEL)
    print(
        f"\n[steps] {MODEL}: LLE (per τ) vs steps per mesh period at ω = 1, "
        f"{args.transient} + {args.periods} periods; the `auto` rule gives 480"
    )
    for force in FORCES:
        prm = model.defaults()
        prm.update(omega=1.0, force=force)
        y0 = model.default_initial_state(prm)
        print(f"  f1m = {force}:")
        print(f"  {'N':>6}{'LLE':>12}{'|Δy| vs 2N':>14}")
        finals = {}
        lles = {}
        for n in STEPS:
            res = _run(model, prm, y0, n, args.transient, args.periods)
            finals[n] = res.final_state
            lles[n] = float(res.lyapunov[0])
        for n in STEPS:
            nxt = 2 * n
            dy = f"{np.max(np.abs(finals[n] - finals[nxt])):>14.2e}" if nxt in finals else " " * 14
            print(f"  {n:>6}{lles[n]:>12.6f}{dy}")
        # the spread of the estimate itself: nearby initial states at N = 480
        spread = []
        rng = np.random.default_rng(1)
        for _ in range(4):
            y = y0 + rng.normal(scale=1e-3, size=y0.shape)
            spread.append(float(_run(model, prm, y, 480, args.transient, args.periods).lyapunov[0]))
        print(
            f"  LLE at N = 480 from 4 nearby initial states: mean {np.mean(spread):.6f}, "
            f"std {np.std(spread, ddof=1):.2e} (the estimate's own spread)"
        )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
