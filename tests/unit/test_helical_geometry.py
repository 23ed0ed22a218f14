"""Helical geometry (docs/theory.md#helical-geometry): the ISO 21771 normal/transverse relations, the
common face, the overlap and total contact ratios, β = 0 as the spur geometry, and the checks."""

import math
from dataclasses import replace

import pytest

from gearmod.errors import GearmodInputError
from gearmod.geometry import GearGeometry, PairGeometry, pair_geometry
from gearmod.spec import Gear, GearPair, Material, load_case

HELICAL = "helical28x45"
STEEL = Material(206e9, 0.3)


def _pair(name=HELICAL, **kw) -> GearPair:
    return replace(load_case(name), **kw)


@pytest.mark.parametrize("beta_deg", [0.0, 8.0, 15.0, 25.0, 40.0])
def test_iso21771_relations(beta_deg):
    pair = _pair(helix_angle_rad=math.radians(beta_deg))
    g = GearGeometry(pair.pinion, "pinion", pair.helix_angle_rad)  # no validation: the relations only
    beta, an, mn = pair.helix_angle_rad, pair.pinion.pressure_angle_rad, pair.pinion.module_m
    # 1e-15 relative: the relations are evaluated as written, rounding only
    assert math.sin(g.base_helix_angle_rad) == pytest.approx(math.sin(beta) * math.cos(an), rel=1e-15, abs=1e-300)
    assert math.tan(g.alpha) == pytest.approx(math.tan(an) / math.cos(beta), rel=1e-15)
    assert g.m == pytest.approx(mn / math.cos(beta), rel=1e-15)
    assert g.thickness_m == pytest.approx(pair.pinion.thickness_m / math.cos(beta), rel=1e-15)
    assert g.hob_tip_radius_m == pytest.approx(pair.pinion.hob_tip_radius_m / math.cos(beta) ** 2, rel=1e-15)
    assert g.rb == pytest.approx(g.z * g.m / 2 * math.cos(g.alpha), rel=1e-15)
    assert g.base_pitch_m == pytest.approx(math.pi * g.m * math.cos(g.alpha), rel=1e-15)
    # an identity, not a definition: p_bt cos β_b = π m_n cos α_n (1e-14: a few roundings of trig functions)
    assert g.normal_base_pitch_m == pytest.approx(math.pi * mn * math.cos(an), rel=1e-14)
    assert g.normal_module_m == mn and g.normal_pressure_angle_rad == an


def test_published_worked_example():
    """A helical pair worked "According to ISO 21771:2007" in the spreadsheet "Gear Generating Profile Shift
    Calculations" (scribd document 376176518): m_n 3.5 mm, alpha_n 20 deg, z 31 / 30, working centre
    distance 116.5 mm; quoted there: reference centre distance 114.3447280708 mm, transverse pressure
    angle 21.2990642859 deg, working transverse pressure angle 23.8707609654 deg, sum of profile shift
    coefficients 0.651877131252 (its Eq. 62, no backlash). The excerpt does not state the helix angle:
    beta = 21 deg is our inference (it reproduces the first two quoted values to all their digits)."""
    mn, an, beta, a = 3.5e-3, math.radians(20.0), math.radians(21.0), 116.5e-3
    x_sum, x1 = 0.651877131252, 0.291  # x1: the sheet's pinion profile shift coefficient
    gears = []
    for z, x in ((31, x1), (30, x_sum - x1)):
        d = z * mn / math.cos(beta)
        s = mn * (math.pi / 2 + 2 * x * math.tan(an))  # no thinning: zero backlash
        # tip, root, bore, hob tip: not in the sheet and irrelevant to the quoted values (assumptions)
        gears.append(Gear(z, mn, an, 30e-3, s, d + 2 * mn * (1 + x), d - 2 * mn * (1.25 - x), 0.5 * d,
                          0.38 * mn, STEEL, addendum_modification_m=x * mn))
    pair = GearPair("sheet", gears[0], gears[1], a, 100.0, helix_angle_rad=beta, pinion_hand="right")
    geo = PairGeometry(pair, GearGeometry(gears[0], "pinion", beta), GearGeometry(gears[1], "gear", beta))
    # tolerances: the sheet's last quoted digit (10 decimals) as an absolute bound
    assert (geo.pinion.r + geo.gear_.r) * 1e3 == pytest.approx(114.3447280708, abs=1e-10)
    assert math.degrees(geo.transverse_pressure_angle_rad) == pytest.approx(21.2990642859, abs=1e-10)
    assert math.degrees(geo.alpha_w) == pytest.approx(23.8707609654, abs=1e-10)
    # the quoted x-sum (12 decimals, 3e-12 from the exact value) gives zero backlash: |j_t| is that
    # x-sum error times 2 m_n tan(alpha_n)-ish, below 1e-13 m; 1e-12 m bounds it with margin
    assert abs(geo.backlash_circumferential_m) < 1e-12


def test_transverse_section_is_the_spur_gear_of_the_transverse_values():
    """Every derived number of a helical gear is the one of the spur gear with m_t, α_t, s_t, ρ_t (the
    geometry code runs unchanged on the transverse section). 1e-12 relative: the spur gear's inputs are
    the helical ones after one rounding each."""
    pair = load_case(HELICAL)
    geo = pair_geometry(pair)
    for which in ("pinion", "gear"):
        h = geo.gear(which)
        spur = GearGeometry(replace(h.gear, module_m=h.m, pressure_angle_rad=h.alpha, thickness_m=h.thickness_m,
                                    hob_tip_radius_m=h.hob_tip_radius_m, tip_round_radius_m=h.gear.tip_round_m),
                            which)  # the default tip round is 0.1 m_n, not 0.1 m_t: stated explicitly
        for name in ("rb", "generating_shift_m", "rack_addendum_m", "form_roll_distance_m", "roll_tip_rad",
                     "root_half_angle", "psi_base", "mass_kg", "inertia_kg_m2"):
            assert getattr(h, name) == pytest.approx(getattr(spur, name), rel=1e-12), (which, name)
        assert h.tip_round["tangency_roll"] == pytest.approx(spur.tip_round["tangency_roll"], rel=1e-12)


def test_spur_is_beta_zero_bit_for_bit():
    pair = load_case("tractor28x43")
    geo = pair_geometry(pair)
    for which in ("pinion", "gear"):
        g = geo.gear(which)
        assert g.helix_angle_rad == 0.0
        assert (g.m, g.alpha, g.thickness_m, g.hob_tip_radius_m) == (
            g.gear.module_m, g.gear.pressure_angle_rad, g.gear.thickness_m, g.gear.hob_tip_radius_m)
    assert geo.base_helix_angle_rad == 0.0 and geo.overlap_ratio == 0.0
    assert geo.total_contact_ratio == geo.contact_ratio
    assert geo.common_face_width_m == geo.contact_width_m == min(pair.pinion.face_width_m, pair.gear.face_width_m)
    assert geo.face_centre_offsets_m == (0.0, 0.0)
    assert geo.hand_sign == 1 and pair_geometry(replace(pair, pinion_hand="left")).hand_sign == 1  # spur: no hand
    assert geo.geometry_warnings == []


def test_helical_case_ratios_and_hand():
    pair = load_case(HELICAL)
    geo = pair_geometry(pair)
    b = min(pair.pinion.face_width_m, pair.gear.face_width_m)
    assert geo.common_face_width_m == b
    assert geo.overlap_ratio == pytest.approx(b * math.sin(pair.helix_angle_rad) / (math.pi * 3e-3), rel=1e-15)
    assert geo.total_contact_ratio == pytest.approx(geo.contact_ratio + geo.overlap_ratio, rel=1e-15)
    assert geo.transverse_module_m == pytest.approx(3e-3 / math.cos(math.radians(15)), rel=1e-15)
    assert geo.hand_sign == 1
    assert pair_geometry(replace(pair, pinion_hand="left")).hand_sign == -1
    # the gears mesh: equal transverse base pitches, and (one helix angle) equal normal base pitches
    assert geo.pinion.base_pitch_m == pytest.approx(geo.gear_.base_pitch_m, rel=1e-15)


@pytest.mark.parametrize("offset_mm, b_c_mm, centres_mm", [
    (0.0, 30.0, (0.0, 0.0)),
    (1.0, 30.0, (1.0, 0.0)),    # the 32 mm pinion still covers the 30 mm gear face
    (4.0, 27.0, (2.5, -1.5)),   # pinion face -12..20 mm, gear -15..15 mm: overlap -12..15, centre 1.5
    (-30.0, 1.0, (-15.5, 14.5)),  # pinion -46..-14, gear -15..15: overlap -15..-14
])
def test_common_face_with_an_axial_offset(offset_mm, b_c_mm, centres_mm):
    geo = pair_geometry(_pair(axial_offset_m=offset_mm * 1e-3))
    assert geo.common_face_width_m == pytest.approx(b_c_mm * 1e-3, rel=1e-12)
    assert geo.contact_width_m == geo.common_face_width_m
    assert geo.face_centre_offsets_m == pytest.approx(tuple(c * 1e-3 for c in centres_mm), abs=1e-15)
    # the overlap ratio uses the common face
    assert geo.overlap_ratio == pytest.approx(b_c_mm * 1e-3 * math.sin(math.radians(15)) / (math.pi * 3e-3),
                                              rel=1e-12)


def test_no_common_face_is_refused():
    with pytest.raises(GearmodInputError, match=r"pair\.axial_offset_mm: .*no common face"):
        _pair(axial_offset_m=31e-3)


def test_total_contact_ratio_at_most_one_is_refused_and_below_one_transverse_is_a_warning():
    pair = load_case(HELICAL)
    # shorter tips: eps_alpha drops below 1; the 30 mm face's eps_beta = 0.82 keeps eps_gamma above 1
    short = replace(pair, pinion=replace(pair.pinion, tip_diameter_m=92.0e-3),
                    gear=replace(pair.gear, tip_diameter_m=144.0e-3))
    geo = pair_geometry(short)
    assert geo.contact_ratio < 1.0 < geo.total_contact_ratio
    assert "eps_alpha" in geo.geometry_warnings[0]
    # the same with a 2 mm face: eps_beta = 0.055, eps_gamma <= 1
    narrow = replace(short, pinion=replace(short.pinion, face_width_m=2e-3),
                     gear=replace(short.gear, face_width_m=2e-3))
    with pytest.raises(GearmodInputError, match=r"pair\.helix_angle_deg: total contact ratio .* <= 1"):
        pair_geometry(narrow)
    # and a spur pair with those tips is still refused on eps_alpha
    with pytest.raises(GearmodInputError, match="transverse contact ratio is .* < 1"):
        pair_geometry(replace(short, helix_angle_rad=0.0, name="spur-short"))


def test_different_normal_modules_are_refused():
    pair = load_case(HELICAL)
    for kw in ({"module_m": 3.02e-3}, {"pressure_angle_rad": math.radians(20.5)}):
        with pytest.raises(GearmodInputError, match=r"gear\.module_mm: normal modules or normal pressure angles"):
            pair_geometry(replace(pair, gear=replace(pair.gear, **kw)))


def test_tooth_checks_run_in_the_transverse_section():
    pair = load_case(HELICAL)
    pointed = replace(pair.pinion, tip_diameter_m=98e-3)
    with pytest.raises(GearmodInputError, match=r"pinion\.tip_diameter_mm: pointed tip"):
        GearGeometry(pointed, "pinion", pair.helix_angle_rad).validate()
    g = GearGeometry(pointed, "pinion", pair.helix_angle_rad)
    assert g.thickness_at(g.ra) < 0  # the transverse tooth's tip thickness, which the check uses
    # the diameter the message names: where the flanks meet (zero thickness, to the root finder's 1e-15 rad)
    assert abs(g.thickness_at(g.pointed_radius())) < 1e-12 and g.r_form < g.pointed_radius() < g.ra
    # 9 teeth, x = 0.3, a standard-depth rack: the rack's tip line reaches below the base circle
    undercut = replace(pair.pinion, teeth=9, tip_diameter_m=9 * 3e-3 / math.cos(pair.helix_angle_rad) + 6e-3,
                       root_diameter_m=9 * 3e-3 / math.cos(pair.helix_angle_rad) - 7.5e-3 + 1.8e-3,
                       bore_diameter_m=10e-3, thickness_m=3e-3 * (math.pi / 2 + 2 * 0.3 * math.tan(math.radians(20))),
                       addendum_modification_m=0.9e-3)
    with pytest.raises(GearmodInputError, match=r"pinion\.root_diameter_mm: the generating rack undercuts"):
        GearGeometry(undercut, "pinion", pair.helix_angle_rad).validate()


def test_size_of_the_hob_tip_approximation():
    """docs/theory.md#helical-geometry: the circle of the ellipse's apex curvature, ρ_n / cos² β, against
    the exact tangency of the elliptical round with the transverse flank (at ρ_n (1 − sin α_n) above the
    rack tip line: an affine stretch keeps heights and tangency). The theory manual quotes the numbers
    asserted here (form diameters 0.050 / 0.060 mm, roll 0.16 / 0.10 deg)."""
    geo = pair_geometry(load_case(HELICAL))
    ra = geo.roll_angles()
    for which, d_mm, roll_deg in (("pinion", 0.050, 0.16), ("gear", 0.060, 0.10)):
        g = geo.gear(which)
        y_f = g.rf + g.gear.hob_tip_radius_m * (1 - math.sin(g.normal_pressure_angle_rad))
        rho_exact = g.r * math.sin(g.alpha) - (g.r - y_f) / math.sin(g.alpha)
        diff_mm = 2e3 * (g.r_form - math.hypot(g.rb, rho_exact))
        assert diff_mm == pytest.approx(d_mm, abs=0.0005)  # quoted to 3 decimals
        assert math.degrees(g.roll_form_rad - rho_exact / g.rb) == pytest.approx(roll_deg, abs=0.005)
        assert g.roll_form_rad < ra[which]["sap"]  # both form points below the active profile
