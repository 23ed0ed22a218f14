"""Validation of the 3-D FE groundwork (issue 17): solver, segment influence coefficients, cache.

FE tests (gmsh / scikit-fem, marker ``fe``) skip cleanly without the ``fe`` extra. The coarse
segment build (≈ 20 k P2 DOFs) is shared by a module fixture; the wide segment (b/m = 20) is
``slow``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from gearmod.errors import GearmodInputError

sys.path.insert(0, str(Path(__file__).parent))  # the helpers of tests/validation (import mode importlib)
from fast_vs_fe import needs_fe  # noqa: E402

pytestmark = [pytest.mark.fe, needs_fe]

COARSE = dict(h_load=0.6, h_flank=1.0, h_body=2.0, n_layers=4)
B_COARSE = 0.02  # face width [m] of the coarse segment (b/m = 6.7)


@pytest.fixture(autouse=True)
def _no_home_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))


def _pinion():
    from gearmod.contact import ContactModel

    model = ContactModel("kahraman1997")
    return model.geo.pinion, model.geo.contact_ratio


def _box(L, h, nx, ny):
    from skfem import MeshTet

    return MeshTet.init_tensor(np.linspace(0, L, nx + 1), np.linspace(-h / 2, h / 2, ny + 1),
                               np.linspace(-h / 2, h / 2, ny + 1))


def test_cantilever_3d_timoshenko():
    """Square prismatic cantilever L = 10 h, meshed by the segment's gmsh (OCC) path
    (:func:`fe3d_mesh.build_block`) and assembled by :func:`fe3d.assemble` (P2, ``intorder=2``);
    root face clamped, parabolic end shear τ(y) (resultant P = 1 N).

    Reference: Timoshenko beam δ = P L³/(3 E I) + P L/(κ G A), κ = 10(1+ν)/(12+11ν) for a
    rectangle (Cowper, J. Appl. Mech. 33 (1966) 335-340). δ is the work-conjugate end
    deflection ∫τ u_y dA / P. For L/h = 10 the shear term is 0.8 % of δ, so κ's uncertainty
    and the fully clamped root (it also stops the Poisson contraction there: a stiffening of
    order ν² h/L ≈ 1 %, Timoshenko & Goodier 1970 §21 for the plane case) move δ by ≲ 1 %; P2
    tetrahedra of size h/2 (2 994 DOFs) add < 0.5 % (sizes h/3, h/4: −0.85 %, −0.78 %). Measured −0.93 %.
    Tolerance 2 %.
    """
    from skfem import FacetBasis, LinearForm, MeshTet, asm

    from gearmod.compliance import fe3d
    from gearmod.compliance.fe3d_mesh import build_block

    E, nu, L, h = 2.06e11, 0.3, 0.1, 0.01
    p, t = build_block(L, h, h, h / 2)
    basis, K = fe3d.assemble(p, t, E, nu)
    mesh = basis.mesh
    assert isinstance(mesh, MeshTet)
    end = mesh.facets_satisfying(lambda x: x[0] > L - 1e-9, boundaries_only=True)
    fb = FacetBasis(mesh, basis.elem, facets=end, intorder=4)

    @LinearForm
    def shear(v, w):
        y = w.x[1]
        return 1.5 / h**2 * (1 - (2 * y / h) ** 2) * v[1]  # unit resultant over the h × h face

    f = asm(shear, fb)
    ty = np.zeros(basis.N)  # unit translation along y: f · ty is the load's resultant
    ty[basis.nodal_dofs[1]] = ty[basis.edge_dofs[1]] = 1.0
    assert float(f @ ty) == pytest.approx(1.0, rel=1e-9)
    D = basis.get_dofs(mesh.facets_satisfying(lambda x: x[0] < 1e-9, boundaries_only=True)).all()
    I = basis.complement_dofs(D)
    U = np.zeros(basis.N)
    U[I] = fe3d.solve_spd(K[I][:, I], f[I][:, None], "superlu")[0][:, 0]
    delta = float(f @ U)
    G = E / (2 * (1 + nu))
    kappa = 10 * (1 + nu) / (12 + 11 * nu)
    ref = L**3 / (3 * E * h**4 / 12) + L / (kappa * G * h * h)
    assert delta == pytest.approx(ref, rel=0.02), f"FE {delta:.4e} vs Timoshenko {ref:.4e} m/N"


def test_solvers_agree_and_betti_holds():
    """The same load/measure functionals give a symmetric response matrix (Betti) with every
    available solver, and the solvers agree. AMG-CG runs to a relative residual 1e-10, so both
    hold to 1e-6 (a solver that stopped early or a wrong functional row breaks them)."""
    from gearmod.compliance import fe3d

    mesh = _box(0.1, 0.01, 10, 2)
    basis, K = fe3d.assemble(mesh.p, mesh.t, 2.06e11, 0.3)
    rng = np.random.default_rng(3)
    pts = np.column_stack([rng.uniform(0.02, 0.1, 5), rng.uniform(-0.005, 0.005, 5),
                           np.full(5, 0.005)])[:, None, :]
    dirs = rng.normal(size=(5, 3))
    dirs /= np.linalg.norm(dirs, axis=1)[:, None]
    F = fe3d.functionals(basis, pts, dirs, np.ones(1))
    D = basis.get_dofs(mesh.facets_satisfying(lambda x: x[0] < 1e-12)).all()
    I = basis.complement_dofs(D)
    B = np.asarray(F[:, I].T.todense())
    methods = ["superlu", "amg"]
    try:
        import sksparse.cholmod  # noqa: F401
        methods.append("cholmod")
    except ImportError:
        pass
    try:
        import pyamg  # noqa: F401
    except ImportError:
        methods.remove("amg")
    comp = np.zeros(basis.N, dtype=np.int64)
    for c in range(3):
        comp[basis.nodal_dofs[c]] = c
        comp[basis.edge_dofs[c]] = c
    nn = fe3d._rigid_modes(basis.doflocs[:, I], comp[I])
    Gs = {}
    for m in methods:
        X, info = fe3d.solve_spd(K[I][:, I], B, m, near_null=nn)
        assert info["solver"] == m
        Gs[m] = B.T @ X
    for m, G in Gs.items():
        assert np.abs(G - G.T).max() <= 1e-6 * np.abs(G).max(), m
        assert np.abs(G - Gs["superlu"]).max() <= 1e-6 * np.abs(G).max(), m
    with pytest.raises(GearmodInputError):
        fe3d.solve_spd(K[I][:, I], B, "lu")


@pytest.fixture(scope="module")
def coarse_segment(tmp_path_factory):
    """Coarse kahraman1997 pinion segment, b = 20 mm, 3 profile × 3 face cells (built once, < 60 s)."""
    from gearmod.compliance import fe3d

    g, eps_a = _pinion()
    st = fe3d.SegmentMeshSettings(**COARSE)
    mp = pytest.MonkeyPatch()
    mp.setenv("GEARMOD_CACHE", str(tmp_path_factory.mktemp("fe3d_cache")))
    try:
        tab = fe3d.influence(g, 0.02, st, contact_ratio=eps_a, n_profile=3, n_face=3, betti_check=True)
        again = fe3d.influence(g, 0.02, st, contact_ratio=eps_a, n_profile=3, n_face=3, betti_check=True,
                               build=False)
        files = sorted(fe3d.cache_dir().glob("fe3d_*.npz"))
    finally:
        mp.undo()
    return g, st, tab, again, files


def test_segment_coefficients_physical(coarse_segment):
    """Signs and ordering that any correct model has: compliances positive, growing from the root
    to the tip (bending lever), at a profile position the loaded cell's response above that of the
    other face cells (decay along the face), and neighbour responses smaller than the loaded tooth's."""
    _, _, tab, _, _ = coarse_segment
    assert tab.T == 2 and tab.self_q.shape == (3, 3, 3, 3) and tab.cross_q.shape == (5, 3, 3, 3, 3)
    diag = np.array([[tab.self_q[a, j, a, j] for j in range(3)] for a in range(3)])
    assert (diag > 0).all()
    assert (np.diff(diag, axis=0) > 0).all(), diag
    for a in range(3):
        for j in range(3):
            assert tab.self_q[a, j, a, j] >= tab.self_q[a, j, a, :].max() * (1 - 1e-12)
    assert np.nanmax(np.abs(tab.cross_q)) < diag.max()
    assert np.isnan(tab.cross_q[tab.T]).all()
    assert tab.meta["n_dofs"] > 0 and tab.meta["solver"] in ("cholmod", "amg", "superlu")


def test_betti_exact_with_work_conjugate_functionals(coarse_segment):
    """Maxwell-Betti on the FE model itself. Load and measurement are the same cell-averaged
    surface functional, so the raw tooth-0 block and the direct pair (load tooth 0 → measure
    tooth 1 against load tooth 1 → measure tooth 0, ``betti_check``) are symmetric to the
    solver's tolerance: SuperLU/CHOLMOD are direct, AMG-CG stops at a relative residual 1e-10,
    hence 1e-8 (measured 1e-15). The depth-measured block (surface load, depth response, the
    version-1 definition) is not work-conjugate and is not symmetric (measured 2.8 %): that was
    the 20 % "reciprocity asymmetry" of the neighbour terms. Reciprocity *through rotational
    invariance* g_k(a→b) = g_{−k}(b→a) is left with the segment's own non-invariance: the mesh is
    finer on tooth 0 than on the others (k = 1: 1.9 %, 0.6 % with equal flank sizes) and the
    cuts (k = 2: 1.1 %, 0.16 % with two buffer teeth); bound 3 %."""
    _, _, tab, _, _ = coarse_segment
    m = tab.meta
    assert m["reciprocity_rel"][0] <= 1e-8 and m["betti_direct_rel"] <= 1e-8, m
    assert m["depth_block_asymmetry_rel"] > 1e4 * m["reciprocity_rel"][0]
    assert m["invariance_rel"] == pytest.approx(m["reciprocity_rel"][1], rel=1e-6)
    assert max(m["reciprocity_rel"][1:]) <= 0.03, m["reciprocity_rel"]
    n = 9
    S = tab.self_q.reshape(n, n)
    assert np.allclose(S, S.T, rtol=0, atol=1e-14 * np.abs(S).max())
    T = tab.T
    for k in range(1, T + 1):
        A = tab.cross_q[T + k].reshape(n, n)
        B = tab.cross_q[T - k].reshape(n, n)
        assert np.allclose(A, B.T, rtol=0, atol=1e-14 * np.abs(A).max())


def test_symmetric_depth_block_keeps_line_load_sums(coarse_segment):
    """The tooth-0 block is the symmetric part of the depth response (not work-conjugate, so not
    symmetric by Betti). Its line-load sums along the face must stay those of an independent
    depth-only solve (one uniform line load per profile position over the whole face, same mesh):
    measured ≤ 0.7 %; bound 1.5 %, the recorded face-block asymmetry (1.3 %) plus rounding —
    symmetrising cannot move a row sum by more than the asymmetry it removes."""
    from gearmod.compliance import fe3d

    g, st, tab, _, _ = coarse_segment
    c_depth = fe3d.depth_line_load_compliance(g, 0.02, st, tab.T, tab.roll_rad, n_face=3)
    bound = max(0.015, 1.01 * tab.meta["depth_face_asymmetry_rel"])
    for a in range(3):
        np.testing.assert_allclose(tab.line_load_compliance(a), c_depth[a], rtol=bound)


def test_cache_round_trip(coarse_segment):
    """The second call reads the npz written by the first (no build allowed), bit for bit; the key
    changes with the mesh settings."""
    from gearmod.compliance import fe3d

    g, st, tab, again, files = coarse_segment
    assert len(files) == 1
    for name in ("roll_rad", "z_edges_m", "depth_m", "self_q", "cross_q"):
        np.testing.assert_array_equal(getattr(tab, name), getattr(again, name))
    assert again.meta == tab.meta
    k1 = fe3d.influence_key(g, 0.02, st, 2, 3, 3, 6, 2, True)
    k2 = fe3d.influence_key(g, 0.02, fe3d.SegmentMeshSettings(**{**COARSE, "h_load": 0.5}), 2, 3, 3, 6, 2, True)
    assert files[0].name == f"fe3d_{k1}.npz" and k1 != k2
    with pytest.raises(FileNotFoundError):
        fe3d.influence(g, 0.021, st, n_profile=3, n_face=3, build=False)


def test_input_errors():
    from gearmod.compliance import fe3d

    g, _ = _pinion()
    st = fe3d.SegmentMeshSettings(**COARSE)
    with pytest.raises(GearmodInputError, match="n_face"):  # Δz < d is accepted (near field: fe3d_pair)
        fe3d.build_influence(g, 0.02, st, n_face=0)
    with pytest.raises(GearmodInputError, match="poisson_ratio"):
        fe3d.lame(2e11, 0.5)
    with pytest.raises(GearmodInputError, match="teeth"):
        fe3d.build_influence(g, 0.02, st, T=30)


@pytest.mark.slow
def test_wide_segment_mid_face_matches_2d_and_end_ratio():
    """b/m = 20 segment (kahraman1997 pinion, b = 60 mm), uniform line load over the face.

    (i) Mid-face compliance within 3 % of the 2-D plane-strain segment with the same section,
    the same in-plane mesh (the 3-D mesh is the 2-D one extruded in layers) and the same BCs
    (issue 17 check; far from the ends of a b/m = 20 face the state is plane strain).
    (ii) face-end / mid-face ratio ≥ 1 (the free end face relaxes the plane-strain constraint)
    and below the 2-D plane-stress / plane-strain ratio (the end cell is at most in plane stress).
    Measured (56 196 DOFs, SuperLU, 44 s): mid / 2-D = 1.005, 1.004, 1.003; end / mid = 1.014,
    1.018, 1.025 against R = 1.054, 1.080, 1.095 (root, middle, tip).
    """
    from gearmod.compliance import fe3d

    g, _ = _pinion()
    st = fe3d.SegmentMeshSettings(h_load=0.5, h_flank=1.0, h_body=2.0, n_layers=10)
    tab = fe3d.build_influence(g, 0.06, st, T=2, n_profile=3, n_face=5)
    c_strain, _ = fe3d.segment_compliance_2d(g, st, 2, tab.roll_rad, plane="strain")
    c_stress, _ = fe3d.segment_compliance_2d(g, st, 2, tab.roll_rad, plane="stress")
    from gearmod.compliance import face_coupling as fc

    for a in range(3):
        c = tab.line_load_compliance(a)
        mid, end = c[2], 0.5 * (c[0] + c[-1])
        assert mid == pytest.approx(c_strain[a], rel=0.03), (a, mid, c_strain[a])
        assert 1.0 <= end / mid <= c_stress[a] / c_strain[a], (a, end / mid, c_stress[a] / c_strain[a])
        # (iii) the face-coupling function (fitted at b/m = 8) on this face's 5 cells of 12 mm:
        # measured 1.4-2.0 % of the largest diagonal; bound 6 % as in the coarse check
        fe = tab.self_q[a, :, a, :]
        pred = mid * fc.coupling_matrix(tab.z_edges_m, g.m, a / 2)
        assert np.abs(fe - pred).max() <= 0.06 * fe.diagonal().max(), a
    # (iv) composition: 3-D segment (local + neighbour terms) + the 2-D body term = the 2-D whole
    # gear, mid face, within the same 3 % (each part counted once; measured 0.996, 0.992, 0.991)
    B, whole, _ = fe3d.body_term_2d(g, tab.roll_rad)
    for a in range(3):
        total = tab.line_load_compliance(a)[2] + B[a]
        assert total == pytest.approx(whole[a], rel=0.03), (a, total / whole[a])


def test_cut_condition_and_one_buffer_tooth(coarse_segment):
    """Cut faces traction-free, one buffer tooth at each cut (issue 17's segment). The measured
    coefficients must not depend on what happens at the cuts: a second buffer tooth, or clamping
    the cut faces instead, changes no coefficient of any measured tooth by more than 1 % of the
    loaded tooth's own-cell compliance (half the issue's 2 % mesh criterion; measured 0.22 %
    and 0.43 %). Relative to themselves the outermost teeth's (k = ±T) coefficients move more
    (12 % and 26 %), but they are 2 % of the own-cell term."""
    from dataclasses import replace

    from gearmod.compliance import fe3d

    g, st, tab, _, _ = coarse_segment
    own = max(tab.self_q[a, 1, a, 1] for a in range(3))
    for alt in (replace(st, n_buffer=2), replace(st, cut="clamped")):
        o = fe3d.build_influence(g, 0.02, alt, T=2, n_profile=3, n_face=3)
        assert np.abs(o.self_q - tab.self_q).max() <= 0.01 * own, alt
        for k in range(-2, 3):
            if k:
                d = np.abs(o.cross_q[2 + k] - tab.cross_q[2 + k]).max()
                assert d <= 0.01 * own, (alt, k, d / own)
    with pytest.raises(GearmodInputError, match="cut"):
        fe3d.SegmentMeshSettings(cut="roller")
    with pytest.raises(GearmodInputError, match="n_buffer"):
        fe3d.SegmentMeshSettings(n_buffer=0)


def test_end_to_mid_ratio_bounded_by_plane_stress(coarse_segment):
    """Uniform line load over the face (b/m = 6.7), coarse segment: the face-end / mid-face
    compliance ratio compared with the 2-D segment's plane-stress / plane-strain ratio R (same
    section, BCs). The free end face can at most relax the section to plane stress, so
    |end/mid − 1| ≤ R − 1 (R = 1.054, 1.079, 1.095 here). Measured 0.998, 0.986, 0.974 root → tip: below 1 —
    the issue's "≥ 1" does not hold at this width (it does at b/m = 20, the slow test below);
    the near field at the depth point loses the load beyond the end (docs/theory.md)."""
    from gearmod.compliance import fe3d

    g, st, tab, _, _ = coarse_segment
    c_strain, _ = fe3d.segment_compliance_2d(g, st, tab.T, tab.roll_rad, plane="strain")
    c_stress, _ = fe3d.segment_compliance_2d(g, st, tab.T, tab.roll_rad, plane="stress")
    for a in range(3):
        c = tab.line_load_compliance(a)
        ratio = 0.5 * (c[0] + c[-1]) / c[1]
        R = c_stress[a] / c_strain[a]
        assert R > 1.0
        assert abs(ratio - 1.0) <= R - 1.0, (a, ratio, R)


@pytest.mark.slow
def test_mesh_convergence_k0():
    """Mesh convergence of k0 (the tooth's stiffness per unit face width under a uniform line load,
    mid-face, at the root, middle and tip of the roll grid): the coarse sizes divided by 1.5
    (44 499 P2 DOFs) against 2 (73 542 DOFs, AMG-CG) agree within the issue's 2 % (measured
    ≤ 0.76 %; refine 1 → 1.5: ≤ 0.64 %; studies/benchmarks/bench_fe3d.py --convergence).
    ≈ 2–3.5 min on the reference machine (205 s under a load average of 4–5)."""
    from gearmod.compliance import fe3d

    g, _ = _pinion()
    eps = fe3d.roll_grid(g, 3)
    k0 = []
    for r in (1.5, 2.0):
        st = fe3d.SegmentMeshSettings(**{**COARSE, "n_layers": round(4 * r), "refine": r})
        c = fe3d.depth_line_load_compliance(g, B_COARSE, st, 2, eps, n_face=3)
        k0.append(1.0 / c[:, 1])
    assert np.abs(k0[1] / k0[0] - 1).max() <= 0.02, k0


def test_face_coupling_predicts_3d_cells(coarse_segment):
    """The shipped face-coupling function (gearmod.compliance.face_coupling, fitted on a b/m = 8
    segment with 16 layers and a narrow load) predicts the face block of the coarse segment
    (b/m = 6.7, 4 layers, 3 cells of 6.7 mm: another width, mesh and load size): self_q[a, j, a, l]
    ≈ c(ε_a) A_lj with c the mid-face line-load compliance. Measured within 1.3 %, 2.5 %, 4.6 % of
    the largest diagonal (root, middle, tip); bound 6 %: the fit's own largest residual (5.7 %,
    data file) — the error is largest in the end cells, where the reflected kernel makes a uniform
    load's end deflection equal the mid-face one and the FE has 0.95–1.0. Uncoupled slices
    (A = diag(1/L)) miss by 69–76 %."""
    from gearmod.compliance import face_coupling as fc

    g, _, tab, _, _ = coarse_segment
    for a in range(3):
        c = tab.line_load_compliance(a)[1]
        fe = tab.self_q[a, :, a, :]
        scale = fe.diagonal().max()
        pred = c * fc.coupling_matrix(tab.z_edges_m, g.m, a / 2)
        assert np.abs(fe - pred).max() <= 0.06 * scale, (a, np.abs(fe - pred).max() / scale)
        unc = c * np.diag(1.0 / np.diff(tab.z_edges_m))
        assert np.abs(fe - unc).max() >= 0.5 * scale


def test_body_term_counts_once():
    """Body term B(ε) = 2-D whole gear − 2-D rim-clamped segment (same element sizes, same load and
    measurement; docs/theory.md). Physical: 0 < B < whole, its share falling from the root to the tip
    (the tooth's own bending grows; previous session: 74 % → 25 %). Not double counted: the split
    must not depend on where the segment is cut — a second buffer tooth on the 2-D segment moves B
    by ≤ 1 % of the whole gear's compliance (measured 0.31, 0.22, 0.08 %). B/whole = 0.74, 0.56, 0.25."""
    from gearmod.compliance import fe3d
    from gearmod.compliance.fe_mesh import FEMeshSettings

    g, _ = _pinion()
    eps = fe3d.roll_grid(g, 3)
    B, whole, seg = fe3d.body_term_2d(g, eps)
    assert (B > 0).all() and (B < whole).all() and (np.diff(B / whole) < 0).all(), B / whole
    fs = FEMeshSettings()
    st2 = fe3d.SegmentMeshSettings(h_load=fs.h_load, h_flank=fs.h_flank, h_body=fs.h_body, rim=3.0, n_buffer=2)
    seg2, _ = fe3d.segment_compliance_2d(g, st2, 2, eps)
    assert np.abs((whole - seg2) - B).max() <= 0.01 * whole.min(), np.abs(seg2 - seg) / whole


def test_beta0_segment_matches_shipped_fixture(tmp_path, monkeypatch):
    """β = 0 gives today's segment: a fresh coarse build with the fixture's inputs (studies/fe3d_fixture.py:
    the grid of --stiffness fe3d, 9 profile × 3 face cells; hence the same cache key) against the table
    shipped in tests/data/fe3d/. Same mesh ⇒ equal to the solver's precision (direct solvers, bound 1e-9
    relative; measured bit-identical). gmsh versions may mesh differently (the fixture records its node and
    element counts): then the comparison is skipped with the reason, since a different mesh moves the
    coarse coefficients by its discretisation error (≈ 1 %, tests/validation/test_fe3d.py::
    test_mesh_convergence_k0), not a defect."""
    import importlib.util

    from gearmod.compliance import fe3d

    spec = importlib.util.spec_from_file_location("fe3d_fixture", Path(__file__).resolve().parents[2] / "studies"
                                                  / "fe3d_fixture.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path))
    g, st, eps_a = mod.fixture_inputs()
    tab = fe3d.influence(g, mod.FACE_WIDTH_M, st, contact_ratio=eps_a, **mod.GRID)
    path = Path(__file__).resolve().parents[1] / "data" / "fe3d" / f"fe3d_{mod.fixture_key()}.npz"
    assert path.exists(), "regenerate the fixture: PYTHONPATH=. nice -n 15 python studies/fe3d_fixture.py"
    ref = fe3d.load_influence(path)
    if (ref.meta["n_nodes"], ref.meta["n_tets"]) != (tab.meta["n_nodes"], tab.meta["n_tets"]):
        pytest.skip(f"this gmsh meshes the coarse segment differently ({tab.meta['n_tets']} tetrahedra, "
                    f"fixture {ref.meta['n_tets']})")
    for name in ("roll_rad", "z_edges_m", "depth_m"):
        np.testing.assert_array_equal(getattr(tab, name), getattr(ref, name))
    scale = np.abs(ref.self_q).max()
    np.testing.assert_allclose(tab.self_q, ref.self_q, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(tab.cross_q, ref.cross_q, rtol=0, atol=1e-9 * scale)
    assert tab.meta["twist_rad_per_m"] == 0.0
