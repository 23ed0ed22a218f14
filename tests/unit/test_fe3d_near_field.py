"""The half-space near field of short face cells (gearmod.compliance.near_field) and its use by
``--stiffness fe3d`` (gearmod.compliance.fe3d_pair: added to a slot's cells when Δz < d, the tables'
largest reference depth; issue 17 item 2). Analytic properties against scipy's quadrature, the policy on
the shipped fixture (tests/data/fe3d: Δz = 6.7 mm ≥ d, so nothing changes), and one coarse table at
Δz < d (gmsh; ≈ 10 s)."""

from __future__ import annotations

import importlib.util
import math
import shutil
from pathlib import Path

import numpy as np
import pytest

from gearmod.compliance import near_field as nfm
from gearmod.errors import GearmodInputError

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "fe3d"
E, NU = 206e9, 0.3
C = (1.0 + NU) / (2.0 * math.pi * E)


def _kernel(x, d):
    """The approach (surface minus depth d below the line) at offset x of a unit point load on the line,
    from the standard point-load solution u_z = P(1+ν)/(2πE)[2(1−ν)/R + z²/R³] (near_field docstring)."""
    R = math.hypot(x, d)
    return C * (2.0 * (1.0 - NU) * (1.0 / abs(x) - 1.0 / R) - d * d / R**3)


@pytest.mark.parametrize("L,d,m", [(1.5e-3, 4e-3, 1), (1.5e-3, 4e-3, 2), (1.5e-3, 4e-3, -3), (9e-3, 4e-3, 1),
                                   (0.3e-3, 2e-3, 5)])
def test_pair_term_equals_scipy_dblquad(L, d, m):
    """The closed form of the cell-averaged approach between two cells equals scipy's adaptive double
    quadrature of the point-load kernel to 1e-8 relative (measured ≤ 1e-12; adjacent cells, m = ±1,
    carry the integrable log singularity at the shared edge)."""
    from scipy import integrate

    v = integrate.dblquad(lambda t, s: _kernel(s - t, d), m * L, (m + 1) * L, 0.0, L, epsabs=0.0, epsrel=1e-12)[0]
    assert nfm.pair_approach(m, L, d, E, NU) == pytest.approx(v / (L * L), rel=1e-8)


@pytest.mark.filterwarnings("ignore::scipy.integrate.IntegrationWarning")  # quadpack's own roundoff notice
@pytest.mark.parametrize("L,d", [(1.5e-3, 4e-3), (9e-3, 4e-3), (0.3e-3, 2e-3)])
def test_outside_term_equals_scipy_dblquad(L, d):
    """The part of the infinite line beyond one edge, averaged over the cell: the closed form (with the
    limit G'(∞) = 2(1−ν) ln(d/2) − 1) against dblquad over [L, 2L] (log-singular corner) plus [2L, ∞)
    to 1e-8 relative (measured ≤ 2e-14)."""
    from scipy import integrate

    def f(t, s):
        return _kernel(s - t, d)

    v = (integrate.dblquad(f, 0.0, L, L, 2 * L, epsabs=0.0, epsrel=1e-13)[0]
         + integrate.dblquad(f, 0.0, L, 2 * L, np.inf, epsabs=0.0, epsrel=1e-13)[0])
    assert nfm.outside_approach(L, d, E, NU) == pytest.approx(v / (L * L), rel=1e-8)


def test_uniform_load_on_a_long_line_is_unchanged_and_the_correction_vanishes_for_long_cells():
    """Row sum of N of the middle cell of a long line vanishes with the line's length: 3.4e-6 of its
    diagonal with 500 cells each side (measured; bound 1e-5), falling as 1/n² (the far field of the
    approach kernel, −ν d²/x³, summed beyond the ends; 16× less at 4 times the cells, measured): a
    uniform load keeps the FE's value. The correction vanishes against the Weber term (∝ 1/L) as L/d grows:
    N_ii L → 0 (measured: N_ii L at L = 100 d is 0.8 % of its value at L = d). Signs: the own cell's approach
    is reduced (N_ii < 0), the adjacent cells' added (N_ij > 0; farther cells are slightly negative: the
    point-load solution's depth point moves more than the surface beyond x ≈ 1.3 d at ν = 0.3)."""
    d = 4e-3
    rel = []
    for n in (251, 1001):
        N = nfm.near_field_matrix(1.5e-3, np.full(n, d), E, NU)
        rel.append(abs(N[n // 2].sum() / N[n // 2, n // 2]))
    assert rel[1] < 1e-5 and rel[1] < rel[0] / 10  # the tail beyond the line's ends, ∝ 1/n²
    NL = []
    for L in (4e-3, 4e-2, 4e-1):
        N = nfm.near_field_matrix(L, np.full(5, d), E, NU)
        assert N[2, 2] < 0 and (N[2, [1, 3]] > 0).all()
        assert np.array_equal(N, N.T)
        NL.append(abs(N[2, 2]) * L)
    assert NL[2] < NL[1] < NL[0] and NL[2] < 0.01 * NL[0]


def test_face_ends_and_one_cell():
    """``mirror`` (default) subtracts only the outside part of the sides where the face continues: one
    cell gets no correction (S = 1 unchanged), every row of a long face sums to ≈ 0 (end rows included).
    ``half_space`` subtracts both sides everywhere: its end rows sum to −(one outside part)."""
    d, L = 4e-3, 1e-3
    assert np.array_equal(nfm.near_field_matrix(L, [d], E, NU), np.zeros((1, 1)))
    Nm = nfm.near_field_matrix(L, np.full(400, d), E, NU)
    Nh = nfm.near_field_matrix(L, np.full(400, d), E, NU, ends="half_space")
    out = nfm.outside_approach(L, d, E, NU)
    assert abs(Nm[0].sum()) < 1e-4 * out and abs(Nm[200].sum()) < 1e-4 * out
    assert Nh[0].sum() == pytest.approx(-out, rel=1e-3)
    np.testing.assert_array_equal(Nm[1:-1, 1:-1], Nh[1:-1, 1:-1])
    with pytest.raises(GearmodInputError, match="ends"):
        nfm.near_field_matrix(L, [d, d], E, NU, ends="free")
    with pytest.raises(GearmodInputError, match="depth"):
        nfm.near_field_matrix(L, [d, -d], E, NU)


def test_depth_varies_along_a_helical_line():
    """Cells at different depths take the mean depth off the diagonal (symmetric) and their own on it."""
    d = np.array([3e-3, 3.5e-3, 4e-3])
    N = nfm.near_field_matrix(1e-3, d, E, NU)
    assert np.array_equal(N, N.T)
    assert N[0, 2] == nfm.pair_approach(2, 1e-3, 3.5e-3, E, NU)
    assert N[1, 1] == -2 * nfm.outside_approach(1e-3, 3.5e-3, E, NU)


# --------------------------------------------------------------------------- fe3d_pair policy (shipped fixture)
def _fixture():
    spec = importlib.util.spec_from_file_location("fe3d_fixture", ROOT / "studies" / "fe3d_fixture.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture()
def fixture_model(tmp_path, monkeypatch):
    from gearmod.contact import ContactModel, ContactSettings

    cache = tmp_path / "cache"
    shutil.copytree(DATA, cache)
    monkeypatch.setenv("GEARMOD_CACHE", str(cache))
    mod = _fixture()
    S = mod.GRID["n_face"]
    return ContactModel("kahraman1997", ContactSettings(slices=S, samples=16, stiffness="fe3d")), S


def test_at_or_above_the_depth_nothing_changes(fixture_model, monkeypatch):
    """The fixture's cells (Δz = 20/3 mm ≥ d) take no correction: the full spring matrices are those of
    the mode ``off`` bit for bit and the correction is never evaluated (near_field_part replaced by a
    raising stub); with ``always`` the same matrices move (so the comparison can fail), symmetric, and only
    within each slot (springs of the same contact line)."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel

    model, S = fixture_model
    assert not fp.near_field_applies(model.geo, S)
    with fp.near_field_options(mode="off"):
        off = fp.fe3d_mesh_data(ContactModel(model.pair, model.settings), 16).C_full

    def boom(*a, **k):
        raise AssertionError("near field evaluated at Δz ≥ d")

    with monkeypatch.context() as mp:
        mp.setattr(fp, "near_field_part", boom)
        default = fp.fe3d_mesh_data(ContactModel(model.pair, model.settings), 16).C_full
    assert np.array_equal(default, off)
    with fp.near_field_options(mode="always"):
        always = fp.fe3d_mesh_data(ContactModel(model.pair, model.settings), 16).C_full
    assert fp.NEAR_FIELD["mode"] == "below_depth"  # restored
    D = always - off
    assert np.abs(D).max() > 0 and np.allclose(D, D.transpose(0, 2, 1), rtol=0, atol=1e-12 * np.abs(D).max())
    J = D.shape[1] // S
    slot = np.repeat(np.arange(J), S)
    assert (D[:, slot[:, None] != slot[None, :]] == 0).all()
    # at Δz = 2 d the correction is small against the diagonal (the tables' depth term plus Hertz)
    assert np.abs(D).max() < 0.05 * np.abs(np.diagonal(off, axis1=1, axis2=2)).max()


def test_bad_options_are_refused():
    from gearmod.compliance import fe3d_pair as fp

    with pytest.raises(GearmodInputError, match="near_field"):
        fp.near_field_options(mode="sometimes")
    with pytest.raises(GearmodInputError, match="near_field"):
        fp.near_field_options(ends="free")
    with pytest.raises(GearmodInputError, match="near_field"):
        fp.near_field_options(depth=1.0)


def test_coarse_table_below_the_depth_gives_finite_symmetric_pair_matrices(tmp_path, monkeypatch):
    """build_influence accepts Δz < d (the old refusal is gone): the coarse segment (b = 20 mm) with 8 face
    cells (Δz = 2.5 mm < d ≈ 3.2 mm) and 3 profile positions; the pair matrix with the near field of the
    kahraman1997 pair's slots (and its Hertz diagonal) is finite, symmetric and positive definite."""
    pytest.importorskip("gmsh")
    pytest.importorskip("skfem")
    from gearmod._lsa_twin import BIG_HALF
    from gearmod.compliance import fe3d
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel, ContactSettings

    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))
    mod = _fixture()
    g, st, _ = mod.fixture_inputs()
    tab = fe3d.build_influence(g, 0.02, st, n_profile=3, n_face=8, solver="superlu")
    assert tab.dz_m < tab.depth_m.max()
    assert np.isfinite(tab.self_q).all()
    model = ContactModel("kahraman1997", ContactSettings(slices=8, samples=16))
    mesh, hertz_A = fp.fe3d_model_inputs(model, 16)
    assert fp.near_field_applies(model.geo, 8)
    for k in (0, 5):
        vs = np.flatnonzero(mesh.gap0[k] < BIG_HALF)
        C = fp.pair_matrix_3d(tab, tab, mesh.roll1[k, vs], mesh.roll2[k, vs])
        N = fp.near_field_part(model.geo, tab, tab, mesh.roll1[k, vs], mesh.roll2[k, vs], phased=False)
        Ct = C + N + np.diag(np.repeat(hertz_A[k, vs], 8))
        assert np.isfinite(Ct).all() and np.array_equal(N, N.T)
        assert np.linalg.eigvalsh(Ct).min() > 0


def test_inside_walks_a_point_at_an_end_face_along_the_transverse_normal():
    """fe._inside: a point just outside a flank and within a few µm of an end face, whose inward normal has
    an axial component pointing out of the end (a helical flank at short face cells), is placed by the
    second walk along the normal's transverse part; a point the first walk places moves exactly as before
    (one step of 5 µm along the full normal), and one outside in every direction is still refused."""
    pytest.importorskip("skfem")
    from skfem import MeshTet

    from gearmod.compliance.fe import FEPointOutside, _inside

    mesh = MeshTet.init_tensor(*(np.linspace(0.0, 1e-2, 5),) * 3)
    n = np.array([-1.0, 0.0, -0.5]) / math.sqrt(1.25)
    pts = np.array([[1e-2 + 1e-6, 5e-3, 1e-7], [1e-2 + 1e-6, 5e-3, 5e-3]])
    out = _inside(mesh, pts, np.array([n, n]))
    assert out[0, 2] == 1e-7 and out[0, 0] < 1e-2 and out[0, 1] == 5e-3  # walked along (−1, 0, 0)
    np.testing.assert_array_equal(out[1], pts[1] + 5e-6 * n)
    mesh.element_finder()(*out.T)  # both inside now
    with pytest.raises(FEPointOutside):
        _inside(mesh, np.array([[2e-2, 5e-3, -1e-3]]), np.array([[1.0, 0.0, 0.0]]))


def test_module_solve_and_kernel_path_add_the_same_correction(fixture_model):
    """With the correction on (``always`` on the fixture's cells), the module-level solve (fe3d_pair.ste_fe3d,
    its own assembly) and the kernel's full-matrix path (fe3d_mesh_data → run_positions) give the same STE to
    1e-9 relative (the Hertz stop rule's tolerance, as test_fe3d_pair.py), and it differs from the STE without
    the correction (so both paths carry it)."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel
    from gearmod.engine import run_positions

    model, _ = fixture_model
    t1, t2 = fp.fe3d_tables(model, build=False)
    body = fp._body_tables(model, t1, t2)
    row, kinds = model.rows_of(None)
    W = model.load_N()
    ste0, _, _, _ = fp.ste_fe3d(model, t1, t2, None, 16, body=body)
    with fp.near_field_options(mode="always"):
        m = ContactModel(model.pair, model.settings)
        det = run_positions(fp.fe3d_mesh_data(m, 16), row[0], kinds, m.kernel_args, W, backend="numpy")
        ste, _, _, ok = fp.ste_fe3d(m, t1, t2, None, 16, body=body)
    assert ok and (det["status"] == 0).all()
    np.testing.assert_allclose(det["ste_m"], ste, rtol=1e-9, atol=0)
    assert np.abs(ste - ste0).max() > 1e-6 * np.abs(ste0).max()
