"""Forced Duffing oscillator with Coulomb friction against a vibrating belt: a jump surface
that moves with time.

    x'' + 2ζ x' + α x + β x³ = F cos(ω τ) − μ sgn(x' − v_b(τ)),   v_b(τ) = V sin(n ω τ)

State y = (x, x'); one switching function g = x' − v_b(τ), the relative sliding velocity, of
kind ``jump``: the friction force flips between −μ and +μ across it, so the tangent vectors get
the saltation matrix S = I + (f⁺ − f⁻)∇gᵀ/(∇g·f⁻ + ∂g/∂τ) at every reversal of the sliding
velocity (docs/models.md), with ∂g/∂τ = −nωV cos(nωτ) from the moving belt.

Where both sides' accelerations point into g = 0 the mass sticks to the belt (Filippov
sliding): the engine then follows the sliding field on the surface until the other forces
exceed the friction force (without the belt vibration, V = 0, that is stick-slip; the tests
check it). The belt vibration keeps every reversal transversal: while |x'| < 0.9 V the
reversals happen where |cos nωτ| > 0.43, so |∂g/∂τ| > 0.43 nωV, far above the other
accelerations plus μ (for the example's values 12.9 against at most about 3). The fast belt
acts on the slow motion like an extra damping 2μ/(πV) x' (averaging), so the slow motion is
that of a damped double-well Duffing oscillator (α = −1, β = 1), periodic or chaotic by the
forcing F.
"""

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import Model, Parameter

_ZETA, _ALPHA, _BETA, _FORCE, _OMEGA, _MU, _VB, _NB = range(8)


@kernel_inline
def excitation(tau, p, e):
    e[0] = p[_FORCE] * math.cos(p[_OMEGA] * tau)


@kernel_inline
def rhs(y, e, p, s, dy):
    """s[0] = sign of the sliding velocity x' − v_b selects the friction force −μ s[0]."""
    dy[0] = y[1]
    dy[1] = (
        e[0] - 2.0 * p[_ZETA] * y[1] - p[_ALPHA] * y[0] - p[_BETA] * y[0] ** 3 - p[_MU] * s[0]
    )


@kernel_inline
def jacobian(y, e, p, s, jac):
    jac[0, 0] = 0.0
    jac[0, 1] = 1.0
    jac[1, 0] = -p[_ALPHA] - 3.0 * p[_BETA] * y[0] ** 2
    jac[1, 1] = -2.0 * p[_ZETA]


@kernel_inline
def switching(tau, y, p, g):
    """g = x' − V sin(n ω τ), the relative sliding velocity."""
    g[0] = y[1] - p[_VB] * math.sin(p[_NB] * p[_OMEGA] * tau)


@kernel_inline
def observables(tau, y, e, p, out):
    out[0] = y[0]
    out[1] = y[1]


def pack(params):
    names = ("zeta", "alpha", "beta", "force", "omega", "mu", "belt_amplitude", "belt_harmonic")
    return np.array([float(params[n]) for n in names], dtype=np.float64)


def _step_scales(params):
    # linearized stiffness at |x| = 1.5, beyond the double well's attractor; the belt's
    # harmonic n sets 20 n steps per period, so that the moving surface is resolved
    alpha, beta = float(params["alpha"]), float(params["beta"])
    return math.sqrt(abs(alpha) + 3.0 * beta * 1.5**2), int(params["belt_harmonic"])


def _cross_check(params):
    if float(params["belt_harmonic"]) != int(params["belt_harmonic"]):
        return "belt_harmonic must be a whole number (the belt repeats with the forcing period)"
    return None


_SRC = "Guckenheimer & Holmes 1983 §2.2 (double-well Duffing) with dry friction on a belt"

MODEL = Model(
    name="friction_oscillator",
    title="Forced Duffing oscillator with Coulomb friction on a vibrating belt (example "
    "plug-in, moving jump surface)",
    module=__name__,
    parameters=[
        Parameter("zeta", "ζ, damping ratio", "-", 0.05, _SRC, minimum=0.0, symbol="ζ"),
        Parameter("alpha", "α, linear stiffness", "-", -1.0, _SRC, symbol="α"),
        Parameter("beta", "β, cubic stiffness", "-", 1.0, _SRC, minimum=0.0, symbol="β"),
        Parameter("force", "F, forcing amplitude", "-", 0.3, _SRC, symbol="F"),
        Parameter("omega", "ω, forcing frequency", "-", 1.0, _SRC, minimum=0.0,
                  exclusive_minimum=True, symbol="ω"),
        Parameter("mu", "μN, friction force", "-", 0.3, _SRC, minimum=0.0, symbol="μ"),
        Parameter("belt_amplitude", "V, amplitude of the belt velocity", "-", 3.0, _SRC,
                  minimum=0.0, symbol="V"),
        Parameter("belt_harmonic", "n, belt frequency in multiples of ω", "-", 10.0, _SRC,
                  minimum=1.0, maximum=1000.0, symbol="n"),
    ],
    dim=2,
    n_excitation=1,
    n_switch=1,
    switch_kinds=["jump"],
    switch_names=["sliding_velocity"],
    observables=["x", "velocity"],
    observable_units=["-", "-"],
    observable_labels=["x", "x'"],
    state_names=["x", "x_dot"],
    pack=pack,
    period=lambda params: 2.0 * math.pi / float(params["omega"]),
    periodic_excitation=lambda params: True,
    default_initial_state=lambda params: np.array([1.0, 0.5]),
    step_scales=_step_scales,
    cross_check=_cross_check,
)
