"""The model contract: a parameter table in Python, numba functions for the kernel.

A gear model is one module in :mod:`gearsweep.models` that defines

* a :class:`Model` instance named ``MODEL`` (parameter table, sizes, packing of parameters into
  the flat ``float64`` vector the kernel sees, default initial state, forcing period);
* five ``numba.njit`` functions with these exact names and signatures, which the integrator
  engine calls as module globals (see :mod:`gearsweep.solvers.codegen` for why):

  ``excitation(tau, p, e)``
      time-dependent coefficients at dimensionless time ``tau`` into ``e`` (n_excitation,).
  ``rhs(y, e, p, s, dy)``
      right-hand side: state ``y`` (dim,), excitation ``e``, parameters ``p``, switching
      signs ``s`` (n_switch,) of +-1.0 selecting the smooth branch, output ``dy`` (dim,).
  ``jacobian(y, e, p, s, jac)``
      d rhs / d y on the same branch into ``jac`` (dim, dim).
  ``switching(y, p, g)``
      switching functions ``g`` (n_switch,); the branch changes where a component changes sign.
  ``observables(y, p, out)``
      observables (n_obs,) sampled for Poincaré sections and RMS.

The branch signs ``s`` make a piecewise-smooth field smooth inside each integration sub-step:
the integrator locates every sign change of ``g`` and restarts the step there, so the RK stages
of one sub-step never mix branches (docs/models.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: parameter kinds understood by the config validator
SCALAR = "scalar"
HARMONICS = "harmonics"


@dataclass(frozen=True)
class Parameter:
    """One entry of a model's parameter table.

    Attributes
    ----------
    name : key in the study file under ``model.params``
    meaning : one line, shown by ``gearsweep models NAME``
    unit : "-" for dimensionless
    default : value used when the study file omits the key (``None`` = derived or unset)
    source : paper and equation the parameter comes from
    kind : ``"scalar"`` (float or null) or ``"harmonics"`` (list of ``[amplitude, phase_rad]``)
    minimum, maximum : inclusive bounds for scalars (``None`` = unbounded)
    exclusive_minimum : if True, ``minimum`` itself is not allowed
    nullable : whether ``null`` is a valid value
    symbol : the symbol used in figures and tables (e.g. "b", "ζh")
    """

    name: str
    meaning: str
    unit: str
    default: Any
    source: str
    kind: str = SCALAR
    minimum: float | None = None
    maximum: float | None = None
    exclusive_minimum: bool = False
    nullable: bool = False
    symbol: str = ""

    def check(self, value: Any) -> str | None:
        """Return None if ``value`` is valid, else a short reason (used in error messages)."""
        if value is None:
            return None if self.nullable else "must be a number, not null"
        if self.kind == HARMONICS:
            if not isinstance(value, list | tuple):
                return "must be a list of [amplitude, phase_rad] pairs"
            for k, pair in enumerate(value):
                if (
                    not isinstance(pair, list | tuple)
                    or len(pair) != 2
                    or not all(_is_number(v) for v in pair)
                ):
                    return f"entry {k} must be a pair [amplitude, phase_rad] of numbers"
                if not all(np.isfinite(float(v)) for v in pair):
                    return f"entry {k} must be finite"
            return None
        if not _is_number(value):
            return f"must be a number, got {type(value).__name__}"
        v = float(value)
        if not np.isfinite(v):
            return "must be finite"
        if self.minimum is not None:
            if self.exclusive_minimum and v <= self.minimum:
                return f"must be > {self.minimum:g}"
            if v < self.minimum:
                return f"must be >= {self.minimum:g}"
        if self.maximum is not None and v > self.maximum:
            return f"must be <= {self.maximum:g}"
        return None


def _is_number(v: Any) -> bool:
    return isinstance(v, int | float) and not isinstance(v, bool)


@dataclass
class Model:
    """Python side of a model: what the kernel needs besides the numba functions.

    Attributes
    ----------
    name : registry key (``model.name`` in the study file)
    title : one line, with the source paper
    module : dotted module path holding the numba functions
    parameters : the parameter table, in display order
    dim, n_excitation, n_switch : array sizes of the numba functions
    observables : observable names, in the order ``observables()`` writes them
    observable_units : one unit string per observable
    observable_labels : one axis label per observable (symbols, e.g. "λ")
    state_names : one name per state component
    pack : params dict (validated, defaults filled) -> flat float64 vector ``p``
    period : params dict -> forcing period in dimensionless time (Poincaré sampling interval)
    periodic_excitation : params dict -> True if ``excitation`` repeats with ``period``
        (lets the kernel tabulate it once per period)
    default_initial_state : params dict -> (dim,) array
    derived : params dict -> dict of derived values to record in the store (e.g. d3 from angles)
    cross_check : optional params dict -> error message or None, for rules that span keys
    state_units : one unit per state component (default: "-" each, a dimensionless state)
    time_unit : unit of the model's time; the Lyapunov exponents are per this unit
    """

    name: str
    title: str
    module: str
    parameters: list[Parameter]
    dim: int
    n_excitation: int
    n_switch: int
    observables: list[str]
    observable_units: list[str]
    observable_labels: list[str]
    state_names: list[str]
    pack: Callable[[dict], np.ndarray]
    period: Callable[[dict], float]
    periodic_excitation: Callable[[dict], bool]
    default_initial_state: Callable[[dict], np.ndarray]
    derived: Callable[[dict], dict] = field(default=lambda params: {})
    cross_check: Callable[[dict], str | None] = field(default=lambda params: None)
    state_units: list[str] = field(default_factory=list)
    time_unit: str = "τ"

    def state_unit_list(self) -> list[str]:
        """One unit per state component."""
        return list(self.state_units) if self.state_units else ["-"] * self.dim

    @property
    def parameter_names(self) -> list[str]:
        return [p.name for p in self.parameters]

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)

    def defaults(self) -> dict[str, Any]:
        """Default parameter set (a fresh dict; harmonics lists are copied)."""
        return {
            p.name: ([list(h) for h in p.default] if p.kind == HARMONICS else p.default)
            for p in self.parameters
        }

    def scalar_parameter_names(self) -> list[str]:
        """Names that a sweep or a stochastic study may vary."""
        return [p.name for p in self.parameters if p.kind == SCALAR]
