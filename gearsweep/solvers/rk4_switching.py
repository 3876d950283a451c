"""Fixed-step RK4 with located switching events, saltation, tangent vectors and per-period analysis.

This file is a *template*: :mod:`gearsweep.solvers.codegen` writes a copy of it per model with
the block between the ``model`` markers replaced by that model's imports and sizes, so that the
model's functions are plain globals of the compiled kernel and numba's on-disk cache works
(DESIGN.md, "Numba cache facts"). Do not import the kernels from here; use
:func:`gearsweep.solvers.codegen.kernel_module`. The model contract is in
:mod:`gearsweep.models.base` and docs/models.md.

Scheme (DESIGN.md, "Numerics that decide correctness")
------------------------------------------------------
The forcing period T is divided into N = ``steps_per_period`` steps of h = T/N. Each step is
first tried as one classical RK4 step on the current smooth branch (branch signs ``s``, one per
switching function g_i(τ, y)). If some g_i changes sign against ``s_i`` over the trial step,
the step is discarded and redone in sub-steps: the earliest crossing time θ in (0, h) is found
by Illinois regula falsi on φ(θ) = g_i(τ + θ, RK4(y, θ)), an RK4 sub-step of size θ lands on the
surface, the event is applied, and the rest of the step continues the same way. Every RK stage
therefore sees one smooth vector field and the scheme keeps order 4 across events; a plain
fixed step that straddles a kink drops to order 2 (tests show both).

Events, by the kind each surface declares (``SWITCH_KIND``):

* **kink** (field continuous across g_i = 0): ``s_i`` flips; the tangent vectors pass unchanged
  (the saltation matrix is the identity).
* **jump** (field discontinuous): ``s_i`` flips and the tangent vectors get the saltation matrix
  S = I + (f⁺ − f⁻) ∇gᵀ / (∇g·f⁻ + ∂g/∂τ), f⁻, f⁺ the right-hand sides on the old and the new
  branch at the event. If the new branch's field points back into the surface as well
  (∇g·f⁺ + ∂g/∂τ has the other sign than ∇g·f⁻ + ∂g/∂τ), the motion slides along the surface
  (Filippov sliding, e.g. sticking under dry friction): see "Sliding modes" below.
* **reset** (the state jumps, y⁺ = R(y⁻), e.g. an impact with restitution): the state is reset,
  ``s_i`` is set to the side the flow leaves the surface into, and the tangent vectors get
  S = R_y + (f⁺ − R_y f⁻) ∇gᵀ / (∇g·f⁻ + ∂g/∂τ).

∇g, ∂g/∂τ, R_y and the Jacobian J come from the model when it defines them, else from central
finite differences on the current branch.

Sliding modes (Filippov 1988, §2.4; Dieci & Lopez 2009). On jump surface i the branch sign is
set to s_i = 0 and the field is the convex combination f_s = (1 − α) f₋ + α f₊ of the two sides'
fields (f₋: s_i = −1, f₊: s_i = +1) with α = h₋ / (h₋ − h₊), h± = ∇g·f± + ∂g/∂τ, the one that
keeps the motion on the surface (∇g·f_s + ∂g/∂τ = 0). At the entry the tangent vectors get
S = I + (f_s − f⁻)∇gᵀ / (∇g·f⁻ + ∂g/∂τ) (f⁻ the field the motion arrived with), which maps them
into the surface; while sliding they follow the Jacobian of f_s (central differences: α depends
on the state); the motion leaves where h₋ or h₊ reaches zero (located like a crossing; α = 0 or
1 there, the field is continuous and S = I) into that side. Every entry and exit counts as an
event. Sliding on two surfaces at once is not integrated: the point stops with status SLIDING
and the surface index and time are returned. For a g linear in y and free of τ (a sliding
velocity) the motion stays on the surface to rounding.

The tangent vectors V (DIM, k) obey V' = J(y) V on the same branch as the state. At the end of
every forcing period V is re-orthonormalized by modified Gram-Schmidt (QR); the logarithms of
the diagonal of R, accumulated over the analysed periods and divided by the analysed time, give
the leading k Lyapunov exponents (Benettin et al. 1980). With ``pair`` the kernel also carries a
second trajectory z at distance d0 from y, renormalized back to d0 along z − y every period: the
independent two-trajectory estimate of the largest exponent (Benettin et al. 1976), with its
own branch signs and events.

Excitation values at the 2N+1 half-step times of one period are tabulated once when the
excitation is T-periodic, so the regular step evaluates no transcendental function; every
time-dependent function of the model then sees τ mod T.

The two entry points (:func:`integrate_point`, :func:`integrate_ensemble`) release the GIL
while they compute (``nogil``): the run process computes tasks beside its workers, and the
executor's threads that hand the workers their next task must run meanwhile (while a kernel
held the GIL, a worker that finished waited for the parent's task to end: 1.7 s idle of 6.6 on
the 401-point sweep at ``-j 2``).
"""

import math

import numpy as np
from numba import njit

from gearsweep.jit import (
    kernel_function,
    kernel_inline,
    stack_array_1d,
    stack_array_2d,
    stack_array_3d,
)

# >>> model: this block is replaced by gearsweep.solvers.codegen
from gearsweep.solvers._model_stub import (
    excitation,
    jacobian,
    observables,
    reset,
    reset_jacobian,
    rhs,
    switching,
    switching_gradient,
)

DIM = 1
N_EXCITATION = 1
N_SWITCH = 1
N_OBSERVABLES = 1
SWITCH_KIND = (0,)
ANY_EVENT_MAP = False
HAS_JUMP = False
HAS_JACOBIAN = True
HAS_GRADIENT = True
HAS_RESET_JACOBIAN = True
# <<< model

# array sizes of the work arrays (a model may have no excitation or no switching surface)
N_SWITCH_ALLOC = max(N_SWITCH, 1)
N_EXCITATION_ALLOC = max(N_EXCITATION, 1)
GRAD_LEN = DIM + 1  # ∂g/∂y and ∂g/∂τ

# Number of tangent vectors, a compile-time constant: codegen writes one kernel per value.
N_TANGENT = 1  # substituted by gearsweep.solvers.codegen
# The two-trajectory estimate runs in the kernel without tangent vectors only (the others need
# not compile its second trajectory).
PAIR_KERNEL = N_TANGENT == 0
# Lanes of the ensemble kernel (points integrated in lockstep), a compile-time constant chosen
# per model (Model.lanes()).
LANES = 16  # substituted by gearsweep.solvers.codegen
# Whether the located sub-steps call their RK4 trial as a function of its own or have it
# inlined at each of its four sites, a compile-time constant chosen per model
# (Model.substep_calls).
SUBSTEP_CALLS = False  # substituted by gearsweep.solvers.codegen

# Status codes (gearsweep.solvers.status holds their messages)
OK = 0
NONFINITE = 1
RUNAWAY = 2
SWITCH_LIMIT = 3
SLIDING = 4

# Surface kinds
KINK = 0
JUMP = 1
RESET = 2

# Relative finite-difference steps (central differences: error ~ step², round-off ~ eps/step)
FD_STEP = 6e-6


@kernel_inline
def _fd_jacobian(tau, y, e, p, s, jac):
    """jac = d f / d y on branch s by central differences of :func:`_vector_field` (models
    without ``jacobian``, and the sliding field, whose α depends on the state)."""
    yp = stack_array_1d(DIM)
    fp = stack_array_1d(DIM)
    fm = stack_array_1d(DIM)
    for i in range(DIM):
        yp[i] = y[i]
    for m in range(DIM):
        d = FD_STEP * max(1.0, abs(y[m]))
        yp[m] = y[m] + d
        _vector_field(tau, yp, e, p, s, fp)
        yp[m] = y[m] - d
        _vector_field(tau, yp, e, p, s, fm)
        yp[m] = y[m]
        inv = 0.5 / d
        for i in range(DIM):
            jac[i, m] = (fp[i] - fm[i]) * inv


@kernel_function
def _reseed(V, c, normal, sliding):
    """V[:, c] = the canonical basis vector that keeps most of its length when orthogonalized
    against V[:, :c] (orthonormal) and, while ``sliding``, against the surface normal
    ``normal`` (DIM,) too (a perturbation off the surface is pulled back onto it at once), so
    orthogonalized and normalized; 0 where no direction is left."""
    n = stack_array_1d(DIM)
    nn = 0.0
    if sliding:
        for i in range(DIM):
            n[i] = normal[i]
        for c2 in range(c):
            dot = 0.0
            for i in range(DIM):
                dot += n[i] * V[i, c2]
            for i in range(DIM):
                n[i] -= dot * V[i, c2]
        for i in range(DIM):
            nn += n[i] * n[i]
        nn = math.sqrt(nn)
    use_n = sliding and nn > 1e-12
    if use_n:
        for i in range(DIM):
            n[i] /= nn
    best = 0
    best_len = -1.0
    for m in range(DIM):
        # |e_m − its projections on V[:, :c] and n|² = 1 − Σ V[m, c2]² − n_m²
        length = 1.0
        for c2 in range(c):
            length -= V[m, c2] * V[m, c2]
        if use_n:
            length -= n[m] * n[m]
        if length > best_len:
            best_len = length
            best = m
    for i in range(DIM):
        V[i, c] = 1.0 if i == best else 0.0
    if best_len < 1e-12:
        V[best, c] = 0.0  # the tangent space of the motion is used up
        return
    for c2 in range(c):
        dot = V[best, c2]
        for i in range(DIM):
            V[i, c] -= dot * V[i, c2]
    if use_n:
        dot = n[best]
        for i in range(DIM):
            V[i, c] -= dot * n[i]
    norm = 0.0
    for i in range(DIM):
        norm += V[i, c] * V[i, c]
    norm = math.sqrt(norm)
    for i in range(DIM):
        V[i, c] /= norm


@kernel_inline
def _sliding_surface(s):
    """The surface the motion slides on (its branch sign is 0), or -1."""
    if HAS_JUMP:
        for i in range(N_SWITCH):
            if s[i] == 0.0:
                return i
    return -1


@kernel_function
def _side_rates(tau, y, e, p, s, i, fm, fp):
    """(h₋, h₊) = ∇g_i·f± + ∂g_i/∂τ with f₋ (s_i = −1) into ``fm`` and f₊ (s_i = +1) into
    ``fp``; s_i is left as it was."""
    grad = stack_array_1d(GRAD_LEN)
    gw = stack_array_1d(N_SWITCH_ALLOC)
    keep = s[i]
    s[i] = -1.0
    rhs(y, e, p, s, fm)
    s[i] = 1.0
    rhs(y, e, p, s, fp)
    s[i] = keep
    _surface_gradient(tau, y, p, i, grad, gw)
    hm = grad[DIM]
    hp = grad[DIM]
    for m in range(DIM):
        hm += grad[m] * fm[m]
        hp += grad[m] * fp[m]
    return hm, hp


@kernel_function
def _sliding_rhs(tau, y, e, p, s, i, dy):
    """dy = f_s, the Filippov field on surface i (s_i = 0)."""
    fm = stack_array_1d(DIM)
    fp = stack_array_1d(DIM)
    hm, hp = _side_rates(tau, y, e, p, s, i, fm, fp)
    den = hm - hp
    alpha = hm / den if den != 0.0 else 0.5
    for m in range(DIM):
        dy[m] = fm[m] + alpha * (fp[m] - fm[m])


@kernel_inline
def _vector_field(tau, y, e, p, s, dy):
    """rhs on branch s, or the sliding field where a branch sign is 0."""
    i = _sliding_surface(s)
    if i >= 0:
        _sliding_rhs(tau, y, e, p, s, i, dy)
    else:
        rhs(y, e, p, s, dy)


@kernel_inline
def _field(tau, y, V, e, p, s, g, plain, dy, dV, jac, k):
    """dy = f(y), dV = J(y) V on branch s; with ``plain`` the branch is taken from y itself."""
    if plain:
        switching(tau, y, p, g)
        for i in range(N_SWITCH):
            s[i] = 1.0 if g[i] >= 0.0 else -1.0
    slide = _sliding_surface(s)
    if slide >= 0:
        _sliding_rhs(tau, y, e, p, s, slide, dy)
    else:
        rhs(y, e, p, s, dy)
    if k > 0:
        if HAS_JACOBIAN and slide < 0:
            jacobian(y, e, p, s, jac)
        else:
            _fd_jacobian(tau, y, e, p, s, jac)
        for j in range(k):
            for i in range(DIM):
                acc = 0.0
                for m in range(DIM):
                    acc += jac[i, m] * V[m, j]
                dV[i, j] = acc


@kernel_inline
def _rk4_combine(y, V, h, wy, wV, yout, Vout, k):
    """The RK4 step's end from its four stages wy (4, DIM), wV (4, DIM, k):
    y + h/6 (k1 + 2 (k2 + k3) + k4), and the same for V."""
    h6 = h / 6.0
    for i in range(DIM):
        yout[i] = y[i] + h6 * (wy[0, i] + 2.0 * (wy[1, i] + wy[2, i]) + wy[3, i])
        for j in range(k):
            Vout[i, j] = V[i, j] + h6 * (
                wV[0, i, j] + 2.0 * (wV[1, i, j] + wV[2, i, j]) + wV[3, i, j]
            )


@kernel_inline
def _rk4(tau, y, V, h, e1, e2, e3, p, s, g, plain, yout, Vout, wy, wV, ytmp, Vtmp, jac, k):
    """One classical RK4 step of size h from (y, V) at time tau; e1, e2, e3 are the excitation
    values at the start, middle and end of the step. Writes (yout, Vout); y and yout may not
    alias."""
    hh = 0.5 * h
    _field(tau, y, V, e1, p, s, g, plain, wy[0], wV[0], jac, k)
    for i in range(DIM):
        ytmp[i] = y[i] + hh * wy[0, i]
        for j in range(k):
            Vtmp[i, j] = V[i, j] + hh * wV[0, i, j]
    _field(tau + hh, ytmp, Vtmp, e2, p, s, g, plain, wy[1], wV[1], jac, k)
    for i in range(DIM):
        ytmp[i] = y[i] + hh * wy[1, i]
        for j in range(k):
            Vtmp[i, j] = V[i, j] + hh * wV[1, i, j]
    _field(tau + hh, ytmp, Vtmp, e2, p, s, g, plain, wy[2], wV[2], jac, k)
    for i in range(DIM):
        ytmp[i] = y[i] + h * wy[2, i]
        for j in range(k):
            Vtmp[i, j] = V[i, j] + h * wV[2, i, j]
    _field(tau + h, ytmp, Vtmp, e3, p, s, g, plain, wy[3], wV[3], jac, k)
    _rk4_combine(y, V, h, wy, wV, yout, Vout, k)


@kernel_inline
def _rk4_stage_loop(
    tau, y, V, h, e1, e2, e3, p, s, g, plain, yout, Vout, wy, wV, ytmp, Vtmp, jac, k
):
    """:func:`_rk4` with its four stages as one loop over a single copy of the field (the
    first stage reads a copy of (y, V)): the same operations in the same order, so the same
    numbers to the last bit, in a fraction of numba's compile time. Every RK4 step is inlined
    (the sub-steps' trial at four sites, the regular step at two), and with the stages
    written out each site holds four copies of the model's right-hand side and Jacobian: most
    of the compile time (spur_3dof with 6 exponents: 95 s written out, 29-33 s as a loop). Where
    each is used: see :data:`_step_rk4`."""
    hh = 0.5 * h
    for i in range(DIM):
        ytmp[i] = y[i]
        for j in range(k):
            Vtmp[i, j] = V[i, j]
    for stage in range(4):
        # stage times τ, τ + h/2, τ + h/2, τ + h; each stage's state from the one before
        if stage == 0:
            t_stage = tau
            e = e1
        elif stage == 3:
            t_stage = tau + h
            e = e3
        else:
            t_stage = tau + hh
            e = e2
        _field(t_stage, ytmp, Vtmp, e, p, s, g, plain, wy[stage], wV[stage], jac, k)
        if stage < 3:
            c = h if stage == 2 else hh
            for i in range(DIM):
                ytmp[i] = y[i] + c * wy[stage, i]
                for j in range(k):
                    Vtmp[i, j] = V[i, j] + c * wV[stage, i, j]
    _rk4_combine(y, V, h, wy, wV, yout, Vout, k)


#: states from which the regular step's RK4 is the stage loop too (the sub-steps' trial is the
#: loop for every model)
STAGE_LOOP_DIM = 4
# The regular step, the kernel's hot path. The stage loop compiled 1.4-2.9x faster for the
# models of 4 states or more and ran as fast (spur_3dof, sbg_8dof, sbg_bearings) or faster
# (straight_bevel_7dof); for a 2-state model the written-out stages compile in little time
# and ran 13-20 % faster where the field has a jump surface (the friction example), the same
# for sbg_mesh (benchmarks/README.md, "Compile time: the RK4 stages as one loop").
_step_rk4 = _rk4_stage_loop if DIM >= STAGE_LOOP_DIM else _rk4


@kernel_inline
def _illinois(a, fa, b, fb, c, fc, side, towards_b):
    """One Illinois step of regula falsi: the new point (c, fc) replaces b (``towards_b``, it
    has b's sign) or a, and the end kept twice in a row has its value halved."""
    if towards_b:
        b = c
        fb = fc
        if side == -1:
            fa *= 0.5
        side = -1
    else:
        a = c
        fa = fc
        if side == 1:
            fb *= 0.5
        side = 1
    return a, fa, b, fb, side


@kernel_inline
def _trial(t_start, y, V, c, ew, p, s, g, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k):
    """An RK4 sub-step of size c from (y, V) at t_start into (ynew, Vnew), k tangent vectors:
    the excitation at its middle and end into ew[1], ew[2] (ew[0] holds the start's)."""
    excitation(t_start + 0.5 * c, p, ew[1])
    excitation(t_start + c, p, ew[2])
    _rk4_stage_loop(
        t_start,
        y,
        V,
        c,
        ew[0],
        ew[1],
        ew[2],
        p,
        s,
        g,
        False,
        ynew,
        Vnew,
        wy,
        wV,
        ytmp,
        Vtmp,
        jac,
        k,
    )


@kernel_function
def _trial_call(t_start, y, V, c, ew, p, s, g, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k):
    """:func:`_trial` compiled once, as a function of its own."""
    _trial(t_start, y, V, c, ew, p, s, g, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k)


# The trial of the located sub-steps (four sites in _substeps_body). Inlined, every site is a
# copy of the model's right-hand side and Jacobian (one since the RK4 stages are a loop; four
# before), and for a large model those copies were most of numba's compile time
# (straight_bevel_7dof with four: 245 s inlined, 105 s called); called, the trials are slower
# (sbg_mesh: +17 % a step scalar, +32 % in lockstep; a 38-state chain with events in half its
# steps: +22-44 %). Same operations either way, so the same numbers to the last bit
# (benchmarks/README.md, "Compile time").
_substep_trial = _trial_call if SUBSTEP_CALLS else _trial


@kernel_function
def _crossed(g, s):
    """True if some switching function has left the side recorded in s (a surface the motion
    slides on, s_i = 0, is left through :func:`_side_rates` instead)."""
    for i in range(N_SWITCH):
        if s[i] != 0.0 and (g[i] >= 0.0) != (s[i] > 0.0):
            return True
    return False


@kernel_function
def _surface_gradient(tau, y, p, i, grad, gw):
    """grad[:DIM] = ∂g_i/∂y and grad[DIM] = ∂g_i/∂τ at (tau, y): the model's
    ``switching_gradient`` or central differences of ``switching``. ``gw`` (N_SWITCH_ALLOC,)
    scratch."""
    if HAS_GRADIENT:
        switching_gradient(tau, y, p, i, grad)
        return
    yp = stack_array_1d(DIM)
    for m in range(DIM):
        yp[m] = y[m]
    for m in range(DIM):
        d = FD_STEP * max(1.0, abs(y[m]))
        yp[m] = y[m] + d
        switching(tau, yp, p, gw)
        up = gw[i]
        yp[m] = y[m] - d
        switching(tau, yp, p, gw)
        grad[m] = (up - gw[i]) / (2.0 * d)
        yp[m] = y[m]
    d = FD_STEP * max(1.0, abs(tau))
    switching(tau + d, y, p, gw)
    up = gw[i]
    switching(tau - d, y, p, gw)
    grad[DIM] = (up - gw[i]) / (2.0 * d)


@kernel_function
def _reset_matrix(tau, y, p, i, R):
    """R = ∂R_i/∂y at (tau, y): the model's ``reset_jacobian`` or central differences."""
    if HAS_RESET_JACOBIAN:
        reset_jacobian(tau, y, p, i, R)
        return
    yp = stack_array_1d(DIM)
    rp = stack_array_1d(DIM)
    rm = stack_array_1d(DIM)
    for m in range(DIM):
        yp[m] = y[m]
    for m in range(DIM):
        d = FD_STEP * max(1.0, abs(y[m]))
        yp[m] = y[m] + d
        reset(tau, yp, p, i, rp)
        yp[m] = y[m] - d
        reset(tau, yp, p, i, rm)
        yp[m] = y[m]
        for r in range(DIM):
            R[r, m] = (rp[r] - rm[r]) / (2.0 * d)


@kernel_function
def _event_map(tau, y, V, e, p, s, i, k, gw):
    """Apply the event of jump or reset surface ``i`` at (tau, y) on the surface, excitation
    ``e``: new branch sign, reset state, saltation matrix on the tangent vectors V (DIM, k).

    Where both sides' fields point into a jump surface the motion starts to slide on it
    (s_i = 0, tangent vectors mapped into the surface). Returns OK, or SLIDING when it would
    slide on a second surface at once (not integrated).
    """
    fm = stack_array_1d(DIM)
    fp = stack_array_1d(DIM)
    grad = stack_array_1d(GRAD_LEN)
    _vector_field(tau, y, e, p, s, fm)
    _surface_gradient(tau, y, p, i, grad, gw)
    h_minus = grad[DIM]
    for m in range(DIM):
        h_minus += grad[m] * fm[m]
    kind = SWITCH_KIND[i]
    if kind == JUMP:
        s[i] = -s[i]
        _vector_field(tau, y, e, p, s, fp)
        h_plus = grad[DIM]
        for m in range(DIM):
            h_plus += grad[m] * fp[m]
        if h_plus * h_minus <= 0.0:
            if _sliding_surface(s) >= 0:
                return SLIDING  # already sliding on another surface
            # Filippov sliding: f_s = f⁻ + β (f⁺ − f⁻) keeps ∇g·f_s + ∂g/∂τ = 0
            beta = h_minus / (h_minus - h_plus) if h_minus != h_plus else 0.5
            s[i] = 0.0
            if k > 0 and h_minus != 0.0:
                for j in range(k):
                    c = 0.0
                    for m in range(DIM):
                        c += grad[m] * V[m, j]
                    c *= beta / h_minus
                    for m in range(DIM):
                        V[m, j] += (fp[m] - fm[m]) * c
            return OK
        if k > 0 and h_minus != 0.0:
            for j in range(k):
                c = 0.0
                for m in range(DIM):
                    c += grad[m] * V[m, j]
                c /= h_minus
                for m in range(DIM):
                    V[m, j] += (fp[m] - fm[m]) * c
        return OK
    # reset: y+ = R(y-)
    R = stack_array_2d(DIM, DIM)
    yr = stack_array_1d(DIM)
    w = stack_array_1d(DIM)
    gr = stack_array_1d(GRAD_LEN)
    if k > 0:
        _reset_matrix(tau, y, p, i, R)
    reset(tau, y, p, i, yr)
    for m in range(DIM):
        y[m] = yr[m]
    # branch signs after the jump of the state: surface i from the side the flow leaves into,
    # the others from their values
    switching(tau, y, p, gw)
    for j in range(N_SWITCH):
        if j != i:
            s[j] = 1.0 if gw[j] >= 0.0 else -1.0
    rhs(y, e, p, s, fp)
    _surface_gradient(tau, y, p, i, gr, gw)
    h_plus = gr[DIM]
    for m in range(DIM):
        h_plus += gr[m] * fp[m]
    side = 1.0 if h_plus >= 0.0 else -1.0
    if side != s[i]:
        s[i] = side
        rhs(y, e, p, s, fp)
    if k > 0 and h_minus != 0.0:
        # R_y f-
        for r in range(DIM):
            acc = 0.0
            for m in range(DIM):
                acc += R[r, m] * fm[m]
            w[r] = fp[r] - acc
        for j in range(k):
            c = 0.0
            for m in range(DIM):
                c += grad[m] * V[m, j]
            c /= h_minus
            for r in range(DIM):
                acc = 0.0
                for m in range(DIM):
                    acc += R[r, m] * V[m, j]
                yr[r] = acc + w[r] * c
            for r in range(DIM):
                V[r, j] = yr[r]
    return OK


@kernel_function
def _substeps(y, V, tau0, h, p, s, k, max_switches, info):
    """:func:`_substeps_body` on copies of (y, V, s, info) and scratch of its own on this
    function's stack: the arrays a caller passes may alias each other as far as LLVM knows, its
    own it can keep in registers (1.2× on a step with an event; the same operations, so the
    same numbers to the last bit)."""
    yl = stack_array_1d(DIM)
    Vl = stack_array_2d(DIM, N_TANGENT)
    sl = stack_array_1d(N_SWITCH_ALLOC)
    il = stack_array_1d(2)
    for i in range(DIM):
        yl[i] = y[i]
        for c in range(k):
            Vl[i, c] = V[i, c]
    for i in range(N_SWITCH_ALLOC):
        sl[i] = s[i]
    il[0] = info[0]
    il[1] = info[1]
    events = _substeps_body(
        yl,
        Vl,
        tau0,
        h,
        p,
        sl,
        stack_array_1d(N_SWITCH_ALLOC),
        stack_array_1d(N_SWITCH_ALLOC),
        stack_array_1d(N_SWITCH_ALLOC),
        stack_array_1d(N_SWITCH_ALLOC),
        stack_array_2d(3, N_EXCITATION_ALLOC),
        stack_array_1d(DIM),
        stack_array_2d(DIM, N_TANGENT),
        stack_array_2d(4, DIM),
        stack_array_3d(4, DIM, N_TANGENT),
        stack_array_1d(DIM),
        stack_array_2d(DIM, N_TANGENT),
        stack_array_2d(DIM, DIM),
        k,
        max_switches,
        il,
    )
    for i in range(DIM):
        y[i] = yl[i]
        for c in range(k):
            V[i, c] = Vl[i, c]
    for i in range(N_SWITCH_ALLOC):
        s[i] = sl[i]
    info[0] = il[0]
    info[1] = il[1]
    return events


@kernel_inline
def _substeps_body(
    y,
    V,
    tau0,
    h,
    p,
    s,
    g,
    ge,
    gend,
    crossed,
    ew,
    ynew,
    Vnew,
    wy,
    wV,
    ytmp,
    Vtmp,
    jac,
    k,
    max_switches,
    info,
):
    """Advance (y, V) by h from time tau0 through every switching event on the way.

    Returns the number of events located, -1 if more than ``max_switches`` occur, -2 if the
    motion slides on a jump surface (then ``info`` = (surface index, time)).
    ``ew`` (3, N_EXCITATION_ALLOC) is scratch for excitation values; ``ge``, ``gend`` scratch
    like ``g``; ``crossed`` (N_SWITCH_ALLOC,) scratch.
    """
    off = 0.0
    events = 0
    while True:
        rem = h - off
        t_start = tau0 + off
        excitation(t_start, p, ew[0])
        _substep_trial(t_start, y, V, rem, ew, p, s, g, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k)
        switching(t_start + rem, ynew, p, ge)
        slide = _sliding_surface(s)
        leave = 0  # sliding: -1 / +1 the side the motion leaves into within this sub-step
        if slide >= 0:
            hm, hp = _side_rates(t_start + rem, ynew, ew[2], p, s, slide, ytmp, wy[3])
            if hm <= 0.0:
                leave = -1
            elif hp >= 0.0:
                leave = 1
        if not _crossed(ge, s) and leave == 0:
            for i in range(DIM):
                y[i] = ynew[i]
                for j in range(k):
                    V[i, j] = Vnew[i, j]
            return events
        # Earliest crossing over [0, rem]: Illinois regula falsi on each crossing surface.
        switching(t_start, y, p, g)
        scale = 1.0
        for i in range(DIM):
            scale = max(scale, abs(y[i]))
        gtol = 1e-13 * scale
        for i in range(N_SWITCH):
            gend[i] = ge[i]
            crossed[i] = 1.0 if s[i] != 0.0 and (ge[i] >= 0.0) != (s[i] > 0.0) else 0.0
        theta_min = rem
        i_min = -1
        for i in range(N_SWITCH):
            if crossed[i] == 0.0:
                continue
            a = 0.0
            fa = g[i]
            if (fa >= 0.0) != (s[i] > 0.0):
                fa = s[i] * 1e-300  # start sits on the surface it just crossed
            b = rem
            fb = gend[i]
            side = 0
            c = b
            for _ in range(100):
                c = (fa * b - fb * a) / (fa - fb)
                if not (c > a and c < b):
                    c = 0.5 * (a + b)
                _substep_trial(
                    t_start, y, V, c, ew, p, s, g, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, 0
                )
                switching(t_start + c, ynew, p, ge)
                fc = ge[i]
                if abs(fc) <= gtol or b - a <= 1e-15 * h:
                    break
                a, fa, b, fb, side = _illinois(
                    a, fa, b, fb, c, fc, side, (fc >= 0.0) == (fb >= 0.0)
                )
            if c < theta_min or i_min < 0:
                theta_min = c
                i_min = i
        exiting = False
        if leave != 0:
            # the end of the sliding: the zero of h₋ (leave = −1) or of −h₊ (leave = +1)
            a = 0.0
            b = rem
            hm, hp = _side_rates(t_start, y, ew[0], p, s, slide, ytmp, wy[3])
            fa = max(hm if leave < 0 else -hp, 1e-300)  # > 0: still sliding at the start
            excitation(t_start + rem, p, ew[2])
            hm, hp = _side_rates(t_start + rem, ynew, ew[2], p, s, slide, ytmp, wy[3])
            fb = hm if leave < 0 else -hp
            side = 0
            c = b
            for _ in range(100):
                c = (fa * b - fb * a) / (fa - fb)
                if not (c > a and c < b):
                    c = 0.5 * (a + b)
                _substep_trial(
                    t_start, y, V, c, ew, p, s, g, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, 0
                )
                hm, hp = _side_rates(t_start + c, ynew, ew[2], p, s, slide, ytmp, wy[3])
                fc = hm if leave < 0 else -hp
                if abs(fc) <= gtol or b - a <= 1e-15 * h:
                    break
                a, fa, b, fb, side = _illinois(a, fa, b, fb, c, fc, side, fc <= 0.0)
            if c < theta_min or i_min < 0:
                theta_min = c
                i_min = slide
                exiting = True
        # Land on the earliest surface with the tangent vectors, then apply the event.
        t_event = t_start + theta_min
        _substep_trial(
            t_start, y, V, theta_min, ew, p, s, g, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k
        )
        for i in range(DIM):
            y[i] = ynew[i]
            for j in range(k):
                V[i, j] = Vnew[i, j]
        switching(t_event, y, p, ge)
        if exiting:
            s[i_min] = float(leave)  # the field is continuous there: S = I
        elif not ANY_EVENT_MAP or SWITCH_KIND[i_min] == KINK:
            s[i_min] = -s[i_min]
        else:
            if _event_map(t_event, y, V, ew[2], p, s, i_min, k, gend) != OK:
                info[0] = i_min
                info[1] = t_event
                return -2
        for i in range(N_SWITCH):
            if SWITCH_KIND[i_min] == RESET:
                break  # the reset set every sign from the new state
            # coincident kinks (e.g. backlash b = 0) switch together; other coincident events
            # are applied one by one (the next crossing is found at θ = 0)
            if i != i_min and crossed[i] != 0.0 and SWITCH_KIND[i] == KINK:
                if (ge[i] >= 0.0) != (s[i] > 0.0) or abs(ge[i]) <= gtol:
                    s[i] = -s[i]
        events += 1
        if events > max_switches:
            return -1
        off += theta_min
        if off >= h:
            return events


@kernel_inline
def _step(
    tau,
    y,
    V,
    h,
    e1,
    e2,
    e3,
    p,
    s,
    g,
    ge,
    ynew,
    Vnew,
    wy,
    wV,
    ytmp,
    Vtmp,
    jac,
    k,
    locate,
    plain,
    max_switches,
    info,
):
    """One step of size h from time tau: a trial RK4 step, redone through the events when a
    switching function changed sign. Returns the events located, or a negative code of
    :func:`_substeps`."""
    _step_rk4(tau, y, V, h, e1, e2, e3, p, s, g, plain, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k)
    crossing = False
    if locate:
        switching(tau + h, ynew, p, ge)
        # while sliding, the sub-steps watch for the end of the sliding
        crossing = _crossed(ge, s) or _sliding_surface(s) >= 0
    if crossing:
        return _substeps(y, V, tau, h, p, s, k, max_switches, info)
    for i in range(DIM):
        y[i] = ynew[i]
        for c in range(k):
            V[i, c] = Vnew[i, c]
    return 0


@kernel_inline
def _track_range(gcur, gp1, gp2, gmin, gmax, n_range):
    """Fold the switching values ``gcur`` of one analysed step end into the least and greatest
    values (gmin, gmax), each local extremum refined by the parabola through it and its two
    neighbours (gp2, gp1: the two step ends before; ``n_range`` step ends seen so far)."""
    for i in range(N_SWITCH):
        v = gcur[i]
        if n_range >= 2:
            a = gp2[i]
            b = gp1[i]
            curv = a - 2.0 * b + v
            if curv != 0.0 and ((b <= a and b <= v) or (b >= a and b >= v)):
                vertex = b - (v - a) * (v - a) / (8.0 * curv)
                gmin[i] = min(gmin[i], vertex)
                gmax[i] = max(gmax[i], vertex)
        gmin[i] = min(gmin[i], v)
        gmax[i] = max(gmax[i], v)
        gp2[i] = gp1[i]
        gp1[i] = v


@kernel_inline
def _renormalize(V, k, lsum, analysed, s, y, p, t_surface, rgrad, g):
    """Modified Gram-Schmidt on the k tangent vectors V (DIM, k) at the end of a period; the
    logarithms of the norms are added to lsum (k,) in the analysed periods. Returns OK or
    NONFINITE. ``t_surface`` is the time a sliding surface's gradient is taken at (reseeding)."""
    for c in range(k):
        for c2 in range(c):
            dot = 0.0
            for i in range(DIM):
                dot += V[i, c2] * V[i, c]
            for i in range(DIM):
                V[i, c] -= dot * V[i, c2]
        norm = 0.0
        for i in range(DIM):
            norm += V[i, c] * V[i, c]
        norm = math.sqrt(norm)
        if not math.isfinite(norm):
            return NONFINITE
        if HAS_JUMP and norm < 1e-280:
            # a sliding motion collapsed this direction (rank of V below k): its exponent is
            # −∞; go on with a unit vector orthogonal to the others (and, still sliding, to
            # the surface's normal), or 0 if there is none
            slide = _sliding_surface(s)
            if slide >= 0:
                _surface_gradient(t_surface, y, p, slide, rgrad, g)
            _reseed(V, c, rgrad, slide >= 0)
            if analysed:
                lsum[c] = -np.inf
            continue
        if norm == 0.0:
            return NONFINITE
        for i in range(DIM):
            V[i, c] /= norm
        if analysed:
            lsum[c] += math.log(norm)
    return OK


@njit(cache=True, nogil=True)
def integrate_point(
    y0,
    V0,
    p,
    period,
    periodic,
    steps_per_period,
    transient_periods,
    periods,
    locate,
    max_switches,
    renormalize,
    obs_index,
    max_poincare,
    want_rms,
    want_range,
    hist_stride,
    hist,
    runaway_limit,
    pair,
    u0,
    d0,
):
    """Integrate one parameter point: transient, then the analysed periods.

    Parameters
    ----------
    y0 : (dim,) initial state at τ = 0
    V0 : (DIM, N_TANGENT) initial tangent vectors (N_TANGENT = 0: no variational exponents)
    p : packed model parameters (model's ``pack``)
    period : forcing period T (dimensionless time); Poincaré samples every T
    periodic : excitation is T-periodic (tabulate it once, evaluate it at τ mod T)
    steps_per_period : N, step h = T / N
    transient_periods, periods : periods discarded, then analysed
    locate : locate switching crossings (False: plain fixed-step RK4, for comparison only)
    max_switches : crossings allowed within one step before the point fails
    renormalize : QR-renormalize V every period (False: V evolves freely, e.g. monodromy)
    obs_index : (n_obs_out,) int64 indices of the observables to sample and RMS
    max_poincare : samples kept, from the last analysed periods
    want_rms : accumulate RMS of the selected observables over the analysed periods
    want_range : track the switching range (``switch_range``; NaN without it)
    hist_stride : record the state every hist_stride steps of the analysed periods (0: none)
    hist : (n_hist, dim) output buffer for the history, filled from the first analysed
        period on until full; (n_hist, dim + n_observables): every observable of the model
        after the state components (spectra)
    runaway_limit : |y_i| above this is a failure (status RUNAWAY)
    pair : also integrate the two-trajectory estimate of the largest exponent
    u0 : (dim,) unit vector, direction of the first separation of the second trajectory
    d0 : separation of the two trajectories (Euclidean, in state units)

    Returns
    -------
    status : int (OK, NONFINITE, RUNAWAY, SWITCH_LIMIT, SLIDING)
    y : (dim,) final state, V : (DIM, N_TANGENT) final tangent vectors
    lyapunov : (N_TANGENT,) exponents per unit time (NaN unless status OK)
    poincare : (max_poincare, n_obs_out) samples, NaN-padded; n_poincare : count
    rms : (n_obs_out,)
    n_events : switching events located (of the reference trajectory)
    n_hist : rows written to hist
    periods_done : forcing periods completed
    counts : (2,) int64: events in the analysed periods, events of the second trajectory
    pair_lyapunov : two-trajectory largest exponent per unit time (NaN unless pair and OK)
    info : (2,) float64: surface index and time of a SLIDING stop (else NaN)
    switch_range : (N_SWITCH, 2) least and greatest value of each switching function over the
        analysed periods (at the step ends, each local extremum refined by the parabola
        through it and its two neighbours: error O(h³)); its sign changes along a parameter
        are the grazings (the orbit starts or stops touching the surface). NaN if none.
    """
    n_out = obs_index.shape[0]
    y = y0.copy()
    V = V0.copy()
    poincare = np.full((max_poincare, n_out), np.nan)
    rms = np.zeros(n_out)
    lyap = np.full(N_TANGENT, np.nan)
    table = np.empty((2 * steps_per_period + 1, N_EXCITATION_ALLOC))
    obs = np.empty(N_OBSERVABLES)
    counts = np.zeros(2, np.int64)
    extra = np.full(3, np.nan)  # pair exponent, sliding surface, sliding time
    grange = np.full((N_SWITCH_ALLOC, 2), np.nan)
    out = _periods(
        y,
        V,
        p,
        period,
        periodic,
        steps_per_period,
        transient_periods,
        periods,
        locate,
        max_switches,
        renormalize,
        obs_index,
        want_rms,
        want_range,
        hist_stride,
        hist,
        runaway_limit,
        obs,
        poincare,
        rms,
        lyap,
        table,
        pair,
        u0,
        d0,
        counts,
        extra,
        grange,
    )
    status, n_poincare, n_events, n_hist, per = out
    return (
        status,
        y,
        V,
        lyap,
        poincare,
        n_poincare,
        rms,
        n_events,
        n_hist,
        per,
        counts,
        extra[0],
        extra[1:].copy(),
        grange[:N_SWITCH],
    )


@kernel_function
def _periods(
    y_io,
    V_io,
    p,
    period,
    periodic,
    steps_per_period,
    transient_periods,
    periods,
    locate,
    max_switches,
    renormalize,
    obs_index,
    want_rms,
    want_range,
    hist_stride,
    hist,
    runaway_limit,
    obs,
    poincare,
    rms,
    lyap,
    table,
    pair,
    u0,
    d0,
    counts,
    extra,
    grange,
):
    """The time loop of :func:`integrate_point`.

    The state, the tangent vectors and every work array live on the stack of this function
    (:func:`gearsweep.jit.stack_array_1d`): LLVM then knows that they overlap nothing, keeps
    them in registers and forwards stores to loads, which halves the step time against heap
    arrays passed in as arguments. ``y_io`` and ``V_io`` are copied in and out.
    """
    k = N_TANGENT
    y = stack_array_1d(DIM)
    V = stack_array_2d(DIM, N_TANGENT)
    for i in range(DIM):
        y[i] = y_io[i]
        for c in range(k):
            V[i, c] = V_io[i, c]
    s = stack_array_1d(N_SWITCH_ALLOC)
    g = stack_array_1d(N_SWITCH_ALLOC)
    ge = stack_array_1d(N_SWITCH_ALLOC)
    ynew = stack_array_1d(DIM)
    Vnew = stack_array_2d(DIM, N_TANGENT)
    wy = stack_array_2d(4, DIM)
    wV = stack_array_3d(4, DIM, N_TANGENT)
    ytmp = stack_array_1d(DIM)
    Vtmp = stack_array_2d(DIM, N_TANGENT)
    jac = stack_array_2d(DIM, DIM)
    es = stack_array_2d(3, N_EXCITATION_ALLOC)
    info = stack_array_1d(2)
    lsum = stack_array_1d(N_TANGENT)
    rgrad = stack_array_1d(GRAD_LEN)  # a sliding surface's gradient (reseeding)
    # switching values of the last two analysed step ends (extremum refinement)
    gp1 = stack_array_1d(N_SWITCH_ALLOC)
    gp2 = stack_array_1d(N_SWITCH_ALLOC)
    gcur = stack_array_1d(N_SWITCH_ALLOC)
    gmin = stack_array_1d(N_SWITCH_ALLOC)
    gmax = stack_array_1d(N_SWITCH_ALLOC)
    for i in range(N_SWITCH):
        gmin[i] = np.inf
        gmax[i] = -np.inf
    n_range = 0
    # the second trajectory of the two-trajectory estimate (no tangent vectors: k = 0)
    z = stack_array_1d(DIM)
    sz = stack_array_1d(N_SWITCH_ALLOC)
    for c in range(k):
        lsum[c] = 0.0
    n_out = obs_index.shape[0]
    max_poincare = poincare.shape[0]
    n = steps_per_period
    h = period / n
    if periodic:
        for j in range(2 * n + 1):
            excitation(0.5 * h * j, p, table[j])

    switching(0.0, y, p, g)
    for i in range(N_SWITCH):
        s[i] = 1.0 if g[i] >= 0.0 else -1.0
    pair_sum = 0.0
    if pair:
        for i in range(DIM):
            z[i] = y[i] + d0 * u0[i]
        switching(0.0, z, p, g)
        for i in range(N_SWITCH):
            sz[i] = 1.0 if g[i] >= 0.0 else -1.0

    total = transient_periods + periods
    first_sample = total - min(max_poincare, periods)
    n_poincare = 0
    n_events = 0
    n_events_analysed = 0
    n_events_pair = 0
    n_hist = 0
    status = OK
    plain = not locate
    step_count = 0
    per = 0
    while per < total:
        analysed = per >= transient_periods
        tau_base = 0.0 if periodic else per * period
        for j in range(n):
            tau = tau_base + j * h
            if periodic:
                e1 = table[2 * j]
                e2 = table[2 * j + 1]
                e3 = table[2 * j + 2]
            else:
                excitation(tau, p, es[0])
                excitation(tau_base + (j + 0.5) * h, p, es[1])
                excitation(tau_base + (j + 1) * h, p, es[2])
                e1 = es[0]
                e2 = es[1]
                e3 = es[2]
            ev = _step(
                tau,
                y,
                V,
                h,
                e1,
                e2,
                e3,
                p,
                s,
                g,
                ge,
                ynew,
                Vnew,
                wy,
                wV,
                ytmp,
                Vtmp,
                jac,
                k,
                locate,
                plain,
                max_switches,
                info,
            )
            if ev < 0:
                status = SWITCH_LIMIT if ev == -1 else SLIDING
                break
            n_events += ev
            if analysed:
                n_events_analysed += ev
            if PAIR_KERNEL and pair:
                ev = _step(
                    tau,
                    z,
                    V,
                    h,
                    e1,
                    e2,
                    e3,
                    p,
                    sz,
                    g,
                    ge,
                    ynew,
                    Vnew,
                    wy,
                    wV,
                    ytmp,
                    Vtmp,
                    jac,
                    0,
                    locate,
                    plain,
                    max_switches,
                    info,
                )
                if ev < 0:
                    status = SWITCH_LIMIT if ev == -1 else SLIDING
                    break
                n_events_pair += ev
            if analysed and want_range and N_SWITCH > 0:
                switching(tau + h, y, p, gcur)
                _track_range(gcur, gp1, gp2, gmin, gmax, n_range)
                n_range += 1
            if analysed:
                if want_rms:
                    # e3: the excitation at the end of the step (the step's own values; the
                    # sub-steps of an event use other scratch)
                    observables(tau_base + (j + 1) * h, y, e3, p, obs)
                    for i in range(n_out):
                        rms[i] += obs[obs_index[i]] ** 2
                if hist_stride > 0:
                    step_count += 1
                    if step_count % hist_stride == 0 and n_hist < hist.shape[0]:
                        for i in range(DIM):
                            hist[n_hist, i] = y[i]
                        if hist.shape[1] > DIM:  # the observables too (spectra)
                            observables(tau_base + (j + 1) * h, y, e3, p, obs)
                            for i in range(hist.shape[1] - DIM):
                                hist[n_hist, DIM + i] = obs[i]
                        n_hist += 1
        if status != OK:
            if status == SLIDING:
                extra[1] = info[0]
                extra[2] = info[1] + (per * period if periodic else 0.0)
            break
        # End of a forcing period: checks, Poincaré sample, renormalization.
        for i in range(DIM):
            if not math.isfinite(y[i]):
                status = NONFINITE
            elif abs(y[i]) > runaway_limit:
                status = RUNAWAY
        if status != OK:
            break
        t_end = tau_base + n * h
        if per >= first_sample:
            if periodic:
                observables(t_end, y, table[2 * n], p, obs)
            else:
                observables(t_end, y, es[2], p, obs)  # the last step's end: t_end
            for i in range(n_out):
                poincare[n_poincare, i] = obs[obs_index[i]]
            n_poincare += 1
        if renormalize and k > 0:
            t_surface = t_end if not periodic else 0.0
            status = _renormalize(V, k, lsum, analysed, s, y, p, t_surface, rgrad, g)
            if status != OK:
                break
        if PAIR_KERNEL and pair:
            dist = 0.0
            for i in range(DIM):
                dist += (z[i] - y[i]) ** 2
            dist = math.sqrt(dist)
            if not (dist > 0.0 and math.isfinite(dist)):
                status = NONFINITE
                break
            if analysed:
                pair_sum += math.log(dist / d0)
            for i in range(DIM):
                z[i] = y[i] + (z[i] - y[i]) * (d0 / dist)
            # the renormalized trajectory takes the branches of where it now is
            switching(t_end if not periodic else 0.0, z, p, g)
            for i in range(N_SWITCH):
                sz[i] = 1.0 if g[i] >= 0.0 else -1.0
        per += 1

    for i in range(DIM):
        y_io[i] = y[i]
        for c in range(k):
            V_io[i, c] = V[i, c]
    counts[0] = n_events_analysed
    counts[1] = n_events_pair
    if n_range > 0:
        for i in range(N_SWITCH):
            grange[i, 0] = gmin[i]
            grange[i, 1] = gmax[i]
    if status == OK:
        t_analysed = periods * period
        for c in range(k):
            lyap[c] = lsum[c] / t_analysed
        if pair:
            extra[0] = pair_sum / t_analysed
        if want_rms:
            for i in range(n_out):
                rms[i] = math.sqrt(rms[i] / (periods * n))
        else:
            for i in range(n_out):
                rms[i] = np.nan
    return status, n_poincare, n_events, n_hist, per


# --------------------------------------------------------------------------- ensemble kernel
#
# LANES points in lockstep (Issue 12). Every array of the lanes has the lane as its last axis
# (structure of arrays): the trial RK4 step of all lanes is one loop over the lanes per stage,
# the model's functions called on the lane's column (``Y[:, m]``), so that consecutive lanes
# are consecutive in memory and LLVM turns the loop into SIMD code, the branch signs becoming
# selects. The arithmetic of a lane is the scalar kernel's, operation for operation (the same
# model functions, the same RK4 expressions, no fast-math), so a lane whose steps cross no
# surface gives the scalar kernel's numbers bitwise. A lane whose switching functions changed
# sign over its trial step (or that slides on a surface) is redone by the scalar
# :func:`_substeps` on a copy of its state, then rejoins the block: the same code as the
# scalar kernel, so those lanes agree bitwise too. The per-step analyses (switching range,
# RMS) and the end-of-period work (checks, Poincaré sample, Gram-Schmidt) run per lane through
# the scalar kernel's helpers. A lane that fails keeps its status and state and is skipped
# from then on; the others go on.


@kernel_inline
def _lanes_field(m, Y, V, E, P, S, DY, DV, JAC, k):
    """DY = f(Y), DV = J(Y) V of lane m (the non-sliding field on its branch S[:, m])."""
    rhs(Y[:, m], E[:, m], P[:, m], S[:, m], DY[:, m])
    if k > 0:
        if HAS_JACOBIAN:
            jacobian(Y[:, m], E[:, m], P[:, m], S[:, m], JAC[:, :, m])
        else:
            _fd_jacobian(0.0, Y[:, m], E[:, m], P[:, m], S[:, m], JAC[:, :, m])
        for j in range(k):
            for i in range(DIM):
                acc = 0.0
                for q in range(DIM):
                    acc += JAC[i, q, m] * V[q, j, m]
                DV[i, j, m] = acc


@kernel_inline
def _lanes_rk4(
    Y, V, H, HH, H6, E1, E2, E3, P, S, YN, VN, W0, W1, W2, W3, D0, D1, D2, D3, YT, VT, JAC, k
):
    """The trial RK4 step of every lane: :func:`_rk4` with the lane as the loop of each stage
    (H, HH, H6: h, h/2, h/6 per lane)."""
    for m in range(LANES):
        _lanes_field(m, Y, V, E1, P, S, W0, D0, JAC, k)
        for i in range(DIM):
            YT[i, m] = Y[i, m] + HH[m] * W0[i, m]
            for j in range(k):
                VT[i, j, m] = V[i, j, m] + HH[m] * D0[i, j, m]
    for m in range(LANES):
        _lanes_field(m, YT, VT, E2, P, S, W1, D1, JAC, k)
        for i in range(DIM):
            YT[i, m] = Y[i, m] + HH[m] * W1[i, m]
            for j in range(k):
                VT[i, j, m] = V[i, j, m] + HH[m] * D1[i, j, m]
    for m in range(LANES):
        _lanes_field(m, YT, VT, E2, P, S, W2, D2, JAC, k)
        for i in range(DIM):
            YT[i, m] = Y[i, m] + H[m] * W2[i, m]
            for j in range(k):
                VT[i, j, m] = V[i, j, m] + H[m] * D2[i, j, m]
    for m in range(LANES):
        _lanes_field(m, YT, VT, E3, P, S, W3, D3, JAC, k)
        for i in range(DIM):
            YN[i, m] = Y[i, m] + H6[m] * (W0[i, m] + 2.0 * (W1[i, m] + W2[i, m]) + W3[i, m])
            for j in range(k):
                VN[i, j, m] = V[i, j, m] + H6[m] * (
                    D0[i, j, m] + 2.0 * (D1[i, j, m] + D2[i, j, m]) + D3[i, j, m]
                )


@kernel_inline
def _lane_snapshot(m, n_range, GMIN, GMAX, RMS2, obs_index, grange, rms):
    """Lane m's switching range and its sums of squares of the selected observables into the
    outputs, as the scalar kernel leaves them when the point stops here (the lockstep loops go
    on writing the lane's work arrays afterwards)."""
    if n_range > 0:
        for i in range(N_SWITCH):
            grange[m, i, 0] = GMIN[i, m]
            grange[m, i, 1] = GMAX[i, m]
    for i in range(obs_index.shape[0]):
        rms[m, i] = RMS2[obs_index[i], m]


@njit(cache=True, nogil=True)
def integrate_ensemble(
    Y0,
    V0,
    PR,
    period,
    periodic,
    steps_per_period,
    transient_periods,
    periods,
    max_switches,
    obs_index,
    max_poincare,
    want_rms,
    want_range,
    runaway_limit,
    active,
):
    """Integrate LANES points in lockstep: :func:`integrate_point` for each lane, with the
    switching events located, the tangent vectors renormalized every period, no time history
    and no second trajectory.

    Parameters
    ----------
    Y0 : (LANES, dim) initial states at τ = 0
    V0 : (DIM, N_TANGENT) initial tangent vectors, the same for every lane
    PR : (LANES, n_p) packed model parameters, one row per lane
    period : (LANES,) forcing period of each lane (dimensionless time)
    periodic : the excitation of every lane is periodic with its period
    steps_per_period, transient_periods, periods, max_switches, obs_index, max_poincare,
    want_rms, want_range, runaway_limit : as in :func:`integrate_point` (shared by the lanes)
    active : (LANES,) bool, lanes to integrate (the others fill a partial block; their
        outputs are NaN, status OK, nothing done)

    Returns
    -------
    status (LANES,), y (LANES, dim), V (LANES, DIM, N_TANGENT), lyapunov (LANES, N_TANGENT),
    poincare (LANES, max_poincare, n_obs_out), n_poincare (LANES,), rms (LANES, n_obs_out),
    n_events (LANES,), periods_done (LANES,), counts (LANES, 2), info (LANES, 2),
    switch_range (LANES, N_SWITCH, 2): each as :func:`integrate_point` returns it for the lane.
    """
    n_out = obs_index.shape[0]
    n_p = PR.shape[1]
    PT = np.empty((n_p, LANES))
    for m in range(LANES):
        for i in range(n_p):
            PT[i, m] = PR[m, i]
    status = np.zeros(LANES, np.int64)
    Y = np.empty((DIM, LANES))
    V = np.empty((DIM, N_TANGENT, LANES))
    for m in range(LANES):
        for i in range(DIM):
            Y[i, m] = Y0[m, i]
            for c in range(N_TANGENT):
                V[i, c, m] = V0[i, c]
    poincare = np.full((LANES, max_poincare, n_out), np.nan)
    rms = np.zeros((LANES, n_out))
    lyap = np.full((LANES, N_TANGENT), np.nan)
    n_poincare = np.zeros(LANES, np.int64)
    n_events = np.zeros(LANES, np.int64)
    per_done = np.zeros(LANES, np.int64)
    counts = np.zeros((LANES, 2), np.int64)
    info = np.full((LANES, 2), np.nan)
    grange = np.full((LANES, N_SWITCH_ALLOC, 2), np.nan)
    n = steps_per_period
    table = np.empty((2 * n + 1 if periodic else 1, N_EXCITATION_ALLOC, LANES))
    obs = np.empty(N_OBSERVABLES)
    _ensemble_periods(
        Y,
        V,
        PR,
        PT,
        period,
        periodic,
        n,
        transient_periods,
        periods,
        max_switches,
        obs_index,
        want_rms,
        want_range,
        runaway_limit,
        active,
        table,
        obs,
        status,
        poincare,
        n_poincare,
        rms,
        lyap,
        n_events,
        per_done,
        counts,
        info,
        grange,
    )
    y_out = np.empty((LANES, DIM))
    V_out = np.empty((LANES, DIM, N_TANGENT))
    for m in range(LANES):
        for i in range(DIM):
            y_out[m, i] = Y[i, m]
            for c in range(N_TANGENT):
                V_out[m, i, c] = V[i, c, m]
    return (
        status,
        y_out,
        V_out,
        lyap,
        poincare,
        n_poincare,
        rms,
        n_events,
        per_done,
        counts,
        info,
        grange[:, :N_SWITCH],
    )


@kernel_function
def _ensemble_periods(
    Y_io,
    V_io,
    PR,
    PT,
    period,
    periodic,
    n,
    transient_periods,
    periods,
    max_switches,
    obs_index,
    want_rms,
    want_range,
    runaway_limit,
    active,
    table,
    obs,
    status,
    poincare,
    n_poincare,
    rms,
    lyap,
    n_events,
    per_done,
    counts,
    info_out,
    grange,
):
    """The time loop of :func:`integrate_ensemble` (the lanes' state on the stack, as in
    :func:`_periods`)."""
    k = N_TANGENT
    Y = stack_array_2d(DIM, LANES)
    V = stack_array_3d(DIM, N_TANGENT, LANES)
    for i in range(DIM):
        for m in range(LANES):
            Y[i, m] = Y_io[i, m]
            for c in range(k):
                V[i, c, m] = V_io[i, c, m]
    YN = stack_array_2d(DIM, LANES)
    VN = stack_array_3d(DIM, N_TANGENT, LANES)
    YT = stack_array_2d(DIM, LANES)
    VT = stack_array_3d(DIM, N_TANGENT, LANES)
    W0 = stack_array_2d(DIM, LANES)
    W1 = stack_array_2d(DIM, LANES)
    W2 = stack_array_2d(DIM, LANES)
    W3 = stack_array_2d(DIM, LANES)
    D0 = stack_array_3d(DIM, N_TANGENT, LANES)
    D1 = stack_array_3d(DIM, N_TANGENT, LANES)
    D2 = stack_array_3d(DIM, N_TANGENT, LANES)
    D3 = stack_array_3d(DIM, N_TANGENT, LANES)
    JAC = stack_array_3d(DIM, DIM, LANES)
    S = stack_array_2d(N_SWITCH_ALLOC, LANES)
    ES = stack_array_3d(3, N_EXCITATION_ALLOC, LANES)
    H = stack_array_1d(LANES)
    HH = stack_array_1d(LANES)
    H6 = stack_array_1d(LANES)
    LSUM = stack_array_2d(N_TANGENT, LANES)
    GP1 = stack_array_2d(N_SWITCH_ALLOC, LANES)
    GP2 = stack_array_2d(N_SWITCH_ALLOC, LANES)
    GMIN = stack_array_2d(N_SWITCH_ALLOC, LANES)
    GMAX = stack_array_2d(N_SWITCH_ALLOC, LANES)
    TAU = stack_array_1d(LANES)  # the step's start time per lane
    TEND = stack_array_1d(LANES)  # and its end, as the scalar kernel writes it
    CROSS = stack_array_1d(LANES)  # 0: the trial stands, 1: redo it in sub-steps, 2: idle
    GE = stack_array_2d(N_SWITCH_ALLOC, LANES)
    GC = stack_array_2d(N_SWITCH_ALLOC, LANES)
    OBS = stack_array_2d(N_OBSERVABLES, LANES)
    RMS2 = stack_array_2d(N_OBSERVABLES, LANES)  # sums of squares of every observable
    # one lane's scratch for the scalar code (sub-steps, renormalization)
    y = stack_array_1d(DIM)
    Vl = stack_array_2d(DIM, N_TANGENT)
    s = stack_array_1d(N_SWITCH_ALLOC)
    g = stack_array_1d(N_SWITCH_ALLOC)
    info = stack_array_1d(2)
    lsum = stack_array_1d(N_TANGENT)
    rgrad = stack_array_1d(GRAD_LEN)
    n_out = obs_index.shape[0]
    max_poincare = poincare.shape[1]
    live = stack_array_1d(LANES)  # 1.0 while a lane is integrated
    for m in range(LANES):
        live[m] = 1.0 if active[m] else 0.0
        h = period[m] / n
        H[m] = h
        HH[m] = 0.5 * h
        H6[m] = h / 6.0
        for q in range(N_OBSERVABLES):
            RMS2[q, m] = 0.0
        for c in range(k):
            LSUM[c, m] = 0.0
        for i in range(N_SWITCH):
            GMIN[i, m] = np.inf
            GMAX[i, m] = -np.inf
            GP1[i, m] = 0.0
            GP2[i, m] = 0.0
        if periodic:
            for j in range(2 * n + 1):
                excitation(0.5 * h * j, PR[m], ES[0, :, m])
                for i in range(N_EXCITATION_ALLOC):
                    table[j, i, m] = ES[0, i, m]
        for i in range(DIM):
            y[i] = Y[i, m]
        switching(0.0, y, PR[m], g)
        for i in range(N_SWITCH):
            S[i, m] = 1.0 if g[i] >= 0.0 else -1.0
    for m in range(LANES):
        if not active[m]:  # a filler lane repeats lane 0's point (finite arithmetic)
            for i in range(DIM):
                Y[i, m] = Y[i, 0]
            for i in range(N_SWITCH):
                S[i, m] = S[i, 0]

    total = transient_periods + periods
    first_sample = total - min(max_poincare, periods)
    n_live = 0
    for m in range(LANES):
        if live[m] > 0.0:
            n_live += 1
    n_range = 0  # analysed step ends folded into GMIN, GMAX (the same for every live lane)
    per = 0
    while per < total and n_live > 0:
        analysed = per >= transient_periods
        for j in range(n):
            if periodic:
                E1 = table[2 * j]
                E2 = table[2 * j + 1]
                E3 = table[2 * j + 2]
            else:
                for m in range(LANES):
                    h = H[m]
                    tau_base = per * period[m]
                    excitation(tau_base + j * h, PR[m], ES[0, :, m])
                    excitation(tau_base + (j + 0.5) * h, PR[m], ES[1, :, m])
                    excitation(tau_base + (j + 1) * h, PR[m], ES[2, :, m])
                E1 = ES[0]
                E2 = ES[1]
                E3 = ES[2]
            _lanes_rk4(
                Y,
                V,
                H,
                HH,
                H6,
                E1,
                E2,
                E3,
                PT,
                S,
                YN,
                VN,
                W0,
                W1,
                W2,
                W3,
                D0,
                D1,
                D2,
                D3,
                YT,
                VT,
                JAC,
                k,
            )
            # in lockstep: the switching functions at the trial's end, the lanes that crossed
            for m in range(LANES):
                tau_base = 0.0 if periodic else per * period[m]
                TAU[m] = tau_base + j * H[m]
                TEND[m] = tau_base + (j + 1) * H[m]
                switching(TAU[m] + H[m], YN[:, m], PT[:, m], GE[:, m])
                flag = 0.0
                for i in range(N_SWITCH):
                    sv = S[i, m]
                    if sv != 0.0 and (GE[i, m] >= 0.0) != (sv > 0.0):
                        flag = 1.0
                    if HAS_JUMP and sv == 0.0:  # sliding: the sub-steps watch its end
                        flag = 1.0
                CROSS[m] = flag if live[m] > 0.0 else 2.0
            for i in range(DIM):  # the trial stands where nothing crossed
                for m in range(LANES):
                    if CROSS[m] == 0.0:
                        Y[i, m] = YN[i, m]
                for c in range(k):
                    for m in range(LANES):
                        if CROSS[m] == 0.0:
                            V[i, c, m] = VN[i, c, m]
            for m in range(LANES):  # the others through the scalar sub-steps, one at a time
                if CROSS[m] != 1.0:
                    continue
                for i in range(DIM):
                    y[i] = Y[i, m]
                    for c in range(k):
                        Vl[i, c] = V[i, c, m]
                for i in range(N_SWITCH):
                    s[i] = S[i, m]
                ev = _substeps(y, Vl, TAU[m], H[m], PR[m], s, k, max_switches, info)
                for i in range(DIM):
                    Y[i, m] = y[i]
                    for c in range(k):
                        V[i, c, m] = Vl[i, c]
                for i in range(N_SWITCH):
                    S[i, m] = s[i]
                if ev < 0:
                    status[m] = SWITCH_LIMIT if ev == -1 else SLIDING
                    if ev != -1:
                        info_out[m, 0] = info[0]
                        info_out[m, 1] = info[1] + (per * period[m] if periodic else 0.0)
                    live[m] = 0.0
                    n_live -= 1
                    per_done[m] = per
                    _lane_snapshot(m, n_range, GMIN, GMAX, RMS2, obs_index, grange, rms)
                    continue
                n_events[m] += ev
                if analysed:
                    counts[m, 0] += ev
            if analysed and want_range and N_SWITCH > 0:
                for m in range(LANES):
                    switching(TAU[m] + H[m], Y[:, m], PT[:, m], GC[:, m])
                    _track_range(GC[:, m], GP1[:, m], GP2[:, m], GMIN[:, m], GMAX[:, m], n_range)
            if analysed and want_rms:
                for m in range(LANES):
                    observables(TEND[m], Y[:, m], E3[:, m], PT[:, m], OBS[:, m])
                    for q in range(N_OBSERVABLES):
                        RMS2[q, m] += OBS[q, m] ** 2
            if analysed and want_range:
                n_range += 1
        # End of a forcing period, per lane: checks, Poincaré sample, renormalization.
        for m in range(LANES):
            if live[m] == 0.0:
                continue
            p = PR[m]
            bad = OK
            for i in range(DIM):
                y[i] = Y[i, m]
                if not math.isfinite(y[i]):
                    bad = NONFINITE
                elif abs(y[i]) > runaway_limit:
                    bad = RUNAWAY
            if bad == OK:
                t_end = (0.0 if periodic else per * period[m]) + n * H[m]
                if per >= first_sample:
                    if periodic:
                        observables(t_end, y, table[2 * n, :, m], p, obs)
                    else:
                        observables(t_end, y, ES[2, :, m], p, obs)
                    for i in range(n_out):
                        poincare[m, n_poincare[m], i] = obs[obs_index[i]]
                    n_poincare[m] += 1
                if k > 0:
                    for i in range(DIM):
                        for c in range(k):
                            Vl[i, c] = V[i, c, m]
                    for c in range(k):
                        lsum[c] = LSUM[c, m]
                    for i in range(N_SWITCH):
                        s[i] = S[i, m]
                    t_surface = t_end if not periodic else 0.0
                    bad = _renormalize(Vl, k, lsum, analysed, s, y, p, t_surface, rgrad, g)
                    for i in range(DIM):
                        for c in range(k):
                            V[i, c, m] = Vl[i, c]
                    for c in range(k):
                        LSUM[c, m] = lsum[c]
            if bad != OK:
                status[m] = bad
                live[m] = 0.0
                n_live -= 1
                per_done[m] = per
                _lane_snapshot(m, n_range, GMIN, GMAX, RMS2, obs_index, grange, rms)
        per += 1

    t_analysed_periods = periods
    for m in range(LANES):
        for i in range(DIM):
            Y_io[i, m] = Y[i, m]
            for c in range(k):
                V_io[i, c, m] = V[i, c, m]
        if not active[m]:
            for i in range(DIM):
                Y_io[i, m] = np.nan
            continue
        if live[m] == 0.0:
            continue  # failed: its outputs were kept when it stopped (_lane_snapshot)
        per_done[m] = per
        _lane_snapshot(m, n_range, GMIN, GMAX, RMS2, obs_index, grange, rms)
        t_analysed = t_analysed_periods * period[m]
        for c in range(k):
            lyap[m, c] = LSUM[c, m] / t_analysed
        for i in range(n_out):
            rms[m, i] = math.sqrt(rms[m, i] / (periods * n)) if want_rms else np.nan
