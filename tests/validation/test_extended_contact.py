"""Extended contact: the fast model against gearmod's FE on gears outside the calibration's fit set (issue 20).

Unmodified designs, 1024 positions per mesh cycle, one face slice, nominal torque. The reach of
extended contact beyond the ends of the nominal path and the fraction of the cycle in single contact,
fast model (``stiffness="analytical"``) vs gearmod's whole-gear FE (``stiffness="fe"``) on the three
out-of-sample pairs of tests/validation/oos_gears.py (shipped FE tables, tests/data/fe_oos/; no gmsh).
Measured (before / after the path [mm], single-contact fraction):

    oos_32x40_m4   fast 0.796 / 0.809, 0.265   FE 0.807 / 0.821, 0.263
    oos_36x47_m3   fast 0.874 / 0.812, 0.207   FE 0.882 / 0.820, 0.205
    oos_30x40_m4   fast 0.888 / 0.784, 0.339   FE 0.888 / 0.795, 0.338

kahraman1997 (whose gears ARE in the fit set) is kept as a REGRESSION check only: docs/theory.md's
"about 1 mm beyond both ends" comes from an earlier throw-away FE study of this project (its own
output, not a quotable source); measured here 0.856 / 0.858 mm fast, 0.839 / 0.841 mm FE, single
contact 5.1 % / 5.5 % of the cycle.
"""

import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))
import oos_gears  # noqa: E402

from gearmod.contact import ContactModel, ContactSettings  # noqa: E402
from gearmod.spec import Modifications  # noqa: E402

N_POS = 1024


def _reach(pair, stiffness):
    m = ContactModel(pair, ContactSettings(samples=N_POS, slices=1, stiffness=stiffness))
    an = m.analyze(Modifications())
    geo = m.geo
    j = np.arange(an.mesh.n_slots) + m.window[0]
    rho1 = geo.rho_sap1 + an.mesh.positions_m[:, None] + j[None, :] * geo.base_pitch_m
    loaded = an.loads_N > 1e-6 * an.W
    before = (geo.rho_sap1 - rho1)[loaded & (rho1 < geo.rho_sap1)].max()
    after = (rho1 - geo.rho_tip1)[loaded & (rho1 > geo.rho_tip1)].max()
    single = np.mean(np.count_nonzero(loaded, axis=1) == 1)
    return before, after, single, geo.base_pitch_m / N_POS


@pytest.fixture(scope="module")
def oos_cache(tmp_path_factory):
    d = tmp_path_factory.mktemp("fe_oos_cache")
    for f in oos_gears.DATA.glob("fe_*.npz"):
        shutil.copy(f, d / f.name)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARMOD_CACHE", str(d))
        yield d


@pytest.mark.parametrize("name", tuple(oos_gears.PAIRS))
def test_extended_contact_out_of_sample_matches_the_fe(oos_cache, name):
    """Reach within 2.5 % + one position step: the reach scales with the square root of the deflection
    (an assumption of this test: the gap beyond the path opens linearly with the roll distance only
    to first order), so half the 5 % single-pair compliance band of issue 4, plus the position grid's
    resolution p_b/1024. Single-contact fraction within 1 point: a REGRESSION VALUE (measured ≤ 0.2
    point, module docstring), not a validation."""
    pair = oos_gears.pair(name)
    fast, ref = _reach(pair, "analytical"), _reach(pair, "fe")
    step = fast[3]
    for a, b in zip(fast[:2], ref[:2], strict=True):
        assert abs(a - b) <= 0.025 * b + step, (name, fast, ref)
    assert abs(fast[2] - ref[2]) < 0.01, (name, fast, ref)


@pytest.fixture(scope="module")
def kahraman():
    return _reach("kahraman1997", "analytical"), _reach("kahraman1997", "fe")


def test_kahraman_extended_contact_reach_regression(kahraman):
    """REGRESSION VALUE (in-sample, module docstring): reach 0.856 / 0.858 mm (fast), 0.839 / 0.841 mm
    (FE), tolerance ±0.03 mm (about three position steps of 11.6 µm)."""
    (fb, fa, fs, _), (eb, ea, es, _) = kahraman
    assert abs(fb - 0.856e-3) < 0.03e-3 and abs(fa - 0.858e-3) < 0.03e-3, kahraman
    assert abs(eb - 0.839e-3) < 0.03e-3 and abs(ea - 0.841e-3) < 0.03e-3, kahraman
    assert abs(fs - 0.051) < 0.01 and abs(es - 0.055) < 0.01, kahraman
