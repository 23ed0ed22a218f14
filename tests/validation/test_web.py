"""A gear with a web in the FE models (docs/theory.md#web-and-hub; issue 17 item 1): the 2-D whole gear
with a thickness field, the 3-D segment carrying the web sector, and --stiffness fe3d's k0.

Gear: tractor28x43's 43-tooth gear (b = 22.5 mm, root diameter 126.2 mm) on a rim of inner diameter
108 mm (3 modules below the root) on a web ending at a 60 mm hub; the fe3d tables of --stiffness fe3d
(TABLE_MESH, TABLE_GRID), 3 slices, 16 samples, with the webbed segment's pre-2026-12-16 mesh (``_tmp_cache``
sets ``fe3d_mesh.WEB_MESH`` to None: the CI mesh; the default web mesh is the convergence study's,
docs/theory.md#web-and-hub, and costs 5–8 times as much). Each build is cached per test (tmp cache);
71 s wall, 69 s CPU for the file on a shared core (2026-12-16; the web-mesh test 10 s of it).
"""

from __future__ import annotations

import sys
import tomllib
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).parent))  # the helpers of tests/validation (import mode importlib)
from fast_vs_fe import needs_fe  # noqa: E402

pytestmark = [pytest.mark.fe, needs_fe]


@pytest.fixture(autouse=True)
def _tmp_cache(tmp_path, monkeypatch):
    from gearmod.compliance import fe3d_mesh

    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))
    monkeypatch.setattr(fe3d_mesh, "WEB_MESH", dict.fromkeys(fe3d_mesh.WEB_MESH))  # the CI mesh (docstring)


def _pair(tw=None, hub=60.0, bore=108.0, off=0.0):
    from gearmod.spec import case_to_toml, load_case, parse_case

    d = tomllib.loads(case_to_toml(load_case("tractor28x43")))
    d["gear"]["bore_diameter_mm"] = bore
    if tw is not None:
        d["gear"].update(web_thickness_mm=tw, hub_diameter_mm=hub, web_offset_mm=off)
    return parse_case(d)


def _k0(pair):
    from gearmod.contact import ContactModel, ContactSettings

    m = ContactModel(pair, ContactSettings(slices=3, samples=16, stiffness="fe3d"))
    return float(m.evaluate_rows(*m.rows_of(None)).k_mean_N_per_m[0])


def test_web_as_thick_as_the_face_is_the_solid_disc_and_thinner_webs_are_softer():
    """(i) t_w = b with the hub at D is the solid disc with its bore at D: the 2-D whole-gear tables
    agree within 0.5 % (the same model, t(r) = b everywhere; only the mesh differs by the interior circle
    at the rim radius: measured ≤ 0.13 %), and fe3d's k0 within 2 % — there the two compositions differ
    (solid: the segment clamped 3 modules below the root + the 2-D whole-gear body term; web: the
    segment down to the hub with the web's cuts clamped + its own body term), so the bound is the coarse
    mesh's discretisation error (≈ 1 %, tests/validation/test_fe3d.py::test_mesh_convergence_k0) twice;
    measured −0.65 % (9 profile positions; −0.60 % with 3). (ii) a thinner web lowers k0 (measured 3.95,
    3.22 e8 N/m at t_w = 22.5, 8 mm); (iii) a web offset by 5 mm from the face centre lowers it further
    (3.08 e8: the rim overhangs one side and the offset web bends out of its plane, which only the 3-D
    segment has)."""
    from gearmod.compliance.fe import gear_table
    from gearmod.geometry import pair_geometry

    solid, full = _pair(bore=60.0), _pair(tw=22.5)
    ts = gear_table(pair_geometry(solid).gear_)
    tw = gear_table(pair_geometry(full).gear_)
    np.testing.assert_allclose(tw.self_q, ts.self_q, rtol=5e-3)
    k_solid, k_full = _k0(solid), _k0(full)
    assert k_full == pytest.approx(k_solid, rel=0.02), k_full / k_solid - 1
    k8, k8_off = _k0(_pair(tw=8.0)), _k0(_pair(tw=8.0, off=5.0))
    assert k8 < k_full and k8_off < k8, (k_full, k8, k8_off)


def test_web_body_term_is_counted_once():
    """No double counting for the webbed gear (as test_fe3d.py::test_body_term_counts_once for the solid):
    B = 2-D whole gear (thickness field, hub clamped) − 2-D segment (the same section, thickness field and
    clamp, the web's cuts clamped), and the split should not depend on where the segment is cut: a second
    buffer tooth moves B by ≤ 8 % of the whole gear's compliance at each load point (measured 3.0, 3.5,
    1.4 % at t_w = b, 4.9, 5.2, 2.7 % at t_w = 8 mm: the clamped web cuts are a stiffening whose effect
    depends on their position, ten
    times the solid disc's 0.31 %; a documented limitation, docs/theory.md#web-and-hub). Physical: 0 < B < whole
    (the web cuts clamped: a positive whole-gear correction; with free web cuts the segment was 1.4–3.4
    times the whole gear, fe3d_mesh docstring), and B grows as the web thins (more body wind-up)."""
    from gearmod.compliance import fe3d
    from gearmod.compliance.fe_mesh import FEMeshSettings
    from gearmod.geometry import pair_geometry

    fs = FEMeshSettings()
    prev = None
    for tw in (22.5, 8.0):
        g = pair_geometry(_pair(tw=tw)).gear_
        eps = fe3d.roll_grid(g, 3)
        B, whole, seg = fe3d.body_term_2d(g, eps)
        assert (B > 0).all() and (B < whole).all(), (tw, B / whole)
        st2 = fe3d.SegmentMeshSettings(h_load=fs.h_load, h_flank=fs.h_flank, h_body=fs.h_body, n_buffer=2)
        seg2, _ = fe3d.segment_compliance_2d(g, st2, 2, eps)
        assert (np.abs((whole - seg2) - B) <= 0.08 * whole).all(), np.abs(seg2 - seg) / whole
        if prev is not None:
            assert (B > prev).all(), (B, prev)
        prev = B


def test_web_segment_mesh_and_unstructured_refusal():
    """The 3-D segment carries the web only over its thickness about its offset mid-plane (nodes below the
    rim radius lie in z₀..z₁), conforming at the rim (no duplicate nodes); an unstructured (n_layers None)
    webbed segment is refused naming n_layers."""
    from gearmod.compliance.fe3d_mesh import SegmentMeshSettings, build_segment
    from gearmod.errors import GearmodInputError
    from gearmod.geometry import pair_geometry

    g = pair_geometry(_pair(tw=8.0, off=3.0)).gear_
    st = SegmentMeshSettings(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
    p, t, info = build_segment(g, 0.0225, st, 2)
    z0, z1 = info["web_z_m"]
    assert (z0, z1) == pytest.approx((0.01025, 0.01825))
    r = np.hypot(p[0], p[1])
    below = r < info["r_rim_m"] * (1 - 1e-9)
    assert below.any() and p[2][below].min() >= z0 - 1e-12 and p[2][below].max() <= z1 + 1e-12
    assert r.min() == pytest.approx(0.030)
    assert len(np.unique(np.round(p.T, 10), axis=0)) == p.shape[1]
    with pytest.raises(GearmodInputError, match="layers") as ei:
        build_segment(g, 0.0225, SegmentMeshSettings(), 2)
    assert ei.value.field == "n_layers"


def test_composed_web_compliance_does_not_depend_on_the_cut():
    """The double-counting check of the composition itself: 3-D segment (local, neighbour and web terms)
    + B (2-D whole − 2-D segment) under a uniform line load, face-averaged, with one and with two buffer
    teeth at each cut (3-D and 2-D segments alike). Each part moves with the cut (3-D segment 2–5 %, B
    14–25 %: the clamped web cuts) but the sum must not: bound 2 % (issue 17 item 5's convergence
    criterion); measured 0.46, 1.25, 0.60 % (t_w = 8 mm, root → tip), 0.09–0.13 % at t_w = b, 0.03–0.43 %
    for the solid disc."""
    from dataclasses import replace

    from gearmod.compliance import fe3d
    from gearmod.compliance.fe_mesh import FEMeshSettings
    from gearmod.geometry import pair_geometry

    fs = FEMeshSettings()
    g = pair_geometry(_pair(tw=8.0)).gear_
    st3 = fe3d.SegmentMeshSettings(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
    st2 = fe3d.SegmentMeshSettings(h_load=fs.h_load, h_flank=fs.h_flank, h_body=fs.h_body)
    composed = []
    for nb in (1, 2):
        tab = fe3d.build_influence(g, g.gear.face_width_m, replace(st3, n_buffer=nb), T=2, n_profile=3, n_face=3)
        _, whole, _ = fe3d.body_term_2d(g, tab.roll_rad)
        seg2, _ = fe3d.segment_compliance_2d(g, replace(st2, n_buffer=nb), 2, tab.roll_rad)
        c3 = np.array([tab.line_load_compliance(a).mean() for a in range(3)])
        composed.append(c3 + whole - seg2)
    np.testing.assert_allclose(composed[1], composed[0], rtol=0.02)


def test_fe_2d_model_has_the_web_in_its_plane_and_says_what_it_misses():
    """--stiffness fe uses the thickness-field table for a webbed gear: t_w = b is the solid disc with its
    bore at the hub (k0 within 0.1 %: the same model, another mesh; measured +0.005 %), a thinner web is
    softer (339.35 against 402.34 N/µm at 8 mm), a solid pair is untouched (gear_table's own table), and
    analyze warns that the model has the web in its plane only."""
    from gearmod.analysis import analyze
    from gearmod.contact import ContactModel, ContactSettings

    def k0(pair):
        m = ContactModel(pair, ContactSettings(slices=3, samples=16, stiffness="fe"))
        return float(m.evaluate_rows(*m.rows_of(None)).k_mean_N_per_m[0])

    k_solid, k_full, k8 = k0(_pair(bore=60.0)), k0(_pair(tw=22.5)), k0(_pair(tw=8.0))
    assert k_full == pytest.approx(k_solid, rel=1e-3) and k8 < k_full
    d = analyze(_pair(tw=8.0), settings=ContactSettings(slices=3, samples=16, stiffness="fe"))
    assert any("--stiffness fe has the web" in w for w in d["model_warnings"]), d["model_warnings"]


def test_weighted_form_with_unit_thickness_is_scikit_fems_elasticity():
    """The web's weighted plane-elasticity form with h = 1 on every triangle is scikit-fem's
    linear_elasticity (the same integrand; equal to rounding, 1e-12 of the largest entry), and h = 1/2 halves
    it: the thickness field enters linearly, so t_w = b is the solid disc's stiffness."""
    from skfem import Basis, ElementTriP2, ElementVector, MeshTri, asm
    from skfem.models.elasticity import linear_elasticity

    from gearmod.compliance.fe import lame_plane
    from gearmod.compliance.web_body import weighted_elasticity

    mesh = MeshTri.init_circle(2)
    basis = Basis(mesh, ElementVector(ElementTriP2()))
    lam, mu = lame_plane(206e9, 0.3, "strain")
    K0 = asm(linear_elasticity(lam, mu), basis)
    K1 = weighted_elasticity(basis, lam, mu, np.ones(mesh.t.shape[1]))
    scale = abs(K0).max()
    assert abs(K1 - K0).max() <= 1e-12 * scale
    assert abs(weighted_elasticity(basis, lam, mu, np.full(mesh.t.shape[1], 0.5)) - 0.5 * K0).max() <= 1e-12 * scale


def test_web_mesh_applies_to_webbed_gears_only():
    """fe3d_mesh.WEB_MESH (the web's junction band and layer height) changes a webbed segment's mesh and its
    cache key, and neither the mesh nor the key of a solid disc (whose tables and shipped fixture must not
    change). The layers: the 8 mm centred web on the 22.5 mm face with n_layers = 4 was [1, 2, 1] (one P2
    layer along the rim's 7.25 mm overhang); h_z = 1.8 m = 5.4 mm gives [2, 2, 2]."""
    from gearmod.compliance import fe3d_mesh
    from gearmod.compliance.fe3d import influence_key
    from gearmod.compliance.fe3d_mesh import SegmentMeshSettings, _web_layers, build_segment
    from gearmod.geometry import pair_geometry

    assert _web_layers(4, 0.0225, (0.00725, 0.01525))[0] == [1, 2, 1]
    assert _web_layers(4, 0.0225, (0.00725, 0.01525), 5.4e-3)[0] == [2, 2, 2]
    st = SegmentMeshSettings(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
    solid, web = pair_geometry(_pair(bore=60.0)).gear_, pair_geometry(_pair(tw=8.0)).gear_
    meshes, keys = {}, {}
    for label, wm in (("none", dict.fromkeys(fe3d_mesh.WEB_MESH)), ("default", dict(h_junction=0.6, h_z=1.8))):
        fe3d_mesh.WEB_MESH = wm  # restored by the autouse fixture (monkeypatch)
        meshes[label] = [build_segment(g, 0.0225, st, 2)[:2] for g in (solid, web)]
        keys[label] = [influence_key(g, 0.0225, st, 2, 9, 3, 6, 2) for g in (solid, web)]
    (ps0, ts0), (pw0, tw0) = meshes["none"]
    (ps1, ts1), (pw1, tw1) = meshes["default"]
    assert ps0.shape == ps1.shape and np.array_equal(ps0, ps1) and np.array_equal(ts0, ts1)
    assert keys["none"][0] == keys["default"][0]
    assert keys["none"][1] != keys["default"][1]
    assert tw1.shape[1] > 1.5 * tw0.shape[1], (tw0.shape, tw1.shape)  # measured: 24.7 k -> 59.1 k P2 DOFs
