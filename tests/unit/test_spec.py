"""Spec files, DESIGN files, built-in cases and bad input (docs/contract.md, docs/theory.md#geometry)."""

import math
import tomllib

import numpy as np
import pytest

from gearmod.errors import GearmodInputError
from gearmod.geometry import pair_geometry
from gearmod.modifications import crowning, design_row, root_relief, row_to_modifications, tip_relief
from gearmod.spec import (
    Modifications,
    builtin_cases,
    case_to_toml,
    design_to_toml,
    load_case,
    load_design,
    parse_case,
)


def test_builtin_cases_listed_with_sources():
    assert builtin_cases() == ["helical28x45", "kahraman1997", "tractor28x43"]
    for name in builtin_cases():
        pair = load_case(name)
        assert pair.name == name
        assert pair.source and pair.assumptions


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_show_round_trip_identical_pair(case, tmp_path):
    pair = load_case(case)
    f = tmp_path / "c.toml"
    f.write_text(case_to_toml(pair))
    again = load_case(f)
    assert again == pair  # frozen dataclasses: field-by-field equality, exact floats


def test_tractor_baseline_values():
    pair = load_case("tractor28x43")
    pin = pair.baseline.pinion
    assert math.degrees(pin.tip.start_roll_rad) == pytest.approx(30.16)
    assert pin.tip.magnitude_m == pytest.approx(16e-6)
    assert math.degrees(pin.root.end_roll_rad) == pytest.approx(14.43)
    assert pair.baseline.gear.crowning_m == pytest.approx(15e-6)
    assert pair.torque_Nm == pytest.approx(470.72)


def test_design_file_round_trip(tmp_path):
    pair = load_case("tractor28x43")
    f = tmp_path / "d.toml"
    f.write_text(design_to_toml(pair.baseline, pair.name))
    mods = load_design(f, pair)
    assert mods.pinion == pair.baseline.pinion and mods.gear == pair.baseline.gear


def _case_dict():
    return tomllib.loads(case_to_toml(load_case("tractor28x43")))


def test_unknown_case():
    with pytest.raises(GearmodInputError, match="CASE.*neither a built-in case"):
        load_case("no-such-case")


def test_unreadable_and_malformed_toml(tmp_path):
    f = tmp_path / "bad.toml"
    f.write_bytes(b"\xff\xfe\x00 not utf8")
    with pytest.raises(GearmodInputError, match="cannot read"):
        load_case(f)
    f.write_text("[pair\ncentre_distance_mm = 1")
    with pytest.raises(GearmodInputError, match="malformed TOML"):
        load_case(f)


def test_missing_and_unknown_keys():
    d = _case_dict()
    del d["pinion"]["teeth"]
    with pytest.raises(GearmodInputError, match=r"pinion\.teeth: missing"):
        parse_case(d)
    d = _case_dict()
    d["gear"]["colour"] = "red"
    with pytest.raises(GearmodInputError, match=r"gear\.colour: unknown key"):
        parse_case(d)
    d = _case_dict()
    del d["pair"]
    with pytest.raises(GearmodInputError, match="pair: missing table"):
        parse_case(d)


@pytest.mark.parametrize("value, reason", [(0.0, "> 0"), (-3.0, "> 0"), (math.nan, "finite"),
                                           (math.inf, "finite"), ("3", "number")])
def test_non_positive_or_non_finite_sizes(value, reason):
    d = _case_dict()
    d["pinion"]["module_mm"] = value
    with pytest.raises(GearmodInputError, match=rf"pinion\.module_mm: .*{reason}"):
        parse_case(d)


def test_bad_torque_and_centre_distance():
    d = _case_dict()
    d["pair"]["torque_Nm"] = 0
    with pytest.raises(GearmodInputError, match="torque_Nm"):
        parse_case(d)
    d = _case_dict()
    d["pair"]["centre_distance_mm"] = 95.0
    with pytest.raises(GearmodInputError, match="centre_distance_mm"):
        parse_case(d)


def test_relief_outside_tooth_and_ending_above_start():
    d = _case_dict()
    d["modifications"]["pinion"]["tip"]["start_roll_deg"] = 40.0  # tip roll is 35.8°
    with pytest.raises(GearmodInputError, match=r"modifications\.pinion\.tip\.start_roll_deg: .*outside the tooth"):
        parse_case(d)
    d = _case_dict()
    d["modifications"]["gear"]["root"]["end_roll_deg"] = 26.0  # above its start 25.21°
    with pytest.raises(GearmodInputError, match=r"modifications\.gear\.root\.end_roll_deg: .*ends above its start"):
        parse_case(d)
    d = _case_dict()
    d["modifications"]["gear"]["root"]["type"] = "cubic"
    with pytest.raises(GearmodInputError, match="type: must be 'linear' or 'parabolic'"):
        parse_case(d)


def test_design_for_other_case(tmp_path):
    k = load_case("kahraman1997")
    f = tmp_path / "d.toml"
    f.write_text(design_to_toml(load_case("tractor28x43").baseline, "tractor28x43"))
    with pytest.raises(GearmodInputError, match="design.case"):
        load_design(f, k)


# --------------------------------------------------------------------------- modifications
def test_relief_shapes_and_zero_length():
    eps = np.linspace(0.3, 0.6, 7)
    lin = tip_relief(eps, 0.4, 10e-6, 0.6, 1)
    par = tip_relief(eps, 0.4, 10e-6, 0.6, 2)
    assert lin[0] == 0 and lin[-1] == pytest.approx(10e-6) and par[-1] == pytest.approx(10e-6)
    u = (eps[4] - 0.4) / 0.2
    assert lin[4] == pytest.approx(10e-6 * u) and par[4] == pytest.approx(10e-6 * u * u)
    # zero-length relief is no relief, never a division by zero
    assert np.all(tip_relief(eps, 0.6, 10e-6, 0.6, 1) == 0)
    assert np.all(root_relief(eps, 0.4, 10e-6, 0.4, 2) == 0)
    # root relief stays at its magnitude below its end
    r = root_relief(eps, 0.45, 8e-6, 0.35, 1)
    assert r[0] == pytest.approx(8e-6) and r[-1] == 0


def test_crowning_parabolic_about_face_centre():
    z = np.array([-11.25e-3, 0.0, 11.25e-3])
    c = crowning(z, 15e-6, 22.5e-3)
    assert c[1] == 0 and c[0] == pytest.approx(15e-6) and c[2] == pytest.approx(15e-6)


def test_design_row_round_trip():
    pair = load_case("tractor28x43")
    geo = pair_geometry(pair)
    row, kinds = design_row(pair.baseline, geo)
    back = row_to_modifications(row, kinds)
    row2, kinds2 = design_row(back, geo)
    assert np.array_equal(row, row2) and np.array_equal(kinds, kinds2)
    none_row, _ = design_row(Modifications(), geo)
    assert none_row[1] == 0 and none_row[3] == 0 and none_row[7] == 0 and none_row[9] == 0


# --------------------------------------------------------------------------- [analysis] per-case defaults
def _case_doc(name="tractor28x43"):
    return tomllib.loads(case_to_toml(load_case(name)))


def test_case_harmonic_count_from_the_case_file():
    # kahraman1997 states 5 harmonics of k(t) (the method's); a case without [analysis] gets 7
    assert load_case("kahraman1997").n_harmonics == 5 and load_case("kahraman1997").dynamic_harmonics == 5
    assert load_case("tractor28x43").n_harmonics is None and load_case("tractor28x43").dynamic_harmonics == 7
    doc = _case_doc()
    doc["analysis"] = {"n_harmonics": 9}
    pair = parse_case(doc)
    assert pair.dynamic_harmonics == 9
    assert parse_case(tomllib.loads(case_to_toml(pair))) == pair  # written back by `gearmod show`
    assert "[analysis]\nn_harmonics = 9" in case_to_toml(pair)


@pytest.mark.parametrize(
    "table, field, reason",
    [
        ({"n_harmonics": 0}, "analysis.n_harmonics", ">= 1"),
        ({"n_harmonics": 51}, "analysis.n_harmonics", "1..50"),
        ({"n_harmonics": 5.0}, "analysis.n_harmonics", "integer"),
        ({"n_harmonics": True}, "analysis.n_harmonics", "integer"),
        ({"harmonics": 5}, "analysis.harmonics", "unknown key"),
        ("five", "analysis", "must be a table"),
    ],
)
def test_bad_analysis_table(table, field, reason):
    doc = _case_doc()
    doc["analysis"] = table
    with pytest.raises(GearmodInputError) as e:
        parse_case(doc)
    assert e.value.field == field and reason in e.value.reason


def test_geometry_does_not_import_spec():
    """spec builds on geometry (validation); geometry builds on the data types only (no cycle)."""
    import ast
    from pathlib import Path

    import gearmod.geometry
    import gearmod.spec_types

    for mod in (gearmod.geometry, gearmod.spec_types):
        tree = ast.parse(Path(mod.__file__).read_text(encoding="utf-8"))
        imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
        assert "spec" not in imported and "gearmod.spec" not in imported
    assert gearmod.spec_types.GearPair is __import__("gearmod.spec").spec.GearPair


@pytest.mark.parametrize("case, reason", [("", "empty name"), ("  ", "empty name"), (None, "got NoneType"),
                                          (5, "got int")])
def test_load_case_refuses_an_empty_or_foreign_case(case, reason):
    """An empty name was read as the folder '.'; None / 5 were looked up as the files 'None' / '5'."""
    with pytest.raises(GearmodInputError, match=f"CASE: .*{reason}"):
        load_case(case)


@pytest.mark.parametrize("kw, field", [({"mods": "x"}, "mods"), ({"settings": 5}, "settings"),
                                       ({"model": object()}, "model")])
def test_analyze_refuses_arguments_of_the_wrong_type(kw, field):
    """gearmod.analyze(case, mods='x') / settings=5 were AttributeErrors deep inside."""
    import gearmod

    with pytest.raises(GearmodInputError, match=f"{field}: must be a "):
        gearmod.analyze("tractor28x43", **kw)
