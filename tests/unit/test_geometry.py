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


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_involute_identities(case):
    geo = pair_geometry(load_case(case))
    p, g = geo.pinion, geo.gear_
    assert geo.base_pitch_m == pytest.approx(math.pi * p.m * math.cos(p.alpha), rel=1e-15)
    assert p.base_pitch_m == pytest.approx(g.base_pitch_m, rel=1e-15)
    # both operating pitch points have the roll angle tan α_w
    for gg, rw in ((p, geo.rw1), (g, geo.rw2)):
        assert float(gg.roll(rw)) == pytest.approx(math.tan(geo.alpha_w), rel=1e-12)
    ra = geo.roll_angles()
    pb = geo.base_pitch_m
    for which, gg in (("pinion", p), ("gear", g)):
        r = ra[which]
        assert r["lpstc"] == pytest.approx(r["tip"] - pb / gg.rb, rel=1e-12)  # LPSTC = EAP − p_b
        assert r["hpstc"] == pytest.approx(r["sap"] + pb / gg.rb, rel=1e-12)  # HPSTC = SAP + p_b
        assert r["form"] < r["sap"] < r["lpstc"] < r["pitch"] < r["hpstc"] < r["tip"]
    # the pinion SAP and the gear EAP are the same point of the line of action
    assert p.rb * ra["pinion"]["sap"] + g.rb * ra["gear"]["tip"] == pytest.approx(geo.loa_length_m, rel=1e-12)
    assert geo.contact_ratio == pytest.approx(geo.path_of_contact_m / pb, rel=1e-15)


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


def test_swapping_identical_pair_changes_nothing():
    pair = load_case("kahraman1997")
    swapped = replace(pair, pinion=pair.gear, gear=pair.pinion)
    a, b = pair_geometry(pair), pair_geometry(swapped)
    assert a.roll_angles() == b.roll_angles()
    assert a.backlash_loa_m == b.backlash_loa_m
    assert a.equivalent_mass_kg == b.equivalent_mass_kg


# --------------------------------------------------------------------------- bad input
def _tractor():
    return load_case("tractor28x43")


def test_unreachable_centre_distance():
    p = _tractor()
    with pytest.raises(GearmodInputError, match="centre_distance"):
        pair_geometry(replace(p, centre_distance_m=0.100))


def test_contact_ratio_below_one():
    p = _tractor()
    short = replace(p.pinion, tip_diameter_m=0.0875)
    short_g = replace(p.gear, tip_diameter_m=0.1345)
    with pytest.raises(GearmodInputError, match="contact_ratio"):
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
