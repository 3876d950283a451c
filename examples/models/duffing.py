"""Forced Duffing oscillator (double well), a smooth plug-in model with no switching surface and
no Jacobian (the engine takes finite differences):

    x'' + δ x' − x + x³ = γ cos(ω τ)

State y = (x, x'). The standard chaotic point is δ = 0.2, γ = 0.3, ω = 1 (Guckenheimer and
Holmes 1983, §2.2; Moon 1987). This file is the complete small example of docs/models.md.
"""

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import Model, Parameter

_DELTA, _GAMMA, _OMEGA = range(3)


@kernel_inline
def excitation(tau, p, e):
    """e[0] = γ cos(ω τ)."""
    e[0] = p[_GAMMA] * math.cos(p[_OMEGA] * tau)


@kernel_inline
def rhs(y, e, p, s, dy):
    """dy = (x', γ cos ωτ − δ x' + x − x³)."""
    dy[0] = y[1]
    dy[1] = e[0] - p[_DELTA] * y[1] + y[0] - y[0] * y[0] * y[0]


@kernel_inline
def observables(tau, y, e, p, out):
    """out = (x, x', forcing γ cos ωτ)."""
    out[0] = y[0]
    out[1] = y[1]
    out[2] = e[0]


def pack(params):
    return np.array([params["delta"], params["gamma"], params["omega"]], dtype=np.float64)


def period(params):
    return 2.0 * math.pi / float(params["omega"])


MODEL = Model(
    name="duffing",
    title="Forced Duffing oscillator x'' + δx' − x + x³ = γ cos ωτ (example plug-in)",
    module=__name__,
    parameters=[
        Parameter("delta", "δ, linear damping", "-", 0.2, "Guckenheimer & Holmes 1983, §2.2",
                  minimum=0.0, symbol="δ"),
        Parameter("gamma", "γ, forcing amplitude", "-", 0.3, "Guckenheimer & Holmes 1983, §2.2",
                  symbol="γ"),
        Parameter("omega", "ω, forcing frequency", "-", 1.0, "Guckenheimer & Holmes 1983, §2.2",
                  minimum=0.0, exclusive_minimum=True, symbol="ω"),
    ],
    dim=2,
    n_excitation=1,
    n_switch=0,
    observables=["x", "velocity", "forcing"],
    observable_units=["-", "-", "-"],
    observable_labels=["x", "x'", "γ cos ωτ"],
    state_names=["x", "x_dot"],
    pack=pack,
    period=period,
    periodic_excitation=lambda params: True,
    default_initial_state=lambda params: np.array([1.0, 0.0]),
    # small oscillations about a well bottom x = ±1: ω² = 2; the forcing is one harmonic
    step_scales=lambda params: (math.sqrt(2.0), 1),
)
