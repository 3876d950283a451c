"""A grid of values as a study file writes it: an explicit list or ``{start, stop, num}``.

Sweep values, stochastic means and variances and the critical-variance means are grids. The
resolved :class:`Grid` remembers which form was written, so that ``dump_study`` writes it back
the same way, and gives the values as a float64 array only when asked (a linspace of 10⁷
points is not built to validate a study).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

Number = int | float


@dataclass(frozen=True)
class Grid:
    """A resolved grid: ``explicit`` values in the given order, or a linspace.

    Attributes
    ----------
    start, stop, num : ``numpy.linspace(start, stop, num)``, both ends included (``None`` for
        an explicit list)
    explicit : the values of an explicit list, in the given order (``None`` for a linspace)

    Integer-valued grids (sweeps of ``solver.*``) keep ints in ``explicit``, ``start`` and
    ``stop``; model-parameter grids hold floats.
    """

    start: Number | None = None
    stop: Number | None = None
    num: int | None = None
    explicit: tuple[Number, ...] | None = None

    def __post_init__(self) -> None:
        linspace = (self.start, self.stop, self.num)
        if self.explicit is None:
            if any(v is None for v in linspace) or self.num < 1:
                raise ValueError("a Grid is an explicit list or a linspace {start, stop, num}")
        elif any(v is not None for v in linspace) or not self.explicit:
            raise ValueError("an explicit Grid has a non-empty list and no start, stop, num")
        else:
            object.__setattr__(self, "explicit", tuple(self.explicit))

    @classmethod
    def of(cls, values: Any) -> Grid:
        """An explicit grid of ``values``, in order."""
        return cls(explicit=tuple(values))

    @classmethod
    def linspace(cls, start: Number, stop: Number, num: int) -> Grid:
        """``num`` evenly spaced values from ``start`` to ``stop``, both included."""
        return cls(start=start, stop=stop, num=num)

    @property
    def is_linspace(self) -> bool:
        return self.explicit is None

    def values(self) -> np.ndarray:
        """The values as a float64 array, shape (n,): the list in the given order, or
        ``numpy.linspace(start, stop, num)``."""
        if self.explicit is not None:
            return np.asarray(self.explicit, dtype=np.float64).reshape(-1)
        return np.linspace(float(self.start), float(self.stop), int(self.num), dtype=np.float64)

    def bounds(self) -> tuple[float, float]:
        """(smallest, largest) value, without building the array."""
        ends = self.explicit if self.explicit is not None else (self.start, self.stop)
        return float(min(ends)), float(max(ends))

    def __len__(self) -> int:
        return len(self.explicit) if self.explicit is not None else int(self.num)

    def to_yaml(self) -> list | dict:
        """The grid as the study file writes it: a list, or ``{start, stop, num}``."""
        if self.explicit is not None:
            return list(self.explicit)
        return {"start": self.start, "stop": self.stop, "num": self.num}
