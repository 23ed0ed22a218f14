"""Extended contact of kahraman1997 against the finite-element findings.

docs/theory.md#tooth-compliance (an earlier plane-strain FE study of the built-in pairs, whole gear, bore
clamped): with the body coupling, extended contact at the kahraman1997 load reaches about 1 mm
beyond both ends of the path.
Band for "about 1 mm": 0.7–1.5 mm. That study also found no position then in true single contact; gearmod's
own FE reference (gearmod.compliance.fe, shipped fixtures) finds single contact over ~5 % of the cycle,
so the fast model is held to gearmod's FE instead: single-contact fraction within 3 points and the
reach beyond the path within 15 % (the FE-calibrated fast model's compliance agrees to ~2 %,
tests/validation/test_fe.py, and the reach scales with the square root of the deflection).
"""

import numpy as np
import pytest

from gearmod.contact import ContactModel, ContactSettings
from gearmod.spec import Modifications


def _reach(stiffness):
    m = ContactModel("kahraman1997", ContactSettings(samples=1024, slices=1, stiffness=stiffness))
    an = m.analyze(Modifications())
    geo = m.geo
    j = np.arange(an.mesh.n_slots) + m.window[0]
    rho1 = geo.rho_sap1 + an.mesh.positions_m[:, None] + j[None, :] * geo.base_pitch_m
    loaded = an.loads_N > 1e-6 * an.W
    before = (geo.rho_sap1 - rho1)[loaded & (rho1 < geo.rho_sap1)].max()
    after = (rho1 - geo.rho_tip1)[loaded & (rho1 > geo.rho_tip1)].max()
    single = np.mean(np.count_nonzero(loaded, axis=1) == 1)
    return before, after, single


@pytest.fixture(scope="module")
def fast():
    return _reach("analytical")


@pytest.fixture(scope="module")
def fe():
    return _reach("fe")


def test_extended_contact_reaches_about_1_mm_beyond_both_path_ends(fast):
    before, after, _ = fast
    assert 0.7e-3 <= before <= 1.5e-3
    assert 0.7e-3 <= after <= 1.5e-3


def test_extended_contact_matches_the_fe_reference(fast, fe):
    for a, b in zip(fast[:2], fe[:2], strict=True):
        assert a == pytest.approx(b, rel=0.15)
    assert abs(fast[2] - fe[2]) < 0.03
