"""Spur gear pair, 3 DOF (two bearing displacements and the mesh deflection) with backlash and
bearing clearance (seed 004; resolved form of MODELS.md §5.4 item 3).

Dimensional equations (seed 004, signs kept), with the mesh deflection defined as
δ = x + y1 − y2 − e (MODELS.md §5.4 item 1: this makes the stiffness matrix symmetric, the
seed's δ = x − y1 + y2 − e does not):

    m1 ÿ1 + c_b1 ẏ1 + c_h δ̇ + k_b1 f_b1(y1) + k_h f_h(δ) = F_b1
    m2 ÿ2 + c_b2 ẏ2 − c_h δ̇ + k_b2 f_b2(y2) − k_h f_h(δ) = F_b2
    m_c ẍ + c_h δ̇ + k_h f_h(δ) = F_m + F_aT,      m_c = I1 I2 / (I1 r2² + I2 r1²)

with the dead zones f(u; c) = u − c (u > c), 0 (|u| ≤ c), u + c (u < −c) of half backlash b
(mesh) and bearing clearances b1, b2. Substituting δ̈ = ẍ + ÿ1 − ÿ2 − ë and scaling lengths by
b_c and time by ω_n = √(k_hm/m_c) (τ = ω_n t) gives, with μ_i = m_c/m_i, ζh = c_h/(2 m_c ω_n),
κh(τ) = k_h/k_hm = κ̄ + Σ a_r cos(r ω τ + φ_r) and the state z = (y1, y1', y2, y2', δ, δ')/b_c:

    z1' = z2,   z3' = z4,   z5' = z6
    z2' = R1 − μ1 M
    z4' = R2 + μ2 M
    z6' = F'm + F'aT(τ) − ē''(τ) − (1 + μ1 + μ2) M + R1 − R2          (coupling: full)
    M  = 2 ζh z6 + κh(τ) f_h(z5)                      (mesh force / (m_c b_c ω_n²))
    R1 = −2 ζ11 z2 − k11 f_b1(z1) + F'b1               (bearing 1 force / (m1 b_c ω_n²))
    R2 = −2 ζ22 z4 − k22 f_b2(z3) + F'b2

i.e. the seed's ζ13 = μ1 ζh, ζ23 = μ2 ζh, ζ33 = (1 + μ1 + μ2) ζh, k13 = μ1 κh, k23 = μ2 κh,
k33 = (1 + μ1 + μ2) κh, k11 = k_b1/(m1 ω_n²), ζ11 = c_b1/(2 m1 ω_n); R1 − R2 are the bracketed
terms the seed's own z6 equation drops. The static transmission error
ē(τ) = Σ E_r cos(r ω τ + φ_r) enters as −ē'' = Σ E_r (r ω)² cos(r ω τ + φ_r) and the torque
fluctuation as F'aT(τ) = Σ A_r cos(r ω τ + φ_r), both at the mesh frequency ω.

``coupling: seed_literal`` integrates the seed's own state-space form (seed 004 / MODELS.md
§5.2): linear bearings (k11 z1 and k22 z3 instead of the dead zones; the bearing clearances
are not used and the four bearing switching functions are held at +1, so they never cross) and
the z6 equation without the bracket R1 − R2, so the mesh equation is autonomous (an sbg_mesh
equation with ζ33 and k33) and the bearings are driven by it. The seed's z5 is the torsional
coordinate p with no transmission error in it; this variant keeps the −ē'' term in z6 (z5 read
as p − e, as sbg_mesh does), so with ``error_harmonics: []`` it is the seed's form exactly.

Six switching functions, all kinks (the field is continuous, damping is never gated):
g = (z5 − b, z5 + b, z1 − b1, z1 + b1, z3 − b2, z3 + b2); branch signs s = sign g.
"""

from __future__ import annotations

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import CHOICE, HARMONICS, Model, Parameter, PhysicalInputs
from gearsweep.models.terms import cosine_series, dead_zone

SEED = "seed 004 (spur gear 3-DOF, bearing clearance)"
DEFAULTS = "MODELS.md §5.4 item 4 (documented default; the seed gives no numbers)"
PHYS = "docs/models/spur_3dof.md (documented plausible gear pair; the seed gives no numbers)"
COUPLINGS = ("full", "seed_literal")

# Layout of the packed parameter vector p (kept in one place: pack() and the numba functions).
(
    _MODE,
    _MU1,
    _MU2,
    _K11,
    _K22,
    _ZH,
    _Z11,
    _Z22,
    _B,
    _B1,
    _B2,
    _FM,
    _FB1,
    _FB2,
    _OMEGA,
    _NK,
    _NF,
    _NE,
    _KMEAN,
) = range(19)
_HEADER = 19


@kernel_inline
def excitation(tau, p, e):
    """e[0] = κh(τ) (dimensionless mesh stiffness), e[1] = F'm + F'aT(τ) − ē''(τ)."""
    omega = p[_OMEGA]
    nk = int(p[_NK])
    nf = int(p[_NF])
    ne = int(p[_NE])
    kappa, j = cosine_series(p, _HEADER, nk, omega, tau, p[_KMEAN])
    force, j = cosine_series(p, j, nf, omega, tau, p[_FM])
    force, j = cosine_series(p, j, ne, omega, tau, force)  # −ē'': amplitudes × (r ω)² in pack()
    e[0] = kappa
    e[1] = force


@kernel_inline
def rhs(y, e, p, s, dy):
    """The resolved equations of the module docstring (or the seed's form, seed_literal)."""
    mu1 = p[_MU1]
    mu2 = p[_MU2]
    fh, _ = dead_zone(y[4], p[_B], s[0], s[1])
    if p[_MODE] > 0.5:  # seed_literal: linear bearings
        fb1 = y[0]
        fb2 = y[2]
    else:
        fb1, _ = dead_zone(y[0], p[_B1], s[2], s[3])
        fb2, _ = dead_zone(y[2], p[_B2], s[4], s[5])
    mesh = 2.0 * p[_ZH] * y[5] + e[0] * fh
    r1 = -2.0 * p[_Z11] * y[1] - p[_K11] * fb1 + p[_FB1]
    r2 = -2.0 * p[_Z22] * y[3] - p[_K22] * fb2 + p[_FB2]
    dy[0] = y[1]
    dy[1] = r1 - mu1 * mesh
    dy[2] = y[3]
    dy[3] = r2 + mu2 * mesh
    dy[4] = y[5]
    acc = e[1] - (1.0 + mu1 + mu2) * mesh
    if p[_MODE] < 0.5:
        acc += r1 - r2
    dy[5] = acc


@kernel_inline
def jacobian(y, e, p, s, jac):
    """d rhs / d z on the branch s (slopes 1 in contact, 0 in a dead zone)."""
    mu1 = p[_MU1]
    mu2 = p[_MU2]
    _, dfh = dead_zone(y[4], p[_B], s[0], s[1])
    literal = p[_MODE] > 0.5
    if literal:
        dfb1 = 1.0
        dfb2 = 1.0
    else:
        _, dfb1 = dead_zone(y[0], p[_B1], s[2], s[3])
        _, dfb2 = dead_zone(y[2], p[_B2], s[4], s[5])
    for i in range(6):
        for j in range(6):
            jac[i, j] = 0.0
    jac[0, 1] = 1.0
    jac[2, 3] = 1.0
    jac[4, 5] = 1.0
    # d mesh / d z5 = κh f_h', d mesh / d z6 = 2 ζh
    km = e[0] * dfh
    cm = 2.0 * p[_ZH]
    # R1: d/dz1 = −k11 f_b1', d/dz2 = −2 ζ11; R2 likewise in z3, z4
    k1 = -p[_K11] * dfb1
    c1 = -2.0 * p[_Z11]
    k2 = -p[_K22] * dfb2
    c2 = -2.0 * p[_Z22]
    jac[1, 0] = k1
    jac[1, 1] = c1
    jac[1, 4] = -mu1 * km
    jac[1, 5] = -mu1 * cm
    jac[3, 2] = k2
    jac[3, 3] = c2
    jac[3, 4] = mu2 * km
    jac[3, 5] = mu2 * cm
    w = 1.0 + mu1 + mu2
    jac[5, 4] = -w * km
    jac[5, 5] = -w * cm
    if not literal:
        jac[5, 0] = k1
        jac[5, 1] = c1
        jac[5, 2] = -k2
        jac[5, 3] = -c2


@kernel_inline
def switching(tau, y, p, g):
    """g = (δ − b, δ + b, y1 − b1, y1 + b1, y2 − b2, y2 + b2); the bearing ones are +1 in
    seed_literal (linear bearings: nothing to cross)."""
    g[0] = y[4] - p[_B]
    g[1] = y[4] + p[_B]
    if p[_MODE] > 0.5:
        g[2] = 1.0
        g[3] = 1.0
        g[4] = 1.0
        g[5] = 1.0
    else:
        g[2] = y[0] - p[_B1]
        g[3] = y[0] + p[_B1]
        g[4] = y[2] - p[_B2]
        g[5] = y[2] + p[_B2]


@kernel_inline
def _f(u, c):
    if u > c:
        return u - c
    if u < -c:
        return u + c
    return 0.0


@kernel_inline
def observables(tau, y, e, p, out):
    """out = (δ, δ', y1, y2, dynamic mesh force κh f_h(δ) + 2 ζh δ'), in units of b_c,
    b_c ω_n and k_hm b_c."""
    out[0] = y[4]
    out[1] = y[5]
    out[2] = y[0]
    out[3] = y[2]
    out[4] = e[0] * _f(y[4], p[_B]) + 2.0 * p[_ZH] * y[5]


# ----------------------------------------------------------------------------- Python side


def _literal(params: dict) -> bool:
    return params.get("coupling", "full") == "seed_literal"


def _harmonics(params: dict, name: str) -> list[tuple[float, float]]:
    return [(float(a), float(phi)) for a, phi in params[name]]


def pack(params: dict) -> np.ndarray:
    """Flat float64 parameter vector for the numba functions (layout at the top of the file)."""
    w = float(params["omega"])
    kh = _harmonics(params, "stiffness_harmonics")
    fh = _harmonics(params, "force_harmonics")
    eh = _harmonics(params, "error_harmonics")
    p = [
        1.0 if _literal(params) else 0.0,
        float(params["mass_ratio_1"]),
        float(params["mass_ratio_2"]),
        float(params["bearing_stiffness_1"]),
        float(params["bearing_stiffness_2"]),
        float(params["zeta_mesh"]),
        float(params["zeta_bearing_1"]),
        float(params["zeta_bearing_2"]),
        float(params["backlash"]),
        float(params["bearing_clearance_1"]),
        float(params["bearing_clearance_2"]),
        float(params["force_mean"]),
        float(params["bearing_load_1"]),
        float(params["bearing_load_2"]),
        w,
        float(len(kh)),
        float(len(fh)),
        float(len(eh)),
        _kappa_mean(),
    ]
    for a, phi in kh + fh:
        p += [a, phi]
    for r, (amp, phi) in enumerate(eh, start=1):
        p += [amp * (r * w) ** 2, phi]
    return np.asarray(p, dtype=np.float64)


def stiffness_matrix(params: dict, kappa: float) -> np.ndarray:
    """A with (z1, z3, z5)'' = −A (z1, z3, z5): the linear system with the mesh and both
    bearings in contact (dead zones removed), mesh stiffness κh = ``kappa``, no damping."""
    mu1, mu2 = float(params["mass_ratio_1"]), float(params["mass_ratio_2"])
    k11, k22 = float(params["bearing_stiffness_1"]), float(params["bearing_stiffness_2"])
    w = 1.0 + mu1 + mu2
    if _literal(params):
        return np.array([[k11, 0.0, mu1 * kappa], [0.0, k22, -mu2 * kappa], [0.0, 0.0, w * kappa]])
    return np.array(
        [[k11, 0.0, mu1 * kappa], [0.0, k22, -mu2 * kappa], [k11, -k22, w * kappa]], dtype=float
    )


def natural_frequencies(params: dict, kappa: float = 1.0) -> np.ndarray:
    """Undamped natural frequencies (ascending) of the linear system in full contact."""
    lam = np.linalg.eigvals(stiffness_matrix(params, kappa))
    return np.sqrt(np.sort(np.abs(lam.real)))


def _kappa_mean() -> float:
    return 1.0


def step_scales(params: dict) -> tuple[float, int]:
    """(ω_max, S): the fastest undamped frequency of the linear system in contact at the
    stiffest mesh κ̄ + Σ|a_r|, and the highest excitation harmonic (orders of ω)."""
    kappa_max = _kappa_mean() + sum(abs(a) for a, _ in _harmonics(params, "stiffness_harmonics"))
    omega_max = float(natural_frequencies(params, kappa_max)[-1])
    orders = [
        len(params["stiffness_harmonics"]),
        len(params["force_harmonics"]),
        len(params["error_harmonics"]),
    ]
    return omega_max, max(1, *orders)


def period(params: dict) -> float:
    """Forcing period 2π/ω: stiffness, torque fluctuation and error all run at ω."""
    return 2.0 * math.pi / float(params["omega"])


def excitation_orders(params: dict) -> list[tuple[str, float]]:
    """The mesh frequency ωh, the only excitation frequency (every harmonic is at r ωh)."""
    return [("ωh", 1.0)]


def _dead_zone_inverse(f: float, c: float) -> float:
    """A displacement u with f(u; c) = f: ±c + f in contact, 0 (centred) when f = 0."""
    if f > 0.0:
        return c + f
    if f < 0.0:
        return -c + f
    return 0.0


def static_equilibrium(params: dict) -> np.ndarray:
    """Static solution under the mean loads at the mean stiffness κ̄ = 1, zero velocities.

    The linear static system (z2' = z4' = z6' = 0) on the branch it ends on is solved in
    closed form: the z6 and z2, z4 equations give κ̄ f_h(δ) = F'm,
    k11 f_b1(y1) = F'b1 − μ1 F'm, k22 f_b2(y2) = F'b2 + μ2 F'm; each dead zone is then
    inverted on the side its force points to (drive-side mesh contact for F'm > 0; bearing 1
    loaded towards −y1 and bearing 2 towards +y2 by the mesh reaction when the bearing loads
    are zero). A dead zone carrying no force is centred (y = 0); δ = b when F'm = 0 (on the
    drive-side kink, as sbg_mesh). seed_literal: linear bearings, y_i = f_bi.
    """
    mu1, mu2 = float(params["mass_ratio_1"]), float(params["mass_ratio_2"])
    fm = float(params["force_mean"])
    fh = fm / _kappa_mean()
    loads = []
    for k, load, mu_sign in (
        ("bearing_stiffness_1", "bearing_load_1", -mu1),
        ("bearing_stiffness_2", "bearing_load_2", mu2),
    ):
        kb = float(params[k])
        force = float(params[load]) + mu_sign * fh
        loads.append(force / kb if kb > 0.0 else 0.0)
    b = float(params["backlash"])
    delta = b + fh if fh >= 0.0 else -b + fh
    if _literal(params):
        y1, y2 = loads
    else:
        y1 = _dead_zone_inverse(loads[0], float(params["bearing_clearance_1"]))
        y2 = _dead_zone_inverse(loads[1], float(params["bearing_clearance_2"]))
    return np.array([y1, 0.0, y2, 0.0, delta, 0.0])


def default_initial_state(params: dict) -> np.ndarray:
    """The static equilibrium (:func:`static_equilibrium`): drive-side contact, bearings
    loaded by the mean mesh force."""
    return static_equilibrium(params)


def derived(params: dict) -> dict:
    """Values the equations use that the study file does not give directly."""
    mu1, mu2 = float(params["mass_ratio_1"]), float(params["mass_ratio_2"])
    w = 1.0 + mu1 + mu2
    om = natural_frequencies(params, 1.0)
    return {
        "k33_factor": w,
        "zeta33": float(params["zeta_mesh"]) * w,
        "zeta13": float(params["zeta_mesh"]) * mu1,
        "zeta23": float(params["zeta_mesh"]) * mu2,
        "natural_frequency_1": float(om[0]),
        "natural_frequency_2": float(om[1]),
        "natural_frequency_3": float(om[2]),
    }


def _cross_check(params: dict) -> str | None:
    kappa_min = _kappa_mean() - sum(abs(a) for a, _ in _harmonics(params, "stiffness_harmonics"))
    if kappa_min <= 0.0:
        return "the stiffness harmonics make κh(τ) = 1 + Σ a_r cos(...) reach 0: need Σ|a_r| < 1"
    return None


# ------------------------------------------------------------------------- physical inputs


def from_physical(phys: dict) -> dict:
    """Physical inputs (SI) -> dimensionless parameters (formulas in the PhysicalInputs doc)."""
    m1, m2 = phys["mass_1"], phys["mass_2"]
    i1, i2 = phys["inertia_1"], phys["inertia_2"]
    r1, r2 = phys["base_radius_1"], phys["base_radius_2"]
    khm = phys["mesh_stiffness"]
    bc = phys["length_scale"]
    mc = i1 * i2 / (i1 * r2**2 + i2 * r1**2)
    wn2 = khm / mc
    k11 = phys["bearing_stiffness_1"] / (m1 * wn2)
    k22 = phys["bearing_stiffness_2"] / (m2 * wn2)
    return {
        "mass_ratio_1": mc / m1,
        "mass_ratio_2": mc / m2,
        "bearing_stiffness_1": k11,
        "bearing_stiffness_2": k22,
        "zeta_mesh": phys["mesh_damping_ratio"],
        "zeta_bearing_1": phys["bearing_damping_ratio_1"] * math.sqrt(k11),
        "zeta_bearing_2": phys["bearing_damping_ratio_2"] * math.sqrt(k22),
        "backlash": phys["half_backlash"] / bc,
        "bearing_clearance_1": phys["bearing_clearance_1"] / bc,
        "bearing_clearance_2": phys["bearing_clearance_2"] / bc,
        "force_mean": phys["mesh_force"] / (mc * bc * wn2),
        "bearing_load_1": phys["bearing_load_1"] / (m1 * bc * wn2),
        "bearing_load_2": phys["bearing_load_2"] / (m2 * bc * wn2),
    }


def _pos(name, meaning, unit, default, source=PHYS, minimum=0.0, exclusive=True):
    return Parameter(
        name, meaning, unit, default, source, minimum=minimum, exclusive_minimum=exclusive
    )


PHYSICAL = PhysicalInputs(
    parameters=[
        _pos("mass_1", "m1, mass of the driving gear", "kg", 1.0),
        _pos("mass_2", "m2, mass of the driven gear", "kg", 1.0),
        _pos("inertia_1", "I1, polar moment of inertia of the driving gear", "kg m^2", 8.0e-4),
        _pos("inertia_2", "I2, polar moment of inertia of the driven gear", "kg m^2", 8.0e-4),
        _pos("base_radius_1", "r1, base-circle radius of the driving gear", "m", 0.04),
        _pos("base_radius_2", "r2, base-circle radius of the driven gear", "m", 0.04),
        _pos("mesh_stiffness", "k_hm, mean mesh stiffness", "N/m", 2.0e8),
        _pos("bearing_stiffness_1", "k_b1, stiffness of the bearing of gear 1", "N/m", 2.0e8),
        _pos("bearing_stiffness_2", "k_b2, stiffness of the bearing of gear 2", "N/m", 2.0e8),
        _pos(
            "mesh_damping_ratio",
            "c_h / (2 √(k_hm m_c)), mesh damping ratio",
            "-",
            0.05,
            exclusive=False,
        ),
        _pos(
            "bearing_damping_ratio_1",
            "c_b1 / (2 √(k_b1 m1)), damping ratio of bearing 1 on gear 1",
            "-",
            0.04,
            exclusive=False,
        ),
        _pos(
            "bearing_damping_ratio_2",
            "c_b2 / (2 √(k_b2 m2)), damping ratio of bearing 2 on gear 2",
            "-",
            0.04,
            exclusive=False,
        ),
        _pos("half_backlash", "half of the normal backlash", "m", 6.0e-5, exclusive=False),
        _pos(
            "bearing_clearance_1", "b1, radial clearance of bearing 1", "m", 6.0e-5, exclusive=False
        ),
        _pos(
            "bearing_clearance_2", "b2, radial clearance of bearing 2", "m", 6.0e-5, exclusive=False
        ),
        _pos("length_scale", "b_c, characteristic length of the scaling", "m", 1.0e-3),
        Parameter(
            "mesh_force",
            "F_m, mean mesh force along the line of action (input torque / r1)",
            "N",
            2000.0,
            PHYS,
        ),
        Parameter("bearing_load_1", "F_b1, external load on bearing 1", "N", 0.0, PHYS),
        Parameter("bearing_load_2", "F_b2, external load on bearing 2", "N", 0.0, PHYS),
    ],
    convert=from_physical,
    produces=(
        "mass_ratio_1",
        "mass_ratio_2",
        "bearing_stiffness_1",
        "bearing_stiffness_2",
        "zeta_mesh",
        "zeta_bearing_1",
        "zeta_bearing_2",
        "backlash",
        "bearing_clearance_1",
        "bearing_clearance_2",
        "force_mean",
        "bearing_load_1",
        "bearing_load_2",
    ),
    doc=(
        "m_c = I1 I2/(I1 r2² + I2 r1²), ω_n² = k_hm/m_c; μ_i = m_c/m_i; k11 = k_b1/(m1 ω_n²); "
        "ζh = c_h/(2 m_c ω_n) = the mesh damping ratio; ζ11 = c_b1/(2 m1 ω_n) = ζ_b1 √k11; "
        "b = backlash/b_c, b_i = clearance_i/b_c; F'm = F_m/(m_c b_c ω_n²) = F_m/(k_hm b_c), "
        "F'b_i = F_b_i/(m_i b_c ω_n²) (seed 004 / MODELS.md §5.4 item 3). The defaults (equal "
        "steel gears as solid disks of the base radius, k_b = k_h, 200 N/mm line load on a 10 mm "
        "face) give μ = 0.25, k11 = 0.25, ζ11 = 0.02, b = b_i = 0.06, F'm = 0.01."
    ),
)

# ---------------------------------------------------------------------------- the table

MODEL = Model(
    name="spur_3dof",
    title="Spur gear pair, 3 DOF with backlash and bearing clearance (seed 004, resolved "
    "form of MODELS.md §5.4)",
    module=__name__,
    parameters=[
        Parameter(
            "coupling",
            "full: the resolved equations (δ = x + y1 − y2 − e, bearing clearance, coupled δ "
            "equation); seed_literal: the seed's state-space form (linear bearings, z6 without "
            "the bearing terms)",
            "-",
            "full",
            f"{SEED}, state-space form; MODELS.md §5.4 items 1–3",
            kind=CHOICE,
            choices=COUPLINGS,
        ),
        Parameter(
            "mass_ratio_1",
            "μ1 = m_c / m1 (ζ13 = μ1 ζh, k13 = μ1 κh)",
            "-",
            0.25,
            f"{DEFAULTS}: equal gears as solid disks",
            minimum=0.0,
            symbol="μ1",
        ),
        Parameter(
            "mass_ratio_2",
            "μ2 = m_c / m2 (ζ23 = μ2 ζh, k23 = μ2 κh)",
            "-",
            0.25,
            f"{DEFAULTS}: equal gears as solid disks",
            minimum=0.0,
            symbol="μ2",
        ),
        Parameter(
            "bearing_stiffness_1",
            "k11 = k_b1 / (m1 ω_n²) = μ1 k_b1 / k_hm",
            "-",
            0.25,
            f"{DEFAULTS}: k_b/k_h = 1, so k11 = μ1",
            minimum=0.0,
            symbol="k11",
        ),
        Parameter(
            "bearing_stiffness_2",
            "k22 = k_b2 / (m2 ω_n²) = μ2 k_b2 / k_hm",
            "-",
            0.25,
            f"{DEFAULTS}: k_b/k_h = 1, so k22 = μ2",
            minimum=0.0,
            symbol="k22",
        ),
        Parameter(
            "zeta_mesh",
            "ζh = c_h / (2 m_c ω_n), mesh damping ratio (ζ33 = (1 + μ1 + μ2) ζh)",
            "-",
            0.05,
            DEFAULTS,
            minimum=0.0,
            symbol="ζh",
        ),
        Parameter(
            "zeta_bearing_1",
            "ζ11 = c_b1 / (2 m1 ω_n), bearing 1 damping",
            "-",
            0.02,
            DEFAULTS,
            minimum=0.0,
            symbol="ζ11",
        ),
        Parameter(
            "zeta_bearing_2",
            "ζ22 = c_b2 / (2 m2 ω_n), bearing 2 damping",
            "-",
            0.02,
            DEFAULTS,
            minimum=0.0,
            symbol="ζ22",
        ),
        Parameter(
            "stiffness_harmonics",
            "κh(τ) = 1 + Σ a_r cos(r ω τ + φ_r): [a_r, φ_r] per harmonic r (ε1 = a_1)",
            "-, rad",
            [[0.2, 0.0]],
            f"{SEED}, k_h(τ) series; {DEFAULTS}: ε1 = 0.2, phase 0",
            kind=HARMONICS,
        ),
        Parameter(
            "error_harmonics",
            "static transmission error ē(τ) = Σ E_r cos(r ω τ + φ_r), E_r in units of b_c; "
            "enters the δ equation as −ē''",
            "-, rad",
            [[0.005, 0.0]],
            f"{SEED}, e(τ) 'sinusoidal'; value: {PHYS} (5 µm amplitude, b_c = 1 mm)",
            kind=HARMONICS,
        ),
        Parameter(
            "force_mean",
            "F'm = F_m / (m_c b_c ω_n²) = F_m / (k_hm b_c), mean mesh force (static mesh "
            "deflection in units of b_c)",
            "-",
            0.01,
            f"{SEED}, F_m; value: {PHYS} (2000 N on k_hm = 2e8 N/m, b_c = 1 mm)",
            symbol="F'm",
        ),
        Parameter(
            "force_harmonics",
            "torque fluctuation F'aT(τ) = Σ A_r cos(r ω τ + φ_r), in units of m_c b_c ω_n²",
            "-, rad",
            [[0.001, 0.0]],
            f"{SEED}, F_aT 'sinusoidal'; value: {PHYS} (10 % of F'm, at the mesh frequency)",
            kind=HARMONICS,
        ),
        Parameter(
            "bearing_load_1",
            "F'b1 = F_b1 / (m1 b_c ω_n²), external load on bearing 1",
            "-",
            0.0,
            f"{SEED}, F_b1; value: none besides the mesh reaction ({PHYS})",
            symbol="F'b1",
        ),
        Parameter(
            "bearing_load_2",
            "F'b2 = F_b2 / (m2 b_c ω_n²), external load on bearing 2",
            "-",
            0.0,
            f"{SEED}, F_b2; value: none besides the mesh reaction ({PHYS})",
            symbol="F'b2",
        ),
        Parameter(
            "omega",
            "ω = ω_h / ω_n, mesh frequency ratio",
            "-",
            2.3,
            f"{SEED}, ω sweep [2.2, 3.1] and the point check ω = 2.3",
            minimum=0.0,
            exclusive_minimum=True,
            symbol="ω",
        ),
        Parameter(
            "backlash",
            "b = half backlash / b_c",
            "-",
            0.06,
            f"{SEED}, b sweep [0.06, 0.075]; ω-sweep value: MODELS.md §5.4 item 4",
            minimum=0.0,
            symbol="b",
        ),
        Parameter(
            "bearing_clearance_1",
            "b1 = bearing 1 clearance / b_c (unused by seed_literal)",
            "-",
            0.06,
            f"{SEED}, f_b1; {DEFAULTS}: b_i = b",
            minimum=0.0,
            symbol="b1",
        ),
        Parameter(
            "bearing_clearance_2",
            "b2 = bearing 2 clearance / b_c (unused by seed_literal)",
            "-",
            0.06,
            f"{SEED}, f_b2; {DEFAULTS}: b_i = b",
            minimum=0.0,
            symbol="b2",
        ),
    ],
    dim=6,
    n_excitation=2,
    n_switch=6,
    switch_kinds=["kink"] * 6,
    switch_names=[
        "drive_side_contact",
        "back_side_contact",
        "bearing_1_upper",
        "bearing_1_lower",
        "bearing_2_upper",
        "bearing_2_lower",
    ],
    step_scales=step_scales,
    excitation_orders=excitation_orders,
    observables=[
        "mesh_deflection",
        "mesh_velocity",
        "bearing_1_displacement",
        "bearing_2_displacement",
        "mesh_force",
    ],
    observable_units=["b_c", "b_c ω_n", "b_c", "b_c", "k_hm b_c"],
    observable_labels=["δ", "δ'", "y1", "y2", "F_h"],
    state_names=["y1", "y1_dot", "y2", "y2_dot", "delta", "delta_dot"],
    state_units=["b_c", "b_c ω_n", "b_c", "b_c ω_n", "b_c", "b_c ω_n"],
    pack=pack,
    period=period,
    periodic_excitation=lambda params: True,
    default_initial_state=default_initial_state,
    derived=derived,
    cross_check=_cross_check,
    physical=PHYSICAL,
    # one point at a time: in lockstep its step was slower (16 lanes: 0.83x the scalar
    # kernel's speed with one exponent, 0.54x with six; 8 and 4 lanes 0.82x, 0.81x), where a
    # synthetic 6-state chain gains 1.75x (benchmarks/README.md, "ensemble")
    ensemble_lanes=1,
)
