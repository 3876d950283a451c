"""The study-file reference, generated from the section declarations.

Each section's table (key, default, what is valid, meaning) comes from its ``key(...)``
fields, so the reference cannot drift from the validator. ``docs/study-file.md`` holds the
output between marker lines; ``python -m gearsweep.config.docs`` rewrites it.
"""

from __future__ import annotations

from collections.abc import Iterator

from gearsweep.config._checks import _range_text
from gearsweep.config._messages import KeyPath, _fmt
from gearsweep.config._schema import key_specs, subsection
from gearsweep.config.study import Study
from gearsweep.models import get_model, model_names
from gearsweep.models.base import CHOICE, HARMONICS, TABLE, Parameter

_HEADER = ("| key | default | valid | meaning |", "|---|---|---|---|")


def _cell(text: str) -> str:
    return " ".join(text.split()).replace("|", "\\|")


def _row(*cells: str) -> str:
    return "| " + " | ".join(_cell(c) for c in cells) + " |"


def _sections(cls: type, path: KeyPath = ()) -> Iterator[tuple[KeyPath, type]]:
    """Every section class under ``cls`` (itself first), depth first, in key order."""
    yield path, cls
    for name, spec in key_specs(cls):
        sub = subsection(spec.check)
        if sub is not None:
            yield from _sections(sub, path + (name,))


def _section_table(path: KeyPath, cls: type) -> list[str]:
    title = f"`{'.'.join(map(str, path))}`" if path else "Top level"
    intro = (cls.__doc__ or "").strip().split("\n\n")[0]
    lines = [f"### {title}", "", " ".join(intro.split()), "", *_HEADER]
    for name, spec in key_specs(cls):
        sub = subsection(spec.check)
        valid = spec.check.describe()
        if sub is not None:
            valid += f"; see `{'.'.join(map(str, path + (name,)))}`"
        lines.append(_row(f"`{name}`", spec.default_text(), valid, spec.doc))
    return lines


def _parameter_valid(p: Parameter) -> str:
    if p.kind == CHOICE:
        return "one of " + ", ".join(f"`{c}`" for c in p.choices)
    if p.kind == HARMONICS:
        return "list of `[amplitude, phase_rad]` pairs (`[]` for none)"
    if p.kind == TABLE:
        text = "`{file: samples.csv}` (relative to the study file) or `[phase, value]` pairs"
        return f"`null` or {text}" if p.nullable else text
    text = _range_text("number", p.minimum, p.maximum, p.exclusive_minimum)
    return f"`null` or {text}" if p.nullable else text


def _model_table(name: str) -> list[str]:
    model = get_model(name)
    lines = [f"### `model.params` of `{name}`", "", model.title, "", *_HEADER]
    for p in model.parameters:
        meaning = p.meaning + (f" [{p.unit}]" if p.unit and p.unit != "-" else "")
        shown = p.default_text() if p.kind == TABLE else _fmt(p.default)
        lines.append(_row(f"`{p.name}`", f"`{shown}`", _parameter_valid(p), meaning))
    if model.physical is not None:
        lines += ["", f"`model.physical` of `{name}`: {model.physical.doc}", "", *_HEADER]
        for p in model.physical.parameters:
            meaning = p.meaning + (f" [{p.unit}]" if p.unit and p.unit != "-" else "")
            lines.append(_row(f"`{p.name}`", f"`{_fmt(p.default)}`", _parameter_valid(p), meaning))
    return lines


def study_file_reference() -> str:
    """Markdown tables of every study-file key, generated from the declarations.

    One table per section (top level, ``model``, ``solver``, ``analysis.poincare``, ...,
    ``stochastic.quadrature.verification``, ``run``): key, default, what is valid, one-line
    meaning; then the parameter table of each registered model.
    """
    blocks = [_section_table(path, cls) for path, cls in _sections(Study)]
    blocks += [_model_table(name) for name in model_names()]
    return "\n\n".join("\n".join(block) for block in blocks) + "\n"
