"""``gearmod new-case`` (gearmod.new_case) and every-error-at-once validation of specs (gearmod.spec_errors)."""

from __future__ import annotations

import math

import pytest

from gearmod.cli import main
from gearmod.errors import GearmodInputError
from gearmod.new_case import case_document, inverse_involute, involute, operating_pressure_angle
from gearmod.spec import case_to_toml, load_case
from gearmod.spec_errors import SpecErrors


def test_inverse_involute_round_trip():
    for deg in (5.0, 14.5, 20.0, 25.63, 40.0):
        phi = math.radians(deg)
        assert inverse_involute(involute(phi)) == pytest.approx(phi, abs=1e-12)


def test_centre_distance_of_the_tractor_pair():
    """tractor28x43 states a = 111.0 mm with x m = 1.927 / 2.748 mm; the no-backlash centre distance from
    inv α_w = inv α + 2 tan α (x1+x2)/(z1+z2) is 110.64 mm, and the case's own backlash (2b along the LOA)
    accounts for the difference through Δa = j_n / (2 sin α_w) (0.1 % tolerance: the stated thicknesses and
    centre distance are rounded to 0.001 mm / 0.1 mm in the source)."""
    pair = load_case("tractor28x43")
    z1, z2 = pair.pinion.teeth, pair.gear.teeth
    x1 = pair.pinion.addendum_modification_m / pair.pinion.module_m
    x2 = pair.gear.addendum_modification_m / pair.gear.module_m
    aw = operating_pressure_angle(z1, z2, math.radians(20.0), x1, x2)
    a0 = 3.0 * (z1 + z2) / 2
    a_nobacklash = a0 * math.cos(math.radians(20.0)) / math.cos(aw)
    assert 110.0 < a_nobacklash < 111.0
    from gearmod.analysis import geometry_summary

    jn_mm = geometry_summary(pair)["backlash_loa_um"] / 1000.0
    assert a_nobacklash + jn_mm / (2 * math.sin(aw)) == pytest.approx(111.0, rel=1e-3)


def test_new_case_writes_a_spec_that_analyze_accepts(tmp_path, capsys):
    out = tmp_path / "my.toml"
    code = main(["new-case", "--teeth", "28", "43", "--module", "3", "--pressure-angle", "20", "--shift", "0.3",
                 "0.1", "--face-width", "25", "25", "--torque", "300", "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    pair = load_case(out)
    assert pair.name == "my" and (pair.pinion.teeth, pair.gear.teeth) == (28, 43)
    # d_a = m(z + 2 + 2x), d_f = m(z - 2.5 + 2x)
    assert pair.pinion.tip_diameter_m == pytest.approx(3e-3 * (28 + 2 + 0.6), rel=1e-12)
    assert pair.gear.root_diameter_m == pytest.approx(3e-3 * (43 - 2.5 + 0.2), rel=1e-12)
    for which in ("pinion", "gear"):
        gm = pair.baseline.of(which)
        assert gm.tip is None and gm.root is None and gm.crowning_m == 0.0
    capsys.readouterr()
    assert main(["analyze", str(out), "--samples", "15", "--json"]) == 0
    assert main(["new-case", "--teeth", "28", "43", "--module", "3", "--face-width", "25", "--torque", "300",
                 "--out", str(out)]) == 2  # exists without --force
    assert "--force" in capsys.readouterr().err


@pytest.mark.parametrize(("argv", "field"), [
    (["--teeth", "28", "43", "44"], "--teeth"),
    (["--teeth", "4", "43"], "--teeth"),
    (["--teeth", "28", "43", "--pressure-angle", "60"], "--pressure-angle"),
    (["--teeth", "28", "43", "--backlash", "-1"], "--backlash"),
    (["--teeth", "28", "45", "--helix-angle", "15"], "--hand"),
    (["--teeth", "28", "45", "--helix-angle", "45", "--hand", "right"], "--helix-angle"),
    (["--teeth", "28", "45", "--helix-angle", "-1", "--hand", "right"], "--helix-angle"),
    (["--teeth", "28", "45", "--helix-angle", "nan", "--hand", "right"], "--helix-angle"),
    (["--teeth", "28", "45", "--helix-angle", "15", "--hand", "Right"], "--hand"),
    # refused derived values name the option that set them, the spec field in parentheses
    (["--teeth", "6", "7"], "--teeth/--shift (pinion.root_diameter_mm): the generating rack undercuts"),
    (["--teeth", "28", "43", "--bore", "0"], "--bore (pinion.bore_diameter_mm)"),
    (["--teeth", "28", "43", "--shift", "5", "0"], "--shift (pinion.tip_diameter_mm)"),
    # a centre distance beyond any contact: "never touch", not the formula's negative contact ratio as "< 1"
    (["--teeth", "20", "40", "--backlash", "50"],
     "--shift/--backlash (pair.centre_distance_mm): 163.095 mm is too large for the tip diameters 66.000 / "
     "126.000 mm: the teeth never touch"),
])
def test_new_case_bad_inputs_name_the_flag(tmp_path, capsys, argv, field):
    base = ["new-case", "--module", "3", "--face-width", "25", "--torque", "300", "--out", str(tmp_path / "x.toml")]
    assert main(base + argv) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"gearmod: error: {field}"), err
    assert not (tmp_path / "x.toml").exists()


def test_every_stale_relief_reported_at_once(tmp_path, capsys):
    """A 40/50-tooth pair (inside the calibration range, so analyze exits 0) that kept tractor28x43's
    reliefs (a user who changed the teeth): every relief that now lies outside its tooth is refused in the
    same run, one line each; --unmodified ignores them."""
    from gearmod.new_case import new_case_toml

    text = new_case_toml(teeth=(40, 50), module_mm=3, shift=(0.0,), face_width_mm=(25,), torque_Nm=300, name="x")
    old = case_to_toml(load_case("tractor28x43"))
    text = text[: text.index("[modifications.pinion]")] + old[old.index("[modifications.pinion]"):]
    f = tmp_path / "stale.toml"
    f.write_text(text)
    with pytest.raises(SpecErrors) as exc:
        load_case(f)
    fields = [e.field for e in exc.value.errors]
    assert len(fields) >= 2 and all(x.startswith("modifications.") for x in fields), fields
    assert len(set(fields)) == len(fields)
    capsys.readouterr()
    assert main(["analyze", str(f), "--samples", "15"]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == len(fields) and all(ln.startswith("gearmod: error: modifications.") for ln in lines)
    assert main(["analyze", str(f), "--samples", "15", "--unmodified", "--json"]) == 0


def test_several_field_errors_at_once(tmp_path):
    text = case_to_toml(load_case("tractor28x43"))
    text = text.replace("poisson_ratio = 0.3", "poisson_ratio = -1", 1).replace("torque_Nm = 470.72", 'torque_Nm = "x"')
    text = text.replace("[gear]\n", "[gear]\ncolour = 3\n", 1)
    f = tmp_path / "bad.toml"
    f.write_text(text)
    with pytest.raises(SpecErrors) as exc:
        load_case(f)
    fields = [e.field for e in exc.value.errors]
    assert "pinion.poisson_ratio" in fields and "pair.torque_Nm" in fields and "gear.colour" in fields, fields
    assert str(exc.value).count("\n") == len(fields) - 1


def test_single_error_keeps_its_type(tmp_path):
    """One error is raised as itself (a plain GearmodInputError), as before."""
    with pytest.raises(GearmodInputError) as exc:
        case_document(teeth=(28, 43), module_mm=-3, face_width_mm=(25,), torque_Nm=300)
    assert type(exc.value) is GearmodInputError and exc.value.field == "--module"


def test_helical_new_case_reproduces_the_built_in_centre_distance(tmp_path, capsys):
    """helical28x45 states a = 114.5 mm for x = 0.25 / 0.1421 as the zero-backlash sum of
    inv α_wt = inv α_t + 2 tan α_n (x1+x2)/(z1+z2) (its assumptions): new-case with those shifts and no
    backlash (1 µm: zero rounds to a negative one) gives that centre distance (0.01 mm: the shifts are
    rounded to 4 digits in the case, the 1 µm backlash adds 1.3 µm), the
    normal values as given, d = z m_n / cos β in the tip diameter, and the hands."""
    out = tmp_path / "h.toml"
    code = main(["new-case", "--teeth", "28", "45", "--module", "3", "--shift", "0.25", "0.1421", "--face-width", "32",
                 "30", "--torque", "300", "--backlash", "0.001", "--helix-angle", "15", "--hand", "left",
                 "--out", str(out)])
    assert code == 0, capsys.readouterr().err
    pair = load_case(out)
    assert pair.centre_distance_m == pytest.approx(114.5e-3, abs=1e-5)
    assert pair.helix_angle_rad == pytest.approx(math.radians(15.0), rel=1e-15) and pair.pinion_hand == "left"
    assert pair.pinion.module_m == pytest.approx(3e-3, rel=1e-15)
    d1 = 28 * 3.0 / math.cos(math.radians(15.0))
    assert pair.pinion.tip_diameter_m == pytest.approx((d1 + 2 * 3.0 * 1.25) * 1e-3, abs=1e-9)  # 1e-6 mm rounding
    # beta = 0 is the spur case document, key for key
    kw = dict(teeth=[28, 43], module_mm=3.0, shift=[0.3, 0.1], face_width_mm=[25.0], torque_Nm=300.0)
    assert case_document(**kw) == case_document(**kw, helix_angle_deg=0.0)
