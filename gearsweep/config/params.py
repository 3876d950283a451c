"""Model parameters as a frozen, hashable mapping.

A resolved study holds its model parameters (``model.params``) and each ``points:`` entry as a
:class:`Params`: scalars are floats (or ``None`` where the model allows null), harmonics are
tuples of ``(amplitude, phase_rad)`` tuples. ``as_dict()`` gives the plain dict with lists of
lists that :meth:`Model.pack` and :meth:`Model.cross_check` take.
"""

from __future__ import annotations

from collections.abc import Iterator, Mapping
from typing import Any

#: one parameter value: a scalar, null, or harmonics ((amplitude, phase_rad), ...)
ParamValue = float | None | tuple[tuple[float, float], ...]


def _freeze(value: Any) -> Any:
    if isinstance(value, list | tuple):
        return tuple(_freeze(v) for v in value)
    return value


def _thaw(value: Any) -> Any:
    if isinstance(value, tuple):
        return [_thaw(v) for v in value]
    return value


class Params(Mapping[str, ParamValue]):
    """A frozen mapping of model parameter names to values, in the model's order.

    ``Params({"backlash": 0.9})``, ``Params(backlash=0.9)``; lists are stored as tuples.
    Equal to another mapping with the same items; hashable; picklable.
    """

    __slots__ = ("_values",)

    def __init__(self, values: Mapping[str, Any] | None = None, /, **more: Any) -> None:
        data = {**(values or {}), **more}
        object.__setattr__(self, "_values", {str(k): _freeze(v) for k, v in data.items()})

    def __getitem__(self, name: str) -> ParamValue:
        return self._values[name]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __hash__(self) -> int:
        return hash(frozenset(self._values.items()))

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError("Params is frozen; use replace()")

    def __reduce__(self) -> tuple[type[Params], tuple[dict[str, Any]]]:
        return (Params, (dict(self._values),))

    def __repr__(self) -> str:
        return f"Params({self._values!r})"

    def as_dict(self) -> dict[str, Any]:
        """A fresh plain dict, harmonics as lists of ``[amplitude, phase_rad]`` lists."""
        return {k: _thaw(v) for k, v in self._values.items()}

    def to_yaml(self) -> dict[str, Any]:
        """The mapping as a study file writes it (same as :meth:`as_dict`)."""
        return self.as_dict()

    def replace(self, **values: Any) -> Params:
        """A copy with ``values`` set (new names are appended)."""
        return Params(self._values, **values)
