"""Synthetic chain of N_MASSES unit masses with backlash (dead-zone) springs, for the cost of
the kernel against its size (benchmarks/bench_size.py, benchmarks/README.md).

    m x_i'' = −2ζ x_i' − f(x_i − x_{i−1}) + f(x_{i+1} − x_i) (+ F cos ωτ on the first mass),

x_0 = 0 (the first spring holds the chain to the ground, the last mass is free), f the dead
zone of half width b: DIM = 2 N_MASSES states, 2 N_MASSES switching functions (kinks), a
Jacobian given. ``N_MASSES = 3`` is substituted by the benchmark to make each size.
"""

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import Model, Parameter

N_MASSES = 3  # substituted by benchmarks/bench_size.py
_ZETA, _B, _F, _W = range(4)


@kernel_inline
def excitation(tau, p, e):
    e[0] = p[_F] * math.cos(p[_W] * tau)


@kernel_inline
def _spring(d, b, s_up, s_lo):
    """(f(d), f'(d)) on the branch given by the signs of d − b and d + b."""
    if s_up > 0.0:
        return d - b, 1.0
    if s_lo < 0.0:
        return d + b, 1.0
    return 0.0, 0.0


@kernel_inline
def rhs(y, e, p, s, dy):
    b = p[_B]
    c = 2.0 * p[_ZETA]
    for i in range(N_MASSES):
        dy[2 * i] = y[2 * i + 1]
        dy[2 * i + 1] = -c * y[2 * i + 1]
    dy[1] += e[0]
    for i in range(N_MASSES):
        left = y[2 * (i - 1)] if i > 0 else 0.0
        f, _ = _spring(y[2 * i] - left, b, s[2 * i], s[2 * i + 1])
        dy[2 * i + 1] -= f
        if i > 0:
            dy[2 * (i - 1) + 1] += f


@kernel_inline
def jacobian(y, e, p, s, jac):
    b = p[_B]
    for r in range(2 * N_MASSES):
        for q in range(2 * N_MASSES):
            jac[r, q] = 0.0
    for i in range(N_MASSES):
        jac[2 * i, 2 * i + 1] = 1.0
        jac[2 * i + 1, 2 * i + 1] = -2.0 * p[_ZETA]
    for i in range(N_MASSES):
        left = y[2 * (i - 1)] if i > 0 else 0.0
        _, k = _spring(y[2 * i] - left, b, s[2 * i], s[2 * i + 1])
        jac[2 * i + 1, 2 * i] -= k
        if i > 0:
            jac[2 * i + 1, 2 * (i - 1)] += k
            jac[2 * (i - 1) + 1, 2 * i] += k
            jac[2 * (i - 1) + 1, 2 * (i - 1)] -= k


@kernel_inline
def switching(tau, y, p, g):
    for i in range(N_MASSES):
        left = y[2 * (i - 1)] if i > 0 else 0.0
        g[2 * i] = y[2 * i] - left - p[_B]
        g[2 * i + 1] = y[2 * i] - left + p[_B]


@kernel_inline
def observables(tau, y, e, p, out):
    out[0] = y[0]


def pack(params):
    names = ("zeta", "backlash", "force", "omega")
    return np.array([float(params[n]) for n in names], dtype=np.float64)


MODEL = Model(
    name=f"chain_{2 * N_MASSES}",
    title=f"Synthetic chain of {N_MASSES} masses with backlash springs (benchmark)",
    module=__name__,
    parameters=[
        Parameter("zeta", "damping ratio", "-", 0.05, "benchmark", minimum=0.0),
        Parameter("backlash", "half backlash b", "-", 0.1, "benchmark", minimum=0.0),
        Parameter("force", "forcing amplitude on the first mass", "-", 0.5, "benchmark"),
        Parameter(
            "omega", "forcing frequency", "-", 0.8, "benchmark", minimum=0.0, exclusive_minimum=True
        ),
    ],
    dim=2 * N_MASSES,
    n_excitation=1,
    n_switch=2 * N_MASSES,
    observables=["x1"],
    observable_units=["-"],
    observable_labels=["x1"],
    state_names=[f"{v}{i + 1}" for i in range(N_MASSES) for v in ("x", "v")],
    pack=pack,
    period=lambda params: 2.0 * math.pi / float(params["omega"]),
    periodic_excitation=lambda params: True,
    default_initial_state=lambda params: np.zeros(2 * N_MASSES),
    step_scales=lambda params: (2.0, 1),
)
