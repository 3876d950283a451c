"""``sweep:``: one parameter varied over a grid, point by point or by continuation."""

from __future__ import annotations

from typing import Any

from gearsweep.config._checks import (
    Check,
    Choice,
    GridOf,
    ParameterValue,
    Scope,
    VariedParameter,
)
from gearsweep.config._messages import Ctx, KeyPath
from gearsweep.config._schema import REQUIRED, key, section
from gearsweep.config.grid import Grid
from gearsweep.config.solver import SOLVER_SWEEPABLE, sweep_check

DIRECTIONS = ("independent", "forward", "backward", "both")


class SweepValues(Check):
    """The grid of ``sweep.parameter``: model values by the model's rules, or integers by the
    ``solver.<key>`` rule (and a linspace of whole numbers)."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Grid:
        name = scope.fields["parameter"]
        if name in SOLVER_SWEEPABLE:
            grid = GridOf(sweep_check(name), integer=True)
        else:
            grid = GridOf(ParameterValue())
        return grid(ctx, value, path, scope)

    def describe(self) -> str:
        return GridOf(ParameterValue()).describe() + " (whole numbers for `solver.*`)"


@section
class Sweep:
    """A sweep of one parameter (a bifurcation diagram)."""

    parameter: str = key(
        REQUIRED,
        VariedParameter(SOLVER_SWEEPABLE),
        "the parameter varied: a scalar model parameter or a `solver.*` count",
    )
    values: Grid = key(
        REQUIRED, SweepValues(), "its values: an explicit list, or `{start, stop, num}` inclusive"
    )
    direction: str = key(
        "independent",
        Choice(DIRECTIONS),
        "`independent` points, or continuation lines (the final state of one value starts "
        "the next) `forward`, `backward` or `both`",
    )

    @property
    def lines(self) -> tuple[str, ...]:
        """The sweep lines run: ``("independent",)``, ``("forward", "backward")``, ..."""
        return ("forward", "backward") if self.direction == "both" else (self.direction,)
