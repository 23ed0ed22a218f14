"""The helical tooth's normal section (gearmod.compliance.analytical.normal_section_parts,
face_coupling.section_tooth_compliance, the switch face_coupling.SECTION_OVERRIDE; docs/theory.md, Helical teeth:
the normal section; docs/REPRODUCTION.md Study 14, the g41 paragraph)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from gearmod.compliance import analytical
from gearmod.compliance import face_coupling as fc
from gearmod.contact import ContactModel, ContactSettings
from gearmod.errors import GearmodInputError

PARTS = ("q_bending", "q_shear", "q_axial", "q_foundation")


@pytest.fixture
def section(monkeypatch):
    def set_(on):
        monkeypatch.setattr(fc, "SECTION_OVERRIDE", on)
    return set_


@pytest.mark.parametrize("case", ["kahraman1997", "helical28x45"])
def test_cos_beta_one_is_the_transverse_tooth_bit_for_bit(case):
    """With cos β = 1 the normal-section integrals are tooth_compliance's own, every part equal as floats
    (spur and the transverse section of a helical gear)."""
    g = ContactModel(case, ContactSettings()).geo.pinion
    tc = analytical.tooth_compliance(g)
    got = analytical.normal_section_parts(g, tc.roll_rad, 1.0)
    for name, arr in zip(PARTS, got, strict=True):
        assert np.array_equal(arr, getattr(tc, name)), name


def test_spur_gear_gets_its_own_table_and_spur_mesh_is_unchanged(section):
    """β = 0: section_tooth_compliance returns the table itself, and a spur model's mesh data with the switch
    on are those with it off, bit for bit (independent and elastic)."""
    m = ContactModel("kahraman1997", ContactSettings())
    tc = m.tooth_tables[0]
    assert fc.section_tooth_compliance(m.geo.pinion, tc) is tc
    for coupling in ("independent", "elastic"):
        meshes = []
        for on in (False, True):
            section(on)
            mdl = ContactModel("kahraman1997", ContactSettings(samples=16, slices=3, face_coupling=coupling))
            meshes.append(mdl.elastic_mesh_data(16) if coupling == "elastic" else mdl.mesh_data(16))
        a, b = meshes
        for f in ("lam0", "gap0", "roll1", "roll2", "pfac"):
            assert np.array_equal(getattr(a, f), getattr(b, f)), (coupling, f)
        if coupling == "elastic":
            assert np.array_equal(a.C_full, b.C_full)


def test_helical_section_tilts_the_tooth_along_the_profile(section):
    """helical28x45 (β = 15°): the normal-section q_local over the transverse one rises monotonically from root
    to tip over the active profile (bending, the tip-dominated part, takes ≈ 1/cos²β, shear ≈ 1, the local
    foundation less than 1 at the root), stays within the bounds of its parts' factors, and the mesh's λ₀ follows
    the switch."""
    section(False)
    m0 = ContactModel("helical28x45", ContactSettings(samples=16, slices=4))
    tabs0, lam0 = m0.tooth_tables, m0.mesh_data(16).lam0  # (cached on the model: built with the switch off)
    section(True)
    m1 = ContactModel("helical28x45", ContactSettings(samples=16, slices=4))
    for g, t0, t1 in zip((m0.geo.pinion, m0.geo.gear_), tabs0, m1.tooth_tables, strict=True):
        beta = g.helix_angle_rad
        assert beta == pytest.approx(math.radians(15.0))
        act = (t0.roll_rad >= g.roll_form_rad) & (t0.roll_rad <= g.tip_round["tangency_roll"])
        ratio = (t1.q_local / t0.q_local)[act]
        assert np.all(np.diff(ratio) > 0.0)
        assert ratio[0] < 1.0 < ratio[-1]
        fb = (t1.q_bending / t0.q_bending)[act]
        # the tip's bending factor: thickness cubed and the length of tooth line give 1/cos²β; the load angle
        # seen in the normal section lengthens the arm (derived, docstring of normal_section_parts)
        assert fb[-1] >= 1.0 / math.cos(beta) ** 2
        fs = (t1.q_shear / t0.q_shear)[act]
        assert np.all(np.abs(fs - 1.0) < 0.1)
        assert np.array_equal(t1.half_thickness_m, t0.half_thickness_m)
        assert t1.windup_q == t0.windup_q
    assert not np.array_equal(lam0, m1.mesh_data(16).lam0)


def test_switch_reads_the_data_block_and_the_override(monkeypatch, section):
    """normal_section_enabled: the override when set, else the block's ``enabled`` (False without the block)."""
    blk = fc.data().get("helical_normal_section") or {}
    section(None)
    assert fc.normal_section_enabled() is bool(blk.get("enabled", False))
    section(True)
    assert fc.normal_section_enabled() is True
    section(False)
    assert fc.normal_section_enabled() is False
    section(None)
    doc = dict(fc.data())
    doc.pop("helical_normal_section", None)
    monkeypatch.setattr(fc, "data", lambda: doc)
    assert fc.normal_section_enabled() is False
    monkeypatch.setattr(fc, "data", lambda: {**doc, "helical_normal_section": {"enabled": True}})
    assert fc.normal_section_enabled() is True


@pytest.mark.parametrize("c", [0.0, -0.5, 1.5, float("nan")])
def test_bad_cos_beta_names_the_helix_angle(c):
    g = ContactModel("helical28x45", ContactSettings()).geo.pinion
    with pytest.raises(GearmodInputError, match="helix_angle_deg"):
        analytical.normal_section_parts(g, np.array([0.3]), c)


def test_range_warnings_only_with_the_section_in_use(monkeypatch, section):
    """section_range_warnings: none for spur pairs or with the switch off; with it on, a pair outside the block's
    checked β / b/m range is named (and reaches validity_summary's model_warnings with its prefix)."""
    from gearmod.compliance.calibration import validity_summary

    spur = ContactModel("kahraman1997", ContactSettings()).geo
    hel = ContactModel("helical28x45", ContactSettings()).geo
    section(True)
    assert fc.section_range_warnings(spur) == []
    doc = dict(fc.data())
    doc["helical_normal_section"] = {"enabled": True, "range": {"beta_deg": [20.0, 30.0], "b_over_m": [3.0, 20.0]}}
    monkeypatch.setattr(fc, "data", lambda: doc)
    msgs = fc.section_range_warnings(hel)  # β = 15° below the patched range
    assert len(msgs) == 1 and "helix angle 15 deg" in msgs[0]
    assert any(w.startswith("helical normal section: helix angle") for w in validity_summary(hel)["model_warnings"])
    doc["helical_normal_section"]["range"]["beta_deg"] = [15.0, 30.0]
    assert fc.section_range_warnings(hel) == []
    section(False)
    doc["helical_normal_section"]["range"]["beta_deg"] = [20.0, 30.0]
    assert fc.section_range_warnings(hel) == []


def test_the_choice_is_per_face_coupling(monkeypatch, section):
    """The block's ``couplings`` list switches the normal section on for those face couplings only: the shipped data
    list the elastic coupling (docs/theory.md, Helical teeth: the normal section, *Per face coupling*), so an elastic
    helical model's tooth tables are the normal section's and the independent slices' the transverse ones; the
    override still sets every coupling; the range messages follow the model's coupling."""
    from gearmod.compliance.calibration import validity_summary

    section(None)
    blk = fc.data()["helical_normal_section"]
    assert not blk.get("enabled") and blk["couplings"] == ["elastic"]
    assert fc.normal_section_enabled("elastic") is True
    assert fc.normal_section_enabled("independent") is False and fc.normal_section_enabled() is False
    ind = ContactModel("helical28x45", ContactSettings())
    ela = ContactModel("helical28x45", ContactSettings(face_coupling="elastic"))
    cal = ela.calibration  # the elastic coupling's calibration (the split beam: tests/unit/test_calibration_split.py)
    for t_i, t_e, g in zip(ind.tooth_tables, ela.tooth_tables, (ind.geo.pinion, ind.geo.gear_), strict=True):
        assert np.array_equal(t_i.q_bending, analytical.tooth_compliance(g).q_bending)
        want = fc.section_tooth_compliance(g, analytical.tooth_compliance(g, calibration=cal), calibration=cal)
        for name in PARTS:
            assert np.array_equal(getattr(t_e, name), getattr(want, name)), name
        # bending ≈ 1/cos²β at the tip (1.13 at β = 15°, theory; 1.11 here), less where the load line passes near
        # the section's root: against the transverse tooth of the same calibration
        transverse = analytical.tooth_compliance(g, calibration=cal)
        assert t_e.q_bending[-1] > 1.05 * transverse.q_bending[-1]
    section(False)
    assert fc.normal_section_enabled("elastic") is False
    section(True)
    assert fc.normal_section_enabled("independent") is True
    section(None)
    doc = dict(fc.data())
    doc["helical_normal_section"] = {**blk, "range": {"beta_deg": [20.0, 30.0], "b_over_m": [3.0, 20.0]}}
    monkeypatch.setattr(fc, "data", lambda: doc)
    hel = ind.geo
    assert fc.section_range_warnings(hel) == [] and fc.section_range_warnings(hel, "independent") == []
    assert len(fc.section_range_warnings(hel, "elastic")) == 1
    assert not any(w.startswith("helical normal section:") for w in validity_summary(hel)["model_warnings"])
    assert any(w.startswith("helical normal section:")
               for w in validity_summary(hel, coupling="elastic")["model_warnings"])
