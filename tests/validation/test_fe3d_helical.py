"""The helical 3-D FE segment (issue 17 item 1): the transverse section swept along the face with the
helix twist, loads and measurements on contact-line pieces (gearmod/compliance/fe3d.py, fe3d_mesh.py).

The contact-line geometry is checked without meshing; the FE tests use the coarse test mesh of
tests/validation/test_fe3d.py (≈ 23 k P2 DOFs, a few seconds per build); the heavier ones are ``slow``.
β = 0 reproducing today's spur segment bit for bit is tests/validation/test_fe3d.py::
test_beta0_segment_matches_shipped_fixture (against the table shipped in tests/data/fe3d/, built
before the helical code existed).
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from gearmod.errors import GearmodInputError

COARSE = dict(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
B = 0.02  # face width [m]


sys.path.insert(0, str(Path(__file__).parent))  # the helpers of tests/validation (import mode importlib)
from fast_vs_fe import needs_fe  # noqa: E402


@pytest.fixture(autouse=True)
def _no_home_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))


def _helical28x45():
    from gearmod.contact import ContactModel

    return ContactModel("helical28x45").geo


def _kahraman_pinion(beta_deg: float):
    """The kahraman1997 pinion's spec as a helical gear of helix angle β (its transverse section)."""
    from gearmod.contact import ContactModel
    from gearmod.geometry import GearGeometry

    return GearGeometry(ContactModel("kahraman1997").geo.pinion.gear, "pinion", math.radians(beta_deg))


def test_twist_rate_and_hand_convention():
    """θ' = h tan β / r; at the base radius r_b θ' = tan β_b (ISO 21771: tan β_b = tan β cos α_t);
    the gear's hand is the pinion's opposite; spur ignores the hand; a helical gear needs one."""
    from gearmod.compliance.fe3d_mesh import gear_hand_sign, twist_rate

    geo = _helical28x45()
    p, g = geo.pinion, geo.gear_
    h = geo.hand_sign
    assert h == 1 and gear_hand_sign(geo, "pinion") == 1 and gear_hand_sign(geo, "gear") == -1  # right-hand pinion
    with pytest.raises(GearmodInputError, match="which"):
        gear_hand_sign(geo, "wheel")
    tp, tg = twist_rate(p, h), twist_rate(g, -h)
    assert tp > 0 > tg
    assert tp * p.rb == pytest.approx(math.tan(geo.base_helix_angle_rad), rel=1e-12)
    assert -tg * g.rb == pytest.approx(math.tan(geo.base_helix_angle_rad), rel=1e-12)
    assert twist_rate(_kahraman_pinion(0.0), None) == 0.0
    for bad in (None, 2, "right"):
        with pytest.raises(GearmodInputError, match="hand"):
            twist_rate(p, bad)


def test_contact_line_cells_are_straight_generators():
    """A cell is the piece of the contact line through its centre: on the involute the points of
    ε(z) = ε_a − θ'(z − z_c) must be collinear (the involute helicoid's straight generator in the
    plane of action) and inclined at β_b to the axis, with the load normal perpendicular to the
    line and to the profile, its axial part sin β_b (right hand: the sign of −(P × n₂)_z θ').
    Tolerances: collinearity 1e-9 m (the flank table's interpolation is ≈ 1e-10 m at 1200
    involute points), angles 1e-6 rad. β = 0: no axial part, the piece at one roll angle."""
    from gearmod.compliance import fe3d
    from gearmod.compliance.fe3d_mesh import twist_rate

    geo = _helical28x45()
    for gg, hand in ((geo.pinion, geo.hand_sign), (geo.gear_, -geo.hand_sign)):
        bb = gg.base_helix_angle_rad
        eps = np.linspace(gg.roll_form_rad + 0.05, gg.tip_round["tangency_roll"] - 0.05, 3)  # on the involute
        surf, deep, dirs, w = fe3d._cell_grid(gg, eps, np.linspace(0.0, 0.032, 5), 8, 0.0, twist_rate(gg, hand))
        assert w.sum() == pytest.approx(1.0)
        for i in range(surf.shape[0]):
            X = surf[i]
            d = (X[-1] - X[0]) / np.linalg.norm(X[-1] - X[0])
            assert np.linalg.norm(np.cross(X - X[0], d), axis=1).max() < 1e-9
            assert math.acos(abs(d[2])) == pytest.approx(bb, abs=1e-6)
            assert np.abs(dirs[i] @ d).max() < 1e-6
            np.testing.assert_allclose(np.abs(dirs[i][:, 2]), math.sin(bb), atol=1e-6)
            np.testing.assert_allclose(np.linalg.norm(dirs[i], axis=1), 1.0, atol=1e-12)
            np.testing.assert_allclose(deep[i][:, 2], X[:, 2], atol=0)  # depth in the transverse plane
    # opposite hands: opposite axial parts of the normal
    p = geo.pinion
    eps = np.array([p.roll_form_rad + 0.1])
    _, _, d_r, _ = fe3d._cell_grid(p, eps, np.array([0.0, 0.01]), 4, 0.0, twist_rate(p, 1))
    _, _, d_l, _ = fe3d._cell_grid(p, eps, np.array([0.0, 0.01]), 4, 0.0, twist_rate(p, -1))
    assert np.all(d_r[..., 2] * d_l[..., 2] < 0)
    s0, _, d0, _ = fe3d._cell_grid(_kahraman_pinion(0.0), eps, np.array([0.0, 0.01]), 4, 0.0, 0.0)
    assert np.all(d0[..., 2] == 0.0) and np.ptp(np.hypot(s0[0, :, 0], s0[0, :, 1])) == 0.0


def test_helical_key_carries_the_hand():
    """The cache key of a helical gear depends on its hand (a left-hand tooth is the mirror image);
    spur keys ignore it (unchanged from before the helical code)."""
    from gearmod.compliance import fe3d

    st = fe3d.SegmentMeshSettings(**COARSE)
    g = _kahraman_pinion(5.0)
    keys = {h: fe3d.influence_key(g, B, st, 2, 3, 3, 6, 2, False, h) for h in (1, -1, 0)}
    assert len(set(keys.values())) == 3
    g0 = _kahraman_pinion(0.0)
    assert fe3d.influence_key(g0, B, st, 2, 3, 3, 6, 2, False, 1) == fe3d.influence_key(g0, B, st, 2, 3, 3, 6, 2)
    with pytest.raises(GearmodInputError, match="hand"):
        fe3d.influence_key(g, B, st, 2, 3, 3, 6, 2)
    with pytest.raises(GearmodInputError, match="hand"):
        fe3d.build_influence(g, B, st, n_profile=3, n_face=3)
    # the kahraman1997 spec made helical at 10°: its spur tip/root with m_t is no generable gear; the
    # segment refuses it with the geometry module's field (gmsh failed on the outline before)
    with pytest.raises(GearmodInputError, match="hob_tip_radius_mm"):
        fe3d.build_influence(_kahraman_pinion(10.0), B, st, n_profile=3, n_face=3, hand=1)


@pytest.fixture(scope="module")
def helical_5deg(tmp_path_factory):
    """The kahraman1997 pinion section at β = 5°: the helical (right-hand) segment with Betti
    diagnostics and the untwisted prism of the same transverse section (hand 0); ≈ 12 s."""
    from gearmod.compliance import fe3d

    g = _kahraman_pinion(5.0)
    st = fe3d.SegmentMeshSettings(**COARSE)
    hel = fe3d.build_influence(g, B, st, T=2, n_profile=3, n_face=3, hand=1, betti_check=True)
    prism = fe3d.build_influence(g, B, st, T=2, n_profile=3, n_face=3, hand=0)
    return g, hel, prism


@pytest.mark.fe
@needs_fe
def test_helical_segment_reciprocal(helical_5deg):
    """Betti on the twisted mesh: the surface tooth-0 block and the direct pair load 0 → measure 1 /
    load 1 → measure 0 are symmetric to the direct solver's precision (bound 1e-8 as for spur,
    measured 1e-15); the rotational-invariance residual stays that of the spur segment (mesh
    grading and cuts, ≤ 3 %; measured 1.6 %)."""
    g, hel, _ = helical_5deg
    m = hel.meta
    assert m["reciprocity_rel"][0] <= 1e-8 and m["betti_direct_rel"] <= 1e-8, m
    assert max(m["reciprocity_rel"][1:]) <= 0.03
    # ISO 21771: sin β_b = sin β cos α_n (4.6978° at β = 5°, α_n = 20°); 1e-12: rounding only
    beta_b = math.asin(math.sin(math.radians(5.0)) * math.cos(g.gear.pressure_angle_rad))
    assert m["hand"] == 1 and m["base_helix_angle_rad"] == pytest.approx(beta_b, rel=1e-12)
    assert m["twist_rad_per_m"] > 0


@pytest.mark.fe
@needs_fe
def test_helical_mid_face_compliance_near_spur_at_small_beta(helical_5deg):
    """At β = 5° the helical segment's mid-face compliance (own cell and uniform load along the face)
    is the prism's of the same transverse section up to second order in β. Sources, each O(β²):
    the load and measurement along the helicoid normal instead of the transverse one (a change
    of order sin²β_b = 0.67 %), the sheared tooth (tan² β = 0.77 %), and the spread of the roll
    angle along a cell (±θ'Δz/2 = ±0.0039 rad; its first-order part cancels in the cell average,
    the second-order part is ½ (c''/c) (θ'Δz/2)²/3 ≈ 0.02 % with d ln c/dε ≈ 8). Bound 1 % on the
    interior profile positions (measured 0.18 %, 0.41 %). At the tip position the half of the
    piece above the grid's last roll angle leaves the flank and is clipped to the involute's end,
    a first-order bias: the mean roll shift θ'Δz/8 = 0.00097 rad times d ln c/dε ≈ 8.3 (the
    secant of the table's two upper positions) ≈ 0.8 %; bound 1.5 % (measured −0.60 %)."""
    _, hel, prism = helical_5deg
    j = 1  # the mid-face cell of 3
    for a, bound in ((0, 0.01), (1, 0.01), (2, 0.015)):
        assert hel.self_q[a, j, a, j] == pytest.approx(prism.self_q[a, j, a, j], rel=bound)
        assert hel.line_load_compliance(a)[j] == pytest.approx(prism.line_load_compliance(a)[j], rel=bound)
    assert not np.array_equal(hel.self_q, prism.self_q)  # the twist did act


@pytest.mark.fe
@needs_fe
@pytest.mark.slow
def test_left_hand_is_the_mirror_and_difference_is_second_order():
    """Slow (≈ 40 s): (1) a left-hand segment is the right-hand one mirrored z → b − z (exact in the
    continuum; the layered mesh is not mirror-symmetric, so bound 1 %, measured 0.32 %/0.43 %);
    (2) at the interior profile positions helical − prism grows like β² (ratio 4 from 2.5° to 5°;
    bound ≥ 2.5, above the first-order ratio 2; measured 4.1 / 5.4); (3) the clamped-cut
    condition finds the twisted cut faces (same DOF count as the prism)."""
    from gearmod.compliance import fe3d
    from gearmod.compliance.fe3d_mesh import build_segment, twist_rate

    st = fe3d.SegmentMeshSettings(**COARSE)
    g5 = _kahraman_pinion(5.0)
    right = fe3d.build_influence(g5, B, st, T=2, n_profile=3, n_face=3, hand=1)
    left = fe3d.build_influence(g5, B, st, T=2, n_profile=3, n_face=3, hand=-1)
    prism = fe3d.build_influence(g5, B, st, T=2, n_profile=3, n_face=3, hand=0)
    A, M = right.self_q, left.self_q[:, ::-1, :, ::-1]
    assert np.abs(A - M).max() <= 0.01 * np.abs(A).max()
    A, M = right.cross_q[right.T + 1], left.cross_q[left.T + 1][:, ::-1, :, ::-1]
    assert np.abs(A - M).max() <= 0.01 * np.abs(A).max()
    g25 = _kahraman_pinion(2.5)
    r25 = fe3d.build_influence(g25, B, st, T=2, n_profile=3, n_face=3, hand=1)
    p25 = fe3d.build_influence(g25, B, st, T=2, n_profile=3, n_face=3, hand=0)
    for a in (0, 1):
        d5 = right.self_q[a, 1, a, 1] / prism.self_q[a, 1, a, 1] - 1
        d25 = r25.self_q[a, 1, a, 1] / p25.self_q[a, 1, a, 1] - 1
        assert d5 / d25 >= 2.5, (a, d5, d25)
    from skfem import Basis, ElementTetP1, ElementVector, MeshTet

    counts = []
    for tw in (twist_rate(g5, 1), 0.0):
        p, t, minfo = build_segment(g5, B, fe3d.SegmentMeshSettings(**COARSE, cut="clamped"), 2, twist_rad_per_m=tw)
        basis = Basis(MeshTet(p, t), ElementVector(ElementTetP1()))
        counts.append(len(fe3d.clamped_dofs(basis, minfo, fe3d.SegmentMeshSettings(**COARSE, cut="clamped"))))
        bore_only = len(fe3d.clamped_dofs(basis, minfo, fe3d.SegmentMeshSettings(**COARSE)))
        assert counts[-1] > bore_only
    assert counts[0] == counts[1]


@pytest.mark.fe
@needs_fe
def test_narrow_helical_face_deflects_axially_beyond_sin2_beta_b():
    """The FE evidence of the fast model's narrow-face axial factor (gearmod.compliance.face_coupling.axial_factor,
    docs/theory.md#helical-narrow-faces-axial-deflection): on Study 14's g45 (β = 30°, b/m = 3, the --stiffness
    fe3d table's segment, 19 953 P2 DOFs, ≈ 20 s) the axial part u_z n_z of the normal depth displacement under a
    uniform load is well above sin²β_b = 0.221, the share of a tooth deflecting along its flank normal (measured
    0.34–0.41; the bound 0.30 leaves the mesh's 1 % and more), at every profile position; and on the spur g16 it
    is zero (no axial normal component). The ratio (1 − sin²β_b)/(1 − share) it implies, 1.17–1.32, brackets
    the fast model's k0 miss on g45 before the factor (+22 %, docs/REPRODUCTION.md Study 14)."""
    import importlib.util

    root = Path(__file__).resolve().parents[2]
    spec = importlib.util.spec_from_file_location("s14", root / "studies" / "s14_fe3d_population.py")
    s14 = importlib.util.module_from_spec(spec)
    sys.path.insert(0, str(root / "studies"))
    try:
        spec.loader.exec_module(s14)
        pop = s14.population()
        hel, spur = s14.axial_share(pop[45]), s14.axial_share(pop[16])
    finally:
        sys.path.remove(str(root / "studies"))
    assert hel["sin2_beta_b"] == pytest.approx(0.2208, abs=1e-3)
    shares = np.array([r["axial_share"] for r in hel["profile_rows"]])
    assert shares.min() >= 0.30, shares
    assert shares.max() <= 0.5, shares  # not a measurement fault: below the thicker-rim g36's 0.56
    ratio = (1 - hel["sin2_beta_b"]) / (1 - shares)
    assert ratio.min() > 1.1 and ratio.max() < 1.4, ratio
    assert np.abs([r["axial_share"] for r in spur["profile_rows"]]).max() <= 1e-9
