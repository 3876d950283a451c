"""``model:``: which registered model, and its parameters by the model's own rules.

The keys under ``model.params`` are not declared here: they are the model's parameter table
(:mod:`gearsweep.models.base`), and each value is checked by ``Parameter.check``; defaults come
from the table, and the model's ``cross_check`` runs on the filled set.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from gearsweep.config._checks import Check, Scope, check_mapping, check_param, check_str
from gearsweep.config._messages import Ctx, KeyPath, _did_you_mean
from gearsweep.config._schema import REQUIRED, key, section
from gearsweep.config.params import Params
from gearsweep.models import ModelLoadError, canonical_name, get_model, is_plugin_spec, model_names
from gearsweep.models.base import CHOICE, HARMONICS, TABLE


def _registered() -> str:
    return ", ".join(model_names())


class ModelName(Check):
    """The name of a registered model, or a plug-in model: a ``.py`` file relative to the
    study file, or a dotted module path (``pkg.mod`` or ``pkg.mod:NAME``). A plug-in resolves
    to its canonical name (the absolute file path, or the dotted path), which the resolved
    study holds."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        names = model_names()
        check_str(ctx, value, path)
        if value in names:
            return value
        if is_plugin_spec(value):
            name = canonical_name(value, _base_dir(ctx))
            try:
                get_model(name)
            except ModelLoadError as exc:
                raise ctx.error(path, f"plug-in model {exc.source}: {exc.reason}", value) from None
            return name
        reason = (
            f"unknown model. Registered models: {', '.join(names)}; or a plug-in model: a .py "
            "file relative to the study file (./models/mine.py) or a dotted path (pkg.mod:MODEL)."
        )
        raise ctx.error(path, reason + _did_you_mean(value, names), value)

    def describe(self) -> str:
        return (
            "a registered model (`gearsweep models` lists them), or a plug-in model: a `.py` "
            "file relative to the study file, or a dotted path `pkg.mod:MODEL`"
        )


def _base_dir(ctx: Ctx) -> Path:
    """The folder relative paths in the study file are read from: the study file's own."""
    if ctx.source and not ctx.source.startswith("<"):
        return Path(ctx.source).resolve().parent
    return Path.cwd()


def read_table(ctx: Ctx, value: Any, path: KeyPath) -> Any:
    """A sampled-table value: ``{file: samples.csv}`` read (relative to the study file) into
    ``[[phase, value], ...]``; an inline list is returned as it is (checked by the model's
    rule). The CSV has two numeric columns, phase in [0, 1) and value; a first line that is not
    numeric is a header; ``#`` starts a comment."""
    if not isinstance(value, dict):
        return value
    given = check_mapping(ctx, value, path, ("file",))
    if "file" not in given:
        raise ctx.error(path, "a table from a file needs `file: <path to a .csv>`", value)
    name = check_str(ctx, given["file"], path + ("file",))
    file = Path(name).expanduser()
    if not file.is_absolute():
        file = _base_dir(ctx) / file
    try:
        text = file.read_text()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise ctx.error(path + ("file",), f"cannot read {file}: {reason}", name) from None
    rows = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        line = line.split("#", 1)[0].strip()
        if not line:
            continue
        cells = [c.strip() for c in line.replace(";", ",").split(",")]
        try:
            numbers = [float(c) for c in cells]
        except ValueError:
            if not rows:
                continue  # header line
            raise ctx.error(
                path + ("file",), f"{file}, line {lineno}: not a number in {line!r}", name
            ) from None
        if len(numbers) != 2:
            raise ctx.error(
                path + ("file",),
                f"{file}, line {lineno}: expected 2 columns (phase, value), got {len(numbers)}",
                name,
            )
        rows.append(numbers)
    return rows


class Physical(Check):
    """The model's inputs in physical units (``model.physical``), when it documents a
    conversion: given ones checked, the rest from their defaults; ``null``: none."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Params | None:
        if value is None:
            return None
        model = get_model(scope.fields["name"])
        if model.physical is None:
            raise ctx.error(
                path,
                f"model {model.name} documents no conversion from physical units; give its "
                "dimensionless parameters under model.params",
                value,
            )
        names = [p.name for p in model.physical.parameters]
        given = check_mapping(ctx, value, path, names)
        filled = {p.name: p.default for p in model.physical.parameters}
        for name, item in given.items():
            filled[name] = check_param(ctx, model.physical.parameter(name), item, path + (name,))
        return Params(
            {k: (v if v is None or isinstance(v, str) else float(v)) for k, v in filled.items()}
        )

    def describe(self) -> str:
        return "mapping of the model's physical inputs (tables below), or `null` for none"


def convert_physical(ctx: Ctx, model, physical: dict, path: KeyPath) -> dict[str, Any]:
    """The dimensionless parameters ``model.physical.convert`` makes of the physical inputs
    ``physical`` (validated, defaults filled), each checked by its parameter's rule; errors
    name ``path`` (where the physical inputs were given)."""
    try:
        converted = model.physical.convert(physical)
    except (ArithmeticError, ValueError, TypeError) as exc:
        raise ctx.error(path, f"the conversion failed: {exc}", physical) from None
    return {
        name: check_param(ctx, model.parameter(name), item, path + (f"->{name}",))
        for name, item in converted.items()
    }


class ModelParams(Check):
    """The model's parameters: given ones checked, the rest from the model's defaults; those
    a ``model.physical`` conversion produces come from it."""

    converts_default = True

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Params:
        model = get_model(scope.fields["name"])
        given = check_mapping(ctx, value, path, model.parameter_names)
        filled = model.defaults()
        for name, item in given.items():
            param = model.parameter(name)
            if param.kind == TABLE:
                item = read_table(ctx, item, path + (name,))
            filled[name] = check_param(ctx, param, item, path + (name,))
        physical = scope.fields.get("physical")
        if physical is not None:
            both = [n for n in model.physical.produces if n in given]
            if both:
                raise ctx.error(
                    path + (both[0],),
                    f"{both[0]} comes from model.physical (converted from physical units); "
                    "give it in one place only",
                    given[both[0]],
                )
            filled.update(convert_physical(ctx, model, physical.as_dict(), ("model", "physical")))
        params = Params(
            {
                p.name: (
                    filled[p.name]
                    if p.kind in (HARMONICS, TABLE, CHOICE) or filled[p.name] is None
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
    physical: Params | None = key(
        None,
        Physical(),
        "inputs in physical units (SI) that the model converts to some of its parameters; "
        "`null`: none (the store records both)",
    )
    params: Params = key(
        None, ModelParams(), "model parameters; those left out take the model's defaults"
    )
