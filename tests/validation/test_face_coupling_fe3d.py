"""The elastic face coupling of the fast model against the 3-D FE reference (``--stiffness fe3d``) on the
shipped coarse 3-D table (tests/data/fe3d: the kahraman1997 pinion, 9 profile × 3 face cells; the pair is 50:50 so
the same table serves the gear) and its 2-D body/rim table: no meshing.

One gear, one face width (b/m = 6.7), the coarse 3-D mesh (TABLE_MESH; converged on population gears, Study 14): a check
of the direction and size of the coupling's effect, not a validation on a population (issue 17 item 6).
"""

from __future__ import annotations

import dataclasses
import shutil
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "fe3d"
S = 3  # the shipped table's face cells
M = 16


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    d = tmp_path_factory.mktemp("fc_fe3d") / "cache"
    shutil.copytree(DATA, d)
    return d


def _khbeta(pair, stiffness, coupling):
    from gearmod.analysis import face_load
    from gearmod.contact import ContactModel, ContactSettings

    m = ContactModel(pair, ContactSettings(samples=M, slices=S, stiffness=stiffness, face_coupling=coupling))
    an = m.analyze(None)
    assert int(an.batch.status[0]) == 0
    return face_load(an)["khbeta"]


@pytest.mark.parametrize("fma_um", [10.0, 20.0, 40.0])
def test_elastic_coupling_brings_khbeta_to_the_3d_reference(cache, fma_um, monkeypatch):
    """Misaligned kahraman1997 (f_ma = 10, 20, 40 µm), unmodified: K_Hβ of the coupled fast model is
    within 3 % of the fe3d solve and at least 4× closer to it than the independent slices'. Measured
    (S = 3, M = 16): independent 1.371 / 1.738 / 2.263, elastic 1.511 / 2.014 / 2.781, fe3d
    1.526 / 2.031 / 2.817 with the fixture's 9 profile positions (the earlier 3: 1.515 / 2.010 / 2.786;
    with 6 cells, a 3-position table built on the same coarse mesh: 1.464 / 1.932 / 2.655,
    1.675 / 2.345 / 3.473, 1.689 / 2.328 / 3.410). Bound 3 %: issue 17's mesh-convergence target for the
    3-D table (2 %) plus the fit's rms residual against the 3-D response (1–2 %, face_coupling.json);
    the factor 4: measured ≥ 10 here (≥ 30 with 3 profile positions)."""
    from gearmod.spec import load_case

    monkeypatch.setenv("GEARMOD_CACHE", str(cache))
    pair = dataclasses.replace(load_case("kahraman1997"), misalignment_m=fma_um * 1e-6)
    ref = _khbeta(pair, "fe3d", "independent")
    ind = _khbeta(pair, "analytical", "independent")
    ela = _khbeta(pair, "analytical", "elastic")
    assert ela == pytest.approx(ref, rel=0.03)
    assert abs(ela - ref) * 4 < abs(ind - ref), (ind, ela, ref)
