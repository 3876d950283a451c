"""``sweep:``: one parameter varied over a grid, point by point or by continuation; optionally
several named cases of it (``cases:``) and a second parameter (``map:``, a two-parameter map).

Every combination runs as store lines: ``/sweep/<direction>`` for a plain sweep,
``/sweep/<case>/<direction>`` with cases, ``/map/<direction>`` (or ``/map/<case>/<direction>``)
for a map, whose rows are the values of ``map.parameter`` and whose columns are the values of
``sweep.parameter`` (a continuation line runs along each row).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

from gearsweep.config._checks import (
    Check,
    Choice,
    GridOf,
    Optional,
    ParameterValue,
    Scope,
    VariedParameter,
    check_mapping,
    check_param,
    check_str,
)
from gearsweep.config._messages import Ctx, KeyPath, _type_name
from gearsweep.config._schema import REQUIRED, Section, key, section
from gearsweep.config.grid import Grid
from gearsweep.config.model import convert_physical, read_table
from gearsweep.config.params import Params
from gearsweep.config.solver import SOLVER_SWEEPABLE, sweep_check
from gearsweep.models.base import TABLE

DIRECTIONS = ("independent", "forward", "backward", "both")
#: longest case name (it names a store group and figure legends)
CASE_NAME_LENGTH = 60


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


@dataclass(frozen=True)
class Case:
    """One named case: model parameters that replace ``model.params`` on its lines.

    ``overrides`` are the dimensionless model parameters the case sets (what its lines run
    with, including those converted from its physical inputs); ``physical`` the physical
    inputs it sets (``model.physical`` keys, converted on top of the study's own)."""

    name: str
    overrides: Params
    physical: Params = field(default_factory=lambda: Params({}))
    written: tuple[str, ...] | None = None

    def to_yaml(self) -> dict:
        """The case as the study file gives it (its own parameters and physical inputs)."""
        own = self.overrides.to_yaml()
        if self.written is not None:
            own = {k: v for k, v in own.items() if k in self.written}
        return {"name": self.name, **own, **self.physical.to_yaml()}

    def record(self) -> dict:
        """What the store keeps of the case (attribute ``case_overrides``): the parameters it
        runs with, and its physical inputs as ``physical.<name>``."""
        out = dict(self.overrides.as_dict())
        out.update({f"physical.{k}": v for k, v in self.physical.as_dict().items()})
        return out


class Cases(Check):
    """A list of ``{name: ..., <parameter>: <value>, ...}`` mappings, names unique. A case may
    set any model parameter other than the swept ones (numbers, harmonics, sampled tables
    given as ``{file: ...}`` relative to the study file, variants) and, when the study gives
    ``model.physical``, physical inputs, which are converted with the study's others."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> tuple[Case, ...]:
        if not isinstance(value, list | tuple) or not value:
            raise ctx.error(
                path,
                "must be a non-empty list of named parameter overrides such as "
                f'[{{name: "ζ = 0.06", zeta: 0.06}}], got {_type_name(value)}',
                value,
            )
        model = scope.model()
        params = scope.params()
        study_physical = scope.lookup("model").physical
        physical_names = (
            [p.name for p in model.physical.parameters] if study_physical is not None else []
        )
        swept = {scope.fields.get("parameter")}
        if scope.fields.get("map") is not None:
            swept.add(scope.fields["map"].parameter)
        cases: list[Case] = []
        for i, item in enumerate(value):
            ipath = path + (i,)
            given = check_mapping(
                ctx,
                item,
                ipath,
                ["name", *model.parameter_names, *physical_names],
                required=("name",),
                nullable=False,
            )
            name = _case_name(ctx, given["name"], ipath + ("name",))
            if any(c.name == name for c in cases):
                raise ctx.error(ipath + ("name",), "names a case twice: names must differ", name)
            overrides: dict[str, Any] = {}
            physical: dict[str, Any] = {}
            for pname, v in given.items():
                if pname == "name":
                    continue
                if pname in swept:
                    raise ctx.error(
                        ipath + (pname,),
                        f"`{pname}` is swept by this study; a case sets other parameters",
                        v,
                    )
                if pname in physical_names:
                    physical[pname] = check_param(
                        ctx, model.physical.parameter(pname), v, ipath + (pname,)
                    )
                    continue
                if study_physical is not None and pname in model.physical.produces:
                    raise ctx.error(
                        ipath + (pname,),
                        f"{pname} comes from model.physical (converted from physical units); "
                        "set the physical inputs it is converted from in the case instead",
                        v,
                    )
                param = model.parameter(pname)
                if param.kind == TABLE:
                    v = read_table(ctx, v, ipath + (pname,))
                overrides[pname] = check_param(ctx, param, v, ipath + (pname,))
            written = tuple(overrides)
            if physical:
                merged = {**study_physical.as_dict(), **physical}
                overrides.update(convert_physical(ctx, model, merged, ipath))
            message = model.cross_check({**params, **overrides})
            if message:
                raise ctx.error(ipath, message, item)
            cases.append(Case(name, Params(overrides), Params(physical), written))
        return tuple(cases)

    def describe(self) -> str:
        return (
            'list of `{name, <parameter>: <value>, ...}`, e.g. `[{name: "ζ = 0.06", zeta: 0.06}]`'
        )


def _case_name(ctx: Ctx, value: Any, path: KeyPath) -> str:
    check_str(ctx, value, path)
    text = value.strip()
    if not text or "/" in text or text.startswith(".") or len(text) > CASE_NAME_LENGTH:
        raise ctx.error(
            path,
            f"must be a non-empty name of at most {CASE_NAME_LENGTH} characters without `/` "
            "and not starting with `.` (it names the case's store group, /sweep/<case>/…)",
            value,
        )
    if text in DIRECTIONS:
        raise ctx.error(path, f"`{text}` is a line direction; name the case otherwise", value)
    return text


@section
class SweepMap:
    """The second parameter of a two-parameter map: one row of the map per value."""

    parameter: str = key(
        REQUIRED,
        VariedParameter(),
        "the parameter of the map's rows: a scalar model parameter, not `sweep.parameter`",
    )
    values: Grid = key(
        REQUIRED, SweepValues(), "its values: an explicit list, or `{start, stop, num}` inclusive"
    )


@section
class Sweep:
    """A sweep of one parameter (a bifurcation diagram), of several cases, or a map."""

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
        "the next) `forward`, `backward` or `both`; in a map, along each row",
    )
    map: SweepMap | None = key(
        None,
        Optional(Section(SweepMap)),
        "a second parameter `{parameter, values}`: a two-parameter map, one row per value "
        "(`/map/…` in the store); `null`: a one-parameter sweep",
    )
    cases: tuple[Case, ...] | None = key(
        None,
        Optional(Cases()),
        "named parameter overrides, each run as its own line(s) `/sweep/<case>/<direction>` "
        "(overlaid in the figures and tables); `null`: one case, the study's parameters",
    )

    def cross_check(self, ctx: Ctx, path: KeyPath) -> None:
        if self.map is not None and self.map.parameter == self.parameter:
            raise ctx.error(
                path + ("map", "parameter"),
                "is `sweep.parameter` itself; a map varies a second parameter",
                self.map.parameter,
            )

    @property
    def lines(self) -> tuple[str, ...]:
        """The sweep directions run: ``("independent",)``, ``("forward", "backward")``, ..."""
        return ("forward", "backward") if self.direction == "both" else (self.direction,)

    @property
    def case_list(self) -> tuple[Case | None, ...]:
        """The cases, or ``(None,)`` for the study's own parameters."""
        return self.cases if self.cases else (None,)

    @property
    def n_rows(self) -> int:
        """Rows per line group: 1 for a sweep, the number of map values for a map."""
        return 1 if self.map is None else len(self.map.values)
