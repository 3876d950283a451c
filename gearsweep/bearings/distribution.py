"""Static load distribution of a radially loaded ball bearing (Stribeck 1907; Sjövall 1933).

The inner ring under a radial load F_r (N) along θ = 0 moves by δ_r (m) along it; ball i at
ψ_i = φ + 2π(i−1)/N_b is compressed by δ_i = δ_r cos ψ_i cos α0 − γ_r and radial equilibrium

    Σ_i K_b δ_i^{3/2} H(δ_i) cos α0 cos ψ_i = F_r                                    (1)

fixes δ_r (monotone in δ_r: solved with ``scipy.optimize.brentq``). In the continuous
(many-ball) limit the loads follow Q(ψ) = Q_max [1 − (1 − cos ψ)/(2ε)]^{3/2} over the load
zone |ψ| ≤ ψ_l, with the load-zone parameter ε = (1 − γ_r/(δ_r cos α0))/2 (ε = 1/2 at zero
clearance, half the ring loaded) and

    F_r = N_b Q_max J_r(ε) cos α0,
    J_r(ε) = (1/2π) ∫_{−ψ_l}^{ψ_l} [1 − (1 − cos ψ)/(2ε)]^{3/2} cos ψ dψ               (2)

the Sjövall (1933) radial integral (Harris & Kotzalas 2006, ch. 7, table of J_r(ε);
Palmgren, *Ball and Roller Bearing Engineering*). Stribeck (1907): for zero clearance
Q_max ≈ 4.37 F_r/(N_b cos α0) (= 1/J_r(1/2)); his practical Q_max ≈ 5 F_r/(N_b cos α0)
allows for the clearance of normal running (ε ≈ 0.3–0.4).

Only radial equilibrium is solved (x_a = 0, the ring axially held): for α0 > 0 the balls then
press the ring axially with the induced force Σ Q_i sin α0, reported as ``axial_reaction``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.integrate import quad
from scipy.optimize import brentq

from gearsweep.bearings.geometry import BallBearing


@dataclass(frozen=True)
class LoadDistribution:
    """Solution of the radial equilibrium (1) of :func:`radial_load_distribution`.

    Attributes
    ----------
    radial_load : float
        F_r (N).
    radial_displacement : float
        δ_r (m), inner ring along the load.
    angles : ndarray, shape (N_b,)
        ψ_i (rad) from the load line.
    ball_loads : ndarray, shape (N_b,)
        Q_i (N).
    max_ball_load : float
        Q_max = max Q_i (N).
    stribeck_factor : float
        Q_max N_b cos α0 / F_r (≈ 4.37 at zero clearance, ≈ 5 with normal clearance).
    epsilon : float
        Load-zone parameter ε = (1 − γ_r/(δ_r cos α0))/2.
    load_zone_half_angle : float
        ψ_l = arccos(γ_r/(δ_r cos α0)) (rad) (π when γ_r ≤ −δ_r cos α0: all balls loaded).
    n_loaded : int
        Number of balls with Q_i > 0.
    axial_reaction : float
        Σ Q_i sin α0 (N), the axial push of the balls induced by the radial load.
    """

    radial_load: float
    radial_displacement: float
    angles: np.ndarray
    ball_loads: np.ndarray
    max_ball_load: float
    stribeck_factor: float
    epsilon: float
    load_zone_half_angle: float
    n_loaded: int
    axial_reaction: float


def radial_load_distribution(
    bearing: BallBearing, radial_load: float, phase: float = 0.0
) -> LoadDistribution:
    """Ball loads of ``bearing`` under the radial load F_r, solving (1) for δ_r.

    Parameters
    ----------
    bearing : BallBearing
        Geometry, K_b and radial clearance γ_r (a negative γ_r is a preload).
    radial_load : float
        F_r > 0 (N), along θ = 0.
    phase : float
        ψ_1 (rad): 0 puts a ball on the load line (Stribeck's configuration).

    Returns
    -------
    LoadDistribution
    """
    if not radial_load > 0.0:
        raise ValueError(f"radial_load must be positive (got {radial_load})")
    kb, gap = bearing.stiffness, bearing.radial_clearance
    ca = math.cos(bearing.contact_angle)
    psi = phase + 2.0 * np.pi * np.arange(bearing.n_balls) / bearing.n_balls
    cos_psi = np.cos(psi)

    def loads(delta_r: float) -> np.ndarray:
        return kb * np.maximum(delta_r * cos_psi * ca - gap, 0.0) ** 1.5

    def residual(delta_r: float) -> float:
        return float(np.sum(loads(delta_r) * ca * cos_psi)) - radial_load

    c_max = float(cos_psi.max())
    # below lo no ball is loaded (residual = −F_r; for a preload, lo = 0 and the residual is
    # 0 − F_r by symmetry); at hi the most loaded ball alone would carry F_r
    lo = max(gap, 0.0) / (ca * c_max)
    hi = (max(gap, 0.0) + (radial_load / (kb * ca * c_max)) ** (2.0 / 3.0)) / (ca * c_max)
    while residual(hi) < 0.0:  # preloaded rings: the opposite balls unload slowly
        hi *= 2.0
    delta_r = brentq(residual, lo, hi, xtol=1e-16, rtol=1e-14, maxiter=200)
    q = loads(delta_r)
    q_max = float(q.max())
    ratio = gap / (delta_r * ca)
    epsilon = 0.5 * (1.0 - ratio)
    half_angle = math.pi if ratio <= -1.0 else math.acos(min(ratio, 1.0))
    return LoadDistribution(
        radial_load=float(radial_load),
        radial_displacement=float(delta_r),
        angles=psi,
        ball_loads=q,
        max_ball_load=q_max,
        stribeck_factor=q_max * bearing.n_balls * ca / radial_load,
        epsilon=float(epsilon),
        load_zone_half_angle=half_angle,
        n_loaded=int(np.count_nonzero(q > 0.0)),
        axial_reaction=float(np.sum(q) * math.sin(bearing.contact_angle)),
    )


def load_zone_integral(epsilon: float, exponent: float = 1.5) -> float:
    """Sjövall's radial integral J_r(ε) (2) by adaptive quadrature (``scipy.integrate.quad``).

    J_r(ε) = (1/2π) ∫ [1 − (1 − cos ψ)/(2ε)]^n H(·) cos ψ dψ over the load zone, n = 3/2 for
    balls (10/9 for line contact) (Sjövall 1933; Harris & Kotzalas 2006, ch. 7). ε > 0;
    ε ≤ 1: ψ_l = arccos(1 − 2ε); ε > 1 (preload): all of the ring.
    """
    if not epsilon > 0.0:
        raise ValueError(f"epsilon must be positive (got {epsilon})")
    psi_l = math.pi if epsilon >= 1.0 else math.acos(1.0 - 2.0 * epsilon)

    def integrand(psi: float) -> float:
        base = 1.0 - (1.0 - math.cos(psi)) / (2.0 * epsilon)
        return max(base, 0.0) ** exponent * math.cos(psi)

    value, _ = quad(integrand, 0.0, psi_l, epsabs=1e-13, epsrel=1e-12, limit=200)
    return value / math.pi  # symmetric: (1/2π) · 2 ∫_0^ψl


def discrete_load_zone_sum(epsilon: float, n_balls: int, exponent: float = 1.5) -> float:
    """(1/N_b) Σ_i [1 − (1 − cos ψ_i)/(2ε)]^n H(·) cos ψ_i, ψ_i = 2π(i−1)/N_b: the discrete
    form of J_r(ε) (Stribeck's ball sum), → J_r(ε) as N_b → ∞; 1 / this = Q_max N_b cos α0 / F_r
    at ε with a ball on the load line."""
    psi = 2.0 * np.pi * np.arange(n_balls) / n_balls
    base = np.maximum(1.0 - (1.0 - np.cos(psi)) / (2.0 * epsilon), 0.0)
    return float(np.mean(base**exponent * np.cos(psi)))
