"""The declarative mechanism: a study-file section is a frozen dataclass whose fields say it all.

Each key of a section is declared once, as a dataclass field::

    @section
    class Solver:
        \"\"\"Time integration.\"\"\"

        method: str = key("rk4", Choice(("rk4",)), "integration method")
        periods: int = key(2000, Int(1, limit=10**9), "forcing periods analysed")

``key(default, check, doc)`` returns a :func:`dataclasses.field` carrying a :class:`KeySpec`
(the YAML default, the :class:`~gearsweep.config._checks.Check`, the one-line meaning). From
the fields alone:

* :func:`resolve_section` rejects unknown keys (with a suggestion and the valid keys), fills
  defaults, runs each check in field order (a check sees the keys resolved before it, through
  the :class:`Scope`) and builds the frozen instance, then calls the section's optional
  ``cross_check(ctx, path)`` hook for rules that span keys;
* :func:`to_plain` gives the YAML data in field order (what ``dump_study`` writes);
* :func:`key_specs` and :func:`subsection` let the reference generator walk the tree.

The field order is the YAML key order, the dump order and the order checks run in.
Sections are ``kw_only`` so that a required key may follow keys with defaults.
"""

from __future__ import annotations

import dataclasses
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any, TypeVar

from gearsweep.config._checks import Check, Optional, Scope, check_mapping
from gearsweep.config._messages import MISSING, Ctx, KeyPath, _fmt

T = TypeVar("T")

#: the ``default`` of a key the study file must give
REQUIRED: Any = MISSING

_KEY = "gearsweep.config.key"
#: strings YAML reads back as the same string without quotes
_PLAIN = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


@dataclass(frozen=True)
class Derived:
    """A default computed when the section is resolved: ``func(scope)`` gives the raw value
    (e.g. the model's first observable); ``text`` says what it is, for the reference."""

    func: Callable[[Scope], Any]
    text: str


@dataclass(frozen=True)
class KeySpec:
    """One declared key: its check, one-line meaning, YAML default and missing-key hint."""

    check: Check
    doc: str
    default: Any = REQUIRED
    hint: str | Callable[[], str] = ""

    @property
    def required(self) -> bool:
        return self.default is REQUIRED

    def raw_default(self, scope: Scope) -> Any:
        """The value used when the study file leaves the key out (checked like a given one)."""
        return self.default.func(scope) if isinstance(self.default, Derived) else self.default

    def hint_text(self) -> str:
        return self.hint() if callable(self.hint) else self.hint

    def default_text(self) -> str:
        """The default as the reference shows it."""
        if self.required:
            return "required"
        if isinstance(self.default, Derived):
            return self.default.text
        if isinstance(self.default, str) and _PLAIN.fullmatch(self.default):
            return f"`{self.default}`"
        return f"`{_fmt(self.default)}`"


@dataclass(frozen=True)
class SectionInfo:
    """Section-wide declarations: keys that were removed (with the reason) and the wording
    for a value that is not a mapping."""

    removed: Mapping[str, str] = field(default_factory=dict)
    shape: Callable[[], str] | None = None


def key(default: Any, check: Check, doc: str, *, hint: str | Callable[[], str] = "") -> Any:
    """Declare one key of a section.

    Parameters
    ----------
    default : the YAML default (already in resolved form: ``256``, ``"rk4"``, ``None``),
        ``REQUIRED``, or a :class:`Derived`; for a :class:`Section` key, ``None`` (every
        default of the subsection)
    check : how a given (or default) value is validated and converted
    doc : one line, the key's meaning (shown in the reference)
    hint : for a required key, what to give (shown in the "missing required key" message)

    Returns
    -------
    dataclasses.Field
        With the :class:`KeySpec` in its metadata and the matching Python default, so that
        ``Solver()`` equals the resolved default section.
    """
    metadata = {_KEY: KeySpec(check, doc, default, hint)}
    if default is REQUIRED or isinstance(default, Derived) or check.converts_default:
        return field(metadata=metadata)
    sub = subsection(check)
    if sub is not None and default is None and not isinstance(check, Optional):
        if all_defaults(sub):
            return field(default_factory=sub, metadata=metadata)
        return field(metadata=metadata)
    return field(default=default, metadata=metadata)


def section(
    cls: type[T] | None = None,
    *,
    removed: Mapping[str, str] | None = None,
    shape: Callable[[], str] | None = None,
) -> Any:
    """Class decorator: a frozen, keyword-only dataclass that is a study-file section.

    Parameters
    ----------
    removed : keys that no longer exist, mapped to the reason given when a study uses one
    shape : the "must be ..." wording for a value that is not a mapping
    """

    def wrap(c: type[T]) -> type[T]:
        c = dataclass(frozen=True, kw_only=True)(c)
        c.__section__ = SectionInfo(dict(removed or {}), shape)  # type: ignore[attr-defined]
        return c

    return wrap if cls is None else wrap(cls)


def key_specs(cls: type) -> list[tuple[str, KeySpec]]:
    """The declared keys of a section, in order (fields without a KeySpec are not keys)."""
    return [(f.name, f.metadata[_KEY]) for f in dataclasses.fields(cls) if _KEY in f.metadata]


def all_defaults(cls: type) -> bool:
    """Whether ``cls()`` works: every field has a Python default."""
    return all(
        f.default is not dataclasses.MISSING or f.default_factory is not dataclasses.MISSING
        for f in dataclasses.fields(cls)
    )


def subsection(check: Check) -> type | None:
    """The section class a key holds (through ``Optional``), or None for a plain value."""
    if isinstance(check, Optional):
        check = check.inner
    return check.cls if isinstance(check, Section) else None


@dataclass(frozen=True)
class Section(Check):
    """A nested section; ``null`` means every default when ``nullable``."""

    cls: type
    nullable: bool = True

    def __call__(self, ctx: Ctx, value: Any, path: KeyPath, scope: Scope) -> Any:
        return resolve_section(self.cls, ctx, value, path, scope, nullable=self.nullable)

    def describe(self) -> str:
        return "mapping (`null`: every default)" if self.nullable else "mapping"

    def describe_optional(self) -> str:
        """What is valid where the section is optional (``Optional(Section(...))``)."""
        return "mapping, or `null` for none"


def resolve_section(
    cls: type[T],
    ctx: Ctx,
    raw_value: Any,
    path: KeyPath,
    scope: Scope | None = None,
    *,
    nullable: bool = True,
) -> T:
    """Validate one section of a study and build its frozen dataclass.

    Parameters
    ----------
    cls : a :func:`section` class
    ctx : message context (file name, keys written by ``--set``)
    raw_value : the section as read from YAML (``None`` = every default when ``nullable``)
    path : the section's key path (``("analysis", "poincare")``)
    scope : the enclosing section's scope (``None`` at the top level)

    Returns
    -------
    The section instance, every key resolved.

    Raises
    ------
    ConfigError
        For the first problem found: an unknown or removed key, a missing required key, a
        value its check refuses, or a rule of the section's ``cross_check`` hook.
    """
    info: SectionInfo = cls.__section__  # type: ignore[attr-defined]
    specs = key_specs(cls)
    given = check_mapping(
        ctx,
        raw_value,
        path,
        [name for name, _ in specs],
        nullable=nullable,
        removed=info.removed,
        shape=info.shape() if info.shape else "",
    )
    inner = Scope(outer=scope)
    for name, spec in specs:
        kpath = path + (name,)
        if name in given:
            raw = given[name]
        elif spec.required:
            raise ctx.missing(kpath, spec.hint_text())
        else:
            raw = spec.raw_default(inner)
        inner.fields[name] = spec.check(ctx, raw, kpath, inner)
    resolved = cls(**inner.fields)
    hook = getattr(resolved, "cross_check", None)
    if hook is not None:
        hook(ctx, path)
    return resolved


def to_plain(value: Any) -> Any:
    """YAML data of a resolved value: sections as dicts in field order, grids and parameters
    as written (``to_yaml()``), tuples as lists."""
    if dataclasses.is_dataclass(value) and hasattr(type(value), "__section__"):
        return {name: to_plain(getattr(value, name)) for name, _ in key_specs(type(value))}
    if hasattr(value, "to_yaml"):
        return value.to_yaml()
    if isinstance(value, list | tuple):
        return [to_plain(v) for v in value]
    return value
