"""`--stiffness fe3d` on helical pairs without meshing (gearmod.compliance.fe3d_pair): the tables' face
coordinate against the contact model's slice phases, the per-spring interpolation against the spur
one, and the bad inputs. The FE comparisons are tests/validation/test_fe3d_helical_pair.py."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from gearmod.errors import GearmodInputError

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "fe3d"
M = 16


@pytest.fixture(scope="module")
def spur_table(tmp_path_factory):
    """The shipped coarse spur table (kahraman1997 pinion, 3 face cells), mirror-symmetrised along the face."""
    from gearmod.compliance import fe3d

    spec = importlib.util.spec_from_file_location("fe3d_fixture", ROOT / "studies" / "fe3d_fixture.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    cache = tmp_path_factory.mktemp("fe3d") / "cache"
    shutil.copytree(DATA, cache)
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARMOD_CACHE", str(cache))
        g, st, eps_a = mod.fixture_inputs()
        tab = fe3d.influence(g, mod.FACE_WIDTH_M, st, contact_ratio=eps_a, build=False, **mod.GRID)
    rev = slice(None, None, -1)
    sym = dataclasses.replace(tab, self_q=0.5 * (tab.self_q + tab.self_q[:, rev, :, rev]),
                              cross_q=0.5 * (tab.cross_q + tab.cross_q[:, :, rev, :, rev]))
    return sym


def test_table_face_coordinate_runs_opposite_to_the_slices():
    """Along the slices of one slot the contact model's roll angles grow as dε₁/dz_s = +θ'₁ (pinion) and
    dε₂/dz_s = +θ'₂ (gear), θ' the gears' twist (fe3d_mesh.twist_rate, the gear of the opposite hand),
    while along a table cell's contact line dε/dz = −θ' (fe3d._cell_grid; straightness checked in
    tests/validation/test_fe3d_helical.py): so the table's z runs opposite to z_s, the reversal
    fe3d_pair._gear_part_phased applies. Tolerance 1e-9 relative: both are the same closed-form
    quantities (tan β_b = tan β r_b / r), differences of roll angles of order 1e-2 rad."""
    from gearmod.compliance.fe3d_mesh import gear_hand_sign, twist_rate
    from gearmod.contact import ContactModel, ContactSettings

    model = ContactModel("helical28x45", ContactSettings(samples=M, slices=8))
    geo = model.geo
    mesh = model.mesh_data(M)
    assert mesh.phased
    dz = float(mesh.crown_z_m[1] - mesh.crown_z_m[0])
    nominal = (mesh.kind == 0) & (mesh.gap0 < 1.0)
    ok = nominal[:, :, 1:] & nominal[:, :, :-1]
    assert ok.sum() > 50
    for roll, which, g in ((mesh.roll1, "pinion", geo.pinion), (mesh.roll2, "gear", geo.gear_)):
        rate = np.diff(roll, axis=2)[ok] / dz
        tw = twist_rate(g, gear_hand_sign(geo, which))
        np.testing.assert_allclose(rate, tw, rtol=1e-9)
    # the same with a left-hand pinion: both signs flip, the reversal stays
    left = dataclasses.replace(model.pair, pinion_hand="left", name="helical28x45-left")
    ml = ContactModel(left, ContactSettings(samples=M, slices=8))
    ok_l = (ml.mesh_data(M).kind == 0)[:, :, 1:] & (ml.mesh_data(M).gap0 < 1.0)[:, :, 1:]
    ok_l &= (ml.mesh_data(M).kind == 0)[:, :, :-1] & (ml.mesh_data(M).gap0 < 1.0)[:, :, :-1]
    rate = np.diff(ml.mesh_data(M).roll1, axis=2)[ok_l] / dz
    np.testing.assert_allclose(rate, twist_rate(ml.geo.pinion, gear_hand_sign(ml.geo, "pinion")), rtol=1e-9)
    assert gear_hand_sign(ml.geo, "pinion") == -1


def test_phased_interpolation_equals_the_spur_one_at_equal_roll_angles(spur_table):
    """With every slice of a slot at the slot's roll angle and a table mirror-symmetric along the face
    (so the reversal of the face coordinate is immaterial), the per-spring (helical) assembly equals
    the per-slot (spur) one, tooth and body parts, to rounding (1e-13 relative: sums of the same
    products in another order)."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.compliance.fe import GearFETable

    tab = spur_table
    S = tab.self_q.shape[1]
    rng = np.random.default_rng(3)
    roll = np.sort(rng.uniform(tab.roll_rad[0], tab.roll_rad[-1], 4))
    wide = np.repeat(roll[:, None], S, axis=1)
    for sign in (1, -1):
        a = fp._gear_part(tab, roll, sign)
        b = fp._gear_part(tab, wide, sign)
        np.testing.assert_allclose(b, a, rtol=1e-13, atol=1e-13 * np.abs(a).max())
    na, T = 5, 2
    grid = np.linspace(tab.roll_rad[0], tab.roll_rad[-1], na)
    cross = rng.uniform(0.1, 1.0, (2 * T + 1, na, na)) * 1e-12
    body = GearFETable(grid, rng.uniform(1.0, 2.0, na) * 1e-11, cross, np.full(na, 1e-3), {})
    np.testing.assert_allclose(fp._body_part(body, wide, 1, S, 0.02), fp._body_part(body, roll, 1, S, 0.02),
                               rtol=1e-13)
    # at different roll angles within one tooth: √(B_s B_t), symmetric positive semi-definite
    r2 = wide + np.linspace(0.0, 0.05, S)[None, :]
    Bp = fp._body_part(body, r2, 1, S, 0.02).reshape(4 * S, 4 * S)
    blk = Bp[:S, :S]
    np.testing.assert_allclose(blk, blk.T, rtol=1e-14)
    assert np.linalg.eigvalsh(blk).min() > -1e-12 * np.abs(blk).max()


def test_bad_inputs_name_their_flag(spur_table):
    """A missing table with building off (12 slices: a face cell below the reference depth is no longer
    refused, the near-field correction takes it, docs/theory.md#near-field-of-short-face-cells), a spur
    segment's tables on a helical pair, a spring matrix above the memory limit, and the 2-D fe tables on a
    helical pair: one GearmodInputError each naming the flag; nothing is built."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel, ContactSettings

    helical = ContactModel("helical28x45", ContactSettings(samples=M, slices=12))
    with pytest.raises(GearmodInputError, match="--stiffness") as ei:
        fp.fe3d_tables(helical, build=False)
    assert "no cached 3-D table" in str(ei.value)
    three = ContactModel("helical28x45", ContactSettings(samples=M, slices=3))
    with pytest.raises(GearmodInputError, match="--stiffness") as ei:
        fp.ste_fe3d(three, spur_table, spur_table)
    assert "helix angle" in str(ei.value)
    big = ContactModel("helical28x45", ContactSettings(samples=65_536, slices=20, stiffness="fe3d"))  # MAX_SAMPLES
    with pytest.raises(GearmodInputError, match="--stiffness") as ei:
        fp.fe3d_mesh_data(big, 65_536)
    assert "GiB" in str(ei.value) and "--samples" in str(ei.value)
    with pytest.raises(GearmodInputError, match="--stiffness") as ei:
        ContactModel("helical28x45", ContactSettings(samples=M, stiffness="fe"))
    assert "helical" in str(ei.value)
    # fe3d takes the default 10 slices (cells of 3 mm, below the reference depth: the near-field correction) and
    # caps a request at cells of 2.5 Hertz half-widths of the nominal load along the contact line, reported as the
    # slices used (as for spur pairs)
    assert ContactModel("helical28x45", ContactSettings(samples=M, stiffness="fe3d")).settings.slices == 10
    many = ContactModel("helical28x45", ContactSettings(samples=M, slices=200, stiffness="fe3d"))
    a, geo = many._hertz_half_width(), many.geo
    cap = int(geo.contact_width_m // (fp.MIN_CELL_OVER_HERTZ * a * math.cos(geo.base_helix_angle_rad)))
    assert many.settings.slices == cap == fp.max_face_cells(geo, a) and 10 < cap < 200


def test_batched_assembly_equals_the_per_position_one(spur_table):
    """fe3d_mesh_data assembles a helical pair's matrices for all positions at once
    (fe3d_pair.pair_matrices_phased: einsum over the tooth blocks, the body table's bilinear
    interpolation with indices per spring); it equals pair_matrix_3d position by position, with the
    projection and a body table, to rounding (1e-13 of the largest entry: the same products summed
    in another order), at random per-spring roll angles (some outside the grids: clipped alike)."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.compliance.fe import GearFETable

    tab = spur_table
    S = tab.self_q.shape[1]
    rng = np.random.default_rng(7)
    K, J = 5, 4
    lo, hi = tab.roll_rad[0], tab.roll_rad[-1]
    r1 = rng.uniform(lo - 0.05, hi + 0.05, (K, J, S))
    r2 = rng.uniform(lo - 0.05, hi + 0.05, (K, J, S))
    na, T = 7, 2
    grid = np.linspace(lo, hi, na)

    def body(seed):
        g = np.random.default_rng(seed)
        cross = g.uniform(0.1, 1.0, (2 * T + 1, na, na)) * 1e-12
        cross[T] = np.nan
        return GearFETable(grid, g.uniform(1.0, 2.0, na) * 1e-11, cross, np.full(na, 1e-3), {})

    bodies = (body(1), body(2))
    got = fp.pair_matrices_phased(tab, tab, r1, r2, body=bodies, cos2_beta_b=0.94, chunk=2)
    for k in range(K):
        ref = fp.pair_matrix_3d(tab, tab, r1[k], r2[k], body=bodies, cos2_beta_b=0.94)
        np.testing.assert_allclose(got[k], ref, rtol=0, atol=1e-13 * np.abs(ref).max())
