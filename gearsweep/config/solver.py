"""``solver:``: time integration of each point.

The three integer counts (``steps_per_period``, ``transient_periods``, ``periods``) may also
be swept as ``solver.<key>``; a sweep checks its values with the key's own rule here.
"""

from __future__ import annotations

import dataclasses

from gearsweep.config._checks import Bool, Check, Choice, Int, Optional, StateVector
from gearsweep.config._schema import key, key_specs, section

SOLVER_METHODS = ("rk4",)
#: solver keys a sweep may vary, as ``solver.<key>``
SWEEPABLE = ("steps_per_period", "transient_periods", "periods")
SOLVER_SWEEPABLE = tuple(f"solver.{name}" for name in SWEEPABLE)


@section
class Solver:
    """Time integration: a fixed-step method with located switching (backlash) crossings."""

    method: str = key("rk4", Choice(SOLVER_METHODS), "integration method")
    steps_per_period: int = key(
        256, Int(8, limit=1_000_000), "integration steps per forcing period"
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


def sweep_check(parameter: str) -> Check:
    """The check of a ``solver.<key>`` sweep's values: the key's own, labelled with it."""
    name = parameter.removeprefix("solver.")
    check = dict(key_specs(Solver))[name].check
    return dataclasses.replace(check, label=parameter)
