"""Diagnostic only: the C reference scheme written in numba with local scalars.

The same algorithm and floating-point operation order as ``benchmarks/c_reference.c`` (and so
as the gearsweep kernel, bit for bit), for the sbg_mesh model with one tangent vector, but with
the state, the tangent vector, the stage derivatives and the branch signs held in local
variables and tuples instead of work arrays passed between functions. ``benchmarks/variants.py``
times it next to the real kernel to show how much of the gap to C is numba itself and how
much is the array-based model interface. Not used by gearsweep.

Packed parameter vector ``p``: the layout of :func:`gearsweep.models.sbg_mesh.pack` with one
stiffness and one force harmonic (zeta, d3, b, fm, omega, omega_f, 1, 1, 0, a1, phi1, A1, phi1).
"""

import math

import numpy as np
from numba import njit

_kf = njit(cache=True, _nrt=False)
_ki = njit(cache=True, _nrt=False, inline="always")


@_ki
def _exc(tau, p):
    kappa = 1.0
    kappa += p[9] * math.cos(1.0 * p[4] * tau + p[10])
    force = p[3]
    force += p[11] * math.cos(1.0 * p[5] * tau + p[12])
    return kappa, force


@_ki
def _field(y0, y1, v0, v1, ek, ef, zeta, d3, b, s0, s1):
    if s0 > 0.0:
        f = y0 - b
        df = 1.0
    elif s1 < 0.0:
        f = y0 + b
        df = 1.0
    else:
        f = 0.0
        df = 0.0
    dy1 = ef - 2.0 * zeta * d3 * y1 - ek * d3 * f
    j10 = -ek * d3 * df
    j11 = -2.0 * zeta * d3
    return y1, dy1, v1, j10 * v0 + j11 * v1


@_ki
def _rk4(y0, y1, v0, v1, h, k1e, f1e, k2e, f2e, k3e, f3e, zeta, d3, b, s0, s1):
    hh = 0.5 * h
    a0, a1, c0, c1 = _field(y0, y1, v0, v1, k1e, f1e, zeta, d3, b, s0, s1)
    b0, b1, d0, d1 = _field(
        y0 + hh * a0, y1 + hh * a1, v0 + hh * c0, v1 + hh * c1, k2e, f2e, zeta, d3, b, s0, s1
    )
    e0, e1, g0, g1 = _field(
        y0 + hh * b0, y1 + hh * b1, v0 + hh * d0, v1 + hh * d1, k2e, f2e, zeta, d3, b, s0, s1
    )
    q0, q1, r0, r1 = _field(
        y0 + h * e0, y1 + h * e1, v0 + h * g0, v1 + h * g1, k3e, f3e, zeta, d3, b, s0, s1
    )
    h6 = h / 6.0
    return (
        y0 + h6 * (a0 + 2.0 * (b0 + e0) + q0),
        y1 + h6 * (a1 + 2.0 * (b1 + e1) + q1),
        v0 + h6 * (c0 + 2.0 * (d0 + g0) + r0),
        v1 + h6 * (c1 + 2.0 * (d1 + g1) + r1),
    )


@_kf
def _substeps(y, v, s, tau0, h, p):
    zeta = p[0]
    d3 = p[1]
    b = p[2]
    off = 0.0
    events = 0
    while True:
        rem = h - off
        k1e, f1e = _exc(tau0 + off, p)
        k2e, f2e = _exc(tau0 + off + 0.5 * rem, p)
        k3e, f3e = _exc(tau0 + off + rem, p)
        n0, n1, w0, w1 = _rk4(
            y[0], y[1], v[0], v[1], rem, k1e, f1e, k2e, f2e, k3e, f3e, zeta, d3, b, s[0], s[1]
        )
        ge0 = n0 - b
        ge1 = n0 + b
        if (ge0 >= 0.0) == (s[0] > 0.0) and (ge1 >= 0.0) == (s[1] > 0.0):
            y[0] = n0
            y[1] = n1
            v[0] = w0
            v[1] = w1
            return events
        g = (y[0] - b, y[0] + b)
        gend = (ge0, ge1)
        scale = 1.0
        scale = max(scale, abs(y[0]))
        scale = max(scale, abs(y[1]))
        gtol = 1e-13 * scale
        cr0 = (ge0 >= 0.0) != (s[0] > 0.0)
        cr1 = (ge1 >= 0.0) != (s[1] > 0.0)
        theta_min = rem
        i_min = -1
        for i in range(2):
            if not (cr0 if i == 0 else cr1):
                continue
            a = 0.0
            fa = g[i]
            if (fa >= 0.0) != (s[i] > 0.0):
                fa = s[i] * 1e-300
            bb = rem
            fb = gend[i]
            side = 0
            c = bb
            for _ in range(100):
                c = (fa * bb - fb * a) / (fa - fb)
                if not (c > a and c < bb):
                    c = 0.5 * (a + bb)
                k2e, f2e = _exc(tau0 + off + 0.5 * c, p)
                k3e, f3e = _exc(tau0 + off + c, p)
                n0, n1, w0, w1 = _rk4(
                    y[0], y[1], v[0], v[1], c, k1e, f1e, k2e, f2e, k3e, f3e, zeta, d3, b, s[0], s[1]
                )
                fc = n0 - b if i == 0 else n0 + b
                if abs(fc) <= gtol or bb - a <= 1e-15 * h:
                    break
                if (fc >= 0.0) == (fb >= 0.0):
                    bb = c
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
        k2e, f2e = _exc(tau0 + off + 0.5 * theta_min, p)
        k3e, f3e = _exc(tau0 + off + theta_min, p)
        n0, n1, w0, w1 = _rk4(
            y[0], y[1], v[0], v[1], theta_min, k1e, f1e, k2e, f2e, k3e, f3e, zeta, d3, b, s[0], s[1]
        )
        y[0] = n0
        y[1] = n1
        v[0] = w0
        v[1] = w1
        ge = (y[0] - b, y[0] + b)
        s[i_min] = -s[i_min]
        for i in range(2):
            if i != i_min and (cr0 if i == 0 else cr1):
                if (ge[i] >= 0.0) != (s[i] > 0.0) or abs(ge[i]) <= gtol:
                    s[i] = -s[i]
        events += 1
        if events > 64:
            return -1
        off += theta_min
        if off >= h:
            return events


@_kf
def _periods(y, v, s, p, n, transient, periods, table, poincare, out):
    zeta = p[0]
    d3 = p[1]
    b = p[2]
    period = 2.0 * math.pi / p[4]
    h = period / n
    for j in range(2 * n + 1):
        kk, ff = _exc(0.5 * h * j, p)
        table[j, 0] = kk
        table[j, 1] = ff
    s[0] = 1.0 if y[0] - b >= 0.0 else -1.0
    s[1] = 1.0 if y[0] + b >= 0.0 else -1.0
    y0 = y[0]
    y1 = y[1]
    v0 = v[0]
    v1 = v[1]
    s0 = s[0]
    s1 = s[1]
    total = transient + periods
    first_sample = total - min(poincare.shape[0], periods)
    r0 = 0.0
    r1 = 0.0
    lsum = 0.0
    n_events = 0
    n_poincare = 0
    status = 0
    per = 0
    while per < total:
        analysed = per >= transient
        for j in range(n):
            n0, n1, w0, w1 = _rk4(
                y0,
                y1,
                v0,
                v1,
                h,
                table[2 * j, 0],
                table[2 * j, 1],
                table[2 * j + 1, 0],
                table[2 * j + 1, 1],
                table[2 * j + 2, 0],
                table[2 * j + 2, 1],
                zeta,
                d3,
                b,
                s0,
                s1,
            )
            if (n0 - b >= 0.0) != (s0 > 0.0) or (n0 + b >= 0.0) != (s1 > 0.0):
                y[0] = y0
                y[1] = y1
                v[0] = v0
                v[1] = v1
                s[0] = s0
                s[1] = s1
                ev = _substeps(y, v, s, j * h, h, p)
                if ev < 0:
                    status = 3
                    break
                n_events += ev
                y0 = y[0]
                y1 = y[1]
                v0 = v[0]
                v1 = v[1]
                s0 = s[0]
                s1 = s[1]
            else:
                y0 = n0
                y1 = n1
                v0 = w0
                v1 = w1
            if analysed:
                r0 += y0 * y0
                r1 += y1 * y1
        if status != 0:
            break
        if not (math.isfinite(y0) and math.isfinite(y1)):
            status = 1
            break
        if abs(y0) > 1e8 or abs(y1) > 1e8:
            status = 2
            break
        if per >= first_sample:
            poincare[n_poincare, 0] = y0
            poincare[n_poincare, 1] = y1
            n_poincare += 1
        norm = 0.0
        norm += v0 * v0
        norm += v1 * v1
        norm = math.sqrt(norm)
        v0 /= norm
        v1 /= norm
        if analysed:
            lsum += math.log(norm)
        per += 1
    y[0] = y0
    y[1] = y1
    v[0] = v0
    v[1] = v1
    out[0] = lsum / (periods * period)
    out[1] = math.sqrt(r0 / (periods * n))
    out[2] = math.sqrt(r1 / (periods * n))
    out[3] = n_events
    out[4] = status
    return n_poincare


@njit(cache=True)
def integrate_point(y0, v0, p, n, transient, periods):
    """(final y, final v, [lle, rms_lambda, rms_lambda_dot, crossings, status], poincare)."""
    y = y0.copy()
    v = v0.copy()
    s = np.empty(2)
    table = np.empty((2 * n + 1, 2))
    poincare = np.full((200, 2), np.nan)
    out = np.zeros(5)
    n_poincare = _periods(y, v, s, p, n, transient, periods, table, poincare, out)
    return y, v, out, poincare[:n_poincare]
