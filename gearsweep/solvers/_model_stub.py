"""Placeholder model functions so that the engine template imports and lints on its own.

:mod:`gearsweep.solvers.codegen` replaces the import of this module in the engine template by
an import of a real model module. The optional functions a model leaves out (``jacobian``,
``switching_gradient``, ``reset``, ``reset_jacobian``, and ``switching`` for a model without
surfaces) are imported from here instead; the generated kernel's constants (``HAS_JACOBIAN``
and so on) make sure that nothing calls them.
"""

from numba import njit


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
def switching(tau, y, p, g):  # pragma: no cover - template placeholder
    g[0] = 1.0


@njit(cache=False)
def no_switching(tau, y, p, g):  # pragma: no cover - a model without switching surfaces
    pass


@njit(cache=False)
def switching_gradient(tau, y, p, i, grad):  # pragma: no cover - template placeholder
    grad[0] = 0.0


@njit(cache=False)
def reset(tau, y, p, i, yout):  # pragma: no cover - template placeholder
    yout[0] = y[0]


@njit(cache=False)
def reset_jacobian(tau, y, p, i, jac):  # pragma: no cover - template placeholder
    jac[0, 0] = 1.0


@njit(cache=False)
def observables(tau, y, e, p, out):  # pragma: no cover - template placeholder
    out[0] = y[0]
