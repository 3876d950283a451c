"""A 4-state test model: two oscillators coupled through a backlash (dead-zone) spring.

    x1'' = -2 ζ x1' - x1 - f(x1 - x2) + F cos(ω τ)
    x2'' = -2 ζ x2' - k2 x2 + f(x1 - x2)

Used only by the tests, to show that the engine handles any state dimension and several
switching surfaces. The trace of the Jacobian is the constant -4 ζ on every branch.
"""

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import Model, Parameter


@kernel_inline
def excitation(tau, p, e):
    e[0] = p[3] * math.cos(p[4] * tau)


@kernel_inline
def _f(d, b, s):
    if s[0] > 0.0:
        return d - b, 1.0
    if s[1] < 0.0:
        return d + b, 1.0
    return 0.0, 0.0


@kernel_inline
def rhs(y, e, p, s, dy):
    f, _ = _f(y[0] - y[2], p[2], s)
    dy[0] = y[1]
    dy[1] = -2.0 * p[0] * y[1] - y[0] - f + e[0]
    dy[2] = y[3]
    dy[3] = -2.0 * p[0] * y[3] - p[1] * y[2] + f


@kernel_inline
def jacobian(y, e, p, s, jac):
    _, df = _f(y[0] - y[2], p[2], s)
    for i in range(4):
        for j in range(4):
            jac[i, j] = 0.0
    jac[0, 1] = 1.0
    jac[1, 0] = -1.0 - df
    jac[1, 1] = -2.0 * p[0]
    jac[1, 2] = df
    jac[2, 3] = 1.0
    jac[3, 0] = df
    jac[3, 2] = -p[1] - df
    jac[3, 3] = -2.0 * p[0]


@kernel_inline
def switching(tau, y, p, g):
    g[0] = y[0] - y[2] - p[2]
    g[1] = y[0] - y[2] + p[2]


@kernel_inline
def observables(tau, y, e, p, out):
    out[0] = y[0] - y[2]


def pack(params):
    return np.array(
        [params["zeta"], params["k2"], params["backlash"], params["force"], params["omega"]],
        dtype=np.float64,
    )


MODEL = Model(
    name="coupled_backlash_test",
    title="two oscillators coupled by a backlash spring (tests only)",
    module=__name__,
    parameters=[
        Parameter("zeta", "damping ratio", "-", 0.05, "tests", minimum=0.0),
        Parameter("k2", "stiffness of the second oscillator", "-", 2.0, "tests", minimum=0.0),
        Parameter("backlash", "half clearance of the coupling", "-", 0.3, "tests", minimum=0.0),
        Parameter("force", "forcing amplitude", "-", 1.5, "tests"),
        Parameter(
            "omega", "forcing frequency", "-", 1.2, "tests", minimum=0.0, exclusive_minimum=True
        ),
    ],
    dim=4,
    n_excitation=1,
    n_switch=2,
    observables=["relative_displacement"],
    observable_units=["-"],
    observable_labels=["x1 − x2"],
    state_names=["x1", "v1", "x2", "v2"],
    pack=pack,
    period=lambda params: 2.0 * math.pi / params["omega"],
    periodic_excitation=lambda params: True,
    default_initial_state=lambda params: np.zeros(4),
)
