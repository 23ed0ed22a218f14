"""Geometry of the pair: involute identities, generation, landmarks, backlash (docs/theory.md#geometry)."""

import math
from dataclasses import replace

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from gearmod.errors import GearmodInputError
from gearmod.geometry import inv, inv_inverse, pair_geometry
from gearmod.spec import Gear, GearPair, Material, load_case

STEEL = Material(206e9, 0.3, 7850.0)


def test_inv_function_and_inverse():
    a = np.radians([5.0, 14.5, 20.0, 25.0, 35.0])
    assert np.allclose(inv(a), np.tan(a) - a, rtol=0, atol=0)
    # inv 20° = 0.014904383867336 (tabulated: Dudley, Handbook of Practical Gear Design, table 2.8)
    assert float(inv(math.radians(20.0))) == pytest.approx(0.0149043839, abs=1e-10)
    for x in a:
        assert inv_inverse(float(inv(x))) == pytest.approx(x, abs=1e-13)


def _planar_mesh(pair):
    """The landmarks of a pair by construction in the plane, from the case's raw numbers only.

    Pinion centre O1 = (0, 0), gear centre O2 = (a, 0); base radii z m cos α / 2 and tip radii
    from the tip diameters. The line of action is the internal common tangent of the base
    circles, T1 = r_b1 (cos θ, sin θ), T2 = O2 − r_b2 (cos θ, sin θ) with (T2 − T1) ⊥ (cos θ, sin θ).
    Its crossings with the tip circles (brentq) give the end points of contact, its crossing
    with the centre line the pitch point; the base pitch is the arc of the base circle between
    adjacent teeth, 2π r_b / z. Returns pinion/gear roll distances measured from T1 / T2 [m].
    """
    from scipy.optimize import brentq

    p, g, a = pair.pinion, pair.gear, pair.centre_distance_m
    rb1 = p.teeth * p.module_m * math.cos(p.pressure_angle_rad) / 2
    rb2 = g.teeth * g.module_m * math.cos(g.pressure_angle_rad) / 2
    ra1, ra2 = p.tip_diameter_m / 2, g.tip_diameter_m / 2
    theta = brentq(lambda t: a * math.cos(t) - rb1 - rb2, 0.0, math.pi / 2)
    u = np.array([math.cos(theta), math.sin(theta)])
    T1, T2 = rb1 * u, np.array([a, 0.0]) - rb2 * u
    L = float(np.linalg.norm(T2 - T1))
    d = (T2 - T1) / L

    def P(s):
        return T1 + s * d

    rho_eap = brentq(lambda s: np.linalg.norm(P(s)) - ra1, 0.0, L)  # pinion tip on the LOA
    rho_sap = brentq(lambda s: np.linalg.norm(P(s) - np.array([a, 0.0])) - ra2, 0.0, L)  # gear tip
    rho_pitch = brentq(lambda s: P(s)[1], 0.0, L)  # the LOA crosses the centre line
    pb = 2 * math.pi * rb1 / p.teeth
    return dict(rb1=rb1, rb2=rb2, L=L, pb=pb, eap=rho_eap, sap=rho_sap, pitch=rho_pitch)


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_landmarks_against_a_planar_construction(case):
    pair = load_case(case)
    geo, c = pair_geometry(pair), _planar_mesh(pair)
    rb1, rb2, L, pb = c["rb1"], c["rb2"], c["L"], c["pb"]
    ra = geo.roll_angles()
    # brentq's default xtol 2e-12 m on roll distances of ~10 mm: relative 1e-9
    tol = 1e-9
    assert geo.base_pitch_m == pytest.approx(pb, rel=1e-13)
    assert geo.loa_length_m == pytest.approx(L, rel=1e-13)
    assert ra["pinion"]["tip"] * rb1 == pytest.approx(c["eap"], rel=tol)
    assert ra["pinion"]["sap"] * rb1 == pytest.approx(c["sap"], rel=tol)
    assert ra["pinion"]["pitch"] * rb1 == pytest.approx(c["pitch"], rel=tol)
    # gear roll distances are measured from T2: the gear sees the path reversed
    assert ra["gear"]["tip"] * rb2 == pytest.approx(L - c["sap"], rel=tol)
    assert ra["gear"]["sap"] * rb2 == pytest.approx(L - c["eap"], rel=tol)
    assert ra["gear"]["pitch"] * rb2 == pytest.approx(L - c["pitch"], rel=tol)
    # single-tooth contact: one base pitch in from each end of the path of contact
    assert ra["pinion"]["lpstc"] * rb1 == pytest.approx(c["eap"] - pb, rel=tol)
    assert ra["pinion"]["hpstc"] * rb1 == pytest.approx(c["sap"] + pb, rel=tol)
    assert ra["gear"]["lpstc"] * rb2 == pytest.approx(L - c["sap"] - pb, rel=tol)
    assert ra["gear"]["hpstc"] * rb2 == pytest.approx(L - c["eap"] + pb, rel=tol)
    assert geo.contact_ratio == pytest.approx((c["eap"] - c["sap"]) / pb, rel=tol)
    for which in ("pinion", "gear"):
        r = ra[which]
        assert r["form"] < r["sap"] < r["lpstc"] < r["pitch"] < r["hpstc"] < r["tip"]


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_involute_flank_points_lie_on_the_involute(case):
    """Point-by-point distance of the generated flank to the involute of the base circle.

    Reference curve: the involute unwound from the base circle, I(t) = r_b (cos t + t sin t,
    sin t − t cos t) in a frame where it starts at polar angle 0, rotated so that it passes
    through the flank's point at the reference radius (r = z m / 2, where the tooth thickness
    is the given s): the flank there is at polar angle s/(2r) from the centreline. Only the
    case's raw numbers (z, m, α, s, tip diameter) enter the reference.
    """
    pair = load_case(case)
    geo = pair_geometry(pair)
    for gg, gear in ((geo.pinion, pair.pinion), (geo.gear_, pair.gear)):
        rb = gear.teeth * gear.module_m * math.cos(gear.pressure_angle_rad) / 2
        r = gear.teeth * gear.module_m / 2
        pts = gg.involute_points(gg.r_form, gg.ra, 50)
        t = np.linspace(0.0, math.sqrt((gear.tip_diameter_m / (2 * rb)) ** 2 - 1) * 1.05, 200001)
        curve = rb * np.column_stack([np.cos(t) + t * np.sin(t), np.sin(t) - t * np.cos(t)])
        # polar angle of I at radius r (from its start), then the rotation onto the flank
        t_r = math.sqrt((r / rb) ** 2 - 1)
        phi_r = t_r - math.atan(t_r)
        flank_r = math.pi / 2 - gear.thickness_m / (2 * r)  # polar angle (from +x) of the flank at r
        rot = flank_r - phi_r  # the flank's polar angle grows with radius, as I's does
        c, s = math.cos(rot), math.sin(rot)
        ref = curve @ np.array([[c, s], [-s, c]])
        dist = np.array([np.min(np.linalg.norm(ref - q, axis=1)) for q in pts])
        # the dense reference has spacing r_b·t·Δt ≤ 0.1 µm: a point on the curve is within
        # 0.05 µm of it (measured max 0.043 µm)
        assert dist.max() < 1e-7, f"{gear.teeth} teeth: flank {dist.max() * 1e6:.3f} µm off the involute"


def test_tractor_thickness_from_addendum_modification():
    # docs/cases.md: s = m(π/2 + 2x tan α) reproduces the stated thicknesses (6.115 / 6.713 mm, 3 decimals)
    pair = load_case("tractor28x43")
    for gear, s_mm in ((pair.pinion, 6.115), (pair.gear, 6.713)):
        x = gear.addendum_modification_m
        s = gear.module_m * (math.pi / 2) + 2 * x * math.tan(gear.pressure_angle_rad)
        assert s * 1e3 == pytest.approx(s_mm, abs=5e-4)
        geo = pair_geometry(pair).gear("pinion" if gear is pair.pinion else "gear")
        # generating shift equals the addendum modification to the table's 3 decimals
        assert geo.generating_shift_m * 1e3 == pytest.approx(x * 1e3, abs=5e-4)


def test_kahraman_backlash_and_infeed():
    geo = pair_geometry(load_case("kahraman1997"))
    # docs/cases.md: stated circumferential backlash 0.1447 mm; tolerance 0.002 mm from the issue
    assert geo.backlash_circumferential_m * 1e3 == pytest.approx(0.1447, abs=0.002)
    # rack infeed x_E m ≈ −0.10 mm (docs/cases.md)
    assert geo.pinion.generating_shift_m * 1e3 == pytest.approx(-0.10, abs=0.005)
    # standard centre distance: operating = reference pressure angle
    assert math.degrees(geo.alpha_w) == pytest.approx(20.0, abs=1e-9)


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_fillet_meets_involute_tangentially_and_root_circle(case):
    geo = pair_geometry(load_case(case))
    for g in (geo.pinion, geo.gear_):
        fil = g.fillet_points(400)
        # fillet starts on the root circle (to round-off)
        assert math.hypot(*fil[0]) == pytest.approx(g.rf, rel=1e-12)
        # ... tangent to it: direction perpendicular to the radius
        d0 = fil[1] - fil[0]
        assert abs(np.dot(d0 / np.linalg.norm(d0), fil[0] / np.linalg.norm(fil[0]))) < 1e-2
        # fillet ends at the form point of the involute
        invp = g.involute_points(g.r_form, g.r_form * (1 + 1e-4), 2)
        assert np.allclose(fil[-1], invp[0], atol=1e-9)
        # tangent continuity: directions of the two curves agree there (angle < 0.5° with 400 points)
        t_fil = fil[-1] - fil[-2]
        t_inv = invp[1] - invp[0]
        cosang = np.dot(t_fil, t_inv) / np.linalg.norm(t_fil) / np.linalg.norm(t_inv)
        assert cosang > math.cos(math.radians(0.5))


def test_root_half_thickness_table_monotone():
    g = pair_geometry(load_case("tractor28x43")).pinion
    y, h = g.half_thickness_table(200)
    assert np.all(np.diff(y) > 0)
    # thickest at the root, positive up to the tip circle (the top land closes at the centreline)
    assert h[0] > h[-2] > 0 and h[-1] == pytest.approx(0.0, abs=1e-12)


def test_mass_and_inertia_from_section_close_to_kahraman_given():
    # The given mass/inertia (2.5161 kg, 0.0074 kg m²) of kahraman1997 are consistent with a
    # 40 mm bore: the generated section gives them within 3 % (mass) and 4 % (inertia),
    # the difference being the hub details the source does not give.
    pair = load_case("kahraman1997")
    g = replace(pair.pinion, mass_kg=None, inertia_kg_m2=None)
    geo = pair_geometry(replace(pair, pinion=g))
    assert geo.pinion.mass_kg == pytest.approx(2.5161, rel=0.03)
    assert geo.pinion.inertia_kg_m2 == pytest.approx(0.0074, rel=0.04)


def _gear(z, x, *, m=3e-3, da_extra=0.0):
    alpha = math.radians(20.0)
    r = z * m / 2
    s = m * (math.pi / 2 + 2 * x * math.tan(alpha))
    return Gear(teeth=z, module_m=m, pressure_angle_rad=alpha, face_width_m=0.02, thickness_m=s,
                tip_diameter_m=2 * (r + m * (1 + x)) + da_extra, root_diameter_m=2 * (r - m * (1.25 - x)),
                bore_diameter_m=0.3 * z * m, hob_tip_radius_m=0.38 * m, material=STEEL,
                addendum_modification_m=x * m)


def _pair(z1, z2, x1, x2, *, torque=200.0):
    # centre distance with no backlash (inv α_w from the shifts) plus a small clearance
    alpha = math.radians(20.0)
    invw = float(inv(alpha)) + 2 * math.tan(alpha) * (x1 + x2) / (z1 + z2)
    aw = inv_inverse(invw)
    a = (z1 + z2) * 3e-3 / 2 * math.cos(alpha) / math.cos(aw) + 5e-5
    return GearPair("random", _gear(z1, x1), _gear(z2, x2), a, torque)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(z1=st.integers(17, 60), z2=st.integers(17, 120), x1=st.floats(0.0, 0.5), x2=st.floats(-0.3, 0.5))
def test_random_valid_pairs_landmarks_ordered(z1, z2, x1, x2):
    try:
        geo = pair_geometry(_pair(z1, z2, x1, x2))
    except GearmodInputError as e:  # a random pair may legitimately not mesh: it must say why
        assert e.field and e.reason
        return
    assert 1.0 <= geo.contact_ratio < 2.0
    for which in ("pinion", "gear"):
        r = geo.roll_angles()[which]
        assert r["form"] <= r["sap"] < r["lpstc"] < r["hpstc"] < r["tip"]
    assert geo.backlash_circumferential_m >= 0


def test_high_contact_ratio_has_no_single_contact_landmarks():
    # z = 80/120 at α = 16° with addenda 1.1 m: ε_α ≈ 2.35 (double/triple contact)
    alpha = math.radians(16.0)
    m = 2e-3

    def g(z):
        r = z * m / 2
        return Gear(teeth=z, module_m=m, pressure_angle_rad=alpha, face_width_m=0.02, thickness_m=m * math.pi / 2,
                    tip_diameter_m=2 * (r + 1.1 * m), root_diameter_m=2 * (r - 1.35 * m), bore_diameter_m=0.05,
                    hob_tip_radius_m=0.2 * m, material=STEEL)

    pair = GearPair("tall", g(80), g(120), 200 * m / 2 * 1.0 + 2e-5, 100.0)
    geo = pair_geometry(pair)
    assert 2.0 < geo.contact_ratio < 2.5
    ra = geo.roll_angles()
    assert ra["pinion"]["lpstc"] is None and ra["gear"]["hpstc"] is None


def test_swapping_pinion_and_gear_swaps_the_geometry():
    """tractor28x43 (28/43 teeth, different shifts and tips): the swapped pair's pinion is the gear."""
    pair = load_case("tractor28x43")
    assert pair.pinion != pair.gear
    swapped = replace(pair, pinion=pair.gear, gear=pair.pinion)
    a, b = pair_geometry(pair), pair_geometry(swapped)
    ra, rb = a.roll_angles(), b.roll_angles()
    assert ra["pinion"] != ra["gear"]  # the two gears' landmarks differ
    assert rb["pinion"] == ra["gear"] and rb["gear"] == ra["pinion"]
    for name in ("backlash_loa_m", "equivalent_mass_kg", "contact_ratio", "loa_length_m", "alpha_w"):
        assert getattr(b, name) == pytest.approx(getattr(a, name), rel=1e-13), name
    assert b.rho_sap1 == pytest.approx(a.loa_length_m - a.rho_tip1, rel=1e-13)


# --------------------------------------------------------------------------- bad input
def _tractor():
    return load_case("tractor28x43")


def test_unreachable_centre_distance():
    p = _tractor()
    with pytest.raises(GearmodInputError, match="centre_distance"):
        pair_geometry(replace(p, centre_distance_m=0.100))


def test_contact_ratio_below_one():
    p = _tractor()
    short = replace(p.pinion, tip_diameter_m=0.0885)  # contact ratio 0.256 (87.5 / 134.5 mm: <= 0, never touch)
    short_g = replace(p.gear, tip_diameter_m=0.1355)
    with pytest.raises(GearmodInputError, match="contact ratio is .* < 1"):
        pair_geometry(replace(p, pinion=short, gear=short_g))


def test_tip_interference_below_form_circle():
    # z = 20 / 60, standard pinion, gear addendum 1.15 m: its tip reaches below the pinion's
    # form circle (SAP roll 2.6° < form roll 3.0°) while tip-root clearance remains
    m, alpha = 3e-3, math.radians(20.0)

    def g(z, ha):
        r = z * m / 2
        return Gear(teeth=z, module_m=m, pressure_angle_rad=alpha, face_width_m=0.02,
                    thickness_m=m * math.pi / 2 - 2e-5, tip_diameter_m=2 * (r + ha * m),
                    root_diameter_m=2 * (r - 1.25 * m), bore_diameter_m=0.3 * z * m, hob_tip_radius_m=0.38 * m,
                    material=STEEL)

    pair_geometry(GearPair("ok", g(20, 1.0), g(60, 1.1), 80 * m / 2, 100.0))
    with pytest.raises(GearmodInputError, match="gear.tip_diameter_mm.*form circle"):
        pair_geometry(GearPair("bad", g(20, 1.0), g(60, 1.15), 80 * m / 2, 100.0))


def test_pointed_tip():
    p = _tractor()
    pointed = replace(p.pinion, tip_diameter_m=0.0975)
    with pytest.raises(GearmodInputError, match="pointed tip|tip_round|tip clearance"):
        pair_geometry(replace(p, pinion=pointed))


def test_negative_backlash():
    p = load_case("kahraman1997")
    thick = replace(p.pinion, thickness_m=0.0048)
    with pytest.raises(GearmodInputError, match="backlash"):
        pair_geometry(replace(p, pinion=thick, gear=replace(p.gear, thickness_m=0.0048)))


def test_non_positive_sizes():
    p = _tractor()
    with pytest.raises(GearmodInputError, match="face_width"):
        replace(p.pinion, face_width_m=0.0)
    with pytest.raises(GearmodInputError, match="finite"):
        replace(p.pinion, module_m=float("nan"))
    with pytest.raises(GearmodInputError, match="torque"):
        replace(p, torque_Nm=0.0)
