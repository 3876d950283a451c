"""7-DOF straight bevel gear pair with tooth-surface friction, backlash and bearing clearance
(seed 001), resolved as in MODELS.md §2.5–§2.6 (derivation: docs/models/straight_bevel_7dof.md).

Dimensionless (lengths / b_c, τ = ω_n t, ω_n² = K_m / M_e, M_e = M1 M2 / (M1 + M2)):

    F̄ = k_p(τ) f_b(x_n) + 2 ξ x_n',  k_p(τ) = 1 + k_a1 cos(ω τ + φ1)      (mesh force)
    q1'' = −2 ξ1q q1' − k1q f_c(q1) − μ1 (A_q − λ μ B_q) F̄                q ∈ {x, y, z}
    q2'' = −2 ξ2q q2' − k2q f_c(q2) + μ2 (A_q − λ μ B_q) F̄
    x_n'' = a1 (x1'' − x2'') + a2 (y1'' − y2'') + s3 a3 (z1'' − z2'')
            − a1 (η a1 + c_γ λ μ γ(τ) a4) F̄ + c_T a1 (f_g + f_e) − ē''(τ)

with μ_i = M_e / M_i, normal direction cosines (A_x, A_y, A_z) = (a1, a2, a3) = (cos αn,
sin αn sin δ1, sin αn cos δ1) and friction ones (B_x, B_y, B_z) = (a4, a5, a6) = (sin αn,
cos αn sin δ1, cos αn cos δ1) (MODELS.md §2.5 item 1), f_b the backlash dead zone of half-width
b on x_n and f_c the bearing-clearance dead zone of half-width c_q on every translation (item 2),
ē(τ) = e_m cos(ω τ + φ1). x is the tangential direction. Defaults are the resolved
coefficients: s3 = +1 (item 4), η = M_e (R1²/I1 + R2²/I2) = 2 for disks, c_γ = 1, c_T = 2
(item 5); ``coefficients: seed_literal`` takes the seed's literal ones (η 2, c_γ 2, c_T 1,
s3 −1) instead.

Friction (``friction``):

* ``kinematic`` (default): λ(τ) = +1 on the approach side of the pitch point, −1 on the
  recess side; the friction arms S1 = s_A + p_b θ, S2 = L_N − S1 follow the mesh-cycle phase
  θ = frac(ω τ / 2π) and jump back at θ = 0 (tooth change); γ(τ) = M_e (R1 S1 cos δ1 / I1 +
  R2 S2 cos δ2 / I2) = γ0 + γ1 θ (item 6). One time-event surface g14 = cos(2π θ − π φP) −
  cos(π φP), positive on [0, φP) (approach), zero at θ = 0 and θ = φP: the engine stops
  exactly there; its gradient in the state is zero, so the saltation matrix is the identity.
* ``sliding_velocity``: λ = sgn x_n' (the seed's wording), a jump surface g15 = x_n' of the
  state, with the saltation matrix at every crossing; where both sides' x_n'' point into
  x_n' = 0 the motion slides on it (Filippov sliding, integrated by the engine: the mesh
  sticks in its normal direction). The arms still follow θ (g14 keeps the tooth change
  exact).
* ``none``: μ = 0, no friction surface fires.

State y = (x1, y1, z1, x2, y2, z2, x_n, and their τ-derivatives). Switching functions: g0 =
x_n − b, g1 = x_n + b (the two flanks), g2 + 2i = q_i − c_i, g3 + 2i = q_i + c_i (the bearing
clearances, i over the six translations), g14 (mesh phase, time event), g15 (sliding velocity).
The 14 contact surfaces are kinks (damping is never gated: the field is continuous).
"""

from __future__ import annotations

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import CHOICE, Model, Parameter, PhysicalInputs, physical_input
from gearsweep.models.terms import dead_zone

SEED = "seed 001 (straight bevel gear with tooth-surface friction)"
DOC = "MODELS.md §2.5 item 8 (documented default; the seed gives no value)"

#: translations in state order
TRANSLATIONS = ("x1", "y1", "z1", "x2", "y2", "z2")
FRICTION_MODES = ("kinematic", "sliding_velocity", "none")
_N = 6
_DIM = 14
_XN = 6  # index of x_n; velocities at +7
_PHASE_SURFACE = 14
_SLIDING_SURFACE = 15

# Layout of the packed parameter vector p.
(
    _XI,
    _KA,
    _PHI,
    _EM2,
    _OMEGA,
    _B,
    _MU,
    _MODE,
    _PHIP,
    _G0,
    _G1,
    _XNCOEF,
    _XNFRIC,
    _DRIVE,
) = range(14)
_SM = 14  # ∓μ_i A_i  (normal force on the translation)
_SF = _SM + _N  # ±μ_i B_i  (friction share, times λμ; see coupling())
_KAP = _SF + _N
_ZB = _KAP + _N
_CL = _ZB + _N
_PROJ = _CL + _N
_HEADER = _PROJ + _N


# ----------------------------------------------------------------------------- numba functions


@kernel_inline
def excitation(tau, p, e):
    """e[0] = k_p(τ), e[1] = −ē''(τ) = e_m ω² cos(ωτ + φ1), e[2] = θ = frac(ωτ/2π), the
    mesh-cycle phase (θ = 0: tooth change)."""
    arg = p[_OMEGA] * tau + p[_PHI]
    c = math.cos(arg)
    e[0] = 1.0 + p[_KA] * c
    e[1] = p[_EM2] * c
    x = p[_OMEGA] * tau / (2.0 * math.pi)
    e[2] = x - math.floor(x)


@kernel_inline
def _friction_sign(p, s):
    """λ on the branch s: the approach/recess sign of the mesh phase (kinematic), the sign of
    x_n' (sliding_velocity), 0 without friction."""
    mode = p[_MODE]
    if mode == 1.0:
        return s[_PHASE_SURFACE]
    if mode == 2.0:
        return s[_SLIDING_SURFACE]
    return 0.0


@kernel_inline
def _gamma(theta, p, s):
    """γ(θ) = γ0 + γ1 θ on the branch s: θ is taken on the approach branch's side [0, φP)
    or the recess branch's side [φP, 1), so that a stage evaluated a rounding error past a
    located tooth change still sees its own tooth."""
    if s[_PHASE_SURFACE] > 0.0:
        if theta > 0.5 * (1.0 + p[_PHIP]):
            theta -= 1.0
    elif theta < 0.5 * p[_PHIP]:
        theta += 1.0
    return p[_G0] + p[_G1] * theta


@kernel_inline
def rhs(y, e, p, s, dy):
    """Bearing springs, dampers and the mesh force with friction on the six translations; x_n''
    with the translational accelerations substituted (no mass matrix)."""
    fb, _ = dead_zone(y[_XN], p[_B], s[0], s[1])
    force = e[0] * fb + 2.0 * p[_XI] * y[_XN + 7]
    lam_mu = _friction_sign(p, s) * p[_MU]
    acc = 0.0
    for i in range(_N):
        fc, _ = dead_zone(y[i], p[_CL + i], s[2 + 2 * i], s[3 + 2 * i])
        a = (
            -2.0 * p[_ZB + i] * y[7 + i]
            - p[_KAP + i] * fc
            + (p[_SM + i] + lam_mu * p[_SF + i]) * force
        )
        dy[i] = y[7 + i]
        dy[7 + i] = a
        acc += p[_PROJ + i] * a
    gamma = _gamma(e[2], p, s)
    dy[_XN] = y[_XN + 7]
    dy[_XN + 7] = acc - (p[_XNCOEF] + lam_mu * p[_XNFRIC] * gamma) * force + p[_DRIVE] + e[1]


@kernel_inline
def jacobian(y, e, p, s, jac):
    """d rhs / d y on branch s (λ and γ are constant on a branch)."""
    _, dfb = dead_zone(y[_XN], p[_B], s[0], s[1])
    kf = e[0] * dfb
    x2 = 2.0 * p[_XI]
    lam_mu = _friction_sign(p, s) * p[_MU]
    jac[:, :] = 0.0
    for i in range(_N + 1):
        jac[i, 7 + i] = 1.0
    row = _XN + 7
    cx = -(p[_XNCOEF] + lam_mu * p[_XNFRIC] * _gamma(e[2], p, s))
    sx = 0.0  # Σ proj_i c_i: the translations' share of ∂x_n''/∂F̄
    for i in range(_N):
        _, dfc = dead_zone(y[i], p[_CL + i], s[2 + 2 * i], s[3 + 2 * i])
        ci = p[_SM + i] + lam_mu * p[_SF + i]
        kap = p[_KAP + i] * dfc
        zb2 = 2.0 * p[_ZB + i]
        jac[7 + i, i] = -kap
        jac[7 + i, 7 + i] = -zb2
        jac[7 + i, _XN] = ci * kf
        jac[7 + i, row] = ci * x2
        pr = p[_PROJ + i]
        jac[row, i] = -pr * kap
        jac[row, 7 + i] = -pr * zb2
        sx += pr * ci
    jac[row, _XN] = (sx + cx) * kf
    jac[row, row] = (sx + cx) * x2


@kernel_inline
def _phase_function(tau, p):
    """g14 = cos(2πθ − πφP) − cos(πφP): > 0 on the approach side θ ∈ (0, φP) (kinematic and
    sliding_velocity friction), +1 without friction."""
    if p[_MODE] == 0.0:
        return 1.0
    phip = p[_PHIP]
    return math.cos(p[_OMEGA] * tau - math.pi * phip) - math.cos(math.pi * phip)


@kernel_inline
def switching(tau, y, p, g):
    """Flanks, bearing clearances, the mesh-phase time event, the sliding velocity."""
    g[0] = y[_XN] - p[_B]
    g[1] = y[_XN] + p[_B]
    for i in range(_N):
        g[2 + 2 * i] = y[i] - p[_CL + i]
        g[3 + 2 * i] = y[i] + p[_CL + i]
    g[_PHASE_SURFACE] = _phase_function(tau, p)
    g[_SLIDING_SURFACE] = y[_XN + 7] if p[_MODE] == 2.0 else 1.0


@kernel_inline
def switching_gradient(tau, y, p, i, grad):
    """∂g_i/∂y (grad[:14]) and ∂g_i/∂τ (grad[14])."""
    for m in range(_DIM + 1):
        grad[m] = 0.0
    if i < 2:
        grad[_XN] = 1.0
    elif i < _PHASE_SURFACE:
        grad[(i - 2) // 2] = 1.0
    elif i == _PHASE_SURFACE:
        if p[_MODE] != 0.0:
            grad[_DIM] = -p[_OMEGA] * math.sin(p[_OMEGA] * tau - math.pi * p[_PHIP])
    elif p[_MODE] == 2.0:
        grad[_XN + 7] = 1.0


@kernel_inline
def observables(tau, y, e, p, out):
    """x_n, x_n', F̄, λ (from the time or the state: the branch is not known here), |r1|,
    |r2|, x1, x2."""
    xn = y[_XN]
    b = p[_B]
    fb = xn - b if xn > b else (xn + b if xn < -b else 0.0)
    out[0] = xn
    out[1] = y[_XN + 7]
    out[2] = e[0] * fb + 2.0 * p[_XI] * y[_XN + 7]
    mode = p[_MODE]
    if mode == 1.0:
        out[3] = 1.0 if _phase_function(tau, p) >= 0.0 else -1.0
    elif mode == 2.0:
        out[3] = 1.0 if y[_XN + 7] >= 0.0 else -1.0
    else:
        out[3] = 0.0
    out[4] = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])
    out[5] = math.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    out[6] = y[0]
    out[7] = y[3]


# ------------------------------------------------------------------------------ Python side


def direction_cosines(params: dict) -> np.ndarray:
    """(a1, …, a6): normal (a1, a2, a3) and friction (a4, a5, a6) direction cosines from αn and
    δ1 (MODELS.md §2.5 item 1, from the seed's force components)."""
    a = math.radians(float(params["pressure_angle_deg"]))
    d = math.radians(float(params["pitch_angle_deg"]))
    return np.array(
        [
            math.cos(a),
            math.sin(a) * math.sin(d),
            math.sin(a) * math.cos(d),
            math.sin(a),
            math.cos(a) * math.sin(d),
            math.cos(a) * math.cos(d),
        ]
    )


#: the seed's own coefficients (MODELS.md §2.6 "seed-literal"): η, c_γ, c_T, s3
SEED_LITERAL = {"eta": 2.0, "friction_factor": 2.0, "torque_factor": 1.0, "z_sign": -1.0}


def coefficients(params: dict) -> dict[str, float]:
    """η, c_γ, c_T and s3 as the equations use them: the parameters (``coefficients:
    derived``) or the seed's literal ones (``seed_literal``: 2, 2, 1, −1)."""
    if params["coefficients"] == "seed_literal":
        return dict(SEED_LITERAL)
    return {
        "eta": float(params["eta"]),
        "friction_factor": float(params["friction_factor"]),
        "torque_factor": float(params["torque_factor"]),
        "z_sign": 1.0 if params["z_projection"] == "consistent" else -1.0,
    }


def _z_sign(params: dict) -> float:
    return coefficients(params)["z_sign"]


def coupling(params: dict) -> dict[str, np.ndarray]:
    """Per translation (state order x1 … z2): normal share sm_i = ∓μ_i A_i, friction share
    sf_i = ±μ_i B_i (the force is (sm_i + λμ sf_i) F̄), stiffness κ_i, damping ξ_i, clearance
    c_i and x_n projection proj_i = (a1, a2, s3 a3, −a1, −a2, −s3 a3)."""
    a = direction_cosines(params)
    mu1, mu2 = float(params["mass_ratio_pinion"]), float(params["mass_ratio_gear"])
    mu = np.array([mu1] * 3 + [mu2] * 3)
    side = np.array([-1.0] * 3 + [1.0] * 3)
    normal = np.tile(a[:3], 2)
    friction = np.tile(a[3:], 2)
    s3 = _z_sign(params)
    proj = np.array([a[0], a[1], s3 * a[2]])
    return {
        "sm": side * mu * normal,
        "sf": -side * mu * friction,
        "kappa": np.array([float(params[f"kappa_{t}"]) for t in TRANSLATIONS]),
        "zeta": np.array([float(params[f"zeta_{t}"]) for t in TRANSLATIONS]),
        "clearance": np.array([float(params[f"clearance_{t}"]) for t in TRANSLATIONS]),
        "proj": np.concatenate([proj, -proj]),
    }


_MODE_CODE = {"none": 0.0, "kinematic": 1.0, "sliding_velocity": 2.0}


def friction_coefficient(params: dict) -> float:
    """μ as the equations use it: 0 with ``friction: none``."""
    return 0.0 if params["friction"] == "none" else float(params["friction_coefficient"])


def drive(params: dict) -> float:
    """c_T a1 (f_g + f_e): the torque drive of x_n''."""
    a1 = direction_cosines(params)[0]
    return (
        coefficients(params)["torque_factor"]
        * a1
        * (float(params["force_pinion"]) + float(params["force_gear"]))
    )


def pack(params: dict) -> np.ndarray:
    """Flat float64 parameter vector for the numba functions (layout at the top of the file)."""
    a = direction_cosines(params)
    w = float(params["omega"])
    c = coupling(params)
    k = coefficients(params)
    head = [
        float(params["zeta"]),
        float(params["stiffness_amplitude"]),
        float(params["mesh_phase"]),
        float(params["error_amplitude"]) * w * w,
        w,
        float(params["backlash"]),
        friction_coefficient(params),
        _MODE_CODE[params["friction"]],
        float(params["pitch_point_phase"]),
        float(params["gamma_start"]),
        float(params["gamma_slope"]),
        k["eta"] * a[0] * a[0],
        k["friction_factor"] * a[0] * a[3],
        drive(params),
    ]
    body = [c["sm"], c["sf"], c["kappa"], c["zeta"], c["clearance"], c["proj"]]
    return np.asarray(head + [float(v) for arr in body for v in arr], dtype=np.float64)


def period(params: dict) -> float:
    """The mesh period 2π/ω (stiffness, error and friction all repeat with it)."""
    return 2.0 * math.pi / float(params["omega"])


def stiffness_matrix(params: dict, k_p: float) -> np.ndarray:
    """A (7, 7) of the undamped frictionless linear system in contact with every clearance
    closed: u'' = −A u for u = (x1, y1, z1, x2, y2, z2, x_n) (shifted by b and c_i)."""
    c = coupling(params)
    a = direction_cosines(params)
    A = np.zeros((7, 7))
    A[:6, :6] = np.diag(c["kappa"])
    A[:6, 6] = -c["sm"] * k_p
    # x_n'' = Σ proj_i q_i'' − η a1² k_p x_n
    A[6, :6] = c["proj"] * c["kappa"]
    eta = coefficients(params)["eta"]
    A[6, 6] = -float(np.sum(c["proj"] * c["sm"])) * k_p + eta * a[0] ** 2 * k_p
    return A


def natural_frequencies(params: dict, k_p: float = 1.0) -> np.ndarray:
    """The 7 undamped natural frequencies in contact (ascending, rad per unit τ)."""
    lam = np.linalg.eigvals(stiffness_matrix(params, k_p))
    return np.sort(np.sqrt(np.abs(lam.real)))


def step_scales(params: dict) -> tuple[float, int]:
    """(ω_max at the stiffest mesh 1 + k_a1, 1 harmonic)."""
    k_max = 1.0 + abs(float(params["stiffness_amplitude"]))
    return float(natural_frequencies(params, k_max)[-1]), 1


def static_mesh_force(params: dict) -> float:
    """F̄s = c_T (f_g + f_e) / (η a1): the mean mesh force at rest (x_n'' = 0, no friction)."""
    a1 = direction_cosines(params)[0]
    return drive(params) / (coefficients(params)["eta"] * a1 * a1)


def default_initial_state(params: dict) -> np.ndarray:
    """Static equilibrium without friction at the mean stiffness: F̄s in drive-side contact,
    the bearings deflected by their share of it (through their clearance), at rest."""
    c = coupling(params)
    force = static_mesh_force(params)
    y = np.zeros(_DIM)
    b = float(params["backlash"])
    y[_XN] = b + force if force > 0 else (-b + force if force < 0 else 0.0)
    f = c["sm"] * force / c["kappa"]
    y[:6] = f + np.sign(f) * c["clearance"]
    return y


def derived(params: dict) -> dict:
    a = direction_cosines(params)
    out = {f"a{i + 1}": float(v) for i, v in enumerate(a)}
    out["static_mesh_force"] = float(static_mesh_force(params))
    out["drive"] = float(drive(params))
    out.update({f"used_{k}": v for k, v in coefficients(params).items()})
    for k, w in enumerate(natural_frequencies(params), start=1):
        out[f"omega_{k}"] = float(w)
    return out


def _cross_check(params: dict) -> str | None:
    phip = float(params["pitch_point_phase"])
    if not 0.0 < phip < 1.0:
        return "`pitch_point_phase` must lie strictly between 0 and 1 (a fraction of the cycle)"
    return None


# ------------------------------------------------------------ geometry and physical inputs


def mesh_geometry(phys: dict) -> dict:
    """Tredgold virtual spur gears at the mean cone (MODELS.md §2.5 item 6), SI units.

    Returns the mean module m_m, mean pitch radii R1, R2, virtual pitch and base radii,
    base pitch p_b, line-of-action length L_N between the tangency points, start of active
    contact s_A and pitch point s_P (from the pinion's tangency point), contact ratio and
    the pitch point's phase φP = (s_P − s_A)/p_b in the mesh cycle.
    """
    m = float(phys["module"])
    z1, z2 = float(phys["teeth_pinion"]), float(phys["teeth_gear"])
    d1 = math.radians(float(phys["pitch_angle_deg"]))
    d2 = math.radians(float(phys["shaft_angle_deg"])) - d1
    an = math.radians(float(phys["pressure_angle_deg"]))
    face = float(phys["face_width"])
    cone_outer = m * z1 / (2.0 * math.sin(d1))
    mm = m * (cone_outer - 0.5 * face) / cone_outer
    r1, r2 = mm * z1 / 2.0, mm * z2 / 2.0
    rv1, rv2 = r1 / math.cos(d1), r2 / math.cos(d2)
    rb1, rb2 = rv1 * math.cos(an), rv2 * math.cos(an)
    ha = float(phys["addendum_coefficient"]) * mm
    ra1, ra2 = rv1 + ha, rv2 + ha
    pb = math.pi * mm * math.cos(an)
    line = (rb1 + rb2) * math.tan(an)
    path1 = math.sqrt(ra1**2 - rb1**2)
    path2 = math.sqrt(ra2**2 - rb2**2)
    s_a = line - path2
    s_p = rb1 * math.tan(an)
    return {
        "mean_module": mm,
        "pinion_radius": r1,
        "gear_radius": r2,
        "gear_pitch_angle_deg": math.degrees(d2),
        "virtual_radius_pinion": rv1,
        "virtual_radius_gear": rv2,
        "base_pitch": pb,
        "line_of_action": line,
        "contact_start": s_a,
        "pitch_point": s_p,
        "contact_ratio": (path1 + path2 - line) / pb,
        "pitch_point_phase": (s_p - s_a) / pb,
    }


_PHYS_DEFAULTS = {
    "module": 4e-3,
    "teeth_pinion": 12.0,
    "teeth_gear": 18.0,
    "pitch_angle_deg": 32.0,
    "shaft_angle_deg": 90.0,
    "pressure_angle_deg": 25.0,
    "addendum_coefficient": 1.0,
    "face_width": 12e-3,
    "density": 7850.0,
    "disk_thickness": 20e-3,
    "pinion_mass": None,
    "gear_mass": None,
    "mesh_stiffness": 1e9,
    "stiffness_amplitude": 0.25,
    "bearing_stiffness": 5e8,
    "bearing_damping_ratio": 0.03,
    "mesh_damping_ratio": 0.07,
    "characteristic_length": 1e-4,
    "half_backlash": 0.4e-4,
    "bearing_clearance": 1e-4,
    "error_amplitude": 2e-5,
    "input_torque": 200.0,
    "output_torque": None,
    "friction_coefficient": 0.05,
}


def from_physical(phys: dict) -> dict:
    """Physical inputs (SI) -> dimensionless parameters (seed 001's definitions, MODELS.md
    §2.3 and §2.5 items 3, 5, 6, 8, 9). Gears are solid disks of the mean pitch radius and
    ``disk_thickness`` unless their masses are given; I = M R² / 2."""
    geo = mesh_geometry(phys)
    r1, r2 = geo["pinion_radius"], geo["gear_radius"]
    rho, t = float(phys["density"]), float(phys["disk_thickness"])
    m1 = phys["pinion_mass"] if phys["pinion_mass"] is not None else rho * math.pi * r1**2 * t
    m2 = phys["gear_mass"] if phys["gear_mass"] is not None else rho * math.pi * r2**2 * t
    m1, m2 = float(m1), float(m2)
    i1, i2 = 0.5 * m1 * r1**2, 0.5 * m2 * r2**2
    me = m1 * m2 / (m1 + m2)
    km = float(phys["mesh_stiffness"])
    wn2 = km / me
    bc = float(phys["characteristic_length"])
    t_in = float(phys["input_torque"])
    z1, z2 = float(phys["teeth_pinion"]), float(phys["teeth_gear"])
    t_out = float(phys["output_torque"]) if phys["output_torque"] is not None else t_in * z2 / z1
    d1 = math.radians(float(phys["pitch_angle_deg"]))
    d2 = math.radians(geo["gear_pitch_angle_deg"])
    # γ(θ) = M_e (R1 S1 cos δ1 / I1 + R2 S2 cos δ2 / I2), S1 = s_A + p_b θ, S2 = L_N − S1
    c1 = me * r1 * math.cos(d1) / i1
    c2 = me * r2 * math.cos(d2) / i2
    s_a, pb, line = geo["contact_start"], geo["base_pitch"], geo["line_of_action"]
    fg = t_in / (m1 * r1 * wn2 * bc)
    fe = t_out / (m2 * r2 * wn2 * bc)
    rho1, rho2 = m1 * r1**2 / i1, m2 * r2**2 / i2  # 2 for disks
    out = {
        "zeta": float(phys["mesh_damping_ratio"]),
        "stiffness_amplitude": float(phys["stiffness_amplitude"]),
        "error_amplitude": float(phys["error_amplitude"]) / bc,
        "backlash": float(phys["half_backlash"]) / bc,
        "pressure_angle_deg": float(phys["pressure_angle_deg"]),
        "pitch_angle_deg": float(phys["pitch_angle_deg"]),
        "mass_ratio_pinion": me / m1,
        "mass_ratio_gear": me / m2,
        "eta": me * (r1**2 / i1 + r2**2 / i2),
        "torque_factor": (rho1 * fg + rho2 * fe) / (fg + fe),
        "force_pinion": fg,
        "force_gear": fe,
        "friction_coefficient": float(phys["friction_coefficient"]),
        "pitch_point_phase": geo["pitch_point_phase"],
        "gamma_start": c1 * s_a + c2 * (line - s_a),
        "gamma_slope": (c1 - c2) * pb,
    }
    kb, zr = float(phys["bearing_stiffness"]), float(phys["bearing_damping_ratio"])
    for tr in TRANSLATIONS:
        m = m1 if tr.endswith("1") else m2
        kappa = kb / (m * wn2)
        out[f"kappa_{tr}"] = kappa
        # ξ_ij = C_ij / (2 M_i ω_n) with C_ij = 2 ζ √(K_ij M_i): ξ_ij = ζ √κ_ij
        out[f"zeta_{tr}"] = zr * math.sqrt(kappa)
        out[f"clearance_{tr}"] = float(phys["bearing_clearance"]) / bc
    return out


_DEFAULTS = from_physical(_PHYS_DEFAULTS)

_PHYS_DOC = (
    "Tredgold virtual spur gears at the mean cone (MODELS.md §2.5 item 6): m_m = m (R_e − "
    "b/2)/R_e, R_i = m_m z_i/2, r_vi = R_i / cos δ_i (δ2 = Σ − δ1), base pitch p_b, line of "
    "action L_N, contact start s_A and pitch point s_P give φP = (s_P − s_A)/p_b and γ(θ) = "
    "M_e (R1 S1 cos δ1/I1 + R2 S2 cos δ2/I2) = γ0 + γ1 θ; solid steel disks of the mean pitch "
    "radius and `disk_thickness` (I = M R²/2) unless masses are given; M_e = M1 M2/(M1 + M2), "
    "ω_n² = K_m/M_e; κ_ij = K_b/(M_i ω_n²), ξ_ij = ζ_b √κ_ij (C = 2 ζ_b √(K_b M_i)); b, c, e_m "
    "divided by b_c; f_g = T_g/(M1 R1 ω_n² b_c), f_e = T_e/(M2 R2 ω_n² b_c), T_e = T_g z2/z1 "
    "unless given; η = M_e (R1²/I1 + R2²/I2), c_T = (ρ1 f_g + ρ2 f_e)/(f_g + f_e) with ρ_i = "
    "M_i R_i²/I_i. Seed values: m 4 mm, z 12/18, δ1 32°, αn 25°, K_m 1e9 N/m, b_c 1e-4 m, b 0.4, "
    "b_j 1, T_g 200 N m, E_m 2e-5 m; the rest documented defaults (MODELS.md §2.5 item 8): "
    "face 12 mm, 20 mm disks, K_b 5e8 N/m, ζ_b 0.03, k_a1 0.25, μ 0.05, ξ 0.07"
)


def _phys(name, meaning, unit, source=DOC, positive=True, nullable=False, maximum=None, **kw):
    return physical_input(
        name, meaning, unit, _PHYS_DEFAULTS[name], source, positive, nullable, maximum, **kw
    )


_S = f"{SEED}, §2 and Table 1"
_PHYSICAL = PhysicalInputs(
    parameters=[
        _phys("module", "m, module at the outer cone", "m", _S),
        _phys("teeth_pinion", "z1, pinion teeth", "-", _S),
        _phys("teeth_gear", "z2, gear teeth", "-", _S),
        _phys("pitch_angle_deg", "δ1, pinion pitch cone angle", "deg", _S, maximum=89.0),
        _phys(
            "shaft_angle_deg",
            "Σ, shaft angle (δ2 = Σ − δ1); the seed's δ1 = 32° with z 12/18 implies 84.6°, "
            "MODELS.md §2.5 item 7 keeps 90°",
            "deg",
            maximum=180.0,
        ),
        _phys("pressure_angle_deg", "αn, normal pressure angle", "deg", _S, maximum=89.0),
        _phys("addendum_coefficient", "h_a*, addendum in mean modules", "-", _S),
        _phys("face_width", "b_f, face width", "m"),
        _phys("density", "ρ, density of the gear material (steel)", "kg/m^3"),
        _phys("disk_thickness", "thickness of the solid disks that stand for the gears", "m"),
        _phys("pinion_mass", "M1; null: the steel disk's", "kg", nullable=True),
        _phys("gear_mass", "M2; null: the steel disk's", "kg", nullable=True),
        _phys("mesh_stiffness", "K_m, mean mesh stiffness", "N/m", _S),
        _phys("stiffness_amplitude", "k_a1, relative amplitude of K_n(t)", "-", positive=False),
        _phys("bearing_stiffness", "K_ij, bearing stiffness (all six directions)", "N/m"),
        _phys("bearing_damping_ratio", "ζ_b, C_ij = 2 ζ_b √(K_ij M_i)", "-", positive=False),
        _phys("mesh_damping_ratio", "ξ, C_n = 2 ξ √(K_m M_e)", "-", f"{SEED}, Table 2", False),
        _phys("characteristic_length", "b_c, characteristic length", "m", _S),
        _phys("half_backlash", "B, half backlash (b = B/b_c)", "m", _S, False),
        _phys("bearing_clearance", "B_j, bearing clearance (all six directions)", "m", _S, False),
        _phys("error_amplitude", "E_m, static transmission error amplitude", "m", _S, False),
        _phys("input_torque", "T_g, pinion (input) torque", "N m", _S, None),
        _phys("output_torque", "T_e; null: T_g z2/z1", "N m", nullable=True, positive=None),
        _phys("friction_coefficient", "μ, tooth-surface friction coefficient", "-", positive=False),
    ],
    convert=from_physical,
    produces=tuple(_DEFAULTS),
    doc=_PHYS_DOC,
)


def _p(name, meaning, unit, source, symbol="", **kw):
    return Parameter(name, meaning, unit, _DEFAULTS[name], source, symbol=symbol, **kw)


_POS = {"minimum": 0.0, "exclusive_minimum": True}
_NONNEG = {"minimum": 0.0}
_BEARING_PARAMS = []
for _t in TRANSLATIONS:
    _g = "pinion" if _t.endswith("1") else "gear"
    _BEARING_PARAMS += [
        _p(
            f"kappa_{_t}",
            f"k_{_t} = K / (M ω_n²), bearing stiffness in {_t[0]} of the {_g}",
            "-",
            f"{SEED}, §2 (k_ij); default {DOC}: K_b = 5e8 N/m",
            f"k{_t}",
            **_POS,
        ),
        _p(
            f"zeta_{_t}",
            f"ξ_{_t} = C / (2 M ω_n), bearing damping in {_t[0]} of the {_g}",
            "-",
            f"{SEED}, §2 (ξ_ij); default {DOC}: ζ_b = 0.03",
            f"ξ{_t}",
            **_NONNEG,
        ),
        _p(
            f"clearance_{_t}",
            f"b_j, bearing clearance in {_t[0]} of the {_g} (half-width of its dead zone)",
            "-",
            f"{SEED}, Table 1 (b_j = 1)",
            f"bj{_t}",
            **_NONNEG,
        ),
    ]

MODEL = Model(
    name="straight_bevel_7dof",
    title="Straight bevel gear pair, 7-DOF bending–torsion–axial model with tooth-surface "
    "friction, backlash and bearing clearance (seed 001; MODELS.md §2.6)",
    module=__name__,
    substep_calls=True,  # compiles faster, steps as fast (benchmarks/README.md)
    parameters=[
        _p(
            "zeta",
            "ξ = C_n / (2 M_e ω_n), mesh damping ratio",
            "-",
            f"{SEED}, Table 2 (0.06–0.08); default 0.07, MODELS.md §2.5 item 8",
            "ξ",
            **_NONNEG,
        ),
        Parameter(
            "omega",
            "ω = Ω / ω_n, mesh frequency ratio",
            "-",
            1.0,
            f"{SEED}, Fig. 2 (0.1–2.5)",
            symbol="ω",
            **_POS,
        ),
        _p(
            "backlash",
            "b = B / b_c, half backlash",
            "-",
            f"{SEED}, Table 1 (b = 0.4)",
            "b",
            **_NONNEG,
        ),
        _p(
            "stiffness_amplitude",
            "k_a1: K_n = K_m (1 + k_a1 cos(ωτ + φ1))",
            "-",
            f"{SEED}, §2 (k_a1); default {DOC}: 0.25 (0.2–0.3)",
            "ka1",
            **_NONNEG,
        ),
        Parameter(
            "mesh_phase",
            "φ1, phase of the stiffness and the error",
            "rad",
            0.0,
            f"{SEED}, §2 (φ1); default {DOC}: 0",
            symbol="φ1",
        ),
        _p(
            "error_amplitude",
            "e_m = E_m / b_c: ē(τ) = e_m cos(ωτ + φ1)",
            "-",
            f"{SEED}, Table 1 (E_m = 2e-5 m, b_c = 1e-4 m)",
            "em",
            **_NONNEG,
        ),
        _p(
            "force_pinion",
            "f_g = T_g / (M1 R1 ω_n² b_c)",
            "-",
            f"{SEED}, §2 (f_g); from T_g = 200 N m and the default masses",
            "fg",
        ),
        _p(
            "force_gear",
            "f_e = T_e / (M2 R2 ω_n² b_c)",
            "-",
            f"{SEED}, §2 (f_e); T_e = T_g z2/z1, MODELS.md §2.5 item 8",
            "fe",
        ),
        _p(
            "pressure_angle_deg",
            "αn, normal pressure angle",
            "deg",
            f"{SEED}, §2 (25°)",
            "αn",
            minimum=0.0,
            maximum=89.0,
        ),
        _p(
            "pitch_angle_deg",
            "δ1, pinion pitch cone angle",
            "deg",
            f"{SEED}, §2 (32°)",
            "δ1",
            minimum=0.0,
            maximum=89.0,
        ),
        _p("mass_ratio_pinion", "μ1 = M_e / M1", "-", f"{SEED}, §2; default {DOC}", "μ1", **_POS),
        _p("mass_ratio_gear", "μ2 = M_e / M2", "-", f"{SEED}, §2; default {DOC}", "μ2", **_POS),
        *_BEARING_PARAMS,
        Parameter(
            "friction",
            "λ: `kinematic` (approach/recess sign from the mesh phase, time events), "
            "`sliding_velocity` (λ = sgn x_n', a jump surface with saltation) or `none` (μ = 0)",
            "-",
            "kinematic",
            f"{SEED}, §2 (λ); MODELS.md §2.5 item 6 and §2.8",
            kind=CHOICE,
            choices=FRICTION_MODES,
        ),
        _p(
            "friction_coefficient",
            "μ, tooth-surface friction coefficient (ignored with friction: none)",
            "-",
            f"{SEED}, §2 (u); default {DOC}: 0.05 (0.05–0.1)",
            "μ",
            **_NONNEG,
        ),
        _p(
            "pitch_point_phase",
            "φP: λ = +1 for θ in [0, φP) (approach), −1 after",
            "-",
            "MODELS.md §2.5 item 6 (0.745 from the seed's geometry)",
            "φP",
            **_POS,
        ),
        _p(
            "gamma_start",
            "γ0 = γ(θ = 0), friction-arm factor at the tooth change",
            "-",
            "MODELS.md §2.5 items 5–6 (γ = M_e (R1 S1/I1 + R2 S2/I2), arms × cos δ_i)",
            "γ0",
        ),
        _p(
            "gamma_slope",
            "γ1: γ(θ) = γ0 + γ1 θ over the mesh cycle",
            "-",
            "MODELS.md §2.5 items 5–6",
            "γ1",
        ),
        _p(
            "eta",
            "η = M_e (R1²/I1 + R2²/I2), rotational share of x_n'' (2 for disks)",
            "-",
            "MODELS.md §2.5 item 5 (derived; the seed's 2)",
            "η",
            **_POS,
        ),
        Parameter(
            "friction_factor",
            "c_γ, factor of the friction term in x_n'' (derived 1, seed 2)",
            "-",
            1.0,
            "MODELS.md §2.5 item 5",
            symbol="cγ",
            **_NONNEG,
        ),
        _p(
            "torque_factor",
            "c_T, factor of a1 (f_g + f_e) in x_n'' (derived 2 for disks, seed 1)",
            "-",
            "MODELS.md §2.5 item 5",
            "cT",
            **_NONNEG,
        ),
        Parameter(
            "coefficients",
            "`derived` (η, c_γ, c_T and the z projection as given: the resolved equations) or "
            "`seed_literal` (the seed's 2 a1 (a1 + λ μ γ a4) F̄, a1 (f_g + f_e) and −a3 "
            "(z1'' − z2''): η 2, c_γ 2, c_T 1, s3 −1, whatever those parameters say)",
            "-",
            "derived",
            "MODELS.md §2.6 (seed-literal parameter set)",
            kind=CHOICE,
            choices=("derived", "seed_literal"),
        ),
        Parameter(
            "z_projection",
            "sign of a3 (z1'' − z2'') in x_n'': `consistent` (+, symmetric stiffness) or "
            "`seed_literal` (−, as the seed writes it)",
            "-",
            "consistent",
            "MODELS.md §2.5 item 4",
            kind=CHOICE,
            choices=("consistent", "seed_literal"),
        ),
    ],
    dim=_DIM,
    n_excitation=3,
    n_switch=16,
    switch_kinds=["kink"] * 14 + ["jump", "jump"],
    switch_names=[
        "drive_side_contact",
        "back_side_contact",
        *(f"bearing_{t}_{side}" for t in TRANSLATIONS for side in ("upper", "lower")),
        "mesh_phase",
        "sliding_velocity",
    ],
    step_scales=step_scales,
    observables=[
        "mesh_displacement",
        "mesh_velocity",
        "mesh_force",
        "friction_sign",
        "pinion_displacement",
        "gear_displacement",
        "pinion_tangential",
        "gear_tangential",
    ],
    observable_units=["b_c", "b_c ω_n", "M_e b_c ω_n²", "-", "b_c", "b_c", "b_c", "b_c"],
    observable_labels=["x_n", "x_n'", "F̄", "λ", "|r1|", "|r2|", "x1", "x2"],
    state_names=[*TRANSLATIONS, "xn", *(f"{t}_dot" for t in TRANSLATIONS), "xn_dot"],
    pack=pack,
    period=period,
    periodic_excitation=lambda params: True,
    default_initial_state=default_initial_state,
    derived=derived,
    cross_check=_cross_check,
    physical=_PHYSICAL,
)
