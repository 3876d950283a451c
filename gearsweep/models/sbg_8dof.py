"""8-DOF bending–torsion–axial spiral bevel gear pair with backlash (seed 000, §1.2–§1.4),
resolved as in MODELS.md §1.4–§1.5 and written as 7 dimensionless degrees of freedom.

Dimensional model (seed 000 §1.3, q = [Xp, Yp, Zp, θp, Xg, Yg, Zg, θg]) with the two slips
resolved (MODELS.md §1.4): the displacement projection uses the force direction cosines
(c_i := d_i) and r_p θ_p enters with the sign that makes the mesh stiffness positive,

    λn = d1 (Xp − Xg) − d2 (Yp − Yg) − d3 (Zp − Zg) + d3 (rp θp + rg θg) − en(t),
    d1 = sin αn cos δp + cos αn sin βm sin δp,   d2 = sin αn sin δp − cos αn sin βm cos δp,
    d3 = cos αn cos βm                          (|d| = 1 identically),

so that the potential ½ k_h f(λn)² gives exactly the seed's forces F = (−d1, d2, d3) Fn on the
pinion, their negatives on the gear and the torques −Fz rp, −Fz rg. The rigid rotation (the
combination of θp, θg that leaves λn unchanged) is eliminated by taking λ itself as a
coordinate. Dimensionless (seed 000 §1.4: lengths / b_c, τ = ω_n t, ω_n² = k_m / m_e):

    F̄  = κh(τ) f(λ) + 2 ζh λ'                                  (dimensionless mesh force)
    q_i'' = −2 ζ_i q_i' − κ_i q_i − g_i μ_i F̄                  (six translations)
    w''  = ρp (fm + fv_p(τ)) + ρg (fg + fv_g(τ)) − d3 F̄       (w = (rp θp + rg θg) / b_c)
    λ''  = Σ_i g_i q_i'' + d3 w'' + fe(τ)                      (fe = −ē'')

with q = (xp, yp, zp, xg, yg, zg), g = (d1, −d2, −d3, −d1, d2, d3) (so that
λ = Σ g_i q_i + d3 w − ē), μ_i = μp = m_e/m_p for the pinion and μg = m_e/m_g for the gear,
ρp = m_e rp²/Jp, ρg = 1 − ρp. The fluctuating torque fv(τ) acts on the pinion alone
(``load_fluctuation: pinion``, fv_p = fv, fv_g = 0: the seed's T_p(t) against a constant load
T_g = T_pm rg/rp) or as a mesh force on both gears (``mesh``, fv_p = fv_g = fv, T_gv = T_pv
rg/rp: the reduced equation's fv). fg = T_g/(rg m_e b_c ω_n²) is the gear load, equal to fm
when balanced (null). The translational accelerations are substituted into the λ equation, so
no mass matrix is solved: λ'' = Σ g_i (−2 ζ_i q_i' − κ_i q_i) − C F̄ + d3 W(τ) + fe(τ) with
C = Σ g_i² μ_i + d3² = μp + μg + d3² and W = ρp (fm + fv_p) + ρg (fg + fv_g).

State y = (xp, yp, zp, xg, yg, zg, λ, and their τ-derivatives). Two switching functions
g0 = λ − b, g1 = λ + b (kinks: the field is continuous, damping is never gated). With rigid
bearings the translations vanish and λ'' + d3² (κh f(λ) + 2 ζh λ') = d3 W(τ) + fe(τ): the
reduced model ``sbg_mesh`` with d3 → d3², fm → d3 fm, fv → d3 ρp fv (pinion) or d3 fv (mesh),
the same error harmonics, ζh and b (docs/models/sbg_8dof.md).
"""

from __future__ import annotations

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models import sbg_mesh as sm
from gearsweep.models.base import (
    CHOICE,
    Model,
    Parameter,
    PhysicalInputs,
)
from gearsweep.models.terms import cosine_series, dead_zone

SEED = "seed 000 (spiral bevel, stochastic backlash)"
DOC = "MODELS.md §1.7 (documented default)"

#: translations in state order, and the gear each belongs to
TRANSLATIONS = ("xp", "yp", "zp", "xg", "yg", "zg")
_N = 6  # translations
_DIM = 14  # the Model declares it (MODEL.dim); private here
_LAM = 6  # index of λ; velocities at +7

# Layout of the packed parameter vector p (pack() and the numba functions).
(_ZETA, _B, _OMEGA, _OMEGA_F, _NK, _NF, _NE, _KMEAN, _W0, _FV_SHARE, _D3, _C) = range(12)
_G = 12  # g_i, 6 entries: ∂λ/∂q_i
_MU = _G + _N  # μ_i
_KAP = _MU + _N  # κ_i
_ZB = _KAP + _N  # ζ_i
_HEADER = _ZB + _N


# ----------------------------------------------------------------------------- numba functions


@kernel_inline
def excitation(tau, p, e):
    """e[0] = κh(τ), e[1] = W(τ) = ρp (fm + fv_p) + ρg (fg + fv_g) (the drive of w''),
    e[2] = fe(τ) = −ē''(τ)."""
    omega = p[_OMEGA]
    omega_f = p[_OMEGA_F]
    nk = int(p[_NK])
    nf = int(p[_NF])
    ne = int(p[_NE])
    kappa, j = cosine_series(p, _HEADER, nk, omega, tau, p[_KMEAN])
    fv, j = cosine_series(p, j, nf, omega_f, tau, 0.0)
    fe, j = cosine_series(p, j, ne, omega, tau, 0.0)  # amplitudes × (r ωh)² in pack()
    e[0] = kappa
    e[1] = p[_W0] + p[_FV_SHARE] * fv
    e[2] = fe


@kernel_inline
def _branch(lam, b, s):
    """(f(λ), f'(λ)) on the branch selected by the signs s (seed 000 §1.2)."""
    return dead_zone(lam, b, s[0], s[1])


@kernel_inline
def rhs(y, e, p, s, dy):
    """Positions' derivatives are the velocities; translational accelerations from the bearing
    springs, dampers and the mesh force; λ'' with those accelerations substituted."""
    f, _ = _branch(y[_LAM], p[_B], s)
    force = e[0] * f + 2.0 * p[_ZETA] * y[_LAM + 7]
    acc = 0.0
    for i in range(_N):
        gi = p[_G + i]
        a = -2.0 * p[_ZB + i] * y[7 + i] - p[_KAP + i] * y[i] - gi * p[_MU + i] * force
        dy[i] = y[7 + i]
        dy[7 + i] = a
        acc += gi * a
    d3 = p[_D3]
    dy[_LAM] = y[_LAM + 7]
    dy[_LAM + 7] = acc + d3 * (e[1] - d3 * force) + e[2]


@kernel_inline
def jacobian(y, e, p, s, jac):
    """d rhs / d y on branch s: 7 identity entries, two per translation row plus its two mesh
    entries, and the λ'' row (the rest zero)."""
    _, df = _branch(y[_LAM], p[_B], s)
    kf = e[0] * df
    z2 = 2.0 * p[_ZETA]
    jac[:, :] = 0.0  # a fill: ~1.5x faster than an element loop (59 non-zeros of 196)
    for i in range(_N + 1):
        jac[i, 7 + i] = 1.0
    row = _LAM + 7
    for i in range(_N):
        gm = p[_G + i] * p[_MU + i]
        kap = p[_KAP + i]
        zb2 = 2.0 * p[_ZB + i]
        jac[7 + i, i] = -kap
        jac[7 + i, 7 + i] = -zb2
        jac[7 + i, _LAM] = -gm * kf
        jac[7 + i, row] = -gm * z2
        gi = p[_G + i]
        jac[row, i] = -gi * kap
        jac[row, 7 + i] = -gi * zb2
    c = p[_C]
    jac[row, _LAM] = -c * kf
    jac[row, row] = -c * z2


@kernel_inline
def switching(tau, y, p, g):
    """g = (λ − b, λ + b)."""
    g[0] = y[_LAM] - p[_B]
    g[1] = y[_LAM] + p[_B]


@kernel_inline
def observables(tau, y, e, p, out):
    """λ, λ', mesh force F̄ = κh f(λ) + 2 ζh λ', |(xp, yp, zp)|, |(xg, yg, zg)|, the pinion's
    axial displacement yp and the gear's axial displacement xg."""
    lam = y[_LAM]
    b = p[_B]
    f = lam - b if lam > b else (lam + b if lam < -b else 0.0)
    out[0] = y[_LAM]
    out[1] = y[_LAM + 7]
    out[2] = e[0] * f + 2.0 * p[_ZETA] * y[_LAM + 7]
    out[3] = math.sqrt(y[0] * y[0] + y[1] * y[1] + y[2] * y[2])
    out[4] = math.sqrt(y[3] * y[3] + y[4] * y[4] + y[5] * y[5])
    out[5] = y[1]
    out[6] = y[3]


# ------------------------------------------------------------------------------ Python side


def direction_cosines(params: dict) -> tuple[float, float, float]:
    """(d1, d2, d3) of the line of action from αn, βm, δp (seed 000 §1.2, F_x, F_y, F_z)."""
    a = math.radians(float(params["pressure_angle_deg"]))
    b = math.radians(float(params["spiral_angle_deg"]))
    d = math.radians(float(params["pitch_angle_deg"]))
    d1 = math.sin(a) * math.cos(d) + math.cos(a) * math.sin(b) * math.sin(d)
    d2 = math.sin(a) * math.sin(d) - math.cos(a) * math.sin(b) * math.cos(d)
    d3 = math.cos(a) * math.cos(b)
    return d1, d2, d3


def coupling(params: dict) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(g, μ, κ, ζ) per translation, in state order xp, yp, zp, xg, yg, zg."""
    d1, d2, d3 = direction_cosines(params)
    g = np.array([d1, -d2, -d3, -d1, d2, d3])
    mu_p, mu_g = float(params["mass_ratio_pinion"]), float(params["mass_ratio_gear"])
    mu = np.array([mu_p] * 3 + [mu_g] * 3)
    kappa = np.array([float(params[f"kappa_{t}"]) for t in TRANSLATIONS])
    zeta = np.array([float(params[f"zeta_{t}"]) for t in TRANSLATIONS])
    return g, mu, kappa, zeta


def _gear_load(params: dict) -> float:
    fg = params.get("gear_load")
    return float(params["force_mean"]) if fg is None else float(fg)


def _drive(params: dict) -> tuple[float, float]:
    """(W0, share): W(τ) = W0 + share · fv(τ), the drive of w''."""
    rho_p = float(params["inertia_share_pinion"])
    w0 = rho_p * float(params["force_mean"]) + (1.0 - rho_p) * _gear_load(params)
    share = rho_p if params["load_fluctuation"] == "pinion" else 1.0
    return w0, share


def pack(params: dict) -> np.ndarray:
    """Flat float64 parameter vector for the numba functions (layout at the top of the file)."""
    w = float(params["omega"])
    kappa_mean, kh = sm.stiffness_terms(params)
    fh = [tuple(map(float, h)) for h in params["force_harmonics"]]
    eh = [tuple(map(float, h)) for h in params["error_harmonics"]]
    g, mu, kappa, zeta = coupling(params)
    d3 = float(g[5])
    w0, share = _drive(params)
    head = [
        float(params["zeta"]),
        float(params["backlash"]),
        w,
        sm._omega_force(params),
        float(len(kh)),
        float(len(fh)),
        float(len(eh)),
        kappa_mean,
        w0,
        share,
        d3,
        float(np.sum(g * g * mu) + d3 * d3),
    ]
    p = head + list(g) + list(mu) + list(kappa) + list(zeta)
    for a, phi in kh + fh:
        p += [a, phi]
    for r, (amp, phi) in enumerate(eh, start=1):
        p += [amp * (r * w) ** 2, phi]
    return np.asarray(p, dtype=np.float64)


def stiffness_matrix(params: dict, kappa_h: float) -> np.ndarray:
    """A (7, 7) of the undamped linear system in contact, q'' = −A q for q = (translations, λ)
    with mesh stiffness κh = ``kappa_h`` (a shifted λ absorbs b)."""
    g, mu, kappa, _ = coupling(params)
    d3 = float(g[5])
    A = np.zeros((7, 7))
    A[:6, :6] = np.diag(kappa)
    A[:6, 6] = g * mu * kappa_h
    A[6, :6] = g * kappa
    A[6, 6] = (np.sum(g * g * mu) + d3 * d3) * kappa_h
    return A


def natural_frequencies(params: dict, kappa_h: float | None = None) -> np.ndarray:
    """The 7 undamped natural frequencies in contact (ascending), at the mean mesh stiffness
    unless ``kappa_h`` is given. A is similar to a symmetric positive definite matrix, so its
    eigenvalues are real and positive."""
    if kappa_h is None:
        kappa_h = sm.stiffness_terms(params)[0]
    lam = np.linalg.eigvals(stiffness_matrix(params, kappa_h))
    return np.sort(np.sqrt(np.abs(lam.real)))


def _kappa_max(params: dict) -> float:
    if params.get("stiffness_table") is not None:
        return max(float(v) for _, v in params["stiffness_table"])
    return 1.0 + sum(abs(float(a)) for a, _ in params["stiffness_harmonics"])


def step_scales(params: dict) -> tuple[float, int]:
    """(ω_max, S): the fastest undamped frequency of the linear system in contact at the
    stiffest mesh, and the highest excitation harmonic order (as in sbg_mesh)."""
    omega_max = float(natural_frequencies(params, _kappa_max(params))[-1])
    _, order = sm.step_scales(params)
    return omega_max, order


def default_initial_state(params: dict) -> np.ndarray:
    """Static equilibrium in contact at the mean mesh stiffness and the mean load: the mean
    mesh force F̄s = W0/d3 (from λ'' = 0), f(λ) = F̄s/κ_mean, q_i = −g_i μ_i F̄s/κ_i, at rest."""
    g, mu, kappa, _ = coupling(params)
    kappa_mean, _ = sm.stiffness_terms(params)
    w0, _ = _drive(params)
    force = w0 / float(g[5])
    b = float(params["backlash"])
    f = force / kappa_mean
    lam = b + f if f > 0.0 else (-b + f if f < 0.0 else 0.0)
    y = np.zeros(_DIM)
    y[:6] = -g * mu * force / kappa
    y[_LAM] = lam
    return y


def derived(params: dict) -> dict:
    d1, d2, d3 = direction_cosines(params)
    out = {"d1": d1, "d2": d2, "d3": d3, "rho_gear": 1.0 - float(params["inertia_share_pinion"])}
    for k, w in enumerate(natural_frequencies(params), start=1):
        out[f"omega_{k}"] = float(w)
    return out


def _cross_check(params: dict) -> str | None:
    if direction_cosines(params)[2] <= 1e-9:
        return "d3 = cos αn cos βm must be > 0 (αn and βm below 90°)"
    table = params.get("stiffness_table")
    if table is not None:
        if params["stiffness_harmonics"]:
            return (
                "`stiffness_table` replaces `stiffness_harmonics`: give stiffness_harmonics: [] "
                "with it"
            )
        if min(float(v) for _, v in table) <= 0.0:
            return "`stiffness_table` values are mesh stiffnesses κh and must be > 0"
    if float(params["table_harmonics"]) != int(params["table_harmonics"]):
        return "`table_harmonics` must be a whole number"
    return None


# ------------------------------------------------------------ documented defaults (physical)


def documented_geometry() -> dict:
    """MODELS.md §1.7: seed 003's pair (z 12/48, module 5 mm, face 37.1 mm, αn 20°, βm 35°),
    steel (7850 kg/m³) pinion cylinder rp × (face cos δp) and gear disk rg × 25 mm."""
    zp, zg, module, face, rho = 12, 48, 5e-3, 37.1e-3, 7850.0
    delta = math.atan(zp / zg)
    r_outer = math.hypot(zp * module / 2, zg * module / 2)
    r_mean = r_outer - face / 2
    rp, rg = r_mean * math.sin(delta), r_mean * math.cos(delta)
    mp = rho * math.pi * rp**2 * face * math.cos(delta)
    mg = rho * math.pi * rg**2 * 25e-3
    return {
        "pitch_angle_deg": math.degrees(delta),
        "pinion_radius": rp,
        "gear_radius": rg,
        "pinion_mass": mp,
        "gear_mass": mg,
        "pinion_inertia": 0.5 * mp * rp**2,
        "gear_inertia": 0.5 * mg * rg**2,
    }


_GEOM = documented_geometry()
_KM = 6.0e8  # N/m, MODELS.md §1.7
_KB = 5.0e8  # N/m, the middle row of MODELS.md §1.8 (range 1e8–1e9)
_ZB_DEFAULT = 0.03  # mid of MODELS.md §1.7's 0.02–0.05
_BC = 1.0e-5  # m, characteristic length (10 µm)
_PHYS_DEFAULTS = {
    **{k: v for k, v in _GEOM.items() if k != "pitch_angle_deg"},
    "mesh_stiffness": _KM,
    **{f"bearing_stiffness_{t}": _KB for t in TRANSLATIONS},
    **{f"bearing_damping_ratio_{t}": _ZB_DEFAULT for t in TRANSLATIONS},
    "mesh_damping_ratio": 0.05,
    "characteristic_length": _BC,
    "half_backlash": 0.9 * _BC,
    # T_pm = fm m_e b_c ω_n² r_p = fm k_m b_c r_p with the seed's fm = 0.5, fv = 2.092
    "mean_torque": 0.5 * _KM * _BC * _GEOM["pinion_radius"],
    "torque_amplitude": 2.092 * _KM * _BC * _GEOM["pinion_radius"],
    "pressure_angle_deg": 20.0,
    "spiral_angle_deg": 35.0,
    "pitch_angle_deg": _GEOM["pitch_angle_deg"],
}


def from_physical(phys: dict) -> dict:
    """Physical inputs (SI) -> dimensionless parameters (seed 000 §1.4 definitions)."""
    mp, mg = phys["pinion_mass"], phys["gear_mass"]
    jp, jg = phys["pinion_inertia"], phys["gear_inertia"]
    rp, rg = phys["pinion_radius"], phys["gear_radius"]
    me = jp * jg / (rp**2 * jg + rg**2 * jp)
    km = phys["mesh_stiffness"]
    wn2 = km / me  # ω_n², so m_e ω_n² = k_m
    bc = phys["characteristic_length"]
    out = {
        "mass_ratio_pinion": me / mp,
        "mass_ratio_gear": me / mg,
        "inertia_share_pinion": me * rp**2 / jp,
        "zeta": phys["mesh_damping_ratio"],
        "backlash": phys["half_backlash"] / bc,
        "force_mean": phys["mean_torque"] / (me * bc * wn2 * rp),
        "force_harmonics": [[phys["torque_amplitude"] / (me * bc * wn2 * rp), 0.0]],
        "pressure_angle_deg": phys["pressure_angle_deg"],
        "spiral_angle_deg": phys["spiral_angle_deg"],
        "pitch_angle_deg": phys["pitch_angle_deg"],
    }
    for t in TRANSLATIONS:
        m = mp if t.endswith("p") else mg
        out[f"kappa_{t}"] = phys[f"bearing_stiffness_{t}"] / (m * wn2)
        out[f"zeta_{t}"] = phys[f"bearing_damping_ratio_{t}"]
    return out


_DEFAULTS = from_physical(_PHYS_DEFAULTS)

_PHYS_DOC = (
    "m_e = Jp Jg / (rp² Jg + rg² Jp), ω_n² = k_m / m_e (seed 000 §1.4); μp = m_e/m_p, "
    "μg = m_e/m_g, ρp = m_e rp²/Jp; κ_ij = k_ij / (m_j ω_n²); ζ_ij, ζh as given; "
    "b = b_m / b_c; fm = T_pm / (m_e b_c ω_n² rp), fv = [[T_pv / (m_e b_c ω_n² rp), 0]] "
    "(one harmonic, phase 0); angles as given. Defaults (MODELS.md §1.7): seed 003's "
    "geometry and steel masses, k_m = 6e8 N/m, k_ij = 5e8 N/m, ζ_ij = 0.03, b_c = 10 µm, "
    "b_m = 9 µm, T_pm = 0.5 k_m b_c rp, T_pv = 2.092 k_m b_c rp: they convert to the "
    "dimensionless defaults"
)


def _phys(name, meaning, unit, positive=True, maximum=None):
    return Parameter(
        name,
        meaning,
        unit,
        _PHYS_DEFAULTS[name],
        f"{SEED}, §1.3/§1.4; default {DOC}",
        minimum=0.0 if positive is not None else None,
        exclusive_minimum=bool(positive),
        maximum=maximum,
    )


_PHYSICAL = PhysicalInputs(
    parameters=[
        _phys("pinion_mass", "m_p, pinion mass", "kg"),
        _phys("gear_mass", "m_g, gear mass", "kg"),
        _phys("pinion_inertia", "J_p, pinion polar moment of inertia", "kg m^2"),
        _phys("gear_inertia", "J_g, gear polar moment of inertia", "kg m^2"),
        _phys("pinion_radius", "r_p, pinion mean contact radius", "m"),
        _phys("gear_radius", "r_g, gear mean contact radius", "m"),
        _phys("mesh_stiffness", "k_m, mean mesh stiffness", "N/m"),
        *[
            _phys(
                f"bearing_stiffness_{t}",
                f"k_{t}, bearing stiffness in {t[0]} of the {'pinion' if t[1] == 'p' else 'gear'}",
                "N/m",
            )
            for t in TRANSLATIONS
        ],
        *[
            _phys(f"bearing_damping_ratio_{t}", f"ζ_{t} = c_{t} / (2 m_j ω_n)", "-", False)
            for t in TRANSLATIONS
        ],
        _phys("mesh_damping_ratio", "ζh = c_h / (2 m_e ω_n)", "-", False),
        _phys("characteristic_length", "b_c, characteristic length", "m"),
        _phys("half_backlash", "b_m, half of the mean normal backlash", "m", False),
        _phys("mean_torque", "T_pm, mean pinion torque", "N m", None),
        _phys("torque_amplitude", "T_pv amplitude (one harmonic at ωF)", "N m", False),
        _phys("pressure_angle_deg", "αn, normal pressure angle", "deg", False, 90.0),
        _phys("spiral_angle_deg", "βm, mean spiral angle", "deg", False, 90.0),
        _phys("pitch_angle_deg", "δp, pinion pitch cone angle", "deg", False, 90.0),
    ],
    convert=from_physical,
    produces=tuple(_DEFAULTS),
    doc=_PHYS_DOC,
)


def _p(name, meaning, unit, source, symbol="", **kw):
    return Parameter(name, meaning, unit, _DEFAULTS[name], source, symbol=symbol, **kw)


_BEARING_PARAMS = []
for _t in TRANSLATIONS:
    _gear = "pinion" if _t[1] == "p" else "gear"
    _BEARING_PARAMS.append(
        _p(
            f"kappa_{_t}",
            f"κ_{_t} = k_{_t} / (m_j ω_n²), bearing stiffness in {_t[0]} of the {_gear}",
            "-",
            f"{SEED}, §1.3/§1.4; default {DOC}: k = 5e8 N/m (middle of 1e8–1e9)",
            symbol=f"κ{_t}",
            minimum=0.0,
            exclusive_minimum=True,
        )
    )
for _t in TRANSLATIONS:
    _gear = "pinion" if _t[1] == "p" else "gear"
    _BEARING_PARAMS.append(
        _p(
            f"zeta_{_t}",
            f"ζ_{_t} = c_{_t} / (2 m_j ω_n), bearing damping ratio in {_t[0]} of the {_gear}",
            "-",
            f"{SEED}, §1.3/§1.4; default {DOC}: 0.03 (middle of 0.02–0.05)",
            symbol=f"ζ{_t}",
            minimum=0.0,
        )
    )

_MESH = {p.name: p for p in sm.MODEL.parameters}


def _from_mesh(name: str) -> Parameter:
    """sbg_mesh's parameter of the same name and meaning (same default and source)."""
    return _MESH[name]


_ANGLE = {"minimum": 0.0, "maximum": 90.0}

MODEL = Model(
    name="sbg_8dof",
    title="Spiral bevel gear pair, 8-DOF bending–torsion–axial model with backlash, resolved to "
    "7 DOF (seed 000, §1.2–§1.4; MODELS.md §1.5)",
    module=__name__,
    substep_calls=True,  # compiles faster, steps as fast (benchmarks/README.md)
    parameters=[
        _from_mesh("zeta"),
        _p(
            "pressure_angle_deg",
            "αn, normal pressure angle",
            "deg",
            f"{SEED}, §1.2; default {DOC} (seed 003 Table 1)",
            "αn",
            **_ANGLE,
        ),
        _p(
            "spiral_angle_deg",
            "βm, mean spiral angle at mid face width",
            "deg",
            f"{SEED}, §1.2; default {DOC} (seed 003 Table 1)",
            "βm",
            **_ANGLE,
        ),
        _p(
            "pitch_angle_deg",
            "δp, pinion pitch cone angle",
            "deg",
            f"{SEED}, §1.2; default {DOC} (atan(12/48), seed 003's z 12/48)",
            "δp",
            **_ANGLE,
        ),
        _p(
            "mass_ratio_pinion",
            "μp = m_e / m_p",
            "-",
            f"{SEED}, §1.3/§1.4; default {DOC} (steel cylinder pinion)",
            "μp",
            minimum=0.0,
            exclusive_minimum=True,
        ),
        _p(
            "mass_ratio_gear",
            "μg = m_e / m_g",
            "-",
            f"{SEED}, §1.3/§1.4; default {DOC} (steel disk gear)",
            "μg",
            minimum=0.0,
            exclusive_minimum=True,
        ),
        _p(
            "inertia_share_pinion",
            "ρp = m_e rp² / Jp (ρg = 1 − ρp)",
            "-",
            f"{SEED}, §1.4 (m_e); default {DOC}",
            "ρp",
            minimum=0.0,
            maximum=1.0,
        ),
        *_BEARING_PARAMS,
        _from_mesh("stiffness_harmonics"),
        _from_mesh("stiffness_table"),
        _from_mesh("table_harmonics"),
        _from_mesh("force_mean"),
        _from_mesh("force_harmonics"),
        Parameter(
            "load_fluctuation",
            "where fv acts: `pinion` (pinion torque T_p(t) against a constant load, the "
            "seed's T_p; λ gets ρp fv) or `mesh` (a mesh force on both gears, T_gv = T_pv "
            "rg/rp; λ gets fv, the reduced equation's)",
            "-",
            "pinion",
            f"{SEED}, §1.3 (T_g(t) never given); MODELS.md §1.4 item 3",
            kind=CHOICE,
            choices=("pinion", "mesh"),
        ),
        Parameter(
            "gear_load",
            "fg = T_g / (rg m_e b_c ω_n²), mean gear load torque; null: balanced, fg = fm",
            "-",
            None,
            f"{SEED}, §1.3 (T_g); MODELS.md §1.4 item 2 (static balance T_g = T_pm rg/rp)",
            nullable=True,
            symbol="fg",
        ),
        _from_mesh("error_harmonics"),
        _from_mesh("omega"),
        _from_mesh("omega_force"),
        _from_mesh("backlash"),
    ],
    dim=_DIM,
    n_excitation=3,
    n_switch=2,
    switch_kinds=["kink", "kink"],
    switch_names=["drive_side_contact", "back_side_contact"],
    step_scales=step_scales,
    excitation_orders=sm.excitation_orders,
    observables=[
        "mesh_displacement",
        "mesh_velocity",
        "mesh_force",
        "pinion_displacement",
        "gear_displacement",
        "pinion_axial",
        "gear_axial",
    ],
    observable_units=["b_c", "b_c ω_n", "m_e b_c ω_n²", "b_c", "b_c", "b_c", "b_c"],
    observable_labels=["λ", "λ'", "F̄", "|rp|", "|rg|", "yp", "xg"],
    state_names=[*TRANSLATIONS, "lambda", *(f"{t}_dot" for t in TRANSLATIONS), "lambda_dot"],
    pack=pack,
    period=sm.period,
    periodic_excitation=sm.periodic_excitation,
    default_initial_state=default_initial_state,
    derived=derived,
    cross_check=_cross_check,
    physical=_PHYSICAL,
)
