"""``--set key.path=value`` overrides, applied to the raw YAML data before validation.

The value is read as YAML with the study loader (``sweep=null``, ``sweep.values=[0.1, 0.2]``).
Mappings missing on the way are created; list entries must exist. The key paths written are
remembered so that a message about such a key says ``(from --set)``.
"""

from __future__ import annotations

import re
from typing import Any

from gearsweep.config._messages import ConfigError, KeyPath, _path_str, _sentence, _type_name
from gearsweep.config._yaml import YAMLReadError, load_yaml

# an index of at most 9 digits: no list of a study is longer
_SEGMENT = re.compile(r"([A-Za-z_][A-Za-z0-9_]*)((?:\[[0-9]{1,9}\])*)")


def parse_key_path(text: str) -> KeyPath | None:
    """``points[1].backlash`` -> ``("points", 1, "backlash")``; None if malformed."""
    path: list[str | int] = []
    for part in text.split("."):
        match = _SEGMENT.fullmatch(part)
        if match is None:
            return None
        path.append(match.group(1))
        path.extend(int(i) for i in re.findall(r"\[([0-9]+)\]", match.group(2)))
    return tuple(path)


def apply_override(raw: dict, item: Any, source: str) -> KeyPath:
    """Apply one ``key.path=value`` to ``raw`` in place; return the key path written.

    Raises
    ------
    ConfigError
        ``item`` is not ``KEY.PATH=VALUE``, the key path is malformed, the value is not YAML,
        or the path runs through something that is not a mapping (or a missing list entry).
    """

    def bad(reason: str) -> ConfigError:
        return ConfigError(
            _sentence(f"{source}: bad override `--set {item}`: {reason}"), source=source
        )

    if not isinstance(item, str) or "=" not in item:
        raise bad("expected KEY.PATH=VALUE, e.g. `--set solver.periods=100`")
    key_text, _, value_text = item.partition("=")
    path = parse_key_path(key_text.strip())
    if path is None:
        raise bad(
            f"`{key_text.strip()}` is not a key path (dotted names with optional [index], "
            "e.g. `model.params.backlash` or `points[0].backlash`)"
        )
    try:
        value = load_yaml(value_text)
    except YAMLReadError as exc:
        raise bad(f"the value is not valid YAML{exc}") from None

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
