"""The helical narrow-face axial-deflection factor of the fast model (gearmod.compliance.face_coupling.axial_factor;
docs/theory.md#helical-narrow-faces-axial-deflection): zero for spur, the documented formula, where it enters
the analytical λ₀, and that --stiffness fe3d's Hertz part does not see it."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from gearmod.compliance import face_coupling
from gearmod.contact import ContactModel, ContactSettings


@pytest.fixture
def no_axial(monkeypatch):
    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", (0.0, 1.0))


def test_shipped_block_has_values_range_and_fit():
    blk = face_coupling.data()["helical_axial_deflection"]
    C, n = face_coupling.axial_coefficients()
    assert (C, n) == (blk["values"]["C"], blk["values"]["n"])
    assert C > 0.0 and n > 0.0
    assert blk["range"]["beta_deg"] == [15.0, 30.0] and blk["range"]["b_over_m"] == [3.0, 20.0]
    # fitted on the fit half only (even population indices, g32..g52)
    assert all(int(g[1:3]) % 2 == 0 for g in blk["fitted_on"]["gears"])
    s = blk["summary"]["held_out_half"]
    assert s["after"]["max_abs_dk0_rel"] < s["before"]["max_abs_dk0_rel"]


def test_spur_pairs_unchanged_bit_for_bit(monkeypatch):
    m = ContactModel("kahraman1997", ContactSettings(slices=4))
    assert m.axial_factors == (1.0, 1.0)
    assert face_coupling.axial_factor(m.geo.pinion, 0.0, m.geo.pinion.gear.face_width_m) == 0.0
    lam = m.mesh_data(64).lam0
    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", (5.0, 1.0))  # any coefficient: spur has β_b = 0
    m2 = ContactModel("kahraman1997", ContactSettings(slices=4))
    assert np.array_equal(m2.mesh_data(64).lam0, lam)


def test_formula_on_helical28x45():
    m = ContactModel("helical28x45", ContactSettings(slices=4))
    C, n = face_coupling.axial_coefficients()
    sb2 = math.sin(m.geo.base_helix_angle_rad) ** 2
    for g, f in zip((m.geo.pinion, m.geo.gear_), m.axial_factors, strict=True):
        r_in = max(g.ri, g.rf - 3.0 * g.m)  # where the 3-D reference clamps its segment (3 modules of rim)
        phi = C * sb2 * ((g.ra - r_in) / g.gear.face_width_m) ** n  # the documented form, written out
        assert f == pytest.approx(1.0 + phi, rel=1e-12)
        assert f > 1.0


def test_lever_ends_where_the_reference_clamps_its_segment():
    """The lever r_a − r_in ends at the 3-D reference's clamped radius (fe3d_mesh.rim_radius with the tables'
    mesh, fe3d_pair.TABLE_MESH): the bore for a rim of up to 3 modules, 3 modules below the root circle for a
    thicker one (the reference's body below it takes no axial load), and the fit block records that rim."""
    from gearmod.compliance import fe3d_pair
    from gearmod.compliance.fe3d_mesh import SegmentMeshSettings, rim_radius
    from gearmod.spec import load_case

    st = SegmentMeshSettings(**fe3d_pair.TABLE_MESH)
    assert face_coupling.data()["helical_axial_deflection"]["lever"]["rim_modules"] == st.rim
    pair = load_case("helical28x45")
    for bore in (None, 0.5):  # the case's bore, and a small one (a rim far thicker than 3 modules)
        p = pair if bore is None else dataclasses.replace(
            pair, pinion=dataclasses.replace(pair.pinion, bore_diameter_m=bore * pair.pinion.root_diameter_m))
        g = ContactModel(p).geo.pinion
        assert face_coupling.axial_lever_m(g) == pytest.approx(g.ra - rim_radius(g, st), rel=1e-12)
    assert rim_radius(g, st) > g.ri  # the thick rim: clamped above the bore


def test_factor_falls_with_face_width_and_grows_with_helix_angle():
    g = ContactModel("helical28x45").geo.pinion
    b = g.gear.face_width_m
    f = [face_coupling.axial_factor(g, math.radians(14.0), w) for w in (0.5 * b, b, 2 * b)]
    assert f[0] > f[1] > f[2] > 0.0
    assert face_coupling.axial_factor(g, math.radians(28.0), b) > f[1]


def test_enters_lam0_as_the_factored_tooth_term(monkeypatch):
    """λ₀ with the factor minus λ₀ without it is (φ₁ q₁ + φ₂ q₂) / (L_s cos²β_b) at every spring."""
    S, M = 4, 32
    with_f = ContactModel("helical28x45", ContactSettings(slices=S))
    a = with_f.mesh_data(M)
    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", (0.0, 1.0))
    without = ContactModel("helical28x45", ContactSettings(slices=S))
    b0 = without.mesh_data(M)
    assert without.axial_factors == (1.0, 1.0)
    t1, t2 = with_f.tooth_tables
    r1 = np.clip(a.roll1, t1.roll_rad[0], t1.roll_rad[-1])
    r2 = np.clip(a.roll2, t2.roll_rad[0], t2.roll_rad[-1])
    (f1, f2), cb2 = with_f.axial_factors, math.cos(with_f.geo.base_helix_angle_rad) ** 2
    Ls = with_f.geo.contact_width_m / S
    want = ((f1 - 1.0) * t1.at(r1) + (f2 - 1.0) * t2.at(r2)) / (Ls * cb2)
    valid = a.gap0 < 1.0  # springs in the window (BIG_GAP_M elsewhere)
    assert np.allclose((a.lam0 - b0.lam0)[valid], want[valid], rtol=1e-9, atol=0.0)
    assert (a.lam0 - b0.lam0)[valid].min() > 0.0


def test_fe3d_hertz_part_does_not_see_the_factor(monkeypatch):
    """--stiffness fe3d replaces the factored tooth term by the 3-D tables: its Hertz constant part is the
    same with and without the factor (no FE build needed: fe3d_model_inputs uses the analytical mesh data)."""
    from gearmod.compliance import fe3d_pair

    st = ContactSettings(slices=2, stiffness="fe3d")
    _, hA = fe3d_pair.fe3d_model_inputs(ContactModel("helical28x45", st), 16)
    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", (0.0, 1.0))
    _, hB = fe3d_pair.fe3d_model_inputs(ContactModel("helical28x45", st), 16)
    assert np.allclose(hA, hB, rtol=1e-12, atol=0.0)


def test_elastic_coupling_uses_the_factored_tooth_term(no_axial):
    """With the factor off the elastic matrix is the one of the unfactored q; with it the tooth part grows by
    the factors (a uniform load: the diagonal blocks' row sums times L_s grow as λ₀ does)."""
    st = ContactSettings(slices=3, face_coupling="elastic")
    base = ContactModel("helical28x45", st)
    Cb = base.elastic_mesh_data(16).C_full
    face_coupling.AXIAL_OVERRIDE = None
    withf = ContactModel("helical28x45", st)
    Cf = withf.elastic_mesh_data(16).C_full
    assert Cf.shape == Cb.shape
    d = np.einsum("kii->ki", Cf) - np.einsum("kii->ki", Cb)
    lam = (withf.mesh_data(16).lam0 - base.mesh_data(16).lam0).reshape(d.shape)
    # every spring in the window: the diagonal grows, by no more than the independent model's λ₀ does
    valid = withf.unmirrored(withf.mesh_data(16)).gap0.reshape(d.shape) < 1.0
    assert (d[valid] > 0).all()
    assert (d[valid] <= lam[valid] * (1 + 1e-9)).all()


def test_range_warnings_name_what_is_outside(monkeypatch):
    """Inside the fit's range (helical28x45: β 15°, b/m 10, levers inside) no message; spur none; a helical pair
    with a narrower face than the fit's b/m = 3 is named, with the value and the range."""
    from gearmod.spec import load_case

    assert face_coupling.axial_range_warnings(ContactModel("kahraman1997").geo) == []
    assert face_coupling.axial_range_warnings(ContactModel("helical28x45").geo) == []
    pair = load_case("helical28x45")
    narrow = dataclasses.replace(pair, pinion=dataclasses.replace(pair.pinion, face_width_m=0.006),
                                 gear=dataclasses.replace(pair.gear, face_width_m=0.006))
    msgs = face_coupling.axial_range_warnings(ContactModel(narrow).geo)
    assert any(m.startswith("pinion: b_over_m = 2") and "3 .. 20" in m for m in msgs), msgs


def test_factor_held_at_the_fit_edge_for_narrower_faces():
    """Beyond the fit's largest (r_a − r_i)/b the shipped factor is held (a 0.1 mm face does not get a factor of
    hundreds); with explicit coefficients the bare formula."""
    g = ContactModel("helical28x45").geo.pinion
    top = face_coupling.data()["helical_axial_deflection"]["range"]["lever_over_b"][1]
    b_edge = face_coupling.axial_lever_m(g) / top
    bb = math.radians(14.0)
    edge = face_coupling.axial_factor(g, bb, b_edge)
    assert face_coupling.axial_factor(g, bb, 1e-4) == pytest.approx(edge, rel=1e-12)
    assert face_coupling.axial_factor(g, bb, 1.01 * b_edge) < face_coupling.axial_factor(g, bb, b_edge)
    C, n = face_coupling.axial_coefficients()
    assert face_coupling.axial_factor(g, bb, 1e-4, (C, n)) > 100 * face_coupling.axial_factor(g, bb, b_edge)


def test_analyze_reports_the_range_warnings():
    """analyze's model_warnings carry the axial factor's range messages for the fast model (validity status 64,
    the CLI's exit status 5), none inside the range; --stiffness fe3d does not depend on the factor (above)."""
    from gearmod.analysis import analyze
    from gearmod.spec import load_case
    from gearmod.status import STATUS_OUTSIDE_FIT

    st = ContactSettings(samples=8, slices=2)
    inside = analyze(load_case("helical28x45"), settings=st)
    assert not any("axial factor" in w for w in inside["model_warnings"]), inside["model_warnings"]
    pair = load_case("helical28x45")
    narrow = dataclasses.replace(pair, pinion=dataclasses.replace(pair.pinion, face_width_m=0.006),
                                 gear=dataclasses.replace(pair.gear, face_width_m=0.006))
    d = analyze(narrow, settings=st)
    assert any(w.startswith("helical axial factor: pinion: b_over_m = 2") for w in d["model_warnings"]), d
    assert d["validity_status"] == STATUS_OUTSIDE_FIT


def test_each_face_coupling_takes_its_own_shipped_coefficients():
    """The shipped block holds the independent slices' (C, n) in ``values`` and the elastic coupling's in
    ``elastic.values`` (docs/theory.md#helical-narrow-faces-axial-deflection, *A factor per face coupling*); each
    ContactModel takes its coupling's, and AXIAL_OVERRIDE replaces both."""
    blk = face_coupling.data()["helical_axial_deflection"]
    ind, ela = face_coupling.axial_coefficients(), face_coupling.axial_coefficients("elastic")
    assert ind == (blk["values"]["C"], blk["values"]["n"])
    assert ela == (blk["elastic"]["values"]["C"], blk["elastic"]["values"]["n"])
    assert ind != ela  # two fits: the test would pass vacuously with one
    g = ContactModel("helical28x45").geo.pinion
    bb, b = ContactModel("helical28x45").geo.base_helix_angle_rad, g.gear.face_width_m
    for cp, cn in (("independent", ind), ("elastic", ela)):
        m = ContactModel("helical28x45", ContactSettings(slices=2, face_coupling=cp))
        phi0 = face_coupling.narrow_face_factor(g, b, coupling=cp)  # the narrow-face factor: the elastic coupling's
        assert m.axial_factors[0] == pytest.approx(1.0 + phi0 + face_coupling.axial_factor(g, bb, b, cn), rel=1e-12)
        assert face_coupling.axial_factor(g, bb, b, coupling=cp) == face_coupling.axial_factor(g, bb, b, cn)
    f_ind = ContactModel("helical28x45", ContactSettings(slices=2)).axial_factors
    f_ela = ContactModel("helical28x45", ContactSettings(slices=2, face_coupling="elastic")).axial_factors
    assert f_ind != f_ela


def test_override_applies_to_both_couplings(monkeypatch):
    monkeypatch.setattr(face_coupling, "AXIAL_OVERRIDE", (0.5, 1.5))
    assert face_coupling.axial_coefficients() == face_coupling.axial_coefficients("elastic") == (0.5, 1.5)


def test_fit_keeps_the_elastic_entry(load_study, monkeypatch):
    """studies/fit_helical_axial.py --write refits the independent slices only: the new block carries the previous
    block's elastic entry unchanged, a block without one hands its own values on to the elastic coupling, and with no
    previous block the elastic coupling shares the new fit."""
    fit = load_study("fit_helical_axial")
    blk = face_coupling.data()["helical_axial_deflection"]
    assert fit.elastic_entry(blk) == blk["elastic"]
    older = {k: v for k, v in blk.items() if k != "elastic"}
    e = fit.elastic_entry(older)
    assert e["values"] == blk["values"] and e["fitted_on"] == blk["fitted_on"]
    first = {**blk, "elastic": fit.elastic_entry({})}  # a first fit: the elastic coupling shares its values
    assert "values" not in first["elastic"]
    monkeypatch.setattr(face_coupling, "data", lambda: {"helical_axial_deflection": first})
    assert face_coupling.axial_coefficients("elastic") == face_coupling.axial_coefficients()


@pytest.mark.parametrize(("case", "coupling"), [("helical28x45", "independent"), ("helical28x45", "elastic"),
                                                ("kahraman1997", "independent"), ("kahraman1997", "elastic")])
def test_analyze_states_the_fitted_factors(case, coupling):
    """analyze's ``tooth_compliance_factors`` (docs/contract.md) are the model's own 1 + φ and the (C, n) of its
    face coupling; a spur pair's are 1 with the independent slices (the axial φ = 0 whatever the coefficients:
    sin²β_b = 0; the narrow-face factor off) and 1 + φ₀ with the elastic coupling (the narrow-face factor, its (C₀, n₀)
    stated). ``helical_normal_section`` says which tooth the factors multiply: the normal section on the helical pair
    with elastic coupling only."""
    from gearmod.analysis import analyze
    from gearmod.spec import load_case

    st = ContactSettings(samples=8, slices=2, face_coupling=coupling)
    d = analyze(load_case(case), settings=st)["tooth_compliance_factors"]
    m = ContactModel(case, st)
    assert (d["pinion"], d["gear"]) == m.axial_factors
    assert d["helical_axial_C_n"] == list(face_coupling.axial_coefficients(coupling))
    if case == "kahraman1997" and coupling == "independent":
        assert m.axial_factors == (1.0, 1.0)
    else:
        assert d["pinion"] > 1.0 and d["gear"] > 1.0
    assert d["narrow_face_C0_n0"] == list(face_coupling.narrow_coefficients(coupling))
    assert (d["narrow_face_C0_n0"][0] > 0.0) is (coupling == "elastic")
    assert d["helical_normal_section"] is (case == "helical28x45" and coupling == "elastic")
    assert d["split_beam"] is (coupling == "elastic")  # the split-beam calibration: the elastic coupling's
