"""The web and hub keys of a gear (docs/cases.md#web-and-hub): parsing, round trip, one error per bad
value class naming the key, and a case without them bit-identical to before (issue 17 item 1)."""

from __future__ import annotations

import math
import tomllib

import pytest

from gearmod.errors import GearmodInputError
from gearmod.spec import case_to_toml, load_case, parse_case

WEB = dict(bore_diameter_mm=108.0, web_thickness_mm=8.0, hub_diameter_mm=60.0, web_offset_mm=2.0)


def _doc(**gear):
    d = tomllib.loads(case_to_toml(load_case("tractor28x43")))
    d["gear"].update(gear)
    return d


def test_web_keys_parsed_and_written_back():
    pair = parse_case(_doc(**WEB))
    g = pair.gear
    assert (g.web_thickness_m, g.hub_diameter_m, g.web_offset_m) == pytest.approx((8e-3, 60e-3, 2e-3))
    assert g.has_web and not pair.pinion.has_web
    assert parse_case(tomllib.loads(case_to_toml(pair))) == pair


def test_absent_keys_are_todays_solid_disc():
    """No web keys: the Gear, its TOML and its FE cache keys are those of before (nothing web-related
    set or hashed); results are therefore bit-identical (the same inputs reach the same code)."""
    from gearmod.compliance.fe3d import _shape_key
    from gearmod.compliance.web_body import web_key
    from gearmod.geometry import pair_geometry

    pair = load_case("tractor28x43")
    assert pair.gear.web_thickness_m is None and pair.gear.hub_diameter_m is None and pair.gear.web_offset_m is None
    assert "web" not in case_to_toml(pair) and "hub_" not in case_to_toml(pair)
    geo = pair_geometry(pair)
    assert web_key(geo.gear_) == {} and not any("web" in k or "hub" in k for k in _shape_key(geo.gear_))
    assert geo.gear_.r_hub == geo.gear_.ri and geo.gear_.web_z_range() is None
    webbed = pair_geometry(parse_case(_doc(**WEB))).gear_
    assert _shape_key(webbed)["web_thickness_m"] == pytest.approx(8e-3)  # a web changes the FE caches' key


def test_web_adds_its_annulus_to_mass_and_inertia():
    from gearmod.geometry import pair_geometry

    solid = pair_geometry(parse_case(_doc(bore_diameter_mm=108.0))).gear_
    web = pair_geometry(parse_case(_doc(**WEB))).gear_
    rho = 7850.0
    dm = rho * math.pi * (0.054**2 - 0.030**2) * 0.008
    dj = rho * math.pi * (0.054**4 - 0.030**4) * 0.008 / 2
    assert web.mass_kg - solid.mass_kg == pytest.approx(dm, rel=1e-12)
    assert web.inertia_kg_m2 - solid.inertia_kg_m2 == pytest.approx(dj, rel=1e-12)


@pytest.mark.parametrize("gear, field, reason", [
    (dict(WEB, web_thickness_mm=23.0), "gear.web_thickness_mm", "thicker than the face width"),
    (dict(WEB, hub_diameter_mm=110.0), "gear.hub_diameter_mm", "smaller than bore_diameter_mm"),
    (dict(WEB, web_offset_mm=8.0), "gear.web_offset_mm", "outside the 22.5 mm face"),
    (dict(WEB, web_offset_mm=-8.0), "gear.web_offset_mm", "outside the 22.5 mm face"),
    (dict(WEB, web_thickness_mm=math.nan), "gear.web_thickness_mm", "finite"),
    (dict(WEB, hub_diameter_mm=math.inf), "gear.hub_diameter_mm", "finite"),
    (dict(WEB, web_thickness_mm=-2.0), "gear.web_thickness_mm", "> 0"),
    (dict(WEB, hub_diameter_mm=0.0), "gear.hub_diameter_mm", "> 0"),
    (dict(WEB, web_thickness_mm="8"), "gear.web_thickness_mm", "must be a number"),
    (dict(WEB, web_offset_mm=True), "gear.web_offset_mm", "must be a number"),
    (dict(hub_diameter_mm=60.0), "gear.hub_diameter_mm", "applies only with web_thickness_mm"),
    (dict(web_offset_mm=1.0), "gear.web_offset_mm", "applies only with web_thickness_mm"),
    (dict(web_thickness_mm=8.0, bore_diameter_mm=108.0), "gear.hub_diameter_mm", "missing"),
    (dict(WEB, hub_diameter_mm=12.0), "gear.hub_diameter_mm", "too small: root/hub diameter ratio"),
])
def test_bad_web_values_name_the_key(gear, field, reason):
    with pytest.raises(GearmodInputError) as ei:
        parse_case(_doc(**gear))
    assert ei.value.field == field and reason in ei.value.reason, (ei.value.field, ei.value.reason)


def test_analytical_model_warns_that_it_ignores_the_web():
    """The fast model has no web term: analyze says so in model_warnings (a number states its assumptions),
    and reports the web keys of the gear."""
    from gearmod.analysis import analyze
    from gearmod.contact import ContactSettings

    d = analyze(parse_case(_doc(**WEB)), settings=ContactSettings(samples=8, slices=2))
    assert any("gear: the web" in w and "ignored by --stiffness analytical" in w for w in d["model_warnings"])
    assert d["gears"]["gear"]["web_thickness_mm"] == pytest.approx(8.0)
    assert "web_thickness_mm" not in d["gears"]["pinion"]
    plain = analyze("tractor28x43", settings=ContactSettings(samples=8, slices=2))
    assert not any("web" in w for w in plain["model_warnings"])


def test_web_place_in_the_segment_frame():
    """fe3d_mesh.web_z_table: a spur segment's z is the pair's (web at b/2 + e + the gear's face-centre
    shift); a helical segment's frame is turned (z_table = b/2 − z_pair, fe3d_pair's reversed cells), so the
    offset is mirrored; a web beyond the face meshed is refused naming web_offset_mm."""
    from gearmod.compliance.fe3d_mesh import web_z_table
    from gearmod.geometry import pair_geometry

    g = pair_geometry(parse_case(_doc(**dict(WEB, web_offset_mm=3.0)))).gear_
    assert web_z_table(g, 0.0225) == pytest.approx((0.01025, 0.01825))
    assert web_z_table(g, 0.0225, -0.002) == pytest.approx((0.00825, 0.01625))
    assert web_z_table(g, 0.0225, 0.006) == pytest.approx((0.01625, 0.0225))  # clipped to the face
    with pytest.raises(GearmodInputError) as ei:
        web_z_table(g, 0.0225, 0.02)
    assert ei.value.field == "web_offset_mm"
    d = tomllib.loads(case_to_toml(load_case("helical28x45")))
    d["gear"].update(bore_diameter_mm=115.1, web_thickness_mm=10.0, hub_diameter_mm=60.0, web_offset_mm=3.0)
    h = pair_geometry(parse_case(d)).gear_
    assert web_z_table(h, 0.03) == pytest.approx((0.007, 0.017))
