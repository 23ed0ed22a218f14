"""The fe3d coupled solve over the flank grid (gearmod.compliance.fe3d_pair) on the shipped coarse
3-D table (tests/data/fe3d: the kahraman1997 pinion; the pair is 50:50 with identical gears, so the
same table serves the gear) and its 2-D body/rim table (``fe3dbody_*.npz``, written by
fe3d_pair.body_table into the cache). No meshing."""

from __future__ import annotations

import dataclasses
import importlib.util
import shutil
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = ROOT / "tests" / "data" / "fe3d"
M = 16
setup_cache = [None]


def _fixture():
    spec = importlib.util.spec_from_file_location("fe3d_fixture", ROOT / "studies" / "fe3d_fixture.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def setup(tmp_path_factory):
    from gearmod.compliance import fe3d
    from gearmod.contact import ContactModel, ContactSettings

    mod = _fixture()
    cache = tmp_path_factory.mktemp("fe3d") / "cache"
    shutil.copytree(DATA, cache)
    mp = pytest.MonkeyPatch()
    mp.setenv("GEARMOD_CACHE", str(cache))
    g, st, eps_a = mod.fixture_inputs()
    tab = fe3d.influence(g, mod.FACE_WIDTH_M, st, contact_ratio=eps_a, build=False, **mod.GRID)
    mp.undo()
    setup_cache[0] = cache
    S = tab.self_q.shape[1]
    model = ContactModel("kahraman1997", ContactSettings(slices=S, samples=M))
    assert model.pair.pinion.teeth == model.pair.gear.teeth  # one table for both gears
    return g, tab, model


def test_matrix_symmetric_positive_and_face_switch(setup):
    """Reciprocity: the assembled (J·S)² matrix is symmetric (exactly: symmetrised; the tables' own
    Betti asymmetry is checked in test_fe3d_fixture.py) and positive definite at every position; the
    face-coupling switch zeroes exactly the entries between different face cells."""
    from gearmod._lsa_twin import BIG_HALF
    from gearmod.compliance import fe3d_pair as fp

    _, tab, model = setup
    mesh, _ = fp.fe3d_model_inputs(model, M)
    S = tab.self_q.shape[1]
    for k in range(M):
        vs = np.flatnonzero(mesh.gap0[k] < BIG_HALF)
        C = fp.pair_matrix_3d(tab, tab, mesh.roll1[k, vs], mesh.roll2[k, vs])
        assert np.array_equal(C, C.T)
        assert np.linalg.eigvalsh(C).min() > 0
        C0 = fp.pair_matrix_3d(tab, tab, mesh.roll1[k, vs], mesh.roll2[k, vs], face_coupling=False)
        same = np.equal.outer(np.tile(np.arange(S), vs.size), np.tile(np.arange(S), vs.size))
        assert (C0[~same] == 0).all() and np.array_equal(C0[same], C[same])
        # along-face coupling is significant (so the switch is a real test): > 10 % of the diagonal
        assert np.abs(C[~same]).max() > 0.1 * np.diag(C).min()


@pytest.mark.parametrize("backend", ["numpy", "cython"])
def test_face_coupling_off_equals_the_kernels_independent_slices(setup, backend):
    """With the along-face coupling off and the same slot block in every slice, the flattened (J·S)
    solve equals the kernel's coupled solver with its slices solved side by side (they share only
    δ), position by position, to 1e-9 relative (both exact active-set solves of the same LCP; the
    residual is the Hertz fixed-point iteration's stopping rule, taken from the same twin code)."""
    from gearmod._lsa_twin import BIG_HALF, _separations
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.compliance.fe import with_coupling
    from gearmod.engine import run_positions

    _, tab, model = setup
    mesh, hertz_A = fp.fe3d_model_inputs(model, M)
    S = tab.self_q.shape[1]
    J = mesh.gap0.shape[1]
    Ls = model.geo.contact_width_m / S
    Cslot = np.zeros((M, J, J))
    lam0 = mesh.lam0.copy()
    blocks = []
    for k in range(M):
        vs = np.flatnonzero(mesh.gap0[k] < BIG_HALF)
        C0 = fp.pair_matrix_3d(tab, tab, mesh.roll1[k, vs], mesh.roll2[k, vs], face_coupling=False)
        B = C0.reshape(vs.size, S, vs.size, S)[:, S // 2, :, S // 2]  # the centre cell's slot block
        blocks.append((vs, B))
        Cslot[k][np.ix_(vs, vs)] = B * Ls
        lam0[k, vs] = np.diag(B) + hertz_A[k, vs]
    kmesh = with_coupling(dataclasses.replace(mesh, lam0=lam0, windup_m_per_N=0.0), Cslot)
    row, kinds = model.rows_of(None)
    W = model.load_N()
    ref = run_positions(kmesh, row[0], kinds, model.kernel_args, W, backend=backend)["ste_m"]
    for k, (vs, B) in enumerate(blocks):
        e3, _ = _separations(mesh, np.array([k]), row, kinds, model.kernel_args)
        F, d, ok = fp.solve_position(np.kron(B, np.eye(S)), e3[0][vs], hertz_A[k, vs], float(mesh.kappa), W)
        assert ok
        assert d == pytest.approx(ref[k], rel=1e-9)
        assert F.sum() == pytest.approx(W, rel=1e-12)


def test_lead_crowning_acts_as_separation(setup):
    """Lead crowning (a separation growing towards the face ends) moves load to the centre cell and
    raises the STE at every position by less than its own amount at the ends."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.spec_types import GearModifications, Modifications

    _, tab, model = setup
    mods = Modifications(pinion=GearModifications(crowning_m=10e-6), gear=GearModifications())
    ste0, F0, W, _ = fp.ste_fe3d(model, tab, tab, None, M)
    ste1, F1, _, _ = fp.ste_fe3d(model, tab, tab, mods, M)
    S = F0.shape[2]
    share0 = F0.sum(axis=(0, 1)) / F0.sum()
    share1 = F1.sum(axis=(0, 1)) / F1.sum()
    assert share0[S // 2] == pytest.approx(1.0 / S, rel=0.05)  # aligned, unmodified: nearly uniform
    assert share1[S // 2] > share0[S // 2] + 0.02
    assert np.all(ste1 > ste0) and np.all(ste1 - ste0 < 10e-6)
    # crowning is even in z; the coarse table is mirror-symmetric in z only up to its mesh
    # (measured 0.2 % between the end cells' shares): 1 %
    assert share1[0] == pytest.approx(share1[-1], rel=0.01)


def test_k0_within_band_of_the_2d_fe(setup):
    """Aligned unmodified spur pair: k0 = W/mean STE of the fe3d solve (with the 2-D body term)
    within −6 %..+2 % of the 2-D FE ('fe') result on the same positions. Band: the 3-D segment
    with free face ends lies between plane strain (the 2-D FE here) and plane stress, which issue 17
    measured as k0 −4 % for the 2-D FE; plus 2 % for the coarse 3-D mesh (issue 17's convergence
    target, both directions). Measured −0.6 % (fe3d 251.0, fe 252.5, analytical 250.3 MN/m; the fixture's
    9 profile positions; with the earlier 3: −2.4 %, fe3d 246.5)."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel, ContactSettings

    g, tab, model = setup
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("GEARMOD_CACHE", str(setup_cache[0]))
        bt = fp.body_table(g, tab, build=False)
    assert (bt.self_q > 0).all()
    ste, _, W, ok = fp.ste_fe3d(model, tab, tab, None, M, body=(bt, bt))
    assert ok
    fe = ContactModel("kahraman1997", ContactSettings(slices=tab.self_q.shape[1], samples=M, stiffness="fe"))
    ste_fe = fe.analyze(None).ste_m
    ratio = ste_fe.mean() / ste.mean()
    assert 0.94 <= ratio <= 1.02, ratio


def test_helical_and_slice_mismatch_refused(setup):
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.errors import GearmodInputError

    _, tab, model = setup
    with pytest.raises(GearmodInputError, match="--stiffness"):
        fp.ste_fe3d(ContactModel("kahraman1997", ContactSettings(slices=5, samples=M)), tab, tab)
    helical = [c for c in ("helical28x45",) if _case_exists(c)]
    if helical:
        with pytest.raises(GearmodInputError, match="--stiffness"):
            fp.ste_fe3d(ContactModel(helical[0], ContactSettings(slices=3, samples=M)), tab, tab)


def _case_exists(name):
    from gearmod.spec import load_case

    try:
        load_case(name)
        return True
    except Exception:
        return False


def test_cli_analyze_fe3d_from_the_cache(setup, tmp_path, monkeypatch):
    """`gearmod analyze --stiffness fe3d --json` on the shipped tables (no meshing): exit 0, the
    settings reported, k0 the same as the module-level solve's band check (within 1 % of W/mean STE
    of test_k0_within_band_of_the_2d_fe's model: converged vs 16 samples)."""
    import json
    import subprocess
    import sys

    monkeypatch.setenv("GEARMOD_CACHE", str(setup_cache[0]))
    monkeypatch.setenv("PYTHONPATH", str(ROOT))
    r = subprocess.run([sys.executable, "-m", "gearmod", "analyze", "kahraman1997", "--stiffness", "fe3d",
                        "--slices", "3", "--samples", "16", "--json"], capture_output=True, text=True, cwd=tmp_path,
                       timeout=120)
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["stiffness_model"] == "fe3d" and d["slices"] == 3
    assert 240e6 < d["k0_N_per_m"] < 256e6  # fe3d 252.9 N/um measured (3 profile positions: 248.3); the band above


def test_missing_table_without_gmsh_is_refused_naming_stiffness(tmp_path, monkeypatch):
    """An empty cache and no gmsh: the error names --stiffness and the fe extra (not an ImportError)."""
    import sys

    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.errors import GearmodInputError

    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path))
    monkeypatch.setitem(sys.modules, "gmsh", None)
    model = ContactModel("kahraman1997", ContactSettings(slices=3, samples=M, stiffness="fe3d"))
    with pytest.raises(GearmodInputError, match="--stiffness") as ei:
        model.analyze(None)
    assert "fe extra" in str(ei.value)


def test_twin_full_path_equals_the_module_solve_and_its_batch(setup, monkeypatch):
    """The kernel's full-matrix solver (SOLVER_FULL) and its twin (_lsa_twin._solve_full_one), via --stiffness
    fe3d mesh data, equal the module-level solve (fe3d_pair.ste_fe3d: its own assembly loop and Hertz
    iteration) position by position, and the batch evaluation (warm-started positions) gives the same
    sampled PPTE, to 1e-9 relative (the Hertz stop rule's tolerance; both exact active-set LCP solves)."""
    from gearmod.compliance import fe3d_pair as fp
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.engine import run_positions

    g, tab, _ = setup
    monkeypatch.setenv("GEARMOD_CACHE", str(setup_cache[0]))
    model = ContactModel("kahraman1997", ContactSettings(slices=3, samples=M, stiffness="fe3d"))
    md = fp.fe3d_mesh_data(model, M)
    assert md.C_full.shape[1:] == (md.gap0.shape[1] * 3,) * 2
    row, kinds = model.rows_of(None)
    W = model.load_N()
    det = run_positions(md, row[0], kinds, model.kernel_args, W, backend="cython")  # the kernel's full solver
    twin = run_positions(md, row[0], kinds, model.kernel_args, W, backend="numpy")
    for k in det:  # the compiled full-matrix solver = its twin (rounding only: 1e-9, as test_full_solver.py)
        np.testing.assert_allclose(det[k], twin[k], rtol=1e-9, atol=1e-9 * np.nanmax(np.abs(twin[k])), err_msg=k)
    bt = fp.body_table(g, tab, build=False)
    ste, _, _, ok = fp.ste_fe3d(model, tab, tab, None, M, body=(bt, bt))
    assert ok and (det["status"] == 0).all()
    np.testing.assert_allclose(det["ste_m"], ste, rtol=1e-9, atol=0)
    b = model.evaluate_rows(row, kinds)
    assert b.ppte_m[0] == pytest.approx(np.ptp(ste), rel=1e-9)
    bt_ = model.evaluate_rows(row, kinds, backend="numpy")
    assert b.ppte_m[0] == pytest.approx(bt_.ppte_m[0], rel=1e-9)


def test_kernel_full_solver_equals_twin_on_random_designs(setup, monkeypatch):
    """--stiffness fe3d mesh data (neighbour-tooth coupling: the general path of the kernel's full
    solver, the free set as one system) on seeded random designs (tip/root reliefs, crowning), sampled:
    every batch output of the compiled solver equals the twin's to 1e-9 relative (rounding only)."""
    from gearmod.contact import ContactModel, ContactSettings
    from gearmod.design_batch import DesignBatch

    monkeypatch.setenv("GEARMOD_CACHE", str(setup_cache[0]))
    model = ContactModel("kahraman1997", ContactSettings(slices=3, samples=M, stiffness="fe3d"))
    row, kinds = model.rows_of(None)
    rng = np.random.default_rng(21)
    n = 4
    b = DesignBatch.of(np.repeat(row, n, axis=0), kinds)
    for v, g in ((b.pinion, model.geo.pinion), (b.gear, model.geo.gear_)):
        v.tip_start_roll_rad = rng.uniform(g.roll_form_rad + 0.6 * (g.roll_tip_rad - g.roll_form_rad),
                                           g.roll_tip_rad, n)
        v.tip_mag_m = rng.uniform(0.0, 30e-6, n)
        v.crowning_m = rng.uniform(0.0, 15e-6, n)
    a = model.evaluate_rows(b)
    t = model.evaluate_rows(b, backend="numpy")
    assert (a.status == 0).all() and (t.status == 0).all()
    for f in ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
              "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction"):
        x, y = np.asarray(getattr(a, f)), np.asarray(getattr(t, f))
        assert np.abs(x - y).max() <= 1e-9 * np.abs(y).max(), f
    assert np.ptp(a.ppte_m) > 0  # the designs differ
