"""Placeholder model functions so that the engine template imports and lints on its own.

:mod:`gearsweep.solvers.codegen` replaces the import of this module in the engine template by
an import of a real model module; nothing calls these functions.
"""

from numba import njit

DIM = 1
N_EXCITATION = 1
N_SWITCH = 1
N_OBSERVABLES = 1


@njit(cache=False)
def excitation(tau, p, e):  # pragma: no cover - template placeholder
    e[0] = 0.0


@njit(cache=False)
def rhs(y, e, p, s, dy):  # pragma: no cover - template placeholder
    dy[0] = 0.0


@njit(cache=False)
def jacobian(y, e, p, s, jac):  # pragma: no cover - template placeholder
    jac[0, 0] = 0.0


@njit(cache=False)
def switching(y, p, g):  # pragma: no cover - template placeholder
    g[0] = 1.0


@njit(cache=False)
def observables(y, p, out):  # pragma: no cover - template placeholder
    out[0] = y[0]
