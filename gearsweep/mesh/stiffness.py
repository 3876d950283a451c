"""Time-varying mesh stiffness of a spur or (spiral) bevel pair over one mesh period.

Spur pair
---------
One tooth pair enters contact at the start of the path of contact A (s_A on the line of
action) at phase 0 and leaves at E after ε_α mesh periods; the pair j periods behind is at
s = s_A + (φ + j) p_b. K(φ) = Σ_j k_pair(s_A + (φ + j) p_b) over the pairs on [s_A, s_E],
each pair 1 / (1/k_h + Σ_gears (1/k_b + 1/k_s + 1/k_a + 1/k_f))
(:mod:`gearsweep.mesh.potential_energy`). With 1 < ε_α < 2 two pairs carry the load for
φ ∈ [0, ε_α − 1) and one for φ ∈ [ε_α − 1, 1).

Bevel pair: slicing (seed paper 003; the thin-slice method of the helical-gear literature)
------------------------------------------------------------------------------------------
The face width b along the cone, from R_e − b to the outer cone distance
R_e = m_e z1 / (2 sin δ1), is cut into ``slices`` slices of centre R_i. Each slice is a
spur slice of the virtual gears, normal section (the seed's Tredgold gears):
z_v = z / (cos δ cos³ β_m), pressure angle α_n, local normal module m_n(R) = m_e R / R_e
cos β_m, width along the tooth Δw = b / (n cos β_m). Its stiffness is E Δw times a function
of z_v, α_n and the contact position only (the compliances are scale-free), so the local
module enters only through the phase below. The kinematics of a slice are those of the
transverse virtual gears (z / cos δ, α_t = atan(tan α_n / cos β_m), addendum m_n): a pair
is in contact for ε_α (their transverse contact ratio) mesh periods, and the fraction f of
that time maps linearly onto the path of contact of the normal virtual pair, where α1 is
taken. For β_m = 0 the two virtual pairs coincide and the map is the identity.
Spiral phase: at cone distance R the transverse pitch is π m(R), so the contact advances by
tan β_m dR / (π m(R)) of a mesh period per unit width; integrated with constant β_m,
φ_i = φ + (R_e tan β_m / (π m_e)) ln(R_i / R_m), R_m = R_e − b/2 the mean cone distance
(slice i is at local phase φ_i). The face contact ratio is the spread of that phase over
the face, ε_β = (R_e tan β_m / (π m_e)) ln(R_e / (R_e − b)), within ~1 % of ISO 10300's
b sin β_m / (π m_mn) for usual b ≤ R_e / 3; the total contact ratio is ε_γ = ε_α + ε_β.
K(φ) = cos² β_m Σ_pairs Σ_slices in contact k_slice (the seed's sum). A straight bevel pair
(β_m = 0) is exactly the spur pair of its virtual gears with face width b.

References
----------
- Yang D. C. H., Lin J. Y. (1987), J. Mech. Trans. Autom. Des. 109: 189–196.
- Tian X. (2004), MSc thesis, University of Alberta, ch. 2.
- Sainsot P., Velex P., Duverger O. (2004), J. Mech. Des. 126: 748–752.
- Chaari F., Fakhfakh T., Haddar M. (2009), Eur. J. Mech. A/Solids 28: 461–468.
- Wan Z., Cao H., Zi Y., He W., He Z. (2014), Eng. Fail. Anal. 42: 157–177.
- Seed paper 003 (spiral bevel slices; its Table 1 pair).
- ISO 10300-1:2014 (virtual cylindrical gears of bevel gears).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from gearsweep.mesh.geometry import SpurPair, pitch_cone_angles
from gearsweep.mesh.potential_energy import pair_compliance

KINDS = ("spur", "bevel")


class GeometryError(ValueError):
    """A bad gear-pair input; ``field`` names the input (dataclass field or physical key)."""

    def __init__(self, field: str, message: str):
        super().__init__(f"{field}: {message}")
        self.field = field
        self.reason = message


@dataclass(frozen=True)
class GearPairGeometry:
    """Inputs of the mesh-stiffness calculation (SI units, angles in degrees).

    Attributes
    ----------
    teeth : (z1, z2), pinion and gear tooth numbers, each ≥ 5
    module : m [m]: the module (spur) or the outer transverse module m_e (bevel)
    face_width : b [m]
    pressure_angle_deg : α_n, normal pressure angle [deg], in (0, 45)
    spiral_angle_deg : β_m, mean spiral angle [deg] (0: straight bevel; spur: must be 0)
    shaft_angle_deg : Σ, shaft angle of a bevel pair [deg], in (0, 180)
    youngs : E [Pa] (both gears)
    poisson : ν (both gears)
    kind : ``"spur"`` or ``"bevel"``
    slices : number of slices along the face width (bevel)
    bore_ratio : r_int / r_f, the bore of the gear body in Sainsot's fillet formula
    """

    teeth: tuple[int, int]
    module: float
    face_width: float
    pressure_angle_deg: float = 20.0
    spiral_angle_deg: float = 0.0
    shaft_angle_deg: float = 90.0
    youngs: float = 2.06e11
    poisson: float = 0.3
    kind: str = "spur"
    slices: int = 20
    bore_ratio: float = 0.5

    def __post_init__(self):
        teeth = tuple(self.teeth)
        if len(teeth) != 2:
            raise GeometryError("teeth", f"two tooth numbers (pinion, gear), got {self.teeth!r}")
        for z in teeth:
            if isinstance(z, bool) or float(z) != int(z):
                raise GeometryError("teeth", f"tooth numbers must be integers, got {z!r}")
            if int(z) < 5:
                raise GeometryError("teeth", f"tooth numbers must be at least 5, got {int(z)}")
        object.__setattr__(self, "teeth", (int(teeth[0]), int(teeth[1])))
        checks = (
            ("module", self.module > 0, "must be positive [m]"),
            ("face_width", self.face_width > 0, "must be positive [m]"),
            ("pressure_angle_deg", 0 < self.pressure_angle_deg < 45, "must lie in (0, 45) deg"),
            ("spiral_angle_deg", abs(self.spiral_angle_deg) < 60, "must lie in (−60, 60) deg"),
            ("shaft_angle_deg", 0 < self.shaft_angle_deg < 180, "must lie in (0, 180) deg"),
            ("youngs", self.youngs > 0, "must be positive [Pa]"),
            ("poisson", -1 < self.poisson < 0.5, "must lie in (−1, 0.5)"),
            ("kind", self.kind in KINDS, f"must be one of {', '.join(KINDS)}"),
            ("slices", int(self.slices) == self.slices and self.slices >= 1, "must be ≥ 1"),
            ("bore_ratio", 0 < self.bore_ratio < 1, "must lie in (0, 1)"),
        )
        for name, ok, reason in checks:
            if not ok:
                raise GeometryError(name, f"{reason}, got {getattr(self, name)!r}")
        if self.kind == "spur" and self.spiral_angle_deg != 0:
            raise GeometryError("spiral_angle_deg", "a spur pair has no spiral angle; use bevel")
        if self.kind == "bevel" and self.face_width >= self.outer_cone_distance:
            raise GeometryError(
                "face_width",
                f"must be less than the outer cone distance {self.outer_cone_distance:.4g} m",
            )
        for pair in _virtual(self)[:2]:
            if pair.path_start <= 0:
                raise GeometryError(
                    "teeth",
                    "interference: the gear's tip reaches below the pinion's base circle "
                    f"(z = {self.teeth}); standard teeth without profile shift cannot mesh",
                )

    @property
    def cone_angles(self) -> tuple[float, float]:
        """(δ1, δ2) [rad] (bevel)."""
        return pitch_cone_angles(*self.teeth, math.radians(self.shaft_angle_deg))

    @property
    def outer_cone_distance(self) -> float:
        """R_e = m_e z1 / (2 sin δ1) [m] (bevel)."""
        return self.module * self.teeth[0] / (2.0 * math.sin(self.cone_angles[0]))


def _virtual(g: GearPairGeometry) -> tuple[SpurPair, SpurPair, np.ndarray, float]:
    """(normal virtual pair, transverse virtual pair, slice phase shifts (n,), cos β)."""
    alpha = math.radians(g.pressure_angle_deg)
    z1, z2 = g.teeth
    if g.kind == "spur":
        pair = SpurPair(z1, z2, g.module, alpha)
        return pair, pair, np.zeros(1), 1.0
    beta = math.radians(abs(g.spiral_angle_deg))
    cb = math.cos(beta)
    d1, d2 = pitch_cone_angles(z1, z2, math.radians(g.shaft_angle_deg))
    re = g.module * z1 / (2.0 * math.sin(d1))
    rm = re - g.face_width / 2.0
    mmt = g.module * rm / re
    normal = SpurPair(z1 / (math.cos(d1) * cb**3), z2 / (math.cos(d2) * cb**3), mmt * cb, alpha)
    alpha_t = math.atan(math.tan(alpha) / cb)
    transverse = SpurPair(z1 / math.cos(d1), z2 / math.cos(d2), mmt, alpha_t, cb, 1.25 * cb)
    n = int(g.slices)
    radii = re - g.face_width + (np.arange(n) + 0.5) * g.face_width / n
    shifts = re * math.tan(beta) / (math.pi * g.module) * np.log(radii / rm)
    return normal, transverse, shifts, cb


@dataclass(frozen=True)
class MeshStiffness:
    """The mesh stiffness over one mesh period.

    Attributes
    ----------
    geometry : the inputs
    phase : (positions,) phase in [0, 1), strictly increasing (fraction of the mesh period)
    stiffness : (positions,) K(φ) [N/m]
    pairs_in_contact : (positions,) number of tooth pairs with a slice in contact
    contact_ratio : total contact ratio ε_γ = ε_α + ε_β (spur: ε_α)
    transverse_contact_ratio : ε_α (bevel: of the transverse virtual gears)
    face_contact_ratio : ε_β (0 for spur and straight bevel)
    virtual_teeth : (z_v1, z_v2) of the slices (spur: the tooth numbers)
    pair_phase : (m,) time since the reference slice of one tooth pair entered contact
        [mesh periods]
    pair_stiffness : (m,) that pair's stiffness [N/m] (all its slices in contact)
    """

    geometry: GearPairGeometry
    phase: np.ndarray
    stiffness: np.ndarray
    pairs_in_contact: np.ndarray
    contact_ratio: float
    transverse_contact_ratio: float
    face_contact_ratio: float
    virtual_teeth: tuple[float, float]
    pair_phase: np.ndarray = field(repr=False)
    pair_stiffness: np.ndarray = field(repr=False)

    @property
    def mean(self) -> float:
        """Mean of K over the period [N/m] (uniform samples)."""
        return float(self.stiffness.mean())

    @property
    def min(self) -> float:
        """Smallest K [N/m]."""
        return float(self.stiffness.min())

    @property
    def max(self) -> float:
        """Largest K [N/m]."""
        return float(self.stiffness.max())

    @property
    def relative_peak_to_peak(self) -> float:
        """(max − min) / mean."""
        return (self.max - self.min) / self.mean

    def table(self, normalise: bool = True) -> np.ndarray:
        """(positions, 2) samples [phase, K / K_mean] (or [phase, K in N/m])."""
        values = self.stiffness / self.mean if normalise else self.stiffness
        return np.column_stack([self.phase, values])


class _PairModel:
    """k_pair(t) of one tooth pair, t in mesh periods since its reference slice entered."""

    def __init__(self, g: GearPairGeometry):
        self.g = g
        self.normal, self.transverse, self.shifts, cb = _virtual(g)
        self.eps = self.transverse.contact_ratio
        self.scale = cb * cb
        self.width = g.face_width / (len(self.shifts) * cb)

    def __call__(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(T,) times [periods] → ((T,) stiffness [N/m], (T,) whether a slice touches)."""
        tau = t[:, None] + self.shifts[None, :]
        tol = 1e-12
        inside = (tau >= -tol) & (tau <= self.eps + tol)
        k = np.zeros(tau.shape)
        if inside.any():
            f = np.clip(tau[inside] / self.eps, 0.0, 1.0)
            v = self.normal
            s = v.path_start + f * (v.path_end - v.path_start)
            g = self.g
            k[inside] = pair_compliance(
                v, s, g.youngs, g.poisson, self.width, g.bore_ratio
            ).stiffness
        return self.scale * k.sum(axis=1), inside.any(axis=1)


def mesh_stiffness(geometry: GearPairGeometry, positions: int = 200) -> MeshStiffness:
    """Mesh stiffness K(φ) over one mesh period by the potential-energy method.

    Parameters
    ----------
    geometry : the gear pair
    positions : number of uniformly spaced phases φ = i / positions, i = 0 … positions − 1

    Returns
    -------
    MeshStiffness (see its attributes; K in N/m along the line of action)
    """
    if positions < 2:
        raise GeometryError("positions", f"must be at least 2, got {positions}")
    model = _PairModel(geometry)
    phase = np.arange(positions) / positions
    sh = model.shifts
    j = np.arange(math.floor(-sh.max()) - 1, math.ceil(model.eps - sh.min()) + 2)
    t = (phase[None, :] + j[:, None]).reshape(-1)
    k, touching = model(t)
    k = k.reshape(len(j), positions)
    count = touching.reshape(len(j), positions).sum(axis=0)
    window = np.linspace(-sh.max(), model.eps - sh.min(), max(positions, 50))
    if geometry.kind == "bevel" and geometry.spiral_angle_deg != 0:
        beta = math.radians(abs(geometry.spiral_angle_deg))
        re = geometry.outer_cone_distance
        eps_b = (
            re
            * math.tan(beta)
            / (math.pi * geometry.module)
            * math.log(re / (re - geometry.face_width))
        )
    else:
        eps_b = 0.0
    return MeshStiffness(
        geometry=geometry,
        phase=phase,
        stiffness=k.sum(axis=0),
        pairs_in_contact=count,
        contact_ratio=model.eps + eps_b,
        transverse_contact_ratio=model.eps,
        face_contact_ratio=eps_b,
        virtual_teeth=(model.normal.z1, model.normal.z2),
        pair_phase=window,
        pair_stiffness=model(window)[0],
    )


def _physical_value(ph: dict, key: str, default):
    value = ph.get(key)
    return default if value is None else value


def geometry_from_physical(ph: dict) -> GearPairGeometry:
    """The bevel-pair geometry from a model's physical inputs (``model.physical``).

    Parameters
    ----------
    ph : mapping with ``teeth_pinion``, ``teeth_gear``, ``module`` [m], ``face_width`` [m]
        (required) and ``pressure_angle_deg``, ``spiral_angle_deg``, ``shaft_angle_deg``,
        ``youngs_modulus`` [Pa], ``poisson_ratio`` (missing or null: the dataclass defaults)

    Returns
    -------
    GearPairGeometry with ``kind="bevel"``

    Raises
    ------
    GeometryError naming the physical key
    """
    for key in ("teeth_pinion", "teeth_gear", "module", "face_width"):
        if ph.get(key) is None:
            raise GeometryError(key, "required for the mesh stiffness")
    d = GearPairGeometry.__dataclass_fields__
    keys = {
        "teeth_pinion": "teeth",
        "teeth_gear": "teeth",
        "module": "module",
        "face_width": "face_width",
        "pressure_angle_deg": "pressure_angle_deg",
        "spiral_angle_deg": "spiral_angle_deg",
        "shaft_angle_deg": "shaft_angle_deg",
        "youngs_modulus": "youngs",
        "poisson_ratio": "poisson",
    }
    values = {}
    for key in ("teeth_pinion", "teeth_gear", "module", "face_width") + tuple(keys)[4:]:
        raw = _physical_value(ph, key, d[keys[key]].default if key in tuple(keys)[4:] else None)
        try:
            values[key] = float(raw)
        except (TypeError, ValueError):
            raise GeometryError(key, f"must be a number, got {raw!r}") from None
    try:
        return GearPairGeometry(
            teeth=(values["teeth_pinion"], values["teeth_gear"]),
            module=values["module"],
            face_width=values["face_width"],
            pressure_angle_deg=values["pressure_angle_deg"],
            spiral_angle_deg=values["spiral_angle_deg"],
            shaft_angle_deg=values["shaft_angle_deg"],
            youngs=values["youngs_modulus"],
            poisson=values["poisson_ratio"],
            kind="bevel",
        )
    except GeometryError as exc:
        back = {v: k for k, v in keys.items() if k != "teeth_gear"}
        name = "teeth_pinion, teeth_gear" if exc.field == "teeth" else back.get(exc.field)
        raise GeometryError(name or exc.field, exc.reason) from None
