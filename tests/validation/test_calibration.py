"""The FE calibration as data (issue 11, item 7): gearmod/compliance/data/calibration.json.

- the coefficients the fast model uses come from the file (the joint refit of issue 17: β(h_f), b(h_f, z,
  s_R/m); ρ the historical values);
- the ``calibration=None`` switch gives the uncalibrated terms (each correction exactly removed);
- studies/fit_calibration.py --quick re-derives the coefficients from the uncalibrated model and
  the stored FE reference and reproduces the shipped values at their stated decimals;
- the stored FE reference agrees with the shipped FE fixtures where the fit set has one;
- validity: inside the fit's range no warning, outside (z, thin rim) status 64 and a message
  naming the quantity and the range; analyze() carries it in its result;
- studies/fe_calibration.py --quick passes its own checks, and the checks fail on a bad report.
"""

from __future__ import annotations

import copy
import importlib.util
import json
import math
import pathlib
import subprocess
import sys
import tomllib

import numpy as np
import pytest

import gearmod.cases
from gearmod.analysis import analyze
from gearmod.compliance import analytical as an
from gearmod.compliance import calibration as cal
from gearmod.compliance import fe
from gearmod.errors import GearmodInputError
from gearmod.spec import load_case, parse_case
from gearmod.status import STATUS_OUTSIDE_FIT

ROOT = pathlib.Path(__file__).resolve().parents[2]


def case_dict(name: str) -> dict:
    return tomllib.loads((pathlib.Path(gearmod.cases.__file__).parent / f"{name}.toml").read_text())


# --------------------------------------------------------------------------- the data
def test_document_schema_and_entries():
    doc = cal.read(cal.DATA_FILE)
    assert doc["schema_version"] == cal.SCHEMA_VERSION
    assert isinstance(doc["fit_set"], list) and len(doc["fit_set"]) == 19 + 16  # original + population fit half
    assert sum(e["half"] == "original" for e in doc["fit_set"]) == 19
    for e in doc["fit_set"]:
        for key in ("id", "case", "gear", "half", "z", "module_mm", "h_f", "rim_modules", "x_generating_shift",
                    "bore_diameter_mm", "fe_table_key", "targets", "residuals", "fe_reference"):
            assert key in e, (e.get("id"), key)
        assert len(e["fe_reference"]["roll_rad"]) == fe.N_ROLL
    assert doc["fe_settings"]["mesh"] == fe.FEMeshSettings().key()
    assert doc["provenance"]["script"] == "studies/fit_calibration.py"


def test_read_refuses_another_schema_version(tmp_path):
    doc = cal.read(cal.DATA_FILE)
    doc["schema_version"] = cal.SCHEMA_VERSION + 1
    f = tmp_path / "c.json"
    f.write_text(json.dumps(doc))
    with pytest.raises(ValueError, match="schema_version"):
        cal.read(f)


def test_coefficients_are_the_shipped_values():
    # β and b: the joint refit of 2026-12-16 (issue 17 item 6; studies/fit_calibration.py --write --refit);
    # ρ: the values of gearmod/compliance/analytical.py before they became data (commit d0d7474)
    assert an.BEAM_FE_FIT == (0.8342, 0.2371)
    assert an.FOUNDATION_FE_FIT == (1.0894, -0.6421, 1.0649, -0.4703)
    assert an.SHARED_RIM_FIT == (2.139, -1.856, -19.19)
    with pytest.raises(AttributeError):
        an.BEAM_FE_FACTOR  # noqa: B018 - the constant β of the first fit is gone
    assert cal.current() is cal.current()  # read once


def test_uncalibrated_switch_removes_each_correction_exactly():
    g = load_case("tractor28x43")
    from gearmod.geometry import pair_geometry

    geo = pair_geometry(g)
    for gg in (geo.pinion, geo.gear_):
        c = an.tooth_compliance(gg)
        u = an.tooth_compliance(gg, calibration=None)
        assert an.tooth_compliance(gg, calibration="none").q_bending.tolist() == u.q_bending.tolist()
        h_f, s = gg.rf / gg.ri, an.rim_modules(gg)
        for k in ("q_bending", "q_shear", "q_axial"):
            assert np.array_equal(getattr(c, k), an.beam_fe_factor(h_f) * getattr(u, k))
        assert np.array_equal(c.q_foundation, an.foundation_fe_factor(h_f, gg.z, rim_modules=s) * u.q_foundation)
        E = gg.gear.material.youngs_modulus_Pa
        rho = an.shared_rim_term(h_f, gg.z)
        assert rho > 0
        assert math.isclose(c.windup_q - u.windup_q, rho / E, rel_tol=1e-12)
        assert an.shared_rim_term(h_f, gg.z, calibration=None) == 0.0
        assert an.foundation_fe_factor(h_f, gg.z, calibration=None) == 1.0
        assert an.beam_fe_factor(h_f, calibration=None) == 1.0
    with pytest.raises(GearmodInputError, match="calibration"):
        an.tooth_compliance(geo.pinion, calibration="magic")


# --------------------------------------------------------------------------- re-derivation
def test_fit_script_reproduces_the_shipped_coefficients(tmp_path):
    proc = subprocess.run([sys.executable, "studies/fit_calibration.py", "--quick", "--out", str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    rep = json.loads((tmp_path / "fit_calibration.json").read_text())
    doc = cal.read(cal.DATA_FILE)
    got = {t["coefficient"]: t for t in rep["coefficients"]}
    assert len(got) == 2 + 4 + 3 + 2 + 2 + 4  # joint beam, foundation, rim; the split beam's three parts
    for name in ("beam_factor", "foundation", "shared_rim"):
        co = doc["coefficients"][name]
        for i, (v, d) in enumerate(zip(co["values"], co["decimals"], strict=True)):
            f = got[f"{name}[{'a' if name == 'beam_factor' else 'c'}{i}]"]["refit"]
            # the shipped values are the fit rounded to `decimals` (β, b: 4; ρ: 3, or 2 for -19.19,
            # 4 significant digits): the refit must round to them
            assert round(f, d) == v, (name, i, f, v)
            assert abs(f / v - 1) < 1e-3, (name, i, f, v)
    for name, values in doc["split_beam"]["values"].items():  # the split beam: 4 decimals
        for i, v in enumerate(values):
            f = got[f"split_beam.{name}[{i}]"]["refit"]
            assert round(f, 4) == v and abs(f / v - 1) < 1e-3, (name, i, f, v)


def test_fit_recomputes_targets_from_the_uncalibrated_model():
    """A refit with a perturbed beam factor moves b: the targets are computed, not read (β(h_f) shipped)."""
    doc = cal.read(cal.DATA_FILE)
    e = doc["fit_set"][0]
    spec = importlib.util.spec_from_file_location("fit_calibration", ROOT / "studies" / "fit_calibration.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    geo, g = mod.variant(e["case"], e["gear"], e["bore_diameter_mm"] * 1e-3)
    ref = e["fe_reference"]
    eps = cal.fit_path(geo, e["gear"], mod.N_PATH)
    beta = cal.current().beam_factor_at(g.rf / g.ri)
    t = cal.fit_targets(g, ref["roll_rad"], ref["self_q_m2_per_N"], ref["cross_next_diag_m2_per_N"], eps, beta)
    assert t["b"] == pytest.approx(e["targets"]["b"], rel=1e-12)
    assert t["rho"] == pytest.approx(e["targets"]["rho"], rel=1e-12)
    t2 = cal.fit_targets(g, ref["roll_rad"], ref["self_q_m2_per_N"], ref["cross_next_diag_m2_per_N"], eps,
                         beta - 0.1)
    assert t2["b"] > t["b"] + 0.01


def test_stored_fe_reference_is_the_shipped_fixture():
    """Fit-set gears with a shipped FE table (the three case bores): the stored reference is that table."""
    doc = cal.read(cal.DATA_FILE)
    shipped = [e for e in doc["fit_set"] if e["shipped_fixture"]]
    assert len(shipped) == 3
    for e in shipped:
        t = fe.load_table(fe.DATA_DIR / f"fe_{e['fe_table_key']}.npz")
        ref = e["fe_reference"]
        assert np.array_equal(t.roll_rad, ref["roll_rad"])
        assert np.array_equal(t.self_q, ref["self_q_m2_per_N"])
        assert np.array_equal(np.diag(t.cross_q[t.T + 1]), ref["cross_next_diag_m2_per_N"])


# --------------------------------------------------------------------------- validity
@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
def test_builtin_cases_inside_the_range(case):
    s = cal.validity_summary(case)
    assert s == {"validity_status": 0, "model_warnings": []}
    assert all(v.inside_fit and v.inside_sainsot for v in cal.validity(case))


def test_thin_rim_outside_fit_and_sainsot():
    d = case_dict("tractor28x43")
    d["pinion"]["bore_diameter_mm"] = 77.0  # rim of 0.35 modules: h_f = 39.55 / 38.5 = 1.027 (fit set: >= 1.036)
    pair = parse_case(d)
    v = cal.validity(pair)
    assert not v[0].inside_fit and not v[0].inside_sainsot and v[0].status == STATUS_OUTSIDE_FIT
    assert v[1].status == 0
    s = cal.validity_summary(pair)
    assert s["validity_status"] == STATUS_OUTSIDE_FIT
    fit_msg, rim_msg, sainsot_msg = s["model_warnings"]
    assert "rim ratio h_f" in fit_msg and "1.027" in fit_msg and "1.036 .. 4.689" in fit_msg
    assert "bore diameter 77 mm" in fit_msg
    assert "rim thickness" in rim_msg and "0.35" in rim_msg and "1.20 .. 18.45" in rim_msg
    assert "Sainsot" in sainsot_msg and "1.4 .. 7" in sainsot_msg


def test_rim_thinner_than_the_fit_set_with_h_f_inside():
    """h_f inside the fit set but a rim below its thinnest (1.2 modules): the foundation factor's 1/(s_R/m)
    term would extrapolate (to b = 0 for rims below about 0.6-1.0 m), so the rim thickness is checked too."""
    d = case_dict("kahraman1997")
    df = d["pinion"]["root_diameter_mm"]
    d["pinion"]["bore_diameter_mm"] = df - 2 * 1.0 * 3.0  # a one-module rim
    v = cal.validity(parse_case(d))[0]
    assert 1.036 < v.quantities["rim_ratio_h_f"] < 4.689 and v.quantities["rim_modules"] == pytest.approx(1.0)
    fit_msgs = [r for r in v.reasons if "FE calibration's range" in r]
    assert len(fit_msgs) == 1 and "rim thickness below the root circle s_R/m" in fit_msgs[0], v.reasons


def test_rim_between_fit_and_sainsot_limits():
    """h_f = 1.30 lies inside the fit set (down to 1.036) but below Sainsot's 1.4: only Sainsot warns."""
    d = case_dict("tractor28x43")
    d["pinion"]["bore_diameter_mm"] = 79.1 / 1.30
    s = cal.validity_summary(parse_case(d))
    assert s["validity_status"] == STATUS_OUTSIDE_FIT
    assert len(s["model_warnings"]) == 1 and "Sainsot" in s["model_warnings"][0]


def test_many_teeth_outside_the_fit():
    d = case_dict("kahraman1997")
    for k in ("pinion", "gear"):
        t = d[k]
        # kahraman's tooth on z = 80, bore 140.68 mm (h_f = 1.64, s_R = 15 m: inside the fit's ranges)
        t.update(teeth=80, tip_diameter_mm=246.0, root_diameter_mm=230.68, bore_diameter_mm=140.68)
        t.pop("base_diameter_mm")
    d["pair"]["centre_distance_mm"] = 240.0
    s = cal.validity_summary(parse_case(d))
    assert s["validity_status"] == STATUS_OUTSIDE_FIT
    fit_msg, sainsot_msg = s["model_warnings"]
    assert fit_msg == ("pinion: number of teeth z = 80 is outside the FE calibration's range 18 .. 70; "
                       "the calibrated compliance is an extrapolation")
    # at z = 80 the root half angle (2.17 deg) is below Sainsot's range as well (z = 70: 2.3-2.4 deg)
    assert "root half angle" in sainsot_msg and "2.5 .. 12 deg" in sainsot_msg


def test_module_is_not_limited():
    """tractor28x43 scaled to m = 10 mm: the same module-normalised quantities, no warning."""
    d = case_dict("tractor28x43")
    s = 10 / 3
    d.pop("modifications", None)
    for tab in ("pinion", "gear", "pair"):
        for k in list(d[tab]):
            if k.endswith("_mm"):
                d[tab][k] *= s
    pair = parse_case(d)
    assert pair.pinion.module_m == pytest.approx(0.010)
    for a, b in zip(cal.validity("tractor28x43"), cal.validity(pair), strict=True):
        assert b.quantities == pytest.approx(a.quantities, rel=1e-12)
        assert b.reasons == ()


def test_analyze_reports_validity():
    d = case_dict("tractor28x43")
    d["pinion"]["bore_diameter_mm"] = 77.0
    d.pop("modifications", None)
    out = analyze(parse_case(d))
    assert out["validity_status"] == STATUS_OUTSIDE_FIT
    # h_f and s_R/m outside the fit set, and Sainsot's range
    assert len(out["model_warnings"]) == 3 and all(w.startswith("pinion: ") for w in out["model_warnings"])
    json.dumps(out, allow_nan=False)
    ok = analyze("kahraman1997")
    assert ok["validity_status"] == 0 and ok["model_warnings"] == []


# --------------------------------------------------------------------------- fe_calibration study
def _fe_calibration():
    spec = importlib.util.spec_from_file_location("fe_calibration", ROOT / "studies" / "fe_calibration.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_fe_calibration_quick_passes_its_checks(tmp_path):
    proc = subprocess.run([sys.executable, "studies/fe_calibration.py", "--quick", "--out", str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=600)
    assert proc.returncode == 0, proc.stderr[-3000:]
    rep = json.loads((tmp_path / "fe_calibration.json").read_text())
    mod = _fe_calibration()
    assert mod.checks(rep) == []
    bad = copy.deepcopy(rep)
    case = next(iter(bad["cases"]))
    bad["cases"][case]["pair_compliance"]["rel_err_max_abs"] = 2 * mod.BANDS["pair_compliance"]
    design = next(iter(bad["cases"][case]["designs"].values()))
    design["ppte_m"]["rel_err"] = -2 * mod.BANDS["ppte"]
    msgs = mod.checks(bad)
    assert len(msgs) == 2 and "single-pair compliance" in msgs[0] and "PPTE" in msgs[1]


def test_cli_summary_prints_the_model_warning(tmp_path):
    """A thin pinion rim outside the fit and Sainsot ranges: `gearmod analyze` prints the warning lines."""
    import subprocess
    import sys

    from gearmod.spec import case_to_toml

    d = case_dict("tractor28x43")
    d["pinion"]["bore_diameter_mm"] = 79.1 / 1.30  # h_f = 1.30: below Sainsot's 1.4 (see the test above)
    case = tmp_path / "thin_rim.toml"
    case.write_text(case_to_toml(parse_case(d)))
    r = subprocess.run([sys.executable, "-m", "gearmod", "analyze", str(case), "--samples", "15", "--unmodified"],
                       capture_output=True, text=True, timeout=120)
    # outside Sainsot's range is outside the model's validity: exit status 5 (gearmod/exit_status.py)
    assert r.returncode == 5, r.stderr[-800:]
    assert "outside the model's validity" in r.stderr and "Sainsot" in r.stderr
    warn = [ln for ln in r.stdout.splitlines() if ln.startswith("warning: ")]
    assert len(warn) == 1 and "Sainsot" in warn[0], r.stdout[-800:]
