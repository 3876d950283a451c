"""Spiral bevel gear pair on four rolling bearings with Hertz ball contacts (seed 003),
resolved as in MODELS.md §4.5 (derivation and choices: docs/models/sbg_bearings.md).

Coordinates (19 DOF, 38 states): the gears' translations X1 Y1 Z1 and X2 Y2 Z2, the relative
rotation at the mean point u = r_m1 θ1 − r_m2 θ2 (the rigid rotation decouples, MODELS.md §4.1)
and the translations of the four bearing (inner-ring + shaft-end) masses b11, b12 (pinion
shaft) and b21, b22 (gear shaft). Global frame: Y along the pinion axis, X along the gear axis
(90° shafts), Z tangential at the mesh point and vertical (gravity along −Z).

Dimensionless: lengths / b_m (the half backlash), τ = ω_n t, ω_n² = k_m / m_e with k_m the
mean mesh stiffness and 1/m_e = r_m1²/I1 + r_m2²/I2; masses / m_e, stiffnesses / k_m, damping
coefficients / √(k_m m_e), forces / (k_m b_m):

    M q'' + C q' + K q = −F_n ∇X + B(q, τ) + F0,
    x_ml = ∇X · q − ē(τ),   F_n = k̄(τ) f(x_ml) + 2 ζ (∇X · q' − ē'(τ))

with ∇X = ∂X_ml/∂q = (−c_x, −c_y, c_z, c_x, c_y, −c_z, c_z, 0, …) the seed's mesh-line
direction (c_x, c_y, c_z) = (sin αn cos δ1 − cos αn sin βm sin δ1, sin αn sin δ1 + cos αn sin βm
cos δ1, cos αn cos βm) (MODELS.md §4.5 item 1: cos βm for the seed's cos δ1, so that |c| = 1;
``direction_cosines: seed_literal`` keeps cos δ1), f the backlash dead zone of half-width b,
k̄(τ) = k_h(t)/k_m the mesh stiffness of the potential-energy method (a sampled table over one
mesh period, Fourier-fitted), ē the static transmission error. K and C are the shaft springs
K_a (2 X1 − X_b11 − X_b12) of the seed and the housing springs and dampers of the bearings; u
has mass 1 (m_e) and the drive f1m = F_t / (k_m b_m), F_t = T_p / r_m1 (MODELS.md §4.4). B is
the Hertz force of the balls on each bearing mass in its own frame (r1, r2, a): pinion bearings
(X, Z, Y), gear bearings (Y, Z, X); ball i at θ_i = θ_c(τ) + 2π(i − 1)/N_b, θ_c = ω_c τ,
δ_i = (x_r1 cos θ_i + x_r2 sin θ_i) cos α0 + s_a x_a sin α0 − γ_r, force −Σ κ_H δ_i^1.5 H(δ_i)
(cos α0 cos θ_i, cos α0 sin θ_i, s_a sin α0) (MODELS.md §4.5 item 3; s_a = +1 for b11 and b21,
−1 for b12 and b22: a face-to-face pair holds the shaft both ways). F0 holds the drive and
gravity (−m_b ḡ on the bearings' Z, the seed's −m_b g; ``gravity: all`` also on the gears).

Switching functions: g0 = x_ml − b, g1 = x_ml + b (the two flanks, kinks; they move with τ
through ē). The Hertz contacts are C¹ (MODELS.md §4.7) and are not located: the step count
is chosen by a convergence test of the LLE (docs/models/sbg_bearings.md).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from gearsweep.bearings.kernel import hertz_bearing_force
from gearsweep.jit import kernel_function, kernel_inline, stack_array_1d, stack_array_2d
from gearsweep.models.base import (
    CHOICE,
    HARMONICS,
    TABLE,
    Model,
    Parameter,
    PhysicalInputs,
    physical_input,
)
from gearsweep.models.base import table_harmonics as fit_table
from gearsweep.models.terms import dead_zone

SEED = "seed 003 (spiral bevel gears on rolling bearings)"
DOC = "MODELS.md §4.5 item 5 (documented default; the seed gives no value)"

N_DOF = 19
_DIM = 2 * N_DOF
GEAR_DOFS = ("X1", "Y1", "Z1", "X2", "Y2", "Z2", "u")
BEARINGS = ("b11", "b12", "b21", "b22")
DOF_NAMES = GEAR_DOFS + tuple(f"{ax}_{b}" for b in BEARINGS for ax in ("X", "Y", "Z"))
_U = 6
_X2 = 3
#: first coordinate of each bearing mass
_B0 = (7, 10, 13, 16)
#: (r1, r2, axial) offsets within a bearing's (X, Y, Z): pinion shaft (X, Z, Y), gear (Y, Z, X)
_FRAME = ((0, 2, 1), (1, 2, 0))
MAX_HARMONICS = 64

# Layout of the packed vector p: header, then the arrays.
(
    _OMEGA,
    _ZETA,
    _B,
    _NK,
    _NE,
    _ACC_UNIT,
    _FORCE_UNIT,
    _CAGE1,
    _CAGE2,
) = range(9)
_HEAD = 9
# per bearing (4): n_balls, κ_H, γ_r, cos α0, sin α0, s_a, cos 2π/N_b, sin 2π/N_b
_BR = _HEAD
_BR_LEN = 8
_GRAD = _BR + 4 * _BR_LEN  # ∇X (19)
_MINV = _GRAD + N_DOF  # 1 / m_i (19)
_F0 = _MINV + N_DOF  # constant generalized forces / m_i (19)
#: −M⁻¹ [K C] by rows: per row _SP_W columns (as floats) then their _SP_W values (zero-padded)
_SP = _F0 + N_DOF
_SP_W = 8
_KH = (
    _SP + N_DOF * 2 * _SP_W
)  # stiffness harmonics: (α_r, β_r) with k̄ = 1 + Σ α_r cos rx − β_r sin rx
_EH = _KH + 2 * MAX_HARMONICS  # error harmonics, the same form
_P_LEN = _EH + 2 * MAX_HARMONICS


# ----------------------------------------------------------------------------- numba functions


@kernel_inline
def _series(p, j, n, c1, s1):
    """(Σ_r α_r cos r x − β_r sin r x, Σ_r r (−α_r sin r x − β_r cos r x)) over the n pairs
    (α_r, β_r) at p[j:], from c1 = cos x, s1 = sin x by the angle-addition recurrence."""
    total = 0.0
    slope = 0.0
    c, s = c1, s1
    for r in range(1, n + 1):
        a = p[j + 2 * r - 2]
        b = p[j + 2 * r - 1]
        total += a * c - b * s
        slope -= r * (a * s + b * c)
        c, s = c * c1 - s * s1, s * c1 + c * s1
    return total, slope


@kernel_inline
def excitation(tau, p, e):
    """e[0] = k̄(τ), e[1] = ē(τ), e[2] = ē'(τ), e[3:5] = (cos, sin) of the pinion-shaft cage
    angle ω_c1 τ, e[5:7] = the gear shaft's."""
    w = p[_OMEGA]
    x = w * tau
    c1 = math.cos(x)
    s1 = math.sin(x)
    k, _ = _series(p, _KH, int(p[_NK]), c1, s1)
    err, derr = _series(p, _EH, int(p[_NE]), c1, s1)
    e[0] = 1.0 + k
    e[1] = err
    e[2] = w * derr
    a1 = p[_CAGE1] * tau
    a2 = p[_CAGE2] * tau
    e[3] = math.cos(a1)
    e[4] = math.sin(a1)
    e[5] = math.cos(a2)
    e[6] = math.sin(a2)


@kernel_inline
def _mesh(y, e, p):
    """(x_ml, x_ml') of the state y at the excitation e."""
    x = -e[1]
    v = -e[2]
    for i in range(_U + 1):
        gi = p[_GRAD + i]
        x += gi * y[i]
        v += gi * y[N_DOF + i]
    return x, v


@kernel_inline
def _linear(y, p, i):
    """Row i of A y (the shafts and housings), from its nonzero entries."""
    acc = 0.0
    row = _SP + i * 2 * _SP_W
    for j in range(_SP_W):
        acc += p[row + _SP_W + j] * y[int(p[row + j])]
    return acc


@kernel_inline
def _bearing_frame(k, e):
    """(i_r1, i_r2, i_a, cos θ_c, sin θ_c): the coordinates of bearing k in its own frame and
    the cage angle of its shaft."""
    q = _B0[k]
    if k < 2:
        return q, q + 2, q + 1, e[3], e[4]
    return q + 1, q + 2, q, e[5], e[6]


@kernel_function
def _bearings(y, e, p, dy, jac, want_jac):
    """Adds the Hertz accelerations of the four bearing masses to dy[19:] and, with
    ``want_jac``, their derivatives to jac[19:, :19]."""
    out = stack_array_1d(12)
    for k in range(4):
        i1, i2, ia, c0, s0 = _bearing_frame(k, e)
        base = _BR + k * _BR_LEN
        hertz_bearing_force(
            y[i1],
            y[i2],
            y[ia],
            0.0,
            0.0,
            0.0,
            c0,
            s0,
            int(p[base]),
            p[base + 6],
            p[base + 7],
            p[base + 1],
            p[base + 2],
            p[base + 3],
            p[base + 4],
            p[base + 5],
            out,
        )
        dy[N_DOF + i1] += p[_MINV + i1] * out[0]
        dy[N_DOF + i2] += p[_MINV + i2] * out[1]
        dy[N_DOF + ia] += p[_MINV + ia] * out[2]
        if want_jac:
            for a in range(3):
                r = i1 if a == 0 else (i2 if a == 1 else ia)
                mi = p[_MINV + r]
                jac[N_DOF + r, i1] += mi * out[3 + 3 * a]
                jac[N_DOF + r, i2] += mi * out[4 + 3 * a]
                jac[N_DOF + r, ia] += mi * out[5 + 3 * a]


@kernel_function
def _rhs(y, e, p, s, dy):
    x, v = _mesh(y, e, p)
    fb, _ = dead_zone(x, p[_B], s[0], s[1])
    force = e[0] * fb + 2.0 * p[_ZETA] * v
    for i in range(N_DOF):
        dy[i] = y[N_DOF + i]
        dy[N_DOF + i] = p[_F0 + i] - p[_MINV + i] * force * p[_GRAD + i] + _linear(y, p, i)
    # no Jacobian wanted: a placeholder (dy may be a strided lane of the ensemble kernel,
    # which has no reshape)
    _bearings(y, e, p, dy, stack_array_2d(1, _DIM), False)


@kernel_inline
def rhs(y, e, p, s, dy):
    """Linear springs and dampers (the sparse matrix A), the mesh force along ∇X, the Hertz
    forces on the bearing masses, drive and gravity."""
    _rhs(y, e, p, s, dy)


@kernel_function
def _jacobian(y, e, p, s, jac):
    x, _ = _mesh(y, e, p)
    _, dfb = dead_zone(x, p[_B], s[0], s[1])
    kf = e[0] * dfb
    z2 = 2.0 * p[_ZETA]
    jac[:, :] = 0.0
    for i in range(N_DOF):
        jac[i, N_DOF + i] = 1.0
        row = _SP + i * 2 * _SP_W
        for j in range(_SP_W):
            jac[N_DOF + i, int(p[row + j])] += p[row + _SP_W + j]
    for i in range(_U + 1):
        ci = p[_MINV + i] * p[_GRAD + i]
        for j in range(_U + 1):
            gj = p[_GRAD + j]
            jac[N_DOF + i, j] -= ci * kf * gj
            jac[N_DOF + i, N_DOF + j] -= ci * z2 * gj
    work = stack_array_1d(_DIM)
    _bearings(y, e, p, work, jac, True)


@kernel_inline
def jacobian(y, e, p, s, jac):
    """d rhs / d y on branch s."""
    _jacobian(y, e, p, s, jac)


@kernel_inline
def _error(tau, p):
    w = p[_OMEGA]
    err, _ = _series(p, _EH, int(p[_NE]), math.cos(w * tau), math.sin(w * tau))
    return err


@kernel_inline
def switching(tau, y, p, g):
    """g0 = x_ml − b, g1 = x_ml + b (drive and back flank), x_ml = ∇X · q − ē(τ)."""
    x = -_error(tau, p)
    for i in range(_U + 1):
        x += p[_GRAD + i] * y[i]
    g[0] = x - p[_B]
    g[1] = x + p[_B]


@kernel_function
def _observables(tau, y, e, p, out):
    x, v = _mesh(y, e, p)
    b = p[_B]
    fb = x - b if x > b else (x + b if x < -b else 0.0)
    force = e[0] * fb + 2.0 * p[_ZETA] * v
    out[0] = x
    out[1] = v
    out[2] = force
    acc = p[_F0 + _X2] - p[_MINV + _X2] * force * p[_GRAD + _X2] + _linear(y, p, _X2)
    a = acc * p[_ACC_UNIT]
    out[3] = a
    out[4] = math.copysign(math.sqrt(abs(a)), a)
    dy = stack_array_1d(_DIM)
    for i in range(_DIM):
        dy[i] = 0.0
    _bearings(y, e, p, dy, dy.reshape((1, _DIM)), False)
    # back from accelerations to forces: × m_i, and to newtons
    b11 = _B0[0]
    b21 = _B0[2]
    fx = dy[N_DOF + b11] / p[_MINV + b11]
    fz = dy[N_DOF + b11 + 2] / p[_MINV + b11 + 2]
    out[5] = math.sqrt(fx * fx + fz * fz) * p[_FORCE_UNIT]
    fy = dy[N_DOF + b21 + 1] / p[_MINV + b21 + 1]
    fz = dy[N_DOF + b21 + 2] / p[_MINV + b21 + 2]
    out[6] = math.sqrt(fy * fy + fz * fz) * p[_FORCE_UNIT]


@kernel_inline
def observables(tau, y, e, p, out):
    """x_ml, x_ml', F̄_n, the driven gear's X acceleration [m/s²] and its signed square root
    (whose RMS² is the mean |a|), the radial Hertz force of b11 and b21 [N]."""
    _observables(tau, y, e, p, out)


# ------------------------------------------------------------------------------ Python side


def direction_cosines(params: dict) -> np.ndarray:
    """(c_x, c_y, c_z) of the mesh line (MODELS.md §4.2; §4.5 item 1: c_z = cos αn cos βm, or
    the seed's cos αn cos δ1 with ``direction_cosines: seed_literal``)."""
    a = math.radians(float(params["pressure_angle_deg"]))
    b = math.radians(float(params["spiral_angle_deg"]))
    d = math.radians(float(params["pitch_angle_deg"]))
    cz = math.cos(a) * (
        math.cos(d) if params["direction_cosines"] == "seed_literal" else math.cos(b)
    )
    return np.array(
        [
            math.sin(a) * math.cos(d) - math.cos(a) * math.sin(b) * math.sin(d),
            math.sin(a) * math.sin(d) + math.cos(a) * math.sin(b) * math.cos(d),
            cz,
        ]
    )


def mesh_gradient(params: dict) -> np.ndarray:
    """∇X = ∂X_ml/∂q (19,): (−c_x, −c_y, c_z, c_x, c_y, −c_z, c_z, 0 × 12)."""
    cx, cy, cz = direction_cosines(params)
    g = np.zeros(N_DOF)
    g[:7] = (-cx, -cy, cz, cx, cy, -cz, cz)
    return g


def masses(params: dict) -> np.ndarray:
    """Diagonal of M (19,), in units of m_e."""
    m1, m2 = float(params["mass_pinion"]), float(params["mass_gear"])
    mb1, mb2 = float(params["mass_bearing_pinion"]), float(params["mass_bearing_gear"])
    return np.array([m1] * 3 + [m2] * 3 + [1.0] + [mb1] * 6 + [mb2] * 6)


def _springs(k_pinion: float, k_gear: float, k_housing: float) -> np.ndarray:
    """(19, 19) matrix of the shaft springs (gear i to each of its bearings, per direction) and
    the housing springs (each bearing mass to ground)."""
    K = np.zeros((N_DOF, N_DOF))
    for gear, k, bearings in ((0, k_pinion, (0, 1)), (3, k_gear, (2, 3))):
        for ax in range(3):
            gi = gear + ax
            for b in bearings:
                bi = _B0[b] + ax
                K[gi, gi] += k
                K[bi, bi] += k
                K[gi, bi] -= k
                K[bi, gi] -= k
    for b in range(4):
        for ax in range(3):
            K[_B0[b] + ax, _B0[b] + ax] += k_housing
    return K


def linear_matrices(params: dict) -> tuple[np.ndarray, np.ndarray]:
    """(K, C) (19, 19) of the shafts and housings, dimensionless (the seed's K_a (2 X1 − X_b11
    − X_b12), K_a (X_b11 − X1) + K_b11 X_b11 and their dampers)."""
    K = _springs(
        float(params["shaft_stiffness_pinion"]),
        float(params["shaft_stiffness_gear"]),
        float(params["housing_stiffness"]),
    )
    C = _springs(
        float(params["shaft_damping_pinion"]),
        float(params["shaft_damping_gear"]),
        float(params["housing_damping"]),
    )
    return K, C


def bearing_rows(params: dict) -> list[tuple[float, float, float, float, float, float]]:
    """Per bearing (b11, b12, b21, b22): (N_b, κ_H, γ_r, cos α0, sin α0, s_a)."""
    rows = []
    for k in range(4):
        side = "pinion" if k < 2 else "gear"
        alpha = math.radians(float(params[f"contact_angle_{side}_deg"]))
        rows.append(
            (
                float(round(float(params[f"balls_{side}"]))),
                float(params[f"hertz_{side}"]),
                float(params[f"clearance_{side}"]),
                math.cos(alpha),
                math.sin(alpha),
                1.0 if k % 2 == 0 else -1.0,
            )
        )
    return rows


def cage_speeds(params: dict) -> tuple[float, float]:
    """(ω_c1, ω_c2): cage speeds of the pinion and gear shaft bearings per unit τ; the shafts
    turn at ω / z_i (one mesh period per tooth), ω_c = ω_s × cage ratio (MODELS.md §4.5 item 3)."""
    w = float(params["omega"])
    return (
        w / float(params["teeth_pinion"]) * float(params["cage_ratio_pinion"]),
        w / float(params["teeth_gear"]) * float(params["cage_ratio_gear"]),
    )


def stiffness_terms(params: dict) -> list[list[float]]:
    """[[a_r, φ_r]] of k̄(τ) = 1 + Σ a_r cos(r ω τ + φ_r): the Fourier fit of the table (its
    mean taken as the unit k_m), or ``stiffness_harmonics`` without a table."""
    table = params.get("stiffness_table")
    if table is None:
        return [list(h) for h in params["stiffness_harmonics"]]
    mean, harmonics = fit_table(table, int(params["table_harmonics"]))
    return [[a / mean, phi] for a, phi in harmonics]


def _alpha_beta(harmonics) -> list[float]:
    """a cos(r x + φ) = α cos r x − β sin r x with α = a cos φ, β = a sin φ."""
    out = []
    for a, phi in harmonics:
        out += [float(a) * math.cos(float(phi)), float(a) * math.sin(float(phi))]
    return out


def constant_forces(params: dict) -> np.ndarray:
    """F0 (19,): the drive f1m on u and gravity −m ḡ on the Z of the bearings (and the gears
    with ``gravity: all``)."""
    f = np.zeros(N_DOF)
    f[_U] = float(params["force"])
    g = float(params["gravity"])
    m = masses(params)
    mode = params["gravity_on"]
    if mode != "none":
        for b in range(4):
            f[_B0[b] + 2] -= m[_B0[b] + 2] * g
        if mode == "all":
            f[2] -= m[2] * g
            f[5] -= m[5] * g
    return f


def pack(params: dict) -> np.ndarray:
    """Flat float64 parameter vector for the numba functions (layout at the top of the file)."""
    kh = stiffness_terms(params)
    eh = params["error_harmonics"]
    m = masses(params)
    K, C = linear_matrices(params)
    A = -np.hstack([K, C]) / m[:, None]
    c1, c2 = cage_speeds(params)
    p = np.zeros(_P_LEN)
    p[:_HEAD] = [
        float(params["omega"]),
        float(params["zeta"]),
        float(params["backlash"]),
        len(kh),
        len(eh),
        float(params["acceleration_unit"]),
        float(params["force_unit"]),
        c1,
        c2,
    ]
    rows = [
        (*row, math.cos(2.0 * math.pi / row[0]), math.sin(2.0 * math.pi / row[0]))
        for row in bearing_rows(params)
    ]
    p[_BR : _BR + 4 * _BR_LEN] = np.ravel(rows)
    p[_GRAD : _GRAD + N_DOF] = mesh_gradient(params)
    p[_MINV : _MINV + N_DOF] = 1.0 / m
    p[_F0 : _F0 + N_DOF] = constant_forces(params) / m
    for i in range(N_DOF):
        cols = np.flatnonzero(A[i])
        if len(cols) > _SP_W:  # pragma: no cover - the springs give at most 6
            raise ValueError(f"row {i} of A has {len(cols)} entries, more than {_SP_W}")
        row = _SP + i * 2 * _SP_W
        p[row : row + len(cols)] = cols
        p[row + _SP_W : row + _SP_W + len(cols)] = A[i, cols]
    p[_KH : _KH + 2 * len(kh)] = _alpha_beta(kh)
    p[_EH : _EH + 2 * len(eh)] = _alpha_beta(eh)
    return p


def _cross_check(params: dict) -> str | None:
    n = len(stiffness_terms(params))
    if n > MAX_HARMONICS or len(params["error_harmonics"]) > MAX_HARMONICS:
        return f"at most {MAX_HARMONICS} stiffness and error harmonics (got {n})"
    for side in ("pinion", "gear"):
        nb = float(params[f"balls_{side}"])
        if nb != round(nb) or nb < 3:
            return f"`balls_{side}` must be a whole number of at least 3, got {nb:g}"
    return None


def period(params: dict) -> float:
    """The mesh period 2π/ω (the Poincaré interval; the cage angles do not repeat with it)."""
    return 2.0 * math.pi / float(params["omega"])


# --------------------------------------------------------- statics and linearized frequencies


def hertz_force(
    params: dict, q: np.ndarray, angles: tuple[float, float] = (0.0, 0.0), leak: float = 0.0
):
    """(B, dB/dq): the Hertz forces on the bearing masses (19,) and their Jacobian (19, 19) at
    coordinates q and cage angles (θ_c1, θ_c2), numpy (the kernel's :func:`_hertz`). ``leak``
    adds a linear spring leak·δ to every ball, in contact or not (the continuation of
    :func:`static_equilibrium`; 0 is the model)."""
    B = np.zeros(N_DOF)
    J = np.zeros((N_DOF, N_DOF))
    for k, (n, kh, gap, ca, sa, side) in enumerate(bearing_rows(params)):
        frame = _FRAME[0] if k < 2 else _FRAME[1]
        idx = [_B0[k] + f for f in frame]
        theta = angles[0 if k < 2 else 1] + 2.0 * math.pi * np.arange(int(n)) / n
        normal = np.stack([np.cos(theta) * ca, np.sin(theta) * ca, np.full_like(theta, sa * side)])
        d = normal.T @ q[idx] - gap
        dp = np.where(d > 0, d, 0.0)
        B[idx] = -(normal * (kh * dp**1.5 + leak * d)).sum(axis=1)
        J[np.ix_(idx, idx)] = -(normal * (1.5 * kh * np.sqrt(dp) + leak)) @ normal.T
    return B, J


#: static equilibria by packed parameter vector: derived(), step_scales() and the initial
#: state of one parameter set each need it (a Newton solve of ~30 ms)
_EQUILIBRIA: dict[bytes, np.ndarray] = {}


def static_equilibrium(params: dict) -> np.ndarray:
    """:func:`solve_static_equilibrium`, remembered per packed parameter vector (a copy)."""
    key = pack(params).tobytes()
    q = _EQUILIBRIA.get(key)
    if q is None:
        if len(_EQUILIBRIA) >= 256:
            _EQUILIBRIA.clear()
        q = _EQUILIBRIA[key] = solve_static_equilibrium(params)
    return q.copy()


def solve_static_equilibrium(params: dict) -> np.ndarray:
    """q (19,) at rest under the drive and gravity at the mean mesh stiffness, no error, cage
    angles 0: u carries F_n = f1m / c_z (x_ml = b + F_n beyond the drive flank, or the centre of
    the backlash without load); the translations by Newton's method on the other 18
    equations, continued in an auxiliary linear ball spring (``leak`` of :func:`hertz_force`:
    from κ_H down to 0, so that the balls inside the clearance never leave the Jacobian
    singular on the way; MODELS.md §4.6 exact test 1)."""
    grad = mesh_gradient(params)
    K, _ = linear_matrices(params)
    f0 = constant_forces(params)
    b = float(params["backlash"])
    fn = float(params["force"]) / grad[_U]
    x_ml = b + fn if fn > 0 else (-b + fn if fn < 0 else 0.0)
    free = [i for i in range(N_DOF) if i != _U]
    load = (f0 - fn * grad)[free]
    Kf = K[np.ix_(free, free)]
    scale = max(1e-300, float(np.max(np.abs(load))))
    kh = max(float(params["hertz_pinion"]), float(params["hertz_gear"]), 1e-12)

    def residual(qf, leak):
        q = np.zeros(N_DOF)
        q[free] = qf
        B, J = hertz_force(params, q, leak=leak)
        return -Kf @ qf + load + B[free], -Kf + J[np.ix_(free, free)]

    qf = np.zeros(len(free))
    for leak in [kh * 10.0**-k for k in range(0, 13)] + [0.0]:
        for _ in range(100):
            r, J = residual(qf, leak)
            norm = np.linalg.norm(r)
            if np.max(np.abs(r)) < 1e-13 * scale:
                break
            dq = np.linalg.lstsq(J, -r, rcond=None)[0]
            t = 1.0
            while (
                t > 1e-8 and np.linalg.norm(residual(qf + t * dq, leak)[0]) > (1 - 0.25 * t) * norm
            ):
                t *= 0.5
            qf = qf + t * dq
    r, _ = residual(qf, 0.0)
    if np.max(np.abs(r)) > 1e-10 * scale:
        raise RuntimeError(
            f"static equilibrium: Newton's method left a residual {np.max(np.abs(r)):.3g}"
        )
    q = np.zeros(N_DOF)
    q[free] = qf
    q[_U] = (x_ml - grad[free] @ qf) / grad[_U]
    return q


def default_initial_state(params: dict) -> np.ndarray:
    """The static equilibrium (:func:`static_equilibrium`), at rest."""
    y = np.zeros(_DIM)
    y[:N_DOF] = static_equilibrium(params)
    return y


def natural_frequencies(params: dict, k_mesh: float = 1.0) -> np.ndarray:
    """The 19 undamped natural frequencies (ascending, rad per unit τ) linearized at the static
    equilibrium, with the mesh in contact at stiffness k_mesh."""
    q = static_equilibrium(params)
    K, _ = linear_matrices(params)
    _, J = hertz_force(params, q)
    g = mesh_gradient(params)
    Kt = K - J + k_mesh * np.outer(g, g)
    lam = np.linalg.eigvals(Kt / masses(params)[:, None])
    return np.sort(np.sqrt(np.abs(lam.real)))


def step_scales(params: dict) -> tuple[float, int]:
    """(ω_max at the stiffest mesh, the highest harmonic of the stiffness and error series)."""
    terms = stiffness_terms(params)
    k_max = 1.0 + sum(abs(a) for a, _ in terms)
    n = max(len(terms), len(params["error_harmonics"]), 1)
    return float(natural_frequencies(params, k_max)[-1]), n


def excitation_orders(params: dict) -> list[tuple[str, float]]:
    """The mesh frequency and the ball-pass (varying-compliance) frequencies N_b ω_c of both
    shafts, in multiples of the mesh frequency."""
    w = float(params["omega"])
    c1, c2 = cage_speeds(params)
    return [
        ("ωm", 1.0),
        ("VC1", float(params["balls_pinion"]) * c1 / w),
        ("VC2", float(params["balls_gear"]) * c2 / w),
    ]


def derived(params: dict) -> dict:
    c = direction_cosines(params)
    out = {"c_x": float(c[0]), "c_y": float(c[1]), "c_z": float(c[2])}
    out["direction_norm"] = float(np.linalg.norm(c))
    out["static_mesh_force"] = float(params["force"]) / float(c[2])
    c1, c2 = cage_speeds(params)
    out["vc_order_pinion"] = float(params["balls_pinion"]) * c1 / float(params["omega"])
    out["vc_order_gear"] = float(params["balls_gear"]) * c2 / float(params["omega"])
    w = natural_frequencies(params)
    out["omega_min"] = float(w[0])
    out["omega_max"] = float(w[-1])
    return out


# ------------------------------------------------------------ geometry and physical inputs

_PHYS_DEFAULTS = {
    "teeth_pinion": 12.0,
    "teeth_gear": 48.0,
    "module": 5e-3,
    "face_width": 37.1e-3,
    "pressure_angle_deg": 20.0,
    "spiral_angle_deg": 35.0,
    "shaft_angle_deg": 90.0,
    "youngs_modulus": 206e9,
    "poisson_ratio": 0.3,
    "density": 7850.0,
    "pinion_mass": 0.58,
    "gear_mass": 6.4,
    "pinion_inertia": 1.9e-4,
    "gear_inertia": 3.3e-2,
    "mesh_stiffness": None,
    "mesh_damping_ratio": 0.05,
    "half_backlash": 31e-6,
    "error_amplitude": 5e-6,
    "speed_rpm": 3000.0,
    "frequency_ratio": None,
    "shaft_stiffness": 2e8,
    "shaft_damping_ratio": 0.02,
    "bearing_pinion": "7206C",
    "bearing_gear": "7206C",
    "bearing_clearance": 10e-6,
    "hertz_stiffness": None,
    "bearing_mass_pinion": 0.3,
    "bearing_mass_gear": 0.6,
    "housing_stiffness": 0.0,
    "housing_damping": 1000.0,
    "gravity": 9.81,
}


def mean_radii(phys: dict) -> tuple[float, float, float]:
    """(r_m1, r_m2, δ1) in m and rad: mean pitch radii of the bevel pair, R_e = m z1/(2 sin δ1),
    r_mi = (m z_i / 2)(1 − b/(2 R_e)), tan δ1 = sin Σ / (z2/z1 + cos Σ) (MODELS.md §4.4)."""
    z1, z2 = float(phys["teeth_pinion"]), float(phys["teeth_gear"])
    sigma = math.radians(float(phys["shaft_angle_deg"]))
    d1 = math.atan2(math.sin(sigma), z2 / z1 + math.cos(sigma))
    m = float(phys["module"])
    cone = m * z1 / (2.0 * math.sin(d1))
    shrink = 1.0 - float(phys["face_width"]) / (2.0 * cone)
    return 0.5 * m * z1 * shrink, 0.5 * m * z2 * shrink, d1


@functools.lru_cache(maxsize=32)
def _mesh_stiffness(key: tuple) -> tuple[float, float, tuple]:
    """(mean k_m [N/m], contact ratio, K̄ samples ((phase, k/k_m), …)) of the potential-energy
    method for the geometry ``key`` (cached: cases and validation convert the same inputs)."""
    from gearsweep.mesh import geometry_from_physical, mesh_stiffness

    phys = dict(key)
    result = mesh_stiffness(geometry_from_physical(phys))
    mean = float(result.mean)
    table = tuple(
        (float(ph), float(k) / mean) for ph, k in zip(result.phase, result.stiffness, strict=True)
    )
    return mean, float(result.contact_ratio), table


_MESH_KEYS = (
    "teeth_pinion",
    "teeth_gear",
    "module",
    "face_width",
    "pressure_angle_deg",
    "spiral_angle_deg",
    "shaft_angle_deg",
    "youngs_modulus",
    "poisson_ratio",
)


def mesh_stiffness_of(phys: dict) -> tuple[float, float, list[list[float]]]:
    """(k_m [N/m], contact ratio, K̄ table [[phase, k/k_m]]) of the physical inputs: the
    potential-energy method with slicing (:mod:`gearsweep.mesh`)."""
    mean, ratio, table = _mesh_stiffness(tuple((k, phys[k]) for k in _MESH_KEYS))
    return mean, ratio, [list(row) for row in table]


def from_physical(phys: dict) -> dict:
    """Physical inputs (SI) -> dimensionless parameters (MODELS.md §4.4–§4.5; choices in
    docs/models/sbg_bearings.md)."""
    from gearsweep.bearings import bearing

    r1, r2, d1 = mean_radii(phys)
    rho, face = float(phys["density"]), float(phys["face_width"])
    m1 = phys["pinion_mass"] if phys["pinion_mass"] is not None else rho * math.pi * r1**2 * face
    m2 = phys["gear_mass"] if phys["gear_mass"] is not None else rho * math.pi * r2**2 * face
    m1, m2 = float(m1), float(m2)
    i1 = float(phys["pinion_inertia"]) if phys["pinion_inertia"] is not None else 0.5 * m1 * r1**2
    i2 = float(phys["gear_inertia"]) if phys["gear_inertia"] is not None else 0.5 * m2 * r2**2
    me = 1.0 / (r1**2 / i1 + r2**2 / i2)
    k_pe, _, table = mesh_stiffness_of(phys)
    km = float(phys["mesh_stiffness"]) if phys["mesh_stiffness"] is not None else k_pe
    wn = math.sqrt(km / me)
    bm = float(phys["half_backlash"])
    sqrt_kme = math.sqrt(km * me)
    omega_mesh = float(phys["speed_rpm"]) * 2.0 * math.pi / 60.0 * float(phys["teeth_pinion"])
    ka, za = float(phys["shaft_stiffness"]), float(phys["shaft_damping_ratio"])
    out = {
        "omega": float(phys["frequency_ratio"])
        if phys["frequency_ratio"] is not None
        else omega_mesh / wn,
        "zeta": float(phys["mesh_damping_ratio"]),
        "backlash": 1.0,
        "error_harmonics": [[float(phys["error_amplitude"]) / bm, 0.0]],
        "stiffness_table": table,
        "mass_pinion": m1 / me,
        "mass_gear": m2 / me,
        "mass_bearing_pinion": float(phys["bearing_mass_pinion"]) / me,
        "mass_bearing_gear": float(phys["bearing_mass_gear"]) / me,
        "shaft_stiffness_pinion": ka / km,
        "shaft_stiffness_gear": ka / km,
        # C_a = 2 ζ_a √(K_a m_i), the gear's mass
        "shaft_damping_pinion": 2.0 * za * math.sqrt(ka * m1) / sqrt_kme,
        "shaft_damping_gear": 2.0 * za * math.sqrt(ka * m2) / sqrt_kme,
        "housing_stiffness": float(phys["housing_stiffness"]) / km,
        "housing_damping": float(phys["housing_damping"]) / sqrt_kme,
        "teeth_pinion": float(phys["teeth_pinion"]),
        "teeth_gear": float(phys["teeth_gear"]),
        "pressure_angle_deg": float(phys["pressure_angle_deg"]),
        "spiral_angle_deg": float(phys["spiral_angle_deg"]),
        "pitch_angle_deg": math.degrees(d1),
        "gravity": float(phys["gravity"]) / (bm * wn * wn),
        "acceleration_unit": bm * wn * wn,
        "force_unit": km * bm,
    }
    for side in ("pinion", "gear"):
        b = bearing(str(phys[f"bearing_{side}"]))
        kb = float(phys["hertz_stiffness"]) if phys["hertz_stiffness"] is not None else b.stiffness
        out[f"hertz_{side}"] = kb * math.sqrt(bm) / km
        out[f"clearance_{side}"] = float(phys["bearing_clearance"]) / bm
        out[f"balls_{side}"] = float(b.n_balls)
        out[f"contact_angle_{side}_deg"] = float(b.contact_angle_deg)
        out[f"cage_ratio_{side}"] = float(b.cage_speed_ratio())
    return out


_T1 = f"{SEED}, Table 1"


def _phys(name, meaning, unit, source=DOC, positive=True, nullable=False, maximum=None, **kw):
    return physical_input(
        name, meaning, unit, _PHYS_DEFAULTS[name], source, positive, nullable, maximum, **kw
    )


def _physical_parameters(bearing_names: tuple[str, ...]) -> list[Parameter]:
    mass_doc = "MODELS.md §4.5 item 5 (solid-body estimate for Table 1's gears)"
    return [
        _phys("teeth_pinion", "z1, pinion teeth", "-", _T1),
        _phys("teeth_gear", "z2, gear teeth", "-", _T1),
        _phys("module", "m, module at the outer cone (transverse)", "m", _T1),
        _phys("face_width", "b, face width", "m", _T1),
        _phys("pressure_angle_deg", "αn, normal pressure angle", "deg", _T1, maximum=45.0),
        _phys("spiral_angle_deg", "βm, mean spiral angle", "deg", _T1, False, maximum=60.0),
        _phys("shaft_angle_deg", "Σ, shaft angle (δ1 from z1, z2 and Σ)", "deg", maximum=180.0),
        _phys("youngs_modulus", "E, Young's modulus of the gears (steel)", "Pa"),
        _phys("poisson_ratio", "ν, Poisson's ratio", "-", maximum=0.5),
        _phys("density", "ρ, density (masses and inertias given as null)", "kg/m^3"),
        _phys("pinion_mass", "m1; null: a steel disk of r_m1 and b", "kg", mass_doc, nullable=True),
        _phys("gear_mass", "m2; null: a steel disk of r_m2 and b", "kg", mass_doc, nullable=True),
        _phys("pinion_inertia", "I1; null: m1 r_m1²/2", "kg m^2", mass_doc, nullable=True),
        _phys("gear_inertia", "I2; null: m2 r_m2²/2", "kg m^2", mass_doc, nullable=True),
        _phys(
            "mesh_stiffness",
            "k_m, mean mesh stiffness; null: the mean of the potential-energy K_h(t) "
            "(`gearsweep stiffness`), whose shape k̄ = K_h/k_m is used either way",
            "N/m",
            f"{SEED}, Eq. for K_h(t)",
            nullable=True,
        ),
        _phys("mesh_damping_ratio", "ζ, C_m = 2 ζ √(k_m m_e)", "-", positive=False),
        _phys(
            "half_backlash", "b_m, half backlash: the length unit (b = 1)", "m", f"{SEED}, f(X_ml)"
        ),
        _phys(
            "error_amplitude",
            "e_n, static transmission error (first mesh harmonic)",
            "m",
            positive=False,
        ),
        _phys("speed_rpm", "pinion (input) speed", "rpm", f"{SEED}, Fig. 2 (3000 rpm)"),
        _phys(
            "frequency_ratio",
            "ω = ω_mesh/ω_n given directly (the seed does not state the speed of its f1m sweep); "
            "null: from speed_rpm",
            "-",
            nullable=True,
        ),
        _phys(
            "shaft_stiffness", "K_a, shaft stiffness gear to each bearing, every direction", "N/m"
        ),
        _phys("shaft_damping_ratio", "ζ_a, C_a = 2 ζ_a √(K_a m_i)", "-", positive=False),
        Parameter(
            "bearing_pinion",
            "the pinion shaft's two bearings (b11, b12), from the catalogue (gearsweep.bearings)",
            "-",
            _PHYS_DEFAULTS["bearing_pinion"],
            "MODELS.md §4.5 item 3 (6206/7206-class)",
            kind=CHOICE,
            choices=bearing_names,
        ),
        Parameter(
            "bearing_gear",
            "the gear shaft's two bearings (b21, b22), from the catalogue",
            "-",
            _PHYS_DEFAULTS["bearing_gear"],
            "MODELS.md §4.5 item 3 (6206/7206-class)",
            kind=CHOICE,
            choices=bearing_names,
        ),
        _phys("bearing_clearance", "γ_r, radial clearance of every bearing", "m", positive=False),
        _phys(
            "hertz_stiffness",
            "K_b, ball load–deflection constant (Q = K_b δ^1.5); null: from each bearing's "
            "geometry (Hertz point contact, gearsweep.bearings)",
            "N/m^1.5",
            nullable=True,
        ),
        _phys("bearing_mass_pinion", "m_b11 = m_b12, inner ring and shaft end", "kg"),
        _phys("bearing_mass_gear", "m_b21 = m_b22", "kg"),
        _phys(
            "housing_stiffness",
            "K_b11, housing spring of each bearing mass to ground, parallel to the balls "
            "(MODELS.md §4.5 item 4; default 0: the balls alone carry the shaft)",
            "N/m",
            positive=False,
        ),
        _phys(
            "housing_damping", "C_b11, housing damper of each bearing mass", "N s/m", positive=False
        ),
        _phys("gravity", "g, along −Z", "m/s^2", f"{SEED}, −m_b g", positive=False),
    ]


def _bearing_names() -> tuple[str, ...]:
    from gearsweep.bearings import bearing_names

    return tuple(bearing_names())


_DEFAULTS = from_physical(_PHYS_DEFAULTS)
_PHYS_DOC = (
    "Mean pitch radii r_mi = (m z_i/2)(1 − b/(2R_e)), 1/m_e = r_m1²/I1 + r_m2²/I2; k_m the mean "
    "of the potential-energy mesh stiffness of the geometry (or given), ω_n² = k_m/m_e, lengths "
    "/ b_m, masses / m_e, stiffnesses / k_m, dampers / √(k_m m_e), κ_H = K_b √b_m / k_m, "
    "ω = 2π (rpm/60) z1 / ω_n, ḡ = g/(b_m ω_n²); bearings from the catalogue (N_b, α0, cage "
    "ratio r_in/(r_in + r_out), K_b from Hertz point contact). Table 1 of seed 003 (12/48, m 5 "
    "mm, b 37.1 mm, αn 20°, βm 35°) and MODELS.md §4.5 item 5's masses; the rest documented "
    "defaults (docs/models/sbg_bearings.md)"
)

PHYSICAL = PhysicalInputs(
    parameters=_physical_parameters(_bearing_names()),
    convert=from_physical,
    produces=tuple(_DEFAULTS),
    doc=_PHYS_DOC,
)


def _p(name, meaning, unit, source=DOC, symbol="", **kw):
    return Parameter(name, meaning, unit, _DEFAULTS[name], source, symbol=symbol, **kw)


_POS = {"minimum": 0.0, "exclusive_minimum": True}
_NONNEG = {"minimum": 0.0}
_FROM = "from the default physical inputs"


def _side_parameters() -> list[Parameter]:
    out = []
    for side, bs in (("pinion", "b11, b12"), ("gear", "b21, b22")):
        out += [
            _p(f"mass_{side}", f"m̄ = m/m_e of the {side}", "-", symbol=f"m{side[0]}", **_POS),
            _p(f"mass_bearing_{side}", f"m̄_b of bearings {bs}", "-", **_POS),
            _p(f"shaft_stiffness_{side}", f"κ_a = K_a/k_m, {side} shaft", "-", **_NONNEG),
            _p(f"shaft_damping_{side}", f"c̄_a = C_a/√(k_m m_e), {side} shaft", "-", **_NONNEG),
            _p(f"hertz_{side}", f"κ_H = K_b √b_m / k_m of bearings {bs}", "-", **_NONNEG),
            _p(f"clearance_{side}", f"γ̄_r = γ_r/b_m, radial clearance of {bs}", "-", **_NONNEG),
            _p(f"balls_{side}", f"N_b, balls of each of {bs}", "-", minimum=3.0),
            _p(
                f"contact_angle_{side}_deg",
                f"α0, contact angle of {bs}",
                "deg",
                minimum=0.0,
                maximum=60.0,
            ),
            _p(f"cage_ratio_{side}", f"ω_c/ω_s of {bs} (fixed outer race)", "-", **_POS),
            _p(f"teeth_{side}", f"z of the {side}: its shaft turns at ω/z", "-", _T1, minimum=1.0),
        ]
    return out


MODEL = Model(
    name="sbg_bearings",
    title="Spiral bevel gear pair on four rolling bearings: 19-DOF model with Hertz ball "
    "contacts, potential-energy mesh stiffness, backlash and transmission error (seed 003; "
    "MODELS.md §4)",
    module=__name__,
    substep_calls=True,  # compiles faster, steps as fast (benchmarks/README.md)
    parameters=[
        Parameter(
            "force",
            "f1m = F_t/(k_m b_m), F_t = T_p/r_m1, the dimensionless driving force",
            "-",
            0.064,
            f"{SEED}, §3 (f1m ∈ [0, 0.1]); definition MODELS.md §4.4",
            symbol="f1m",
        ),
        _p("omega", "ω = ω_mesh/ω_n, mesh frequency ratio", "-", f"{SEED}, 3000 rpm", "ω", **_POS),
        _p("zeta", "ζ = C_m/(2 √(k_m m_e)), mesh damping ratio", "-", symbol="ζ", **_NONNEG),
        _p(
            "backlash",
            "b, half backlash (1: the length unit)",
            "-",
            f"{SEED}, f(X_ml)",
            "b",
            **_NONNEG,
        ),
        Parameter(
            "error_harmonics",
            "ē(τ) = Σ E_r cos(r ω τ + φ_r), static transmission error / b_m: [E_r, φ_r]",
            "-, rad",
            _DEFAULTS["error_harmonics"],
            f"{SEED}, e_n(t); amplitude {DOC}",
            kind=HARMONICS,
        ),
        Parameter(
            "stiffness_table",
            "k̄ = K_h(t)/k_m over one mesh period, [phase, k̄] (default: the potential-energy "
            "method for Table 1's pair; `gearsweep stiffness --out` writes one); null: "
            "stiffness_harmonics",
            "-",
            _DEFAULTS["stiffness_table"],
            f"{SEED}, K_h(t) (potential energy with slicing)",
            kind=TABLE,
            nullable=True,
            symbol="k̄",
        ),
        Parameter(
            "table_harmonics",
            "harmonics of the Fourier fit of stiffness_table (its mean is the unit k_m)",
            "-",
            24.0,
            "MODELS.md §4.5 item 6 (Fourier fit as in seed 002)",
            minimum=1.0,
            maximum=float(MAX_HARMONICS),
        ),
        Parameter(
            "stiffness_harmonics",
            "k̄(τ) = 1 + Σ a_r cos(r ω τ + φ_r) when stiffness_table is null: [a_r, φ_r]",
            "-, rad",
            [],
            "gearsweep (an analytic alternative to the table)",
            kind=HARMONICS,
        ),
        *_side_parameters(),
        _p("housing_stiffness", "κ_h = K_b11/k_m, housing spring of each bearing", "-", **_NONNEG),
        _p("housing_damping", "c̄_h = C_b11/√(k_m m_e), housing damper", "-", **_NONNEG),
        _p(
            "pressure_angle_deg",
            "αn, normal pressure angle",
            "deg",
            _T1,
            "αn",
            minimum=0.0,
            maximum=45.0,
        ),
        _p(
            "spiral_angle_deg", "βm, mean spiral angle", "deg", _T1, "βm", minimum=0.0, maximum=60.0
        ),
        _p(
            "pitch_angle_deg",
            "δ1, pinion pitch cone angle",
            "deg",
            _T1,
            "δ1",
            minimum=0.0,
            maximum=89.0,
        ),
        _p("gravity", "ḡ = g/(b_m ω_n²)", "-", f"{SEED}, −m_b g", **_NONNEG),
        _p(
            "acceleration_unit",
            "b_m ω_n², the acceleration of one unit (observables in m/s²)",
            "m/s^2",
            **_POS,
        ),
        _p("force_unit", "k_m b_m, the force of one unit (observables in N)", "N", **_POS),
        Parameter(
            "direction_cosines",
            "`resolved` (c_z = cos αn cos βm, |c| = 1) or `seed_literal` (the seed's cos αn "
            "cos δ1, |c| ≠ 1)",
            "-",
            "resolved",
            "MODELS.md §4.5 item 1",
            kind=CHOICE,
            choices=("resolved", "seed_literal"),
        ),
        Parameter(
            "gravity_on",
            "where gravity acts: `bearings` (the seed's −m_b g), `all` (and the gears), `none`",
            "-",
            "bearings",
            f"{SEED}, bearing equations",
            kind=CHOICE,
            choices=("bearings", "all", "none"),
        ),
    ],
    dim=_DIM,
    n_excitation=7,
    n_switch=2,
    switch_kinds=["kink", "kink"],
    switch_names=["drive_side_contact", "back_side_contact"],
    step_scales=step_scales,
    excitation_orders=excitation_orders,
    observables=[
        "mesh_displacement",
        "mesh_velocity",
        "mesh_force",
        "gear_x_acceleration",
        "gear_x_acceleration_root",
        "bearing_force_b11",
        "bearing_force_b21",
    ],
    observable_units=["b_m", "b_m ω_n", "k_m b_m", "m/s^2", "(m/s^2)^0.5", "N", "N"],
    observable_labels=["x_ml", "x_ml'", "F̄_n", "a_X2", "sgn(a)√|a|", "|F_b11|", "|F_b21|"],
    state_names=[*DOF_NAMES, *(f"{n}_dot" for n in DOF_NAMES)],
    pack=pack,
    period=period,
    periodic_excitation=lambda params: False,
    default_initial_state=default_initial_state,
    derived=derived,
    cross_check=_cross_check,
    physical=PHYSICAL,
)
