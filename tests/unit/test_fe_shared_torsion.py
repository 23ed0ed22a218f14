"""``--stiffness fe``: the bodies' rigid rotation (annulus torsion) is a shared series term, not part of each slice's
matrix (docs/theory.md#coupled-solve-for-finite-element-compliances). Uses the shipped FE fixtures only (no gmsh)."""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest

from gearmod.compliance import fe
from gearmod.compliance.analytical import torsion_compliance
from gearmod.contact import ContactModel, ContactSettings
from gearmod.spec import load_case


@pytest.fixture(autouse=True)
def _no_home_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GEARMOD_CACHE", str(tmp_path / "cache"))


def _with_torsion_in_c(model, M):
    """The mesh data as before 2026-12-18: the torsion inside every entry of C, no shared term."""
    md = fe.fe_mesh_data(model, M)
    geo = model.geo
    ct = torsion_compliance(geo.pinion, 1.0) + torsion_compliance(geo.gear_, 1.0)
    J = md.C.shape[1]
    jj = np.arange(J)
    C = np.ascontiguousarray(md.C + ct)
    lam0 = np.ascontiguousarray(md.lam0 + ct / md.slice_width_m)
    assert np.allclose(lam0, C[:, jj, jj] / md.slice_width_m + (md.lam0 - md.C[:, jj, jj] / md.slice_width_m))
    return dataclasses.replace(md, C=C, lam0=lam0, windup_m_per_N=0.0)


def _run(model, md, rows, kinds):
    from gearmod.engine import KernelInputs, as_batch, run_batch

    inp = KernelInputs(md, md, model.kernel_args, model.load_N(), 7, False, "coupled")
    out = run_batch(inp, as_batch(rows, kinds))
    return out["ppte_m"][0], out["k_mean_N_per_m"][0]


@pytest.mark.parametrize("case, uniform", [("kahraman1997", True), ("tractor28x43", False)])
def test_the_torsion_is_shared_along_the_face(case, uniform):
    # kahraman1997 unmodified and aligned: a load uniform along the face, so sharing the torsion changes nothing (1e-12
    # relative, rounding); tractor28x43's crowned design: the load varies along the face, and the shared torsion no
    # longer softens each slice on its own, so the face load concentrates more (K_Hβ 1.252 -> 1.310 at 10 slices, the
    # 3-D reference 1.611: docs/theory.md) and the STE and its stiffness differ
    pair = load_case(case)
    model = ContactModel(pair, ContactSettings(samples=16, stiffness="fe"))
    rows, kinds = model.rows_of(pair.baseline)
    md = fe.fe_mesh_data(model, 16)
    assert md.windup_m_per_N > 0.0
    new = _run(model, md, rows, kinds)
    old = _run(model, _with_torsion_in_c(model, 16), rows, kinds)
    if uniform:
        assert new == pytest.approx(old, rel=1e-12)
    else:
        assert abs(new[0] / old[0] - 1.0) > 1e-4
        from gearmod.analysis import analyze

        d = analyze(pair, pair.baseline, settings=ContactSettings(stiffness="fe"), slice_check=False)
        assert 1.29 < d["face_load_factor_KHbeta"] < 1.33  # 1.252 with the torsion in C
