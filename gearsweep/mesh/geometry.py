"""Geometry of a standard involute spur pair and of the virtual gears of a bevel pair.

Standard full-depth teeth: addendum ``m``, dedendum ``1.25 m``, no profile shift, the
centre distance the standard one ``a = m (z1 + z2) / 2``. Tooth numbers may be non-integer
(the virtual gears of a bevel pair). Positions on the line of action are the distance ``s``
from the pinion's tangent point T1 (towards T2), in metres.

References
----------
- ISO 21771:2007, involute cylindrical gears: base circle, contact ratio.
- Tredgold's approximation and the virtual (equivalent) spur gear of a spiral bevel gear:
  ISO 10300-1:2014, annex on the virtual cylindrical gears (z_v = z / cos δ in the transverse
  section, z_vn = z_v / (cos² β_vb cos β) ≈ z / (cos δ cos³ β) in the normal section).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

ADDENDUM = 1.0
DEDENDUM = 1.25


def involute(angle):
    """inv α = tan α − α (rad → rad; scalar or array)."""
    return np.tan(angle) - angle


@dataclass(frozen=True)
class SpurPair:
    """A standard spur pair (or the virtual spur pair of a bevel slice).

    Attributes
    ----------
    z1, z2 : tooth numbers of pinion and gear (float: virtual gears allowed), > 0
    module : m [m]
    pressure_angle : α [rad]
    """

    z1: float
    z2: float
    module: float
    pressure_angle: float
    addendum: float = ADDENDUM
    dedendum: float = DEDENDUM

    def pitch_radius(self, k: int) -> float:
        """r = m z / 2 [m] of gear ``k`` (0 pinion, 1 gear)."""
        return self.module * (self.z1, self.z2)[k] / 2.0

    def base_radius(self, k: int) -> float:
        """r_b = r cos α [m]."""
        return self.pitch_radius(k) * math.cos(self.pressure_angle)

    def tip_radius(self, k: int) -> float:
        """r_a = r + h_a m [m]."""
        return self.pitch_radius(k) + self.addendum * self.module

    def root_radius(self, k: int) -> float:
        """r_f = r − h_f m [m]; r_f / r_b = (z − 2.5) / (z cos α) for h_f = 1.25."""
        return self.pitch_radius(k) - self.dedendum * self.module

    @property
    def centre_distance(self) -> float:
        """a = m (z1 + z2) / 2 [m]."""
        return self.module * (self.z1 + self.z2) / 2.0

    @property
    def base_pitch(self) -> float:
        """p_b = π m cos α [m]."""
        return math.pi * self.module * math.cos(self.pressure_angle)

    @property
    def path_start(self) -> float:
        """s_A = a sin α − √(r_a2² − r_b2²) [m]: where the gear's tip circle cuts the line of
        action (start of contact for a driving pinion)."""
        a, al = self.centre_distance, self.pressure_angle
        return a * math.sin(al) - math.sqrt(self.tip_radius(1) ** 2 - self.base_radius(1) ** 2)

    @property
    def path_end(self) -> float:
        """s_E = √(r_a1² − r_b1²) [m]: where the pinion's tip circle cuts the line of action."""
        return math.sqrt(self.tip_radius(0) ** 2 - self.base_radius(0) ** 2)

    @property
    def contact_ratio(self) -> float:
        """ε_α = (√(r_a1² − r_b1²) + √(r_a2² − r_b2²) − a sin α) / p_b (ISO 21771)."""
        return (self.path_end - self.path_start) / self.base_pitch

    def half_base_angle(self, k: int) -> float:
        """α2 = π / (2 z) + inv α [rad]: half the angular tooth thickness at the base circle."""
        z = (self.z1, self.z2)[k]
        return math.pi / (2.0 * z) + float(involute(self.pressure_angle))

    def contact_angles(self, s):
        """The angle α1 [rad] between the contact force and the normal to each tooth's centre
        line (Tian 2004 notation), for contact at ``s`` on the line of action.

        Parameters
        ----------
        s : (...) distance from T1 along the line of action [m], within [s_A, s_E]

        Returns
        -------
        (alpha1_pinion, alpha1_gear) : two (...) arrays [rad]; α1 = tan α_r − α2 with α_r
            the pressure angle at the contact radius, tan α_r1 = s / r_b1 and
            tan α_r2 = (a sin α − s) / r_b2.
        """
        s = np.asarray(s, dtype=float)
        line = self.centre_distance * math.sin(self.pressure_angle)
        a1 = s / self.base_radius(0) - self.half_base_angle(0)
        a2 = (line - s) / self.base_radius(1) - self.half_base_angle(1)
        return a1, a2


def pitch_cone_angles(z1: int, z2: int, shaft_angle: float) -> tuple[float, float]:
    """Pitch cone angles δ1, δ2 [rad] of a bevel pair with shaft angle Σ [rad]:
    tan δ1 = sin Σ / (z2 / z1 + cos Σ), δ2 = Σ − δ1 (δ1 = atan(z1 / z2) for Σ = 90°)."""
    d1 = math.atan2(math.sin(shaft_angle), z2 / z1 + math.cos(shaft_angle))
    return d1, shaft_angle - d1
