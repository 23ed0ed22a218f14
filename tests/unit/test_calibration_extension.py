"""The joint refit of the fast model's FE calibration (issue 17 item 6) and its population extension.

- the beam factor β(h_f) = a0 + a1/h_f and the foundation factor b(h_f, z, s_R/m) are read from the data and
  applied by the analytical model (computed by hand here);
- the population extension's rim floor (z < 28) is zero inside the original fit's range, its thin-rim hinge
  is switched off (c_h = 0: the 1/(s_R/m) term of b carries the thin rims);
- the foundation factor is never negative, and a thin rim is far stiffer than a thick one;
- reproducible: refitting from the fit set stored in calibration.json gives the shipped β and b, and the
  population's held-out half is not used (entries of that half, however spoiled, leave the fit unchanged);
  the rim floor k refits from the fit half only as well.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest


def _cal():
    from gearmod.compliance.calibration_data import current

    return current()


def test_the_shipped_calibration_is_the_joint_refit():
    from gearmod.compliance.calibration_data import document

    cal, doc = _cal(), document()
    co = doc["coefficients"]
    assert (cal.beam_factor, cal.beam_hf) == tuple(co["beam_factor"]["values"])
    assert cal.foundation == tuple(co["foundation"]["values"]) and len(cal.foundation) == 4
    assert cal.beam_hf > 0  # β falls with h_f: thick bodies 0.88 (h_f 4.7), thin rims 1.06 (h_f 1.04)
    assert cal.beam_factor_at(4.7) < 0.9 < 1.0 < cal.beam_factor_at(1.04)
    halves = {e["half"] for e in doc["fit_set"]}
    assert halves == {"original", "fit"}  # the population's held-out half is not in the fit set
    assert sum(e["half"] == "fit" for e in doc["fit_set"]) == 16


def test_extension_rim_floor_is_zero_inside_the_original_range_and_the_hinge_is_off():
    from gearmod.compliance.analytical import rim_modules
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    cal = _cal()
    assert cal.extension is not None and cal.extension.c_h == 0.0 and cal.extension.z0 == 28
    base = dataclasses.replace(cal, extension=None)
    for case in ("kahraman1997", "tractor28x43", "helical28x45"):
        geo = pair_geometry(load_case(case))
        for g in (geo.pinion, geo.gear_):
            h_f, s = g.rf / g.ri, rim_modules(g)
            assert cal.foundation_factor(h_f, g.z, s) == base.foundation_factor(h_f, g.z, s)
            assert cal.rim_term(h_f, g.z, s) == base.rim_term(h_f, g.z)


def test_foundation_factor_never_negative_and_thin_rims_stiffer():
    cal = _cal()
    for z in (18, 35, 70):
        assert cal.foundation_factor(1.0001, z, 0.05) >= 0.0
        # a 1.2-module rim against a 5-module one at the same h_f (FE targets 0.07-0.10 against 0.43-0.53)
        assert cal.foundation_factor(1.2, z, 1.2) < 0.8 * cal.foundation_factor(1.2, z, 5.0)
    with pytest.raises(ValueError, match="rim thickness"):
        cal.foundation_factor(1.3, 35)


def _thin(z, sR, teeth_shift=0.0):
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    pair = load_case("kahraman1997")
    g0 = pair.pinion
    m = g0.module_m
    df, da = m * (z - 2.5 + 2 * teeth_shift), m * (z + 2 + 2 * teeth_shift)
    g = dataclasses.replace(g0, teeth=z, tip_diameter_m=da, root_diameter_m=df,
                            thickness_m=m * (math.pi / 2 + 2 * teeth_shift * math.tan(math.radians(20))) - 10e-6,
                            bore_diameter_m=df - 2 * sR * m, addendum_modification_m=None)
    a = m * z  # pinion = gear, x = 0: standard centre distance
    return pair_geometry(dataclasses.replace(pair, pinion=g, gear=g, centre_distance_m=a)).pinion


def test_the_analytical_model_applies_beta_b_and_the_rim_floor():
    from gearmod.compliance import analytical as an

    cal = _cal()
    a0, a1 = cal.beam_factor, cal.beam_hf
    c0, c1, c2, c3 = cal.foundation
    for z, sR in ((70, 1.2), (20, 2.0), (35, 5.0)):
        g = _thin(z, sR)
        h_f, s = g.rf / g.ri, (g.rf - g.ri) / g.m
        assert s == pytest.approx(sR, rel=1e-9)
        un, ca = an.tooth_compliance(g, calibration=None), an.tooth_compliance(g)
        beta = a0 + a1 / h_f
        b = max(c0 + c1 / h_f + c2 / g.z + c3 / s, 0.0)
        for k in ("q_bending", "q_shear", "q_axial"):
            assert np.allclose(getattr(ca, k), beta * getattr(un, k), rtol=1e-12)
        assert np.allclose(ca.q_foundation, b * un.q_foundation, rtol=1e-12)
    g = _thin(20, 2.0)  # z < 28: the rim floor
    h_f = g.rf / g.ri
    r0, r1, r2 = cal.shared_rim
    rho = max(r0 + r1 / h_f**2 + r2 / g.z, cal.extension.k * (g.rf - g.ri) / g.m, 0.0)
    assert rho == cal.extension.k * (g.rf - g.ri) / g.m  # the floor binds here
    E = g.gear.material.youngs_modulus_Pa
    G = E / (2 * (1 + g.gear.material.poisson_ratio))
    torsion = g.rb**2 * (1 / g.ri**2 - 1 / g.rf**2) / (4 * math.pi * G)
    assert an.windup_compliance(g, 1.0) == pytest.approx(torsion + rho / E, rel=1e-12)


def test_joint_refit_reproduces_the_shipped_values_and_ignores_the_held_out_half(load_study):
    from gearmod.compliance import calibration as cal
    from gearmod.compliance.calibration_data import document

    fc = load_study("fit_calibration")
    doc = document()
    fit = fc.run_fit(doc, quick=True)  # the FE reference stored in calibration.json
    table, failures = fc.compare(doc, fit)
    assert failures == [] and len(table) == 2 + 4 + 3 + 2 + 2 + 4  # joint beam, foundation, rim; split beam
    beam, found = cal.fit_joint(fit["joint"])
    # spoiled entries of the held-out half (and of no half the fit knows) leave the fit unchanged
    spoiled = [dict(e, half=half, S=3.0 * np.asarray(e["S"]), B=0.1 * np.asarray(e["B"]))
               for e in fit["joint"] for half in ("held-out", "other")]
    assert cal.fit_joint(fit["joint"] + spoiled) == (beam, found)
    # ... while the same spoiling inside the fit half moves it (the check can fail)
    moved = [dict(e, S=3.0 * np.asarray(e["S"])) if e["half"] == "fit" else e for e in fit["joint"]]
    assert cal.fit_joint(moved) != (beam, found)
    with pytest.raises(ValueError, match="no entry"):
        cal.fit_joint(spoiled)


def test_rim_floor_refit_from_the_stored_targets_uses_the_fit_half_only(load_study):
    from gearmod.compliance.calibration_data import document

    fp = load_study("fit_population_extension")
    block = document()["population_extension"]
    r0, r1, r2 = _cal().shared_rim
    rows = [{"half": e["half"], "z": e["z"], "h_f": e["h_f"], "rim_modules": e["rim_modules"],
             "b_target": e["b_target"], "rho_target": e["rho_target"], "b_fitted_form": e["b_without_extension"],
             "rho_fitted_form": r0 + r1 / e["h_f"] ** 2 + r2 / e["z"]} for e in block["residuals"]]
    assert sorted({r["half"] for r in rows}) == ["fit", "held-out"] and len(rows) == 32
    assert fp.fit(rows) == block["values"]
    spoiled = [dict(r, b_target=0.0, rho_target=9.0) if r["half"] == "held-out" else r for r in rows]
    assert fp.fit(spoiled) == block["values"]  # the held-out half is not used
    moved = [dict(r, rho_target=9.0) if r["half"] == "fit" else r for r in rows]
    assert fp.fit(moved) != block["values"]
