"""Ball-bearing geometry, kinematics and ball-contact forces (numpy, vectorised over time).

Resolution of seed 003 (spiral bevel gears on four rolling bearings), whose ball angles are
θ_i(t) = 2π(i−1)/N_b + (v_bn + v_bw)/(r_bn + r_bw) t and whose bearing forces
F_bx = Σ K_b δ_i^{1.5} H(δ_i) cos ϑ cos θ_i, F_by = … sin θ_i, F_bz = Σ K_b δ_i^{1.5} H(δ_i)
leave δ_i and ϑ undefined. Adopted (docs/models/bearings.md): a ball bearing with a constant
contact angle α0 and a *radial* clearance γ_r (half the diametral clearance P_d; Harris &
Kotzalas 2006, ch. 2). In the bearing frame (r1, r2 radial, a axial) the inner ring is displaced
by (x_r1, x_r2, x_a) from the fixed outer ring; ball i at angle θ_i is compressed by

    δ_i = (x_r1 cos θ_i + x_r2 sin θ_i) cos α0 + s_a x_a sin α0 − γ_r

(s_a = ±1: the side that the angular-contact bearing takes axial load on; for α0 = 0, a
deep-groove bearing, no axial load: the change of contact angle under axial load is ignored),
carries Q_i = K_b δ_i^{3/2} H(δ_i) (Hertz; Harris & Kotzalas 2006, ch. 6–7) and pushes the inner
ring with

    F = −Σ_i Q_i (cos α0 cos θ_i, cos α0 sin θ_i, s_a sin α0).

That is the seed's force with ϑ = α0 and the sign of a restoring force. Ball angles, for a fixed
outer race and an inner ring turning at ω_s (rolling without slip, Harris & Kotzalas 2006,
ch. 8): θ_i(t) = φ + 2π(i−1)/N_b + ω_c t with the cage speed

    ω_c = ω_s r_in / (r_in + r_out) = (ω_s / 2) (1 − D cos α0 / d_m),

r_in, out = (d_m ∓ D cos α0)/2 the race radii at the contacts: the seed's (v_bn + v_bw)/(r_bn +
r_bw) with v_bw = 0. The compliance varies at the ball-pass frequency N_b ω_c (Sunnersjö 1978;
seed 003).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from gearsweep.bearings.hertz import CONFORMITY, E_STEEL, NU_STEEL, ball_bearing_stiffness


@dataclass(frozen=True)
class BallBearing:
    """A single-row ball bearing (deep groove, α0 = 0, or angular contact).

    Parameters
    ----------
    name : str
    bore, outer_diameter : float
        d and D of the rings (m).
    n_balls : int
        N_b.
    ball_diameter, pitch_diameter : float
        D_w and d_m (m).
    contact_angle_deg : float
        α0 (degrees), constant (no change with load).
    radial_clearance : float
        γ_r (m), the *radial* clearance: the inner ring moves γ_r along any radius before a
        ball at that angle touches (half the diametral clearance P_d); negative = preload.
    hertz_stiffness : float or None
        K_b (N/m^{3/2}) of one ball, both contacts in series; None: from the geometry
        (:func:`gearsweep.bearings.hertz.ball_bearing_stiffness`).
    width : float or None
        B (m), for information.
    inner_conformity, outer_conformity : float
        f_i, f_o groove conformities (used only to compute K_b).
    youngs_modulus, poisson_ratio : float
        E (Pa), ν of balls and rings (used only to compute K_b).
    """

    name: str
    bore: float
    outer_diameter: float
    n_balls: int
    ball_diameter: float
    pitch_diameter: float
    contact_angle_deg: float = 0.0
    radial_clearance: float = 0.0
    hertz_stiffness: float | None = None
    width: float | None = None
    inner_conformity: float = CONFORMITY
    outer_conformity: float = CONFORMITY
    youngs_modulus: float = E_STEEL
    poisson_ratio: float = NU_STEEL

    def __post_init__(self) -> None:
        if int(self.n_balls) != self.n_balls or self.n_balls < 3:
            raise ValueError(f"{self.name}: n_balls must be an integer >= 3 (got {self.n_balls})")
        for field in ("bore", "outer_diameter", "ball_diameter", "pitch_diameter"):
            if not getattr(self, field) > 0.0:
                raise ValueError(f"{self.name}: {field} must be positive (m)")
        if not self.bore < self.pitch_diameter < self.outer_diameter:
            raise ValueError(f"{self.name}: need bore < pitch_diameter < outer_diameter")
        if self.ball_diameter >= 0.5 * (self.outer_diameter - self.bore):
            raise ValueError(f"{self.name}: ball_diameter must be below (D - d)/2")
        if self.n_balls * self.ball_diameter >= math.pi * self.pitch_diameter:
            raise ValueError(f"{self.name}: {self.n_balls} balls do not fit on the pitch circle")
        if not 0.0 <= self.contact_angle_deg < 90.0:
            raise ValueError(f"{self.name}: contact_angle_deg must be in [0, 90)")
        if self.hertz_stiffness is not None and not self.hertz_stiffness > 0.0:
            raise ValueError(f"{self.name}: hertz_stiffness must be positive or None")

    # --- derived constants ---------------------------------------------------------------

    @property
    def contact_angle(self) -> float:
        """α0 in radians."""
        return math.radians(self.contact_angle_deg)

    @property
    def gamma(self) -> float:
        """γ = D_w cos α0 / d_m (dimensionless)."""
        return self.ball_diameter * math.cos(self.contact_angle) / self.pitch_diameter

    @property
    def stiffness(self) -> float:
        """K_b (N/m^{3/2}): ``hertz_stiffness`` or, when None, from the geometry."""
        if self.hertz_stiffness is not None:
            return float(self.hertz_stiffness)
        return self.computed_stiffness().total

    def computed_stiffness(self, method: str = "brewe_hamrock"):
        """(K_i, K_o, K_b) (N/m^{3/2}) from the geometry
        (:func:`~gearsweep.bearings.hertz.ball_bearing_stiffness`)."""
        return ball_bearing_stiffness(
            self.ball_diameter,
            self.pitch_diameter,
            self.contact_angle_deg,
            self.inner_conformity,
            self.outer_conformity,
            self.youngs_modulus,
            self.poisson_ratio,
            method,
        )

    def cage_speed_ratio(self) -> float:
        """ω_c / ω_s = (1 − D_w cos α0 / d_m) / 2, fixed outer race (Harris & Kotzalas 2006,
        ch. 8; seed 003 with v_bw = 0)."""
        return 0.5 * (1.0 - self.gamma)

    def ball_pass_frequency_ratio(self) -> float:
        """N_b ω_c / ω_s: the varying-compliance (outer-race ball-pass) frequency per shaft
        revolution (Sunnersjö 1978)."""
        return self.n_balls * self.cage_speed_ratio()

    # --- kinematics and forces -----------------------------------------------------------

    def ball_angles(self, t, shaft_speed: float, phase: float = 0.0) -> np.ndarray:
        """θ_i(t) = phase + 2π(i−1)/N_b + ω_c t (rad), ω_c = ``cage_speed_ratio()`` ω_s.

        Parameters
        ----------
        t : float or array_like, shape (n_t,)
            Time (s).
        shaft_speed : float
            ω_s, inner-ring speed relative to the outer ring (rad/s).
        phase : float
            θ_1 at t = 0 (rad).

        Returns
        -------
        ndarray, shape t.shape + (N_b,)
        """
        t = np.asarray(t, dtype=float)
        omega_c = self.cage_speed_ratio() * shaft_speed
        offsets = 2.0 * np.pi * np.arange(self.n_balls) / self.n_balls
        return phase + offsets + omega_c * t[..., None]

    def ball_deflections(self, x_r1, x_r2, x_a, angles, axial_sign: float = 1.0) -> np.ndarray:
        """δ_i = (x_r1 cos θ_i + x_r2 sin θ_i) cos α0 + s_a x_a sin α0 − γ_r (m).

        Parameters
        ----------
        x_r1, x_r2, x_a : float or array_like, shape (n_t,)
            Inner-ring displacement relative to the outer ring, bearing frame (m).
        angles : array_like, shape (n_t, N_b) or (N_b,)
            Ball angles θ_i (rad), e.g. from :meth:`ball_angles`.
        axial_sign : {+1, −1}
            s_a, the side on which the bearing takes axial load.

        Returns
        -------
        ndarray, shape broadcast(x.shape + (1,), angles.shape)
            Positive where the ball is compressed.
        """
        angles = np.asarray(angles, dtype=float)
        x_r1, x_r2, x_a = (np.asarray(v, dtype=float)[..., None] for v in (x_r1, x_r2, x_a))
        ca, sa = math.cos(self.contact_angle), math.sin(self.contact_angle)
        return (
            (x_r1 * np.cos(angles) + x_r2 * np.sin(angles)) * ca
            + axial_sign * x_a * sa
            - self.radial_clearance
        )

    def ball_loads(self, x_r1, x_r2, x_a, angles, axial_sign: float = 1.0) -> np.ndarray:
        """Q_i = K_b δ_i^{3/2} H(δ_i) (N), shape as :meth:`ball_deflections`."""
        delta = np.maximum(self.ball_deflections(x_r1, x_r2, x_a, angles, axial_sign), 0.0)
        return self.stiffness * delta**1.5

    def bearing_force(self, x_r1, x_r2, x_a, angles, axial_sign: float = 1.0) -> np.ndarray:
        """Force of the balls on the inner ring, bearing frame (N).

        F = −Σ_i Q_i (cos α0 cos θ_i, cos α0 sin θ_i, s_a sin α0) (seed 003 with ϑ = α0).

        Returns
        -------
        ndarray, shape batch + (3,)
            (F_r1, F_r2, F_a); batch is the broadcast shape of the displacements and of
            ``angles`` without its last (ball) axis.
        """
        angles = np.asarray(angles, dtype=float)
        q = self.ball_loads(x_r1, x_r2, x_a, angles, axial_sign)
        angles = np.broadcast_to(angles, q.shape)
        ca, sa = math.cos(self.contact_angle), math.sin(self.contact_angle)
        return -np.stack(
            (
                ca * np.sum(q * np.cos(angles), axis=-1),
                ca * np.sum(q * np.sin(angles), axis=-1),
                axial_sign * sa * np.sum(q, axis=-1),
            ),
            axis=-1,
        )

    def bearing_stiffness_matrix(
        self, x_r1, x_r2, x_a, angles, axial_sign: float = 1.0
    ) -> np.ndarray:
        """d F / d(x_r1, x_r2, x_a) = −Σ_i (3/2) K_b δ_i^{1/2} H(δ_i) n_i n_iᵀ (N/m), with
        n_i = (cos α0 cos θ_i, cos α0 sin θ_i, s_a sin α0); shape batch + (3, 3)."""
        angles = np.asarray(angles, dtype=float)
        delta = np.maximum(self.ball_deflections(x_r1, x_r2, x_a, angles, axial_sign), 0.0)
        slope = 1.5 * self.stiffness * np.sqrt(delta)
        angles = np.broadcast_to(angles, slope.shape)
        ca, sa = math.cos(self.contact_angle), math.sin(self.contact_angle)
        n = np.stack(
            (ca * np.cos(angles), ca * np.sin(angles), np.full(angles.shape, axial_sign * sa)),
            axis=-1,
        )
        return -np.einsum("...i,...ij,...ik->...jk", slope, n, n)
