"""The whole study: top-level keys, resolution from YAML data, loading a file, dumping.

Resolution runs the top-level keys in declaration order: ``study``, then ``model`` (which
every later section checks against), then the others, and last the :class:`Study`'s own
``cross_check``: the step-size rule (a fixed step must keep h·ω_max <= 2.5) and the memory
estimate of :mod:`gearsweep.config.resources`.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Sequence
from dataclasses import field
from pathlib import Path
from typing import Any

import numpy as np

from gearsweep.config._checks import Check, Optional, Scope, check_str
from gearsweep.config._messages import Ctx, KeyPath, _fmt, _type_name
from gearsweep.config._schema import REQUIRED, Section, key, key_specs, resolve_section, section
from gearsweep.config._schema import to_plain as _to_plain
from gearsweep.config._yaml import _parse_yaml, _read_text, dump_yaml
from gearsweep.config.analysis import Analysis
from gearsweep.config.comparison import Comparison
from gearsweep.config.model import ModelSection, _registered
from gearsweep.config.overrides import apply_override
from gearsweep.config.params import Params
from gearsweep.config.points import Points
from gearsweep.config.resources import check_fits
from gearsweep.config.run import Run
from gearsweep.config.solver import AUTO, MAX_STEP_OMEGA, Solver, least_stable_steps, resolved
from gearsweep.config.stochastic import Stochastic
from gearsweep.config.sweep import Sweep
from gearsweep.models import get_model

STUDY_NAME_LENGTH = 100
#: sweep values at which the step-size rule is checked, at most
STEP_CHECK_VALUES = 2001
#: rows and columns of a map at which the step-size rule is checked, at most
MAP_CHECK_ROWS = 101
MAP_CHECK_COLUMNS = 101
_STUDY_NAME = re.compile(rf"[A-Za-z0-9_-][A-Za-z0-9_.-]{{0,{STUDY_NAME_LENGTH - 1}}}")


class StudyName(Check):
    """A plain file name: it names ``results/<study>.h5`` and the figure folder."""

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> str:
        check_str(ctx, value, path)
        if not _STUDY_NAME.fullmatch(value):
            raise ctx.error(
                path,
                "must be a plain file name: only letters, digits, `_`, `.` and `-`, not "
                f"starting with `.`, at most {STUDY_NAME_LENGTH} characters (it names "
                "results/<study>.h5 and the figure folder)",
                value,
            )
        return value

    def describe(self) -> str:
        return (
            f"letters, digits, `_`, `.`, `-`; not starting with `.`; at most "
            f"{STUDY_NAME_LENGTH} characters"
        )


@section
class Study:
    """A resolved study: every key validated, every default filled in.

    ``source`` is the file it was read from (used in messages; not compared, not dumped).
    """

    study: str = key(
        REQUIRED,
        StudyName(),
        "name of the study: results/<study>.h5 and the figure folder",
        hint="a name for the study; it names results/<study>.h5",
    )
    model: ModelSection = key(
        REQUIRED,
        Section(ModelSection, nullable=False),
        "the gear model and its parameters",
        hint=lambda: f"with `name`, one of {_registered()}",
    )
    solver: Solver = key(None, Section(Solver), "time integration")
    analysis: Analysis = key(None, Section(Analysis), "what is computed at each point")
    sweep: Sweep | None = key(None, Optional(Section(Sweep)), "a one-parameter sweep; `null`: none")
    stochastic: Stochastic | None = key(
        None, Optional(Section(Stochastic)), "a stochastic study; `null`: none"
    )
    points: tuple[Params, ...] | None = key(
        None,
        Optional(Points()),
        "single parameter sets run with full time histories; `null`: none",
    )
    run: Run = key(None, Section(Run), "parallel execution (does not change results)")
    comparison: Comparison | None = key(
        None,
        Optional(Section(Comparison)),
        "measured values to set beside the study's RMS, per case (`gearsweep table`); `null`: none",
    )
    source: str = field(default="<study>", compare=False)

    def cross_check(self, ctx: Ctx, path: KeyPath) -> None:
        """Rules over the whole study: a fixed step must be stable at every point, and what
        the study must hold has to fit in memory."""
        check_fits(self, ctx)
        self._check_step_sizes(ctx)
        self._check_comparison(ctx)

    def _check_comparison(self, ctx: Ctx) -> None:
        """Every compared case is a case of the sweep (``""`` without cases)."""
        if self.comparison is None:
            return
        if self.sweep is None:
            raise ctx.error(
                ("comparison",), "compares sweep lines: the study needs a `sweep`", None
            )
        sampled = self.analysis.poincare.observables
        for name in ("observable", "mean_abs_observable"):
            value = getattr(self.comparison, name)
            if value is not None and value not in sampled:
                raise ctx.error(
                    ("comparison", name),
                    "has no RMS in the store: add it to analysis.poincare.observables (the "
                    f"observables sampled and RMS-averaged: {', '.join(sampled)})",
                    value,
                )
        names = [c.name for c in self.sweep.cases] if self.sweep.cases else [""]
        for i, row in enumerate(self.comparison.rows):
            if row.case not in names:
                valid = ", ".join(repr(n) for n in names)
                raise ctx.error(
                    ("comparison", "rows", i, "case"),
                    f"is not a case of sweep.cases; valid: {valid}",
                    row.case,
                )

    def _check_step_sizes(self, ctx: Ctx) -> None:
        """Refuse a fixed ``steps_per_period`` with h·ω_max > 2.5 anywhere in the study."""
        model = get_model(self.model.name)
        if model.step_scales is None:
            return
        cases: list[tuple[dict[str, Any], Solver, KeyPath, str]] = []
        base = self.model.params.as_dict()
        cases.append((base, self.solver, ("solver", "steps_per_period"), ""))
        if self.sweep is not None:
            name = self.sweep.parameter
            swept = name == "solver.steps_per_period"
            where = ("sweep", "values") if swept else ("solver", "steps_per_period")
            for given, at in self.sweep_points_sample():
                params, solver = self.settings_at(given, resolve_steps=False)
                cases.append((params, solver, where, at))
        for i, entry in enumerate(self.points or ()):
            cases.append(
                (
                    self.with_points_overrides(entry),
                    self.solver,
                    ("solver", "steps_per_period"),
                    f" at points[{i}]",
                )
            )
        for params, solver, where, at in cases:
            n = solver.steps_per_period
            if n == AUTO:
                continue
            least = least_stable_steps(model, params)
            if least is not None and int(n) < least:
                omega_max, _ = model.step_scales(params)
                h_omega = float(model.period(params)) / int(n) * float(omega_max)
                raise ctx.error(
                    where,
                    f"{int(n)} steps per period give h·ω_max = {h_omega:.3g} > "
                    f"{MAX_STEP_OMEGA}{at} (ω_max = {float(omega_max):.4g}, the model's fastest "
                    f"linear frequency; RK4 is unstable near 2.8): use at least {least} steps "
                    "per period, or `auto`",
                    n,
                )

    def sweep_points_sample(self) -> list[tuple[dict[str, Any], str]]:
        """Parameter assignments spread over the whole sweep (every case, map rows and swept
        values, sampled as :meth:`sweep_sample` does), each with where it is (for messages):
        what the step-size rule and ``validate`` look at."""
        if self.sweep is None:
            return []
        name = self.sweep.parameter
        sweep_map = self.sweep.map
        rows = [None] if sweep_map is None else _sample(sweep_map.values, MAP_CHECK_ROWS)
        limit = STEP_CHECK_VALUES if sweep_map is None else MAP_CHECK_COLUMNS
        out = []
        for case in self.sweep.case_list:
            for r in rows:
                for v in self.sweep_sample(limit):
                    given = {} if case is None else dict(case.overrides)
                    at = "" if case is None else f" in case {case.name!r}"
                    if r is not None:
                        given[sweep_map.parameter] = r
                        at += f" at {sweep_map.parameter} = {float(r):g}"
                    given[name] = v
                    out.append((given, f"{at} at {name} = {float(v):g}"))
        return out

    def sweep_sample(self, limit: int = STEP_CHECK_VALUES) -> np.ndarray:
        """The sweep's values, or for a grid of more than ``limit`` both ends and evenly
        spaced values between (without building a huge grid); empty without a sweep."""
        if self.sweep is None:
            return np.empty(0)
        return _sample(self.sweep.values, limit)

    def solver_for(self, params: dict[str, Any], solver: Solver | None = None) -> Solver:
        """The solver settings of one parameter set, ``auto`` steps made a number."""
        return resolved(solver or self.solver, get_model(self.model.name), params)

    def point_settings(
        self, parameter: str | None, value: Any, *, resolve_steps: bool = True
    ) -> tuple[dict[str, Any], Solver]:
        """Model parameters and solver settings of one point: the study's, with ``parameter``
        set to ``value``.

        Parameters
        ----------
        parameter : a scalar model parameter, ``solver.<key>`` (an integer solver count), or
            ``None`` for the study's own settings
        value : the parameter's value at this point

        Returns
        -------
        (dict, Solver)
            The model parameters as a fresh plain dict (what ``Model.pack`` takes) and the
            solver settings, with ``steps_per_period: auto`` resolved for these parameters
            (unless ``resolve_steps`` is False).
        """
        return self.settings_at({} if parameter is None else {parameter: value}, resolve_steps)

    def settings_at(
        self, assignments: dict[str, Any], resolve_steps: bool = True
    ) -> tuple[dict[str, Any], Solver]:
        """Model parameters and solver settings with several values set at once (a case's
        overrides, a map row's value, a swept value), as :meth:`point_settings` does for
        one: ``solver.<key>`` names set solver counts, other names model parameters."""
        params = self.model.params.as_dict()
        solver = self.solver
        for name, value in assignments.items():
            if name.startswith("solver."):
                solver = dataclasses.replace(solver, **{name.removeprefix("solver."): int(value)})
            else:
                params[name] = value if not isinstance(value, int | float) else float(value)
        if resolve_steps:
            solver = self.solver_for(params, solver)
        return params, solver

    def with_points_overrides(self, overrides: Params) -> dict[str, Any]:
        """The model parameters with one ``points:`` entry applied, as a fresh plain dict."""
        return {**self.model.params.as_dict(), **overrides.as_dict()}


def _sample(grid, limit: int) -> np.ndarray:
    """The grid's values, or for more than ``limit`` both ends and evenly spaced values."""
    if len(grid) > limit and grid.explicit is None:
        return np.linspace(float(grid.start), float(grid.stop), limit)
    values = grid.values()
    if len(values) <= limit:
        return values
    return values[np.linspace(0, len(values) - 1, limit).astype(int)]


TOP_KEYS = tuple(name for name, _ in key_specs(Study))


def _check_top_level(raw: Any, ctx: Ctx) -> None:
    if not isinstance(raw, dict):
        what = "the file is empty" if raw is None else f"got {_type_name(raw)} {_fmt(raw, 60)}"
        raise ctx.whole_file(
            f"the top level must be a mapping with keys {', '.join(TOP_KEYS)} "
            f"(`study` and `model` required); {what}"
        )


def _resolve(raw: Any, ctx: Ctx) -> Study:
    _check_top_level(raw, ctx)
    study = resolve_section(Study, ctx, raw, (), nullable=False)
    return dataclasses.replace(study, source=ctx.source)


def resolve_study(raw: dict, source: str = "<study>") -> Study:
    """Validate an in-memory study (as read from YAML) and fill in every default.

    Parameters
    ----------
    raw : the study as ``yaml.safe_load`` returns it; not modified
    source : name used as the file name in error messages

    Returns
    -------
    Study
        The resolved study, as :func:`load_study` returns it.

    Raises
    ------
    ConfigError
        As :func:`load_study`, for everything after reading the file.
    """
    return _resolve(raw, Ctx(source))


def load_study(path: str | Path, overrides: Sequence[str] = ()) -> Study:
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
    Study
        The resolved study.

    Raises
    ------
    ConfigError
        Missing or unreadable file, YAML syntax error (with line and column), bad override,
        unknown or removed key, wrong type, out-of-range value, unknown model, parameter or
        observable, a study too large for this machine's memory.
    """
    source = str(path)
    ctx = Ctx(source)
    raw = _parse_yaml(_read_text(path, source), source)
    _check_top_level(raw, ctx)
    if isinstance(overrides, str):
        overrides = (overrides,)
    set_paths = tuple(apply_override(raw, item, source) for item in overrides)
    return _resolve(raw, Ctx(source, set_paths))


def dump_study(study: Study) -> str:
    """YAML text of a resolved study, keys in declaration order.

    Lists of numbers (harmonics, grids, initial state) are written in flow style. The text
    reads back to the same study: ``resolve_study(yaml.safe_load(dump_study(s))) == s``.
    """
    return dump_yaml(_to_plain(study))
