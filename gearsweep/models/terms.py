"""numba building blocks shared by the gear models' kernel functions (inlined into them).

* :func:`dead_zone`: the backlash / clearance function f of half-width c and its slope on the
  branch the engine's signs select (seed 000 §1.2; seed 004 for the bearing clearances);
* :func:`cosine_series`: a sum Σ_r a_r cos(r ω τ + φ_r) over pairs packed in ``p``.

(``sbg_mesh`` keeps its own copies, written before these; its kernel is the default study's.)
"""

from __future__ import annotations

import math

from gearsweep.jit import kernel_inline


@kernel_inline
def dead_zone(u, c, s_hi, s_lo):
    """(f(u), f'(u)) of the dead zone of half-width ``c`` on the branch (s_hi, s_lo), the signs
    of u − c and u + c: u − c beyond +c, u + c beyond −c, 0 inside."""
    if s_hi > 0.0:
        return u - c, 1.0
    if s_lo < 0.0:
        return u + c, 1.0
    return 0.0, 0.0


@kernel_inline
def cosine_series(p, j, n, omega, tau, start):
    """(start + Σ_{r=1..n} p[j+2r−2] cos(r ω τ + p[j+2r−1]), the index after the last pair)."""
    total = start
    for r in range(1, n + 1):
        total += p[j] * math.cos(r * omega * tau + p[j + 1])
        j += 2
    return total, j
