"""Reduced dimensionless mesh equation of a spiral bevel gear pair with backlash (seed 000, §1.4).

    λ'' + 2 ζh d3 λ' + κh(τ) d3 f(λ) = fm + fv(τ) + fe(τ)

with the dead-zone backlash function f (seed 000, §1.2 and §1.4)

    f(λ) = λ − b  (λ > b),   0  (|λ| ≤ b),   λ + b  (λ < −b),

time-varying mesh stiffness κh(τ) = 1 + Σ_r a_r cos(r ωh τ + φ_r), fluctuating force
fv(τ) = Σ_r A_r cos(r ωF τ + φ_r), and transmission-error excitation
fe(τ) = −e''(τ) = Σ_r E_r (r ωh)² cos(r ωh τ + φ_r) for e(τ) = Σ_r E_r cos(r ωh τ + φ_r).
d3 = cos αn cos βm is the axial direction cosine of the line of action (seed 000, §1.2, F_z).

State y = (λ, λ'); dimensionless time τ = ωn t. Two switching surfaces, g0 = λ − b (drive-side
contact) and g1 = λ + b (back-side contact); branch signs s = (sign g0, sign g1).
"""

from __future__ import annotations

import math

import numpy as np

from gearsweep.jit import kernel_inline
from gearsweep.models.base import HARMONICS, TABLE, Model, Parameter, table_harmonics

SEED = "seed 000 (spiral bevel, stochastic backlash)"

# Layout of the packed parameter vector p (kept in one place: pack() and the numba functions).
_ZETA, _D3, _B, _FM, _OMEGA, _OMEGA_F, _NK, _NF, _NE, _KMEAN = range(10)
_HEADER = 10


@kernel_inline
def excitation(tau, p, e):
    """e[0] = κh(τ) (dimensionless mesh stiffness), e[1] = fm + fv(τ) + fe(τ)."""
    omega = p[_OMEGA]
    omega_f = p[_OMEGA_F]
    nk = int(p[_NK])
    nf = int(p[_NF])
    ne = int(p[_NE])
    j = _HEADER
    kappa = p[_KMEAN]
    for r in range(1, nk + 1):
        kappa += p[j] * math.cos(r * omega * tau + p[j + 1])
        j += 2
    force = p[_FM]
    for r in range(1, nf + 1):
        force += p[j] * math.cos(r * omega_f * tau + p[j + 1])
        j += 2
    for r in range(1, ne + 1):
        # amplitude already multiplied by (r ωh)² in pack()
        force += p[j] * math.cos(r * omega * tau + p[j + 1])
        j += 2
    e[0] = kappa
    e[1] = force


@kernel_inline
def _branch(lam, b, s):
    """(f(λ), f'(λ)) on the branch selected by the signs s."""
    if s[0] > 0.0:
        return lam - b, 1.0
    if s[1] < 0.0:
        return lam + b, 1.0
    return 0.0, 0.0


@kernel_inline
def rhs(y, e, p, s, dy):
    """dy = (λ', fm + fv + fe − 2 ζh d3 λ' − κh d3 f(λ))."""
    f, _ = _branch(y[0], p[_B], s)
    d3 = p[_D3]
    dy[0] = y[1]
    dy[1] = e[1] - 2.0 * p[_ZETA] * d3 * y[1] - e[0] * d3 * f


@kernel_inline
def jacobian(y, e, p, s, jac):
    """jac = [[0, 1], [−κh d3 f'(λ), −2 ζh d3]] on the branch s."""
    _, df = _branch(y[0], p[_B], s)
    d3 = p[_D3]
    jac[0, 0] = 0.0
    jac[0, 1] = 1.0
    jac[1, 0] = -e[0] * d3 * df
    jac[1, 1] = -2.0 * p[_ZETA] * d3


@kernel_inline
def switching(tau, y, p, g):
    """g = (λ − b, λ + b)."""
    g[0] = y[0] - p[_B]
    g[1] = y[0] + p[_B]


@kernel_inline
def observables(tau, y, e, p, out):
    """out = (mesh_displacement λ, mesh_velocity λ')."""
    out[0] = y[0]
    out[1] = y[1]


def resolve_d3(params: dict) -> float:
    """d3 from the study file: given directly, or cos αn cos βm from the two angles, else 1."""
    if params.get("d3") is not None:
        return float(params["d3"])
    alpha = params.get("pressure_angle_deg")
    beta = params.get("spiral_angle_deg")
    if alpha is not None and beta is not None:
        return math.cos(math.radians(alpha)) * math.cos(math.radians(beta))
    return 1.0


def _cross_check(params: dict) -> str | None:
    has_angles = [params.get(k) is not None for k in ("pressure_angle_deg", "spiral_angle_deg")]
    if params.get("d3") is not None and any(has_angles):
        return (
            "give either `d3` or both `pressure_angle_deg` and `spiral_angle_deg`, not both "
            "(d3 = cos αn cos βm)"
        )
    if any(has_angles) and not all(has_angles):
        return "`pressure_angle_deg` and `spiral_angle_deg` must be given together"
    if resolve_d3(params) <= 1e-9:  # cos(90°) is 6e-17 in floating point, not 0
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


def _omega_force(params: dict) -> float:
    wf = params.get("omega_force")
    return float(params["omega"]) if wf is None else float(wf)


def _integer_ratio(x: float) -> bool:
    return x >= 1.0 - 1e-12 and abs(x - round(x)) < 1e-9


def period(params: dict) -> float:
    """Forcing period: the common period of mesh stiffness, force and transmission error.

    2π/ωh when ωF is an integer multiple of ωh (the usual case, ωF = ωh), 2π/ωF when ωh is an
    integer multiple of ωF; otherwise the excitation is not periodic and the Poincaré section
    is taken every mesh period 2π/ωh.
    """
    w = float(params["omega"])
    wf = _omega_force(params)
    if not params.get("force_harmonics"):
        return 2.0 * math.pi / w
    if _integer_ratio(wf / w):
        return 2.0 * math.pi / w
    if _integer_ratio(w / wf):
        return 2.0 * math.pi / wf
    return 2.0 * math.pi / w


def excitation_orders(params: dict) -> list[tuple[str, float]]:
    """The mesh frequency ωh and, when it differs, the force frequency ωF, in multiples of the
    forcing frequency 2π/period (for the harmonic marks of spectra)."""
    w = float(params["omega"])
    wf = _omega_force(params)
    f0 = 2.0 * math.pi / period(params)
    out = [("ωh", w / f0)]
    if params.get("force_harmonics") and abs(wf - w) > 1e-12 * w:
        out.append(("ωF", wf / f0))
    return out


def periodic_excitation(params: dict) -> bool:
    w = float(params["omega"])
    wf = _omega_force(params)
    return (not params.get("force_harmonics")) or _integer_ratio(wf / w) or _integer_ratio(w / wf)


def stiffness_terms(params: dict) -> tuple[float, list[tuple[float, float]]]:
    """(mean, [(a_r, φ_r)]) of κh: 1 and ``stiffness_harmonics``, or the Fourier fit of
    ``stiffness_table`` with ``table_harmonics`` terms."""
    table = params.get("stiffness_table")
    if table is None:
        return 1.0, [tuple(map(float, h)) for h in params["stiffness_harmonics"]]
    mean, harmonics = table_harmonics(table, int(params["table_harmonics"]))
    return mean, [tuple(h) for h in harmonics]


def pack(params: dict) -> np.ndarray:
    """Flat float64 parameter vector for the numba functions (layout at the top of the file)."""
    w = float(params["omega"])
    kappa_mean, kh = stiffness_terms(params)
    fh = [tuple(map(float, h)) for h in params["force_harmonics"]]
    eh = [tuple(map(float, h)) for h in params["error_harmonics"]]
    p = [
        float(params["zeta"]),
        resolve_d3(params),
        float(params["backlash"]),
        float(params["force_mean"]),
        w,
        _omega_force(params),
        float(len(kh)),
        float(len(fh)),
        float(len(eh)),
        kappa_mean,
    ]
    for a, phi in kh + fh:
        p += [a, phi]
    for r, (amp, phi) in enumerate(eh, start=1):
        p += [amp * (r * w) ** 2, phi]
    return np.asarray(p, dtype=np.float64)


def step_scales(params: dict) -> tuple[float, int]:
    """(ω_max, S): the undamped contact frequency at the stiffest mesh, sqrt(d3 max κh), and
    the highest harmonic order of the excitation in one forcing period."""
    if params.get("stiffness_table") is not None:
        kappa_max = max(float(v) for _, v in params["stiffness_table"])
    else:
        kappa_max = 1.0 + sum(abs(float(a)) for a, _ in params["stiffness_harmonics"])
    omega_max = math.sqrt(resolve_d3(params) * kappa_max)
    w = float(params["omega"])
    T = period(params)
    _, kh = stiffness_terms(params)
    orders = [len(kh), len(params["error_harmonics"])]
    orders.append(round(len(params["force_harmonics"]) * _omega_force(params) * T / (2 * math.pi)))
    return omega_max, max(1, int(max(orders)), round(w * T / (2 * math.pi)))


def default_initial_state(params: dict) -> np.ndarray:
    """Static equilibrium in drive-side contact: λ = b + fm/d3 (mean stiffness 1), λ' = 0."""
    d3 = resolve_d3(params)
    return np.array([float(params["backlash"]) + float(params["force_mean"]) / d3, 0.0])


MODEL = Model(
    name="sbg_mesh",
    title="Spiral bevel gear pair, reduced dimensionless mesh equation with backlash "
    "(seed 000, §1.4)",
    module=__name__,
    parameters=[
        Parameter(
            "zeta",
            "ζh, mesh damping ratio c_h / (2 m_e ω_n)",
            "-",
            0.05,
            f"{SEED}, §1.4",
            minimum=0.0,
            symbol="ζh",
        ),
        Parameter(
            "d3",
            "d3 = cos αn cos βm, axial direction cosine of the line of action; "
            "null: from the two angles, or 1.0 if they are not given",
            "-",
            None,
            f"{SEED}, §1.2 (F_z = d3 F_n)",
            minimum=0.0,
            exclusive_minimum=True,
            maximum=1.0,
            nullable=True,
            symbol="d3",
        ),
        Parameter(
            "pressure_angle_deg",
            "αn, normal pressure angle (used for d3 when d3 is null)",
            "deg",
            None,
            f"{SEED}, §1.2",
            minimum=0.0,
            maximum=90.0,
            exclusive_minimum=False,
            nullable=True,
            symbol="αn",
        ),
        Parameter(
            "spiral_angle_deg",
            "βm, mean spiral angle at mid face width (used for d3 when d3 is null)",
            "deg",
            None,
            f"{SEED}, §1.2",
            minimum=0.0,
            maximum=90.0,
            nullable=True,
            symbol="βm",
        ),
        Parameter(
            "stiffness_harmonics",
            "κh(τ) = 1 + Σ a_r cos(r ωh τ + φ_r): [a_r, φ_r] per harmonic r (ε = a_1)",
            "-, rad",
            [[0.2, 0.0]],
            f"{SEED}, §1.2 and §2",
            kind=HARMONICS,
        ),
        Parameter(
            "stiffness_table",
            "κh over one mesh period as samples [phase in [0, 1), κh] (e.g. from `gearsweep "
            "stiffness`, normalized by the mean mesh stiffness); replaces stiffness_harmonics "
            "(give [] there) by its Fourier fit with table_harmonics terms",
            "-",
            None,
            f"{SEED}, §1.2 (sampled form: seed 002)",
            kind=TABLE,
            nullable=True,
            symbol="κh",
        ),
        Parameter(
            "table_harmonics",
            "harmonics of the Fourier fit of stiffness_table",
            "-",
            10.0,
            "gearsweep (numerical setting)",
            minimum=1.0,
            maximum=200.0,
        ),
        Parameter(
            "force_mean",
            "fm, dimensionless mean force T_pm / (m_e b_c ω_n² r_p)",
            "-",
            0.5,
            f"{SEED}, §1.4 and §2",
            symbol="fm",
        ),
        Parameter(
            "force_harmonics",
            "fv(τ) = Σ A_r cos(r ωF τ + φ_r): [A_r, φ_r] per harmonic r",
            "-, rad",
            [[2.092, 0.0]],
            f"{SEED}, §1.4 and §2",
            kind=HARMONICS,
        ),
        Parameter(
            "error_harmonics",
            "static transmission error e(τ) = Σ E_r cos(r ωh τ + "
            "φ_r), E_r in units of b_c; enters as fe = −e''",
            "-, rad",
            [],
            f"{SEED}, §1.2 and §1.4",
            kind=HARMONICS,
        ),
        Parameter(
            "omega",
            "ωh = Ω_h / ω_n, mesh frequency ratio",
            "-",
            1.0,
            f"{SEED}, §2",
            minimum=0.0,
            exclusive_minimum=True,
            symbol="ωh",
        ),
        Parameter(
            "omega_force",
            "ωF = Ω_F / ω_n, frequency of the fluctuating force; null: equal to ωh",
            "-",
            None,
            f"{SEED}, §1.4",
            minimum=0.0,
            exclusive_minimum=True,
            nullable=True,
            symbol="ωF",
        ),
        Parameter(
            "backlash",
            "b = b_m / b_c, half of the mean normal backlash, dimensionless",
            "-",
            0.9,
            f"{SEED}, §1.2 and §2",
            minimum=0.0,
            symbol="b",
        ),
    ],
    dim=2,
    n_excitation=2,
    n_switch=2,
    switch_kinds=["kink", "kink"],
    switch_names=["drive_side_contact", "back_side_contact"],
    step_scales=step_scales,
    excitation_orders=excitation_orders,
    observables=["mesh_displacement", "mesh_velocity"],
    observable_units=["b_c", "b_c ω_n"],
    observable_labels=["λ", "λ'"],
    state_names=["lambda", "lambda_dot"],
    pack=pack,
    period=period,
    periodic_excitation=periodic_excitation,
    default_initial_state=default_initial_state,
    derived=lambda params: {"d3": resolve_d3(params)},
    cross_check=_cross_check,
)
