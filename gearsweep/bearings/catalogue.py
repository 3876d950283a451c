"""A small catalogue of standard single-row ball bearings.

Boundary dimensions (bore d, outside diameter D, width B) are the ISO 15 dimension-series values
of the designation. The internal data (number of balls Z, ball diameter D_w, pitch diameter
d_m) are not in ISO 15; where they are taken from:

* 6203, 6205: the Case Western Reserve University Bearing Data Center test bearings (SKF
  6203-2RS JEM fan end: 8 balls of 0.2656 in, d_m 1.122 in; SKF 6205-2RS JEM drive end: 9 balls
  of 0.3126 in, d_m 1.537 in), the geometry quoted with the widely used CWRU data set.
* 6206 (9 × 3/8 in, d_m 46.4 mm), 6207 (9 × 7/16 in): ball complements as commonly quoted for
  these sizes; d_m approximate.
* 6305, 7205B, 7206B, 7206C: **approximate**, estimated ball complements (d_m ≈ (d + D)/2,
  the balls chosen so that the ISO 281 basic dynamic load rating
  C = b_m f_c (cos α)^0.7 Z^{2/3} D_w^{1.8} lands within ~10 % of typical catalogue ratings). Not
  manufacturer data: use them for orders of magnitude, give your own for a real bearing.

All entries have zero clearance and K_b from the geometry unless overridden in :func:`bearing`.
7xxxB: α0 = 40°, 7xxxC: α0 = 15°.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

from gearsweep.bearings.geometry import BallBearing

_INCH = 25.4  # mm


class CatalogueEntry(NamedTuple):
    """One catalogue line; lengths in mm (converted to m by :func:`bearing`)."""

    bore: float
    outer_diameter: float
    width: float
    n_balls: int
    ball_diameter: float
    pitch_diameter: float
    contact_angle_deg: float
    approximate: bool
    source: str


CATALOGUE: dict[str, CatalogueEntry] = {
    "6203": CatalogueEntry(
        17.0, 40.0, 12.0, 8, 0.2656 * _INCH, 1.122 * _INCH, 0.0, False, "CWRU fan end"
    ),
    "6205": CatalogueEntry(
        25.0, 52.0, 15.0, 9, 0.3126 * _INCH, 1.537 * _INCH, 0.0, False, "CWRU drive end"
    ),
    "6206": CatalogueEntry(30.0, 62.0, 16.0, 9, 9.525, 46.4, 0.0, True, "common; d_m approx."),
    "6207": CatalogueEntry(35.0, 72.0, 17.0, 9, 11.1125, 53.5, 0.0, True, "common; d_m approx."),
    "6305": CatalogueEntry(25.0, 62.0, 17.0, 7, 11.5, 43.5, 0.0, True, "estimated"),
    "7205B": CatalogueEntry(25.0, 52.0, 15.0, 12, 7.9375, 38.5, 40.0, True, "estimated"),
    "7206B": CatalogueEntry(30.0, 62.0, 16.0, 13, 9.525, 46.0, 40.0, True, "estimated"),
    "7206C": CatalogueEntry(30.0, 62.0, 16.0, 14, 8.731, 46.0, 15.0, True, "estimated"),
}


def bearing_names() -> list[str]:
    """The catalogue designations, sorted."""
    return sorted(CATALOGUE)


def bearing(name: str, **overrides) -> BallBearing:
    """The catalogue bearing ``name`` as a :class:`BallBearing` (SI units).

    Parameters
    ----------
    name : str
        Designation, e.g. ``"6206"`` (case-insensitive; suffixes such as ``-2RS`` are not
        stripped).
    **overrides
        Any :class:`BallBearing` field, e.g. ``radial_clearance=10e-6`` (m) or
        ``hertz_stiffness=8.5e9`` (N/m^1.5).

    Raises
    ------
    KeyError
        For an unknown designation; the message lists the valid ones.
    """
    key = str(name).strip().upper()
    if key not in CATALOGUE:
        raise KeyError(f"unknown bearing {name!r}; the catalogue has: {', '.join(bearing_names())}")
    e = CATALOGUE[key]
    made = BallBearing(
        name=key,
        bore=e.bore * 1e-3,
        outer_diameter=e.outer_diameter * 1e-3,
        n_balls=e.n_balls,
        ball_diameter=e.ball_diameter * 1e-3,
        pitch_diameter=e.pitch_diameter * 1e-3,
        contact_angle_deg=e.contact_angle_deg,
        width=e.width * 1e-3,
    )
    return dataclasses.replace(made, **overrides) if overrides else made
