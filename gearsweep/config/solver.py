"""``solver:``: time integration of each point.

The three integer counts (``steps_per_period``, ``transient_periods``, ``periods``) may also
be swept as ``solver.<key>``; a sweep checks its values with the key's own rule here.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from gearsweep.config._checks import (
    Bool,
    Check,
    Choice,
    Int,
    Optional,
    Scope,
    StateVector,
    check_int,
)
from gearsweep.config._messages import Ctx, KeyPath
from gearsweep.config._schema import key, key_specs, section
from gearsweep.models import Model

AUTO = "auto"

SOLVER_METHODS = ("rk4",)
#: ``solver.ensemble``: lockstep kernel where points are independent, or one point at a time
ENSEMBLE_MODES = ("auto", "off")
#: solver keys a sweep may vary, as ``solver.<key>``
SWEEPABLE = ("steps_per_period", "transient_periods", "periods")
SOLVER_SWEEPABLE = tuple(f"solver.{name}" for name in SWEEPABLE)


#: steps per period of ``auto`` for a model that states no step scales (the former default)
AUTO_FALLBACK_STEPS = 256
#: RK4 is stable for h·ω_max < 2.8; a fixed step above this is refused (MODELS.md §6)
MAX_STEP_OMEGA = 2.5


@dataclass(frozen=True)
class StepsPerPeriod(Check):
    """``auto`` or an integer number of steps per forcing period."""

    label: str = ""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> int | str:
        if value == AUTO:
            return AUTO
        if isinstance(value, str):
            what = f"{self.label} must be" if self.label else "must be"
            raise ctx.error(path, f"{what} `auto` or an integer of at least 8", value)
        return check_int(ctx, value, path, 8, None, 1_000_000, self.label)

    def describe(self) -> str:
        return "`auto`, or an integer >= 8, at most 1000000"


@dataclass(frozen=True)
class EnsembleMode(Check):
    """``auto`` or ``off``; YAML reads a bare ``off`` (and ``no``, ``false``) as false, which
    means ``off`` too."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        if value is False:
            return "off"
        return Choice(ENSEMBLE_MODES)(ctx, value, path, scope)

    def describe(self) -> str:
        return "`auto` or `off`"


@section
class Solver:
    """Time integration: a fixed-step method with located switching-surface events."""

    method: str = key("rk4", Choice(SOLVER_METHODS), "integration method")
    steps_per_period: int | str = key(
        AUTO,
        StepsPerPeriod(),
        "integration steps per forcing period; `auto`: N = max(auto_min_steps, "
        "⌈auto_steps_per_fastest_period · ω_max T / 2π⌉, 20 · S) from the model's fastest "
        f"linear frequency ω_max and highest excitation harmonic S ({AUTO_FALLBACK_STEPS} for a "
        "model that states neither); a fixed N with h·ω_max > 2.5 is refused",
    )
    auto_min_steps: int = key(
        64, Int(8, limit=1_000_000), "`auto` steps: the least steps per forcing period"
    )
    auto_steps_per_fastest_period: int = key(
        50,
        Int(4, limit=100_000),
        "`auto` steps: steps per period 2π/ω_max of the model's fastest linear frequency",
    )
    transient_periods: int = key(
        500, Int(0, limit=1_000_000_000), "forcing periods integrated and discarded first"
    )
    periods: int = key(
        2000, Int(1, limit=1_000_000_000), "forcing periods analysed after the transient"
    )
    initial_state: tuple[float, ...] | None = key(
        None, Optional(StateVector()), "initial state; `null`: the model's default"
    )
    locate_switching: bool = key(
        True, Bool(), "locate each switching-surface crossing and restart the step there"
    )
    max_switches_per_step: int = key(
        64,
        Int(1, limit=100_000),
        "switching crossings allowed within one step before the point fails",
    )
    ensemble: str = key(
        AUTO,
        EnsembleMode(),
        "`auto`: independent points (sweeps, Monte Carlo draws, quadrature grids, maps) are "
        "integrated several at a time in lockstep by the ensemble kernel, the same numbers "
        "to the last bit, faster; `off`: one point at a time",
    )


def auto_steps(solver: Solver, model: Model, params: dict) -> int:
    """N of ``steps_per_period: auto`` for one parameter set (MODELS.md §6)."""
    if model.step_scales is None:
        return AUTO_FALLBACK_STEPS
    omega_max, harmonics = model.step_scales(params)
    fastest_periods = float(omega_max) * float(model.period(params)) / (2.0 * math.pi)
    return max(
        solver.auto_min_steps,
        math.ceil(solver.auto_steps_per_fastest_period * fastest_periods - 1e-9),
        20 * int(harmonics),
    )


def least_stable_steps(model: Model, params: dict) -> int | None:
    """The fewest steps per period with h·ω_max <= 2.5, or None if the model states no
    ω_max."""
    if model.step_scales is None:
        return None
    omega_max, _ = model.step_scales(params)
    return max(8, math.ceil(float(omega_max) * float(model.period(params)) / MAX_STEP_OMEGA))


def resolved(solver: Solver, model: Model, params: dict) -> Solver:
    """The solver settings of one parameter set, with ``auto`` steps made a number."""
    if solver.steps_per_period == AUTO:
        return dataclasses.replace(solver, steps_per_period=auto_steps(solver, model, params))
    return solver


def sweep_check(parameter: str) -> Check:
    """The check of a ``solver.<key>`` sweep's values: the key's own, labelled with it."""
    name = parameter.removeprefix("solver.")
    check = dict(key_specs(Solver))[name].check
    return dataclasses.replace(check, label=parameter)
