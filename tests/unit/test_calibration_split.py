"""The split-beam calibration of the fast model (issue 17 item 6; docs/theory.md, Calibration: the split beam).

- read from the data and applied by the analytical model: β_b(h_f) on the PE bending term, β_s(h_f) on shear and
  axial, its own foundation factor, the joint calibration's rim term (computed by hand here);
- chosen per face coupling: the elastic coupling's tooth tables are the split calibration's, the independent slices'
  (the default, every built-in result) the joint one's, bit for bit; the study switch overrides both;
- what it is for: over the fit set it lowers the fit's residual and the mid-path hump of the fast / FE ratio that
  one factor on all three beam terms leaves (the reason the split was made), from the FE reference stored in
  calibration.json (no gmsh).
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest


@pytest.fixture(autouse=True)
def _no_override():
    from gearmod.compliance import calibration_data as cd

    cd.SPLIT_OVERRIDE = None
    yield
    cd.SPLIT_OVERRIDE = None


def test_the_split_block_is_read_and_applied_by_the_analytical_model():
    from gearmod.compliance import analytical as an
    from gearmod.compliance.calibration_data import current, current_split, document

    blk = document()["split_beam"]
    cal, joint = current_split(), current()
    assert (cal.beam_factor, cal.beam_hf) == tuple(blk["values"]["bending"])
    assert (cal.shear_factor, cal.shear_hf) == tuple(blk["values"]["shear_axial"])
    assert cal.foundation == tuple(blk["values"]["foundation"])
    assert cal.shared_rim == joint.shared_rim and cal.extension == joint.extension
    assert joint.shear_factor is None and joint.shear_factor_at(1.3) == joint.beam_factor_at(1.3)
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    for case in ("kahraman1997", "tractor28x43"):
        geo = pair_geometry(load_case(case))
        for g in (geo.pinion, geo.gear_):
            h_f, s = g.rf / g.ri, an.rim_modules(g)
            un, sp = an.tooth_compliance(g, calibration=None), an.tooth_compliance(g, calibration=cal)
            a0, a1 = blk["values"]["bending"]
            a2, a3 = blk["values"]["shear_axial"]
            c0, c1, c2, c3 = blk["values"]["foundation"]
            assert np.allclose(sp.q_bending, (a0 + a1 / h_f) * un.q_bending, rtol=1e-12)
            for k in ("q_shear", "q_axial"):
                assert np.allclose(getattr(sp, k), (a2 + a3 / h_f) * getattr(un, k), rtol=1e-12)
            assert np.allclose(sp.q_foundation, max(c0 + c1 / h_f + c2 / g.z + c3 / s, 0.0) * un.q_foundation,
                               rtol=1e-12)
            assert sp.windup_q == an.tooth_compliance(g).windup_q  # the rim term is the joint calibration's


def test_the_calibration_is_chosen_per_face_coupling():
    from gearmod.compliance import calibration_data as cd
    from gearmod.compliance.analytical import tooth_compliance
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.spec import load_case

    assert cd.document()["split_beam"]["couplings"] == ["elastic"]
    assert cd.for_coupling("elastic") is cd.current_split() and cd.for_coupling("independent") is cd.current()
    pair = load_case("kahraman1997")
    ind = ContactModel(pair, ContactSettings(face_coupling="independent"))
    ela = ContactModel(pair, ContactSettings(face_coupling="elastic"))
    assert ind.calibration is cd.current() and ela.calibration is cd.current_split()
    joint_tab = tooth_compliance(ind.geo.pinion)
    assert np.array_equal(ind.tooth_tables[0].q_local, joint_tab.q_local)  # the default: bit for bit
    split_tab = tooth_compliance(ela.geo.pinion, calibration=cd.current_split())
    assert np.array_equal(ela.tooth_tables[0].q_local, split_tab.q_local)
    # the two differ (by about 10 % at the root)
    assert np.max(np.abs(ela.tooth_tables[0].q_local / joint_tab.q_local - 1)) > 1e-2
    cd.SPLIT_OVERRIDE = True
    assert cd.for_coupling("independent") is cd.current_split()
    cd.SPLIT_OVERRIDE = False
    assert cd.for_coupling("elastic") is cd.current()


def _hump(ratio):
    """Mean of the middle third of the path minus the mean of its two end sixths."""
    r = np.asarray(ratio)
    n = len(r)
    return float(r[n // 3: 2 * n // 3].mean() - 0.5 * (r[: n // 6].mean() + r[-(n // 6):].mean()))


def test_the_split_lowers_the_fit_residual_and_the_mid_path_hump(load_study):
    from gearmod.compliance import calibration as cal
    from gearmod.compliance.calibration_data import document

    fc = load_study("fit_calibration")
    doc = document()
    fit = fc.run_fit(doc, quick=True)  # the FE reference stored in calibration.json
    split = cal.fit_joint(fit["joint"], split=True)
    joint = cal.fit_joint(fit["joint"])
    assert fit["rms"]["split"] < 0.9 * fit["rms"]["joint"]  # 0.0181 against 0.0218 (the block's fit_rms)
    assert fit["rms"]["split"] == pytest.approx(doc["split_beam"]["fit_rms"]["split"], abs=1e-5)

    def ratios(values, is_split):
        p = np.concatenate([np.asarray(v, dtype=float) for v in values])
        return [cal._joint_design(e, is_split) @ p for e in fit["joint"] if e["half"] in cal.JOINT_FIT_HALVES]

    hj = [_hump(r) for r in ratios(joint, False)]
    hs = [_hump(r) for r in ratios(split, True)]
    # one factor on all three beam terms: the hump is positive on every fit-set gear (mean +1.75 %, up to +4.4 %:
    # the reason for the split); the split leaves no systematic hump (mean -0.05 %, mean magnitude 0.7 %) and its
    # largest magnitude 2.3 %. Bounds: half of the joint fit's values (a systematic hump left would fail)
    assert min(hj) > 0.0 and max(hj) > 0.03
    assert abs(np.mean(hs)) < 0.1 * np.mean(hj) and np.mean(np.abs(hs)) < 0.5 * np.mean(hj)
    assert max(abs(h) for h in hs) < 0.55 * max(hj)


def test_the_split_fit_ignores_the_held_out_half(load_study):
    from gearmod.compliance import calibration as cal
    from gearmod.compliance.calibration_data import document

    fit = load_study("fit_calibration").run_fit(document(), quick=True)
    split = cal.fit_joint(fit["joint"], split=True)
    spoiled = [dict(e, half="held-out", S=3.0 * np.asarray(e["S"])) for e in fit["joint"]]
    assert cal.fit_joint(fit["joint"] + spoiled, split=True) == split
    moved = [dict(e, Bb=0.5 * np.asarray(e["Bb"])) if e["half"] == "fit" else e for e in fit["joint"]]
    assert cal.fit_joint(moved, split=True) != split


def test_a_calibration_without_split_keeps_one_beam_factor():
    from gearmod.compliance.calibration_data import current

    cal = dataclasses.replace(current(), shear_factor=0.5, shear_hf=0.0)
    assert cal.shear_factor_at(2.0) == 0.5 != cal.beam_factor_at(2.0)
