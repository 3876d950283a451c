"""Hertz point-contact stiffness of a ball bearing from its geometry.

A ball pressed with load Q (N) against a race approaches it by δ (m): Q = K δ^{3/2}, K in
N/m^{3/2} (Hertz 1881; Harris & Kotzalas 2006, *Rolling Bearing Analysis*, 5th ed., vol. 1,
ch. 6 "Contact stress and deformation"). For a ball between two races the inner and the outer
contact act in series (the same Q, the approaches add):

    δ = δ_i + δ_o = (K_i^{-2/3} + K_o^{-2/3}) Q^{2/3}
    ⇒ K_b = (K_i^{-2/3} + K_o^{-2/3})^{-3/2}          (Harris & Kotzalas 2006, ch. 7)

Each contact (Hamrock & Dowson 1981, *Ball Bearing Lubrication*, ch. 3; the same in Harris &
Kotzalas 2006, ch. 6, with the curvature sums written as effective radii):

    R_x = D (1 ∓ γ) / 2        rolling direction, − inner race, + outer race, γ = D cos α / d_m
    R_y = f D / (2 f − 1)      transverse (groove) direction, f = r_groove / D the conformity
    R = (1/R_x + 1/R_y)^{-1},  α_r = R_y / R_x
    δ = ℱ [ (9 / (2 ℰ R)) (Q / (π k E'))² ]^{1/3}
    ⇒ K = π k E' (2 ℰ R / 9)^{1/2} ℱ^{-3/2}

with k = a/b the ellipticity, ℱ = K(e), ℰ = E(e) the complete elliptic integrals of the first
and second kind of modulus e² = 1 − 1/k², and E' = 2 / ((1 − ν_a²)/E_a + (1 − ν_b²)/E_b) the
effective modulus (steel on steel, E = 206 GPa, ν = 0.3: E' = 226.4 GPa).

k, ℱ, ℰ either from the Brewe & Hamrock (1977) curve fits (default; *J. Lubr. Technol.* 99(4),
485–487; errors ≲ 3 % for 1 ≤ α_r ≤ 100)

    k ≈ 1.0339 α_r^{0.636},  ℰ ≈ 1.0003 + 0.5968 / α_r,  ℱ ≈ 1.5277 + 0.6023 ln α_r

or exactly (``method="exact"``) from Hertz's relation between the curvature ratio and e
(Johnson 1985, *Contact Mechanics*, §4.2, for the ellipse with a > b):

    α_r = [ℰ / (1 − e²) − ℱ] / (ℱ − ℰ)

solved for e with ``scipy.special.ellipk`` / ``ellipe``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

from scipy.optimize import brentq
from scipy.special import ellipe, ellipk

#: Young's modulus of bearing steel (Pa) and its Poisson ratio (Harris & Kotzalas 2006).
E_STEEL = 206e9
NU_STEEL = 0.3
#: Default race-groove conformity f = r_groove / D, inner and outer (Harris & Kotzalas 2006).
CONFORMITY = 0.52


class HertzStiffness(NamedTuple):
    """Load–deflection constants Q = K δ^{3/2} of one ball (N/m^{3/2})."""

    inner: float  #: ball–inner race contact K_i
    outer: float  #: ball–outer race contact K_o
    total: float  #: both in series, K_b = (K_i^{-2/3} + K_o^{-2/3})^{-3/2}


def effective_modulus(
    e1: float = E_STEEL, nu1: float = NU_STEEL, e2: float = E_STEEL, nu2: float = NU_STEEL
) -> float:
    """E' = 2 / ((1 − ν1²)/E1 + (1 − ν2²)/E2) in Pa (Hamrock & Dowson 1981, ch. 3; Harris &
    Kotzalas 2006, ch. 6). Steel on steel (defaults): 226.4 GPa."""
    return 2.0 / ((1.0 - nu1**2) / e1 + (1.0 - nu2**2) / e2)


def race_curvature_radii(
    ball_diameter: float,
    pitch_diameter: float,
    contact_angle_deg: float,
    conformity: float,
    race: str,
) -> tuple[float, float]:
    """Effective radii (R_x, R_y) in m of the ball–race contact (Hamrock & Dowson 1981, ch. 3;
    Harris & Kotzalas 2006, ch. 2 curvature sums Σρ = 1/R_x + 1/R_y).

    Parameters
    ----------
    ball_diameter, pitch_diameter : float
        D and d_m (m).
    contact_angle_deg : float
        α (degrees).
    conformity : float
        f = r_groove / D (> 0.5).
    race : {"inner", "outer"}

    Returns
    -------
    (R_x, R_y) : tuple of float
        Rolling-direction and transverse effective radii (m).
    """
    if race not in ("inner", "outer"):
        raise ValueError(f"race must be 'inner' or 'outer', not {race!r}")
    if conformity <= 0.5:
        raise ValueError(f"conformity must exceed 0.5 (got {conformity})")
    gamma = ball_diameter * math.cos(math.radians(contact_angle_deg)) / pitch_diameter
    sign = -1.0 if race == "inner" else 1.0
    r_x = 0.5 * ball_diameter * (1.0 + sign * gamma)
    r_y = conformity * ball_diameter / (2.0 * conformity - 1.0)
    return r_x, r_y


def ellipse_parameters_approx(ratio: float) -> tuple[float, float, float]:
    """(k, ℱ, ℰ) from the Brewe & Hamrock (1977) fits, for the curvature ratio α_r ≥ 1.

    k ≈ 1.0339 α_r^0.636, ℱ ≈ 1.5277 + 0.6023 ln α_r, ℰ ≈ 1.0003 + 0.5968/α_r
    (Brewe & Hamrock 1977, *J. Lubr. Technol.* 99, 485; Hamrock & Dowson 1981, ch. 3).
    """
    if ratio < 1.0:
        raise ValueError(f"curvature ratio must be >= 1 (got {ratio})")
    k = 1.0339 * ratio**0.636
    big_f = 1.5277 + 0.6023 * math.log(ratio)
    big_e = 1.0003 + 0.5968 / ratio
    return k, big_f, big_e


def _ratio_of_modulus(m: float) -> float:
    """α_r(e²) = [ℰ/(1 − e²) − ℱ] / (ℱ − ℰ) (Hertz; Johnson 1985 §4.2)."""
    kk, ee = ellipk(m), ellipe(m)
    return (ee / (1.0 - m) - kk) / (kk - ee)


def ellipse_parameters_exact(ratio: float) -> tuple[float, float, float]:
    """(k, ℱ, ℰ) solving Hertz's relation α_r = [ℰ/(1 − e²) − ℱ]/(ℱ − ℰ), e² = 1 − 1/k²
    (Johnson 1985, *Contact Mechanics*, §4.2), for α_r ≥ 1 (k = 1 at α_r = 1)."""
    if ratio < 1.0:
        raise ValueError(f"curvature ratio must be >= 1 (got {ratio})")
    if ratio - 1.0 < 1e-9:
        return 1.0, math.pi / 2.0, math.pi / 2.0
    m = brentq(lambda mm: _ratio_of_modulus(mm) - ratio, 1e-12, 1.0 - 1e-15, xtol=1e-15)
    return 1.0 / math.sqrt(1.0 - m), float(ellipk(m)), float(ellipe(m))


def point_contact_stiffness(
    r_x: float, r_y: float, e_prime: float | None = None, method: str = "brewe_hamrock"
) -> float:
    """K (N/m^{3/2}) of a Hertz point contact, Q = K δ^{3/2}.

    K = π k E' (2 ℰ R / 9)^{1/2} ℱ^{-3/2}, R = (1/R_x + 1/R_y)^{-1} (Hamrock & Dowson 1981,
    ch. 3, the approach δ = ℱ [9/(2ℰR) (Q/(πkE'))²]^{1/3} solved for Q).

    Parameters
    ----------
    r_x, r_y : float
        Effective radii (m) of the two principal planes (either order).
    e_prime : float, optional
        Effective modulus E' (Pa), default steel on steel.
    method : {"brewe_hamrock", "exact"}
        The Brewe–Hamrock (1977) fits for k, ℱ, ℰ, or the exact elliptic integrals.
    """
    if e_prime is None:
        e_prime = effective_modulus()
    ratio = max(r_x, r_y) / min(r_x, r_y)
    if method == "brewe_hamrock":
        k, big_f, big_e = ellipse_parameters_approx(ratio)
    elif method == "exact":
        k, big_f, big_e = ellipse_parameters_exact(ratio)
    else:
        raise ValueError(f"method must be 'brewe_hamrock' or 'exact', not {method!r}")
    r = 1.0 / (1.0 / r_x + 1.0 / r_y)
    return math.pi * k * e_prime * math.sqrt(2.0 * big_e * r / 9.0) * big_f**-1.5


def series_stiffness(k_inner: float, k_outer: float) -> float:
    """K_b = (K_i^{-2/3} + K_o^{-2/3})^{-3/2} (Harris & Kotzalas 2006, ch. 7): the two
    contacts of a ball carry the same load and their approaches add."""
    return (k_inner ** (-2.0 / 3.0) + k_outer ** (-2.0 / 3.0)) ** -1.5


def ball_bearing_stiffness(
    ball_diameter: float,
    pitch_diameter: float,
    contact_angle_deg: float = 0.0,
    inner_conformity: float = CONFORMITY,
    outer_conformity: float = CONFORMITY,
    youngs_modulus: float = E_STEEL,
    poisson_ratio: float = NU_STEEL,
    method: str = "brewe_hamrock",
) -> HertzStiffness:
    """Ball load–deflection constants K_i, K_o, K_b (N/m^{3/2}) from the bearing geometry.

    Steel balls on steel races of the same (E, ν). A 6206-size bearing (D = 9.525 mm,
    d_m = 46.4 mm, f = 0.52) gives K_b ≈ 1.0e10 N/m^{3/2} (docs/models/bearings.md).
    """
    e_prime = effective_modulus(youngs_modulus, poisson_ratio, youngs_modulus, poisson_ratio)
    k_i = point_contact_stiffness(
        *race_curvature_radii(
            ball_diameter, pitch_diameter, contact_angle_deg, inner_conformity, "inner"
        ),
        e_prime,
        method,
    )
    k_o = point_contact_stiffness(
        *race_curvature_radii(
            ball_diameter, pitch_diameter, contact_angle_deg, outer_conformity, "outer"
        ),
        e_prime,
        method,
    )
    return HertzStiffness(k_i, k_o, series_stiffness(k_i, k_o))
