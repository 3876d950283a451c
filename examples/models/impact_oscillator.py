"""Forced linear oscillator against a rigid stop, with restitution: a reset surface.

    x'' + 2ζ x' + x = F cos(ω τ),   x ≤ d;   at x = d with x' > 0:  x'⁺ = −r x'⁻

State y = (x, x'); one switching function g = d − x (≥ 0 where the mass may be), of kind
``reset`` with R(x, x') = (x, −r x'). The field is the same on both sides; the saltation matrix
of an impact has det S = r² (docs/models.md), so the two Lyapunov exponents sum to
−2ζ + 2ν ln r, ν the impact rate (Liouville between impacts). Given in physical units too:
mass m [kg], stiffness k [N/m], damping c [N s/m], gap d [m], force amplitude F [N] and
frequency Ω [rad/s] convert to ζ = c/(2√(km)), ω = Ω/ω_n, d/x_ref, F/(k x_ref) with
ω_n = √(k/m) and the length scale x_ref = F/k (the static deflection under the force
amplitude), so F = 1 (Shaw and Holmes 1983, J. Sound Vib. 90, for the model).
"""

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import Model, Parameter, PhysicalInputs

_ZETA, _FORCE, _OMEGA, _GAP, _R = range(5)


@kernel_inline
def excitation(tau, p, e):
    e[0] = p[_FORCE] * math.cos(p[_OMEGA] * tau)


@kernel_inline
def rhs(y, e, p, s, dy):
    dy[0] = y[1]
    dy[1] = e[0] - 2.0 * p[_ZETA] * y[1] - y[0]


@kernel_inline
def jacobian(y, e, p, s, jac):
    jac[0, 0] = 0.0
    jac[0, 1] = 1.0
    jac[1, 0] = -1.0
    jac[1, 1] = -2.0 * p[_ZETA]


@kernel_inline
def switching(tau, y, p, g):
    """g = d − x: the gap to the stop."""
    g[0] = p[_GAP] - y[0]


@kernel_inline
def switching_gradient(tau, y, p, i, grad):
    """∂g/∂(x, x') = (−1, 0), ∂g/∂τ = 0 (given here; R_y is left to finite differences)."""
    grad[0] = -1.0
    grad[1] = 0.0
    grad[2] = 0.0


@kernel_inline
def reset(tau, y, p, i, yout):
    """Impact: x'⁺ = −r x'⁻ (Newton's law of restitution)."""
    yout[0] = y[0]
    yout[1] = -p[_R] * y[1]


@kernel_inline
def observables(tau, y, e, p, out):
    out[0] = y[0]
    out[1] = y[1]


def pack(params):
    return np.array(
        [params["zeta"], params["force"], params["omega"], params["gap"], params["restitution"]],
        dtype=np.float64,
    )


def _from_physical(phys):
    """Physical inputs (SI) -> dimensionless parameters (length scale F/k, time scale 1/ω_n)."""
    m, k, c = phys["mass"], phys["stiffness"], phys["damping"]
    omega_n = math.sqrt(k / m)
    x_ref = phys["force_amplitude"] / k
    return {
        "zeta": c / (2.0 * math.sqrt(k * m)),
        "omega": phys["forcing_frequency"] / omega_n,
        "gap": phys["gap"] / x_ref,
        "force": 1.0,
    }


_SRC = "Shaw & Holmes 1983 (impact oscillator); conversion in this file's docstring"

MODEL = Model(
    name="impact_oscillator",
    title="Forced linear oscillator with a rigid stop and restitution (example plug-in, reset)",
    module=__name__,
    parameters=[
        Parameter("zeta", "ζ, damping ratio", "-", 0.05, _SRC, minimum=0.0, symbol="ζ"),
        Parameter("force", "F, forcing amplitude", "-", 1.0, _SRC, symbol="F"),
        Parameter("omega", "ω, forcing frequency", "-", 0.8, _SRC, minimum=0.0,
                  exclusive_minimum=True, symbol="ω"),
        Parameter("gap", "d, distance from the spring's rest position to the stop", "-", 0.5,
                  _SRC, symbol="d"),
        Parameter("restitution", "r, coefficient of restitution", "-", 0.8, _SRC, minimum=0.0,
                  maximum=1.0, exclusive_minimum=True, symbol="r"),
    ],
    dim=2,
    n_excitation=1,
    n_switch=1,
    switch_kinds=["reset"],
    switch_names=["stop"],
    observables=["x", "velocity"],
    observable_units=["x_ref", "x_ref ω_n"],
    observable_labels=["x", "x'"],
    state_names=["x", "x_dot"],
    pack=pack,
    period=lambda params: 2.0 * math.pi / float(params["omega"]),
    periodic_excitation=lambda params: True,
    default_initial_state=lambda params: np.array([min(0.0, float(params["gap"]) - 0.1), 0.0]),
    step_scales=lambda params: (1.0, 1),
    physical=PhysicalInputs(
        parameters=[
            Parameter("mass", "m, oscillating mass", "kg", 1.0, _SRC, minimum=0.0,
                      exclusive_minimum=True),
            Parameter("stiffness", "k, spring stiffness", "N/m", 1.0e4, _SRC, minimum=0.0,
                      exclusive_minimum=True),
            Parameter("damping", "c, viscous damping", "N s/m", 10.0, _SRC, minimum=0.0),
            Parameter("gap", "d, gap to the stop", "m", 5.0e-4, _SRC),
            Parameter("force_amplitude", "F, forcing amplitude", "N", 10.0, _SRC, minimum=0.0,
                      exclusive_minimum=True),
            Parameter("forcing_frequency", "Ω, forcing frequency", "rad/s", 80.0, _SRC,
                      minimum=0.0, exclusive_minimum=True),
        ],
        convert=_from_physical,
        produces=("zeta", "omega", "gap", "force"),
        doc="ζ = c/(2√(km)), ω = Ω/√(k/m), d → d k/F, F → 1 (length scale F/k, time 1/ω_n)",
    ),
)
