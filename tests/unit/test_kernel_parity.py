"""Cython load-sharing kernel = its NumPy twin (gearmod._lsa_twin) on seeded random designs.

Full model (Weber Hertz, extended contact, shared wind-up), both built-in cases:
converged evaluation with 10 face slices and the method's 15 samples with 1 slice, 1000
designs each (the twin is vectorised over designs: about 1 s per converged case).
Also: the face-slice symmetry (weights 2/0) equals solving every slice, and the converged
PPTE is within 0.01 µm of a brute-force evaluation at 4096 positions.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gearmod.contact import CONVERGED_FINE, ContactModel, ContactSettings
from gearmod.modifications import design_row

CASES = ("tractor28x43", "kahraman1997")
KEYS = ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
        "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction")
RTOL = 1e-9


def random_rows(model: ContactModel, n: int, seed: int):
    """n random designs: tip and root reliefs (0–40 µm) anywhere on the profile, crowning 0–20 µm."""
    rng = np.random.default_rng(seed)
    geo = model.geo
    ra = geo.roll_angles()
    row0, kinds = design_row(model.pair.baseline, geo)
    rows = np.tile(row0, (n, 1))
    for g, w in ((0, "pinion"), (1, "gear")):
        gg = geo.gear(w)
        rows[:, 6 * g + 0] = rng.uniform(ra[w]["pitch"], ra[w]["tip"], n)
        rows[:, 6 * g + 1] = rng.uniform(0.0, 40e-6, n)
        rows[:, 6 * g + 4] = gg.roll_form_rad
        rows[:, 6 * g + 2] = rng.uniform(gg.roll_form_rad, ra[w]["pitch"], n)
        rows[:, 6 * g + 3] = rng.uniform(0.0, 40e-6, n)
        rows[:, 6 * g + 5] = rng.uniform(0.0, 20e-6, n)
    return rows, kinds


def assert_same(a, b, rtol=RTOL):
    for k in KEYS:
        x, y = np.asarray(getattr(a, k)), np.asarray(getattr(b, k))
        scale = np.max(np.abs(y)) if k.endswith("harmonics_m") or k.endswith("harmonics_N_per_m") else np.abs(y)
        err = np.max(np.abs(x - y) / np.maximum(scale, 1e-300))
        assert err <= rtol, f"{k}: max relative difference {err:.3e}"
    np.testing.assert_array_equal(a.status, b.status)


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("settings,n", [(ContactSettings(samples=15, slices=1), 1000),
                                        (ContactSettings(slices=10), 1000)],
                         ids=["sampled15-S1", "converged-S10"])
def test_kernel_equals_twin(case, settings, n):
    m = ContactModel(case, settings)
    rows, kinds = random_rows(m, n, seed=20261213)
    c = m.evaluate_rows(rows, kinds)
    t = m.evaluate_rows(rows, kinds, backend="numpy")
    assert (c.status == 0).mean() > 0.9
    assert_same(c, t)


@pytest.mark.parametrize("settings", [ContactSettings(samples=20, slices=5),
                                      ContactSettings(samples=16, slices=4, hertz="constant")],
                         ids=["odd-slices", "constant-hertz"])
def test_kernel_equals_twin_other_settings(settings):
    m = ContactModel("tractor28x43", settings)
    rows, kinds = random_rows(m, 100, seed=3)
    assert_same(m.evaluate_rows(rows, kinds), m.evaluate_rows(rows, kinds, backend="numpy"))


@pytest.mark.parametrize("slices", [10, 5])
def test_slice_symmetry_equals_every_slice(slices, monkeypatch):
    # weights 2/0 on mirrored slices give the same result as solving every slice (weights 1)
    m = ContactModel("tractor28x43", ContactSettings(samples=24, slices=slices))
    mesh = m.mesh_data(24)
    w = mesh.slice_weight
    assert w.sum() == slices and (w == 0).sum() == slices // 2
    rows, kinds = random_rows(m, 50, seed=11)
    sym = m.evaluate_rows(rows, kinds)
    m._mesh_cache[24] = dataclasses.replace(mesh, slice_weight=np.ones(slices))
    full = m.evaluate_rows(rows, kinds)
    assert_same(sym, full, rtol=1e-11)
    det_full = m.analyze(None).detail
    m._mesh_cache.clear()
    det_sym = m.analyze(None).detail
    np.testing.assert_allclose(det_sym["loads_N"], det_full["loads_N"], rtol=1e-9, atol=1e-9 * m.geo.normal_load_N)
    np.testing.assert_allclose(det_sym["k_tangent_N_per_m"], det_full["k_tangent_N_per_m"], rtol=1e-11)


def test_evaluate_positions_kernel_equals_twin():
    from gearmod import _lsa_twin as twin
    from gearmod._ext import lsa_kernel as kernel

    m = ContactModel("kahraman1997", ContactSettings(slices=10))
    rows, kinds = random_rows(m, 2, seed=5)
    mesh = m.mesh_data(64)
    for row in rows:
        a = kernel.evaluate_positions(mesh, row, kinds, m._kernel_args(), m._load(None))
        b = twin.evaluate_positions(mesh, row, kinds, m._kernel_args(), m._load(None))
        for k in a:
            np.testing.assert_allclose(a[k], b[k], rtol=RTOL, atol=0)


@pytest.mark.parametrize("case", CASES)
def test_converged_ppte_matches_dense_evaluation(case):
    # golden refinement on the fine grid vs brute force at every one of the 4096 positions.
    # Not a proof for every design: the top-two coarse selection can skip a narrow kink
    # extremum (1 of 100 random tractor designs: 0.05 µm, see the contact.py docstring).
    m = ContactModel(case, ContactSettings(slices=10))
    rows, kinds = random_rows(m, 4, seed=99)
    res = m.evaluate_rows(rows, kinds)
    dense = m.mesh_data(CONVERGED_FINE)
    for i, row in enumerate(rows):
        from gearmod._ext import lsa_kernel as kernel

        ste = kernel.evaluate_positions(dense, row, kinds, m._kernel_args(), res.W)["ste_m"]
        assert abs(res.ppte_m[i] - (ste.max() - ste.min())) < 0.01e-6


def test_threads_give_identical_results():
    # OpenMP over designs: every design is solved by one thread with its own work space
    from gearmod._ext import lsa_kernel as kernel
    from gearmod.contact import CONVERGED_COARSE

    m = ContactModel("tractor28x43", ContactSettings(slices=10))
    rows, kinds = random_rows(m, 64, seed=8)
    args = (m.mesh_data(CONVERGED_COARSE), m.mesh_data(CONVERGED_FINE), rows, kinds, m._kernel_args(),
            m._load(None), 7, True)
    one = kernel.evaluate_batch(*args, threads=1)
    many = kernel.evaluate_batch(*args, threads=3)
    for k in one:
        np.testing.assert_array_equal(one[k], many[k])
