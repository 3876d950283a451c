"""Reading and writing study YAML.

Reading: a ``SafeLoader`` that reads ``1e-6`` as a float (as YAML 1.2 does; PyYAML's YAML 1.1
reads a string) and refuses duplicate keys (YAML would silently keep the last one). Every
failure, including ones PyYAML reports as ``ValueError`` or ``RecursionError`` (an integer of
thousands of digits, lists nested thousands deep), becomes a :class:`ConfigError`.

Writing: a ``SafeDumper`` with block mappings, flow-style lists of numbers and no anchors, whose
output ``yaml.safe_load`` reads back to the same values.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import Any

import yaml

from gearsweep.config._messages import ConfigError


class _StudyLoader(yaml.SafeLoader):
    """SafeLoader that reads ``1e-6`` as a float and refuses duplicate keys."""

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


def _represent_list(dumper: yaml.SafeDumper, data: list | tuple) -> yaml.SequenceNode:
    flow = all(
        _is_scalar(x) or (isinstance(x, list | tuple) and all(_is_scalar(y) for y in x))
        for x in data
    )
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=flow)


_StudyDumper.add_representer(list, _represent_list)
_StudyDumper.add_representer(tuple, _represent_list)


def _yaml_error_text(exc: Exception) -> str:
    """' at line L, column C: problem (context)' from a PyYAML error (1-based positions)."""
    if isinstance(exc, RecursionError):
        return ": nested too deeply"
    if isinstance(exc, ValueError):  # e.g. an integer of more digits than Python converts
        return ": " + str(exc).split(";")[0]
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


class YAMLReadError(Exception):
    """Text that is not valid study YAML; ``str()`` is ``' at line L, column C: problem'``."""


def load_yaml(text: str) -> Any:
    """Parse ``text`` with the study loader.

    Raises
    ------
    YAMLReadError
        For anything the text cannot be read as (syntax, duplicate keys, values PyYAML
        cannot construct, nesting too deep).
    """
    try:
        return yaml.load(text, Loader=_StudyLoader)  # a SafeLoader: safe
    except (yaml.YAMLError, ValueError, RecursionError) as exc:
        raise YAMLReadError(_yaml_error_text(exc)) from None


def dump_yaml(data: Any) -> str:
    """YAML text of plain data (dicts in their order, flow lists of numbers)."""
    return yaml.dump(
        data,
        Dumper=_StudyDumper,
        sort_keys=False,
        default_flow_style=False,
        allow_unicode=True,
        width=100,
    )


def _read_text(path: str | Path, source: str) -> str:
    """The text of a study file; ConfigError if it cannot be read as UTF-8 text."""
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
    """The data of a study file's text; ConfigError with line and column if it is not YAML."""
    try:
        return load_yaml(text)
    except YAMLReadError as exc:
        raise ConfigError(f"{source}: YAML syntax error{exc}.", source=source) from None
