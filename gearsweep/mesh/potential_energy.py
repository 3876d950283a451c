"""Tooth compliances of an involute spur tooth by the potential-energy method.

The tooth is a cantilever of variable section on the gear body. With the tooth centre line
as X axis and the involute point of parameter θ (the polar angle of its base-circle tangent
point; θ = α2 at the base circle, α2 = π/(2z) + inv α),

    X(θ) = r_b [cos θ − (α2 − θ) sin θ],    h(θ) = r_b [sin θ + (α2 − θ) cos θ],
    dX = −r_b (α2 − θ) cos θ dθ,

and the contact force at θ = −α1 makes the angle α1 with the normal to the centre line
(α1 = tan α_r − α2, α_r the pressure angle at the contact radius). The energies of bending,
shear (factor 1.2, G = E / (2 (1 + ν))) and axial compression of the involute part give
(Yang & Lin 1987; Tian 2004, Eq. 2.31–2.33; Wu, Zuo & Parey 2008, Eq. 8–10)

    1/k_b = ∫_{−α1}^{θ_r} 3 {1 + cos α1 [(α2 − θ) sin θ − cos θ]}² (α2 − θ) cos θ
                          / (2 E L [sin θ + (α2 − θ) cos θ]³) dθ
    1/k_s = ∫ 1.2 (1 + ν) (α2 − θ) cos θ cos² α1 / (E L [sin θ + (α2 − θ) cos θ]) dθ
    1/k_a = ∫ (α2 − θ) cos θ sin² α1 / (2 E L [sin θ + (α2 − θ) cos θ]) dθ

with θ_r = α2 when the root circle lies below the base circle (r_f ≤ r_b, z ≲ 41 for
α = 20° and dedendum 1.25 m). Between the root and the base circle the tooth is then taken
as the straight segment of constant half thickness h_b = r_b sin α2 (Wan et al. 2014;
Ma et al. 2015; the seed paper 003), meeting the root circle at the root half tooth angle
α3 = asin(r_b sin α2 / r_f). Integrating the same energies over X from r_f cos α3 to
r_b cos α2 gives the closed terms added to the integrals (derived here; they agree with the
seed's per-slice formulas, with r_f / r_b = (z − 2.5) / (z cos α)):

    Δ(1/k_b) = {[1 − (r_f/r_b) cos α1 cos α3]³ − (1 − cos α1 cos α2)³}
               / (2 E L cos α1 sin³ α2)
    Δ(1/k_s) = 1.2 (1 + ν) cos² α1 (cos α2 − (r_f/r_b) cos α3) / (E L sin α2)
    Δ(1/k_a) = sin² α1 (cos α2 − (r_f/r_b) cos α3) / (2 E L sin α2)

All three vanish when r_f = r_b (then α3 = α2). When the root circle lies above the base
circle (r_f > r_b) there is no straight segment: the involute is integrated from the root
only, θ_r = α2 − √((r_f/r_b)² − 1), and α3 is the involute's polar angle at r_f,
α3 = α2 − inv(acos(r_b / r_f)).

Gear body (fillet foundation), Sainsot, Velex & Duverger 2004, Eq. (8):

    1/k_f = cos² α1 / (E L) [L* (u_f/S_f)² + M* (u_f/S_f) + P* (1 + Q* tan² α1)]

with X* = A/θ_f² + B h_f² + C h_f/θ_f + D/θ_f + E h_f + F (their Table 1), h_f = r_f/r_int,
θ_f = α3, S_f = 2 r_f θ_f (the arc thickness at the root circle) and u_f the distance on the
centre line from the root circle to the point where the line of the force crosses it:
u_f = r_b / cos α1 − r_f (the force line crosses the centre line at X = r_b / cos α1).
The bore radius r_int is ``bore_ratio`` r_f (default 0.5, h_f = 2, inside the fit's
range 1.4 ≤ h_f ≤ 7; the fit's θ_f range 0.01–0.12 rad is left for large z, e.g. the
virtual gear of a bevel wheel, where the formula is extrapolated).

Hertz contact of two steel cylinders, length L (Yang & Sun 1985; Tian 2004 Eq. 2.21):
k_h = π E L / (4 (1 − ν²)), independent of the contact position.

The integrals use fixed Gauss–Legendre quadrature (``NODES`` points) vectorised over all
contact angles at once; they agree with adaptive quadrature to ~1e-12 relative
(tests/test_mesh_stiffness.py).

All compliances scale as 1/(E L): for a slice of width Δw the stiffness is E Δw times a
function of z, α and α1 only, which the bevel slicing uses (gearsweep.mesh.stiffness).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gearsweep.mesh.geometry import SpurPair, involute

NODES = 32
_X, _W = np.polynomial.legendre.leggauss(NODES)

# Sainsot, Velex & Duverger 2004, Table 1: rows L*, M*, P*, Q*; columns A, B, C, D, E, F.
SAINSOT = np.array(
    [
        [-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045],
        [60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086],
        [-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236],
        [-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904],
    ]
)


@dataclass(frozen=True)
class ToothCompliance:
    """Compliances [m/N] of one tooth at each contact angle (arrays shaped like α1)."""

    bending: np.ndarray
    shear: np.ndarray
    axial: np.ndarray
    fillet: np.ndarray

    @property
    def total(self) -> np.ndarray:
        """1/k_b + 1/k_s + 1/k_a + 1/k_f [m/N]."""
        return self.bending + self.shear + self.axial + self.fillet


def root_geometry(z: float, pressure_angle: float) -> tuple[float, float, float, float]:
    """(α2, α3, θ_r, ρ) of a standard tooth (dedendum 1.25 m): the half base angle, the root
    half tooth angle, the upper limit of the involute integrals [rad] and ρ = r_f / r_b."""
    a2 = math.pi / (2.0 * z) + float(involute(pressure_angle))
    rho = (z - 2.0 * 1.25) / (z * math.cos(pressure_angle))
    if rho <= 1.0:
        a3 = math.asin(math.sin(a2) / rho)
        theta_r = a2
    else:
        a3 = a2 - float(involute(math.acos(1.0 / rho)))
        theta_r = a2 - math.sqrt(rho * rho - 1.0)
    return a2, a3, theta_r, rho


def sainsot_coefficients(h_f: float, theta_f: float) -> np.ndarray:
    """(L*, M*, P*, Q*) of Sainsot et al. 2004, Eq. (9): X* = A/θ_f² + B h_f² + C h_f/θ_f
    + D/θ_f + E h_f + F."""
    basis = np.array([1 / theta_f**2, h_f**2, h_f / theta_f, 1 / theta_f, h_f, 1.0])
    return SAINSOT @ basis


def tooth_compliance(
    z: float,
    pressure_angle: float,
    alpha1,
    youngs: float,
    poisson: float,
    width: float,
    bore_ratio: float = 0.5,
) -> ToothCompliance:
    """Bending, shear, axial and fillet-foundation compliances of one standard tooth.

    Parameters
    ----------
    z : tooth number (float allowed: a virtual gear)
    pressure_angle : α [rad]
    alpha1 : (n,) contact angles α1 [rad] (see module docstring), −α1 < θ_r
    youngs, poisson : E [Pa], ν
    width : L, the face width (or slice width) [m]
    bore_ratio : r_int / r_f for the fillet foundation

    Returns
    -------
    ToothCompliance with (n,) arrays [m/N]
    """
    a1 = np.asarray(alpha1, dtype=float)
    shape = a1.shape
    a1 = a1.reshape(-1)
    a2, a3, theta_r, rho = root_geometry(z, pressure_angle)
    el = youngs * width
    # Gauss–Legendre nodes on [−α1, θ_r]: (n, NODES)
    half = 0.5 * (theta_r + a1)
    theta = (0.5 * (theta_r - a1))[:, None] + half[:, None] * _X[None, :]
    arm = a2 - theta
    c, s = np.cos(theta), np.sin(theta)
    jac = arm * c  # −dX / (r_b dθ)
    hx = s + arm * c  # h(θ) / r_b
    ca1, sa1 = np.cos(a1), np.sin(a1)
    moment = 1.0 + ca1[:, None] * (arm * s - c)
    w = half[:, None] * _W[None, :]
    ib = (w * 3.0 * moment**2 * jac / (2.0 * hx**3)).sum(axis=1)
    iarea = (w * jac / hx).sum(axis=1)  # ∫ (α2 − θ) cos θ / h dθ
    bending = ib / el
    shear = 1.2 * (1.0 + poisson) * ca1**2 * iarea / el
    axial = sa1**2 * iarea / (2.0 * el)
    if rho < 1.0:  # straight segment between root and base circle
        length = math.cos(a2) - rho * math.cos(a3)  # (X_b − X_f) / r_b
        sa2 = math.sin(a2)
        bending = bending + (
            (1.0 - rho * ca1 * math.cos(a3)) ** 3 - (1.0 - ca1 * math.cos(a2)) ** 3
        ) / (2.0 * el * ca1 * sa2**3)
        shear = shear + 1.2 * (1.0 + poisson) * ca1**2 * length / (el * sa2)
        axial = axial + sa1**2 * length / (2.0 * el * sa2)
    lstar, mstar, pstar, qstar = sainsot_coefficients(1.0 / bore_ratio, a3)
    ratio = (1.0 / ca1 - rho) / (2.0 * rho * a3)  # u_f / S_f
    fillet = (
        ca1**2 / el * (lstar * ratio**2 + mstar * ratio + pstar * (1.0 + qstar * (sa1 / ca1) ** 2))
    )
    return ToothCompliance(
        bending.reshape(shape), shear.reshape(shape), axial.reshape(shape), fillet.reshape(shape)
    )


def hertz_compliance(youngs: float, poisson: float, width: float) -> float:
    """1/k_h = 4 (1 − ν²) / (π E L) [m/N] (Yang & Sun 1985; Tian 2004)."""
    return 4.0 * (1.0 - poisson**2) / (math.pi * youngs * width)


@dataclass(frozen=True)
class PairCompliance:
    """Compliances [m/N] of one tooth pair at each contact position (arrays like ``s``)."""

    hertz: float
    pinion: ToothCompliance
    gear: ToothCompliance

    @property
    def stiffness(self) -> np.ndarray:
        """k = 1 / (1/k_h + Σ_gears (1/k_b + 1/k_s + 1/k_a + 1/k_f)) [N/m]."""
        return 1.0 / (self.hertz + self.pinion.total + self.gear.total)


def pair_compliance(
    pair: SpurPair,
    s,
    youngs: float,
    poisson: float,
    width: float,
    bore_ratio: float = 0.5,
) -> PairCompliance:
    """The compliances of one tooth pair in contact at ``s`` (m from T1 on the line of action,
    within [s_A, s_E]); see :func:`tooth_compliance`."""
    a1p, a1g = pair.contact_angles(s)
    al = pair.pressure_angle
    return PairCompliance(
        hertz_compliance(youngs, poisson, width),
        tooth_compliance(pair.z1, al, a1p, youngs, poisson, width, bore_ratio),
        tooth_compliance(pair.z2, al, a1g, youngs, poisson, width, bore_ratio),
    )
