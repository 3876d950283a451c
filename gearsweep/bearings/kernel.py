"""numba kernel helper: the ball-bearing force and its Jacobian, for compiled right-hand sides.

Compiled with :data:`gearsweep.jit.kernel_inline` (no NRT, inlined at numba IR level into the
caller): it allocates nothing and writes into the caller's ``out`` buffer. The formulas are
those of :class:`gearsweep.bearings.geometry.BallBearing` (seed 003 resolved; Harris &
Kotzalas 2006, ch. 7), which the tests compare it with.
"""

from __future__ import annotations

import math

from gearsweep.jit import kernel_inline


@kernel_inline
def hertz_bearing_force(
    x_r1,
    x_r2,
    x_a,
    v_r1,
    v_r2,
    v_a,
    cos0,
    sin0,
    n_balls,
    cos_step,
    sin_step,
    kb,
    clearance,
    cos_alpha,
    sin_alpha,
    axial_sign,
    out,
):
    """Force of the balls on the inner ring and its Jacobian, bearing frame (r1, r2, a).

    Ball i (i = 1 … N_b) at θ_i = θ_1 + 2π(i−1)/N_b is compressed by
    δ_i = (x_r1 cos θ_i + x_r2 sin θ_i) cos α0 + s_a x_a sin α0 − γ_r and carries
    Q_i = K_b δ_i^{3/2} H(δ_i); with n_i = (cos α0 cos θ_i, cos α0 sin θ_i, s_a sin α0):

        F = −Σ Q_i n_i,   dF/dx = −Σ (3/2) K_b δ_i^{1/2} H(δ_i) n_i n_iᵀ.

    The angles advance by the angle-addition recurrence from cos, sin of 2π/N_b, which the
    caller passes (computed once, not per call).

    Parameters
    ----------
    x_r1, x_r2, x_a : float
        Inner-ring displacement relative to the outer ring (m).
    v_r1, v_r2, v_a : float
        Its velocity (m/s). **Unused**: reserved for contact damping (the signature stays).
    cos0, sin0 : float
        cos θ_1, sin θ_1 of the first ball (θ_1 = phase + ω_c t).
    n_balls : int
        N_b.
    cos_step, sin_step : float
        cos(2π/N_b), sin(2π/N_b).
    kb : float
        K_b (N/m^{3/2}).
    clearance : float
        Radial clearance γ_r (m).
    cos_alpha, sin_alpha : float
        cos α0, sin α0.
    axial_sign : float
        s_a = ±1.
    out : ndarray, shape (≥ 12,), float64
        Written: out[0:3] = (F_r1, F_r2, F_a) (N); out[3:12] = dF/d(x_r1, x_r2, x_a)
        row-major (N/m), out[3 + 3 j + k] = dF_j/dx_k.
    """
    cd = cos_step
    sd = sin_step
    c = cos0
    s = sin0
    na = axial_sign * sin_alpha
    axial = na * x_a - clearance
    f0 = 0.0
    f1 = 0.0
    f2 = 0.0
    k00 = 0.0
    k01 = 0.0
    k02 = 0.0
    k11 = 0.0
    k12 = 0.0
    k22 = 0.0
    for _ in range(n_balls):
        n0 = cos_alpha * c
        n1 = cos_alpha * s
        delta = x_r1 * n0 + x_r2 * n1 + axial
        if delta > 0.0:
            root = math.sqrt(delta)
            q = kb * delta * root
            slope = 1.5 * kb * root
            f0 -= q * n0
            f1 -= q * n1
            f2 -= q * na
            k00 -= slope * n0 * n0
            k01 -= slope * n0 * n1
            k02 -= slope * n0 * na
            k11 -= slope * n1 * n1
            k12 -= slope * n1 * na
            k22 -= slope * na * na
        c, s = c * cd - s * sd, s * cd + c * sd
    out[0] = f0
    out[1] = f1
    out[2] = f2
    out[3] = k00
    out[4] = k01
    out[5] = k02
    out[6] = k01
    out[7] = k11
    out[8] = k12
    out[9] = k02
    out[10] = k12
    out[11] = k22
