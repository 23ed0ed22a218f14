"""Red team, class 9 (issue 16's inputs): helix angle, hand, axial offset, misalignment, lead modifications.

Every hostile value is refused with the one-line error naming the user's field or flag (exit 2), and
every extreme but valid pair gives a finite result (exit 0, or 5 when it lies outside the model's
validity; ``helical28x45`` itself, α_t = 20.65 deg, is inside the calibration's range 20..22.5 deg
since its pressure-angle extension, docs/theory.md#calibration-validity-in-pressure-angle) — never a
traceback, a hang or a NaN. Counted in conftest.REDTEAM (class 9).
"""

from __future__ import annotations

import copy
import dataclasses
import math
from collections import Counter

import numpy as np
import pytest
from hypothesis import strategies as st

from gearmod.errors import GearmodInputError
from gearmod.exit_status import OK, OUTSIDE_VALIDITY

from .conftest import PROFILES, assert_finite_json, builtin_toml, fuzz, redteam, run_cli, to_toml
from .redteam import cli_case, sub_case

CLS = "9"
FAST = ["--samples", "15", "--no-progress"]
MODS = ("modifications", "pinion")


def _doc(edits=None, drop=(), base="helical28x45"):
    d = copy.deepcopy(builtin_toml(base))
    for path in drop:
        t = d
        for k in path[:-1]:
            t = t.get(k, {})
        t.pop(path[-1], None)
    for path, v in (edits or {}).items():
        t = d
        for k in path[:-1]:
            t = t.setdefault(k, {})
        t[path[-1]] = v
    return d


def _write(tmp_path, doc, name="case.toml"):
    f = tmp_path / name
    f.write_text(doc if isinstance(doc, str) else to_toml(doc), encoding="utf-8")
    return f


def ran(capsys, argv) -> dict:
    """Run ``gearmod argv --json``: an accepted run exits 0 or 5 (flagged outside the validity) with one
    strict, finite JSON document on stdout. Counted; returns the document."""
    try:
        code, out, err = run_cli(capsys, [*argv, "--json"])
    except BaseException as e:  # noqa: BLE001 - the traceback a user would see
        redteam(CLS, "traceback")
        pytest.fail(f"{type(e).__name__} escaped main: {e}")
    if code == 1 or "Traceback" in err:
        redteam(CLS, "traceback")
        pytest.fail(err[-2000:])
    try:
        assert code in (OK, OUTSIDE_VALIDITY), (code, err[-2000:])
        doc = assert_finite_json(out)
    except AssertionError:
        redteam(CLS, "silent_wrong")
        raise
    redteam(CLS, "accepted")
    return doc


def api_refused(fn, field):
    try:
        fn()
    except GearmodInputError as e:
        ok = field in e.field and bool(e.reason)
        redteam(CLS, "refused" if ok else "silent_wrong")
        assert ok, (e.field, e.reason)
        return e
    except Exception as e:  # noqa: BLE001
        redteam(CLS, "traceback")
        raise AssertionError(f"{type(e).__name__}: {e}") from e
    redteam(CLS, "silent_wrong")
    pytest.fail(f"accepted; expected a refusal naming {field}")


# --------------------------------------------------------------------------- spec keys
SPEC_REFUSED = [
    ({("pair", "helix_angle_deg"): -1.0}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): 45.0}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): 89.9}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): 1e300}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): math.nan}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): math.inf}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): "15"}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): True}, "pair.helix_angle_deg"),
    ({("pair", "helix_angle_deg"): [15.0]}, "pair.helix_angle_deg"),
    ({("pinion", "hand"): "Right"}, "pinion.hand"),
    ({("pinion", "hand"): 1}, "pinion.hand"),
    ({("pinion", "hand"): ""}, "pinion.hand"),
    ({("gear", "hand"): "right"}, "gear.hand"),  # both right: not an external pair
    ({("gear", "hand"): "LEFT"}, "gear.hand"),
    ({("pair", "axial_offset_mm"): 31.0}, "pair.axial_offset_mm"),  # no overlap of 32 and 30 mm faces
    ({("pair", "axial_offset_mm"): -62.0}, "pair.axial_offset_mm"),
    ({("pair", "axial_offset_mm"): 30.9999}, "pair.axial_offset_mm"),  # a 0.1 um sliver of common face
    ({("pair", "axial_offset_mm"): 1e300}, "pair.axial_offset_mm"),
    ({("pair", "axial_offset_mm"): math.nan}, "pair.axial_offset_mm"),
    ({("pair", "axial_offset_mm"): "0"}, "pair.axial_offset_mm"),
    ({("pair", "misalignment_um"): 1001.0}, "pair.misalignment_um"),
    ({("pair", "misalignment_um"): -1e300}, "pair.misalignment_um"),
    ({("pair", "misalignment_um"): math.nan}, "pair.misalignment_um"),
    ({("pair", "misalignment_um"): -math.inf}, "pair.misalignment_um"),
    ({("pair", "misalignment_um"): "20"}, "pair.misalignment_um"),
    # lead modifications in the case's own table
    ({MODS + ("end_relief_I_um",): -5.0, MODS + ("end_relief_I_length_mm",): 4.0}, "end_relief_I_um"),
    ({MODS + ("end_relief_II_um",): 5.0, MODS + ("end_relief_II_length_mm",): -4.0}, "end_relief_II_length_mm"),
    ({MODS + ("end_relief_I_um",): 5.0, MODS + ("end_relief_I_length_mm",): 33.0}, "end_relief_I_length_mm"),
    ({MODS + ("end_relief_I_um",): 5.0, MODS + ("end_relief_I_length_mm",): 20.0,
      MODS + ("end_relief_II_um",): 5.0, MODS + ("end_relief_II_length_mm",): 12.5}, "end_relief_I_length_mm"),
    ({("modifications", "gear", "end_relief_II_um"): 5.0,  # the gear's face is 30 mm, the pinion's 32
      ("modifications", "gear", "end_relief_II_length_mm"): 31.0}, "modifications.gear.end_relief_I_length_mm"),
    ({MODS + ("end_relief_I_um",): 5.0}, "end_relief_I_length_mm"),  # a depth without its length
    ({MODS + ("end_relief_type",): "cubic"}, "end_relief_type"),
    ({MODS + ("end_relief_type",): 2}, "end_relief_type"),
    ({MODS + ("helix_slope_um",): 1e6}, "helix_slope_um"),
    ({MODS + ("helix_slope_um",): -1001.0}, "helix_slope_um"),
    ({MODS + ("helix_slope_um",): math.nan}, "helix_slope_um"),
    ({MODS + ("end_relief_I_um",): 1e300, MODS + ("end_relief_I_length_mm",): 4.0}, "end_relief_I_um"),
    ({MODS + ("end_relief_I_um",): 5.0, MODS + ("end_relief_I_length_mm",): math.inf}, "end_relief_I_length_mm"),
    ({MODS + ("end_relief_III_um",): 5.0}, "end_relief_III_um"),
]


@pytest.mark.parametrize("edits, field", SPEC_REFUSED, ids=[f"{next(iter(e))[-1]}={next(iter(e.values()))!r}"
                                                            for e, _ in SPEC_REFUSED])
def test_hostile_helical_spec_values_are_refused(edits, field, tmp_path, capsys):
    cli_case(capsys, CLS, ["analyze", _write(tmp_path, _doc(edits)), *FAST], field=field)


def test_missing_hand_of_a_helical_pair_is_refused(tmp_path, capsys):
    for drop in ([("pinion", "hand")], [("pinion", "hand"), ("gear", "hand")]):
        _, _, err = cli_case(capsys, CLS, ["analyze", _write(tmp_path, _doc(drop=drop)), *FAST], field="pinion.hand")
        assert "missing" in err


def test_hand_on_a_spur_pair_has_no_effect(tmp_path, capsys):
    """docs/cases.md: a hand on a spur pair is allowed and changes nothing (both gears' hands included)."""
    plain = ran(capsys, ["analyze", "tractor28x43", *FAST])
    for edits in ({("pinion", "hand"): "left"}, {("pinion", "hand"): "left", ("gear", "hand"): "left"}):
        doc = ran(capsys, ["analyze", _write(tmp_path, _doc(edits, base="tractor28x43")), *FAST])
        assert doc["ppte_um"] == plain["ppte_um"] and doc["ste_mean_um"] == plain["ste_mean_um"]


# --------------------------------------------------------------------------- --misalignment-um
@pytest.mark.parametrize("value", ["inf", "-inf", "1e400", "nan", "1e6", "-1000.5", "", "--", "abc", "0x10", "1,2"])
@pytest.mark.parametrize("command", ["analyze", "map", "optimize"])
def test_misalignment_flag_values_are_refused(command, value, tmp_path, capsys):
    budget = {"analyze": [], "map": ["--grid", "2"], "optimize": ["--generations", "1", "--pop", "2"]}[command]
    _, _, err = cli_case(capsys, CLS, [command, "helical28x45", *FAST, *budget, "--out", tmp_path / "o",
                                       f"--misalignment-um={value}"], field="--misalignment-um")
    assert "[]" not in err  # argparse's value of `--misalignment-um=--` is a list: shown as '--'
    assert not (tmp_path / "o").exists() or not any((tmp_path / "o").iterdir())


def test_misalignment_flag_without_a_value_is_refused(capsys):
    cli_case(capsys, CLS, ["analyze", "helical28x45", *FAST, "--misalignment-um"], field="--misalignment-um")
    cli_case(capsys, CLS, ["analyze", "helical28x45", *FAST, "--misalignment-um", "--"], field="--misalignment-um")


@pytest.mark.parametrize("case", ["helical28x45", "tractor28x43"])
def test_misalignment_over_its_whole_range_stays_physical(case, capsys):
    """Found by this suite: the misalignment separation h f_ma z/b_c was negative at one face end, so the
    STE fell by ~f_ma/2 and turned negative near f_ma = 80 um (helical28x45), and analyze refused a valid
    f_ma naming `torque_Nm`. Counted from first contact (+|f_ma|/2) it stays finite and positive up to the
    1 mm bound, and the K_Hβ grows with |f_ma| (issue 16). ISO method C's c_γβ is the aligned pair's."""
    khb, c_gb = [], set()
    for f in (0.0, 20.0, 100.0, 400.0, 1000.0, -1000.0):
        d = ran(capsys, ["analyze", case, *FAST, f"--misalignment-um={f}"])
        assert d["ste_min_um"] > 0 and d["k0_N_per_m"] > 0
        khb.append(d["face_load_factor_KHbeta"])
        c_gb.add(round(d["iso6336_C_inputs"]["c_gamma_beta_N_per_mm_um"], 9))
    assert all(b >= a * (1 - 1e-9) for a, b in zip(khb[:5], khb[1:5], strict=False)), khb
    assert khb[5] == pytest.approx(khb[4], rel=0.05)  # both signs: a mirrored load, same concentration
    assert len(c_gb) == 1, c_gb  # the method's mesh stiffness does not depend on the misalignment


# --------------------------------------------------------------------------- DESIGN files with lead keys
DESIGN_REFUSED = [
    ("[pinion]\nend_relief_I_um = 5.0\nend_relief_I_length_mm = 33.0\n", "pinion.end_relief_I_length_mm"),
    ("[gear]\nend_relief_I_um = 5.0\nend_relief_I_length_mm = 16.0\nend_relief_II_um = 5.0\n"
     "end_relief_II_length_mm = 16.0\n", "gear.end_relief_I_length_mm"),
    ("[pinion]\nend_relief_II_um = 5.0\n", "pinion.end_relief_II_length_mm"),
    ('[pinion]\nend_relief_type = "cubic"\n', "pinion.end_relief_type"),
    ("[pinion]\nhelix_slope_um = 1e9\n", "pinion.helix_slope_um"),
    ("[pinion]\nend_relief_I_um = -1.0\nend_relief_I_length_mm = 3.0\n", "pinion.end_relief_I_um"),
    ('[pinion]\nhelix_slope_um = "10"\n', "pinion.helix_slope_um"),
]


@pytest.mark.parametrize("case", ["tractor28x43", "helical28x45"])
@pytest.mark.parametrize("text, field", DESIGN_REFUSED, ids=[f for _, f in DESIGN_REFUSED])
def test_design_files_with_bad_lead_keys_are_refused(case, text, field, tmp_path, capsys):
    # faces 27 / 22.5 mm (tractor28x43), 32 / 30 mm (helical28x45): 33 mm reaches beyond either pinion's,
    # 16 + 16 beyond either gear's
    f = _write(tmp_path, f'case = "{case}"\n' + text, "design.toml")
    cli_case(capsys, CLS, ["analyze", case, *FAST, "--design", f], field=field)


@pytest.mark.parametrize("case", ["tractor28x43", "helical28x45"])
def test_design_files_with_valid_lead_keys_run(case, tmp_path, capsys):
    """Lead modifications on a spur case are valid (a spur pinion counts as right hand) and finite."""
    for text in ('[pinion]\nend_relief_type = "parabolic"\nend_relief_I_um = 10.0\nend_relief_I_length_mm = 5.0\n'
                 "end_relief_II_um = 999.0\nend_relief_II_length_mm = 0.0\n",
                 "[pinion]\nhelix_slope_um = -200.0\n[gear]\nhelix_slope_um = 1000.0\n",
                 "[pinion]\nend_relief_I_um = 50.0\nend_relief_I_length_mm = 5e-324\n",  # a zero-width relief
                 "[gear]\nend_relief_I_um = 30.0\nend_relief_I_length_mm = 11.25\nend_relief_II_um = 30.0\n"
                 "end_relief_II_length_mm = 11.25\n"):  # the whole 22.5 mm face of tractor28x43's gear
        f = _write(tmp_path, f'case = "{case}"\n' + text, "design.toml")
        ran(capsys, ["analyze", case, *FAST, "--design", f])


# --------------------------------------------------------------------------- stiffness models, commands
@pytest.mark.parametrize("command", ["analyze", "map", "optimize"])
def test_fe_stiffness_of_a_helical_pair_is_refused(command, tmp_path, capsys):
    """Found by this suite: `analyze --stiffness fe` of a helical pair raised a ValueError (map and optimize
    refused it). `fe3d` takes helical pairs since its helical tables (tests/validation/test_fe3d_helical_pair.py
    runs analyze, map and dynamics with it); the refusal of `fe` points at it."""
    budget = {"analyze": [], "map": ["--grid", "2"], "optimize": ["--generations", "1", "--pop", "2"]}[command]
    for value, why in (("fe", "fe3d"),):
        _, _, err = cli_case(capsys, CLS, [command, "helical28x45", *FAST, *budget, "--out", tmp_path / value,
                                           "--stiffness", value], field="--stiffness")
        assert why in err


def test_map_and_optimize_of_a_misaligned_helical_pair_are_finite(tmp_path, capsys):
    m1 = ran(capsys, ["map", "helical28x45", *FAST, "--grid", "3", "--misalignment-um", "30",
                      "--out", tmp_path / "m1"])
    m2 = ran(capsys, ["map", "helical28x45", *FAST, "--grid", "3", "--x", "torque", "--misalignment-um", "-300",
                      "--out", tmp_path / "m2"])
    m0 = ran(capsys, ["map", "helical28x45", *FAST, "--grid", "3", "--out", tmp_path / "m0"])
    # the documents say which f_ma they were computed at, and the flag reaches the contact model
    # (1e-12 relative: the µm -> m -> µm round trip of the flag value, one rounding each way)
    got = (m1["misalignment_um"], m2["misalignment_um"], m0["misalignment_um"])
    assert got == pytest.approx((30.0, -300.0, 0.0), rel=1e-12, abs=0.0)
    assert m1["values_um"] != m0["values_um"]
    doc = ran(capsys, ["optimize", "helical28x45", *FAST, "--generations", "2", "--pop", "4",
                       "--misalignment-um", "100", "--out", tmp_path / "o1"])
    assert doc["settings"]["misalignment_um"] == pytest.approx(100.0, rel=1e-12)
    ran(capsys, ["optimize", "helical28x45", *FAST, "--algorithm", "nsga2", "--objective", "both",
                 "--generations", "2", "--pop", "4", "--misalignment-um", "-40", "--out", tmp_path / "o2"])


def test_sensitivity_of_a_helical_pair_prints(tmp_path, capsys):
    """Found by this suite: `analyze --sensitivity` crashed formatting a one-sided entry (a lead depth of 0
    has no backward step) on every case; the signed helix slope now has both sides."""
    doc = ran(capsys, ["analyze", "helical28x45", *FAST, "--misalignment-um", "20", "--sensitivity"])
    s = doc["sensitivity"]
    assert s["pinion.end_I_mag"]["backward"] is None and s["pinion.helix_slope"]["backward"] is not None
    code, out, err = run_cli(capsys, ["analyze", "helical28x45", *FAST, "--sensitivity"])
    # exit 0: helical28x45 is inside the model since the pressure-angle extension of the calibration
    # (tests/validation/test_calibration_pressure_angle.py::test_helical_case_is_inside_the_model; this
    # line expected OUTSIDE_VALIDITY from before that merge)
    ok = code == OK and "pinion.helix_slope" in out and "Traceback" not in err
    redteam(CLS, "accepted" if ok else "traceback")
    assert ok, err[-2000:]


def test_helical_run_in_a_subprocess(tmp_path):
    """A real process: no RuntimeWarning (they are errors there) on a misaligned, end-relieved helical run."""
    import subprocess

    from .conftest import PY, subprocess_env
    from .redteam import HANG_S

    f = _write(tmp_path, 'case = "helical28x45"\n[pinion]\nend_relief_I_um = 20.0\nend_relief_I_length_mm = 6.0\n'
                         'end_relief_type = "parabolic"\n', "design.toml")
    try:
        r = subprocess.run([PY, "-m", "gearmod", "analyze", "helical28x45", *FAST, "--design", str(f),
                            "--misalignment-um", "-60", "--json"], cwd=tmp_path, capture_output=True,
                           timeout=HANG_S, env=subprocess_env())
    except subprocess.TimeoutExpired:
        redteam(CLS, "hang")
        raise
    err = r.stderr.decode(errors="replace")
    if r.returncode == 1 or "Traceback" in err:
        redteam(CLS, "traceback")
        pytest.fail(err[-2000:])
    ok = r.returncode in (OK, OUTSIDE_VALIDITY)
    redteam(CLS, "accepted" if ok else "silent_wrong")
    assert ok, err[-2000:]
    assert_finite_json(r.stdout.decode())
    sub_case(CLS, ["analyze", "helical28x45", *FAST, "--misalignment-um", "1e400"], tmp_path,
             field="--misalignment-um")


# --------------------------------------------------------------------------- extreme but valid pairs (API)
def _spur():
    from gearmod.spec import load_case

    return load_case("tractor28x43")


def _variant(beta_deg, *, face_mm=None, **kw):
    from gearmod.helical_variant import helical_variant

    sp = _spur()
    b = face_mm * 1e-3 if face_mm else min(sp.pinion.face_width_m, sp.gear.face_width_m)
    return helical_variant(sp, math.radians(beta_deg), kw.pop("hand", "right"), face_width_m=b, **kw)


def _eps_beta_face_mm(eps_beta, beta_deg=15.0):
    mn = _spur().pinion.module_m * math.cos(math.radians(beta_deg))
    return eps_beta * math.pi * mn / math.sin(math.radians(beta_deg)) * 1e3  # b = eps_β π m_n / sin β


def _finite_analysis(pair, slices=10):
    from gearmod.analysis import analyze
    from gearmod.contact import ContactSettings

    from .test_fuzz_spec import check_analysis_doc

    try:
        doc = analyze(pair, None, settings=ContactSettings(samples=15, slices=slices))
        check_analysis_doc(doc)
    except GearmodInputError:
        raise
    except Exception:
        redteam(CLS, "traceback")
        raise
    redteam(CLS, "accepted")
    return doc


EXTREME = {
    "beta 44 deg": dict(beta_deg=44.0),
    "beta 44.99 deg, left hand": dict(beta_deg=44.99, hand="left"),
    "beta 1e-9 deg": dict(beta_deg=1e-9),
    "eps_beta 5": dict(beta_deg=15.0, face_mm=_eps_beta_face_mm(5.0)),
    "eps_beta 1 exactly": dict(beta_deg=15.0, face_mm=_eps_beta_face_mm(1.0)),
    "face 0.1 mm (eps_gamma ~ eps_alpha)": dict(beta_deg=15.0, face_mm=0.1),
    "misaligned 1 mm on a tiny face": dict(beta_deg=15.0, face_mm=0.1, misalignment_m=1e-3),
}


@pytest.mark.parametrize("name", list(EXTREME))
def test_extreme_but_valid_helical_pairs_are_finite(name):
    kw = dict(EXTREME[name])
    doc = _finite_analysis(_variant(kw.pop("beta_deg"), **kw))
    assert doc["overlap_ratio"] >= 0 and doc["total_contact_ratio"] > 1
    assert doc["face_load_factor_KHbeta"] >= 1 - 1e-12


def test_tiny_face_and_many_slices():
    for S in (1, 200):
        _finite_analysis(_variant(15.0), slices=S)


def test_contact_ratio_just_above_one_helical():
    """Tips shortened until ε_γ = ε_α + ε_β nears 1 on a narrow face: a finite result, or the clear
    contact-ratio refusal once ε_γ <= 1 (issue 16: ε_γ <= 1 is an error, ε_α < 1 alone a warning)."""
    from gearmod.geometry import pair_geometry

    base = _variant(15.0, face_mm=2.0)
    seen = {"ok": 0, "refused": 0}
    for shrink_mm in (0.0, 2.0, 3.0, 3.5, 4.0, 4.5, 5.0, 6.0):
        def mk(s=shrink_mm):
            p = dataclasses.replace(base.pinion, tip_diameter_m=base.pinion.tip_diameter_m - s * 1e-3)
            g = dataclasses.replace(base.gear, tip_diameter_m=base.gear.tip_diameter_m - s * 1e-3)
            pair = dataclasses.replace(base, pinion=p, gear=g, baseline=type(base.baseline)())
            pair_geometry(pair)
            return pair
        try:
            pair = mk()
        except GearmodInputError as e:
            api_refused(mk, e.field)
            assert "contact ratio" in e.reason or e.field.startswith(("pinion.", "gear.")), e
            seen["refused"] += 1
            continue
        geo = pair_geometry(pair)
        assert geo.total_contact_ratio > 1.0
        _finite_analysis(pair)
        seen["ok"] += 1
    assert seen["ok"] and seen["refused"]


def test_api_bounds_of_the_helical_fields():
    """GearPair/GearModifications built directly (the API) refuse what the spec refuses."""
    from gearmod.spec import load_case
    from gearmod.spec_types import GearModifications

    h = load_case("helical28x45")
    for kw, field in ((dict(helix_angle_rad=math.radians(45)), "helix_angle_deg"),
                      (dict(helix_angle_rad=math.nan), "helix_angle_deg"),
                      (dict(pinion_hand="Right"), "hand"), (dict(axial_offset_m=0.031), "axial_offset_mm"),
                      (dict(misalignment_m=math.inf), "misalignment_um"),
                      (dict(misalignment_m=2e-3), "misalignment_um")):
        api_refused(lambda kw=kw: dataclasses.replace(h, **kw), field)
    for kw, field in ((dict(end_I_mag_m=-1e-6), "end_relief_I_um"), (dict(end_II_len_m=math.nan), "end_relief_II"),
                      (dict(helix_slope_m=math.inf), "helix_slope_um"), (dict(end_kind=3), "end_relief_type"),
                      (dict(end_kind=True), "end_relief_type")):
        api_refused(lambda kw=kw: GearModifications(**kw), field)


# --------------------------------------------------------------------------- fuzz
def _mostly(valid, hostile):
    """A valid value three times in four, else a hostile one."""
    return st.one_of(valid, valid, valid, st.sampled_from(hostile))


HELICAL_VALUES = {  # valid ranges: helical28x45 meshes for beta about 13 .. 17 deg with its diameters
    ("pair", "helix_angle_deg"): _mostly(st.floats(13.0, 17.0), [-1.0, 45.0, 89.9, 1e300, math.nan, "15", True]),
    ("pinion", "hand"): _mostly(st.sampled_from(["right", "left"]), ["Right", "", 1, None]),
    ("gear", "hand"): st.sampled_from(["right", "left", None, None]),
    ("pair", "axial_offset_mm"): _mostly(st.floats(-30.9, 30.9), [31.0, -31.0, 30.99, math.nan, 1e300, None]),
    ("pair", "misalignment_um"): _mostly(st.floats(-1000.0, 1000.0), [1000.1, -1e300, math.inf, "x", None]),
    MODS + ("end_relief_I_um",): _mostly(st.floats(0.0, 200.0), [-1.0, 1000.1, math.nan, None]),
    MODS + ("end_relief_I_length_mm",): _mostly(st.floats(0.0, 16.0), [-1.0, 33.0, None]),
    MODS + ("end_relief_II_um",): _mostly(st.floats(0.0, 60.0), [-0.0, 5e-324, None]),
    MODS + ("end_relief_II_length_mm",): _mostly(st.floats(0.0, 16.0), [5e-324, 16.0000001, None]),
    MODS + ("end_relief_type",): _mostly(st.sampled_from(["linear", "parabolic"]), ["cubic", 1, None]),
    MODS + ("helix_slope_um",): _mostly(st.floats(-1000.0, 1000.0), [1000.5, "1", None]),
}


REFUSED_FIELDS: Counter = Counter()


@st.composite
def helical_doc(draw):
    edits, drop = {}, []
    for path, strat in HELICAL_VALUES.items():
        if draw(st.integers(0, 2)) == 0:  # each key edited one time in three
            v = draw(strat)
            (drop.append(path) if v is None else edits.__setitem__(path, v))
    return _doc(edits, drop)


@pytest.mark.parametrize("slow", PROFILES)
def test_fuzz_helical_keys(slow, tmp_path):
    """Random combinations of the issue-16 keys: a finite analysis or a GearmodInputError naming a field.
    An unmodified helical28x45 needs ~0.05 s; 80 examples (x10 in the long profile)."""
    from gearmod.spec import load_case

    def body(doc):
        f = _write(tmp_path, doc)
        try:
            pair = load_case(f)
        except GearmodInputError as e:
            ok = bool(e.field and e.reason)
            redteam(CLS, "refused" if ok else "silent_wrong")
            REFUSED_FIELDS[e.field] += 1
            assert ok
            return False
        except Exception:
            redteam(CLS, "traceback")
            raise
        try:
            _finite_analysis(pair, slices=4)
        except GearmodInputError as e:  # a pair the loader accepted must analyse at its nominal torque
            redteam(CLS, "silent_wrong")
            raise AssertionError(f"loaded, then refused by the analysis as {e.field!r}: {e.reason}") from e
        return True

    fuzz("spec.helical_keys", 80, helical_doc(), body, slow=slow, min_valid=15)  # measured 23 of 80
    assert len(REFUSED_FIELDS) >= 5, REFUSED_FIELDS  # many error paths reached, not one
    print(dict(REFUSED_FIELDS))


def test_lead_removal_is_finite_at_zero_width_reliefs():
    """u = (b_I − (ζ + b/2)) / b_I at b_I = 5e-324 (a denormal) must not give NaN (inf·0) in the twin."""
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.spec import load_case
    from gearmod.spec_types import GearModifications, Modifications

    m = ContactModel(load_case("helical28x45"), ContactSettings(samples=15, slices=4))
    mods = Modifications(GearModifications(end_I_mag_m=5e-5, end_I_len_m=5e-324), GearModifications())
    with np.errstate(all="raise"):
        try:
            for backend in ("cython", "numpy"):
                r = m.evaluate_rows(*m.rows_of(mods), backend=backend)
                assert np.isfinite(r.ppte_m).all()
        except FloatingPointError:
            redteam(CLS, "silent_wrong")
            raise
    redteam(CLS, "accepted")
