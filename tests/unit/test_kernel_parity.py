"""Cython load-sharing kernel = its NumPy twin (gearmod._lsa_twin) on seeded random designs.

Full model (Weber Hertz, extended contact, shared wind-up), both built-in cases:
converged evaluation with 10 face slices and the method's 15 samples with 1 slice, 1000
designs each (the twin is vectorised over designs: about 1 s per converged case).
Also: the face-slice symmetry (weights 2/0) equals solving every slice, and the converged
PPTE is within 0.01 µm of a brute-force evaluation at 4096 positions.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from gearmod.contact import CONVERGED_COARSE, CONVERGED_FINE, ContactModel, ContactSettings
from gearmod.design_batch import DesignBatch
from gearmod.modifications import random_designs
from gearmod.status import STATUS_ALLOC, STATUS_PL_MAXIT

CASES = ("tractor28x43", "kahraman1997")
KEYS = ("ppte_m", "ste_max_m", "ste_min_m", "ste_mean_m", "ste_harmonics_m", "k_mean_N_per_m",
        "k_harmonics_N_per_m", "max_pressure_Pa", "extended_load_fraction")
RTOL = 1e-9


def random_rows(model: ContactModel, n: int, seed: int):
    """n random designs: tip and root reliefs (0–40 µm) anywhere on the profile, crowning 0–20 µm."""
    batch = random_designs(model.geo, model.pair.baseline, n, seed)
    return batch.rows, batch.kinds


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


@pytest.mark.parametrize("case", CASES)
@pytest.mark.parametrize("settings", [ContactSettings(samples=20, slices=5),
                                      ContactSettings(samples=16, slices=4, hertz="constant"),
                                      ContactSettings(samples=15, slices=10),
                                      ContactSettings(slices=3)],
                         ids=["odd-slices", "constant-hertz", "sampled15-S10", "converged-S3"])
def test_kernel_equals_twin_other_settings(case, settings):
    m = ContactModel(case, settings)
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
    m.cache[("mesh", 24)] = dataclasses.replace(mesh, slice_weight=np.ones(slices))
    full = m.evaluate_rows(rows, kinds)
    assert_same(sym, full, rtol=1e-11)
    det_full = m.analyze(None).detail
    m.cache.clear()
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
        a = kernel.evaluate_positions(mesh, row, kinds, m.kernel_args, m.load_N())
        b = twin.evaluate_positions(mesh, row, kinds, m.kernel_args, m.load_N())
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

        ste = kernel.evaluate_positions(dense, row, kinds, m.kernel_args, res.W)["ste_m"]
        assert abs(res.ppte_m[i] - (ste.max() - ste.min())) < 0.01e-6


def test_threads_give_identical_results():
    # OpenMP over designs: every design is solved by one thread with its own work space
    from gearmod._ext import lsa_kernel as kernel
    from gearmod.contact import CONVERGED_COARSE

    m = ContactModel("tractor28x43", ContactSettings(slices=10))
    rows, kinds = random_rows(m, 64, seed=8)
    args = (m.mesh_data(CONVERGED_COARSE), m.mesh_data(CONVERGED_FINE), rows, kinds, m.kernel_args,
            m.load_N(), 7, True)
    one = kernel.evaluate_batch(*args, threads=1)
    many = kernel.evaluate_batch(*args, threads=3)
    for k in one:
        np.testing.assert_array_equal(one[k], many[k])


# --------------------------------------------------------------------------- engine contract
def test_design_batch_equals_rows_and_kinds():
    m = ContactModel("kahraman1997", ContactSettings(samples=15, slices=4))
    rows, kinds = random_rows(m, 20, seed=4)
    a = m.evaluate_rows(rows, kinds)
    b = m.evaluate_rows(DesignBatch.of(rows, kinds))
    assert_same(a, b, rtol=0.0)


@pytest.mark.parametrize("backend", ["cython", "numpy"])
def test_harmonics_on_request_and_ste_samples(backend):
    m = ContactModel("tractor28x43", ContactSettings(slices=4))
    rows, kinds = random_rows(m, 12, seed=21)
    full = m.evaluate_rows(rows, kinds, backend=backend)
    lean = m.evaluate_rows(rows, kinds, backend=backend, harmonics=False, ste_samples=True)
    assert full.ste_samples_m is None
    assert lean.ste_harmonics_m is None and lean.k_harmonics_N_per_m is None
    with pytest.raises(ValueError, match="harmonics"):
        _ = lean.harmonic_objective_m
    for k in KEYS:
        if "harmonics" not in k:
            np.testing.assert_array_equal(getattr(lean, k), getattr(full, k))
    np.testing.assert_array_equal(lean.status, full.status)
    s = lean.ste_samples_m
    assert s.shape == (12, CONVERGED_COARSE)
    # the samples are the coarse grid the statistics came from: mean, and extrema bounded by the refined ones
    np.testing.assert_allclose(s.mean(axis=1), full.ste_mean_m, rtol=1e-14)
    assert (s.max(axis=1) <= full.ste_max_m).all() and (s.min(axis=1) >= full.ste_min_m).all()
    np.testing.assert_allclose(twin_harmonics(s, full.n_harmonics), full.ste_harmonics_m, rtol=1e-9,
                               atol=1e-9 * full.ste_harmonics_m.max())


def twin_harmonics(y, nh):
    from gearmod import _lsa_twin

    return _lsa_twin._harmonics(y, nh)


def test_ste_samples_kernel_equals_twin():
    m = ContactModel("kahraman1997", ContactSettings(samples=15, slices=10))
    rows, kinds = random_rows(m, 50, seed=31)
    a = m.evaluate_rows(rows, kinds, ste_samples=True).ste_samples_m
    b = m.evaluate_rows(rows, kinds, ste_samples=True, backend="numpy").ste_samples_m
    np.testing.assert_allclose(a, b, rtol=RTOL, atol=0)


@pytest.mark.parametrize("case", CASES)
def test_pl_iteration_cap_sets_its_status_bit(case):
    # a cap of one piecewise-linear Newton pass: solves that need more must say so (STATUS_PL_MAXIT),
    # in the kernel and in the twin alike; the default cap is never reached on these designs
    from gearmod import _lsa_twin as twin
    from gearmod._ext import lsa_kernel as kernel

    m = ContactModel(case, ContactSettings(samples=15, slices=4))
    rows, kinds = random_rows(m, 40, seed=17)
    inp = m.kernel_inputs()
    args = (inp.coarse, inp.fine, rows, kinds, *inp.args())
    ok = kernel.evaluate_batch(*args)
    assert not (ok["status"] & STATUS_PL_MAXIT).any()
    capped = kernel.evaluate_batch(*args, _pl_maxit=1)
    capped_twin = twin.evaluate_batch(*args, _pl_maxit=1)
    assert (capped["status"] & STATUS_PL_MAXIT).all()
    np.testing.assert_array_equal(capped["status"], capped_twin["status"])
    det = kernel.evaluate_positions(inp.coarse, rows[0], kinds, inp.kargs, inp.W, _pl_maxit=1)
    assert (det["status"] & STATUS_PL_MAXIT).any()
    assert not (kernel.evaluate_positions(inp.coarse, rows[0], kinds, inp.kargs, inp.W)["status"]).any()


def test_allocation_failure_is_reported_not_solved():
    # the nogil block checks every malloc: a thread without work space flags its designs
    # (STATUS_ALLOC, NaN objectives) instead of writing through a NULL pointer; the with-GIL
    # per-position entry raises MemoryError. The failure is forced through a test-only flag.
    from gearmod._ext import lsa_kernel as kernel

    m = ContactModel("tractor28x43", ContactSettings(samples=15, slices=2))
    rows, kinds = random_rows(m, 5, seed=1)
    inp = m.kernel_inputs()
    out = kernel.evaluate_batch(inp.coarse, inp.fine, rows, kinds, *inp.args(), threads=2, _fail_alloc=True)
    assert (out["status"] == STATUS_ALLOC).all()
    assert np.isnan(out["ppte_m"]).all() and np.isnan(out["ste_harmonics_m"]).all()
    with pytest.raises(MemoryError):
        kernel.evaluate_positions(inp.coarse, rows[0], kinds, inp.kargs, inp.W, _fail_alloc=True)


# --------------------------------------------------------------------------- results unchanged
REF = Path(__file__).resolve().parents[1] / "data" / "engine_reference.npz"
REF_KEYS = KEYS + ("status",)
REF_SETTINGS = {  # tag: (settings, designs); recorded with the two former kernels (commit d65e71f)
    "s15S1": (ContactSettings(samples=15, slices=1), 12),
    "s15S10": (ContactSettings(samples=15, slices=10), 12),
    "convS10": (ContactSettings(slices=10), 12),
    "fe_s15S10": (ContactSettings(samples=15, slices=10, stiffness="fe"), 12),
    "fe_convS10": (ContactSettings(slices=10, stiffness="fe"), 3),
    "fe_convS5": (ContactSettings(slices=5, stiffness="fe"), 3),
}


#: the fast model's FE calibration the reference was recorded with (commit d65e71f: β = 0.90, b(h_f, z),
#: ρ(h_f, z); gearmod/compliance/data/calibration.json before the joint refit of issue 17 item 6). The
#: reference pins the kernels, not the calibration: the analytical tags are evaluated with it.
def _former_calibration():
    from gearmod.compliance.calibration_data import Calibration

    return Calibration(0.90, (1.127, -0.559, -2.700), (2.139, -1.856, -19.19))


@pytest.mark.parametrize("case", ["kahraman1997", "tractor28x43"])
@pytest.mark.parametrize("tag", list(REF_SETTINGS))
def test_results_unchanged_from_the_former_kernels(case, tag, monkeypatch):
    """BatchResult fields of seeded designs and analyze() of the baseline, as the former kernels
    (lsa_kernel + lsa_coupled before their unification) gave them (converged peak pressure: see
    below). Tolerance 1e-12 relative: the
    springs solver is bit-identical; the coupled one now reuses golden-section values and stops
    its Hertz Newton predictively (loads within ~1e-15 W of the fixed point: HERTZ_PRED, kernel
    _hertz_done), measured 3.5e-14 with HERTZ_PRED 1e-3 (1e-2 since kern12: within the 1e-12).
    The fast model's compliance is computed with the calibration of the reference (_former_calibration), and the fe
    tags with its fe model (the bodies' torsion inside each slice's matrix, as before 2026-12-18)."""
    from gearmod.compliance import calibration_data

    monkeypatch.setattr(calibration_data, "current", _former_calibration)
    if tag.startswith("fe"):  # the fe model of the reference: the bodies' torsion inside each slice's matrix (no
        from gearmod.compliance import fe  # shared term; docs/theory.md#coupled-solve-for-finite-element-compliances)

        monkeypatch.setattr(fe, "torsion_compliance", lambda g, width_m: 0.0)
    ref = np.load(REF)
    st, n = REF_SETTINGS[tag]
    m = ContactModel(case, st)
    rows, kinds = random_rows(m, n, seed=20261216)
    res = m.evaluate_rows(rows, kinds)
    got = {f"batch/{k}": getattr(res, k) for k in REF_KEYS}
    if tag != "fe_convS5":
        a = m.analyze(m.pair.baseline)
        got.update({f"analyze/{k}": a.detail[k] for k in ("ste_m", "k_tangent_N_per_m", "loads_N",
                                                          "max_pressure_Pa", "extended_load_fraction", "status")})
        got.update({f"analyze_batch/{k}": getattr(a.batch, k) for k in REF_KEYS})
    for key, x in got.items():
        want = ref[f"{case}/{tag}/{key.removeprefix('batch/')}"]
        if key.endswith("status"):
            np.testing.assert_array_equal(x, want, err_msg=key)
            continue
        if key == "batch/max_pressure_Pa" and st.samples is None:
            # converged mode skips dominated golden-section searches since d036ea2 (kernel DOMINANCE):
            # their fine positions no longer enter the peak pressure, which can only fall. Measured
            # here 9.2e-5 relative (kahraman1997, one design; up to 2.3 % on 1000 random designs,
            # docs/theory.md); the 1e-3 floor is an allowance for these designs, not a derived bound.
            rel = (np.asarray(x) - want) / want
            assert rel.max() <= 1e-12 and rel.min() >= -1e-3, f"{key}: relative change {rel.min():.2e}"
            continue
        scale = np.abs(want).max() if "harmonics" in key else np.maximum(np.abs(want), 1e-300)
        err = float(np.max(np.abs(np.asarray(x) - want) / scale)) if want.size else 0.0
        assert err <= 1e-12, f"{key}: max relative difference {err:.2e}"


@pytest.mark.parametrize("stiffness", ["analytical", "fe"])
def test_block_interface_designs_at_different_positions(stiffness):
    # the solvers' block interface: B designs, each at its own position with its own warm start,
    # give what each design gives alone (the lockstep driver of a later speed issue relies on it)
    from gearmod import _lsa_twin as twin

    m = ContactModel("tractor28x43", ContactSettings(samples=15, slices=3))
    rows, kinds = random_rows(m, 3, seed=6)
    inp = m.kernel_inputs(stiffness=stiffness)
    idx = np.array([0, 5, 9])
    warm = twin.solve_block(inp.coarse, idx - 1, rows, kinds, inp.kargs, inp.W)["F_solved"]
    block = twin.solve_block(inp.coarse, idx, rows, kinds, inp.kargs, inp.W, warm)
    for b in range(3):
        one = twin.solve_block(inp.coarse, idx[b:b + 1], rows[b:b + 1], kinds, inp.kargs, inp.W, warm[b:b + 1])
        for k in ("ste", "ktan", "pmax", "ext", "status", "loads", "F_solved"):
            np.testing.assert_array_equal(block[k][b], one[k][0], err_msg=k)
    assert len(set(block["ste"])) == 3  # three different equilibria were solved


def test_kernel_mesh_cache_follows_the_mesh_data_object():
    """The kernel keeps the C view of a mesh data object between calls: a new object (here a
    replaced gap, as a study or test would make it) must be used, not the cached view, and the
    harmonics must come from tables of the right size (15 samples here, then 64 coarse)."""
    from gearmod import _lsa_twin as twin
    from gearmod.engine import kernel

    k = kernel()
    m = ContactModel("tractor28x43", ContactSettings(samples=15, slices=1))
    rows, kinds = random_rows(m, 8, seed=5)
    inp = m.kernel_inputs()
    first = k.evaluate_batch(inp.coarse, inp.fine, rows, kinds, *inp.args())
    md2 = dataclasses.replace(inp.coarse, gap0=np.where(inp.coarse.gap0 < 0.5, inp.coarse.gap0 + 2e-6,
                                                         inp.coarse.gap0))
    again = k.evaluate_batch(md2, md2, rows, kinds, *inp.args())
    ref = twin.evaluate_batch(md2, md2, rows, kinds, *inp.args())
    assert not np.array_equal(again["ste_mean_m"], first["ste_mean_m"])
    for key in KEYS:
        np.testing.assert_allclose(again[key], ref[key], rtol=RTOL, atol=0, err_msg=key)
    # the first object is still served correctly (its own cached view)
    np.testing.assert_array_equal(k.evaluate_batch(inp.coarse, inp.fine, rows, kinds, *inp.args())["ppte_m"],
                                  first["ppte_m"])
    mc = ContactModel("tractor28x43", ContactSettings(slices=1))
    ic = mc.kernel_inputs()
    conv = k.evaluate_batch(ic.coarse, ic.fine, rows, kinds, *ic.args())
    tconv = twin.evaluate_batch(ic.coarse, ic.fine, rows, kinds, *ic.args())
    np.testing.assert_allclose(conv["ste_harmonics_m"], tconv["ste_harmonics_m"], rtol=1e-9,
                               atol=1e-9 * np.max(np.abs(tconv["ste_harmonics_m"])))


@pytest.mark.parametrize("case", CASES)
def test_lead_modifications_kernel_equals_twin_and_mirrors(case):
    # issue 16: end reliefs (both kinds), helix slopes and a misalignment on the spur cases. Asymmetric
    # lead columns take the unmirrored mesh data (every slice solved); symmetric ones (equal end
    # reliefs, no slope) keep the mirrored slices and must equal the unmirrored solve (1e-11, as above).
    m = ContactModel(case, ContactSettings(samples=20, slices=6))
    b = random_designs(m.geo, m.pair.baseline, 80, seed=1616)
    rng = np.random.default_rng(16)
    for g in (b.pinion, b.gear):
        g.end_I_mag_m = rng.uniform(0, 15e-6, 80)
        g.end_I_len_m = rng.uniform(0, 5e-3, 80)
        g.end_II_mag_m = g.end_I_mag_m
        g.end_II_len_m = g.end_I_len_m
    b.kinds[4] = 2
    sym = m.evaluate_rows(b)
    mesh = m.mesh_data(20)
    assert (mesh.slice_weight == 0).any()
    m.cache[("mesh", 20)] = dataclasses.replace(mesh, slice_weight=np.ones(6))
    assert_same(sym, m.evaluate_rows(b), rtol=1e-11)
    m.cache.clear()
    b.pinion.helix_slope_m = rng.uniform(-10e-6, 10e-6, 80)
    b.gear.end_II_mag_m = rng.uniform(0, 15e-6, 80)
    assert_same(m.evaluate_rows(b), m.evaluate_rows(b, backend="numpy"))


def _twin_batch_args(case: str, seed: int):
    """evaluate_batch's arguments for 40 random designs of ``case`` (4 slices), kernel and twin alike."""
    m = ContactModel(case, ContactSettings(slices=4))
    rows, kinds = random_rows(m, 40, seed=seed)
    inp = m.kernel_inputs()
    return (inp.coarse, inp.fine, rows, kinds, *inp.args())


def _counting(fn, counts: list):
    """``fn`` that also appends how many designs it marked (a boolean array) to ``counts``."""
    def counted(*a):
        out = fn(*a)
        counts.append(int(np.count_nonzero(out)))
        return out

    return counted


def _assert_kernel_equals_twin(args, twin_result):
    from gearmod._ext import lsa_kernel as kernel

    got = kernel.evaluate_batch(*args, harmonics=False)
    for key in ("max_pressure_Pa", "ppte_m"):
        np.testing.assert_allclose(got[key], twin_result[key], rtol=1e-9, atol=0)


def test_dominated_searches_are_skipped_without_changing_the_ppte(monkeypatch):
    # converged mode skips a golden-section search whose coarse extremum trails the best value so
    # far by more than DOMINANCE x the largest adjacent coarse change (kernel and twin alike; the
    # kernel = twin parity above runs with it). Here: the skip removes searches, and the PPTE equals
    # the one with every search run (studies/benchmarks/bench_golden_skip.py measured no search
    # gaining more than 0.54 x that change, so a skipped search cannot set the extremum; the
    # tolerance 1e-9 relative is the twin's parity tolerance: warm starts differ after a skip).
    from gearmod import _lsa_twin as twin

    args = _twin_batch_args("tractor28x43", seed=31)
    skipped = []
    monkeypatch.setattr(twin, "_dominated", _counting(twin._dominated, skipped))
    skip = twin.evaluate_batch(*args)
    n_skip = sum(skipped)
    monkeypatch.setattr(twin, "DOMINANCE", np.inf)
    every = twin.evaluate_batch(*args)
    n_every = sum(skipped) - n_skip
    monkeypatch.undo()
    assert n_skip > 0 and n_every == 0
    assert np.all(skip["max_pressure_Pa"] <= every["max_pressure_Pa"] * (1 + 1e-12))
    np.testing.assert_allclose(skip["ppte_m"], every["ppte_m"], rtol=1e-9, atol=0)
    # the kernel skips the same searches: its result equals the twin's with the skip
    _assert_kernel_equals_twin(args, skip)


def test_beaten_searches_stop_early_without_changing_the_ppte(monkeypatch):
    # converged mode also stops a running golden-section search before a step once its best value
    # trails the best extremum so far by more than DOMINANCE x the largest adjacent coarse change x
    # its bracket width / two coarse intervals (_beaten; kernel and twin alike). Here: searches stop,
    # and the PPTE equals the one with every search run to its end (bench_golden_skip.py measured no
    # running search gaining more than 0.40 x that shrinking margin's scale, 1000 designs per case; the
    # tolerance 1e-9 relative is the twin's parity tolerance: warm starts differ after a stop).
    from gearmod import _lsa_twin as twin

    args = _twin_batch_args("kahraman1997", seed=32)
    golden, stops = twin._golden, []

    def full(*a, **k):  # every search runs to its end (no top: _beaten never asked)
        return golden(*a[:10], active=a[12])

    monkeypatch.setattr(twin, "_beaten", _counting(twin._beaten, stops))
    stop = twin.evaluate_batch(*args)
    monkeypatch.setattr(twin, "_golden", full)
    every = twin.evaluate_batch(*args)
    monkeypatch.undo()
    assert sum(stops) > 0
    assert np.all(stop["max_pressure_Pa"] <= every["max_pressure_Pa"] * (1 + 1e-12))
    np.testing.assert_allclose(stop["ppte_m"], every["ppte_m"], rtol=1e-9, atol=0)
    # a stop changed a peak pressure beyond the parity tolerance (3e-7 here), so the kernel's below
    # is seen to stop where the twin does
    assert np.any(np.abs(stop["max_pressure_Pa"] / every["max_pressure_Pa"] - 1) > 1e-8)
    _assert_kernel_equals_twin(args, stop)


def test_twin_warm_start_is_the_last_linearisation_point():
    """The batch warm start (``F_warm``, kern13): each design's last linearisation point, so the
    kernel's lockstep solver can keep its logarithms. The point Hertz linearised at last differs
    from the reported loads by the Newton's last change, which the stopping rule bounds by
    HERTZ_QUAD W = 1e-6 W (_hertz_done); linearising there and solving gives the reported loads
    again (the Newton's last iteration, repeated)."""
    from gearmod import _lsa_twin as twin

    m = ContactModel("kahraman1997", ContactSettings(samples=15, slices=4))
    rows, kinds = random_rows(m, 6, seed=13)
    inp = m.kernel_inputs()
    W = inp.W
    idx = np.full(6, 3)
    warm = twin.solve_block(inp.coarse, idx - 1, rows, kinds, inp.kargs, W)["F_warm"]
    r = twin.solve_block(inp.coarse, idx, rows, kinds, inp.kargs, W, warm, detail=False)
    Fw, F = r["F_warm"], r["F_solved"]
    step = np.abs(Fw - F).reshape(6, -1).max(axis=1)
    assert np.all(step <= 1e-6 * W)
    assert np.all(step > 0.0)  # not the reported loads themselves
    # one linearisation at F_warm, one piecewise-linear solve: the reported loads (to rounding: the same
    # active set, sums in another order than the Newton's; 1e-12 W is far below the 1e-6 W step bound)
    e, valid, wts = twin._separations(inp.coarse, idx, rows, kinds, inp.kargs, solved=True)
    lam0 = np.broadcast_to(twin._at(inp.coarse, "lam0", idx, twin._slice_sel(inp.coarse, True)), e.shape)
    kap = inp.coarse.kappa
    f0 = np.maximum(Fw, twin.FLOOR * W / inp.coarse.crown_z_m.shape[0])
    lam = lam0 - kap * (np.log(f0) + 1.0)
    es = e + kap * f0
    d, _ = twin._pl_solve(es, lam, wts / lam, valid, W, r["ste"] - inp.coarse.windup_m_per_N * W)
    again = np.where(valid & (es < d[:, None, None]), (d[:, None, None] - es) / lam, 0.0)
    np.testing.assert_allclose(again, F, rtol=0, atol=1e-12 * W)
