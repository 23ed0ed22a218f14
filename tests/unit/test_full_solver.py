"""The compiled full-matrix solver (SOLVER_FULL, cython_ext/_full_solver.pxi) of mesh data with a
dense spring matrix ``C_full`` (``--face-coupling elastic``, ``--stiffness fe3d``): parity with its
NumPy twin (gearmod._lsa_twin._solve_full_one) on seeded random designs, identical results for any
thread count, the allocation-failure path and the refusals. The fe3d mesh data are checked in
tests/unit/test_fe3d_pair.py (they need the shipped 3-D table)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gearmod import _lsa_twin as tw
from gearmod._ext import lsa_kernel as cy  # a missing extension fails (build: python setup.py build_ext --inplace)
from gearmod.contact import CONVERGED_COARSE, CONVERGED_FINE, ContactModel, ContactSettings
from gearmod.design_batch import DesignBatch
from gearmod.spec import load_case
from gearmod.status import STATUS_ALLOC, STATUS_NONFINITE

# twin and kernel run the same arithmetic; differences are rounding only (docs/architecture.md#kernel-and-twin)
PARITY = 1e-9


@pytest.fixture(autouse=True)
def _no_home_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))


def _model(case, samples, *, fma_um=0.0, slices=10):
    pair = dataclasses.replace(load_case(case), misalignment_m=fma_um * 1e-6)
    return ContactModel(pair, ContactSettings(samples=samples, slices=slices, face_coupling="elastic"))


def random_rows(model: ContactModel, n: int, seed: int):
    """Seeded random designs: tip/root reliefs 0–40 µm from random starts, crowning 0–20 µm, an end
    relief and a helix slope on the pinion (so that the load varies along the face)."""
    rng = np.random.default_rng(seed)
    row, kinds = model.rows_of(None)
    b = DesignBatch.of(np.repeat(row, n, axis=0), kinds)
    for v, g in ((b.pinion, model.geo.pinion), (b.gear, model.geo.gear_)):
        v.tip_start_roll_rad = rng.uniform(g.roll_form_rad + 0.5 * (g.roll_tip_rad - g.roll_form_rad),
                                           g.roll_tip_rad, n)
        v.tip_mag_m = rng.uniform(0.0, 40e-6, n)
        v.root_start_roll_rad = rng.uniform(g.roll_form_rad, 0.5 * (g.roll_form_rad + g.roll_tip_rad), n)
        v.root_end_roll_rad = np.full(n, g.roll_form_rad)
        v.root_mag_m = rng.uniform(0.0, 40e-6, n)
        v.crowning_m = rng.uniform(0.0, 20e-6, n)
    face = model.geo.pinion.gear.face_width_m
    b.pinion.end_I_mag_m = rng.uniform(0.0, 10e-6, n)
    b.pinion.end_I_len_m = rng.uniform(0.05, 0.3, n) * face
    b.pinion.helix_slope_m = rng.uniform(-6e-6, 6e-6, n)
    return b.rows, b.kinds


def _close(a, b, what):
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, what
    assert np.array_equal(np.isnan(a), np.isnan(b)), f"{what}: NaN pattern"
    scale = max(np.nanmax(np.abs(b)) if b.size else 0.0, 1e-300)
    diff = np.nanmax(np.abs(a - b)) if a.size else 0.0
    assert diff <= PARITY * scale, f"{what}: max rel diff {diff / scale:.2e}"


@pytest.mark.parametrize("case,samples,fma_um", [("kahraman1997", 16, 0.0), ("kahraman1997", 16, 15.0),
                                                  ("kahraman1997", None, 10.0), ("helical28x45", 16, 8.0)])
def test_kernel_equals_twin_batch(case, samples, fma_um):
    """evaluate_batch on the elastic mesh data (spur and phased helical; sampled and converged with
    its golden refinement): every output of the compiled full solver equals the twin's to 1e-9."""
    model = _model(case, samples, fma_um=fma_um)
    rows, kinds = random_rows(model, 3, seed=11)
    Mc, Mf = (CONVERGED_COARSE, CONVERGED_FINE) if samples is None else (samples, samples)
    coarse, fine = model.elastic_mesh_data(Mc), model.elastic_mesh_data(Mf)
    assert coarse.C_full is not None and coarse.phased == (case == "helical28x45")
    W = model.load_N()
    args = (coarse, fine, rows, kinds, model.kernel_args, W, 7, samples is None)
    ref = tw.evaluate_batch(*args, ste_samples=True)
    out = cy.evaluate_batch(*args, ste_samples=True)
    assert set(out) == set(ref)
    for k in ref:
        _close(out[k], ref[k], k)
    assert (out["status"] == 0).all()
    assert (np.ptp(ref["ste_samples_m"], axis=1) > 0).all()  # the designs do load the mesh unevenly


@pytest.mark.parametrize("case,fma_um", [("kahraman1997", 20.0), ("helical28x45", 0.0)])
def test_kernel_equals_twin_positions(case, fma_um):
    """evaluate_positions (the detail of analyze): STE, tangent stiffness, slot and slice loads, pressure,
    extended load, status, position by position (warm-started as the twin)."""
    model = _model(case, 24, fma_um=fma_um)
    rows, kinds = random_rows(model, 2, seed=5)
    mesh = model.elastic_mesh_data(24)
    W = model.load_N()
    for r in range(rows.shape[0]):
        ref = tw.evaluate_positions(mesh, rows[r], kinds, model.kernel_args, W)
        out = cy.evaluate_positions(mesh, rows[r], kinds, model.kernel_args, W)
        assert set(out) == set(ref)
        for k in ref:
            _close(out[k], ref[k], f"design {r} {k}")
        # the slice loads vary along the face (else the face coupling would be idle)
        assert np.ptp(out["slice_loads_N"].max(axis=1), axis=1).max() > 1e-3 * W


def test_contact_model_uses_the_kernel_and_equals_the_twin():
    """ContactModel.evaluate_rows on elastic mesh data: the default backend (the compiled kernel's full
    solver, no routing to the twin any more) equals backend='numpy'."""
    model = _model("kahraman1997", 16, fma_um=10.0)
    rows, kinds = random_rows(model, 4, seed=3)
    a = model.evaluate_rows(rows, kinds)
    b = model.evaluate_rows(rows, kinds, backend="numpy")
    for f in ("ppte_m", "ste_mean_m", "k_mean_N_per_m", "max_pressure_Pa", "extended_load_fraction"):
        _close(getattr(a, f), getattr(b, f), f)


def test_threads_give_identical_results():
    """OpenMP over designs, each design solved by one thread in its own work space: bit-identical for any
    thread count (converged, so the golden refinement's warm starts are covered too)."""
    model = _model("kahraman1997", None, fma_um=10.0, slices=6)
    rows, kinds = random_rows(model, 24, seed=9)
    coarse, fine = model.elastic_mesh_data(CONVERGED_COARSE), model.elastic_mesh_data(CONVERGED_FINE)
    args = (coarse, fine, rows, kinds, model.kernel_args, model.load_N(), 7, True)
    one = cy.evaluate_batch(*args, threads=1)
    for threads in (2, 3, 5):
        many = cy.evaluate_batch(*args, threads=threads)
        for k in one:
            np.testing.assert_array_equal(one[k], many[k], err_msg=f"threads={threads} {k}")


def test_allocation_failure_is_reported():
    """A thread that cannot allocate its work space flags its designs STATUS_ALLOC with NaN outputs
    (nothing solved with a NULL pointer); evaluate_positions raises MemoryError."""
    model = _model("kahraman1997", 12)
    rows, kinds = random_rows(model, 3, seed=1)
    mesh = model.elastic_mesh_data(12)
    W = model.load_N()
    out = cy.evaluate_batch(mesh, mesh, rows, kinds, model.kernel_args, W, 5, False, threads=2, _fail_alloc=True)
    assert (out["status"] == STATUS_ALLOC).all() and np.isnan(out["ppte_m"]).all()
    with pytest.raises(MemoryError, match="STATUS_ALLOC"):
        cy.evaluate_positions(mesh, rows[0], kinds, model.kernel_args, W, _fail_alloc=True)


def test_non_finite_matrix_sets_the_status_bit_in_both():
    """A NaN in C_full at one position: a non-finite STE there, flagged STATUS_NONFINITE by kernel and twin
    (never a silent NaN)."""
    model = _model("kahraman1997", 8, slices=3)
    rows, kinds = random_rows(model, 1, seed=2)
    mesh = model.elastic_mesh_data(8)
    Cf = mesh.C_full.copy()
    Cf[3] = np.nan
    bad = dataclasses.replace(mesh, C_full=Cf)
    W = model.load_N()
    for impl in (tw, cy):
        with np.errstate(invalid="ignore"):
            out = impl.evaluate_positions(bad, rows[0], kinds, model.kernel_args, W)
        assert out["status"][3] & STATUS_NONFINITE, impl.__name__
        assert not np.isfinite(out["ste_m"][3])
        assert (out["status"][:3] == 0).all()


def test_refusals():
    """Slice weights other than 1, a C_full of the wrong shape, and coarse/fine mesh data of which only
    one carries C_full are refused (ValueError naming the field), never solved."""
    model = _model("kahraman1997", 8, slices=3)
    rows, kinds = random_rows(model, 1, seed=2)
    mesh = model.elastic_mesh_data(8)
    W = model.load_N()
    args = (rows, kinds, model.kernel_args, W, 3, False)
    w = mesh.slice_weight.copy()
    w[0], w[-1] = 2.0, 0.0
    with pytest.raises(ValueError, match="slice weights 1"):
        cy.evaluate_batch(dataclasses.replace(mesh, slice_weight=w), mesh, *args)
    with pytest.raises(ValueError, match="C_full must have shape"):
        cy.evaluate_positions(dataclasses.replace(mesh, C_full=mesh.C_full[:, :-1, :-1].copy()), rows[0], kinds,
                              model.kernel_args, W)
    plain = dataclasses.replace(mesh, C_full=None)
    with pytest.raises(ValueError, match="C_full"):
        cy.evaluate_batch(mesh, plain, *args)


@pytest.mark.parametrize("samples", [16, None])
def test_slot_coupled_matrix_equals_twin(samples):
    """The general path (Mesh.fblk 0: the free set solved as one system, a gap summed over every loaded
    spring): the elastic matrix plus a symmetric coupling between neighbouring slots (a constant, 10 % of
    the matrix's mean |entry|; the result checked positive definite) equals the twin to 1e-9; the elastic
    matrix itself is block-diagonal by slot (fblk 1)."""
    model = _model("kahraman1997", samples, fma_um=12.0, slices=5)
    rows, kinds = random_rows(model, 3, seed=17)
    Mc, Mf = (CONVERGED_COARSE, CONVERGED_FINE) if samples is None else (samples, samples)
    W = model.load_N()
    meshes = []
    for M in dict.fromkeys((Mc, Mf)):
        md = model.elastic_mesh_data(M)
        J, S = md.gap0.shape[1], md.crown_z_m.shape[0]
        assert cy._slot_blocks(md, md.C_full, M, J, S) == 1
        Cr = md.C_full.reshape(M, J, S, J, S).copy()
        off = 0.1 * np.abs(md.C_full).mean()
        for j in range(J - 1):
            Cr[:, j, :, j + 1, :] = Cr[:, j + 1, :, j, :] = off
        Cf = np.ascontiguousarray(Cr.reshape(M, J * S, J * S))
        assert (np.linalg.eigvalsh(Cf) > 0).all()  # still a convex QP: the LCP has one solution
        md2 = dataclasses.replace(md, C_full=Cf)
        assert cy._slot_blocks(md2, md2.C_full, M, J, S) == 0
        meshes.append(md2)
    coarse, fine = meshes[0], meshes[-1]
    args = (coarse, fine, rows, kinds, model.kernel_args, W, 7, samples is None)
    ref = tw.evaluate_batch(*args)
    out = cy.evaluate_batch(*args)
    for k in ref:
        _close(out[k], ref[k], k)
    assert (out["status"] == 0).all()
    pos_ref = tw.evaluate_positions(coarse, rows[0], kinds, model.kernel_args, W)
    pos = cy.evaluate_positions(coarse, rows[0], kinds, model.kernel_args, W)
    for k in pos_ref:
        _close(pos[k], pos_ref[k], f"positions {k}")


def test_analysis_never_calls_the_twin(monkeypatch):
    """The production path of elastic mesh data (evaluate_rows and the per-position detail of analyze)
    runs the compiled solver: the twin's full-matrix solve is made to fail and is never reached."""
    def fail(*a, **k):
        raise AssertionError("the NumPy twin was called")

    monkeypatch.setattr(tw, "_solve_full_one", fail)
    monkeypatch.setattr(tw, "evaluate_batch", fail)
    monkeypatch.setattr(tw, "evaluate_positions", fail)
    model = _model("kahraman1997", 12, fma_um=10.0, slices=4)
    rows, kinds = random_rows(model, 2, seed=4)
    assert (model.evaluate_rows(rows, kinds).status == 0).all()
    res = model.analyze(None)
    assert np.isfinite(res.detail["slice_loads_N"]).all()
