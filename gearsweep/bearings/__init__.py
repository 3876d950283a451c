"""Rolling-element (ball) bearings: geometry, Hertz stiffness, load distribution, kernel.

Resolution of the bearing model of seed 003 and the classical checks (Stribeck 1907, Sjövall
1933, Harris & Kotzalas 2006, Brewe & Hamrock 1977); see docs/models/bearings.md.

* :class:`BallBearing` (``geometry``): kinematics (cage and ball-pass speed ratios, ball
  angles) and the numpy ball deflections, loads, force and stiffness matrix.
* ``hertz``: K_i, K_o, K_b of the ball contacts from the geometry.
* ``catalogue``: :func:`bearing` (``"6205"``, ``"6206"``, ``"7206B"``, …).
* ``distribution``: :func:`radial_load_distribution`, the Sjövall integral
  :func:`load_zone_integral`.
* ``kernel``: :func:`~gearsweep.bearings.kernel.hertz_bearing_force` for numba right-hand
  sides (import it from ``gearsweep.bearings.kernel``: the numpy parts here import without
  numba).
"""

from gearsweep.bearings.catalogue import CATALOGUE, CatalogueEntry, bearing, bearing_names
from gearsweep.bearings.distribution import (
    LoadDistribution,
    discrete_load_zone_sum,
    load_zone_integral,
    radial_load_distribution,
)
from gearsweep.bearings.geometry import BallBearing
from gearsweep.bearings.hertz import (
    HertzStiffness,
    ball_bearing_stiffness,
    effective_modulus,
    point_contact_stiffness,
    race_curvature_radii,
    series_stiffness,
)

__all__ = [
    "CATALOGUE",
    "BallBearing",
    "CatalogueEntry",
    "HertzStiffness",
    "LoadDistribution",
    "ball_bearing_stiffness",
    "bearing",
    "bearing_names",
    "discrete_load_zone_sum",
    "effective_modulus",
    "load_zone_integral",
    "point_contact_stiffness",
    "race_curvature_radii",
    "radial_load_distribution",
    "series_stiffness",
]
