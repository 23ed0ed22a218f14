"""The population extension of the fast model's FE calibration (calibration.json ``population_extension``).

- zero inside the original fit's range: the built-in cases' gears and the 19 fit-set gears get the same
  foundation factor and rim term as without it (their fixtures do not move);
- continuous at the thin-rim hinge h_f0, the foundation factor never negative;
- applied by the analytical model: a thin-rim gear's foundation term and a z < 28 gear's rim term are
  the extension's (computed by hand here);
- reproducible: refitting from the per-gear targets stored with it (the fit half only) gives the shipped
  values, and the held-out half is not used (changing its targets leaves the fit unchanged).
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest


def _cal():
    from gearmod.compliance.calibration_data import current

    return current()


def test_extension_is_read_and_zero_inside_the_fit_range():
    from gearmod.compliance.analytical import rim_modules
    from gearmod.compliance.calibration_data import document
    from gearmod.geometry import pair_geometry
    from gearmod.spec import load_case

    cal = _cal()
    assert cal.extension is not None and cal.extension.h_f0 == 1.262 and cal.extension.z0 == 28
    base = dataclasses.replace(cal, extension=None)
    for case in ("kahraman1997", "tractor28x43", "helical28x45"):
        geo = pair_geometry(load_case(case))
        for g in (geo.pinion, geo.gear_):
            h_f = g.rf / g.ri
            assert cal.foundation_factor(h_f, g.z) == base.foundation_factor(h_f, g.z)
            assert cal.rim_term(h_f, g.z, rim_modules(g)) == base.rim_term(h_f, g.z)
    for e in document()["fit_set"]:
        s = (e["root_diameter_mm"] - e["bore_diameter_mm"]) / 2 / e["module_mm"]
        assert cal.foundation_factor(e["h_f"], e["z"]) == base.foundation_factor(e["h_f"], e["z"])
        assert cal.rim_term(e["h_f"], e["z"], s) == base.rim_term(e["h_f"], e["z"])


def test_thin_rim_hinge_is_continuous_and_the_factor_never_negative():
    cal = _cal()
    h0 = cal.extension.h_f0
    for z in (18, 35, 70):
        assert cal.foundation_factor(h0 - 1e-9, z) == pytest.approx(cal.foundation_factor(h0, z), abs=1e-8)
        assert cal.foundation_factor(1.0001, z) >= 0.0
    assert cal.foundation_factor(1.04, 70) < 0.5 * cal.foundation_factor(1.3, 70)  # thin rims: far stiffer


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


def test_the_analytical_model_applies_both_terms():
    from gearmod.compliance import analytical as an

    cal = _cal()
    c0, c1, c2 = cal.foundation
    g = _thin(70, 1.2)  # h_f ≈ 1.037: the thin-rim hinge
    h_f = g.rf / g.ri
    assert h_f < cal.extension.h_f0
    b = c0 + c1 / h_f + c2 / g.z + cal.extension.c_h * (1 / h_f - 1 / cal.extension.h_f0)
    un, ca = an.tooth_compliance(g, calibration=None), an.tooth_compliance(g)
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


def test_refit_from_the_stored_targets_reproduces_the_shipped_values_from_the_fit_half_only(load_study):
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
