"""``model:``: which registered model, and its parameters by the model's own rules.

The keys under ``model.params`` are not declared here: they are the model's parameter table
(:mod:`gearsweep.models.base`), and each value is checked by ``Parameter.check``; defaults come
from the table, and the model's ``cross_check`` runs on the filled set.
"""

from __future__ import annotations

from typing import Any

from gearsweep.config._checks import Check, Scope, check_mapping, check_param, check_str
from gearsweep.config._messages import Ctx, KeyPath, _did_you_mean
from gearsweep.config._schema import REQUIRED, key, section
from gearsweep.config.params import Params
from gearsweep.models import get_model, model_names
from gearsweep.models.base import HARMONICS


def _registered() -> str:
    return ", ".join(model_names())


class ModelName(Check):
    """The name of a registered model."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        names = model_names()
        check_str(ctx, value, path)
        if value not in names:
            reason = f"unknown model. Registered models: {', '.join(names)}."
            raise ctx.error(path, reason + _did_you_mean(value, names), value)
        return value

    def describe(self) -> str:
        return "a registered model (`gearsweep models` lists them)"


class ModelParams(Check):
    """The model's parameters: given ones checked, the rest from the model's defaults."""

    converts_default = True

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Params:
        model = get_model(scope.fields["name"])
        given = check_mapping(ctx, value, path, model.parameter_names)
        filled = model.defaults()
        for name, item in given.items():
            filled[name] = check_param(ctx, model.parameter(name), item, path + (name,))
        params = Params(
            {
                p.name: (
                    filled[p.name]
                    if p.kind == HARMONICS or filled[p.name] is None
                    else float(filled[p.name])
                )
                for p in model.parameters
            }
        )
        message = model.cross_check(params.as_dict())
        if message:
            raise ctx.error(path, message, given)
        return params

    def describe(self) -> str:
        return "mapping of the model's parameters (tables below); `null`: every default"


@section(shape=lambda: f"a mapping with `name` (one of {_registered()}) and optional `params`")
class ModelSection:
    """The gear model and its parameters."""

    name: str = key(
        REQUIRED,
        ModelName(),
        "registry name of the model",
        hint=lambda: f"registered models: {_registered()}",
    )
    params: Params = key(
        None, ModelParams(), "model parameters; those left out take the model's defaults"
    )
