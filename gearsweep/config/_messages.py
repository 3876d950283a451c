"""Error messages: key paths, values in their YAML spelling, suggestions, ``(from --set)``.

Every problem with a study is a :class:`ConfigError` built by a :class:`Ctx`, so that every
message has the same shape: one paragraph, starting with the file name, then the key path in
backticks (``points[1].backlash``), ``(from --set)`` when an override wrote that key, the
offending value as the user wrote it, and what would be valid.
"""

from __future__ import annotations

import difflib
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import yaml

#: a key path: mapping keys (str) and list indices (int)
KeyPath = tuple[str | int, ...]

#: marks "no value given" (``None`` is a value: YAML's null)
MISSING: Any = object()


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
    elif isinstance(value, str | int | float):
        try:
            text = repr(value)
        except ValueError:  # an integer with more digits than Python prints
            text = "<an integer too long to print>"
    elif isinstance(value, list | tuple | dict):
        try:
            text = yaml.dump(
                value, Dumper=yaml.SafeDumper, default_flow_style=True, width=10**6, sort_keys=False
            ).strip()
        except (yaml.YAMLError, ValueError, RecursionError):
            text = f"<{_type_name(value)}>"
    else:
        text = repr(value)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _type_name(value: Any) -> str:
    """'an integer', 'a string', 'a mapping', ... for messages."""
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


def _did_you_mean(word: Any, options: Sequence[str]) -> str:
    """`` Did you mean `x`?`` for the closest option, or ``""``."""
    suggestion = _closest(word, options) if isinstance(word, str) else None
    return f" Did you mean `{suggestion}`?" if suggestion is not None else ""


def _then(reason: str, more: str) -> str:
    """Two sentences: ``reason`` (end punctuation added if missing), then ``more``."""
    return f"{reason} {more}" if reason.endswith((".", "?", "!")) else f"{reason}. {more}"


def _sentence(text: str) -> str:
    """One paragraph ending in punctuation."""
    text = " ".join(text.split())
    return text if text.endswith((".", "?", "!")) else text + "."


@dataclass(frozen=True)
class Ctx:
    """Where messages come from: the file name and the key paths that ``--set`` wrote.

    Attributes
    ----------
    source : the file name (or what :func:`resolve_study` was told), first in every message
    set_paths : the key paths written by ``--set`` overrides
    """

    source: str
    set_paths: tuple[KeyPath, ...] = ()

    def from_set(self, path: KeyPath) -> str:
        """``" (from --set)"`` if an override wrote this key, or something inside it."""
        if not path:
            return ""
        for sp in self.set_paths:
            if sp[: len(path)] == path or path[: len(sp)] == sp:
                return " (from --set)"
        return ""

    def error(self, path: KeyPath, reason: str, value: Any = MISSING) -> ConfigError:
        """```path` (from --set) = value: reason.``"""
        where = f"`{_path_str(path)}`{self.from_set(path)}"
        if value is not MISSING:
            where += f" = {_fmt(value)}"
        return ConfigError(
            _sentence(f"{self.source}: {where}: {reason}"),
            source=self.source,
            key_path=_path_str(path),
        )

    def missing(self, path: KeyPath, hint: str = "") -> ConfigError:
        """``missing required key `path` (hint).``"""
        text = f"{self.source}: missing required key `{_path_str(path)}`"
        if hint:
            text += f" ({hint})"
        return ConfigError(_sentence(text), source=self.source, key_path=_path_str(path))

    def unknown_key(self, path: KeyPath, value: Any, valid: Sequence[str]) -> ConfigError:
        """``unknown key `path` (value v). Did you mean `x`? Valid keys under `parent`: ...``"""
        text = (
            f"{self.source}: unknown key `{_path_str(path)}`{self.from_set(path)} "
            f"(value {_fmt(value, 60)})."
        )
        text += _did_you_mean(str(path[-1]), valid)
        parent = path[:-1]
        under = f"under `{_path_str(parent)}`" if parent else "at the top level"
        text += f" Valid keys {under}: {', '.join(valid)}."
        return ConfigError(_sentence(text), source=self.source, key_path=_path_str(path))

    def whole_file(self, reason: str) -> ConfigError:
        """A problem with the file as a whole (no key path)."""
        return ConfigError(_sentence(f"{self.source}: {reason}"), source=self.source)
