"""Torsional spiral bevel gear pair with misalignment (seed 002): the one-degree-of-freedom
mesh equation with a sampled time-varying mesh stiffness.

Seed 002 (Vibration 2021, 4(3), 666–678), Eqs. (1)–(8). Two rotors joined by the mesh,
merged into the dynamic transmission error λ_θ = θ1 − n θ2 (Eq. 2) and made dimensionless
with the angular half backlash θ_b, τ = ω_n t, ω_n = √(k0 / I_eq) (Eq. 5):

    λ̄'' + 2ζ (λ̄' − ē') + K̄(τ) f(λ̄ − ē) = T̄g,        f: dead zone of half-width 1 (Eq. 7)

With x = λ̄ − ē as the state (MODELS.md §3.3; the switching functions x ∓ 1 are then free of
τ) this is

    x'' + 2ζ x' + K̄(τ) f(x) = T̄g − ē''(τ),

exactly the reduced mesh equation of :mod:`gearsweep.models.sbg_mesh` with d3 = 1, backlash
1, no force harmonics and fm = T̄g. This model therefore runs on sbg_mesh's numba functions
and compiled kernel (``module`` is sbg_mesh's); what it adds is seed 002's parameter table:
its damping ratio, the mesh stiffness as samples over one mesh period (the seed's Fig. 3 data,
Eq. 4: a Fourier series fitted to them), and the conversion of the seed's physical inputs
(torque, half backlash, mean mesh stiffness, mean radius, angles) to T̄g.

Misalignment enters only through the stiffness samples (and optionally ē): the dynamic model
has no misalignment parameter (MODELS.md §3.3). The observables are sbg_mesh's: x (the mesh
deflection, λ̄ − ē) and x'; with ē = 0, the default, x is the seed's DTE λ̄.
"""

from __future__ import annotations

import math

import numpy as np

from gearsweep.models import sbg_mesh
from gearsweep.models.base import HARMONICS, TABLE, Model, Parameter, PhysicalInputs

SEED = "seed 002 (torsional spiral bevel, misalignment)"

#: contact ratio ε_α = 1.70 (seed 002 Table 2, transverse): double contact over 0.70 of a period
DOUBLE_CONTACT_FRACTION = 0.70


def rectangular_wave_table(
    relative_pp: float, samples: int = 41, double_contact: float = DOUBLE_CONTACT_FRACTION
) -> list[list[float]]:
    """Mesh stiffness samples K̄ over one mesh period: a rectangular wave of mean 1 and
    peak-to-peak ``relative_pp``, high in double-tooth contact (phase in [0, D)) and low in
    single contact, D = ε_α − 1 (MODELS.md §3.5 items 2 and 6).

    Returns ``samples`` [phase, K̄] pairs at phase = k / samples: K̄ = 1 + (1 − d)Δ in double
    contact (phase < D) and 1 − dΔ in single contact, with d the share of the samples in double
    contact (D rounded to the sampling), so that the samples' mean is exactly 1.
    """
    if not 0.0 < double_contact < 1.0:
        raise ValueError("the double-contact fraction must lie in (0, 1)")
    phases = [k / samples for k in range(samples)]
    d = sum(ph < double_contact for ph in phases) / samples
    high, low = 1.0 + (1.0 - d) * relative_pp, 1.0 - d * relative_pp
    return [[ph, high if ph < double_contact else low] for ph in phases]


def _mesh_params(params: dict) -> dict:
    """The sbg_mesh parameter set these parameters are (d3 = 1, no force harmonics)."""
    return {
        "zeta": params["zeta"],
        "d3": 1.0,
        "pressure_angle_deg": None,
        "spiral_angle_deg": None,
        "stiffness_harmonics": params["stiffness_harmonics"],
        "stiffness_table": params["stiffness_table"],
        "table_harmonics": params["table_harmonics"],
        "force_mean": params["force_mean"],
        "force_harmonics": [],
        "error_harmonics": params["error_harmonics"],
        "omega": params["omega"],
        "omega_force": None,
        "backlash": params["backlash"],
    }


def pack(params: dict) -> np.ndarray:
    """sbg_mesh's packed vector for the equivalent sbg_mesh parameters."""
    return sbg_mesh.pack(_mesh_params(params))


def _cross_check(params: dict) -> str | None:
    return sbg_mesh._cross_check(_mesh_params(params))


def default_initial_state(params: dict) -> np.ndarray:
    """Static equilibrium in drive-side contact, x = 1 + T̄g, x' = 0 (MODELS.md §3.5 item 8;
    the seed gives no initial condition)."""
    return sbg_mesh.default_initial_state(_mesh_params(params))


def _from_physical(ph: dict) -> dict:
    """T̄g = F_n / (b k0) with F_n = T1 / (r_m1 cos αn cos βm) (MODELS.md §3.5 items 4, 5)."""
    alpha, beta = math.radians(ph["pressure_angle_deg"]), math.radians(ph["spiral_angle_deg"])
    normal_force = ph["torque"] / (ph["mean_radius"] * math.cos(alpha) * math.cos(beta))
    return {"force_mean": normal_force / (ph["half_backlash"] * ph["mean_mesh_stiffness"])}


def derived(params: dict) -> dict:
    mean, harmonics = sbg_mesh.stiffness_terms(_mesh_params(params))
    out = {"stiffness_mean": mean, "stiffness_terms": float(len(harmonics))}
    table = params.get("stiffness_table")
    if table is not None:
        values = [float(v) for _, v in table]
        out["stiffness_table_pp"] = max(values) - min(values)
    return out


_POSITIVE = {"minimum": 0.0, "exclusive_minimum": True}

PHYSICAL = PhysicalInputs(
    parameters=[
        Parameter(
            "torque", "T1, nominal pinion torque", "N m", 250.0, f"{SEED}, Table 2", **_POSITIVE
        ),
        Parameter(
            "half_backlash",
            "half of the normal backlash at the mean point (the dead zone's half-width; the "
            "seed's 0.015 mm read as the half gap, MODELS.md §3.5 item 4)",
            "m",
            15e-6,
            f"{SEED}, Table 2",
            **_POSITIVE,
        ),
        Parameter(
            "mean_mesh_stiffness",
            "k0, mean mesh stiffness along the line of action (not given by the seed; default: "
            "case 1's, inferred from the 1T–2T tongue, docs/reproduction.md)",
            "N/m",
            6.443e8,
            f"{SEED}, Eq. (4) k0; value: MODELS.md §3.5 item 2 (inferred)",
            **_POSITIVE,
        ),
        Parameter(
            "mean_radius",
            "r_m1, pinion mean pitch radius (from module 2.75 mm, 19 teeth, pitch angle 30.42°, "
            "face width 12 mm: MODELS.md §3.5 item 5)",
            "m",
            23.09e-3,
            f"{SEED}, Table 2 (derived)",
            **_POSITIVE,
        ),
        Parameter(
            "pressure_angle_deg",
            "αn, normal pressure angle",
            "deg",
            20.0,
            f"{SEED}, Table 2",
            minimum=0.0,
            maximum=89.0,
        ),
        Parameter(
            "spiral_angle_deg",
            "βm, mean spiral angle",
            "deg",
            5.0,
            f"{SEED}, Table 2",
            minimum=0.0,
            maximum=89.0,
        ),
    ],
    convert=_from_physical,
    produces=("force_mean",),
    doc="T̄g = F_n / (b k0), F_n = T1 / (r_m1 cos αn cos βm), b the half backlash "
    "(seed 002 Eq. 5 with θ_b r = b; MODELS.md §3.5)",
)

MODEL = Model(
    name="sbg_torsional",
    title="Torsional spiral bevel gear pair with backlash and sampled mesh stiffness "
    "(misalignment study, seed 002)",
    module=sbg_mesh.__name__,
    parameters=[
        Parameter(
            "zeta",
            "ζ, mesh damping ratio C_eq / (2 I_eq ω_n)",
            "-",
            0.01,
            f"{SEED}, Eq. (5) and Table 2",
            minimum=0.0,
            symbol="ζ",
        ),
        Parameter(
            "stiffness_table",
            "K̄ = k(t)/k0 over one mesh period as samples [phase in [0, 1), K̄] (the seed's "
            "Fig. 3 data); default: the rectangular wave of case 1 (ε_α = 1.70, relative p-p "
            "0.6643, 41 samples; configs/data/seed002/)",
            "-",
            rectangular_wave_table(0.6643),
            f"{SEED}, Eq. (4) and (8), Table 1; shape: MODELS.md §3.5 item 6",
            kind=TABLE,
            nullable=True,
            symbol="K̄",
        ),
        Parameter(
            "table_harmonics",
            "S, harmonics of the Fourier fit of stiffness_table (the seed's S = (N_p − 1)/2)",
            "-",
            20.0,
            f"{SEED}, Eq. (4)",
            minimum=1.0,
            maximum=200.0,
        ),
        Parameter(
            "stiffness_harmonics",
            "K̄(τ) = 1 + Σ a_r cos(r ω τ + φ_r) when stiffness_table is null: [a_r, φ_r]",
            "-, rad",
            [],
            f"{SEED}, Eq. (8)",
            kind=HARMONICS,
        ),
        Parameter(
            "force_mean",
            "T̄g = T1 / (θ_b I_eq ω_n²) = F_n / (b k0), dimensionless load",
            "-",
            1.1968,
            f"{SEED}, Eq. (5); value from the default physical inputs",
            symbol="T̄g",
        ),
        Parameter(
            "error_harmonics",
            "ē(τ) = Σ E_r cos(r ω τ + φ_r), static transmission error in units of the half "
            "backlash; enters as −ē'' (default none: MODELS.md §3.5 item 3)",
            "-, rad",
            [],
            f"{SEED}, Eq. (6), Table 1 (LTE)",
            kind=HARMONICS,
        ),
        Parameter(
            "omega",
            "ω = ω_m / ω_n, mesh frequency ratio",
            "-",
            1.0,
            f"{SEED}, §3",
            minimum=0.0,
            exclusive_minimum=True,
            symbol="ω/ωn",
        ),
        Parameter(
            "backlash",
            "dead-zone half-width in units of θ_b (1 by the seed's scaling, Eq. 7)",
            "-",
            1.0,
            f"{SEED}, Eq. (7)",
            minimum=0.0,
            symbol="b",
        ),
    ],
    dim=sbg_mesh.MODEL.dim,
    n_excitation=sbg_mesh.MODEL.n_excitation,
    n_switch=sbg_mesh.MODEL.n_switch,
    switch_kinds=sbg_mesh.MODEL.switch_kinds,
    switch_names=sbg_mesh.MODEL.switch_names,
    step_scales=lambda params: sbg_mesh.step_scales(_mesh_params(params)),
    excitation_orders=lambda params: [("ω", 1.0)],
    observables=["mesh_displacement", "mesh_velocity"],
    observable_units=["θ_b", "θ_b ω_n"],
    observable_labels=["x", "x'"],
    state_names=["x", "x_dot"],
    pack=pack,
    period=lambda params: 2.0 * math.pi / float(params["omega"]),
    periodic_excitation=lambda params: True,
    default_initial_state=default_initial_state,
    derived=derived,
    cross_check=_cross_check,
    physical=PHYSICAL,
)
