"""Study files: read the YAML, apply ``--set`` overrides, validate once, fill in every default.

The resolved study is a plain ``dict`` (YAML-serialisable, keys in schema order) that the rest of
gearsweep reads without further checks; :func:`dump_study` writes it back as YAML (the text that
``gearsweep validate`` prints and the store keeps as ``config_yaml``). The schema is in
SPEC.md, "Study file (YAML)".

Every problem is a :class:`ConfigError` whose text is one paragraph naming the file, the key
path (``sweep.values.start``, ``points[1].backlash``), the offending value and what would be
valid; the command line turns it into exit code 2.
"""

from __future__ import annotations

import difflib
import math
import re
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from gearsweep.models import get_model, model_names
from gearsweep.models.base import HARMONICS, Model, Parameter

#: a key path: mapping keys (str) and list indices (int)
KeyPath = tuple[str | int, ...]

# Schema keys, in the order of the resolved study (and of dump_study).
TOP_KEYS = ("study", "model", "solver", "analysis", "sweep", "stochastic", "points", "run")
MODEL_KEYS = ("name", "params")
SOLVER_KEYS = (
    "method",
    "steps_per_period",
    "transient_periods",
    "periods",
    "initial_state",
    "locate_switching",
    "max_switches_per_step",
)
ANALYSIS_KEYS = ("poincare", "lyapunov", "rms", "classify")
POINCARE_KEYS = ("observables", "max_points")
LYAPUNOV_KEYS = ("exponents",)
CLASSIFY_KEYS = ("period_tolerance", "max_period", "lle_zero_tolerance")
SWEEP_KEYS = ("parameter", "values", "direction")
GRID_KEYS = ("start", "stop", "num")
STOCHASTIC_KEYS = (
    "parameter",
    "distribution",
    "mean",
    "variance",
    "samples",
    "seed",
    "method",
    "threshold",
    "critical_variance",
    "quadrature",
)
CRITICAL_VARIANCE_KEYS = ("criterion", "confidence", "r_tolerance", "means")
QUADRATURE_KEYS = ("grid_points", "range", "tolerance", "refine_tolerance")
RUN_KEYS = ("jobs", "backend", "scheduler", "batch_size")

SOLVER_METHODS = ("rk4",)
#: integer solver keys with their minimum; a sweep may vary them as ``solver.<key>``
SOLVER_INT_MINIMUM = {"steps_per_period": 8, "transient_periods": 0, "periods": 1}
SOLVER_SWEEPABLE = tuple(f"solver.{key}" for key in SOLVER_INT_MINIMUM)
DIRECTIONS = ("independent", "forward", "backward", "both")
DISTRIBUTIONS = ("normal", "truncated_normal", "uniform")
STOCHASTIC_METHODS = ("monte_carlo", "quadrature", "both")
CRITERIA = ("any_chaotic",)
BACKENDS = ("loky", "dask")

SOLVER_DEFAULTS: dict[str, Any] = {
    "method": "rk4",
    "steps_per_period": 256,
    "transient_periods": 500,
    "periods": 2000,
    "initial_state": None,
    "locate_switching": True,
    "max_switches_per_step": 64,
}
POINCARE_MAX_POINTS = 200
LYAPUNOV_EXPONENTS = 1
CLASSIFY_DEFAULTS: dict[str, Any] = {
    "period_tolerance": 1e-6,
    "max_period": 32,
    "lle_zero_tolerance": 0.002,
}
STOCHASTIC_DEFAULTS: dict[str, Any] = {
    "parameter": "backlash",
    "distribution": "normal",
    "samples": 300,
    "seed": 0,
    "method": "monte_carlo",
    "threshold": 0.0,
}
CRITICAL_VARIANCE_DEFAULTS: dict[str, Any] = {
    "criterion": "any_chaotic",
    "confidence": 0.95,
    "r_tolerance": 1e-6,
    "means": None,
}
#: the LLE map of the quadrature and of the critical values (seed 000 §3)
QUADRATURE_DEFAULTS: dict[str, Any] = {
    "grid_points": 201,
    "range": None,
    "tolerance": 1e-6,
    "refine_tolerance": 1e-4,
}
RUN_DEFAULTS: dict[str, Any] = {
    "jobs": None,
    "backend": "loky",
    "scheduler": None,
    "batch_size": None,
}

_STUDY_NAME = re.compile(r"[A-Za-z0-9_.-]+")
_MISSING = object()


class ConfigError(Exception):
    """Bad study file or override.

    ``str(err)`` is one paragraph naming the file, the key path, the offending value and what
    would be valid. ``source`` is the file name and ``key_path`` the dotted key path (``None``
    where the problem is not tied to one key, e.g. a YAML syntax error).
    """

    def __init__(self, message: str, *, source: str = "<study>", key_path: str | None = None):
        super().__init__(message)
        self.source = source
        self.key_path = key_path


# --------------------------------------------------------------------------------------------
# YAML reading and writing


class _StudyLoader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-6`` as a float (as YAML 1.2 does; YAML 1.1 reads a string)
    and refuses duplicate keys (YAML would silently keep the last one)."""

    def construct_mapping(self, node: yaml.MappingNode, deep: bool = False) -> dict:
        seen: dict[Any, yaml.Mark] = {}
        for key_node, _ in node.value:
            if not isinstance(key_node, yaml.ScalarNode) or key_node.tag.endswith(":merge"):
                continue
            key = self.construct_object(key_node, deep=deep)
            if key in seen:
                raise yaml.constructor.ConstructorError(
                    None,
                    None,
                    f"duplicate key {key!r} (first given at line {seen[key].line + 1})",
                    key_node.start_mark,
                )
            seen[key] = key_node.start_mark
        return super().construct_mapping(node, deep=deep)


class _StudyDumper(yaml.SafeDumper):
    """SafeDumper writing block mappings, flow lists of numbers and no anchors."""

    def ignore_aliases(self, data: Any) -> bool:
        return True


_FLOAT_EXPONENT = re.compile(r"^[-+]?(?:[0-9][0-9_]*(?:\.[0-9_]*)?|\.[0-9_]+)[eE][-+]?[0-9]+$")
_StudyLoader.add_implicit_resolver(
    "tag:yaml.org,2002:float", _FLOAT_EXPONENT, list("-+0123456789.")
)
# so that a string such as "1e3" is quoted when dumped and reads back as a string
_StudyDumper.add_implicit_resolver(
    "tag:yaml.org,2002:float", _FLOAT_EXPONENT, list("-+0123456789.")
)


def _is_scalar(value: Any) -> bool:
    return value is None or isinstance(value, str | int | float | bool)


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.SequenceNode:
    flow = all(
        _is_scalar(x) or (isinstance(x, list | tuple) and all(_is_scalar(y) for y in x))
        for x in data
    )
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_StudyDumper.add_representer(list, _represent_list)
_StudyDumper.add_representer(tuple, _represent_list)


def _yaml_error_text(exc: yaml.YAMLError) -> str:
    """'at line L, column C: problem (context)' from a PyYAML error (1-based positions)."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None) or str(exc)
    context = getattr(exc, "context", None)
    context_mark = getattr(exc, "context_mark", None)
    where = f" at line {mark.line + 1}, column {mark.column + 1}" if mark is not None else ""
    text = str(problem)
    if context:
        text += f" ({context}"
        if context_mark is not None:
            text += f" at line {context_mark.line + 1}"
        text += ")"
    return f"{where}: {' '.join(text.split())}"


def _read_text(path: str | Path, source: str) -> str:
    try:
        return Path(path).read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ConfigError(f"{source}: file not found.", source=source) from None
    except IsADirectoryError:
        raise ConfigError(f"{source}: is a directory, not a study file.", source=source) from None
    except UnicodeDecodeError as exc:
        raise ConfigError(
            f"{source}: not a UTF-8 text file (undecodable byte at offset {exc.start}).",
            source=source,
        ) from None
    except OSError as exc:
        raise ConfigError(
            f"{source}: cannot read the file ({exc.strerror or exc}).", source=source
        ) from None


def _parse_yaml(text: str, source: str) -> Any:
    try:
        return yaml.load(text, Loader=_StudyLoader)  # a SafeLoader: safe
    except yaml.YAMLError as exc:
        raise ConfigError(
            f"{source}: YAML syntax error{_yaml_error_text(exc)}.", source=source
        ) from None


# --------------------------------------------------------------------------------------------
# Messages


def _path_str(path: KeyPath) -> str:
    """``("points", 1, "backlash")`` -> ``points[1].backlash``."""
    text = ""
    for seg in path:
        if isinstance(seg, int):
            text += f"[{seg}]"
        else:
            text += f".{seg}" if text else str(seg)
    return text


def _fmt(value: Any, limit: int = 120) -> str:
    """A value as the user wrote it (YAML spelling), shortened if long."""
    if value is None:
        text = "null"
    elif isinstance(value, bool):
        text = "true" if value else "false"
    elif isinstance(value, str):
        text = repr(value)
    elif isinstance(value, int | float):
        text = repr(value)
    elif isinstance(value, list | tuple | dict):
        try:
            text = yaml.dump(
                value, Dumper=yaml.SafeDumper, default_flow_style=True, width=10**6, sort_keys=False
            ).strip()
        except yaml.YAMLError:
            text = repr(value)
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value: Any) -> str:
    if value is None:
        return "null"
    if isinstance(value, bool):
        return "a boolean"
    if isinstance(value, int):
        return "an integer"
    if isinstance(value, float):
        return "a number"
    if isinstance(value, str):
        return "a string"
    if isinstance(value, list | tuple):
        return "a list"
    if isinstance(value, dict):
        return "a mapping"
    return type(value).__name__


def _closest(word: Any, options: Sequence[str]) -> str | None:
    """The option closest to ``word`` (case-insensitive), or None if none is close."""
    lowered = {o.lower(): o for o in options}
    match = difflib.get_close_matches(str(word).lower(), list(lowered), n=1, cutoff=0.6)
    return lowered[match[0]] if match else None


def _then(reason: str, more: str) -> str:
    """Two sentences: ``reason`` (end punctuation added if missing), then ``more``."""
    return f"{reason} {more}" if reason.endswith((".", "?", "!")) else f"{reason}. {more}"


def _sentence(text: str) -> str:
    text = " ".join(text.split())
    return text if text.endswith((".", "?", "!")) else text + "."


@dataclass(frozen=True)
class _Ctx:
    """Where messages come from: the file name and the key paths that ``--set`` wrote."""

    source: str
    set_paths: tuple[KeyPath, ...] = ()

    def from_set(self, path: KeyPath) -> str:
        """' (from --set)' if an override wrote this key, or something inside it."""
        if not path:
            return ""
        for sp in self.set_paths:
            if sp[: len(path)] == path or path[: len(sp)] == sp:
                return " (from --set)"
        return ""

    def error(self, path: KeyPath, reason: str, value: Any = _MISSING) -> ConfigError:
        where = f"`{_path_str(path)}`{self.from_set(path)}"
        if value is not _MISSING:
            where += f" = {_fmt(value)}"
        return ConfigError(
            _sentence(f"{self.source}: {where}: {reason}"),
            source=self.source,
            key_path=_path_str(path),
        )

    def missing(self, path: KeyPath, hint: str = "") -> ConfigError:
        text = f"{self.source}: missing required key `{_path_str(path)}`"
        if hint:
            text += f" ({hint})"
        return ConfigError(_sentence(text), source=self.source, key_path=_path_str(path))

    def unknown_key(self, path: KeyPath, value: Any, valid: Sequence[str]) -> ConfigError:
        text = (
            f"{self.source}: unknown key `{_path_str(path)}`{self.from_set(path)} "
            f"(value {_fmt(value, 60)})."
        )
        suggestion = _closest(path[-1], valid)
        if suggestion is not None:
            text += f" Did you mean `{suggestion}`?"
        parent = path[:-1]
        under = f"under `{_path_str(parent)}`" if parent else "at the top level"
        text += f" Valid keys {under}: {', '.join(valid)}."
        return ConfigError(_sentence(text), source=self.source, key_path=_path_str(path))


# --------------------------------------------------------------------------------------------
# Small validators. Each returns the value in resolved form or raises ConfigError.


def _prefix(label: str, reason: str) -> str:
    return f"{label} {reason}" if label else reason


def _section(
    ctx: _Ctx,
    value: Any,
    path: KeyPath,
    keys: Sequence[str],
    required: Sequence[str] = (),
    nullable: bool = True,
) -> dict:
    """A mapping with only ``keys`` (null = empty when ``nullable``), all of ``required``."""
    if value is None and nullable:
        return {}
    if not isinstance(value, dict):
        raise ctx.error(
            path, f"must be a mapping with keys {', '.join(keys)}, got {_type_name(value)}", value
        )
    for key, item in value.items():
        if key not in keys:
            raise ctx.unknown_key(path + (str(key),), item, keys)
    for key in required:
        if key not in value:
            raise ctx.missing(path + (key,))
    return value


def _range_text(
    kind: str,
    minimum: float | None,
    maximum: float | None,
    exclusive_min: bool = False,
    exclusive_max: bool = False,
) -> str:
    if minimum is not None and maximum is not None and not (exclusive_min or exclusive_max):
        return f"{kind} from {minimum:g} to {maximum:g}"
    if minimum is not None and maximum is not None:
        lo = "(" if exclusive_min else "["
        hi = ")" if exclusive_max else "]"
        return f"{kind} in {lo}{minimum:g}, {maximum:g}{hi}"
    if minimum is not None:
        return f"{kind} {'>' if exclusive_min else '>='} {minimum:g}"
    if maximum is not None:
        return f"{kind} {'<' if exclusive_max else '<='} {maximum:g}"
    return kind


def _check_int(
    ctx: _Ctx,
    value: Any,
    path: KeyPath,
    minimum: int | None = None,
    maximum: int | None = None,
    label: str = "",
    why: str = "",
) -> int:
    """An integer (an integral float such as 256.0 is accepted; a boolean is not)."""
    expected = _range_text("an integer", minimum, maximum) + (f" ({why})" if why else "")
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ctx.error(path, _prefix(label, f"must be {expected}, got {_type_name(value)}"), value)
    if isinstance(value, float):
        if not (math.isfinite(value) and value.is_integer()):
            raise ctx.error(path, _prefix(label, f"must be {expected}, not a fraction"), value)
        value = int(value)
    if (minimum is not None and value < minimum) or (maximum is not None and value > maximum):
        raise ctx.error(path, _prefix(label, f"must be {expected}"), value)
    return value


def _check_float(
    ctx: _Ctx,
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
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ctx.error(path, _prefix(label, f"must be {expected}, got {_type_name(value)}"), value)
    v = float(value)
    if not math.isfinite(v):
        raise ctx.error(path, _prefix(label, f"must be {expected} and finite"), value)
    too_low = minimum is not None and (v <= minimum if exclusive_min else v < minimum)
    too_high = maximum is not None and (v >= maximum if exclusive_max else v > maximum)
    if too_low or too_high:
        raise ctx.error(path, _prefix(label, f"must be {expected}"), value)
    return v


def _check_bool(ctx: _Ctx, value: Any, path: KeyPath) -> bool:
    if not isinstance(value, bool):
        raise ctx.error(path, f"must be true or false, got {_type_name(value)}", value)
    return value


def _check_str(ctx: _Ctx, value: Any, path: KeyPath) -> str:
    if not isinstance(value, str):
        raise ctx.error(path, f"must be a string, got {_type_name(value)}", value)
    return value


def _check_choice(ctx: _Ctx, value: Any, path: KeyPath, choices: Sequence[str]) -> str:
    if not isinstance(value, str) or value not in choices:
        reason = f"must be one of {', '.join(choices)}"
        suggestion = _closest(value, choices) if isinstance(value, str) else None
        if suggestion is not None:
            reason += f". Did you mean `{suggestion}`?"
        raise ctx.error(path, reason, value)
    return value


def _check_optional(check: Callable[..., Any]) -> Callable[..., Any]:
    """``check`` that also lets null through."""

    def optional(ctx: _Ctx, value: Any, path: KeyPath, *args: Any, **kwargs: Any) -> Any:
        return None if value is None else check(ctx, value, path, *args, **kwargs)

    return optional


def _check_study_name(ctx: _Ctx, value: Any) -> str:
    path = ("study",)
    _check_str(ctx, value, path)
    if not _STUDY_NAME.fullmatch(value):
        raise ctx.error(
            path,
            "must use only letters, digits, `_`, `.` and `-` (it names results/<study>.h5)",
            value,
        )
    return value


def _check_param(ctx: _Ctx, param: Parameter, value: Any, path: KeyPath) -> Any:
    """A model parameter value by the model's own rule, converted to float(s)."""
    if value is None and param.kind == HARMONICS:
        reason = "must be a list of [amplitude, phase_rad] pairs ([] for none), not null"
    else:
        reason = param.check(value)
    if reason is not None:
        if (
            param.kind == HARMONICS
            and isinstance(value, list | tuple)
            and len(value) == 2
            and all(isinstance(v, int | float) for v in value)
        ):
            reason += "; write one harmonic as [[amplitude, phase_rad]]"
        raise ctx.error(path, f"{param.name} {reason}", value)
    if value is None:
        return None
    if param.kind == HARMONICS:
        return [[float(a), float(phi)] for a, phi in value]
    return float(value)


def _check_scalar_name(
    ctx: _Ctx, value: Any, path: KeyPath, model: Model, extra: Sequence[str] = ()
) -> str:
    """The name of a scalar model parameter (or one of ``extra``) that a study may vary."""
    valid = [*model.scalar_parameter_names(), *extra]
    _check_str(ctx, value, path)
    if value in valid:
        return value
    if value in model.parameter_names:
        reason = f"`{value}` is a harmonics list; only scalar parameters can be varied"
    else:
        reason = f"not a parameter of model `{model.name}`"
        suggestion = _closest(value, valid)
        if suggestion is not None:
            reason += f". Did you mean `{suggestion}`?"
    raise ctx.error(path, _then(reason, f"Valid: {', '.join(valid)}"), value)


def _param_value_checker(
    ctx: _Ctx, model: Model, params: dict, name: str
) -> Callable[[Any, KeyPath], float]:
    """Checker for values of the scalar model parameter ``name`` that replace ``params[name]``
    (sweep values, stochastic means): a number, the parameter's range, the model's
    cross-check."""
    param = model.parameter(name)

    def check(value: Any, path: KeyPath) -> float:
        if isinstance(value, bool) or not isinstance(value, int | float):
            raise ctx.error(path, f"{name} must be a number, got {_type_name(value)}", value)
        reason = param.check(value)
        if reason is not None:
            raise ctx.error(path, f"{name} {reason}", value)
        v = float(value)
        message = model.cross_check({**params, name: v})
        if message:
            raise ctx.error(path, f"with {name} = {v:g}: {message}", value)
        return v

    return check


def _check_grid(
    ctx: _Ctx,
    value: Any,
    path: KeyPath,
    check_value: Callable[[Any, KeyPath], Any],
    integer_label: str = "",
) -> list | dict:
    """A non-empty list of values, or ``{start, stop, num}`` (numpy.linspace, inclusive).

    ``check_value(value, path)`` checks and converts one entry or endpoint. With
    ``integer_label`` every value of the linspace must also be a whole number.
    """
    if isinstance(value, dict):
        sec = _section(ctx, value, path, GRID_KEYS, required=GRID_KEYS)
        start = check_value(sec["start"], path + ("start",))
        stop = check_value(sec["stop"], path + ("stop",))
        num = _check_int(ctx, sec["num"], path + ("num",), minimum=1)
        if integer_label:
            grid = np.linspace(start, stop, num)
            bad = grid[np.abs(grid - np.round(grid)) > 1e-9 * np.maximum(1.0, np.abs(grid))]
            if bad.size:
                raise ctx.error(
                    path,
                    f"gives non-integer values (e.g. {bad[0]:g}) but {integer_label} takes "
                    "integers; choose num so that (stop - start) / (num - 1) is a whole number",
                    value,
                )
        return {"start": start, "stop": stop, "num": num}
    if isinstance(value, list | tuple):
        if not value:
            raise ctx.error(path, "must not be empty", value)
        return [check_value(v, path + (i,)) for i, v in enumerate(value)]
    raise ctx.error(
        path,
        f"must be a list of numbers or a mapping {{start, stop, num}}, got {_type_name(value)}",
        value,
    )


# --------------------------------------------------------------------------------------------
# Sections


def _resolve_model(ctx: _Ctx, value: Any) -> tuple[dict, Model]:
    path: KeyPath = ("model",)
    names = model_names()
    if not isinstance(value, dict):
        raise ctx.error(
            path,
            f"must be a mapping with `name` (one of {', '.join(names)}) and optional `params`, "
            f"got {_type_name(value)}",
            value,
        )
    sec = _section(ctx, value, path, MODEL_KEYS)
    if "name" not in sec:
        raise ctx.missing(path + ("name",), f"registered models: {', '.join(names)}")
    name = _check_str(ctx, sec["name"], path + ("name",))
    if name not in names:
        reason = f"unknown model. Registered models: {', '.join(names)}"
        suggestion = _closest(name, names)
        if suggestion is not None:
            reason += f". Did you mean `{suggestion}`?"
        raise ctx.error(path + ("name",), reason, name)
    model = get_model(name)

    ppath = path + ("params",)
    given = _section(ctx, sec.get("params"), ppath, model.parameter_names)
    filled = model.defaults()
    for key, item in given.items():
        filled[key] = _check_param(ctx, model.parameter(key), item, ppath + (key,))
    params = {
        p.name: (
            filled[p.name]
            if p.kind == HARMONICS or filled[p.name] is None
            else float(filled[p.name])
        )
        for p in model.parameters
    }
    message = model.cross_check(params)
    if message:
        raise ctx.error(ppath, message, given)
    return {"name": name, "params": params}, model


def _check_initial_state(ctx: _Ctx, value: Any, path: KeyPath, model: Model) -> list | None:
    if value is None:
        return None
    expected = (
        f"null or a list of exactly {model.dim} finite numbers ({', '.join(model.state_names)})"
    )
    if not isinstance(value, list | tuple):
        raise ctx.error(path, f"must be {expected}, got {_type_name(value)}", value)
    if len(value) != model.dim:
        raise ctx.error(path, f"must be {expected}, got {len(value)}", value)
    return [_check_float(ctx, v, path + (i,)) for i, v in enumerate(value)]


def _resolve_solver(ctx: _Ctx, value: Any, model: Model) -> dict:
    path: KeyPath = ("solver",)
    sec = {**SOLVER_DEFAULTS, **_section(ctx, value, path, SOLVER_KEYS)}
    resolved: dict[str, Any] = {
        "method": _check_choice(ctx, sec["method"], path + ("method",), SOLVER_METHODS)
    }
    for key, minimum in SOLVER_INT_MINIMUM.items():
        resolved[key] = _check_int(ctx, sec[key], path + (key,), minimum=minimum)
    resolved["initial_state"] = _check_initial_state(
        ctx, sec["initial_state"], path + ("initial_state",), model
    )
    resolved["locate_switching"] = _check_bool(
        ctx, sec["locate_switching"], path + ("locate_switching",)
    )
    resolved["max_switches_per_step"] = _check_int(
        ctx, sec["max_switches_per_step"], path + ("max_switches_per_step",), minimum=1
    )
    return resolved


def _check_observables(ctx: _Ctx, value: Any, path: KeyPath, model: Model) -> list[str]:
    valid = model.observables
    if not isinstance(value, list | tuple) or not value:
        raise ctx.error(
            path, f"must be a non-empty list of observable names from: {', '.join(valid)}", value
        )
    seen: list[str] = []
    for i, name in enumerate(value):
        if not isinstance(name, str) or name not in valid:
            reason = f"not an observable of model `{model.name}`"
            suggestion = _closest(name, valid) if isinstance(name, str) else None
            if suggestion is not None:
                reason += f". Did you mean `{suggestion}`?"
            raise ctx.error(path + (i,), _then(reason, f"Valid: {', '.join(valid)}"), name)
        if name in seen:
            raise ctx.error(path + (i,), "is listed twice", name)
        seen.append(name)
    return seen


def _resolve_analysis(ctx: _Ctx, value: Any, model: Model) -> dict:
    path: KeyPath = ("analysis",)
    sec = _section(ctx, value, path, ANALYSIS_KEYS)

    ppath = path + ("poincare",)
    poincare = _section(ctx, sec.get("poincare"), ppath, POINCARE_KEYS)
    lpath = path + ("lyapunov",)
    lyapunov = _section(ctx, sec.get("lyapunov"), lpath, LYAPUNOV_KEYS)
    cpath = path + ("classify",)
    classify = {**CLASSIFY_DEFAULTS, **_section(ctx, sec.get("classify"), cpath, CLASSIFY_KEYS)}
    return {
        "poincare": {
            "observables": _check_observables(
                ctx,
                poincare.get("observables", [model.observables[0]]),
                ppath + ("observables",),
                model,
            ),
            "max_points": _check_int(
                ctx,
                poincare.get("max_points", POINCARE_MAX_POINTS),
                ppath + ("max_points",),
                minimum=1,
            ),
        },
        "lyapunov": {
            "exponents": _check_int(
                ctx,
                lyapunov.get("exponents", LYAPUNOV_EXPONENTS),
                lpath + ("exponents",),
                minimum=0,
                maximum=model.dim,
                why=f"the state dimension of model `{model.name}`",
            ),
        },
        "rms": _check_bool(ctx, sec.get("rms", True), path + ("rms",)),
        "classify": {
            "period_tolerance": _check_float(
                ctx,
                classify["period_tolerance"],
                cpath + ("period_tolerance",),
                minimum=0.0,
                exclusive_min=True,
            ),
            "max_period": _check_int(
                ctx, classify["max_period"], cpath + ("max_period",), minimum=1
            ),
            "lle_zero_tolerance": _check_float(
                ctx, classify["lle_zero_tolerance"], cpath + ("lle_zero_tolerance",), minimum=0.0
            ),
        },
    }


def _resolve_sweep(ctx: _Ctx, value: Any, model: Model, params: dict) -> dict | None:
    if value is None:
        return None
    path: KeyPath = ("sweep",)
    sec = _section(ctx, value, path, SWEEP_KEYS, required=("parameter", "values"))
    name = _check_scalar_name(
        ctx, sec["parameter"], path + ("parameter",), model, extra=SOLVER_SWEEPABLE
    )
    if name in SOLVER_SWEEPABLE:
        minimum = SOLVER_INT_MINIMUM[name.removeprefix("solver.")]

        def check_value(v: Any, vpath: KeyPath) -> int:
            return _check_int(ctx, v, vpath, minimum=minimum, label=name)

        values = _check_grid(
            ctx, sec["values"], path + ("values",), check_value, integer_label=name
        )
    else:
        values = _check_grid(
            ctx, sec["values"], path + ("values",), _param_value_checker(ctx, model, params, name)
        )
    direction = _check_choice(
        ctx, sec.get("direction", "independent"), path + ("direction",), DIRECTIONS
    )
    return {"parameter": name, "values": values, "direction": direction}


def _resolve_stochastic(ctx: _Ctx, value: Any, model: Model, params: dict) -> dict | None:
    if value is None:
        return None
    path: KeyPath = ("stochastic",)
    sec = {
        **STOCHASTIC_DEFAULTS,
        **_section(ctx, value, path, STOCHASTIC_KEYS, required=("mean", "variance")),
    }
    name = _check_scalar_name(ctx, sec["parameter"], path + ("parameter",), model)

    def check_variance(v: Any, vpath: KeyPath) -> float:
        return _check_float(ctx, v, vpath, minimum=0.0, label="variance")

    cpath = path + ("critical_variance",)
    critical = {
        **CRITICAL_VARIANCE_DEFAULTS,
        **_section(ctx, sec.get("critical_variance"), cpath, CRITICAL_VARIANCE_KEYS),
    }
    qpath = path + ("quadrature",)
    quad = {**QUADRATURE_DEFAULTS, **_section(ctx, sec.get("quadrature"), qpath, QUADRATURE_KEYS)}
    value_check = _param_value_checker(ctx, model, params, name)
    means_curve = None
    if critical["means"] is not None:
        means_curve = _check_grid(ctx, critical["means"], cpath + ("means",), value_check)
    q_range = quad["range"]
    if q_range is not None:
        rpath = qpath + ("range",)
        if not isinstance(q_range, list | tuple) or len(q_range) != 2:
            raise ctx.error(rpath, "must be null or a pair [low, high]", q_range)
        q_range = [value_check(v, rpath + (i,)) for i, v in enumerate(q_range)]
        if not q_range[0] < q_range[1]:
            raise ctx.error(rpath, "low must be below high", q_range)
    return {
        "parameter": name,
        "distribution": _check_choice(
            ctx, sec["distribution"], path + ("distribution",), DISTRIBUTIONS
        ),
        "mean": _check_grid(
            ctx, sec["mean"], path + ("mean",), _param_value_checker(ctx, model, params, name)
        ),
        "variance": _check_grid(ctx, sec["variance"], path + ("variance",), check_variance),
        "samples": _check_int(ctx, sec["samples"], path + ("samples",), minimum=1),
        "seed": _check_int(ctx, sec["seed"], path + ("seed",), minimum=0),
        "method": _check_choice(ctx, sec["method"], path + ("method",), STOCHASTIC_METHODS),
        "threshold": _check_float(ctx, sec["threshold"], path + ("threshold",)),
        "critical_variance": {
            "criterion": _check_choice(
                ctx, critical["criterion"], cpath + ("criterion",), CRITERIA
            ),
            "confidence": _check_float(
                ctx,
                critical["confidence"],
                cpath + ("confidence",),
                minimum=0.0,
                maximum=1.0,
                exclusive_min=True,
                exclusive_max=True,
            ),
            "r_tolerance": _check_float(
                ctx,
                critical["r_tolerance"],
                cpath + ("r_tolerance",),
                minimum=0.0,
                maximum=1.0,
                exclusive_min=True,
                exclusive_max=True,
            ),
            "means": means_curve,
        },
        "quadrature": {
            "grid_points": _check_int(
                ctx, quad["grid_points"], qpath + ("grid_points",), minimum=3
            ),
            "range": q_range,
            "tolerance": _check_float(
                ctx, quad["tolerance"], qpath + ("tolerance",), minimum=0.0, exclusive_min=True
            ),
            "refine_tolerance": _check_float(
                ctx,
                quad["refine_tolerance"],
                qpath + ("refine_tolerance",),
                minimum=0.0,
                exclusive_min=True,
            ),
        },
    }


def _resolve_points(ctx: _Ctx, value: Any, model: Model, params: dict) -> list | None:
    if value is None:
        return None
    path: KeyPath = ("points",)
    if not isinstance(value, list | tuple):
        raise ctx.error(
            path,
            f"must be a list of parameter mappings such as [{{backlash: 0.9}}], "
            f"got {_type_name(value)}",
            value,
        )
    scalars = model.scalar_parameter_names()
    points = []
    for i, item in enumerate(value):
        ipath = path + (i,)
        sec = _section(ctx, item, ipath, scalars, nullable=False)
        point = {
            key: _check_param(ctx, model.parameter(key), v, ipath + (key,))
            for key, v in sec.items()
        }
        message = model.cross_check({**params, **point})
        if message:
            raise ctx.error(ipath, message, item)
        points.append(point)
    return points


def _resolve_run(ctx: _Ctx, value: Any) -> dict:
    path: KeyPath = ("run",)
    sec = {**RUN_DEFAULTS, **_section(ctx, value, path, RUN_KEYS)}
    optional_int = _check_optional(_check_int)
    return {
        "jobs": optional_int(ctx, sec["jobs"], path + ("jobs",), minimum=1),
        "backend": _check_choice(ctx, sec["backend"], path + ("backend",), BACKENDS),
        "scheduler": _check_optional(_check_str)(ctx, sec["scheduler"], path + ("scheduler",)),
        "batch_size": optional_int(ctx, sec["batch_size"], path + ("batch_size",), minimum=1),
    }


def _check_top_level(raw: Any, source: str) -> None:
    if not isinstance(raw, dict):
        what = "the file is empty" if raw is None else f"got {_type_name(raw)} {_fmt(raw, 60)}"
        raise ConfigError(
            _sentence(
                f"{source}: the top level must be a mapping with keys "
                f"{', '.join(TOP_KEYS)} (`study` and `model` required); {what}"
            ),
            source=source,
        )


def _resolve(raw: Any, ctx: _Ctx) -> dict:
    _check_top_level(raw, ctx.source)
    _section(ctx, raw, (), TOP_KEYS, nullable=False)
    if "study" not in raw:
        raise ctx.missing(("study",), "a name for the study; it names results/<study>.h5")
    study = _check_study_name(ctx, raw["study"])
    if "model" not in raw:
        raise ctx.missing(("model",), f"with `name`, one of {', '.join(model_names())}")
    model_section, model = _resolve_model(ctx, raw["model"])
    params = model_section["params"]
    return {
        "study": study,
        "model": model_section,
        "solver": _resolve_solver(ctx, raw.get("solver"), model),
        "analysis": _resolve_analysis(ctx, raw.get("analysis"), model),
        "sweep": _resolve_sweep(ctx, raw.get("sweep"), model, params),
        "stochastic": _resolve_stochastic(ctx, raw.get("stochastic"), model, params),
        "points": _resolve_points(ctx, raw.get("points"), model, params),
        "run": _resolve_run(ctx, raw.get("run")),
    }


# --------------------------------------------------------------------------------------------
# Overrides

_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[[0-9]+\])*)")


def _parse_key_path(text: str) -> KeyPath | None:
    """``points[1].backlash`` -> ``("points", 1, "backlash")``; None if malformed."""
    path: list[str | int] = []
    for part in text.split("."):
        match = _SEGMENT.fullmatch(part)
        if match is None:
            return None
        path.append(match.group(1))
        path.extend(int(i) for i in re.findall(r"\[([0-9]+)\]", match.group(2)))
    return tuple(path)


def _apply_override(raw: dict, item: Any, source: str) -> KeyPath:
    """Apply one ``key.path=value`` to ``raw`` in place; return the key path written.

    Missing (or null) mappings on the way are created; list entries must exist.
    """

    def bad(reason: str) -> ConfigError:
        return ConfigError(
            _sentence(f"{source}: bad override `--set {item}`: {reason}"), source=source
        )

    if not isinstance(item, str) or "=" not in item:
        raise bad("expected KEY.PATH=VALUE, e.g. `--set solver.periods=100`")
    key_text, _, value_text = item.partition("=")
    path = _parse_key_path(key_text.strip())
    if path is None:
        raise bad(
            f"`{key_text.strip()}` is not a key path (dotted names with optional [index], "
            "e.g. `model.params.backlash` or `points[0].backlash`)"
        )
    try:
        value = yaml.load(value_text, Loader=_StudyLoader)  # a SafeLoader: safe
    except yaml.YAMLError as exc:
        raise bad(f"the value is not valid YAML{_yaml_error_text(exc)}") from None

    node: Any = raw
    for depth, seg in enumerate(path):
        if isinstance(seg, int):
            if not isinstance(node, list) or seg >= len(node):
                raise bad(f"`{_path_str(path[: depth + 1])}` does not exist")
        elif not isinstance(node, dict):
            raise bad(f"`{_path_str(path[:depth])}` is {_type_name(node)}, not a mapping")
        if depth == len(path) - 1:
            node[seg] = value
            break
        child = node[seg] if isinstance(seg, int) else node.get(seg)
        if child is None and not isinstance(path[depth + 1], int):
            child = node[seg] = {}
        node = child
    return path


# --------------------------------------------------------------------------------------------
# Public API


def load_study(path: str | Path, overrides: Sequence[str] = ()) -> dict:
    """Read a study file, apply ``--set`` overrides, validate, and fill in every default.

    Parameters
    ----------
    path : the YAML study file; its name appears in every error message
    overrides : ``"key.path=value"`` strings, applied in order (later ones win); the value is
        read as YAML (``sweep=null``, ``sweep.values=[0.1, 0.2]``, ``solver.periods=100``).
        Mappings missing on the way are created, so ``solver.periods=10`` works without a
        ``solver`` section.

    Returns
    -------
    dict
        The resolved study (schema in SPEC.md; keys in schema order, no key left out).

    Raises
    ------
    ConfigError
        Missing or unreadable file, YAML syntax error (with line and column), bad override,
        unknown key, wrong type, out-of-range value, unknown model, parameter or observable.
    """
    source = str(path)
    raw = _parse_yaml(_read_text(path, source), source)
    _check_top_level(raw, source)
    if isinstance(overrides, str):
        overrides = (overrides,)
    set_paths = tuple(_apply_override(raw, item, source) for item in overrides)
    return _resolve(raw, _Ctx(source, set_paths))


def resolve_study(raw: dict, source: str = "<study>") -> dict:
    """Validate an in-memory study (as read from YAML) and fill in every default.

    Parameters
    ----------
    raw : the study as ``yaml.safe_load`` returns it; not modified
    source : name used as the file name in error messages

    Returns
    -------
    dict
        The resolved study, as :func:`load_study` returns it.

    Raises
    ------
    ConfigError
        As :func:`load_study`, for everything after reading the file.
    """
    return _resolve(raw, _Ctx(source))


_ORDER: dict[KeyPath, Sequence[str]] = {
    (): TOP_KEYS,
    ("model",): MODEL_KEYS,
    ("solver",): SOLVER_KEYS,
    ("analysis",): ANALYSIS_KEYS,
    ("analysis", "poincare"): POINCARE_KEYS,
    ("analysis", "lyapunov"): LYAPUNOV_KEYS,
    ("analysis", "classify"): CLASSIFY_KEYS,
    ("sweep",): SWEEP_KEYS,
    ("sweep", "values"): GRID_KEYS,
    ("stochastic",): STOCHASTIC_KEYS,
    ("stochastic", "mean"): GRID_KEYS,
    ("stochastic", "variance"): GRID_KEYS,
    ("stochastic", "critical_variance"): CRITICAL_VARIANCE_KEYS,
    ("stochastic", "critical_variance", "means"): GRID_KEYS,
    ("stochastic", "quadrature"): QUADRATURE_KEYS,
    ("run",): RUN_KEYS,
}


def _in_schema_order(value: Any, path: KeyPath = ()) -> Any:
    if not isinstance(value, dict):
        return value
    order = _ORDER.get(path, ())
    keys = [k for k in order if k in value] + [k for k in value if k not in order]
    return {k: _in_schema_order(value[k], path + (k,)) for k in keys}


def dump_study(resolved: dict) -> str:
    """YAML text of a resolved study, keys in schema order.

    Lists of numbers (harmonics, grids, initial state) are written in flow style. The text
    reads back to the same study: ``resolve_study(yaml.safe_load(dump_study(r))) == r``.
    """
    return yaml.dump(
        _in_schema_order(resolved),
        Dumper=_StudyDumper,
        sort_keys=False,
        default_flow_style=False,
        allow_unicode=True,
        width=100,
    )


def grid_values(spec: list | tuple | dict | np.ndarray) -> np.ndarray:
    """Values of a grid spec as a float64 array, shape (n,).

    Parameters
    ----------
    spec : an explicit list (returned as given, in order) or ``{start, stop, num}``
        (``numpy.linspace(start, stop, num)``, both ends included)
    """
    if isinstance(spec, dict):
        return np.linspace(
            float(spec["start"]), float(spec["stop"]), int(spec["num"]), dtype=np.float64
        )
    if isinstance(spec, list | tuple | np.ndarray):
        return np.asarray(spec, dtype=np.float64).reshape(-1)
    raise TypeError(f"a grid is a list or a {{start, stop, num}} mapping, not {spec!r}")


def sweep_values(sweep: dict) -> np.ndarray:
    """Values of a resolved ``sweep`` section as a float64 array, shape (n,), in the order
    given (continuation direction is applied by the planner)."""
    return grid_values(sweep["values"])


__all__ = [
    "ConfigError",
    "dump_study",
    "grid_values",
    "load_study",
    "resolve_study",
    "sweep_values",
]
