"""Meissner's equation: a square-wave stiffness switched at known phases (time events).

    x'' + 2ζ x' + (a + b sq(ω τ)) x = 0,   sq(φ) = sign(cos φ)

State y = (x, x'); one switching function g = cos(ω τ), which depends on time only, of kind
``jump``: the stiffness jumps at τ = T/4 and 3T/4 of each period T = 2π/ω. Since ∇g = 0 the
saltation matrix is the identity and the monodromy matrix is exactly the product of matrix
exponentials M = e^{A₊T/4} e^{A₋T/2} e^{A₊T/4} (A± the constant system matrices), whose
eigenvalues are the Floquet multipliers (Meissner 1918; Richards 1983, ch. 2).
"""

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import Model, Parameter

_ZETA, _A, _B, _OMEGA = range(4)


@kernel_inline
def excitation(tau, p, e):
    pass


@kernel_inline
def rhs(y, e, p, s, dy):
    dy[0] = y[1]
    dy[1] = -2.0 * p[_ZETA] * y[1] - (p[_A] + p[_B] * s[0]) * y[0]


@kernel_inline
def switching(tau, y, p, g):
    """g = cos(ω τ): the square wave's sign."""
    g[0] = math.cos(p[_OMEGA] * tau)


@kernel_inline
def observables(tau, y, e, p, out):
    out[0] = y[0]
    out[1] = y[1]


def pack(params):
    return np.array([params["zeta"], params["a"], params["b"], params["omega"]], np.float64)


_SRC = "Meissner 1918; Richards 1983, Analysis of periodically time-varying systems"

MODEL = Model(
    name="meissner",
    title="Meissner's equation: square-wave stiffness switched at known phases (time events)",
    module=__name__,
    parameters=[
        Parameter("zeta", "ζ, damping ratio", "-", 0.0, _SRC, minimum=0.0, symbol="ζ"),
        Parameter("a", "a, mean stiffness", "-", 1.0, _SRC, symbol="a"),
        Parameter("b", "b, square-wave amplitude of the stiffness", "-", 0.3, _SRC, symbol="b"),
        Parameter("omega", "ω, switching frequency", "-", 1.7, _SRC, minimum=0.0,
                  exclusive_minimum=True, symbol="ω"),
    ],
    dim=2,
    n_excitation=0,
    n_switch=1,
    switch_kinds=["jump"],
    switch_names=["stiffness_phase"],
    observables=["x", "velocity"],
    observable_units=["-", "-"],
    observable_labels=["x", "x'"],
    state_names=["x", "x_dot"],
    pack=pack,
    period=lambda params: 2.0 * math.pi / float(params["omega"]),
    periodic_excitation=lambda params: True,
    default_initial_state=lambda params: np.array([1.0, 0.0]),
    step_scales=lambda params: (math.sqrt(abs(params["a"]) + abs(params["b"])), 1),
)
