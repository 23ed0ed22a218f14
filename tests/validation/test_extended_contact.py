"""Extended contact of kahraman1997 against the finite-element finding of NOTES.md §A.

NOTES.md §A (a plane-strain FE study of the built-in pairs, whole gear, bore clamped): with the body
coupling, extended contact at the kahraman1997 load reaches about 1 mm beyond both ends of the path, so
no position is in true single contact. The fast model must reproduce that: band 0.7–1.5 mm ("about
1 mm", the FE study's own resolution not stated), and single contact at < 2 % of the cycle.
"""

import numpy as np
import pytest

from gearmod.contact import ContactModel, ContactSettings
from gearmod.spec import Modifications


@pytest.fixture(scope="module")
def kahraman():
    m = ContactModel("kahraman1997", ContactSettings(samples=2048, slices=1))
    return m, m.analyze(Modifications())


def test_extended_contact_reaches_about_1_mm_beyond_both_path_ends(kahraman):
    m, an = kahraman
    geo = m.geo
    j = np.arange(an.mesh.n_slots) + m.window[0]
    rho1 = geo.rho_sap1 + an.mesh.positions_m[:, None] + j[None, :] * geo.base_pitch_m
    loaded = an.loads_N > 1e-6 * an.W
    before = (geo.rho_sap1 - rho1)[loaded & (rho1 < geo.rho_sap1)].max()
    after = (rho1 - geo.rho_tip1)[loaded & (rho1 > geo.rho_tip1)].max()
    assert 0.7e-3 <= before <= 1.5e-3
    assert 0.7e-3 <= after <= 1.5e-3


def test_no_true_single_contact(kahraman):
    _, an = kahraman
    single = np.mean(np.count_nonzero(an.loads_N > 1e-6 * an.W, axis=1) == 1)
    assert single < 0.02
