"""``comparison:``: measured (or published) values set beside the study's own, one row per
case; ``gearsweep table`` prints them with the relative errors (seed 003's Table 2).

A row names a case of ``sweep.cases`` (or ``""`` without cases) and the value it is compared
at (default: the sweep's first value); the study's number is the RMS of ``observable`` on that
line there and, with ``mean_abs_observable``, the mean absolute value (the RMS² of that
observable, which the model defines as sgn(a)·√|a| of ``observable``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from gearsweep.config._checks import (
    Check,
    Optional,
    Scope,
    Str,
    check_float,
    check_mapping,
    check_str,
)
from gearsweep.config._messages import Ctx, KeyPath, _type_name
from gearsweep.config._schema import REQUIRED, key, section


@dataclass(frozen=True)
class ComparisonRow:
    """One compared value: the case, the value of the swept parameter, the measured value and
    optionally another model's value (e.g. the seed's)."""

    case: str
    measured: float
    reference_model: float | None = None
    at: float | None = None

    def to_yaml(self) -> dict:
        return {
            "case": self.case,
            "measured": self.measured,
            "reference_model": self.reference_model,
            "at": self.at,
        }


class ObservableName(Check):
    """One of the model's observables."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        name = check_str(ctx, value, path)
        valid = scope.model().observables
        if name not in valid:
            raise ctx.error(
                path, f"not an observable of the model; valid: {', '.join(valid)}", value
            )
        return name

    def describe(self) -> str:
        return "one of the model's observables"


_ROW_KEYS = ("case", "measured", "reference_model", "at")


class Rows(Check):
    """A non-empty list of ``{case, measured, reference_model, at}``."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> tuple:
        if not isinstance(value, list | tuple) or not value:
            raise ctx.error(
                path,
                'must be a non-empty list of rows such as [{case: "2000 rpm", measured: '
                f"4.59}}], got {_type_name(value)}",
                value,
            )
        rows = []
        for i, item in enumerate(value):
            ipath = path + (i,)
            given = check_mapping(ctx, item, ipath, _ROW_KEYS, nullable=False)
            if "measured" not in given:
                raise ctx.error(ipath, "needs `measured`, the value compared with", item)
            case = check_str(ctx, given.get("case", ""), ipath + ("case",))
            ref = given.get("reference_model")
            at = given.get("at")
            rows.append(
                ComparisonRow(
                    case=case,
                    measured=check_float(ctx, given["measured"], ipath + ("measured",)),
                    reference_model=None
                    if ref is None
                    else check_float(ctx, ref, ipath + ("reference_model",)),
                    at=None if at is None else check_float(ctx, at, ipath + ("at",)),
                )
            )
        return tuple(rows)

    def describe(self) -> str:
        return "list of `{case, measured, reference_model, at}` (case: a `sweep.cases` name)"


@section
class Comparison:
    """Values to compare the study's RMS (and mean |·|) with, one row per case."""

    observable: str = key(REQUIRED, ObservableName(), "the observable compared (its RMS)")
    mean_abs_observable: str | None = key(
        None,
        Optional(ObservableName()),
        "an observable whose RMS² is the mean |observable| (the model's sgn·√|·| helper); "
        "`null`: the RMS only",
    )
    title: str = key("Comparison with measured values", Str(), "the table's title")
    reference_label: str = key(
        "reference model", Str(), "what `reference_model` is (a column heading)"
    )
    rows: tuple[ComparisonRow, ...] = key(REQUIRED, Rows(), "the compared values")
