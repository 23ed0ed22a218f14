"""The narrow-face factor of the fast model, the plane-strain constraint (gearmod.compliance.face_coupling.
narrow_face_factor; docs/theory.md#narrow-faces-the-plane-strain-constraint): shipped for the elastic coupling only
(the independent slices, the default, unchanged bit for bit), the documented formula when switched on, where it
enters λ₀ (spur and helical, analytical stiffness only), and that the fit block is a fit-half fit that improved its
held-out half."""

from __future__ import annotations

import numpy as np
import pytest

from gearmod.compliance import face_coupling
from gearmod.contact import ContactModel, ContactSettings


def test_shipped_off_for_the_default_and_spur_unchanged_bit_for_bit(monkeypatch):
    blk = face_coupling.data()["narrow_face"]
    assert blk["enabled"] is False and face_coupling.narrow_coefficients() == (0.0, 1.0)
    assert face_coupling.narrow_coefficients("independent") == (0.0, 1.0)
    m = ContactModel("kahraman1997", ContactSettings(slices=4))
    assert m.axial_factors == (1.0, 1.0)
    lam = m.mesh_data(64).lam0
    monkeypatch.setattr(face_coupling, "NARROW_OVERRIDE", (0.0, 1.0))  # explicitly zero: the same bits
    assert np.array_equal(ContactModel("kahraman1997", ContactSettings(slices=4)).mesh_data(64).lam0, lam)


def test_block_is_a_fit_half_fit_that_improved_its_held_out_half():
    blk = face_coupling.data()["narrow_face"]
    C0, n0 = face_coupling.narrow_fit_coefficients()
    assert (C0, n0) == (blk["values"]["C0"], blk["values"]["n0"]) and C0 > 0.0 and n0 > 0.0
    assert all(int(g[1:3]) % 2 == 0 for g in blk["fitted_on"]["gears"])  # even indices: the fit half
    s = blk["summary"]["held_out_half"]
    assert s["after"]["max_abs_dk0_rel"] < s["before"]["max_abs_dk0_rel"]
    assert abs(s["after"]["mean_dk0_rel"]) < abs(s["before"]["mean_dk0_rel"])


@pytest.mark.parametrize("case", ["kahraman1997", "helical28x45"])
def test_formula_when_switched_on(monkeypatch, case):
    off = ContactModel(case, ContactSettings(slices=4)).axial_factors
    monkeypatch.setattr(face_coupling, "NARROW_OVERRIDE", face_coupling.narrow_fit_coefficients())
    m = ContactModel(case, ContactSettings(slices=4))
    C0, n0 = face_coupling.narrow_fit_coefficients()
    hi = face_coupling.data()["narrow_face"]["range"]["lever_over_b"][1]
    for g, f, f_off in zip((m.geo.pinion, m.geo.gear_), m.axial_factors, off, strict=True):
        r_in = max(g.ri, g.rf - 3.0 * g.m)  # where the 3-D reference clamps its segment (3 modules of rim)
        phi0 = C0 * min((g.ra - r_in) / g.gear.face_width_m, hi) ** n0  # the documented form, written out
        assert f == pytest.approx(f_off + phi0, rel=1e-12)  # added to the helical axial factor (1.0 for spur)
        assert 0.0 < phi0 < 0.06


def test_enters_the_analytical_tooth_term_only(monkeypatch):
    """Switched on it softens the analytical λ₀ (the tooth term, every slice); the 2-D FE tables of --stiffness fe
    (a plane-strain reference) are left as they are."""
    lam = ContactModel("kahraman1997", ContactSettings(slices=4)).mesh_data(64).lam0
    monkeypatch.setattr(face_coupling, "NARROW_OVERRIDE", face_coupling.narrow_fit_coefficients())
    m = ContactModel("kahraman1997", ContactSettings(slices=4))
    on = m.mesh_data(64).lam0
    ok = np.isfinite(lam) & (lam < 1.0)
    assert np.all(on[ok] >= lam[ok]) and np.any(on[ok] > lam[ok] * (1 + 1e-3))
    assert ContactModel("kahraman1997", ContactSettings(slices=4, stiffness="fe")).axial_factors == (1.0, 1.0)


def test_lever_over_face_width_is_held_at_the_fit_range():
    g = ContactModel("kahraman1997").geo.pinion
    hi = face_coupling.data()["narrow_face"]["range"]["lever_over_b"][1]
    coeff = face_coupling.narrow_fit_coefficients()
    narrow = face_coupling.axial_lever_m(g) / hi / 4.0  # a face 4x narrower than the fit's narrowest lever ratio
    at_edge = face_coupling.axial_lever_m(g) / hi
    assert face_coupling.narrow_face_factor(g, narrow, coeff) == pytest.approx(
        face_coupling.narrow_face_factor(g, at_edge, coeff), rel=1e-12)
    b = g.gear.face_width_m
    assert face_coupling.narrow_face_factor(g, b, coeff) > face_coupling.narrow_face_factor(g, 2 * b, coeff) > 0.0


def test_the_choice_is_per_face_coupling(monkeypatch):
    """The shipped block lists the elastic coupling (``couplings``): its model takes the fitted (C₀, n₀) on a spur
    pair, the independent slices none; the override sets both; without the block neither."""
    blk = face_coupling.data()["narrow_face"]
    assert blk["couplings"] == ["elastic"] and face_coupling.narrow_enabled("elastic")
    assert not face_coupling.narrow_enabled("independent")
    assert face_coupling.narrow_coefficients("elastic") == face_coupling.narrow_fit_coefficients()
    el = ContactModel("kahraman1997", ContactSettings(slices=4, face_coupling="elastic"))
    g = el.geo.pinion
    phi0 = face_coupling.narrow_face_factor(g, g.gear.face_width_m, face_coupling.narrow_fit_coefficients())
    assert el.axial_factors[0] == pytest.approx(1.0 + phi0, rel=1e-12) and phi0 > 0.0
    ind = ContactModel("kahraman1997", ContactSettings(slices=4))
    assert ind.axial_factors == (1.0, 1.0)
    # the elastic model's tooth term is the factored one: its λ0 above the independent slices' where both solve
    lam_i, lam_e = ind.mesh_data(32).lam0, el.mesh_data(32).lam0
    ok = np.isfinite(lam_i) & (lam_i < 1.0)
    assert np.all(lam_e[ok] > lam_i[ok])
    monkeypatch.setattr(face_coupling, "NARROW_OVERRIDE", (0.0, 1.0))
    assert face_coupling.narrow_coefficients("elastic") == (0.0, 1.0)
    monkeypatch.setattr(face_coupling, "NARROW_OVERRIDE", None)
    monkeypatch.setattr(face_coupling, "data", lambda: {})
    assert not face_coupling.narrow_enabled("elastic") and face_coupling.narrow_coefficients("elastic") == (0.0, 1.0)


def test_outside_the_fit_range_is_flagged_for_the_coupling_that_takes_it():
    """analyze's validity (docs/contract.md, Outside the model's validity): a face outside the narrow-face fit's range
    (b/m 3–20, L/b up to 1.8, held there) is flagged with the elastic coupling, which takes the factor (status 64,
    messages prefixed ``narrow-face factor:``), and not with the independent slices, which do not; the built-in
    kahraman1997 (b/m 6.7) is inside."""
    import dataclasses

    from gearmod.analysis import analyze
    from gearmod.compliance.calibration import STATUS_OUTSIDE_FIT, validity_summary
    from gearmod.spec import load_case

    assert validity_summary("kahraman1997", coupling="elastic")["model_warnings"] == []
    pair = load_case("kahraman1997")
    for b_mm, says in ((6.0, ("b_over_m = 2 outside", "lever_over_b = 2.78", "(held at its largest)")),
                       (90.0, ("b_over_m = 30 outside",))):
        p = dataclasses.replace(pair, pinion=dataclasses.replace(pair.pinion, face_width_m=b_mm * 1e-3),
                                gear=dataclasses.replace(pair.gear, face_width_m=b_mm * 1e-3))
        d = analyze(p, settings=ContactSettings(samples=8, slices=2, face_coupling="elastic"))
        msgs = [w for w in d["model_warnings"] if w.startswith("narrow-face factor: pinion:")]
        assert msgs and all(any(s in m for m in msgs) for s in says), d["model_warnings"]
        assert d["validity_status"] == STATUS_OUTSIDE_FIT
        ind = analyze(p, settings=ContactSettings(samples=8, slices=2))
        assert not any(w.startswith("narrow-face factor:") for w in ind["model_warnings"])
