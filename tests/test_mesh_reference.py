"""Mesh stiffness against an independent open implementation: ROSS (petrobras/ross).

Reference
---------
ROSS, Rotordynamic Open Source Software, https://github.com/petrobras/ross, Apache-2.0
(LICENSE.md). Snapshot read: commit 631a249adbae414d5f5f986479b58f1a4c47935e
(last change of the files used: gear_element.py 4876a3de, mesh.py 39632b39,
tests/test_gear_element.py b1919b2b).

- ross/multi_rotor/gear_element.py, class ``GearElementTVMS``: per-tooth potential-energy
  compliances (Ma, Song, Pang & Wen 2014, Eng. Fail. Anal. 44: 179-194): bending, shear,
  axial integrated over the involute from its form circle r_c to the contact point plus
  over the rack-generated trochoidal fillet down to the root circle; Sainsot, Velex &
  Duverger 2004 gear-body term.
- ross/multi_rotor/mesh.py, class ``Mesh``: Hertz k_h = pi E L / (4 (1 - nu^2)),
  pair k = 1 / (1/k_h + 1/k_1 + 1/k_2), K(theta) over one mesh period.

``_RossTooth`` / ``_RossPair`` below are a transcription of those equations written for this
test (line numbers refer to that commit); they do not import or reuse gearsweep code.
``test_port_reproduces_ross_regression`` checks the transcription against the numbers in
ROSS's own test (ross/tests/test_gear_element.py, pair 62/62, m 2 mm): agreement 7e-16.

What differs between the two formulations (model choices, not bugs on either side)
----------------------------------------------------------------------------------
- Tooth root: ROSS: involute down to the form circle r_c, then the trochoid cut by a rack
  with tip radius rho = c m / (1 - sin alpha) (the tooth widens towards the root, half
  thickness 13.1 mm at the root circle for the 20/20 pair); gearsweep: involute down to the
  base circle, then a straight segment of half thickness r_b sin alpha2 = 8.77 mm.
- Sainsot inputs: ROSS theta_f = (pi/2 + 2 tan a (h_a - rho*) + 2 rho*/cos a) / z (0.1415
  rad for z = 20) and u_f = y(contact) - r_f (the contact point's coordinate on the centre
  line); gearsweep theta_f = alpha3 = asin(r_b sin alpha2 / r_f) (0.1004 rad) and u_f from
  the root circle to where the force line crosses the centre line, r_b / cos alpha1 - r_f.
  At the pitch point the body term of gearsweep is 1.157 x ROSS's: gearsweep's theta_f alone
  gives 1.404 x, its u_f alone 0.869 x (u_f 10.0 mm against 12.2 mm). ROSS's theta_f lies
  outside Sainsot's fit range (0.01-0.12 rad) and differs from its own trochoid's end
  angle on the root circle, b1 / r_p = 0.1506 rad.
- Kinematics (Mesh): ROSS runs the driving tooth from the form circle (alpha_c = 3.02 deg)
  to the tip, linear in the pressure angle over epsilon mesh periods; gearsweep uses the
  actual path of contact s_A..s_E, linear in the roll distance.

Measured, spur pair 20/20, m 10 mm, b 30 mm, alpha 20 deg, E 200 GPa, nu 0.3, bore radius
0.5 r_f (ROSS bore_diameter = r_f, Sainsot h_f = 2 in both), the project / ROSS ratios:

- like with like (ROSS's integrands and Sainsot expression fed with gearsweep's tooth root
  geometry and Sainsot inputs): all components equal to < 1e-12 (z = 20 and z = 60).
- ROSS's tooth model at gearsweep's contact points (11 points s_A..s_E): shear and axial
  1.0011-1.0043, bending 1.110-1.274, body (Sainsot) 1.147-1.425, Hertz 1 exactly,
  one pair 0.8375-0.9023 (gearsweep 10-16 % softer).
- K(phi) with ROSS's compliances and gearsweep's kinematics (100 positions): mean 0.8800,
  min 0.8958, max 0.8707.
- ROSS's full Mesh procedure (its kinematics, 1000 points): ROSS mean 5.7343e8, min
  4.0815e8, max 7.0928e8 N/m against gearsweep (1000 positions) 4.6069e8, 3.2687e8,
  5.6763e8: ratios 0.8034, 0.8008, 0.8003, i.e. gearsweep is 19.7 % / 19.9 % / 20.0 % below
  ROSS. Single-pair maximum 4.2180e8 (ROSS) against 3.3843e8 (ratio 0.8023).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import quad

from gearsweep.mesh import GearPairGeometry, mesh_stiffness
from gearsweep.mesh.geometry import SpurPair
from gearsweep.mesh.potential_energy import hertz_compliance, pair_compliance, tooth_compliance

E, NU = 200e9, 0.3
M, B, Z = 10e-3, 30e-3, 20
ALPHA = math.radians(20.0)
SPUR = GearPairGeometry((Z, Z), M, B, 20.0, youngs=E, poisson=NU)
ROOT = M * Z / 2 - 1.25 * M  # r_f; ROSS bore_diameter = r_f <=> gearsweep bore_ratio 0.5

# Sainsot, Velex & Duverger 2004, Table 1, as typed in ROSS gear_element.py l. 805-810
_ROSS_SAINSOT = (
    (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
    (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
    (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
    (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
)


def _inv(a):
    return math.tan(a) - a  # ross/multi_rotor/utils.py l. 13-28


def _ross_sainsot(beta, u, theta_f, r_f, h, el):
    """1/k_f, gear_element.py l. 794-838: X* = A/θf² + B h² + C h/θf + D/θf + E h + F,
    S_f = 2 r_f θ_f, 1/k_f = cos²β/(E L) [L (u/S_f)² + M u/S_f + P (1 + Q tan²β)]."""
    lm, mm, pm, qm = (
        a / theta_f**2 + b * h**2 + c * h / theta_f + d / theta_f + e * h + f
        for a, b, c, d, e, f in _ROSS_SAINSOT
    )
    sf = 2 * r_f * theta_f
    bracket = lm * (u / sf) ** 2 + mm * u / sf + pm * (1 + qm * math.tan(beta) ** 2)
    return math.cos(beta) ** 2 / el * bracket


class _RossTooth:
    """GearElementTVMS (gear_element.py l. 393-496 and 609-967), transcribed."""

    def __init__(self, z, m, alpha, width, bore_diameter, youngs, poisson, ha=1.0, c=0.25):
        self.z, self.m, self.alpha, self.width, self.youngs = z, m, alpha, width, youngs
        self.shear_modulus = youngs / (2 * (1 + poisson))  # ross/materials.py Material
        self.rb = m * z * math.cos(alpha) / 2
        self.rp = self.rb / math.cos(alpha)
        self.ra = self.rp + ha * m
        # l. 446: form circle, where the rack tip's trochoid meets the involute
        self.rc = math.hypot(self.rb * math.tan(alpha) - ha * m / math.sin(alpha), self.rb)
        self.rf = self.rp - (ha + c) * m  # l. 447
        self.rho = c * m / (1 - math.sin(alpha))  # l. 448, rack tip radius
        rho_ = self.rho / m
        self.alpha_a = math.acos(self.rb / self.ra)  # l. 452
        self.alpha_c = math.acos(self.rb / self.rc)  # l. 453
        # l. 456-460: root angle for Sainsot
        self.theta_f = (
            math.pi / 2 + 2 * math.tan(alpha) * (ha - rho_) + 2 * rho_ / math.cos(alpha)
        ) / z
        self.theta_b = math.pi / (2 * z) + _inv(alpha)  # l. 462
        self.a1 = (ha + c) * m - self.rho  # l. 465
        # l. 467
        self.b1 = math.pi * m / 4 + ha * m * math.tan(alpha) + self.rho * math.cos(alpha)
        self.bore_diameter = bore_diameter
        self.tau_c = self.to_tau(self.alpha_c)  # l. 496

    def to_tau(self, pressure_angle):
        return pressure_angle + _inv(pressure_angle) - self.theta_b  # l. 624

    def involute(self, tau):
        """(y on the centre line, half thickness x, dy/dτ), l. 636 and 691-698."""
        tb, rb = self.theta_b, self.rb
        x = rb * ((tau + tb) * math.cos(tau) - math.sin(tau))
        y = rb * ((tau + tb) * math.sin(tau) + math.cos(tau))
        return y, x, rb * (tau + tb) * math.cos(tau)

    def trochoid(self, gamma):
        """(y, x, dy/dγ) of the transition curve, l. 638-669 and 720-733."""
        a1, b1, rp, rho = self.a1, self.b1, self.rp, self.rho
        phi = (a1 / math.tan(gamma) + b1) / rp
        x = rp * math.sin(phi) - (a1 / math.sin(gamma) + rho) * math.cos(gamma - phi)
        y = rp * math.cos(phi) - (a1 / math.sin(gamma) + rho) * math.sin(gamma - phi)
        t2 = math.tan(gamma) ** 2
        dy = (
            a1 * math.sin(phi) * (1 + t2) / t2
            + a1 * math.cos(gamma) / math.sin(gamma) ** 2 * math.sin(gamma - phi)
            - (a1 / math.sin(gamma) + rho) * math.cos(gamma - phi) * (1 + a1 * (1 + t2) / (rp * t2))
        )
        return y, x, dy

    def integrands(self, beta):
        """Bending, shear, axial integrands f(y, x, dy) for contact at τ = β (l. 840-922):
        I = 2/3 x³ L, A = 2 x L, moment arm cos β (y_op − y) − x_op sin β."""
        y_op, x_op, _ = self.involute(beta)
        cb, sb, el = math.cos(beta), math.sin(beta), self.youngs * self.width
        return (
            lambda y, x, dy: (cb * (y_op - y) - x_op * sb) ** 2 / (el * 2 / 3 * x**3) * dy,
            lambda y, x, dy: 1.2 * cb**2 / (self.shear_modulus * 2 * x * self.width) * dy,
            lambda y, x, dy: sb**2 / (el * 2 * x) * dy,
        )

    def compliances(self, pressure_angle):
        """(1/k_b, 1/k_s, 1/k_a, 1/k_f) [m/N] at the contact of pressure angle α_r
        (``_compute_stiffness``, l. 738-765; integration limits l. 924-967)."""
        beta = self.to_tau(pressure_angle)
        out = []
        for f in self.integrands(beta):
            fillet = quad(lambda g, f=f: f(*self.trochoid(g)), math.pi / 2, self.alpha)[0]
            invol = quad(lambda t, f=f: f(*self.involute(t)), self.tau_c, beta)[0]
            out.append(fillet + invol)
        y_op = self.involute(beta)[0]
        h = self.rf / (0.5 * self.bore_diameter)  # l. 796
        out.append(
            _ross_sainsot(beta, y_op - self.rf, self.theta_f, self.rf, h, self.youngs * self.width)
        )
        return tuple(out)


class _RossPair:
    """Mesh (mesh.py l. 121-326; contact ratio utils.py l. 91-128), transcribed."""

    def __init__(self, driving, driven, poisson):
        self.t1, self.t2 = driving, driven
        self.ratio = driving.z / driven.z
        a = driving.rp + driven.rp
        self.contact_ratio = (
            math.sqrt(driving.ra**2 - driving.rb**2)
            + math.sqrt(driven.ra**2 - driven.rb**2)
            - a * math.sin(driving.alpha)
        ) / (math.pi * driving.m * math.cos(driving.alpha))
        self.kh = math.pi * driving.width * driving.youngs / (4 * (1 - poisson**2))  # l. 179

    def pair(self, d_alpha):  # l. 264-291
        c1 = sum(self.t1.compliances(self.t1.alpha_c + d_alpha))
        c2 = sum(self.t2.compliances(self.t2.alpha_a - self.ratio * d_alpha))
        return 1 / (1 / self.kh + c1 + c2)

    def mesh(self, theta):  # l. 293-328
        cr, tm = self.contact_ratio, 2 * math.pi / self.t1.z
        th = np.mod(theta, tm)
        if np.isclose(th, 0) and theta != 0:  # utils.mod
            th = tm
        d_meshing = (self.t1.alpha_a - self.t1.alpha_c) / cr
        d_alpha = d_meshing / tm * th
        k = self.pair(d_alpha)
        if d_alpha <= d_meshing * (cr - 1):
            k += self.pair(d_alpha + d_meshing)
        return k

    def period(self, n_points=1000):  # get_stiffness_for_mesh_period, l. 411-451
        theta = np.linspace(0, 2 * math.pi / self.t1.z, n_points)
        return np.array([self.mesh(t) for t in theta])


def _ross_20():
    tooth = _RossTooth(Z, M, ALPHA, B, ROOT, E, NU)
    return tooth, _RossPair(tooth, tooth, NU)


# ------------------------------------------------------------------ the port is faithful


def test_port_reproduces_ross_regression():
    # ross/tests/test_gear_element.py (commit b1919b2b): gear_tvms fixture and test_mesh_params
    alpha = 0.3490658503988659
    tooth = _RossTooth(62, 2e-3, alpha, 20e-3, 35e-3, 206e9, 0.3)
    assert tooth.rb == pytest.approx(0.05826094248872632, rel=1e-14)
    assert tooth.rho == pytest.approx(0.0007599016822903686, rel=1e-14)
    assert tooth.theta_f == pytest.approx(0.0456584787349235, rel=1e-14)
    assert tooth.b1 == pytest.approx(0.0030128107986983586, rel=1e-14)
    assert tooth.alpha_c == pytest.approx(0.2577380345253824, rel=1e-14)
    pair = _RossPair(tooth, tooth, 0.3)
    assert pair.contact_ratio == pytest.approx(1.7897798668330458, rel=1e-12)
    assert pair.kh == pytest.approx(3555868607.9093266, rel=1e-12)
    theta = np.linspace(0, 2 * math.pi / 62, 1000)[:5]
    ross = [396622921.3581085, 396738680.0375346, 396854147.2919756, 396969323.136738,
            397084207.5865779]  # fmt: skip
    # measured: 7e-16 relative (ROSS's own test allows 1e-6)
    np.testing.assert_allclose([pair.mesh(t) for t in theta], ross, rtol=1e-9)


# ------------------------------------------------------------------ like with like


def _ross_formulas_project_geometry(z, alpha1):
    """ROSS's integrands and Sainsot expression (``_RossTooth.integrands``, ``_ross_sainsot``)
    on gearsweep's tooth: involute from the base circle (or from the root circle when it lies
    above), straight segment of half thickness r_b sin α2 between root and base circle,
    θ_f = α3, u_f = r_b / cos α1 − r_f (docs/models/mesh_stiffness.md)."""
    tooth = _RossTooth(z, M, ALPHA, B, ROOT, E, NU)
    rb, tb = tooth.rb, tooth.theta_b
    rf = tooth.rf
    if rf <= rb:
        tau_root, xs = -tb, rb * math.sin(tb)
        theta_f = math.asin(xs / rf)
        y_root, y_base = math.sqrt(rf**2 - xs**2), rb * math.cos(tb)
    else:
        tau_root = -(tb - math.sqrt((rf / rb) ** 2 - 1))
        theta_f = tb - _inv(math.acos(rb / rf))
    beta = alpha1  # ROSS's τ at the contact equals gearsweep's α1 (tan α_r − α2)
    out = []
    for f in tooth.integrands(beta):
        opts = dict(epsabs=0, epsrel=1e-13)
        value = quad(lambda t, f=f: f(*tooth.involute(t)), tau_root, beta, **opts)[0]
        if rf <= rb:  # straight segment: x constant, integrate over y directly
            value += quad(lambda y, f=f: f(y, xs, 1.0), y_root, y_base, **opts)[0]
        out.append(value)
    u = rb / math.cos(beta) - rf
    out.append(_ross_sainsot(beta, u, theta_f, rf, 2.0, E * B))
    return out


@pytest.mark.parametrize("z", [20, 60])
def test_like_with_like_components(z):
    # same geometry choices, ROSS's equations: measured < 1e-12 relative on every component
    pair = SpurPair(z, z, M, ALPHA)
    s = np.linspace(pair.path_start, pair.path_end, 7)
    a1 = pair.contact_angles(s)[0]
    project = tooth_compliance(z, ALPHA, a1, E, NU, B)
    ref = np.array([_ross_formulas_project_geometry(z, a) for a in a1]).T
    for got, want in zip(
        (project.bending, project.shear, project.axial, project.fillet), ref, strict=True
    ):
        np.testing.assert_allclose(got, want, rtol=1e-9)
    assert hertz_compliance(E, NU, B) == pytest.approx(1 / _ross_20()[1].kh, rel=1e-14)


# ------------------------------------------------------------------ ROSS's tooth model


def test_ross_tooth_model_at_same_contact_points():
    tooth, rpair = _ross_20()
    pair = SpurPair(Z, Z, M, ALPHA)
    s = np.linspace(pair.path_start, pair.path_end, 11)
    pc = pair_compliance(pair, s, E, NU, B)
    line = pair.centre_distance * math.sin(ALPHA)
    ross_p = np.array([tooth.compliances(math.atan(x / tooth.rb)) for x in s]).T
    ross_g = np.array([tooth.compliances(math.atan((line - x) / tooth.rb)) for x in s]).T
    p = pc.pinion
    ratio = {
        "shear": p.shear / ross_p[1],
        "axial": p.axial / ross_p[2],
        "bending": p.bending / ross_p[0],
        "fillet": p.fillet / ross_p[3],
    }
    ross_k = 1 / (1 / rpair.kh + ross_p.sum(axis=0) + ross_g.sum(axis=0))
    ratio["pair"] = pc.stiffness / ross_k
    # measured ranges over the 11 points (project / ROSS); the bands are the measured range
    # ± 0.005: these are model differences (root geometry, Sainsot's θ_f and u_f), so a change
    # of either formulation by more than ~0.5 % fails here
    measured = {
        "shear": (1.0011, 1.0043),  # thin root region: the two root models barely matter
        "axial": (1.0011, 1.0043),
        "bending": (1.1101, 1.2742),  # straight root segment thinner than ROSS's trochoid
        "fillet": (1.1474, 1.4251),  # θ_f 0.1004 vs 0.1415 rad, u_f to the force line
        "pair": (0.8375, 0.9023),
    }
    for name, (lo, hi) in measured.items():
        assert lo - 0.005 < ratio[name].min() and ratio[name].max() < hi + 0.005, (
            name,
            ratio[name].min(),
            ratio[name].max(),
        )
    assert pc.hertz == pytest.approx(1 / rpair.kh, rel=1e-14)


def test_mesh_against_ross_full_formulation():
    _, rpair = _ross_20()
    ross = rpair.period(1000)  # ROSS's default sampling, endpoints included
    project = mesh_stiffness(SPUR, positions=1000)
    assert rpair.contact_ratio == pytest.approx(project.contact_ratio, rel=1e-12)
    # ROSS: mean 5.7343e8, min 4.0815e8, max 7.0928e8 N/m; project: 4.6069e8, 3.2687e8,
    # 5.6763e8; ratios 0.8034, 0.8008, 0.8003 (project 19.7-20.0 % below ROSS). Band
    # ± 0.005: sampling (1000 points) moves the mean by < 0.1 %, quadrature by < 1e-9.
    assert project.mean / ross.mean() == pytest.approx(0.8034, abs=0.005)
    assert project.min / ross.min() == pytest.approx(0.8008, abs=0.005)
    assert project.max / ross.max() == pytest.approx(0.8003, abs=0.005)
