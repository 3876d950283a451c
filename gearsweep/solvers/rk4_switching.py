"""Fixed-step RK4 with located switching crossings, tangent vectors and per-period analysis.

This file is a *template*: :mod:`gearsweep.solvers.codegen` writes a copy of it per model with
the import below pointing at that model's module, so that the model's functions are plain
globals of the compiled kernel and numba's on-disk cache works (DESIGN.md, "Numba cache facts").
Do not import the kernels from here; use :func:`gearsweep.solvers.codegen.kernel_module`.

Scheme (DESIGN.md, "Numerics that decide correctness")
------------------------------------------------------
The forcing period T is divided into N = ``steps_per_period`` steps of h = T/N. Each step is
first tried as one classical RK4 step on the current smooth branch (branch signs ``s``, one per
switching function g_i; see :mod:`gearsweep.models.base`). If some g_i changes sign against
``s_i`` over the trial step, the step is discarded and redone in sub-steps: the earliest
crossing time θ in (0, h) is found by Illinois regula falsi on φ(θ) = g_i(RK4(y, θ)), an RK4
sub-step of size θ lands on the surface, ``s_i`` flips, and the rest of the step continues the
same way. Every RK stage therefore sees one smooth vector field and the scheme keeps order 4
across kinks; a plain fixed step that straddles a kink drops to order 2 (tests show both).

The tangent vectors V (DIM, k) obey V' = J(y) V on the same branch as the state. The vector
fields handled here are continuous across the switching surfaces (backlash dead zone), so the
saltation matrix is the identity and V passes the surface unchanged. At the end of every
forcing period V is re-orthonormalized by modified Gram-Schmidt (QR); the logarithms of the
diagonal of R, accumulated over the analysed periods and divided by the analysed time, give the
leading k Lyapunov exponents (Benettin et al. 1980).

Excitation values at the 2N+1 half-step times of one period are tabulated once when the
excitation is T-periodic, so the regular step evaluates no transcendental function.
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
from gearsweep.solvers._model_stub import (
    DIM,
    N_EXCITATION,
    N_OBSERVABLES,
    N_SWITCH,
    excitation,
    jacobian,
    observables,
    rhs,
    switching,
)

# Number of tangent vectors, a compile-time constant: codegen writes one kernel per value.
N_TANGENT = 1  # substituted by gearsweep.solvers.codegen

# Status codes (gearsweep.solvers.status holds their messages)
OK = 0
NONFINITE = 1
RUNAWAY = 2
SWITCH_LIMIT = 3


@kernel_inline
def _field(y, V, e, p, s, g, plain, dy, dV, jac, k):
    """dy = f(y), dV = J(y) V on branch s; with ``plain`` the branch is taken from y itself."""
    if plain:
        switching(y, p, g)
        for i in range(N_SWITCH):
            s[i] = 1.0 if g[i] >= 0.0 else -1.0
    rhs(y, e, p, s, dy)
    if k > 0:
        jacobian(y, e, p, s, jac)
        for j in range(k):
            for i in range(DIM):
                acc = 0.0
                for m in range(DIM):
                    acc += jac[i, m] * V[m, j]
                dV[i, j] = acc


@kernel_inline
def _rk4(y, V, h, e1, e2, e3, p, s, g, plain, yout, Vout, wy, wV, ytmp, Vtmp, jac, k):
    """One classical RK4 step of size h from (y, V); e1, e2, e3 are the excitation values at
    the start, middle and end of the step. Writes (yout, Vout); y and yout may not alias."""
    _field(y, V, e1, p, s, g, plain, wy[0], wV[0], jac, k)
    hh = 0.5 * h
    for i in range(DIM):
        ytmp[i] = y[i] + hh * wy[0, i]
        for j in range(k):
            Vtmp[i, j] = V[i, j] + hh * wV[0, i, j]
    _field(ytmp, Vtmp, e2, p, s, g, plain, wy[1], wV[1], jac, k)
    for i in range(DIM):
        ytmp[i] = y[i] + hh * wy[1, i]
        for j in range(k):
            Vtmp[i, j] = V[i, j] + hh * wV[1, i, j]
    _field(ytmp, Vtmp, e2, p, s, g, plain, wy[2], wV[2], jac, k)
    for i in range(DIM):
        ytmp[i] = y[i] + h * wy[2, i]
        for j in range(k):
            Vtmp[i, j] = V[i, j] + h * wV[2, i, j]
    _field(ytmp, Vtmp, e3, p, s, g, plain, wy[3], wV[3], jac, k)
    h6 = h / 6.0
    for i in range(DIM):
        yout[i] = y[i] + h6 * (wy[0, i] + 2.0 * (wy[1, i] + wy[2, i]) + wy[3, i])
        for j in range(k):
            Vout[i, j] = V[i, j] + h6 * (
                wV[0, i, j] + 2.0 * (wV[1, i, j] + wV[2, i, j]) + wV[3, i, j]
            )


@kernel_function
def _crossed(g, s):
    """True if some switching function has left the side recorded in s."""
    for i in range(N_SWITCH):
        if (g[i] >= 0.0) != (s[i] > 0.0):
            return True
    return False


@kernel_function
def _substeps(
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
):
    """Advance (y, V) by h from time tau0 through every switching crossing on the way.

    Returns the number of crossings located, or -1 if more than ``max_switches`` occur.
    ``ew`` (3, N_EXCITATION) is scratch for excitation values; ``ge``, ``gend`` scratch like
    ``g``; ``crossed`` (N_SWITCH,) bool scratch.
    """
    off = 0.0
    events = 0
    while True:
        rem = h - off
        excitation(tau0 + off, p, ew[0])
        excitation(tau0 + off + 0.5 * rem, p, ew[1])
        excitation(tau0 + off + rem, p, ew[2])
        _rk4(y, V, rem, ew[0], ew[1], ew[2], p, s, g, False, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k)
        switching(ynew, p, ge)
        if not _crossed(ge, s):
            for i in range(DIM):
                y[i] = ynew[i]
                for j in range(k):
                    V[i, j] = Vnew[i, j]
            return events
        # Earliest crossing over [0, rem]: Illinois regula falsi on each crossing surface.
        switching(y, p, g)
        scale = 1.0
        for i in range(DIM):
            scale = max(scale, abs(y[i]))
        gtol = 1e-13 * scale
        for i in range(N_SWITCH):
            gend[i] = ge[i]
            crossed[i] = 1.0 if (ge[i] >= 0.0) != (s[i] > 0.0) else 0.0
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
                excitation(tau0 + off + 0.5 * c, p, ew[1])
                excitation(tau0 + off + c, p, ew[2])
                _rk4(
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
                    0,
                )
                switching(ynew, p, ge)
                fc = ge[i]
                if abs(fc) <= gtol or b - a <= 1e-15 * h:
                    break
                if (fc >= 0.0) == (fb >= 0.0):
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
            if c < theta_min or i_min < 0:
                theta_min = c
                i_min = i
        # Land on the earliest surface with the tangent vectors, then switch branch.
        excitation(tau0 + off + 0.5 * theta_min, p, ew[1])
        excitation(tau0 + off + theta_min, p, ew[2])
        _rk4(
            y,
            V,
            theta_min,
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
        for i in range(DIM):
            y[i] = ynew[i]
            for j in range(k):
                V[i, j] = Vnew[i, j]
        switching(y, p, ge)
        s[i_min] = -s[i_min]
        for i in range(N_SWITCH):
            # coincident surfaces (e.g. backlash b = 0) switch together
            if i != i_min and crossed[i] != 0.0:
                if (ge[i] >= 0.0) != (s[i] > 0.0) or abs(ge[i]) <= gtol:
                    s[i] = -s[i]
        events += 1
        if events > max_switches:
            return -1
        off += theta_min
        if off >= h:
            return events


@njit(cache=True)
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
    hist_stride,
    hist,
    runaway_limit,
):
    """Integrate one parameter point: transient, then the analysed periods.

    Parameters
    ----------
    y0 : (dim,) initial state at τ = 0
    V0 : (DIM, N_TANGENT) initial tangent vectors (N_TANGENT = 0: no Lyapunov exponents)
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
    hist_stride : record the state every hist_stride steps of the analysed periods (0: none)
    hist : (n_hist, dim) output buffer for the history
    runaway_limit : |y_i| above this is a failure (status RUNAWAY)

    Returns
    -------
    status : int (OK, NONFINITE, RUNAWAY, SWITCH_LIMIT)
    y : (dim,) final state, V : (DIM, N_TANGENT) final tangent vectors
    lyapunov : (N_TANGENT,) exponents per unit dimensionless time (NaN unless status OK)
    poincare : (max_poincare, n_obs_out) samples, NaN-padded; n_poincare : count
    rms : (n_obs_out,)
    n_events : switching crossings located
    n_hist : rows written to hist
    periods_done : forcing periods completed
    """
    n_out = obs_index.shape[0]
    y = y0.copy()
    V = V0.copy()
    poincare = np.full((max_poincare, n_out), np.nan)
    rms = np.zeros(n_out)
    lyap = np.full(N_TANGENT, np.nan)
    table = np.empty((2 * steps_per_period + 1, N_EXCITATION))
    obs = np.empty(N_OBSERVABLES)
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
        hist_stride,
        hist,
        runaway_limit,
        obs,
        poincare,
        rms,
        lyap,
        table,
    )
    status, n_poincare, n_events, n_hist, per = out
    return status, y, V, lyap, poincare, n_poincare, rms, n_events, n_hist, per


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
    hist_stride,
    hist,
    runaway_limit,
    obs,
    poincare,
    rms,
    lyap,
    table,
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
    s = stack_array_1d(N_SWITCH)
    g = stack_array_1d(N_SWITCH)
    ge = stack_array_1d(N_SWITCH)
    gend = stack_array_1d(N_SWITCH)
    crossed = stack_array_1d(N_SWITCH)
    ynew = stack_array_1d(DIM)
    Vnew = stack_array_2d(DIM, N_TANGENT)
    wy = stack_array_2d(4, DIM)
    wV = stack_array_3d(4, DIM, N_TANGENT)
    ytmp = stack_array_1d(DIM)
    Vtmp = stack_array_2d(DIM, N_TANGENT)
    jac = stack_array_2d(DIM, DIM)
    ew = stack_array_2d(3, N_EXCITATION)
    lsum = stack_array_1d(N_TANGENT)
    for c in range(k):
        lsum[c] = 0.0
    n_out = obs_index.shape[0]
    max_poincare = poincare.shape[0]
    n = steps_per_period
    h = period / n
    if periodic:
        for j in range(2 * n + 1):
            excitation(0.5 * h * j, p, table[j])

    switching(y, p, g)
    for i in range(N_SWITCH):
        s[i] = 1.0 if g[i] >= 0.0 else -1.0

    total = transient_periods + periods
    first_sample = total - min(max_poincare, periods)
    n_poincare = 0
    n_events = 0
    n_hist = 0
    status = OK
    plain = not locate
    step_count = 0
    per = 0
    while per < total:
        analysed = per >= transient_periods
        tau_base = 0.0 if periodic else per * period
        for j in range(n):
            if periodic:
                e1 = table[2 * j]
                e2 = table[2 * j + 1]
                e3 = table[2 * j + 2]
            else:
                excitation(tau_base + j * h, p, ew[0])
                excitation(tau_base + (j + 0.5) * h, p, ew[1])
                excitation(tau_base + (j + 1) * h, p, ew[2])
                e1 = ew[0]
                e2 = ew[1]
                e3 = ew[2]
            _rk4(y, V, h, e1, e2, e3, p, s, g, plain, ynew, Vnew, wy, wV, ytmp, Vtmp, jac, k)
            crossing = False
            if locate:
                switching(ynew, p, ge)
                crossing = _crossed(ge, s)
            if crossing:
                ev = _substeps(
                    y,
                    V,
                    tau_base + j * h,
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
                )
                if ev < 0:
                    status = SWITCH_LIMIT
                    break
                n_events += ev
            else:
                for i in range(DIM):
                    y[i] = ynew[i]
                    for c in range(k):
                        V[i, c] = Vnew[i, c]
            if analysed:
                if want_rms:
                    observables(y, p, obs)
                    for i in range(n_out):
                        rms[i] += obs[obs_index[i]] ** 2
                if hist_stride > 0:
                    step_count += 1
                    if step_count % hist_stride == 0 and n_hist < hist.shape[0]:
                        for i in range(DIM):
                            hist[n_hist, i] = y[i]
                        n_hist += 1
        if status != OK:
            break
        # End of a forcing period: checks, Poincaré sample, renormalization.
        for i in range(DIM):
            if not math.isfinite(y[i]):
                status = NONFINITE
            elif abs(y[i]) > runaway_limit:
                status = RUNAWAY
        if status != OK:
            break
        if per >= first_sample:
            observables(y, p, obs)
            for i in range(n_out):
                poincare[n_poincare, i] = obs[obs_index[i]]
            n_poincare += 1
        if renormalize and k > 0:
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
                if not (norm > 0.0 and math.isfinite(norm)):
                    status = NONFINITE
                    break
                for i in range(DIM):
                    V[i, c] /= norm
                if analysed:
                    lsum[c] += math.log(norm)
            if status != OK:
                break
        per += 1

    for i in range(DIM):
        y_io[i] = y[i]
        for c in range(k):
            V_io[i, c] = V[i, c]
    if status == OK:
        t_analysed = periods * period
        for c in range(k):
            lyap[c] = lsum[c] / t_analysed
        if want_rms:
            for i in range(n_out):
                rms[i] = math.sqrt(rms[i] / (periods * n))
        else:
            for i in range(n_out):
                rms[i] = np.nan
    return status, n_poincare, n_events, n_hist, per
