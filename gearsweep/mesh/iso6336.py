"""Tooth stiffness by ISO 6336-1, method B (the clause "Tooth stiffness parameters c′ and
c_γ"; clause 9 of ISO 6336-1:2006).

Single stiffness (the maximum stiffness of one tooth pair, per unit face width)

    c′ = c′_th C_M C_R C_B cos β (E / E_st),   c′_th = 1 / q′,
    q′ = C1 + C2/z_n1 + C3/z_n2 + C4 x1/z_n1 + C5 x1 + C6 x2/z_n2 + C7 x2 + C8 x1² + C9 x2²

in N/(mm·µm), with C1 … C9 = 0.04723, 0.15551, 0.25791, −0.00635, −0.11654, −0.00193,
−0.24188, 0.00529, 0.00182 (the standard's table of q′ coefficients), z_n = z / cos³ β the
virtual tooth numbers, x the profile shifts (0 here), C_M = 0.8 the theoretical correction
factor, C_R = 1 the gear-blank factor of solid discs, C_B the basic-rack factor

    C_B = [1 + 0.5 (1.2 − h_fP / m_n)] [1 − 0.02 (20° − α_n)]

(1 for h_fP = 1.2 m_n and α_n = 20°; 0.975 for the dedendum 1.25 m_n used here), and
E / E_st the correction for materials other than steel (E_st = 206 000 N/mm²). Mesh
stiffness (mean over the mesh, for ε_α ≥ 1.2): c_γα = c′ (0.75 ε_α + 0.25).

The formulae are as recalled from ISO 6336-1:2006 (method B, with the 2006 form of c_γα;
the 1996 edition also used c_γ = c′ (0.75 ε_α + 0.25)); they hold for a specific load
F_t K_A / b ≥ 100 N/mm. For a bevel pair they are applied to its normal virtual cylindrical
gears (ISO 10300's approach), with β = β_m and ε_α of the transverse virtual gears.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

Q_COEFFICIENTS = (
    0.04723,
    0.15551,
    0.25791,
    -0.00635,
    -0.11654,
    -0.00193,
    -0.24188,
    0.00529,
    0.00182,
)
C_M = 0.8
C_R = 1.0
E_STEEL = 206e9


@dataclass(frozen=True)
class IsoStiffness:
    """ISO 6336-1 method B stiffnesses.

    Attributes
    ----------
    c_th : theoretical single stiffness c′_th [N/(mm·µm)]
    c_prime : single stiffness c′ [N/(mm·µm)]
    c_gamma : mesh stiffness c_γα [N/(mm·µm)]
    single : c′ b [N/m]
    mesh : c_γα b [N/m]
    factors : C_M, C_R, C_B, cos β, E/E_st
    """

    c_th: float
    c_prime: float
    c_gamma: float
    single: float
    mesh: float
    factors: dict


def iso_stiffness(
    teeth: tuple[float, float],
    face_width: float,
    contact_ratio: float,
    pressure_angle_deg: float = 20.0,
    helix_angle_deg: float = 0.0,
    youngs: float = E_STEEL,
    shifts: tuple[float, float] = (0.0, 0.0),
    dedendum: float = 1.25,
) -> IsoStiffness:
    """ISO 6336-1 method B c′ and c_γα.

    Parameters
    ----------
    teeth : (z_n1, z_n2) virtual tooth numbers in the normal section (spur: z1, z2)
    face_width : b [m]
    contact_ratio : transverse contact ratio ε_α
    pressure_angle_deg : α_n [deg] (basic rack)
    helix_angle_deg : β [deg]
    youngs : E [Pa] (both gears)
    shifts : profile shift coefficients (x1, x2)
    dedendum : h_fP / m_n of the basic rack

    Returns
    -------
    IsoStiffness
    """
    c = Q_COEFFICIENTS
    z1, z2 = teeth
    x1, x2 = shifts
    q = (
        c[0]
        + c[1] / z1
        + c[2] / z2
        + c[3] * x1 / z1
        + c[4] * x1
        + c[5] * x2 / z2
        + c[6] * x2
        + c[7] * x1**2
        + c[8] * x2**2
    )
    c_th = 1.0 / q
    c_b = (1.0 + 0.5 * (1.2 - dedendum)) * (1.0 - 0.02 * (20.0 - pressure_angle_deg))
    cos_b = math.cos(math.radians(helix_angle_deg))
    ratio = youngs / E_STEEL
    c_prime = c_th * C_M * C_R * c_b * cos_b * ratio
    c_gamma = c_prime * (0.75 * contact_ratio + 0.25)
    per_metre = face_width * 1e9  # N/(mm·µm) × b [mm] = N/µm; × 1e6 → N/m
    return IsoStiffness(
        c_th=c_th,
        c_prime=c_prime,
        c_gamma=c_gamma,
        single=c_prime * per_metre,
        mesh=c_gamma * per_metre,
        factors={"C_M": C_M, "C_R": C_R, "C_B": c_b, "cos_beta": cos_b, "E/E_st": ratio},
    )
