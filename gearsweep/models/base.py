"""The model contract (version 2): a parameter table in Python, numba functions for the kernel.

A model is one Python module (built in under :mod:`gearsweep.models`, or a plug-in named by a
dotted path or a file, see :mod:`gearsweep.models.plugins`) that defines

* a :class:`Model` instance named ``MODEL`` (by default; a dotted path ``pkg.mod:NAME`` names
  another attribute): parameter table, sizes (declared here once; the generated kernel takes
  them from here), switching-surface kinds, packing of the parameters into the flat ``float64``
  vector the kernel sees, default initial state, forcing period;
* ``numba`` functions with these exact names and signatures, which the integrator engine calls
  as module globals (see :mod:`gearsweep.solvers.codegen` for why). Compile them with
  :data:`gearsweep.jit.kernel_inline` (no allocation inside):

  ``excitation(tau, p, e)`` (required)
      time-dependent coefficients at time ``tau`` into ``e`` (n_excitation,).
  ``rhs(y, e, p, s, dy)`` (required)
      right-hand side: state ``y`` (dim,), excitation ``e``, parameters ``p``, branch signs
      ``s`` (n_switch,) of ±1.0 selecting the smooth branch, output ``dy`` (dim,).
  ``observables(tau, y, e, p, out)`` (required)
      observables (n_obs,) sampled for Poincaré sections and RMS; may read the excitation
      (e.g. the dynamic mesh force κ(τ)·f(λ)).
  ``switching(tau, y, p, g)`` (required when n_switch > 0)
      switching functions ``g`` (n_switch,); the branch of surface i changes where g_i changes
      sign. May depend on time (moving surfaces, time events).
  ``jacobian(y, e, p, s, jac)`` (optional)
      d rhs / d y on branch ``s`` into ``jac`` (dim, dim); without it the engine takes central
      finite differences of ``rhs`` on the current branch.
  ``switching_gradient(tau, y, p, i, grad)`` (optional)
      ``grad[:dim]`` = ∂g_i/∂y, ``grad[dim]`` = ∂g_i/∂τ, for the saltation matrices of jump
      and reset surfaces; without it, central finite differences of ``switching``.
  ``reset(tau, y, p, i, yout)`` (required when a surface is a reset)
      the state after the event on reset surface ``i``: y⁺ = R_i(y⁻).
  ``reset_jacobian(tau, y, p, i, jac)`` (optional)
      ∂R_i/∂y (dim, dim); without it, central finite differences of ``reset``.

Each surface declares its kind in ``Model.switch_kinds``: ``"kink"`` (field continuous across
it: tangent vectors pass unchanged), ``"jump"`` (field discontinuous: saltation matrix
S = I + (f⁺ − f⁻)∇gᵀ / (∇g·f⁻ + ∂g/∂τ)), ``"reset"`` (the state jumps: S = R_y + (f⁺ − R_y f⁻)∇gᵀ
/ (∇g·f⁻ + ∂g/∂τ)). The branch signs ``s`` make a piecewise-smooth field smooth inside each
integration sub-step: the integrator locates every sign change of ``g`` and restarts the step
there, so the RK stages of one sub-step never mix branches (docs/models.md).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

#: parameter kinds understood by the config validator
SCALAR = "scalar"
HARMONICS = "harmonics"
#: a table sampled over one period, read from a CSV file named in the study file
TABLE = "table"
#: one of a fixed set of names (a model variant, e.g. ``coupling: seed_literal``)
CHOICE = "choice"

#: switching-surface kinds
KINK = "kink"
JUMP = "jump"
RESET = "reset"
SWITCH_KINDS = (KINK, JUMP, RESET)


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
    kind : ``"scalar"`` (float or null), ``"harmonics"`` (list of ``[amplitude, phase_rad]``),
        ``"table"`` (samples ``[phase, value]`` over one period, phase in [0, 1); the study
        file gives ``{file: samples.csv}`` relative to itself, or the pairs inline) or
        ``"choice"`` (one of the names in ``choices``: a model variant; ``pack`` receives the
        name as a string)
    minimum, maximum : inclusive bounds for scalars (``None`` = unbounded)
    exclusive_minimum : if True, ``minimum`` itself is not allowed
    nullable : whether ``null`` is a valid value
    symbol : the symbol used in figures and tables (e.g. "b", "ζh")
    choices : the valid names of a ``"choice"`` parameter (the default among them)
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
    choices: tuple[str, ...] = ()

    def default_text(self) -> str:
        """The default as listings show it: ``null``, a number, or for a sampled table its
        size and range (the samples themselves are too long for one line)."""
        if self.default is None:
            return "null"
        if self.kind == TABLE:
            values = [float(v) for _, v in self.default]
            return f"table of {len(values)} samples, {min(values):.4g} to {max(values):.4g}"
        return str(self.default)

    def check(self, value: Any) -> str | None:
        """Return None if ``value`` is valid, else a short reason (used in error messages)."""
        if self.kind == CHOICE:
            if value is None and self.nullable:
                return None
            if not isinstance(value, str) or value not in self.choices:
                return f"must be one of {', '.join(self.choices)}"
            return None
        if value is None:
            return None if self.nullable else "must be a number, not null"
        if self.kind == TABLE:
            return _table_reason(value)
        if self.kind == HARMONICS:
            if not isinstance(value, list | tuple):
                return "must be a list of [amplitude, phase_rad] pairs"
            return _pairs_reason(value, "entry", "[amplitude, phase_rad]")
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


def _pairs_reason(value: Any, item: str, shape: str) -> str | None:
    """Why the list ``value`` is not a list of pairs of finite numbers, or None."""
    for k, pair in enumerate(value):
        if (
            not isinstance(pair, list | tuple)
            or len(pair) != 2
            or not all(_is_number(v) for v in pair)
        ):
            return f"{item} {k} must be a pair {shape} of numbers"
        if not all(np.isfinite(float(v)) for v in pair):
            return f"{item} {k} must be finite"
    return None


def _table_reason(value: Any) -> str | None:
    """Why ``value`` is not a sampled table ([phase, value] pairs over one period), or None."""
    if not isinstance(value, list | tuple):
        return "must be a table: {file: samples.csv} or a list of [phase, value] pairs"
    if len(value) < 3:
        return f"a table needs at least 3 samples, got {len(value)}"
    reason = _pairs_reason(value, "sample", "[phase, value]")
    if reason is not None:
        return reason
    last = -1.0
    for k, pair in enumerate(value):
        phase = float(pair[0])
        if not 0.0 <= phase < 1.0:
            return f"sample {k}: the phase {phase:g} must lie in [0, 1) (a fraction of the period)"
        if phase <= last:
            return f"sample {k}: phases must increase strictly"
        last = phase
    return None


def table_harmonics(samples: Any, n_harmonics: int) -> tuple[float, list[list[float]]]:
    """Fourier fit of a sampled table over one period: (mean, [[a_r, φ_r], ...]) with
    value(φ) ≈ mean + Σ_r a_r cos(2π r φ + φ_r), r = 1..n_harmonics.

    Parameters
    ----------
    samples : (n, 2) [phase in [0, 1), value] pairs; uniformly spaced samples give the exact
        discrete Fourier coefficients, others a least-squares fit
    n_harmonics : harmonics kept (at most (n − 1) // 2)
    """
    data = np.asarray(samples, dtype=float)
    phase, value = data[:, 0], data[:, 1]
    n = min(int(n_harmonics), (len(value) - 1) // 2)
    cols = [np.ones_like(phase)]
    for r in range(1, n + 1):
        cols += [np.cos(2 * np.pi * r * phase), np.sin(2 * np.pi * r * phase)]
    coef, *_ = np.linalg.lstsq(np.column_stack(cols), value, rcond=None)
    harmonics = []
    for r in range(1, n + 1):
        c, d = coef[2 * r - 1], coef[2 * r]
        # c cos x + d sin x = a cos(x + φ) with a = hypot(c, d), φ = atan2(−d, c)
        harmonics.append([float(np.hypot(c, d)), float(np.arctan2(-d, c))])
    return float(coef[0]), harmonics


def physical_input(
    name: str,
    meaning: str,
    unit: str,
    default: Any,
    source: str,
    positive: bool | None = True,
    nullable: bool = False,
    maximum: float | None = None,
    **kw: Any,
) -> Parameter:
    """A :class:`Parameter` of a physical-input table: ``positive`` True (> 0), False (>= 0)
    or None (unbounded below)."""
    return Parameter(
        name,
        meaning,
        unit,
        default,
        source,
        minimum=0.0 if positive is not None else None,
        exclusive_minimum=bool(positive),
        nullable=nullable,
        maximum=maximum,
        **kw,
    )


@dataclass(frozen=True)
class PhysicalInputs:
    """Inputs in physical units that a model converts to its dimensionless parameters.

    Attributes
    ----------
    parameters : the physical inputs (``model.physical`` in the study file), with SI units
    convert : physical dict (validated, defaults filled) -> dict of dimensionless parameter
        values; the keys it returns must not also be given under ``model.params``
    produces : names of the dimensionless parameters ``convert`` sets (for the reference and
        the error message when both are given)
    doc : one paragraph: the conversion, with its source
    """

    parameters: list[Parameter]
    convert: Callable[[dict], dict]
    produces: tuple[str, ...]
    doc: str = ""

    def parameter(self, name: str) -> Parameter:
        for p in self.parameters:
            if p.name == name:
                return p
        raise KeyError(name)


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
    switch_kinds : one of "kink", "jump", "reset" per switching function (default: all kinks)
    switch_names : one name per switching function, used in messages (default g0, g1, ...)
    step_scales : optional params dict -> (ω_max, S): the fastest linear frequency of the model
        (rad per unit time) and the highest excitation harmonic order in the forcing period;
        lets ``solver.steps_per_period: auto`` choose the step and a fixed one be checked
    physical : optional :class:`PhysicalInputs`: inputs in physical units and their
        conversion to the dimensionless parameters
    excitation_orders : optional params dict -> [(label, order)]: each excitation frequency
        in multiples of the forcing frequency 2π/period (e.g. ``[("ωh", 1.0), ("ωF", 1.5)]``),
        for marking harmonics and their combinations on spectra (default: the forcing
        frequency alone, labelled ω)
    ensemble_lanes : points the ensemble kernel integrates in lockstep (0: chosen from
        ``dim``, see :meth:`lanes`; 1: never in lockstep)
    substep_calls : the kernel's located sub-steps call one compiled copy of their RK4 trial
        instead of inlining it at its four sites. Cut numba's compile time of a large model
        (straight_bevel_7dof: 245 s inlined, 105 s called; sbg_bearings 35.5 s, 29.0 s;
        measured while every RK4 stage was a copy of its own, before the stage loop);
        costs speed where events are frequent (a synthetic 38-state chain with an event in
        half of its steps: 22-44 % per step), nothing measurable for the built-in large
        models (events in 0-3 % of the steps). Set by the built-in models it was measured
        for; benchmarks/README.md, "Compile time"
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
    switch_kinds: list[str] = field(default_factory=list)
    switch_names: list[str] = field(default_factory=list)
    step_scales: Callable[[dict], tuple[float, int]] | None = None
    physical: PhysicalInputs | None = None
    excitation_orders: Callable[[dict], list[tuple[str, float]]] | None = None
    ensemble_lanes: int = 0
    substep_calls: bool = False

    def lanes(self) -> int:
        """Lanes of the ensemble kernel: ``ensemble_lanes``, else 16 for up to 8 states and 1
        (no ensemble: ``solver.ensemble: auto`` integrates one point at a time) above, where
        lockstep did not pay in the measurements (benchmarks/README.md, "ensemble": 1.7-1.9x
        for sbg_mesh, 1.66x and 1.75x for synthetic chains of 4 and 6 states, 0.79x for
        sbg_8dof at 8 lanes; spur_3dof, 0.83x, sets 1)."""
        if self.ensemble_lanes > 0:
            return int(self.ensemble_lanes)
        return 16 if self.dim <= 8 else 1

    def excitation_order_list(self, params: dict) -> list[tuple[str, float]]:
        """[(label, order)] of the excitation frequencies (see ``excitation_orders``)."""
        if self.excitation_orders is None:
            return [("ω", 1.0)]
        return [(str(label), float(order)) for label, order in self.excitation_orders(params)]

    def state_unit_list(self) -> list[str]:
        """One unit per state component."""
        return list(self.state_units) if self.state_units else ["-"] * self.dim

    def switch_kind_list(self) -> list[str]:
        """One kind per switching function."""
        return list(self.switch_kinds) if self.switch_kinds else [KINK] * self.n_switch

    def switch_name_list(self) -> list[str]:
        """One name per switching function."""
        if self.switch_names:
            return list(self.switch_names)
        return [f"g{i}" for i in range(self.n_switch)]

    def contract_errors(self) -> list[str]:
        """What is inconsistent in the Python side of the model (empty when it is sound)."""
        errors = []
        for attr in ("dim", "n_excitation", "n_switch"):
            value = getattr(self, attr)
            if not isinstance(value, int) or isinstance(value, bool) or value < 0:
                errors.append(f"{attr} must be a non-negative int, got {value!r}")
        if isinstance(self.dim, int) and self.dim < 1:
            errors.append("dim must be at least 1")
        if not self.observables:
            errors.append("observables must name at least one observable")
        for attr, n in (
            ("observable_units", len(self.observables)),
            ("observable_labels", len(self.observables)),
            ("state_names", self.dim),
        ):
            if len(getattr(self, attr)) != n:
                errors.append(f"{attr} must have {n} entries, got {len(getattr(self, attr))}")
        if self.state_units and len(self.state_units) != self.dim:
            errors.append(f"state_units must have {self.dim} entries")
        if self.switch_kinds:
            if len(self.switch_kinds) != self.n_switch:
                errors.append(f"switch_kinds must have n_switch = {self.n_switch} entries")
            bad = [k for k in self.switch_kinds if k not in SWITCH_KINDS]
            if bad:
                errors.append(f"switch_kinds: unknown kind {bad[0]!r}; valid: {SWITCH_KINDS}")
        if self.switch_names and len(self.switch_names) != self.n_switch:
            errors.append(f"switch_names must have n_switch = {self.n_switch} entries")
        for name in ("pack", "period", "periodic_excitation", "default_initial_state"):
            if not callable(getattr(self, name)):
                errors.append(f"{name} must be callable")
        return errors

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
            p.name: (
                [list(h) for h in p.default]
                if p.kind in (HARMONICS, TABLE) and p.default is not None
                else p.default
            )
            for p in self.parameters
        }

    def scalar_parameter_names(self) -> list[str]:
        """Names that a sweep or a stochastic study may vary."""
        return [p.name for p in self.parameters if p.kind == SCALAR]
