"""Mesh stiffness by the potential-energy method (gearsweep.mesh) and `gearsweep stiffness`.

The independent reference for the spur pair z = 20/20, m = 10 mm, b = 30 mm, E = 200 GPa,
ν = 0.3, α = 20° is a second implementation written here: the Cartesian form of the
bending / shear / axial energies (Yang & Lin 1987; Tian 2004) integrated along the tooth
centre line X with scipy.integrate.quad at tight tolerance, the half thickness h(X) found
from the involute in polar form (r, ψ = α2 − inv α_r) by root finding, the straight segment
h = r_b sin α2 between the root and the base circle, the force angle from the pressure angle
at the contact radius (α_r − ψ), and Sainsot's fillet formula with its coefficients typed
again and u_f from the force line's crossing of the centre line. No published K(t) for
exactly this pair was available with certainty (the classical cases of Tian 2004,
Chaari 2009, Wan 2014 and Ma 2015 use other pairs and differ in fillet and body modelling),
so this separate formulation is the reference. Difference found: below 1e-12 relative on
K(φ) (the test allows 1e-7), mean 4.6135e8 N/m, min 3.2717e8, max 5.6762e8 N/m.
"""

from __future__ import annotations

import math
import time

import numpy as np
import pytest
from click.testing import CliRunner
from scipy.integrate import quad
from scipy.optimize import brentq

from gearsweep.cli import main
from gearsweep.config._messages import Ctx
from gearsweep.config.model import read_table
from gearsweep.mesh import (
    GearPairGeometry,
    GeometryError,
    geometry_from_physical,
    iso_stiffness,
    mesh_stiffness,
)
from gearsweep.mesh.geometry import SpurPair
from gearsweep.mesh.potential_energy import pair_compliance
from gearsweep.models.base import _table_reason

E, NU = 200e9, 0.3
M, B, Z = 10e-3, 30e-3, 20
ALPHA = math.radians(20.0)
SPUR = GearPairGeometry((Z, Z), M, B, 20.0, youngs=E, poisson=NU)
SEED003 = GearPairGeometry((12, 48), 5e-3, 37.1e-3, 20.0, 35.0, 90.0, 206e9, 0.3, "bevel", 20)


# ------------------------------------------------------------------ independent reference


def _inv(a):
    return math.tan(a) - a


def _sainsot_inverse_kf(u_over_s, h_f, theta_f, force_angle, el):
    """Sainsot, Velex & Duverger 2004, Eq. (8)-(9) and Table 1, typed again."""
    table = {
        "L": (-5.574e-5, -1.9986e-3, -2.3015e-4, 4.7702e-3, 0.0271, 6.8045),
        "M": (60.111e-5, 28.100e-3, -83.431e-4, -9.9256e-3, 0.1624, 0.9086),
        "P": (-50.952e-5, 185.50e-3, 0.0538e-4, 53.300e-3, 0.2895, 0.9236),
        "Q": (-6.2042e-5, 9.0889e-3, -4.0964e-4, 7.8297e-3, -0.1472, 0.6904),
    }
    x = {}
    for name, (a, b, c, d, e, f) in table.items():
        x[name] = a / theta_f**2 + b * h_f**2 + c * h_f / theta_f + d / theta_f + e * h_f + f
    bracket = x["L"] * u_over_s**2 + x["M"] * u_over_s
    bracket += x["P"] * (1 + x["Q"] * math.tan(force_angle) ** 2)
    return math.cos(force_angle) ** 2 / el * bracket


def _reference_tooth_compliance(z, m, alpha, r_contact, el, nu, bore_ratio=0.5):
    """1/k_b + 1/k_s + 1/k_a + 1/k_f [m/N] of a tooth loaded at radius r_contact (Cartesian)."""
    rb = m * z * math.cos(alpha) / 2
    rf = m * z / 2 - 1.25 * m
    ra = m * z / 2 + m
    a2 = math.pi / (2 * z) + _inv(alpha)
    assert rf < rb  # z = 20: root circle below the base circle

    def psi(r):  # polar half angle of the involute at radius r
        return a2 - _inv(math.acos(rb / r))

    ac = math.acos(rb / r_contact)
    xc, hc = r_contact * math.cos(psi(r_contact)), r_contact * math.sin(psi(r_contact))
    beta = ac - psi(r_contact)  # force angle to the normal of the centre line
    hb = rb * math.sin(a2)
    xb, xf = rb * math.cos(a2), math.sqrt(rf**2 - hb**2)

    def h_of_x(x):
        if x <= xb:
            return hb
        r = brentq(lambda r: r * math.cos(psi(r)) - x, rb, ra, xtol=1e-15, rtol=1e-15)
        return r * math.sin(psi(r))

    def bend(x):
        h = h_of_x(x)
        return ((xc - x) * math.cos(beta) - hc * math.sin(beta)) ** 2 / (el * 2 / 3 * h**3)

    def area(x):
        return 1 / (el * 2 * h_of_x(x))

    opts = dict(epsabs=0, epsrel=1e-13, limit=200)
    ib = quad(bend, xf, xb, **opts)[0] + quad(bend, xb, xc, **opts)[0]
    ia = quad(area, xf, xb, **opts)[0] + quad(area, xb, xc, **opts)[0]
    shear = 1.2 * 2 * (1 + nu) * math.cos(beta) ** 2 * ia
    axial = math.sin(beta) ** 2 * ia
    theta_f = math.asin(hb / rf)
    x_cross = xc - hc * math.tan(beta)  # the force line crosses the centre line
    u_over_s = (x_cross - rf) / (2 * rf * theta_f)
    fillet = _sainsot_inverse_kf(u_over_s, 1 / bore_ratio, theta_f, beta, el)
    return ib + shear + axial + fillet


def _reference_mesh(phases):
    """K(φ) [N/m] of the 20/20 pair from the Cartesian reference."""
    rb, ra = M * Z * math.cos(ALPHA) / 2, M * Z / 2 + M
    a = M * Z
    pb = math.pi * M * math.cos(ALPHA)
    s_a = a * math.sin(ALPHA) - math.sqrt(ra**2 - rb**2)
    s_e = math.sqrt(ra**2 - rb**2)
    kh = math.pi * E * B / (4 * (1 - NU**2))
    out = []
    for phi in phases:
        k = 0.0
        for j in range(3):
            s = s_a + (phi + j) * pb
            if s > s_e + 1e-15:
                continue
            r1 = math.hypot(rb, s)
            r2 = math.hypot(rb, a * math.sin(ALPHA) - s)
            c1 = _reference_tooth_compliance(Z, M, ALPHA, r1, E * B, NU)
            c2 = _reference_tooth_compliance(Z, M, ALPHA, r2, E * B, NU)
            k += 1 / (1 / kh + c1 + c2)
        out.append(k)
    return np.array(out)


def test_spur_against_cartesian_reference():
    # positions = 10: phases 0, 0.1, ..., 0.9 cover double (φ < ε − 1 ≈ 0.557) and single
    # contact; measured difference < 1e-12 relative
    result = mesh_stiffness(SPUR, positions=10)
    reference = _reference_mesh(result.phase)
    np.testing.assert_allclose(result.stiffness, reference, rtol=1e-7)


def test_spur_numbers():
    r = mesh_stiffness(SPUR)
    assert r.mean == pytest.approx(4.6135e8, rel=1e-3)
    assert r.min == pytest.approx(3.2717e8, rel=1e-3)
    assert r.max == pytest.approx(5.6762e8, rel=1e-3)


# ------------------------------------------------------------------ contact ratio, zones


def test_contact_ratio_closed_form():
    for z1, z2, alpha_deg in ((20, 20, 20.0), (17, 63, 20.0), (31, 45, 25.0)):
        g = GearPairGeometry((z1, z2), 4e-3, 20e-3, alpha_deg)
        al = math.radians(alpha_deg)
        m = 4e-3
        ra1, ra2 = m * (z1 / 2 + 1), m * (z2 / 2 + 1)
        rb1, rb2 = m * z1 * math.cos(al) / 2, m * z2 * math.cos(al) / 2
        a = m * (z1 + z2) / 2
        eps = (math.sqrt(ra1**2 - rb1**2) + math.sqrt(ra2**2 - rb2**2) - a * math.sin(al)) / (
            math.pi * m * math.cos(al)
        )
        assert mesh_stiffness(g, 20).contact_ratio == pytest.approx(eps, rel=1e-9)


def test_single_and_double_contact_zones():
    n = 1000
    r = mesh_stiffness(SPUR, positions=n)
    eps = r.contact_ratio
    assert 1 < eps < 2
    assert set(np.unique(r.pairs_in_contact)) == {1, 2}
    double = r.pairs_in_contact == 2
    # double contact on [0, ε − 1), single on [ε − 1, 1)
    assert abs(double.mean() - (eps - 1)) <= 1.0 / n + 1e-12
    assert abs((~double).mean() - (2 - eps)) <= 1.0 / n + 1e-12
    assert np.all(double == (r.phase < eps - 1))
    assert r.stiffness[double].min() > r.stiffness[~double].max()
    # one switch into single contact and one back (at the period's end)
    assert np.count_nonzero(np.diff(double.astype(int))) == 1


# ------------------------------------------------------------------ ISO 6336-1


def test_iso6336_method_b_and_band():
    r = mesh_stiffness(SPUR)
    iso = iso_stiffness((Z, Z), B, r.contact_ratio, 20.0, 0.0, E)
    q = 0.04723 + 0.15551 / Z + 0.25791 / Z
    assert iso.c_th == pytest.approx(1 / q, rel=1e-12)
    # C_M = 0.8, C_R = 1, C_B = 0.975 for h_fP = 1.25 m, E / E_st = 200 / 206
    assert iso.c_prime == pytest.approx(1 / q * 0.8 * 0.975 * 200 / 206, rel=1e-12)
    assert iso.single == pytest.approx(iso.c_prime * 30 * 1e6, rel=1e-12)  # N/µm → N/m
    assert iso.mesh == pytest.approx(iso.single * (0.75 * r.contact_ratio + 0.25), rel=1e-12)
    # Band: the literature's "PE 1.2–2× ISO c′" holds for a rigid gear body (here: 2.5×);
    # with Sainsot's body compliance (51–73 % of a tooth's compliance here) the PE pair
    # comes down to about c′ (measured: 3.384e8 vs c′ b = 3.346e8 N/m, ratio 1.01). ISO's
    # C_M = 0.8 calibrates c′_th to measurements that include the body, so 0.8–2 c′ is the
    # band; the mesh mean against c_γα (4.614e8 vs 4.743e8, ratio 0.97) gets 0.7–2.
    assert 0.8 < r.pair_stiffness.max() / iso.single < 2.0
    assert 0.7 < r.mean / iso.mesh < 2.0


# ------------------------------------------------------------------ bevel slicing


def _spur_of_virtual(zv1, zv2, face_width, phases, youngs, poisson):
    pair = SpurPair(zv1, zv2, 1e-3, ALPHA)
    out = np.zeros(len(phases))
    for j in range(3):
        s = pair.path_start + (phases + j) * pair.base_pitch
        inside = s <= pair.path_end + 1e-15
        k = pair_compliance(pair, s[inside], youngs, poisson, face_width).stiffness
        out[inside] += k
    return out


@pytest.mark.parametrize("face_width", [0.5e-3, 20e-3])
def test_straight_bevel_is_spur_of_virtual_gears(face_width):
    g = GearPairGeometry((18, 54), 4e-3, face_width, 20.0, 0.0, 90.0, E, NU, "bevel", 10)
    r = mesh_stiffness(g, 100)
    d1 = math.atan(18 / 54)
    zv = (18 / math.cos(d1), 54 / math.cos(math.pi / 2 - d1))
    np.testing.assert_allclose(r.virtual_teeth, zv, rtol=1e-12)
    ref = _spur_of_virtual(*zv, face_width, r.phase, E, NU)
    # exact: the compliances are scale-free, so the slices' local modules do not matter
    np.testing.assert_allclose(r.stiffness, ref, rtol=1e-10)
    assert r.face_contact_ratio == 0


def test_spiral_smooths_the_stiffness():
    straight = GearPairGeometry((18, 54), 4e-3, 25e-3, 20.0, 0.0, 90.0, E, NU, "bevel", 20)
    spiral = GearPairGeometry((18, 54), 4e-3, 25e-3, 20.0, 35.0, 90.0, E, NU, "bevel", 20)
    rs, rp = mesh_stiffness(straight), mesh_stiffness(spiral)
    assert rp.relative_peak_to_peak < 0.3 * rs.relative_peak_to_peak
    assert rp.face_contact_ratio > 1
    seed = mesh_stiffness(SEED003)
    assert seed.relative_peak_to_peak < 0.15
    assert seed.contact_ratio == pytest.approx(
        seed.transverse_contact_ratio + seed.face_contact_ratio, rel=1e-12
    )
    # ε_β within 2 % of ISO 10300's b sin β_m / (π m_mn)
    re = 5e-3 * 12 / (2 * math.sin(math.atan(12 / 48)))
    mmn = 5e-3 * (re - 37.1e-3 / 2) / re * math.cos(math.radians(35))
    iso_eb = 37.1e-3 * math.sin(math.radians(35)) / (math.pi * mmn)
    assert seed.face_contact_ratio == pytest.approx(iso_eb, rel=0.02)


def test_speed():
    best = min(_timed(SEED003) for _ in range(3))
    assert best < 0.2  # 200 positions × 20 slices; measured ≈ 0.03 s


def _timed(g):
    t = time.perf_counter()
    mesh_stiffness(g, 200)
    return time.perf_counter() - t


def test_geometry_checks_and_physical():
    with pytest.raises(GeometryError) as exc:
        GearPairGeometry((4, 20), 1e-3, 1e-2)
    assert exc.value.field == "teeth"
    with pytest.raises(GeometryError, match="pressure_angle_deg"):
        GearPairGeometry((20, 20), 1e-3, 1e-2, 50.0)
    ph = {"teeth_pinion": 12.0, "teeth_gear": 48.0, "module": 5e-3, "face_width": 37.1e-3}
    g = geometry_from_physical(ph | {"spiral_angle_deg": 35.0, "youngs_modulus": 206e9})
    assert g == SEED003
    straight = geometry_from_physical(ph | {"teeth_pinion": 20.0, "spiral_angle_deg": None})
    assert (straight.spiral_angle_deg, straight.youngs, straight.kind) == (0.0, 2.06e11, "bevel")
    with pytest.raises(GeometryError, match="interference"):  # 12/48 straight: undercut
        geometry_from_physical(ph)
    with pytest.raises(GeometryError) as exc:
        geometry_from_physical({k: v for k, v in ph.items() if k != "module"})
    assert exc.value.field == "module"
    with pytest.raises(GeometryError) as exc:
        geometry_from_physical(ph | {"poisson_ratio": 0.7})
    assert exc.value.field == "poisson_ratio"


# ------------------------------------------------------------------ CLI

SPUR_ARGS = (
    "stiffness", "--teeth", "20", "20", "--module", "10e-3", "--face-width", "30e-3",
    "--pressure-angle", "20", "--youngs", "200e9", "--poisson", "0.3",
)  # fmt: skip


def invoke(*args):
    return CliRunner().invoke(main, [str(a) for a in args], catch_exceptions=False)


def _parse(output):
    lines = {}
    for line in output.strip().splitlines():
        name, value = line.split(": ", 1)
        lines[name] = value
    return lines


def test_cli_lines_and_table(tmp_path):
    out = tmp_path / "k.csv"
    r = invoke(*SPUR_ARGS, "--out", out, "--positions", "100")
    assert r.exit_code == 0, r.output
    lines = _parse(r.output)
    for name in ("mean_stiffness", "min_stiffness", "max_stiffness"):
        value, unit = lines[name].split()
        assert unit == "N/m" and float(value) > 0
    assert float(lines["mean_stiffness"].split()[0]) == pytest.approx(4.6135e8, rel=1e-3)
    assert float(lines["contact_ratio"]) == pytest.approx(SPUR and 1.556838, abs=1e-6)
    assert float(lines["iso_single_stiffness"].split()[0]) > 0
    assert float(lines["iso_mesh_stiffness"].split()[0]) > 0
    rows = read_table(Ctx(str(tmp_path / "study.yaml")), {"file": "k.csv"}, ("stiffness_table",))
    assert _table_reason(rows) is None
    data = np.array(rows)
    assert data.shape == (100, 2)
    assert data[0, 0] == 0 and np.all(np.diff(data[:, 0]) > 0) and data[-1, 0] < 1
    assert data[:, 1].mean() == pytest.approx(1.0, rel=1e-9)  # normalised by the mean


def test_cli_absolute_and_plot(tmp_path):
    out, fig = tmp_path / "k.csv", tmp_path / "k.png"
    r = invoke(*SPUR_ARGS, "--out", out, "--absolute", "--plot", fig, "--positions", "50")
    assert r.exit_code == 0, r.output
    data = np.array(read_table(Ctx(str(out)), {"file": str(out)}, ("t",)))
    assert data[:, 1].mean() == pytest.approx(float(_parse(r.output)["mean_stiffness"][:12]))
    assert fig.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_cli_study_file(tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text(
        "study: s\nmodel:\n  name: sbg_mesh\n  physical:\n    teeth_pinion: 12\n"
        "    teeth_gear: 48\n    module: 5.0e-3\n    face_width: 37.1e-3\n"
        "    pressure_angle_deg: 20\n    spiral_angle_deg: 35\n    youngs_modulus: 206.0e+9\n"
    )
    r = invoke("stiffness", study, "--positions", "50")
    assert r.exit_code == 0, r.output
    lines = _parse(r.output)
    assert lines["kind"] == "bevel"
    assert float(lines["face_contact_ratio"]) > 1.9
    r2 = invoke("stiffness", study, "--positions", "50", "--spiral-angle", "30")  # override
    assert float(_parse(r2.output)["face_contact_ratio"]) < float(lines["face_contact_ratio"])


@pytest.mark.parametrize(
    "args, named",
    [
        (("--module", "-1"), "--module"),
        (("--teeth", "4", "20"), "--teeth"),
        (("--pressure-angle", "50"), "--pressure-angle"),
        (("--pressure-angle", "0"), "--pressure-angle"),
    ],
)
def test_cli_bad_options(tmp_path, args, named):
    out = tmp_path / "k.csv"
    base = list(SPUR_ARGS)
    for i in range(0, len(args), 1):
        if args[i].startswith("--") and args[i] in base:
            j = base.index(args[i])
            n = 3 if args[i] == "--teeth" else 2
            del base[j : j + n]
    r = CliRunner().invoke(main, base + list(args) + ["--out", str(out)])
    assert r.exit_code == 2
    assert named in r.output
    assert not out.exists()


def test_cli_study_without_geometry(tmp_path):
    study = tmp_path / "study.yaml"
    study.write_text("study: s\nmodel:\n  name: sbg_mesh\n  params: {d3: 1.0}\n")
    out = tmp_path / "k.csv"
    r = CliRunner().invoke(main, ["stiffness", str(study), "--out", str(out)])
    assert r.exit_code == 2
    assert "model.physical" in r.output
    assert not out.exists()
    study.write_text("study: s\nmodel:\n  physical:\n    teeth_pinion: 12\n    teeth_gear: 48\n")
    r = CliRunner().invoke(main, ["stiffness", str(study), "--out", str(out)])
    assert r.exit_code == 2 and "model.physical.module" in r.output
    assert not out.exists()
