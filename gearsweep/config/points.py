"""``points:``: single parameter sets run with their full time histories kept.

Each entry is a mapping of scalar model parameters that replace ``model.params`` for that
point; the model's rules and cross-check apply to the combined set.
"""

from __future__ import annotations

from typing import Any

from gearsweep.config._checks import Check, Scope, check_mapping, check_param
from gearsweep.config._messages import Ctx, KeyPath, _type_name
from gearsweep.config.params import Params


class Points(Check):
    """A list of mappings of scalar model parameters."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> tuple[Params, ...]:
        if not isinstance(value, list | tuple):
            raise ctx.error(
                path,
                "must be a list of parameter mappings such as [{backlash: 0.9}], "
                f"got {_type_name(value)}",
                value,
            )
        model = scope.model()
        params = scope.params()
        scalars = model.scalar_parameter_names()
        points = []
        for i, item in enumerate(value):
            ipath = path + (i,)
            given = check_mapping(ctx, item, ipath, scalars, nullable=False)
            point = {
                name: check_param(ctx, model.parameter(name), v, ipath + (name,))
                for name, v in given.items()
            }
            message = model.cross_check({**params, **point})
            if message:
                raise ctx.error(ipath, message, item)
            points.append(Params(point))
        return tuple(points)

    def describe(self) -> str:
        return "list of mappings of scalar model parameters, e.g. `[{backlash: 0.9}]`"
