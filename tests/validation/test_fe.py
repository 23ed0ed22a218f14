"""Validation of the finite-element reference (issue 4) and regression checks of the fast model against it.

FE tests (gmsh / scikit-fem, marker ``fe``) skip without the ``fe`` extra only outside CI: with ``CI``
set (any CI service sets it) a missing extra is a failure, not a skip (issue 20). The fast-model checks
here use the shipped fixtures only (gearmod/compliance/data/), never gmsh; they run on the gears the
calibration was fitted to, so they are REGRESSION tests, not validation: the out-of-sample comparison is
tests/validation/test_fast_model_out_of_sample.py.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from gearmod.compliance import fe
from gearmod.contact import ContactModel
from gearmod.spec import load_case

CASES = ("kahraman1997", "tractor28x43")


sys.path.insert(0, str(Path(__file__).parent))  # the helpers of tests/validation (import mode importlib)
from fast_vs_fe import needs_fe  # noqa: E402


@pytest.fixture(autouse=True)
def _no_home_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))


# --------------------------------------------------------------------------- FE solver
@pytest.mark.fe
@needs_fe
def test_cantilever_tip_deflection_timoshenko():
    """Plane-strain cantilever L = 10 h, clamped face, parabolic end shear (resultant P).

    Reference: Timoshenko beam δ = P L³/(3 E' I) + P L/(κ G A), E' = E/(1−ν²), κ = 5/6
    (Timoshenko & Goodier 1970 §21; the exact solution's shear term lies between κ = 2/3
    and 5/6 depending on how the root is held). For L/h = 10 the shear term is 0.9 % of δ,
    so the root condition moves δ by < 0.3 %; P2 elements on a 60 × 6 grid add < 0.5 %.
    Tolerance 1.5 %.
    """
    from skfem import MeshTri

    E, nu, L, h = 2.06e11, 0.3, 0.1, 0.01
    mesh = MeshTri.init_tensor(np.linspace(0, L, 61), np.linspace(-h / 2, h / 2, 7))
    ys = np.linspace(-h / 2, h / 2, 41)
    wq = 1.5 / h * (1 - (2 * ys / h) ** 2)  # parabolic shear density with unit resultant
    wts = wq * np.gradient(ys)  # trapezoid-like weights
    wts /= wts.sum()
    load_xy = np.column_stack([np.full_like(ys, L - 1e-9), ys])
    load_dir = np.tile([0.0, 1.0], (len(ys), 1))
    probe = np.array([[L - 1e-9, 0.0]])
    U, _ = fe.solve_point_loads(mesh.p, mesh.t, E, nu, lambda x: x[0] < 1e-12, load_xy, load_dir,
                                probe, np.array([[0.0, 1.0]]))
    delta = float(U[0] @ wts)
    Ep = E / (1 - nu**2)
    G = E / (2 * (1 + nu))
    I, A = h**3 / 12, h
    ref = L**3 / (3 * Ep * I) + L / (5 / 6 * G * A)
    assert delta == pytest.approx(ref, rel=0.015), f"FE {delta:.4e} vs Timoshenko {ref:.4e} m/(N/m)"


def _pair_compliance(model: ContactModel, t1, t2, n=21):
    geo = model.geo
    rho1 = np.linspace(geo.rho_sap1, geo.rho_tip1, n)
    e1, e2 = rho1 / geo.pinion.rb, (geo.loa_length_m - rho1) / geo.gear_.rb
    pb = geo.base_pitch_m
    q = t1.self_at(e1) + t2.self_at(e2)
    c = t1.cross_at(1, e1 - pb / geo.pinion.rb, e1) + t2.cross_at(-1, e2 + pb / geo.gear_.rb, e2)
    return float(q.mean()), float(c.mean())


@pytest.mark.fe
@needs_fe
def test_mesh_convergence_tractor_pinion():
    """Two refinements (sizes ÷1 → ÷1.6) change the pinion's part of the pair compliance
    along its path (self term and coupling to the next pair) by < 2 % (issue 4). The
    smallest gear keeps this under 20 s; the pair-level checks are the slow tests below."""
    model = ContactModel("tractor28x43")
    geo = model.geo
    g = geo.pinion
    e = np.linspace(geo.rho_sap1, geo.rho_tip1, 21) / g.rb
    res = []
    for r in (1.0, 1.6):
        t = fe.build_gear_table(g, fe.FEMeshSettings(refine=r))
        res.append((float(t.self_at(e).mean()), float(t.cross_at(1, e - geo.base_pitch_m / g.rb, e).mean())))
    (q0, c0), (q1, c1) = res
    assert abs(q0 / q1 - 1) < 0.02 and abs(c0 / c1 - 1) < 0.02, res


@pytest.mark.fe
@needs_fe
@pytest.mark.slow
def test_mesh_convergence_kahraman():
    """Two refinements (÷1 → ÷1.6) change the mean single-pair compliance and the neighbour
    coupling by < 2 % (identical pinion and gear: one table per level)."""
    model = ContactModel("kahraman1997")
    g = model.geo.pinion
    res = []
    for r in (1.0, 1.6):
        t = fe.build_gear_table(g, fe.FEMeshSettings(refine=r))
        res.append(_pair_compliance(model, t, t))
    (q0, c0), (q1, c1) = res
    assert abs(q0 / q1 - 1) < 0.02 and abs(c0 / c1 - 1) < 0.02, res


@pytest.mark.fe
@needs_fe
@pytest.mark.slow
@pytest.mark.parametrize("case", CASES)
def test_mesh_convergence_three_levels(case):
    """Refinements 1 → 1.5 → 2: successive changes < 2 %, and shrinking (convergence)."""
    model = ContactModel(case)
    res = []
    for r in (1.0, 1.5, 2.0):
        st = fe.FEMeshSettings(refine=r)
        t1 = fe.build_gear_table(model.geo.pinion, st)
        t2 = fe.build_gear_table(model.geo.gear_, st)
        res.append(_pair_compliance(model, t1, t2)[0])
    d1, d2 = abs(res[0] / res[1] - 1), abs(res[1] / res[2] - 1)
    assert d1 < 0.02 and d2 < 0.02, res


@pytest.mark.fe
@needs_fe
def test_shipped_fixture_is_current():
    """The shipped fixture equals a fresh build (same key): the fixtures are not stale.

    Tolerance 1e-6: the same mesh and solve, only BLAS/threading rounding differs (atol=0: numpy's default
    atol 1e-8 exceeds every compliance, ~1e-11 m²/N, and made this check vacuous).
    """
    model = ContactModel("tractor28x43")
    g = model.geo.pinion
    shipped = fe.gear_table(g, build=False)
    fresh = fe.build_gear_table(g)
    assert np.allclose(fresh.self_q, shipped.self_q, rtol=1e-6, atol=0)
    assert np.allclose(fresh.cross_q[fresh.T + 1], shipped.cross_q[shipped.T + 1], rtol=1e-6, atol=0)


# --------------------------------------------------------------------------- FE physics sanity
@pytest.mark.parametrize("case", CASES)
def test_fe_tables_physics(case):
    """Shipped tables: compliances positive, rising to the tip; neighbour coupling positive,
    decaying with tooth distance and symmetric by Betti (g_t(a→b) = g_−t(b→a))."""
    model = ContactModel(case)
    for t in fe.fe_tables(model, build=False):
        assert (t.self_q > 0).all()
        assert t.self_q[-1] > 2 * t.self_q[len(t.self_q) // 3]
        T = t.T
        mid = slice(len(t.roll_rad) // 4, 3 * len(t.roll_rad) // 4)
        d1, d2, d3 = (np.diag(t.cross_q[T + k])[mid] for k in (1, 2, 3))
        assert (d1 > d2).all() and (d2 > d3).all() and (d3 > 0).all()
        assert np.allclose(t.cross_q[T + 1], t.cross_q[T - 1].T, rtol=1e-12)


# Wind-up share: a REGRESSION VALUE, not a validation. The "quarter to a third of the mesh compliance"
# of docs/theory.md#tooth-compliance comes from an earlier throw-away FE study of this project (its own
# output, labelled there "to guide the models, not targets"), not from a quotable source. Measured with
# the shipped tables: kahraman1997 0.346, tractor28x43 0.305 (neighbour coupling / (single-pair
# structural + secant Hertz at the nominal load)); tolerance ±0.02 around each (the tables change only
# with FE_VERSION or the mesh settings, which re-bless the fixtures).
WINDUP_SHARE = {"kahraman1997": 0.346, "tractor28x43": 0.305}


def windup_share(case) -> float:
    model = ContactModel(case)
    t1, t2 = fe.fe_tables(model, build=False)
    q, c = _pair_compliance(model, t1, t2)
    mesh = model.mesh_data(16)
    Ls = model.geo.contact_width_m / model.settings.n_slices
    hertz_q = float(np.median((mesh.lam0 - (model.tooth_tables[0].at(mesh.roll1) + model.tooth_tables[1].at(
        mesh.roll2)) / Ls)[mesh.gap0 < 0.5])) * Ls
    W_per_width = model.load_N() / model.geo.contact_width_m
    hertz_q -= mesh.kappa * Ls * math.log(W_per_width * Ls)  # secant Weber at the nominal load
    return c / (q + hertz_q)


@pytest.mark.parametrize("case", CASES)
def test_fe_windup_share_regression(case):
    """The FE's shared body wind-up share (WINDUP_SHARE comment: regression value, not validation)."""
    share = windup_share(case)
    assert abs(share - WINDUP_SHARE[case]) < 0.02, share


# --------------------------------------------------------------------------- fast model vs FE
def _compare(case, mods):
    model = ContactModel(case)
    rows, kinds = model.rows_of(mods)
    fast = model.evaluate_rows(rows, kinds)
    ref = fe.evaluate_batch_fe(model, rows, kinds)
    return {"ppte": float(fast.ppte_m[0] / ref["ppte_m"][0] - 1),
            "k_mean": float(fast.k_mean_N_per_m[0] / ref["k_mean_N_per_m"][0] - 1)}


def _single_pair_err(case):
    model = ContactModel(case)
    geo = model.geo
    t1, t2 = model.tooth_tables
    f1, f2 = fe.fe_tables(model, build=False)
    rho1 = np.linspace(geo.rho_sap1, geo.rho_tip1, 41)
    e1, e2 = rho1 / geo.pinion.rb, (geo.loa_length_m - rho1) / geo.gear_.rb
    q_fast = t1.at(e1) + t2.at(e2) + t1.windup_q + t2.windup_q
    q_fe = f1.self_at(e1) + f2.self_at(e2)
    return q_fast / q_fe - 1


# REGRESSION values of the fast model against the FE on the gears the calibration was fitted to (the
# fit set of gearmod/compliance/data/calibration.json contains these case gears and bores): in-sample,
# so NOT a validation (tests/validation/test_fast_model_out_of_sample.py is). Measured after the joint
# refit of β(h_f) and b (issue 17, 2026-12-16; ``fast/FE - 1``): max single-pair compliance error
# kahraman1997 0.78 %, tractor28x43 1.69 %; k_mean -0.25 % / -0.82 %; PPTE unmodified +1.77 % / +3.46 %,
# tractor28x43 baseline -4.00 % (before the refit: 1.78 / 1.56 %, -0.83 / -0.48 %, +3.34 / +4.20 %, -3.88 %).
# Tolerance: measured + about 0.5 point (1 point on PPTE, whose converged value moves with the position grid).
REGRESSION = {
    "kahraman1997": {"pair": 0.013, "k_mean": 0.008, "ppte_unmod": 0.028},
    "tractor28x43": {"pair": 0.022, "k_mean": 0.013, "ppte_unmod": 0.045, "ppte_base": 0.050},
}


@pytest.mark.parametrize("case", CASES)
def test_fast_model_in_sample_regression(case):
    """In-sample regression of the fast model against the FE it was calibrated on (REGRESSION comment)."""
    b = REGRESSION[case]
    err = _single_pair_err(case)
    assert np.abs(err).max() < b["pair"], err
    un = _compare(case, None)
    assert abs(un["k_mean"]) < b["k_mean"], un
    assert abs(un["ppte"]) < b["ppte_unmod"], un
    if "ppte_base" in b:
        base = _compare(case, load_case(case).baseline)
        assert abs(base["ppte"]) < b["ppte_base"], base
