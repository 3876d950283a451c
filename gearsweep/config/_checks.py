"""Small validators, each returning the value in resolved form or raising :class:`ConfigError`.

Two layers:

* functions (``check_int``, ``check_float``, ``check_mapping``, ``check_grid``,
  ``check_param``, ...) that take ``(ctx, value, path, ...)``, reused wherever the same rule
  applies (a sweep of ``solver.periods`` checks its values with the ``solver.periods`` rule);
* :class:`Check` objects, frozen and declarative, that a section's ``key(...)`` names. A check
  is called as ``check(ctx, value, path, scope)`` and ``describe()`` says in a few words what
  is valid, for the generated study-file reference.

The :class:`Scope` gives a check what it depends on: the keys of its section resolved so far
(``sweep.values`` needs ``sweep.parameter``), the enclosing sections' keys, and through them
the model (observables, the state dimension, parameter ranges).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

from gearsweep.config._messages import (
    Ctx,
    KeyPath,
    _did_you_mean,
    _then,
    _type_name,
)
from gearsweep.config.grid import Grid
from gearsweep.models import get_model
from gearsweep.models.base import CHOICE, HARMONICS, TABLE, Model, Parameter

GRID_KEYS = ("start", "stop", "num")
#: the most points any one grid may have
GRID_NUM_LIMIT = 100_000_000


class Scope:
    """What a check may look at: resolved keys of its section and of the enclosing ones.

    ``fields`` holds the keys of the section being resolved, in declaration order, as far as
    they are resolved; ``outer`` is the enclosing section's scope (``None`` at the top).
    """

    __slots__ = ("fields", "outer")

    def __init__(self, fields: dict[str, Any] | None = None, outer: Scope | None = None):
        self.fields: dict[str, Any] = {} if fields is None else fields
        self.outer = outer

    def lookup(self, name: str) -> Any:
        """The nearest resolved key ``name``, from this section outwards; KeyError if none."""
        scope: Scope | None = self
        while scope is not None:
            if name in scope.fields:
                return scope.fields[name]
            scope = scope.outer
        raise KeyError(name)

    def model(self) -> Model:
        """The study's model (``model.name`` resolved before every other section)."""
        return get_model(self.lookup("model").name)

    def params(self) -> dict[str, Any]:
        """The study's resolved model parameters, as a fresh plain dict."""
        return self.lookup("model").params.as_dict()


class Check:
    """A declarative validator: ``check(ctx, value, path, scope) -> resolved value``.

    ``converts_default``: the resolved form of the YAML default differs from it (``null``
    model parameters become the model's defaults), so the field gets no Python default.
    """

    converts_default = False

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Any:
        raise NotImplementedError

    def describe(self) -> str:
        """What is valid, in a few words (for the study-file reference)."""
        raise NotImplementedError


# --------------------------------------------------------------------------------------------
# Numbers


def _num(x: float) -> str:
    return str(x) if isinstance(x, int) else f"{x:g}"


def _range_text(
    kind: str,
    minimum: float | None,
    maximum: float | None,
    exclusive_min: bool = False,
    exclusive_max: bool = False,
) -> str:
    """'an integer >= 1', 'a number in (0, 1)', 'an integer from 0 to 2', ..."""
    if minimum is not None and maximum is not None and not (exclusive_min or exclusive_max):
        return f"{kind} from {_num(minimum)} to {_num(maximum)}"
    if minimum is not None and maximum is not None:
        lo = "(" if exclusive_min else "["
        hi = ")" if exclusive_max else "]"
        return f"{kind} in {lo}{_num(minimum)}, {_num(maximum)}{hi}"
    if minimum is not None:
        return f"{kind} {'>' if exclusive_min else '>='} {_num(minimum)}"
    if maximum is not None:
        return f"{kind} {'<' if exclusive_max else '<='} {_num(maximum)}"
    return kind


def _prefix(label: str, reason: str) -> str:
    return f"{label} {reason}" if label else reason


def _is_number(value: Any) -> bool:
    return isinstance(value, int | float) and not isinstance(value, bool)


def _finite_float(value: int | float) -> float | None:
    """``float(value)`` if finite (an integer too large for a float is not), else None."""
    try:
        v = float(value)
    except OverflowError:
        return None
    return v if math.isfinite(v) else None


def check_int(
    ctx: Ctx,
    value: Any,
    path: KeyPath,
    minimum: int | None = None,
    maximum: int | None = None,
    limit: int | None = None,
    label: str = "",
    why: str = "",
) -> int:
    """An integer (an integral float such as 256.0 is accepted; a boolean is not).

    ``minimum`` and ``maximum`` are the valid range; ``limit`` is an upper bound on what one
    study may ask for, named only when exceeded.
    """
    expected = _range_text("an integer", minimum, maximum) + (f" ({why})" if why else "")
    if not _is_number(value):
        raise ctx.error(path, _prefix(label, f"must be {expected}, got {_type_name(value)}"), value)
    if isinstance(value, float):
        if not math.isfinite(value):
            raise ctx.error(path, _prefix(label, f"must be {expected} and finite"), value)
        if not value.is_integer():
            raise ctx.error(path, _prefix(label, f"must be {expected}, not a fraction"), value)
    number = int(value)
    if (minimum is not None and number < minimum) or (maximum is not None and number > maximum):
        raise ctx.error(path, _prefix(label, f"must be {expected}"), value)
    if limit is not None and number > limit:
        capped = _range_text("an integer", minimum, limit)
        reason = f"must be {capped} (the upper limit gearsweep accepts for this key)"
        raise ctx.error(path, _prefix(label, reason), value)
    return number


def check_float(
    ctx: Ctx,
    value: Any,
    path: KeyPath,
    minimum: float | None = None,
    maximum: float | None = None,
    exclusive_min: bool = False,
    exclusive_max: bool = False,
    label: str = "",
) -> float:
    """A finite number (integers accepted, stored as float; a boolean is not a number)."""
    expected = _range_text("a number", minimum, maximum, exclusive_min, exclusive_max)
    if not _is_number(value):
        raise ctx.error(path, _prefix(label, f"must be {expected}, got {_type_name(value)}"), value)
    v = _finite_float(value)
    if v is None:
        raise ctx.error(path, _prefix(label, f"must be {expected} and finite"), value)
    too_low = minimum is not None and (v <= minimum if exclusive_min else v < minimum)
    too_high = maximum is not None and (v >= maximum if exclusive_max else v > maximum)
    if too_low or too_high:
        raise ctx.error(path, _prefix(label, f"must be {expected}"), value)
    return v


@dataclass(frozen=True)
class Int(Check):
    """An integer in ``[minimum, maximum]``, at most ``limit`` (a cap on what a study may ask
    for). ``label`` prefixes the reason (``solver.periods must be ...`` in a sweep)."""

    minimum: int | None = None
    maximum: int | None = None
    limit: int | None = None
    label: str = ""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> int:
        return check_int(ctx, value, path, self.minimum, self.maximum, self.limit, self.label)

    def describe(self) -> str:
        text = _range_text("integer", self.minimum, self.maximum)
        return text + (f", at most {self.limit}" if self.limit is not None else "")


@dataclass(frozen=True)
class Float(Check):
    """A finite number in the given range (open where ``exclusive_*``)."""

    minimum: float | None = None
    maximum: float | None = None
    exclusive_min: bool = False
    exclusive_max: bool = False
    label: str = ""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> float:
        return check_float(
            ctx,
            value,
            path,
            self.minimum,
            self.maximum,
            self.exclusive_min,
            self.exclusive_max,
            self.label,
        )

    def describe(self) -> str:
        return _range_text(
            "number", self.minimum, self.maximum, self.exclusive_min, self.exclusive_max
        )


# --------------------------------------------------------------------------------------------
# Booleans, strings, choices, null


def check_str(ctx: Ctx, value: Any, path: KeyPath) -> str:
    if not isinstance(value, str):
        raise ctx.error(path, f"must be a string, got {_type_name(value)}", value)
    return value


@dataclass(frozen=True)
class Bool(Check):
    """``true`` or ``false`` (not 1, not "yes")."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> bool:
        if not isinstance(value, bool):
            raise ctx.error(path, f"must be true or false, got {_type_name(value)}", value)
        return value

    def describe(self) -> str:
        return "`true` or `false`"


@dataclass(frozen=True)
class Str(Check):
    """Any string."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        return check_str(ctx, value, path)

    def describe(self) -> str:
        return "string"


def check_choice(ctx: Ctx, value: Any, path: KeyPath, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        reason = f"must be one of {', '.join(choices)}."
        raise ctx.error(path, reason + _did_you_mean(value, choices), value)
    return value


@dataclass(frozen=True)
class Choice(Check):
    """One of a fixed list of names."""

    choices: tuple[str, ...]

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        return check_choice(ctx, value, path, self.choices)

    def describe(self) -> str:
        return ", ".join(f"`{c}`" for c in self.choices)


@dataclass(frozen=True)
class Optional(Check):
    """``null``, or what ``inner`` accepts."""

    inner: Check

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Any:
        return None if value is None else self.inner(ctx, value, path, scope)

    def describe(self) -> str:
        optional = getattr(self.inner, "describe_optional", None)
        return optional() if optional is not None else f"`null` or {self.inner.describe()}"


# --------------------------------------------------------------------------------------------
# Mappings


def check_mapping(
    ctx: Ctx,
    value: Any,
    path: KeyPath,
    keys: Sequence[str],
    *,
    required: Sequence[str] = (),
    nullable: bool = True,
    removed: Mapping[str, str] | None = None,
    shape: str = "",
) -> dict:
    """A mapping with only ``keys`` (null = empty when ``nullable``), all of ``required``.

    ``removed`` maps keys that no longer exist to the reason; ``shape`` replaces "a mapping
    with keys ..." in the message for a value that is not a mapping.
    """
    if value is None and nullable:
        return {}
    if not isinstance(value, dict):
        shape = shape or f"a mapping with keys {', '.join(keys)}"
        raise ctx.error(path, f"must be {shape}, got {_type_name(value)}", value)
    for key, item in value.items():
        if removed and key in removed:
            raise ctx.error(path + (str(key),), removed[key], item)
        if key not in keys:
            raise ctx.unknown_key(path + (str(key),), item, keys)
    for key in required:
        if key not in value:
            raise ctx.missing(path + (key,))
    return value


# --------------------------------------------------------------------------------------------
# Model parameters


def _param_reason(param: Parameter, value: Any) -> str | None:
    """The model's own rule for ``value`` (None if valid)."""
    try:
        return param.check(value)
    except OverflowError:
        return "must be finite (the number is too large for a floating-point value)"


def check_param(ctx: Ctx, param: Parameter, value: Any, path: KeyPath) -> Any:
    """A model parameter value by the model's own rule: a float, None, or harmonics as a
    tuple of ``(amplitude, phase_rad)`` float pairs."""
    if value is None and param.kind == HARMONICS:
        reason = "must be a list of [amplitude, phase_rad] pairs ([] for none), not null"
    else:
        reason = _param_reason(param, value)
    if reason is not None:
        if (
            param.kind == HARMONICS
            and isinstance(value, list | tuple)
            and len(value) == 2
            and all(_is_number(v) for v in value)
        ):
            reason += "; write one harmonic as [[amplitude, phase_rad]]"
        raise ctx.error(path, f"{param.name} {reason}", value)
    if value is None:
        return None
    if param.kind == CHOICE:
        return str(value)
    if param.kind in (HARMONICS, TABLE):
        return tuple((float(a), float(phi)) for a, phi in value)
    return float(value)


def check_param_value(
    ctx: Ctx, value: Any, path: KeyPath, model: Model, params: dict, name: str
) -> float:
    """A value of the scalar parameter ``name`` that replaces ``params[name]`` (sweep values,
    stochastic means, the quadrature range): a number, the parameter's range, the model's
    cross-check."""
    if not _is_number(value):
        raise ctx.error(path, f"{name} must be a number, got {_type_name(value)}", value)
    reason = _param_reason(model.parameter(name), value)
    if reason is not None:
        raise ctx.error(path, f"{name} {reason}", value)
    v = float(value)
    message = model.cross_check({**params, name: v})
    if message:
        raise ctx.error(path, f"with {name} = {v:g}: {message}", value)
    return v


@dataclass(frozen=True)
class VariedParameter(Check):
    """The name of a scalar model parameter (or one of ``extra``) that a study varies."""

    extra: tuple[str, ...] = ()

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        model = scope.model()
        valid = [*model.scalar_parameter_names(), *self.extra]
        check_str(ctx, value, path)
        if value in valid:
            return value
        if value in model.parameter_names:
            reason = f"`{value}` is a harmonics list; only scalar parameters can be varied"
        else:
            reason = f"not a parameter of model `{model.name}`." + _did_you_mean(value, valid)
        raise ctx.error(path, _then(reason, f"Valid: {', '.join(valid)}"), value)

    def describe(self) -> str:
        extra = f", or {', '.join(f'`{e}`' for e in self.extra)}" if self.extra else ""
        return f"a scalar parameter of the model{extra}"


@dataclass(frozen=True)
class ParameterValue(Check):
    """A value of the section's ``parameter`` (nearest ``parameter`` key outwards)."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> float:
        name = scope.lookup("parameter")
        return check_param_value(ctx, value, path, scope.model(), scope.params(), name)

    def describe(self) -> str:
        return "values of `parameter` in its valid range"


# --------------------------------------------------------------------------------------------
# Grids and lists of numbers


def _check_integer_linspace(ctx: Ctx, grid: Grid, path: KeyPath, raw: Any, label: str) -> None:
    """Every value of an integer linspace must be whole: (stop - start) / (num - 1) is."""
    if grid.num > 1 and (grid.stop - grid.start) % (grid.num - 1) != 0:
        example = grid.start + (grid.stop - grid.start) / (grid.num - 1)
        raise ctx.error(
            path,
            f"gives non-integer values (e.g. {example:g}) but {label} takes integers; "
            "choose num so that (stop - start) / (num - 1) is a whole number",
            raw,
        )


def check_grid(
    ctx: Ctx,
    value: Any,
    path: KeyPath,
    check_value: Callable[[Any, KeyPath], Any],
    integer_label: str = "",
) -> Grid:
    """A non-empty list of values, or ``{start, stop, num}`` (numpy.linspace, inclusive).

    ``check_value(value, path)`` checks and converts one entry or endpoint. With
    ``integer_label`` every value of the linspace must also be a whole number.
    """
    if isinstance(value, dict):
        sec = check_mapping(ctx, value, path, GRID_KEYS, required=GRID_KEYS, nullable=False)
        grid = Grid.linspace(
            check_value(sec["start"], path + ("start",)),
            check_value(sec["stop"], path + ("stop",)),
            check_int(ctx, sec["num"], path + ("num",), minimum=1, limit=GRID_NUM_LIMIT),
        )
        if integer_label:
            _check_integer_linspace(ctx, grid, path, value, integer_label)
        return grid
    if isinstance(value, list | tuple):
        if not value:
            raise ctx.error(path, "must not be empty", value)
        return Grid.of(check_value(v, path + (i,)) for i, v in enumerate(value))
    raise ctx.error(
        path,
        f"must be a list of numbers or a mapping {{start, stop, num}}, got {_type_name(value)}",
        value,
    )


@dataclass(frozen=True)
class GridOf(Check):
    """A :class:`Grid` whose entries (or endpoints) ``element`` accepts; ``integer``: every
    value of a linspace must be whole (``element.label`` names what takes integers)."""

    element: Check
    integer: bool = False

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Grid:
        label = getattr(self.element, "label", "") if self.integer else ""

        def check_value(v: Any, vpath: KeyPath) -> Any:
            return self.element(ctx, v, vpath, scope)

        return check_grid(ctx, value, path, check_value, integer_label=label)

    def describe(self) -> str:
        element = self.element.describe().replace("number", "numbers", 1)
        return f"list, or `{{start, stop, num}}` with num <= {GRID_NUM_LIMIT}, of {element}"


@dataclass(frozen=True)
class Interval(Check):
    """A pair ``[low, high]`` with ``low < high``, each accepted by ``element``."""

    element: Check

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> tuple[Any, Any]:
        if not isinstance(value, list | tuple) or len(value) != 2:
            raise ctx.error(path, "must be null or a pair [low, high]", value)
        low, high = (self.element(ctx, v, path + (i,), scope) for i, v in enumerate(value))
        if not low < high:
            raise ctx.error(path, "low must be below high", value)
        return (low, high)

    def describe(self) -> str:
        return f"pair `[low, high]`, low < high, of {self.element.describe()}"


# --------------------------------------------------------------------------------------------
# Model-dependent lists


@dataclass(frozen=True)
class Observables(Check):
    """A non-empty list of the model's observable names, each at most once."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> tuple[str, ...]:
        model = scope.model()
        valid = model.observables
        if not isinstance(value, list | tuple) or not value:
            raise ctx.error(
                path,
                f"must be a non-empty list of observable names from: {', '.join(valid)}",
                value,
            )
        seen: list[str] = []
        for i, name in enumerate(value):
            if not isinstance(name, str) or name not in valid:
                reason = f"not an observable of model `{model.name}`." + _did_you_mean(name, valid)
                raise ctx.error(path + (i,), _then(reason, f"Valid: {', '.join(valid)}"), name)
            if name in seen:
                raise ctx.error(path + (i,), "is listed twice", name)
            seen.append(name)
        return tuple(seen)

    def describe(self) -> str:
        return "non-empty list of the model's observables, each once"


@dataclass(frozen=True)
class StateCount(Check):
    """An integer from ``minimum`` to the model's state dimension."""

    minimum: int = 0

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> int:
        model = scope.model()
        why = f"the state dimension of model `{model.name}`"
        return check_int(ctx, value, path, self.minimum, model.dim, why=why)

    def describe(self) -> str:
        return f"integer from {self.minimum} to the model's state dimension"


@dataclass(frozen=True)
class StateVector(Check):
    """A list of exactly ``model.dim`` finite numbers."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> tuple[float, ...]:
        model = scope.model()
        expected = f"a list of exactly {model.dim} finite numbers ({', '.join(model.state_names)})"
        if not isinstance(value, list | tuple):
            raise ctx.error(path, f"must be null or {expected}, got {_type_name(value)}", value)
        if len(value) != model.dim:
            raise ctx.error(path, f"must be null or {expected}, got {len(value)}", value)
        return tuple(check_float(ctx, v, path + (i,)) for i, v in enumerate(value))

    def describe(self) -> str:
        return "list of one finite number per state component of the model"
